// The optimal planner on a spatial system: the request's checks, the multiple-shooting
// transcription with its exact first derivatives, the starting point, and the plan as a
// reference, margins and plan.csv.
#include "planner_spatial.hpp"

#include "planner_guess.hpp"
#include "planner_solution.hpp"
#include "planner_text.hpp"

#include <spacearm/ad.hpp>
#include <spacearm/dynamics_impl.hpp>
#include <spacearm/spatial_impl.hpp>
#include <spacearm/spatial_nmpc.hpp>
#include <spacearm/spatial_simulation.hpp>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace spacearm::planning {

namespace {

namespace sd = spatial_detail;
constexpr int kChunk = 8;  ///< derivative directions per forward-AD pass (two for the 13 of six joints)
using ChunkDual = ad::Dual<kChunk>;

/// √det(J Jᵀ) of the translational rows J (3 x n) of J* (√det(JᵀJ) for n < 3).
template <typename S>
S manipulabilityOf(const sd::Mat<S>& J) {
  using std::sqrt;
  const int n = static_cast<int>(J.cols());
  if (n >= 3) {
    S A[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        A[i][j] = S(0.0);
        for (int c = 0; c < n; ++c) A[i][j] += J(i, c) * J(j, c);
      }
    const S det = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) - A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
                  A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
    return sqrt(det + 1e-16);
  }
  S a(0.0), b(0.0), c(0.0);
  for (int r = 0; r < 3; ++r) {
    a += J(r, 0) * J(r, 0);
    if (n == 2) {
      b += J(r, 0) * J(r, 1);
      c += J(r, 1) * J(r, 1);
    }
  }
  return n == 2 ? sqrt(a * c - b * b + 1e-16) : sqrt(a + 1e-16);
}

/// The kinematics the constraints need, for one scalar: the workspace and the poses.
template <typename S>
struct Kinematics {
  sd::Workspace<S> ws;
  sd::Poses<S> poses;
  explicit Kinematics(const SpatialSystem& sys) : ws(sys) {}
  /// The end effector's point, after the poses are filled.
  sd::V3<S> endEffector(const SpatialSystem& sys) const {
    const int n = sys.joints();
    return poses.p[n] + poses.R[n] * sys.ee.template cast<S>();
  }
};

/// The path constraints at q (see pathConstraints), for any scalar.
template <typename S, typename Q, typename Out>
void pathConstraintsT(const SpatialSystem& sys, const SpatialProblemSpec& spec, const Q& q, Kinematics<S>& k, Out& out) {
  sd::Mat<S> J;
  if (spec.min_manipulability > 0) J = sd::generalizedJacobian(sys, k.ws, q, k.poses);
  else sd::worldPoses(sys, q, k.poses);
  const int n = sys.joints();
  const sd::V3<S> ee = k.endEffector(sys);
  int r = 0;
  for (const SphereObstacle& o : spec.obstacles)
    for (int b = 1; b <= n; ++b) {
      const sd::V3<S> end = b < n ? k.poses.p[b + 1] : ee;
      out[r++] = detail::segmentDistance<S, 3>(k.poses.p[b], end, o.centre) - o.radius;
    }
  if (spec.min_manipulability > 0) out[r++] = manipulabilityOf<S>(J) - spec.min_manipulability;
}

/// J = ∂f/∂q (rows x nq) of f(q, out) at q by forward AD, kChunk directions per pass.
template <class F>
void jacobianInQ(int nq, const double* q, int rows, F&& f, MatrixXd& J) {
  sd::Vec<ChunkDual> qd(nq), out(rows);
  J.resize(rows, nq);
  for (int base = 0; base < nq; base += kChunk) {
    const int cols = std::min(kChunk, nq - base);
    for (int i = 0; i < nq; ++i) {
      qd[i] = ChunkDual(q[i]);
      if (i >= base && i < base + cols) qd[i].der[i - base] = 1.0;
    }
    f(qd, out);
    for (int r = 0; r < rows; ++r) J.row(r).segment(base, cols) = out[r].der.head(cols).transpose();
  }
}

