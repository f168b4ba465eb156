#include <spacearm/ad.hpp>
#include <Eigen/Geometry>
#include <spacearm/nmpc.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/spatial_impl.hpp>
#include <spacearm/spatial_nmpc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace spacearm {

namespace sd = spatial_detail;

namespace {

constexpr int kChunk = 8;  ///< derivative directions per forward-AD pass
using Dual = ad::Dual<kChunk>;

/// The RK4 stages' storage for one scalar type, reused from call to call.
template <class S>
struct Stages {
  sd::Vec<S> q0, v0, qs, vs, a1, a2, a3, a4, k1, k2, k3, k4;
};

/// `substeps` RK4 steps of h with u held, the quaternion scaled back to unit length after
/// each, as spatialRk4Step does.
template <class S>
void integrate(const SpatialSystem& sys, sd::Workspace<S>& ws, Stages<S>& b, sd::Vec<S>& q, sd::Vec<S>& v,
               const sd::Vec<S>& u, double h, int substeps) {
  const int n = sys.joints(), nq = sys.configurations(), nv = sys.dofs();
  for (sd::Vec<S>* p : {&b.k1, &b.k2, &b.k3, &b.k4}) p->resize(nq);
  for (sd::Vec<S>* p : {&b.a1, &b.a2, &b.a3, &b.a4}) p->resize(nv);
  for (int s = 0; s < substeps; ++s) {
    b.q0 = q;
    b.v0 = v;
    sd::forwardDynamics(sys, ws, b.q0, b.v0, u, b.a1);
    sd::configurationRate(n, b.q0, b.v0, b.k1);
    b.qs = b.q0 + (0.5 * h) * b.k1;
    b.vs = b.v0 + (0.5 * h) * b.a1;
    sd::forwardDynamics(sys, ws, b.qs, b.vs, u, b.a2);
    sd::configurationRate(n, b.qs, b.vs, b.k2);
    b.qs = b.q0 + (0.5 * h) * b.k2;
    b.vs = b.v0 + (0.5 * h) * b.a2;
    sd::forwardDynamics(sys, ws, b.qs, b.vs, u, b.a3);
    sd::configurationRate(n, b.qs, b.vs, b.k3);
    b.qs = b.q0 + h * b.k3;
    b.vs = b.v0 + h * b.a3;
    sd::forwardDynamics(sys, ws, b.qs, b.vs, u, b.a4);
    sd::configurationRate(n, b.qs, b.vs, b.k4);
    q = b.q0 + (h / 6.0) * (b.k1 + 2.0 * b.k2 + 2.0 * b.k3 + b.k4);
    v = b.v0 + (h / 6.0) * (b.a1 + 2.0 * b.a2 + 2.0 * b.a3 + b.a4);
    using std::sqrt;
    const S norm = sqrt(q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6]);
    for (int k = 3; k < 7; ++k) q[k] = q[k] / norm;
  }
}

/// The end effector's position and velocity in the world frame: the links' angular
/// velocities and origins' velocities outwards from the satellite's.
template <class S>
void endEffectorOf(const SpatialSystem& sys, const sd::Vec<S>& q, const sd::Vec<S>& v, sd::Poses<S>& poses,
                   sd::V3<S>& position, sd::V3<S>& velocity) {
  sd::worldPoses(sys, q, poses);
  const int n = sys.joints();
  position = poses.p[n] + poses.R[n] * sys.ee.template cast<S>();
  sd::V3<S> w = poses.R[0] * sd::V3<S>(v[3], v[4], v[5]);  // ω of the satellite, world frame
  sd::V3<S> origin_velocity(v[0], v[1], v[2]);
  for (int b = 1; b <= n; ++b) {
    origin_velocity += w.cross(poses.p[b] - poses.p[b - 1]);
    w += (poses.R[b] * sys.links[b - 1].joint_axis.template cast<S>()) * v[5 + b];
  }
  velocity = origin_velocity + w.cross(position - poses.p[n]);
}

}  // namespace

struct SpatialShootingModel::Impl {
  SpatialSystem sys;
  double h;
  int substeps;
  sd::Workspace<double> ws;
  sd::Workspace<Dual> ws_dual;
  Stages<double> stages;
  Stages<Dual> stages_dual;
  sd::Poses<double> poses;
  sd::Poses<Dual> poses_dual;
  sd::Vec<Dual> q, v, u;
};

