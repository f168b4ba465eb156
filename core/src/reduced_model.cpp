#include <spacearm/ad.hpp>
#include <spacearm/dynamics.hpp>
#include <spacearm/reduced_model.hpp>

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace spacearm {

namespace {

using std::cos;
using std::sin;
using std::sqrt;

inline double crossZ(const Vector2d& a, const Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

}  // namespace

BarycentricModel::BarycentricModel(const SystemParams& sys) : joints(sys.joints()) {
  const int n = joints, nb = n + 1;
  if (n > kMaxJoints)
    throw std::invalid_argument("reduced model: expected at most " + std::to_string(kMaxJoints) + " joints, got " +
                                std::to_string(n));
  // a[i][j]: body i's centre of mass relative to the satellite's, in body j's frame
  // (rotated by φ_j); the end effector is row nb.
  std::vector<std::vector<Vector2d>> a(nb + 1, std::vector<Vector2d>(nb, Vector2d::Zero()));
  std::vector<double> mass(nb);
  inertia.resize(nb);
  mass[0] = sys.satellite.mass;
  inertia[0] = sys.satellite.inertia;
  for (int i = 1; i <= nb; ++i) {
    a[i][0] = sys.satellite.mount;
    for (int j = 1; j < std::min(i, nb); ++j) a[i][j] = Vector2d(sys.links[j - 1].length, 0);
    if (i < nb) {
      a[i][i] = Vector2d(sys.links[i - 1].com, 0);
      mass[i] = sys.links[i - 1].mass;
      inertia[i] = sys.links[i - 1].inertia;
    } else {
      a[i][n] = Vector2d(sys.links[n - 1].length, 0);
    }
  }
  const double mt = sys.totalMass();
  std::vector<Vector2d> b(nb, Vector2d::Zero());  // the system's centre of mass, likewise
  for (int i = 0; i < nb; ++i)
    for (int j = 0; j < nb; ++j) b[j] += mass[i] * a[i][j] / mt;
  A.setZero(nb, nb);
  B.setZero(nb, nb);
  for (int i = 0; i < nb; ++i)
    for (int j = 0; j < nb; ++j)
      for (int k = 0; k < nb; ++k) {
        const Vector2d vj = a[i][j] - b[j], vk = a[i][k] - b[k];
        A(j, k) += mass[i] * vj.dot(vk);
        B(j, k) += mass[i] * crossZ(vj, vk);
      }
  base_offset.resize(nb);
  ee_offset.resize(nb);
  for (int j = 0; j < nb; ++j) {
    base_offset[j] = a[0][j] - b[j];
    ee_offset[j] = a[nb][j] - b[j];
  }
}

namespace detail {

constexpr int kMaxBodies = BarycentricModel::kMaxJoints + 1;

/// Scratch of the reduced vector field for scalar S, fixed-size (no heap).
template <typename S>
struct ReducedWork {
  std::array<S, kMaxBodies> c, s, sigma, phid, rhs, phidd, diag;
  std::array<std::array<S, kMaxBodies>, kMaxBodies> D, G, L;
};

/// cos and sin of the bodies' angles relative to the satellite, ψ_j = θ_1 + … + θ_j.
template <typename S, typename Th>
void relativeAngles(int n, const Th& theta, ReducedWork<S>& w) {
  S psi = S(0.0);
  w.c[0] = S(1.0);
  w.s[0] = S(0.0);
  for (int j = 1; j <= n; ++j) {
    psi = psi + theta[j - 1];
    w.c[j] = cos(psi);
    w.s[j] = sin(psi);
  }
}

/// D and G from the relative angles: cos/sin(φ_j − φ_k) by the difference formulas.
template <typename S>
void inertiaTerms(const BarycentricModel& m, ReducedWork<S>& w) {
  const int nb = m.joints + 1;
  for (int j = 0; j < nb; ++j) {
    w.D[j][j] = S(m.inertia[j] + m.A(j, j));
    w.G[j][j] = S(0.0);
    for (int k = 0; k < j; ++k) {
      const S cd = w.c[j] * w.c[k] + w.s[j] * w.s[k];
      const S sd = w.s[j] * w.c[k] - w.c[j] * w.s[k];
      w.D[j][k] = m.A(j, k) * cd + m.B(j, k) * sd;
      w.D[k][j] = w.D[j][k];
      w.G[j][k] = m.B(j, k) * cd - m.A(j, k) * sd;
      w.G[k][j] = -w.G[j][k];
    }
  }
}

/// ω_s from the angular momentum: L = 1ᵀ D φ̇ with φ̇_j = ω_s + σ_j, σ_j = θ̇_1 + … + θ̇_j.
template <typename S, typename Thd>
S baseRate(const BarycentricModel& m, const Thd& dtheta, double L, ReducedWork<S>& w) {
  const int nb = m.joints + 1;
  w.sigma[0] = S(0.0);
  for (int j = 1; j < nb; ++j) w.sigma[j] = w.sigma[j - 1] + dtheta[j - 1];
  S total = S(0.0), coupled = S(0.0);
  for (int j = 0; j < nb; ++j) {
    S row = S(0.0);
    for (int k = 0; k < nb; ++k) row = row + w.D[j][k];
    total = total + row;
    coupled = coupled + row * w.sigma[j];
  }
  return (L - coupled) / total;
}

/// The reduced vector field: ω_s and θ̈ (n) for (θ, θ̇, u).
template <typename S, typename Th, typename Thd, typename U, typename Out>
S reducedField(const BarycentricModel& m, const Th& theta, const Thd& dtheta, const U& tau, double L, Out& ddtheta,
               ReducedWork<S>& w) {
  const int n = m.joints, nb = n + 1;
  relativeAngles(n, theta, w);
  inertiaTerms(m, w);
  const S omega = baseRate(m, dtheta, L, w);
  for (int j = 0; j < nb; ++j) w.phid[j] = omega + w.sigma[j];
  for (int j = 0; j < nb; ++j) {
    // Q_j = τ_j − τ_{j+1}: joint j acts between bodies j − 1 and j.
    S r = S(0.0);
    if (j >= 1) r = r + tau[j - 1];
    if (j < n) r = r - tau[j];
    for (int k = 0; k < nb; ++k)
      if (k != j) r = r + w.G[j][k] * (w.phid[k] * w.phid[k]);
    w.rhs[j] = r;
  }
  // D φ̈ = rhs by LDLᵀ (D is symmetric positive definite).
  for (int j = 0; j < nb; ++j) {
    S d = w.D[j][j];
    for (int k = 0; k < j; ++k) d = d - w.L[j][k] * w.L[j][k] * w.diag[k];
    w.diag[j] = d;
    for (int i = j + 1; i < nb; ++i) {
      S v = w.D[i][j];
      for (int k = 0; k < j; ++k) v = v - w.L[i][k] * w.L[j][k] * w.diag[k];
      w.L[i][j] = v / d;
    }
  }
  for (int i = 0; i < nb; ++i) {
    S z = w.rhs[i];
    for (int k = 0; k < i; ++k) z = z - w.L[i][k] * w.phidd[k];
    w.phidd[i] = z;
  }
  for (int i = 0; i < nb; ++i) w.phidd[i] = w.phidd[i] / w.diag[i];
  for (int i = nb - 1; i >= 0; --i) {
    S z = w.phidd[i];
    for (int k = i + 1; k < nb; ++k) z = z - w.L[k][i] * w.phidd[k];
    w.phidd[i] = z;
  }
  for (int i = 0; i < n; ++i) ddtheta[i] = w.phidd[i + 1] - w.phidd[i];
  return omega;
}

/// The end effector's position and velocity about the centre of mass, in the satellite's
/// frame (Θ_s = 0); the caller rotates them by Θ_s.
template <typename S>
void endEffectorInBaseFrame(const BarycentricModel& m, const S& omega, ReducedWork<S>& w, S* pos, S* vel) {
  const int nb = m.joints + 1;
  pos[0] = pos[1] = vel[0] = vel[1] = S(0.0);
  for (int j = 0; j < nb; ++j) {
    const Vector2d& e = m.ee_offset[j];
    const S ex = w.c[j] * e.x() - w.s[j] * e.y(), ey = w.s[j] * e.x() + w.c[j] * e.y();
    pos[0] = pos[0] + ex;
    pos[1] = pos[1] + ey;
    const S rate = omega + w.sigma[j];
    vel[0] = vel[0] - rate * ey;
    vel[1] = vel[1] + rate * ex;
  }
}

/// One RK4 interval of the reduced state for scalar S: x = [Θ, θ, θ̇] (2n + 1) in place.
template <typename S>
struct ReducedRk4 {
  std::array<S, 2 * kMaxBodies> x0, xs, k1, k2, k3, k4;
  ReducedWork<S> w;

  void field(const BarycentricModel& m, const std::array<S, 2 * kMaxBodies>& x, const S* tau, double L,
             std::array<S, 2 * kMaxBodies>& dx) {
    const int n = m.joints;
    const S* theta = &x[1];
    const S* dtheta = &x[1 + n];
    S* ddtheta = &dx[1 + n];
    dx[0] = reducedField(m, theta, dtheta, tau, L, ddtheta, w);
    for (int i = 0; i < n; ++i) dx[1 + i] = x[1 + n + i];
  }

  /// The outputs at the interval's start, from its first stage (when asked for).
  S ee_pos[2], ee_vel[2], omega0;

  void interval(const BarycentricModel& m, std::array<S, 2 * kMaxBodies>& x, const S* tau, double L, double h,
                int substeps, bool with_outputs = false) {
    const int nx = 2 * m.joints + 1;
    const double dt = h / substeps;
    for (int st = 0; st < substeps; ++st) {
      x0 = x;
      field(m, x0, tau, L, k1);
      if (with_outputs && st == 0) {
        omega0 = k1[0];
        endEffectorInBaseFrame(m, omega0, w, ee_pos, ee_vel);
      }
      for (int i = 0; i < nx; ++i) xs[i] = x0[i] + (0.5 * dt) * k1[i];
      field(m, xs, tau, L, k2);
      for (int i = 0; i < nx; ++i) xs[i] = x0[i] + (0.5 * dt) * k2[i];
      field(m, xs, tau, L, k3);
      for (int i = 0; i < nx; ++i) xs[i] = x0[i] + dt * k3[i];
      field(m, xs, tau, L, k4);
      for (int i = 0; i < nx; ++i) x[i] = x0[i] + (dt / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
  }
};

}  // namespace detail

VectorXd reducedState(const State& x) {
  const int n = static_cast<int>(x.q.size()) - 3;
  VectorXd xr(2 * n + 1);
  xr << x.q[2], x.q.tail(n), x.v.tail(n);
  return xr;
}

ConservedMomenta conservedMomenta(const SystemParams& sys, const State& x) {
  const Momentum p = momentum(sys, x.q, x.v);
  ConservedMomenta c;
  c.com = centreOfMass(sys, x.q);
  c.com_velocity = p.linear / sys.totalMass();
  // About the centre of mass: L_O = L_c + c × p.
  c.angular = p.angular - crossZ(c.com, p.linear);
  return c;
}

State fullState(const BarycentricModel& m, const VectorXd& xr, const ConservedMomenta& p, double t) {
  const int n = m.joints, nb = n + 1;
  detail::ReducedWork<double> w;
  detail::relativeAngles(n, xr.segment(1, n), w);
  detail::inertiaTerms(m, w);
  const double omega = detail::baseRate(m, xr.tail(n), p.angular, w);
  const double th = xr[0], c0 = cos(th), s0 = sin(th);
  Vector2d r = p.com + t * p.com_velocity, v = p.com_velocity;
  for (int j = 0; j < nb; ++j) {
    const Vector2d& o = m.base_offset[j];
    const double cj = c0 * w.c[j] - s0 * w.s[j], sj = s0 * w.c[j] + c0 * w.s[j];
    const Vector2d ro(cj * o.x() - sj * o.y(), sj * o.x() + cj * o.y());
    r += ro;
    v += (omega + w.sigma[j]) * Vector2d(-ro.y(), ro.x());
  }
  State x;
  x.q.resize(3 + n);
  x.v.resize(3 + n);
  x.q << r, th, xr.segment(1, n);
  x.v << v, omega, xr.tail(n);
  return x;
}

Vector2d endEffectorAboutCentreOfMass(const BarycentricModel& m, const VectorXd& xr) {
  Vector2d p = Vector2d::Zero();
  double phi = xr[0];
  for (int j = 0; j <= m.joints; ++j) {
    if (j > 0) phi += xr[j];
    const double c = cos(phi), s = sin(phi);
    const Vector2d& e = m.ee_offset[j];
    p += Vector2d(c * e.x() - s * e.y(), s * e.x() + c * e.y());
  }
  return p;
}

VectorXd reducedDerivative(const BarycentricModel& m, const VectorXd& xr, const VectorXd& u, double L) {
  const int n = m.joints;
  detail::ReducedWork<double> w;
  VectorXd dx(2 * n + 1);
  Eigen::Ref<VectorXd> ddtheta = dx.tail(n);
  dx[0] = detail::reducedField(m, xr.segment(1, n), xr.tail(n), u, L, ddtheta, w);
  dx.segment(1, n) = xr.tail(n);
  return dx;
}

// ---------------------------------------------------------------------------------------

namespace {

/// The stepper for one derivative width K (directions θ, θ̇, u: 3n ≤ K, else in chunks).
class StepperBase {
 public:
  virtual ~StepperBase() = default;
  virtual void step(const BarycentricModel& m, double L, double h, int substeps, const VectorXd& x, const VectorXd& u,
                    VectorXd& next, MatrixXd* Fx, MatrixXd* Fu) = 0;
  virtual void output(const BarycentricModel& m, double L, const VectorXd& x, VectorXd& y, MatrixXd& Jy) = 0;
  /// step() with the sensitivities and output() at x, sharing the first stage's work.
  virtual void stepWithOutput(const BarycentricModel& m, double L, double h, int substeps, const VectorXd& x,
                              const VectorXd& u, VectorXd& next, MatrixXd& Fx, MatrixXd& Fu, VectorXd& y,
                              MatrixXd& Jy) = 0;
};

/// The outputs' rows other than r_ee, v_ee and ω_s: Θ_s, θ̇, θ (exact, linear).
inline void linearOutputs(int n, const VectorXd& x, VectorXd& y, MatrixXd& Jy) {
  y[4] = x[0];
  Jy(4, 0) = 1.0;
  for (int i = 0; i < n; ++i) {
    y[6 + i] = x[1 + n + i];
    Jy(6 + i, 1 + n + i) = 1.0;
    y[6 + n + i] = x[1 + i];
    Jy(6 + n + i, 1 + i) = 1.0;
  }
}

/// Writes r_ee, v_ee (rotated by Θ_s) and ω_s with their derivatives in directions
/// base … base + K − 1 of (θ, θ̇) (directions beyond 2n are ignored).
template <typename D>
void curvedOutputs(int n, double th, const D* pos, const D* vel, const D& omega, int base, int K, VectorXd& y,
                   MatrixXd& Jy) {
  const double c0 = cos(th), s0 = sin(th);
  // Rotate by Θ_s; ∂/∂Θ_s of a rotated vector is k × it.
  const D px = c0 * pos[0] - s0 * pos[1], py = s0 * pos[0] + c0 * pos[1];
  const D vx = c0 * vel[0] - s0 * vel[1], vy = s0 * vel[0] + c0 * vel[1];
  const D* rows[5] = {&px, &py, &vx, &vy, &omega};
  for (int r = 0; r < 5; ++r) {
    const int row = r < 4 ? r : 5;
    y[row] = rows[r]->val;
    for (int d = 0; d < K && base + d < 2 * n; ++d) Jy(row, 1 + base + d) = rows[r]->der[d];
  }
  Jy(0, 0) = -py.val;
  Jy(1, 0) = px.val;
  Jy(2, 0) = -vy.val;
  Jy(3, 0) = vx.val;
}

template <int K>
class Stepper final : public StepperBase {
 public:
  using D = ad::Dual<K>;

  void step(const BarycentricModel& m, double L, double h, int substeps, const VectorXd& x, const VectorXd& u,
            VectorXd& next, MatrixXd* Fx, MatrixXd* Fu) override {
    run(m, L, h, substeps, x, u, next, Fx, Fu, nullptr, nullptr);
  }

  void stepWithOutput(const BarycentricModel& m, double L, double h, int substeps, const VectorXd& x,
                      const VectorXd& u, VectorXd& next, MatrixXd& Fx, MatrixXd& Fu, VectorXd& y,
                      MatrixXd& Jy) override {
    run(m, L, h, substeps, x, u, next, &Fx, &Fu, &y, &Jy);
  }

  void output(const BarycentricModel& m, double L, const VectorXd& x, VectorXd& y, MatrixXd& Jy) override {
    const int n = m.joints, nstate = 2 * n;  // directions θ, θ̇
    Jy.setZero();
    for (int base = 0; base < nstate; base += K) {
      std::array<D, detail::kMaxBodies> theta, dtheta;
      for (int i = 0; i < n; ++i) {
        theta[i] = D(x[1 + i]);
        dtheta[i] = D(x[1 + n + i]);
      }
      for (int d = 0; d < K && base + d < nstate; ++d) {
        const int dir = base + d;
        if (dir < n) theta[dir].der[d] = 1.0;
        else dtheta[dir - n].der[d] = 1.0;
      }
      detail::ReducedWork<D>& w = dual_.w;
      detail::relativeAngles(n, theta, w);
      detail::inertiaTerms(m, w);
      const D omega = detail::baseRate(m, dtheta, L, w);
      D pos[2], vel[2];
      detail::endEffectorInBaseFrame(m, omega, w, pos, vel);
      curvedOutputs(n, x[0], pos, vel, omega, base, K, y, Jy);
    }
    linearOutputs(n, x, y, Jy);
  }

 private:
  void run(const BarycentricModel& m, double L, double h, int substeps, const VectorXd& x, const VectorXd& u,
           VectorXd& next, MatrixXd* Fx, MatrixXd* Fu, VectorXd* y, MatrixXd* Jy) {
    const int n = m.joints, nx = 2 * n + 1, ndir = 3 * n;
    if (!Fx && !Fu) {
      std::array<double, detail::kMaxBodies> tau;
      for (int i = 0; i < n; ++i) tau[i] = u[i];
      std::array<double, 2 * detail::kMaxBodies> xv;
      for (int i = 0; i < nx; ++i) xv[i] = x[i];
      plain_.interval(m, xv, tau.data(), L, h, substeps);
      for (int i = 0; i < nx; ++i) next[i] = xv[i];
      return;
    }
    if (Fx) {
      Fx->setZero();
      (*Fx)(0, 0) = 1.0;  // Θ_s enters nothing but itself
    }
    if (Jy) Jy->setZero();
    for (int base = 0; base < ndir; base += K) {
      // Directions: θ_i → i, θ̇_i → n + i, u_i → 2n + i (Θ_s has none).
      for (int i = 0; i < nx; ++i) xd_[i] = D(x[i]);
      for (int i = 0; i < n; ++i) ud_[i] = D(u[i]);
      for (int d = 0; d < K && base + d < ndir; ++d) {
        const int dir = base + d;
        if (dir < 2 * n) xd_[1 + dir].der[d] = 1.0;
        else ud_[dir - 2 * n].der[d] = 1.0;
      }
      dual_.interval(m, xd_, ud_.data(), L, h, substeps, y != nullptr);
      if (y) curvedOutputs(n, x[0], dual_.ee_pos, dual_.ee_vel, dual_.omega0, base, K, *y, *Jy);
      for (int r = 0; r < nx; ++r) {
        next[r] = xd_[r].val;
        for (int d = 0; d < K && base + d < ndir; ++d) {
          const int dir = base + d;
          if (dir < 2 * n) {
            if (Fx) (*Fx)(r, 1 + dir) = xd_[r].der[d];
          } else if (Fu) {
            (*Fu)(r, dir - 2 * n) = xd_[r].der[d];
          }
        }
      }
    }
    if (y) linearOutputs(n, x, *y, *Jy);
  }

  detail::ReducedRk4<D> dual_;
  detail::ReducedRk4<double> plain_;
  std::array<D, 2 * detail::kMaxBodies> xd_;
  std::array<D, detail::kMaxBodies> ud_;
};

std::unique_ptr<StepperBase> makeStepper(int joints) {
  // The smallest width that covers (θ, θ̇, u) in one pass, else passes of 24.
  switch (joints) {
    case 1: return std::make_unique<Stepper<3>>();
    case 2: return std::make_unique<Stepper<6>>();
    case 3: return std::make_unique<Stepper<9>>();
    case 4: return std::make_unique<Stepper<12>>();
    default: return std::make_unique<Stepper<24>>();
  }
}

}  // namespace

struct ReducedShootingModel::Impl {
  BarycentricModel model;
  double h;
  int substeps;
  double angular = 0;
  std::unique_ptr<StepperBase> stepper;
  Impl(const SystemParams& sys, double hh, int ss)
      : model(sys), h(hh), substeps(std::max(1, ss)), stepper(makeStepper(sys.joints())) {}
};

ReducedShootingModel::ReducedShootingModel(const SystemParams& sys, double interval, int substeps)
    : impl_(new Impl(sys, interval, substeps)) {}
ReducedShootingModel::~ReducedShootingModel() = default;
int ReducedShootingModel::nx() const { return 2 * impl_->model.joints + 1; }
int ReducedShootingModel::nu() const { return impl_->model.joints; }
int ReducedShootingModel::ny() const { return 6 + 2 * impl_->model.joints; }
void ReducedShootingModel::setAngularMomentum(double L) { impl_->angular = L; }
const BarycentricModel& ReducedShootingModel::barycentric() const { return impl_->model; }

void ReducedShootingModel::step(const VectorXd& x, const VectorXd& u, VectorXd& next, MatrixXd* Fx, MatrixXd* Fu) {
  const int nx = this->nx(), nu = this->nu();
  if (next.size() != nx) next.resize(nx);
  if (Fx && (Fx->rows() != nx || Fx->cols() != nx)) Fx->resize(nx, nx);
  if (Fu && (Fu->rows() != nx || Fu->cols() != nu)) Fu->resize(nx, nu);
  impl_->stepper->step(impl_->model, impl_->angular, impl_->h, impl_->substeps, x, u, next, Fx, Fu);
}

void ReducedShootingModel::stepWithOutput(const VectorXd& x, const VectorXd& u, VectorXd& next, MatrixXd& Fx,
                                          MatrixXd& Fu, VectorXd& y, MatrixXd& Jy) {
  const int nx = this->nx(), nu = this->nu(), ny = this->ny();
  if (next.size() != nx) next.resize(nx);
  if (Fx.rows() != nx || Fx.cols() != nx) Fx.resize(nx, nx);
  if (Fu.rows() != nx || Fu.cols() != nu) Fu.resize(nx, nu);
  if (y.size() != ny) y.resize(ny);
  if (Jy.rows() != ny || Jy.cols() != nx) Jy.resize(ny, nx);
  impl_->stepper->stepWithOutput(impl_->model, impl_->angular, impl_->h, impl_->substeps, x, u, next, Fx, Fu, y, Jy);
}

void ReducedShootingModel::output(const VectorXd& x, VectorXd& y, MatrixXd& Jy) {
  const int nx = this->nx(), ny = this->ny();
  if (y.size() != ny) y.resize(ny);
  if (Jy.rows() != ny || Jy.cols() != nx) Jy.resize(ny, nx);
  impl_->stepper->output(impl_->model, impl_->angular, x, y, Jy);
}

}  // namespace spacearm