/// The symmetric Hessian of a function from its gradient by forward differences: column j
/// is (∇(w + ε_j e_j) − ∇(w)) / ε_j with ε_j = 1.5e-8 max(1, |w_j|) (√ of the machine
/// precision: the truncation and rounding errors balance at about 1e-8 relative).
template <class Gradient>
MatrixXd hessianByDifferences(VectorXd w, Gradient&& gradient) {
  const int n = static_cast<int>(w.size());
  const VectorXd g0 = gradient(w);
  MatrixXd H(n, n);
  for (int j = 0; j < n; ++j) {
    const double keep = w[j], eps = 1.5e-8 * std::max(1.0, std::abs(keep));
    w[j] = keep + eps;
    H.col(j) = (gradient(w) - g0) / eps;
    w[j] = keep;
  }
  return 0.5 * (H + H.transpose());
}

}  // namespace

double spatialManipulability(const SpatialSystem& sys, const VectorXd& q) {
  sd::Workspace<double> ws(sys);
  sd::Poses<double> poses;
  return manipulabilityOf<double>(sd::generalizedJacobian(sys, ws, q, poses));
}

int pathConstraintCount(const SpatialSystem& sys, const SpatialProblemSpec& spec) {
  return static_cast<int>(spec.obstacles.size()) * sys.joints() + (spec.min_manipulability > 0 ? 1 : 0);
}

void pathConstraints(const SpatialSystem& sys, const SpatialProblemSpec& spec, const VectorXd& q, VectorXd& out) {
  Kinematics<double> k(sys);
  out.resize(pathConstraintCount(sys, spec));
  pathConstraintsT<double>(sys, spec, q, k, out);
}

Vector3d endPoint(const SpatialSystem& sys, const VectorXd& q) { return kinematics(sys, q).ee; }

VectorXd zeroMomentumVelocity(const SpatialSystem& sys, const VectorXd& q, const VectorXd& dq) {
  // The first six rows of M v are the momentum (linear, and angular about the satellite's
  // centre of mass).
  const MatrixXd M = massMatrix(sys, q);
  const int n = sys.joints();
  VectorXd v(6 + n);
  v.head<6>() = -M.topLeftCorner<6, 6>().llt().solve(M.topRightCorner(6, n) * dq);
  v.tail(n) = dq;
  return v;
}

VectorXd advance(const SpatialSystem& sys, const VectorXd& q, const VectorXd& v, double ds) {
  VectorXd out = q + ds * configurationRate(sys, q, v);
  out.segment<4>(3).normalize();
  return out;
}

SpatialTranscription::SpatialTranscription(const SpatialSystem& sys, const SpatialProblemSpec& spec, const VectorXd& x0)
    : ShootingLayout(sys.configurations() + sys.dofs(), sys.joints(), spec.intervals, spec.duration / spec.intervals),
      sys_(sys),
      spec_(spec),
      x0_(x0) {
  nq_ = sys.configurations();
  nv_ = sys.dofs();
  M_ = std::max(1, spec.substeps);
  P_ = pathConstraintCount(sys, spec);
  if (x0.size() != nx_)
    throw std::invalid_argument("planner: initial state expected " + std::to_string(nx_) + ", got " + std::to_string(x0.size()));
  rows_ = K_ * nx_ + terminalRows() + K_ * P_;
  nnz_ = K_ * nx_ * (nx_ + nu_ + 1) + terminalRows() * nq_ + K_ * P_ * nq_;
  interval_ = std::make_unique<SpatialShootingModel>(sys, h_, M_);
  substep_ = std::make_unique<SpatialShootingModel>(sys, h_ / M_, 1);
}

SpatialTranscription::~SpatialTranscription() = default;

void SpatialTranscription::bounds(double* xl, double* xu, double* gl, double* gu) const {
  shootingBounds(xl, xu, gl, gu, x0_, sys_.torque_limit, 7, nq_ + 6, spec_.target_is_ee ? nullptr : &spec_.target_joints,
                 pathRow(), rows_);
}

void SpatialTranscription::integrateInterval(const VectorXd& s, const VectorXd& u, std::vector<VectorXd>& substates) const {
  substates.resize(M_);
  VectorXd x = s;
  for (int j = 0; j < M_; ++j) {
    substep_->step(x, u, substates[j], nullptr, nullptr);
    x = substates[j];
  }
}