SpatialShootingModel::SpatialShootingModel(const SpatialSystem& sys, double interval, int substeps)
    : impl_(new Impl{sys, interval / substeps, substeps, sd::Workspace<double>(sys), sd::Workspace<Dual>(sys), {}, {}, {}, {}, {}, {}, {}}) {}
SpatialShootingModel::~SpatialShootingModel() = default;
int SpatialShootingModel::nx() const { return impl_->sys.configurations() + impl_->sys.dofs(); }
int SpatialShootingModel::nu() const { return impl_->sys.joints(); }
int SpatialShootingModel::ny() const { return 6 + 2 * impl_->sys.joints(); }

void SpatialShootingModel::step(const VectorXd& x, const VectorXd& u, VectorXd& next, MatrixXd* Fx, MatrixXd* Fu) {
  Impl& m = *impl_;
  const int nq = m.sys.configurations(), nv = m.sys.dofs(), nx = nq + nv, nu = m.sys.joints();
  next.resize(nx);
  if (!Fx && !Fu) {
    VectorXd q = x.head(nq), v = x.tail(nv);
    integrate(m.sys, m.ws, m.stages, q, v, VectorXd(u), m.h, m.substeps);
    next << q, v;
    return;
  }
  // Forward AD in chunks of kChunk of the nx + nu inputs.
  if (Fx) Fx->resize(nx, nx);
  if (Fu) Fu->resize(nx, nu);
  const int inputs = nx + nu;
  for (int base = 0; base < inputs; base += kChunk) {
    auto seed = [&](int i, double value) {
      Dual d(value);
      if (i >= base && i < base + kChunk) d.der[i - base] = 1.0;
      return d;
    };
    m.q.resize(nq);
    m.v.resize(nv);
    m.u.resize(nu);
    for (int i = 0; i < nq; ++i) m.q[i] = seed(i, x[i]);
    for (int i = 0; i < nv; ++i) m.v[i] = seed(nq + i, x[nq + i]);
    for (int i = 0; i < nu; ++i) m.u[i] = seed(nx + i, u[i]);
    integrate(m.sys, m.ws_dual, m.stages_dual, m.q, m.v, m.u, m.h, m.substeps);
    const int cols = std::min(kChunk, inputs - base);
    for (int r = 0; r < nx; ++r) {
      const Dual& y = r < nq ? m.q[r] : m.v[r - nq];
      next[r] = y.val;
      for (int c = 0; c < cols; ++c) {
        const int col = base + c;
        if (col < nx) {
          if (Fx) (*Fx)(r, col) = y.der[c];
        } else if (Fu) {
          (*Fu)(r, col - nx) = y.der[c];
        }
      }
    }
  }
}

void SpatialShootingModel::output(const VectorXd& x, VectorXd& y, MatrixXd& Jy) {
  Impl& m = *impl_;
  const int n = m.sys.joints(), nq = m.sys.configurations(), nv = m.sys.dofs(), nx = nq + nv;
  y.resize(6 + 2 * n);
  Jy = MatrixXd::Zero(6 + 2 * n, nx);
  // The joint rates and angles are states.
  y.segment(6, n) = x.segment(nq + 6, n);
  y.tail(n) = x.segment(7, n);
  for (int i = 0; i < n; ++i) {
    Jy(6 + i, nq + 6 + i) = 1.0;
    Jy(6 + n + i, 7 + i) = 1.0;
  }
  // The end effector's position and velocity, by forward AD in chunks of the states.
  m.q.resize(nq);
  m.v.resize(nv);
  sd::V3<Dual> position, velocity;
  for (int base = 0; base < nx; base += kChunk) {
    for (int i = 0; i < nx; ++i) {
      Dual d(x[i]);
      if (i >= base && i < base + kChunk) d.der[i - base] = 1.0;
      (i < nq ? m.q[i] : m.v[i - nq]) = d;
    }
    endEffectorOf(m.sys, m.q, m.v, m.poses_dual, position, velocity);
    const int cols = std::min(kChunk, nx - base);
    for (int r = 0; r < 3; ++r) {
      y[r] = position[r].val;
      y[3 + r] = velocity[r].val;
      for (int c = 0; c < cols; ++c) {
        Jy(r, base + c) = position[r].der[c];
        Jy(3 + r, base + c) = velocity[r].der[c];
      }
    }
  }
}

