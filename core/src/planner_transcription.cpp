// The optimal planner's multiple-shooting transcription: values and exact first derivatives
// (forward AD through the templated dynamics) of the objective and constraints.
#include "planner_transcription.hpp"

#include <spacearm/derivatives.hpp>
#include <spacearm/dynamics_impl.hpp>

#include <algorithm>
#include <cmath>

namespace spacearm::planning {

namespace {

using D = ad::Dual<kAdChunk>;
template <typename S> using Vec = detail::Vec<S>;
template <typename S> using V2 = detail::V2<S>;

constexpr double kInf = 2e19;  // beyond Ipopt's ±1e19: no bound

/// √det(J Jᵀ) of the translational rows of eq. (21) from the frames (√(JᵀJ) for n = 1).
template <typename S>
S manipulabilityT(const SystemParams& sys, const detail::Frames<S>& fr) {
  const detail::Mat<S> J = detail::dynamicJacobianFromFrames<S>(sys, fr, false);
  const int n = sys.joints();
  S a(0.0), b(0.0), c(0.0);
  for (int j = 0; j < n; ++j) {
    a += J(0, j) * J(0, j);
    b += J(0, j) * J(1, j);
    c += J(1, j) * J(1, j);
  }
  if (n == 1) return sqrt(a + c + 1e-16);
  return sqrt(a * c - b * b + 1e-16);
}

/// The path constraints at configuration q (see pathConstraints), for any scalar.
template <typename S, typename Q, typename Out>
void pathConstraintsT(const SystemParams& sys, const ProblemSpec& spec, const Q& q, detail::Frames<S>& fr, Out& out) {
  detail::computeFrames(sys, q, fr);
  const int n = sys.joints();
  int r = 0;
  for (const Obstacle& o : spec.obstacles)
    for (int i = 0; i < n; ++i) {
      const V2<S>& a = fr.joint[i];
      const V2<S>& b = i + 1 < n ? fr.joint[i + 1] : fr.ee;
      out[r++] = detail::segmentDistance<S, 2>(a, b, o.centre) - o.radius;
    }
  if (spec.min_manipulability > 0) out[r++] = manipulabilityT<S>(sys, fr) - spec.min_manipulability;
}

/// One explicit RK4 step of the full model (eq. 15) with the torque held, for any scalar.
template <typename S>
struct Integrator {
  detail::Workspace<S> ws;
  Vec<S> q, v, a1, a2, a3, a4, v2, v3, v4, qs;
  explicit Integrator(const SystemParams& sys) : ws(sys.joints()) {
    for (Vec<S>* p : {&q, &v, &a1, &a2, &a3, &a4, &v2, &v3, &v4, &qs}) p->resize(sys.dofs());
  }
  void step(const SystemParams& sys, Vec<S>& X, const Vec<S>& U, double dt) {
    const int nv = sys.dofs();
    q = X.head(nv);
    v = X.tail(nv);
    detail::forwardDynamics(sys, ws, q, v, U, a1);
    qs = q + (0.5 * dt) * v;
    v2 = v + (0.5 * dt) * a1;
    detail::forwardDynamics(sys, ws, qs, v2, U, a2);
    qs = q + (0.5 * dt) * v2;
    v3 = v + (0.5 * dt) * a2;
    detail::forwardDynamics(sys, ws, qs, v3, U, a3);
    qs = q + dt * v3;
    v4 = v + dt * a3;
    detail::forwardDynamics(sys, ws, qs, v4, U, a4);
    X.head(nv) += (dt / 6.0) * (v + 2.0 * v2 + 2.0 * v3 + v4);
    X.tail(nv) += (dt / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
  }
};

}  // namespace

int pathConstraintCount(const SystemParams& sys, const ProblemSpec& spec) {
  return static_cast<int>(spec.obstacles.size()) * sys.joints() + (spec.min_manipulability > 0 ? 1 : 0);
}

void pathConstraints(const SystemParams& sys, const ProblemSpec& spec, const VectorXd& q, VectorXd& out) {
  detail::Frames<double> fr;
  out.resize(pathConstraintCount(sys, spec));
  pathConstraintsT<double>(sys, spec, q, fr, out);
}

double manipulabilityMeasure(const SystemParams& sys, const VectorXd& q) {
  detail::Frames<double> fr;
  detail::computeFrames(sys, q, fr);
  return manipulabilityT<double>(sys, fr);
}

struct Transcription::Impl {
  Integrator<double> integ;
  Integrator<D> integd;
  detail::Frames<double> fr;
  detail::Frames<D> frd;
  Vec<double> X, U;
  Vec<D> Xd, Ud, Qd, pathd;
  VectorXd path;
  // Derivative blocks per interval: ∂F/∂[s_k, u_k] (nx x nin), interior path rows ((M−1)P x nin),
  // node path rows ∂c/∂q_k (P x nv) for k = 1..K.
  std::vector<MatrixXd> F, G, Gnode;
  std::vector<VectorXd> next;
  Impl(const SystemParams& sys) : integ(sys), integd(sys) {}
};

Transcription::Transcription(const SystemParams& sys, const ProblemSpec& spec, const VectorXd& x0)
    : ShootingLayout(2 * sys.dofs(), sys.joints(), spec.intervals, spec.duration / spec.intervals),
      sys_(sys),
      spec_(spec),
      x0_(x0) {
  nv_ = sys.dofs();
  M_ = std::max(1, spec.substeps);
  P_ = pathConstraintCount(sys, spec);
  if (x0.size() != nx_) throw std::invalid_argument("planner: initial state expected " + std::to_string(nx_) + ", got " + std::to_string(x0.size()));
  rows_ = K_ * nx_ + terminalRows() + K_ * P_ + K_ * (M_ - 1) * P_;
  const int nin = nx_ + nu_;
  nnz_ = K_ * nx_ * (nin + 1) + terminalRows() * nv_ + K_ * P_ * nv_ + K_ * (M_ - 1) * P_ * nin;
  impl_ = std::make_unique<Impl>(sys);
  Impl& m = *impl_;
  m.X.resize(nx_);
  m.U.resize(nu_);
  m.Xd.resize(nx_);
  m.Ud.resize(nu_);
  m.Qd.resize(nv_);
  m.pathd.resize(P_);
  m.path.resize(P_);
  m.F.assign(K_, MatrixXd::Zero(nx_, nin));
  m.G.assign(K_, MatrixXd::Zero((M_ - 1) * P_, nin));
  m.Gnode.assign(K_ + 1, MatrixXd::Zero(P_, nv_));
  m.next.assign(K_, VectorXd::Zero(nx_));
}

Transcription::~Transcription() = default;

void ShootingLayout::shootingBounds(double* xl, double* xu, double* gl, double* gu, const VectorXd& x0,
                                    const VectorXd& limit, int angle_offset, int rate_offset, const VectorXd* target_joints,
                                    int equality_rows, int rows) const {
  const int n = variables();
  for (int i = 0; i < n; ++i) {
    xl[i] = -kInf;
    xu[i] = kInf;
  }
  for (int i = 0; i < nx_; ++i) xl[i] = xu[i] = x0[i];  // s_0 = x̂
  for (int k = 0; k < K_; ++k)
    for (int i = 0; i < nu_; ++i) {
      xl[controlOffset(k) + i] = -limit[i];
      xu[controlOffset(k) + i] = limit[i];
    }
  const int sK = stateOffset(K_);
  for (int i = 0; i < nu_; ++i) {
    xl[sK + rate_offset + i] = xu[sK + rate_offset + i] = 0.0;  // θ̇_K = 0
    if (target_joints) xl[sK + angle_offset + i] = xu[sK + angle_offset + i] = (*target_joints)[i];
  }
  for (int r = 0; r < equality_rows; ++r) gl[r] = gu[r] = 0.0;
  for (int r = equality_rows; r < rows; ++r) {
    gl[r] = 0.0;
    gu[r] = kInf;
  }
}

double ShootingLayout::objective(const double* z) const {
  double f = 0;
  for (int k = 0; k < K_; ++k) f += 0.5 * h_ * Eigen::Map<const VectorXd>(z + controlOffset(k), nu_).squaredNorm();
  return f;
}

void ShootingLayout::objectiveGradient(const double* z, double* g) const {
  std::fill(g, g + variables(), 0.0);
  for (int k = 0; k < K_; ++k)
    for (int i = 0; i < nu_; ++i) g[controlOffset(k) + i] = h_ * z[controlOffset(k) + i];
}

void Transcription::bounds(double* xl, double* xu, double* gl, double* gu) const {
  shootingBounds(xl, xu, gl, gu, x0_, sys_.torque_limit, 3, nv_ + 3, spec_.target_is_ee ? nullptr : &spec_.target_joints,
                 pathRow(), rows_);
}

void Transcription::integrateInterval(const VectorXd& s, const VectorXd& u, std::vector<VectorXd>& substates) const {
  Impl& m = *impl_;
  m.X = s;
  m.U = u;
  substates.resize(M_);
  for (int j = 0; j < M_; ++j) {
    m.integ.step(sys_, m.X, m.U, h_ / M_);
    substates[j] = m.X;
  }
}

bool Transcription::constraintValues(const double* z, double* g) {
  Impl& m = *impl_;
  const double dt = h_ / M_;
  int interior = pathRow() + K_ * P_;
  for (int k = 0; k < K_; ++k) {
    m.X = Eigen::Map<const VectorXd>(z + stateOffset(k), nx_);
    m.U = Eigen::Map<const VectorXd>(z + controlOffset(k), nu_);
    for (int j = 0; j < M_; ++j) {
      if (j > 0 && P_ > 0) {
        pathConstraintsT<double>(sys_, spec_, m.X.head(nv_), m.fr, m.path);
        for (int r = 0; r < P_; ++r) g[interior++] = m.path[r];
      }
      m.integ.step(sys_, m.X, m.U, dt);
    }
    Eigen::Map<VectorXd>(g + k * nx_, nx_) = Eigen::Map<const VectorXd>(z + stateOffset(k + 1), nx_) - m.X;
  }
  const Eigen::Map<const VectorXd> qK(z + stateOffset(K_), nv_);
  if (spec_.target_is_ee) {
    const Vector2d ee = endEffector(sys_, qK);
    g[terminalRow()] = ee.x() - spec_.target_ee.x();
    g[terminalRow() + 1] = ee.y() - spec_.target_ee.y();
  }
  for (int k = 1; k <= K_ && P_ > 0; ++k) {
    pathConstraintsT<double>(sys_, spec_, Eigen::Map<const VectorXd>(z + stateOffset(k), nv_), m.fr, m.path);
    for (int r = 0; r < P_; ++r) g[pathRow() + (k - 1) * P_ + r] = m.path[r];
  }
  for (int r = 0; r < rows_; ++r)
    if (!std::isfinite(g[r])) return false;
  return true;
}

void Transcription::jacobianStructure(int* rows, int* cols) const {
  int e = 0;
  const int nin = nx_ + nu_;
  for (int k = 0; k < K_; ++k)
    for (int i = 0; i < nx_; ++i) {
      for (int j = 0; j < nin; ++j) { rows[e] = k * nx_ + i; cols[e++] = stateOffset(k) + j; }  // s_k, u_k adjacent
      rows[e] = k * nx_ + i;
      cols[e++] = stateOffset(k + 1) + i;
    }
  for (int r = 0; r < terminalRows(); ++r)
    for (int j = 0; j < nv_; ++j) { rows[e] = terminalRow() + r; cols[e++] = stateOffset(K_) + j; }
  for (int k = 1; k <= K_; ++k)
    for (int r = 0; r < P_; ++r)
      for (int j = 0; j < nv_; ++j) { rows[e] = pathRow() + (k - 1) * P_ + r; cols[e++] = stateOffset(k) + j; }
  int interior = pathRow() + K_ * P_;
  for (int k = 0; k < K_; ++k)
    for (int r = 0; r < (M_ - 1) * P_; ++r, ++interior)
      for (int j = 0; j < nin; ++j) { rows[e] = interior; cols[e++] = stateOffset(k) + j; }
}

bool Transcription::jacobianValues(const double* z, double* values) {
  Impl& m = *impl_;
  const int nin = nx_ + nu_;
  const double dt = h_ / M_;
  for (int k = 0; k < K_; ++k) {
    const double* s = z + stateOffset(k);  // s_k then u_k: nin contiguous inputs
    for (int base = 0; base < nin; base += kAdChunk) {
      const int cols = std::min(kAdChunk, nin - base);
      for (int i = 0; i < nin; ++i) {
        D& d = i < nx_ ? m.Xd[i] : m.Ud[i - nx_];
        d = D(s[i]);
        if (i >= base && i < base + cols) d.der[i - base] = 1.0;
      }
      for (int j = 0; j < M_; ++j) {
        if (j > 0 && P_ > 0) {
          m.Qd = m.Xd.head(nv_);
          pathConstraintsT<D>(sys_, spec_, m.Qd, m.frd, m.pathd);
          for (int r = 0; r < P_; ++r) m.G[k].row((j - 1) * P_ + r).segment(base, cols) = m.pathd[r].der.head(cols).transpose();
        }
        m.integd.step(sys_, m.Xd, m.Ud, dt);
      }
      for (int r = 0; r < nx_; ++r) m.F[k].row(r).segment(base, cols) = m.Xd[r].der.head(cols).transpose();
    }
  }
  for (int k = 1; k <= K_ && P_ > 0; ++k) {
    const double* q = z + stateOffset(k);
    for (int base = 0; base < nv_; base += kAdChunk) {
      const int cols = std::min(kAdChunk, nv_ - base);
      for (int i = 0; i < nv_; ++i) {
        m.Qd[i] = D(q[i]);
        if (i >= base && i < base + cols) m.Qd[i].der[i - base] = 1.0;
      }
      pathConstraintsT<D>(sys_, spec_, m.Qd, m.frd, m.pathd);
      for (int r = 0; r < P_; ++r) m.Gnode[k].row(r).segment(base, cols) = m.pathd[r].der.head(cols).transpose();
    }
  }
  int e = 0;
  for (int k = 0; k < K_; ++k)
    for (int i = 0; i < nx_; ++i) {
      for (int j = 0; j < nin; ++j) values[e++] = -m.F[k](i, j);
      values[e++] = 1.0;
    }
  if (spec_.target_is_ee) {
    Vector2d ee;
    MatrixXd J;
    endEffectorJacobian(sys_, Eigen::Map<const VectorXd>(z + stateOffset(K_), nv_), ee, J);
    for (int r = 0; r < 2; ++r)
      for (int j = 0; j < nv_; ++j) values[e++] = J(r, j);
  }
  for (int k = 1; k <= K_; ++k)
    for (int r = 0; r < P_; ++r)
      for (int j = 0; j < nv_; ++j) values[e++] = m.Gnode[k](r, j);
  for (int k = 0; k < K_; ++k)
    for (int r = 0; r < (M_ - 1) * P_; ++r)
      for (int j = 0; j < nin; ++j) values[e++] = m.G[k](r, j);
  for (int i = 0; i < e; ++i)
    if (!std::isfinite(values[i])) return false;
  return true;
}

}  // namespace spacearm::planning