bool SpatialTranscription::constraintValues(const double* z, double* g) {
  VectorXd next, path(P_);
  for (int k = 0; k < K_; ++k) {
    interval_->step(Eigen::Map<const VectorXd>(z + stateOffset(k), nx_), Eigen::Map<const VectorXd>(z + controlOffset(k), nu_),
                    next, nullptr, nullptr);
    Eigen::Map<VectorXd>(g + k * nx_, nx_) = Eigen::Map<const VectorXd>(z + stateOffset(k + 1), nx_) - next;
  }
  Kinematics<double> kin(sys_);
  const Eigen::Map<const VectorXd> qK(z + stateOffset(K_), nq_);
  if (spec_.target_is_ee) {
    sd::worldPoses(sys_, qK, kin.poses);
    Eigen::Map<Vector3d>(g + terminalRow()) = kin.endEffector(sys_) - spec_.target_ee;
  }
  for (int k = 1; k <= K_ && P_ > 0; ++k) {
    pathConstraintsT<double>(sys_, spec_, Eigen::Map<const VectorXd>(z + stateOffset(k), nq_), kin, path);
    Eigen::Map<VectorXd>(g + pathRow() + (k - 1) * P_, P_) = path;
  }
  for (int r = 0; r < rows_; ++r)
    if (!std::isfinite(g[r])) return false;
  return true;
}

void SpatialTranscription::jacobianStructure(int* rows, int* cols) const {
  int e = 0;
  const int nin = nx_ + nu_;
  for (int k = 0; k < K_; ++k)
    for (int i = 0; i < nx_; ++i) {
      for (int j = 0; j < nin; ++j) {  // s_k, u_k adjacent
        rows[e] = k * nx_ + i;
        cols[e++] = stateOffset(k) + j;
      }
      rows[e] = k * nx_ + i;
      cols[e++] = stateOffset(k + 1) + i;
    }
  for (int r = 0; r < terminalRows(); ++r)
    for (int j = 0; j < nq_; ++j) {
      rows[e] = terminalRow() + r;
      cols[e++] = stateOffset(K_) + j;
    }
  for (int k = 1; k <= K_; ++k)
    for (int r = 0; r < P_; ++r)
      for (int j = 0; j < nq_; ++j) {
        rows[e] = pathRow() + (k - 1) * P_ + r;
        cols[e++] = stateOffset(k) + j;
      }
}

int SpatialTranscription::hessianNonzeros() const {
  const int nin = nx_ + nu_;
  return K_ * nin * (nin + 1) / 2 + nq_ * (nq_ + 1) / 2;
}

void SpatialTranscription::hessianStructure(int* rows, int* cols) const {
  int e = 0;
  auto block = [&](int offset, int size) {
    for (int i = 0; i < size; ++i)
      for (int j = 0; j <= i; ++j) {
        rows[e] = offset + i;
        cols[e++] = offset + j;
      }
  };
  for (int k = 0; k < K_; ++k) block(stateOffset(k), nx_ + nu_);
  block(stateOffset(K_), nq_);
}