SpatialNmpcController::SpatialNmpcController(const SpatialSystem& model, const NmpcSettings& settings)
    : sys_(model), settings_(settings) {
  const NmpcSolverSpec& S = settings_.solver;
  const double interval = settings_.horizon / settings_.intervals;
  model_ = std::make_unique<SpatialShootingModel>(sys_, interval, S.substeps);
  if (S.method == "rti") {
    rti_ = std::make_unique<RtiSolver>();
    solver_ = makeSqpSolver();  // the first call converges from the cold start
  } else if (S.method == "sqp") {
    solver_ = makeSqpSolver();
  } else if (S.method == "ipopt") {
    solver_ = makeIpoptSolver(HessianKind::GaussNewton);
  } else {
    throw InputError("controller.solver.method: \"" + S.method + "\" is not one of ipopt, rti, sqp");
  }
  reset();
}

SpatialNmpcController::~SpatialNmpcController() = default;

void SpatialNmpcController::reset() {
  have_previous_ = false;
  previous_time_ = 0;
  u_applied_ = VectorXd::Zero(sys_.joints());
}

void SpatialNmpcController::buildProblem(double t, const SpatialControlInput& in) {
  const int N = settings_.intervals, n = sys_.joints(), ny = model_->ny();
  const double dt = settings_.horizon / N;
  const NmpcWeights& W = settings_.weights;
  const Vector3d w_ee(W.ee_position.x(), W.ee_position.y(), W.ee_position_z);
  const Vector3d w_ee_velocity(W.ee_velocity.x(), W.ee_velocity.y(), W.ee_velocity_z);
  OcpProblem& p = problem_;
  p.model = model_.get();
  p.N = N;
  p.y_ref.assign(N + 1, VectorXd::Zero(ny));
  p.wy.assign(N + 1, VectorXd::Zero(ny));
  p.u_ref.assign(N, VectorXd::Zero(n));
  for (int k = 1; k <= N; ++k) {
    const SpatialReferencePoint r = in.reference->at(t + k * dt);
    const double factor = k == N ? W.terminal : 1.0;
    VectorXd& yr = p.y_ref[k];
    VectorXd& w = p.wy[k];
    if (r.has_ee) {
      yr.head<3>() = r.p;
      yr.segment<3>(3) = r.v;
      w.head<3>() = w_ee * factor;
      w.segment<3>(3) = w_ee_velocity * factor;
    }
    w.segment(6, n).setConstant(W.joint_rates * factor);
    if (r.has_joints) {
      yr.segment(6, n) = r.dq;
      yr.tail(n) = r.q;
      // A joint-space reference is tracked in joint space with the position weight.
      if (!r.has_ee) w.tail(n).setConstant(w_ee.mean() * factor);
    }
  }
  p.wu = VectorXd::Constant(n, W.torques);
  p.wdu = VectorXd::Constant(n, W.torque_increments);
  p.wdu_first.resize(0);
  p.du_max.resize(0);
  p.du_max_first.resize(0);
  p.u_prev = u_applied_;
  p.u_max = sys_.torque_limit;
  p.u_min = -sys_.torque_limit;
}

ControlOutput SpatialNmpcController::compute(const SpatialControlInput& in) {
  const auto t_start = std::chrono::steady_clock::now();
  const int N = settings_.intervals;
  const double dt = settings_.horizon / N;
  VectorXd x0(model_->nx());
  x0 << in.state->q, in.state->v;
  const bool first = !have_previous_;
  buildProblem(in.t, in);
  OcpProblem& p = problem_;
  p.x0 = x0;
  OcpIterate& guess = guess_;
  if (have_previous_) {
    guess = previous_;
    shiftPlan(guess, std::max(0.0, (in.t - previous_time_) / dt), *model_);
    // The real-time iteration prepares on the predicted initial state and embeds the
    // measured one in its feedback; the converged solvers start from the measurement.
    if (!rti_) guess.s[0] = x0;
  } else {
    guess = OcpIterate{};
    guess.s.assign(N + 1, x0);
    guess.u = p.u_ref;
    VectorXd next;
    for (int k = 0; k < N; ++k) {
      model_->step(guess.s[k], guess.u[k], next, nullptr, nullptr);
      guess.s[k + 1] = next.allFinite() ? next : guess.s[k];
    }
  }
  for (int k = 0; k < N; ++k) guess.u[k] = guess.u[k].cwiseMax(p.u_min).cwiseMin(p.u_max);

  ControlOutput out;
  solveNmpcCall(rti_.get(), *solver_, first, p, guess, x0, nmpcBudget(settings_.solver, first), t_start, out, previous_);
  have_previous_ = true;
  previous_time_ = in.t;
  u_applied_ = previous_.u[0].cwiseMax(p.u_min).cwiseMin(p.u_max);
  out.torque = u_applied_;
  return out;
}

}  // namespace spacearm
