#include <spacearm/ad2.hpp>
#include <spacearm/derivatives.hpp>
#include <spacearm/dynamics_impl.hpp>
#include <spacearm/nmpc.hpp>

#include <chrono>
#include <cmath>

namespace spacearm {

// ---------------------------------------------------------------------------------------
// The shooting model of the satellite-manipulator.

using T2 = ad::Taylor2<SatelliteShootingModel::kMaxExactInputs>;

struct SatelliteShootingModel::Impl {
  SystemParams sys;
  double h;
  int substeps;
  Rk4Derivatives rk;
  bool need_velocity;
  detail::Workspace<ad::Dual<kAdChunk>> wsd;
  detail::Vec<ad::Dual<kAdChunk>> qd, vd;
  MatrixXd Jee;
  // Second order, built on first use of the exact Hessian.
  std::unique_ptr<detail::Workspace<T2>> ws2;
  std::unique_ptr<detail::Rk4Buffers<T2>> b2;
  detail::Vec<T2> x2, u2, q2, v2;
  Impl(const SystemParams& s, double hh, int ss, bool nv)
      : sys(s), h(hh), substeps(ss), rk(s, hh, ss), need_velocity(nv), wsd(s.joints()), qd(s.dofs()), vd(s.dofs()) {}
  void ensureSecondOrder() {
    if (ws2) return;
    ws2 = std::make_unique<detail::Workspace<T2>>(sys.joints());
    b2 = std::make_unique<detail::Rk4Buffers<T2>>(sys.dofs());
    x2.resize(2 * sys.dofs());
    u2.resize(sys.joints());
    q2.resize(sys.dofs());
    v2.resize(sys.dofs());
  }
};

SatelliteShootingModel::SatelliteShootingModel(const SystemParams& sys, double interval, int substeps,
                                               bool need_ee_velocity)
    : impl_(new Impl(sys, interval, substeps, need_ee_velocity)) {}
SatelliteShootingModel::~SatelliteShootingModel() = default;
int SatelliteShootingModel::nx() const { return 2 * impl_->sys.dofs(); }
int SatelliteShootingModel::nu() const { return impl_->sys.joints(); }
int SatelliteShootingModel::ny() const { return 6 + 2 * impl_->sys.joints(); }

void SatelliteShootingModel::step(const VectorXd& x, const VectorXd& u, VectorXd& next, MatrixXd* Fx, MatrixXd* Fu) {
  impl_->rk.compute(x, u, next, Fx, Fu);
}

void SatelliteShootingModel::output(const VectorXd& x, VectorXd& y, MatrixXd& Jy) {
  Impl& m = *impl_;
  const int nv = m.sys.dofs(), n = m.sys.joints(), nxx = 2 * nv;
  y.setZero(ny());
  Jy.setZero(ny(), nxx);
  const VectorXd q = x.head(nv);
  Vector2d ee;
  endEffectorJacobian(m.sys, q, ee, m.Jee);
  y.head<2>() = ee;
  Jy.topLeftCorner(2, nv) = m.Jee;
  if (m.need_velocity) {
    // v_ee(q, v) with its Jacobian over [q, v] by forward AD, in chunks.
    using D = ad::Dual<kAdChunk>;
    for (int base = 0; base < nxx; base += kAdChunk) {
      for (int i = 0; i < nv; ++i) {
        m.qd[i] = D(x[i]);
        m.vd[i] = D(x[nv + i]);
        if (i - base >= 0 && i - base < kAdChunk) m.qd[i].der[i - base] = 1.0;
        if (nv + i - base >= 0 && nv + i - base < kAdChunk) m.vd[i].der[nv + i - base] = 1.0;
      }
      const detail::V2<D> ve = detail::endEffectorVelocity(m.sys, m.wsd, m.qd, m.vd);
      for (int r = 0; r < 2; ++r) {
        y[2 + r] = ve[r].val;
        for (int d = 0; d < kAdChunk && base + d < nxx; ++d) Jy(2 + r, base + d) = ve[r].der[d];
      }
    }
  }
  y[4] = x[2];            // Θ_s
  Jy(4, 2) = 1.0;
  y[5] = x[nv + 2];       // ω_s
  Jy(5, nv + 2) = 1.0;
  for (int i = 0; i < n; ++i) {
    y[6 + i] = x[nv + 3 + i];  // θ̇_i
    Jy(6 + i, nv + 3 + i) = 1.0;
    y[6 + n + i] = x[3 + i];   // θ_i
    Jy(6 + n + i, 3 + i) = 1.0;
  }
}

void SatelliteShootingModel::stepCurvature(const VectorXd& x, const VectorXd& u, const VectorXd& lambda, MatrixXd& H) {
  Impl& m = *impl_;
  if (!supportsExactHessian()) throw std::invalid_argument("exact Hessian: expected nx + nu <= 12");
  m.ensureSecondOrder();
  const int nx = this->nx(), nu = this->nu();
  for (int i = 0; i < nx; ++i) m.x2[i] = T2::variable(x[i], i);
  for (int i = 0; i < nu; ++i) m.u2[i] = T2::variable(u[i], nx + i);
  detail::rk4Interval(m.sys, *m.ws2, *m.b2, m.x2, m.u2, m.h, m.substeps);
  Eigen::Matrix<double, kMaxExactInputs, kMaxExactInputs> acc;
  acc.setZero();
  for (int r = 0; r < nx; ++r) acc += lambda[r] * m.x2[r].H;
  H = acc.topLeftCorner(nx + nu, nx + nu);
}

void SatelliteShootingModel::outputCurvature(const VectorXd& x, const VectorXd& w, MatrixXd& H) {
  Impl& m = *impl_;
  if (!supportsExactHessian()) throw std::invalid_argument("exact Hessian: expected nx + nu <= 12");
  m.ensureSecondOrder();
  const int nv = m.sys.dofs(), nx = this->nx();
  for (int i = 0; i < nv; ++i) {
    m.q2[i] = T2::variable(x[i], i);
    m.v2[i] = T2::variable(x[nv + i], nv + i);
  }
  const detail::V2<T2> ve = detail::endEffectorVelocity(m.sys, *m.ws2, m.q2, m.v2);  // also fills the frames
  const detail::V2<T2>& ee = m.ws2->fr.ee;
  Eigen::Matrix<double, kMaxExactInputs, kMaxExactInputs> acc = w[0] * ee[0].H + w[1] * ee[1].H;
  if (m.need_velocity) acc += w[2] * ve[0].H + w[3] * ve[1].H;
  H = acc.topLeftCorner(nx, nx);
}

// ---------------------------------------------------------------------------------------
// The controller.

namespace {
ControlStatus controlStatus(OcpStatus s) {
  switch (s) {
    case OcpStatus::Solved:
    case OcpStatus::Acceptable: return ControlStatus::Ok;
    case OcpStatus::IterationLimit: return ControlStatus::IterationLimit;
    case OcpStatus::TimeLimit: return ControlStatus::TimeLimit;
    case OcpStatus::NonFinite: return ControlStatus::NonFinite;
    case OcpStatus::Failed: return ControlStatus::SolverFailure;
  }
  return ControlStatus::SolverFailure;
}

/// Shifts a solution by m intervals: the states and controls move forward, the tail is
/// extended by holding the last control and integrating the model.
void shift(OcpIterate& it, int m, ShootingModel& model) {
  const int N = static_cast<int>(it.u.size()), nx = model.nx(), nu = model.nu();
  for (int s = 0; s < m; ++s) {
    for (int k = 0; k < N; ++k) {
      it.s[k] = it.s[k + 1];
      if (k + 1 < N) it.u[k] = it.u[k + 1];
    }
    VectorXd next;
    model.step(it.s[N - 1], it.u[N - 1], next, nullptr, nullptr);
    it.s[N] = next.allFinite() ? next : it.s[N - 1];
    if (it.has_multipliers) {
      const int blk = nx + nu;
      const int nl = static_cast<int>(it.lambda.size());
      it.lambda.head(nl - nx) = VectorXd(it.lambda.tail(nl - nx));
      const int nz = static_cast<int>(it.z_lower.size());
      it.z_lower.head(nz - blk) = VectorXd(it.z_lower.tail(nz - blk));
      it.z_upper.head(nz - blk) = VectorXd(it.z_upper.tail(nz - blk));
    }
  }
}
}  // namespace

NmpcController::NmpcController(const SystemParams& model, const ControllerSpec& spec, bool use_feedforward)
    : sys_(model), spec_(spec), feedforward_(use_feedforward) {
  const NmpcWeights& w = spec.weights;
  const bool need_velocity = w.ee_velocity.maxCoeff() > 0;
  model_ = std::make_unique<SatelliteShootingModel>(model, spec.horizon / spec.intervals, spec.solver.substeps,
                                                    need_velocity);
  if (spec.solver.hessian == "exact") {
    if (!model_->supportsExactHessian())
      throw InputError("controller.solver.hessian: \"exact\" is available for up to two links (nx + nu <= 12), got " +
                       std::to_string(model_->nx() + model_->nu()) + "; use \"gauss_newton\"");
    SatelliteShootingModel* m = model_.get();
    solver_ = makeIpoptSolver(
        HessianKind::Exact,
        [m](const VectorXd& x, const VectorXd& u, const VectorXd& l, MatrixXd& H) { m->stepCurvature(x, u, l, H); },
        [m](const VectorXd& x, const VectorXd& w, MatrixXd& H) { m->outputCurvature(x, w, H); });
  } else {
    solver_ = makeIpoptSolver(HessianKind::GaussNewton);
  }
  reset();
}

NmpcController::~NmpcController() = default;

void NmpcController::reset() {
  have_previous_ = false;
  previous_ = OcpIterate{};
  u_applied_ = VectorXd::Zero(sys_.joints());
}

OcpIterate NmpcController::initialGuess(const VectorXd& x0, const std::vector<VectorXd>& u_ref) {
  OcpIterate g;
  const int N = spec_.intervals;
  g.s.assign(N + 1, x0);
  g.u = u_ref;
  for (int k = 0; k < N; ++k) {
    VectorXd next;
    model_->step(g.s[k], g.u[k], next, nullptr, nullptr);
    g.s[k + 1] = next.allFinite() ? next : g.s[k];
  }
  return g;
}

ControlOutput NmpcController::compute(const ControlInput& in) {
  const int N = spec_.intervals, n = sys_.joints(), nv = sys_.dofs(), ny = model_->ny();
  const double dt = spec_.horizon / N;
  const NmpcWeights& W = spec_.weights;
  VectorXd x0(2 * nv);
  x0 << in.state->q, in.state->v;
  if (!have_previous_) attitude_ref_ = in.state->q[2];

  OcpProblem p;
  p.model = model_.get();
  p.N = N;
  p.x0 = x0;
  p.y_ref.assign(N + 1, VectorXd::Zero(ny));
  p.wy.assign(N + 1, VectorXd::Zero(ny));
  p.u_ref.assign(N, VectorXd::Zero(n));
  for (int k = 0; k <= N; ++k) {
    const double tk = in.t + k * dt;
    const ReferencePoint r = in.reference ? in.reference->at(tk) : in.preview->at(std::min<size_t>(k, in.preview->size() - 1));
    if (k < N && feedforward_ && r.u_ff.size() == n) p.u_ref[k] = r.u_ff;
    if (k == 0) continue;
    VectorXd& yr = p.y_ref[k];
    VectorXd& w = p.wy[k];
    const double factor = k == N ? W.terminal : 1.0;
    if (r.has_ee) {
      yr.head<2>() = r.p;
      yr.segment<2>(2) = r.v;
      w.head<2>() = W.ee_position * factor;
      w.segment<2>(2) = W.ee_velocity * factor;
    }
    yr[4] = attitude_ref_;
    w[4] = W.base_attitude * factor;
    w[5] = W.base_rate * factor;
    w.segment(6, n).setConstant(W.joint_rates * factor);
    if (r.has_joints) {
      yr.segment(6, n) = r.dq;
      yr.segment(6 + n, n) = r.q;
      // A joint-space reference is tracked in joint space with the position weight.
      if (!r.has_ee) w.segment(6 + n, n).setConstant(W.ee_position.mean() * factor);
    }
  }
  p.wu = VectorXd::Constant(n, W.torques);
  p.wdu = VectorXd::Constant(n, W.torque_increments);
  p.u_prev = u_applied_;
  p.u_max = sys_.torque_limit;
  p.u_min = -sys_.torque_limit;

  OcpIterate guess;
  if (have_previous_ && warm_start_) {
    guess = previous_;
    const int m = std::max(0, static_cast<int>(std::lround((in.t - previous_time_) / dt)));
    shift(guess, m, *model_);
    guess.s[0] = x0;
  } else {
    guess = initialGuess(x0, p.u_ref);
  }
  for (int k = 0; k < N; ++k) guess.u[k] = guess.u[k].cwiseMax(p.u_min).cwiseMin(p.u_max);

  OcpBudget budget;
  budget.max_iterations = spec_.solver.max_iterations;
  budget.max_time_ms = spec_.solver.max_time_ms;
  budget.tolerance = spec_.solver.tolerance;
  if (!have_previous_) {
    // The first solve starts cold, before the motion does (the system is at rest): it gets
    // ten times the budget, as an initialisation solve would on board.
    budget.max_iterations *= 10;
    budget.max_time_ms *= 10;
  }
  const OcpResult res = solver_->solve(p, guess, budget);

  ControlOutput out;
  out.status = controlStatus(res.status);
  out.message = res.message;
  out.iterations = res.iterations;
  out.cost = res.cost;
  const OcpIterate* plan = &res.solution;
  if (out.status != ControlStatus::Ok) {
    // Never stop the run: apply the shifted previous plan (or the initial guess).
    out.message += "; applied the shifted previous plan";
    previous_ = guess;
    previous_.has_multipliers = guess.has_multipliers;
    plan = &previous_;
  } else {
    previous_ = res.solution;
  }
  have_previous_ = true;
  previous_time_ = in.t;
  out.torque = plan->u[0];
  u_applied_ = out.torque.cwiseMax(p.u_min).cwiseMin(p.u_max);
  out.predicted_ee.reserve(N + 1);
  for (int k = 0; k <= N; ++k) {
    out.predicted_ee.push_back(endEffector(sys_, plan->s[k].head(nv)));
    out.predicted_states.push_back(State{plan->s[k].head(nv), plan->s[k].tail(nv)});
  }
  return out;
}

}  // namespace spacearm