bool SpatialTranscription::hessianValues(const double* z, double sigma, const double* lambda, double* values) {
  const int nin = nx_ + nu_;
  VectorXd next;
  MatrixXd Fx, Fu, J;
  Kinematics<ChunkDual> kin(sys_);
  // Σ μ_r ∇c_r(q) of node k's path constraints (k ≥ 1), their multipliers μ.
  auto pathGradient = [&](const VectorXd& q, int k) -> VectorXd {
    if (k < 1 || P_ == 0) return VectorXd::Zero(nq_);
    jacobianInQ(
        nq_, q.data(), P_, [&](const sd::Vec<ChunkDual>& qd, sd::Vec<ChunkDual>& out) { pathConstraintsT<ChunkDual>(sys_, spec_, qd, kin, out); }, J);
    return J.transpose() * Eigen::Map<const VectorXd>(lambda + pathRow() + (k - 1) * P_, P_);
  };
  int e = 0;
  auto store = [&](const MatrixXd& H) {
    for (int i = 0; i < H.rows(); ++i)
      for (int j = 0; j <= i; ++j) values[e++] = H(i, j);
  };
  for (int k = 0; k < K_; ++k) {
    // The continuity rows s_{k+1} − F(s_k, u_k) weighted by λ_k: −[Fx Fu]ᵀ λ_k.
    const Eigen::Map<const VectorXd> lam(lambda + k * nx_, nx_);
    MatrixXd H = hessianByDifferences(Eigen::Map<const VectorXd>(z + stateOffset(k), nin), [&](const VectorXd& w) {
      interval_->step(w.head(nx_), w.tail(nu_), next, &Fx, &Fu);
      VectorXd g(nin);
      g.head(nx_) = -Fx.transpose() * lam;
      g.tail(nu_) = -Fu.transpose() * lam;
      g.head(nq_) += pathGradient(w.head(nq_), k);
      return g;
    });
    H.diagonal().tail(nu_).array() += sigma * h_;  // ½ h uᵀu
    store(H);
  }
  store(hessianByDifferences(Eigen::Map<const VectorXd>(z + stateOffset(K_), nq_), [&](const VectorXd& q) {
    VectorXd g = pathGradient(q, K_);
    if (spec_.target_is_ee) {
      jacobianInQ(
          nq_, q.data(), 3,
          [&](const sd::Vec<ChunkDual>& qd, sd::Vec<ChunkDual>& out) {
            sd::worldPoses(sys_, qd, kin.poses);
            out = kin.endEffector(sys_);
          },
          J);
      g += J.transpose() * Eigen::Map<const Vector3d>(lambda + terminalRow());
    }
    return g;
  }));
  for (int i = 0; i < e; ++i)
    if (!std::isfinite(values[i])) return false;
  return true;
}

bool SpatialTranscription::jacobianValues(const double* z, double* values) {
  VectorXd next;
  MatrixXd Fx, Fu, J;
  int e = 0;
  for (int k = 0; k < K_; ++k) {
    interval_->step(Eigen::Map<const VectorXd>(z + stateOffset(k), nx_), Eigen::Map<const VectorXd>(z + controlOffset(k), nu_),
                    next, &Fx, &Fu);
    for (int i = 0; i < nx_; ++i) {
      for (int j = 0; j < nx_; ++j) values[e++] = -Fx(i, j);
      for (int j = 0; j < nu_; ++j) values[e++] = -Fu(i, j);
      values[e++] = 1.0;
    }
  }
  Kinematics<ChunkDual> kin(sys_);
  if (spec_.target_is_ee) {
    jacobianInQ(
        nq_, z + stateOffset(K_), 3,
        [&](const sd::Vec<ChunkDual>& q, sd::Vec<ChunkDual>& out) {
          sd::worldPoses(sys_, q, kin.poses);
          out = kin.endEffector(sys_);
        },
        J);
    for (int r = 0; r < 3; ++r)
      for (int j = 0; j < nq_; ++j) values[e++] = J(r, j);
  }
  for (int k = 1; k <= K_ && P_ > 0; ++k) {
    jacobianInQ(
        nq_, z + stateOffset(k), P_, [&](const sd::Vec<ChunkDual>& q, sd::Vec<ChunkDual>& out) { pathConstraintsT<ChunkDual>(sys_, spec_, q, kin, out); },
        J);
    for (int r = 0; r < P_; ++r)
      for (int j = 0; j < nq_; ++j) values[e++] = J(r, j);
  }
  for (int i = 0; i < e; ++i)
    if (!std::isfinite(values[i])) return false;
  return true;
}

}  // namespace spacearm::planning

namespace spacearm {

namespace {

using planning::fixed;
using planning::kPlannerKey;

/// The link segments of configuration q: joint i to joint i + 1, the last to the end effector.
std::vector<std::pair<Vector3d, Vector3d>> linkSegments(const SpatialSystem& sys, const VectorXd& q) {
  const SpatialKinematics k = kinematics(sys, q);
  std::vector<std::pair<Vector3d, Vector3d>> seg;
  for (int i = 0; i < sys.joints(); ++i) seg.emplace_back(k.joints[i], i + 1 < sys.joints() ? k.joints[i + 1] : k.ee);
  return seg;
}

double segmentDistance(const std::pair<Vector3d, Vector3d>& s, const Vector3d& c) {
  return detail::segmentDistance<double, 3>(s.first, s.second, c);
}

/// Refuses requests that cannot be met, naming the cause (InputError).
void checkSpatialRequest(const Scenario& s) {
  const SpatialSystem& sys = *s.spatial;
  const PlannerSpec& P = s.reference.planner;
  const int n = sys.joints();
  try {
    sys.validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("system: ") + e.what());
  }
  if (s.initial.q.size() != sys.configurations() || s.initial.v.size() != sys.dofs())
    throw InputError("initial_state: expected " + std::to_string(sys.configurations()) + " positions and " +
                     std::to_string(sys.dofs()) + " velocities, got " + std::to_string(s.initial.q.size()) + " and " +
                     std::to_string(s.initial.v.size()));
  if (!(P.duration > 0) || !std::isfinite(P.duration)) throw InputError(std::string(kPlannerKey) + ".duration: expected a positive number of seconds");
  if (P.intervals < 1) throw InputError(std::string(kPlannerKey) + ".intervals: expected at least 1");
  if (P.obstacle_margin < 0) throw InputError(std::string(kPlannerKey) + ".obstacle_margin: expected a non-negative clearance");
  const VectorXd& q0 = s.initial.q;
  if (P.target_is_ee) {
    // The arm is mounted on the satellite's surface: nearer its centre than the mount is
    // inside the body.
    const Vector3d base = q0.head<3>();
    const double body = sys.links.front().joint_origin.norm();
    const double d = (P.spatial_target_ee - base).norm();
    if (d < body)
      throw InputError(std::string(kPlannerKey) + ".target.ee: " + fixed(P.spatial_target_ee) + " m lies inside the satellite: it is " +
                       fixed(d) + " m from the satellite's centre " + fixed(base) + ", nearer than the arm's mount (" + fixed(body) + " m)");
    // A free-floating arm's end effector stays within the sum of its links' lengths of the
    // system's centre of mass (the virtual manipulator's links are shorter than the real ones).
    double span = sys.links.front().joint_origin.norm() + sys.ee.norm();
    for (int i = 1; i < n; ++i) span += sys.links[i].joint_origin.norm();
    const Vector3d com = centreOfMass(sys, q0);
    if ((P.spatial_target_ee - com).norm() > span)
      throw InputError(std::string(kPlannerKey) + ".target.ee: " + fixed(P.spatial_target_ee) + " m is out of reach: it is " +
                       fixed((P.spatial_target_ee - com).norm()) + " m from the system's centre of mass " + fixed(com) +
                       ", and the arm spans at most " + fixed(span) + " m");
  } else if (P.target_joints.size() != n) {
    throw InputError(std::string(kPlannerKey) + ".target.joints: expected " + std::to_string(n) + " joint angles, got " +
                     std::to_string(P.target_joints.size()));
  }
  const auto seg = linkSegments(sys, q0);
  for (size_t o = 0; o < P.spatial_obstacles.size(); ++o) {
    const SphereObstacle& ob = P.spatial_obstacles[o];
    const double R = ob.radius + P.obstacle_margin;
    const std::string key = std::string(kPlannerKey) + ".obstacles." + std::to_string(o);
    for (int i = 0; i < n; ++i) {
      const double d = segmentDistance(seg[i], ob.centre);
      if (d < R)
        throw InputError(key + ": the keep-out sphere at " + fixed(ob.centre) + " (radius " + fixed(ob.radius) + " m + margin " +
                         fixed(P.obstacle_margin) + " m) covers link " + std::to_string(i + 1) +
                         " in the start configuration (" + fixed(d) + " m from its centre)");
    }
    if (P.target_is_ee && (P.spatial_target_ee - ob.centre).norm() < R)
      throw InputError(key + ": the target " + fixed(P.spatial_target_ee) + " m lies inside the keep-out sphere at " +
                       fixed(ob.centre) + " (radius " + fixed(ob.radius) + " m + margin " + fixed(P.obstacle_margin) + " m)");
  }
  if (P.min_manipulability > 0) {
    const double w0 = planning::spatialManipulability(sys, q0);
    if (w0 < P.min_manipulability)
      throw InputError(std::string(kPlannerKey) + ".min_manipulability: " + fixed(P.min_manipulability, 4) +
                       " cannot be met: the start configuration's manipulability is only " + fixed(w0, 4));
  }
}

planning::SpatialProblemSpec spatialProblemSpec(const Scenario& s, int substeps) {
  const PlannerSpec& P = s.reference.planner;
  planning::SpatialProblemSpec p;
  p.duration = P.duration;
  p.intervals = P.intervals;
  p.substeps = substeps;
  p.target_is_ee = P.target_is_ee;
  p.target_ee = P.spatial_target_ee;
  p.target_joints = P.target_joints;
  p.obstacles = P.spatial_obstacles;
  for (SphereObstacle& o : p.obstacles) o.radius += P.obstacle_margin;
  p.min_manipulability = P.min_manipulability;
  return p;
}

/// The configuration a fraction w of the way from a to b, its quaternion back on the sphere.
VectorXd between(const VectorXd& a, const VectorXd& b, double w) {
  VectorXd q = a + w * (b - a);
  q.segment<4>(3).normalize();
  return q;
}

/// The starting point: the joint waypoints of planner_guess.hpp followed with a quintic
/// time law at zero momentum; torques by inverse dynamics along it.
VectorXd initialGuess(const Scenario& s, const planning::SpatialTranscription& tr, const planning::SpatialProblemSpec& spec) {
  const SpatialSystem& sys = *s.spatial;
  const PlannerSpec& P = s.reference.planner;
  const int n = sys.joints(), nq = sys.configurations(), nv = sys.dofs(), K = tr.K();
  const double T = P.duration, h = tr.h();
  const VectorXd& q0 = s.initial.q;
  constexpr int S = 100;
  const std::vector<VectorXd> pts =
      planning::jointWaypoints(sys, spec, q0, P.target_is_ee, spec.target_ee, P.target_joints, S);
  const planning::JointPath path(pts);
  const std::vector<VectorXd> qs = planning::followPath(sys, q0, path, S);
  std::vector<VectorXd> nodes_q(K + 1), nodes_v(K + 1);
  for (int k = 0; k <= K; ++k) {
    const TimeLawSample law = evaluateTimeLaw(TimeLaw::Quintic, std::clamp(k * h / T, 0.0, 1.0));
    const double x = std::clamp(law.s, 0.0, 1.0) * S;
    const int i = std::min(S - 1, static_cast<int>(x));
    nodes_q[k] = between(qs[i], qs[i + 1], x - i);
    nodes_v[k] = planning::zeroMomentumVelocity(sys, nodes_q[k], path.tangent(std::min(law.s, 1.0 - 1e-9)) * (law.ds / T));
  }
  nodes_q[0] = q0;
  nodes_v[0] = s.initial.v;
  if (!P.target_is_ee) nodes_q[K].tail(n) = P.target_joints;
  nodes_v[K].setZero();
  VectorXd z = VectorXd::Zero(tr.variables());
  for (int k = 0; k <= K; ++k) {
    z.segment(tr.stateOffset(k), nq) = nodes_q[k];
    z.segment(tr.stateOffset(k) + nq, nv) = nodes_v[k];
  }
  for (int k = 0; k < K; ++k) {
    const VectorXd qm = between(nodes_q[k], nodes_q[k + 1], 0.5), vm = 0.5 * (nodes_v[k] + nodes_v[k + 1]);
    const VectorXd Q = inverseDynamics(sys, qm, vm, (nodes_v[k + 1] - nodes_v[k]) / h);
    z.segment(tr.controlOffset(k), n) = Q.tail(n).cwiseMax(-sys.torque_limit).cwiseMin(sys.torque_limit);
  }
  return z;
}

}  // namespace

PlanResult planSpatialTrajectory(const Scenario& s, const PlannerOptions& options) {
  checkSpatialRequest(s);
  const SpatialSystem& sys = *s.spatial;
  const PlannerSpec& P = s.reference.planner;
  const int n = sys.joints(), nq = sys.configurations(), nv = sys.dofs();
  const int M = planning::defaultSubsteps(P, options.substeps);
  const planning::SpatialProblemSpec spec = spatialProblemSpec(s, M);
  VectorXd x0(nq + nv);
  x0 << s.initial.q, s.initial.v;
  planning::SpatialTranscription tr(sys, spec, x0);
  const VectorXd z0 = initialGuess(s, tr, spec);

  PlanResult r = planning::solvePlan(tr, z0, s, options, static_cast<int>(spec.obstacles.size()) * n, sys.torque_limit, nq, M);
  r.margins = spatialPlanMargins(s, r, 8);
  return r;
}

PlanMargins spatialPlanMargins(const Scenario& s, const PlanResult& plan, int refine) {
  const SpatialSystem& sys = *s.spatial;
  const PlannerSpec& P = s.reference.planner;
  const int n = sys.joints();
  PlanMargins mg;
  if (plan.states.empty()) return mg;
  mg.manipulability_min = INFINITY;
  SpatialForwardDynamics fd(sys);
  auto check = [&](double t, const VectorXd& q) {
    const auto seg = linkSegments(sys, q);
    for (size_t o = 0; o < P.spatial_obstacles.size(); ++o)
      for (int i = 0; i < n; ++i) {
        const double c = segmentDistance(seg[i], P.spatial_obstacles[o].centre) - P.spatial_obstacles[o].radius;
        if (c < mg.obstacle_clearance_m) {
          mg.obstacle_clearance_m = c;
          mg.obstacle_index = static_cast<int>(o);
          mg.obstacle_link = i;
          mg.obstacle_time_s = t;
        }
      }
    const double w = planning::spatialManipulability(sys, q);
    if (w < mg.manipulability_min) {
      mg.manipulability_min = w;
      mg.manipulability_time_s = t;
    }
  };
  const int K = static_cast<int>(plan.torques.size());
  const int steps = std::max(1, plan.substeps) * std::max(1, refine);
  for (int k = 0; k < K; ++k) {
    const double h = plan.times[k + 1] - plan.times[k], dt = h / steps;
    VectorXd q = plan.states[k].q, v = plan.states[k].v;
    for (int j = 0; j < steps; ++j) {
      check(plan.times[k] + j * dt, q);
      spatialRk4Step(fd, q, v, plan.torques[k], dt);
    }
    const double gap = std::max((q - plan.states[k + 1].q).cwiseAbs().maxCoeff(), (v - plan.states[k + 1].v).cwiseAbs().maxCoeff());
    mg.continuity_error = std::max(mg.continuity_error, gap);
  }
  const State& xT = plan.states.back();
  check(plan.times.back(), xT.q);
  mg.manipulability_margin = P.min_manipulability > 0 ? mg.manipulability_min - P.min_manipulability : INFINITY;
  mg.torque_margin_Nm = INFINITY;
  for (const VectorXd& u : plan.torques)
    for (int i = 0; i < n; ++i) {
      mg.torque_margin_Nm = std::min(mg.torque_margin_Nm, sys.torque_limit[i] - std::abs(u[i]));
      mg.max_abs_torque_Nm = std::max(mg.max_abs_torque_Nm, std::abs(u[i]));
    }
  if (P.target_is_ee) mg.terminal_position_error_m = (kinematics(sys, xT.q).ee - P.spatial_target_ee).norm();
  else if (P.target_joints.size() == n) mg.terminal_joint_error_rad = (xT.q.tail(n) - P.target_joints).cwiseAbs().maxCoeff();
  mg.terminal_velocity = xT.v.cwiseAbs().maxCoeff();
  return mg;
}

std::unique_ptr<SpatialReference> spatialPlannedReference(const PlanResult& plan, const Scenario& s) {
  const SpatialSystem& sys = *s.spatial;
  const int n = sys.joints(), K = static_cast<int>(plan.torques.size());
  if (plan.dense_states.size() < 2 || K < 1) throw InputError("reference: the plan is empty");
  SpatialForwardDynamics fd(sys);
  std::vector<SpatialReferencePoint> pts;
  pts.reserve(plan.dense_states.size() + 1);
  int k = 0;
  VectorXd vdot;
  for (size_t i = 0; i < plan.dense_states.size(); ++i) {
    const double t = plan.dense_times[i];
    while (k + 1 < K && t >= plan.times[k + 1] - 1e-12) ++k;
    const bool last = i + 1 == plan.dense_states.size();
    const State& x = plan.dense_states[i];
    fd.compute(x.q, x.v, last ? VectorXd::Zero(n) : plan.torques[k], vdot);
    if (last) vdot.setZero();  // at rest
    SpatialReferencePoint p;
    p.t = t;
    p.p = kinematics(sys, x.q).ee;
    p.v = endEffectorVelocity(sys, x.q, x.v).head<3>();
    // d/dt of the end effector's velocity along the motion (q̇, v̇), by a central difference:
    // the velocity is smooth in (q, v), and its step is far below the reference's resolution.
    constexpr double eps = 1e-6;
    const VectorXd qdot = configurationRate(sys, x.q, x.v);
    const VectorXd qa = x.q + eps * qdot, qb = x.q - eps * qdot;
    p.a = (endEffectorVelocity(sys, qa, x.v + eps * vdot) - endEffectorVelocity(sys, qb, x.v - eps * vdot)).head<3>() / (2 * eps);
    p.has_joints = true;
    p.q = x.q.tail(n);
    p.dq = x.v.tail(n);
    p.ddq = vdot.tail(n);
    pts.push_back(std::move(p));
  }
  if (s.reference.hold > 0) {
    SpatialReferencePoint p = pts.back();
    p.t = plan.times.back() + s.reference.hold;
    p.v.setZero();
    p.a.setZero();
    p.dq.setZero();
    p.ddq.setZero();
    pts.push_back(std::move(p));
  }
  try {
    return SpatialReference::sampled(std::move(pts));
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("reference: ") + e.what());
  }
}

std::string spatialPlanCsv(const Scenario& s, const PlanResult& plan) {
  const SpatialSystem& sys = *s.spatial;
  const int n = sys.joints(), K = static_cast<int>(plan.torques.size());
  std::ostringstream os;
  os << std::setprecision(10);
  os << spatialStateCsvColumns(n) << ",x_ee,y_ee,z_ee";
  for (int i = 1; i <= n; ++i) os << ",u" << i;
  os << "\n";
  for (size_t k = 0; k < plan.states.size(); ++k) {
    const State& x = plan.states[k];
    os << plan.times[k];
    for (int i = 0; i < x.q.size(); ++i) os << "," << x.q[i];
    for (int i = 0; i < x.v.size(); ++i) os << "," << x.v[i];
    const Vector3d ee = kinematics(sys, x.q).ee;
    os << "," << ee.x() << "," << ee.y() << "," << ee.z();
    for (int i = 0; i < n; ++i) os << "," << (static_cast<int>(k) < K ? plan.torques[k][i] : 0.0);
    os << "\n";
  }
  return os.str();
}

PlanComparisonRow spatialTrackedRow(const Scenario& s, const VectorXd& end_point) {
  PlanComparisonRow row;
  row.tracked = true;
  try {
    SpatialSimulation sim(s);
    sim.run();
    const Metrics m = sim.metrics();
    row.control_failures = m.failures;
    if (!sim.fault().empty()) {
      row.ok = false;
      row.note = "the run stopped: " + sim.fault();
      return row;
    }
    const SpatialSystem& plant = s.spatialPlant();
    row.effort = m.effort;
    row.max_abs_torque_Nm = m.max_abs_torque_Nm.size() ? m.max_abs_torque_Nm.maxCoeff() : 0.0;
    row.rms_error_m = m.rms_error_m;
    row.max_error_m = m.max_error_m;
    row.terminal_error_m = (kinematics(plant, sim.state().q).ee - Vector3d(end_point)).norm();
    for (const SpatialSample& x : sim.samples()) {
      const auto seg = linkSegments(plant, x.x.q);
      for (const SphereObstacle& o : s.reference.planner.spatial_obstacles)
        for (const auto& link : seg) row.closest_approach_m = std::min(row.closest_approach_m, segmentDistance(link, o.centre) - o.radius);
    }
    row.control_period_s = sim.controlPeriod();
    if (m.failures > 0)
      row.note = "the controller failed at " + std::to_string(m.failures) + " of " + std::to_string(m.steps) + " control instants";
  } catch (const std::exception& e) {
    row.ok = false;
    row.note = std::string("the run could not be made: ") + e.what();
  }
  return row;
}

}  // namespace spacearm
