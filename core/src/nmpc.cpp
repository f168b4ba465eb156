#include <spacearm/ad2.hpp>
#include <spacearm/derivatives.hpp>
#include <spacearm/dynamics_impl.hpp>
#include <spacearm/nmpc.hpp>

#include <spacearm/scenario.hpp>
#include <spacearm/reduced_model.hpp>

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
using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }
}  // namespace

OcpBudget nmpcBudget(const NmpcSolverSpec& S, bool first) {
  OcpBudget budget;
  budget.max_iterations = S.max_iterations;
  budget.max_time_ms = S.max_time_ms;
  budget.tolerance = S.tolerance;
  budget.max_qp_iterations = S.qp_max_iterations;
  budget.enforce_time = S.budget == "wall_clock";
  if (first) {
    // The first solve starts cold, before the motion does (the system is at rest): it gets
    // ten times the iterations, as an initialisation solve would on board.
    budget.max_iterations *= 10;
    budget.max_time_ms *= 10;
  }
  return budget;
}

void solveNmpcCall(RtiSolver* rti, OcpSolver& solver, bool first, const OcpProblem& p, const OcpIterate& guess,
                   const VectorXd& x0, const OcpBudget& budget, std::chrono::steady_clock::time_point t_start,
                   ControlOutput& out, OcpIterate& plan) {
  OcpResult owned;
  const OcpResult* result = &owned;
  if (rti && !first) {
    // Real-time iteration: preparation on the shifted plan, then feedback on the state.
    const OcpStatus ps = rti->prepare(p, guess);
    out.prep_ms = msSince(t_start);
    const auto t_feedback = Clock::now();
    if (ps == OcpStatus::Solved) {
      result = &rti->feedback(p, x0, budget.max_qp_iterations);
    } else {
      owned.status = ps;
      owned.message = "preparation " + toString(ps);
    }
    out.feedback_ms = msSince(t_feedback);
  } else {
    // Ipopt and SQP solve every call; the real-time iteration's first call converges from
    // the cold start by SQP on the same QP.
    owned = solver.solve(p, guess, budget);
  }
  const OcpResult& res = *result;
  out.status = controlStatus(res.status);
  out.message = res.message;
  out.iterations = res.iterations;
  out.cost = res.cost;
  if (out.status != ControlStatus::Ok || res.solution.u.empty()) {
    // Never stop the run: apply the shifted previous plan (or the initial guess).
    if (out.status == ControlStatus::Ok) out.status = ControlStatus::SolverFailure;
    out.message += "; applied the shifted previous plan";
    plan = guess;
  } else {
    plan = res.solution;
  }
}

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

/// Shifts a solution forward by `intervals` shooting intervals (any non-negative real):
/// whole intervals move the nodes, the tail is extended by holding the last control and
/// integrating the model; a fraction interpolates the states between nodes (the controls
/// are piecewise constant, so the one in force at each new node is kept).
void shiftPlan(OcpIterate& it, double intervals, ShootingModel& model) {
  const int N = static_cast<int>(it.u.size()), nx = model.nx(), nu = model.nu();
  int whole = static_cast<int>(std::floor(intervals + 1e-9));
  double fraction = intervals - whole;
  if (fraction < 1e-9) fraction = 0;
  whole = std::min(whole, N + 1);
  thread_local VectorXd next;
  for (int s = 0; s < whole; ++s) {
    for (int k = 0; k < N; ++k) {
      it.s[k] = it.s[k + 1];
      if (k + 1 < N) it.u[k] = it.u[k + 1];
    }
    model.step(it.s[N - 1], it.u[N - 1], next, nullptr, nullptr);
    it.s[N] = next.allFinite() ? next : it.s[N - 1];
    if (it.has_multipliers) {
      const int blk = nx + nu;
      // Continuity multipliers (N·nx), then those of the torque steps' bounds ((N − 1)·nu).
      auto shiftBlock = [](auto block, int by) {
        const int size = static_cast<int>(block.size());
        if (size > by) block.head(size - by) = VectorXd(block.tail(size - by));
      };
      const int nl = static_cast<int>(it.lambda.size());
      shiftBlock(it.lambda.head(std::min(nl, N * nx)), nx);
      if (nl > N * nx) shiftBlock(it.lambda.tail(nl - N * nx), nu);
      const int nz = static_cast<int>(it.z_lower.size());
      it.z_lower.head(nz - blk) = VectorXd(it.z_lower.tail(nz - blk));
      it.z_upper.head(nz - blk) = VectorXd(it.z_upper.tail(nz - blk));
    }
  }
  if (fraction > 0) {
    model.step(it.s[N], it.u[N - 1], next, nullptr, nullptr);
    for (int k = 0; k < N; ++k) it.s[k] = (1 - fraction) * it.s[k] + fraction * it.s[k + 1];
    if (next.allFinite()) it.s[N] = (1 - fraction) * it.s[N] + fraction * next;
  }
}

/// The full model's RK4 buffers for the prediction across the actuation delay.
struct NmpcController::DelayPredictor {
  detail::Workspace<double> ws;
  detail::Rk4Buffers<double> b;
  detail::Vec<double> x;
  explicit DelayPredictor(const SystemParams& sys) : ws(sys.joints()), b(sys.dofs()), x(2 * sys.dofs()) {}
};

NmpcController::NmpcController(const SystemParams& model, const NmpcSettings& settings, bool use_feedforward)
    : sys_(model), settings_(settings), feedforward_(use_feedforward) {
  const NmpcWeights& w = settings.weights;
  const NmpcSolverSpec& S = settings.solver;
  const double interval = settings.horizon / settings.intervals;
  const bool reduced = S.prediction == "reduced";
  if (S.method != "ipopt" && S.method != "rti" && S.method != "sqp")
    throw InputError("controller.solver.method: expected one of \"ipopt\", \"rti\", \"sqp\", got \"" + S.method + "\"");
  if (S.threads != 1)
    throw InputError("controller.solver.threads: the planar NMPC linearises on one thread (its intervals take "
                     "microseconds), got " + std::to_string(S.threads));
  if (S.hessian == "exact" && (reduced || S.method != "ipopt"))
    throw InputError("controller.solver.hessian: \"exact\" needs method \"ipopt\" and prediction \"full\" "
                     "(second derivatives of the full model); use \"gauss_newton\"");
  if (reduced) {
    if (model.joints() > BarycentricModel::kMaxJoints)
      throw InputError("controller.solver.prediction: \"reduced\" takes at most " +
                       std::to_string(BarycentricModel::kMaxJoints) + " joints, got " + std::to_string(model.joints()) +
                       "; use \"full\"");
    auto m = std::make_unique<ReducedShootingModel>(model, interval, S.substeps);
    reduced_model_ = m.get();
    model_ = std::move(m);
  } else {
    model_ = std::make_unique<SatelliteShootingModel>(model, interval, S.substeps, w.ee_velocity.maxCoeff() > 0);
  }
  if (S.method == "rti") {
    rti_ = std::make_unique<RtiSolver>();
    solver_ = makeSqpSolver();  // the first call converges from the cold start
  } else if (S.method == "sqp") {
    solver_ = makeSqpSolver();
  } else if (S.hessian == "exact") {
    auto* m = static_cast<SatelliteShootingModel*>(model_.get());
    if (!m->supportsExactHessian())
      throw InputError("controller.solver.hessian: \"exact\" is available for up to two links (nx + nu <= 12), got " +
                       std::to_string(m->nx() + m->nu()) + "; use \"gauss_newton\"");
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
  sent_.clear();
}

State NmpcController::predictAcrossDelay(const State& measured, double t, double delay) {
  if (!delay_predictor_) delay_predictor_ = std::make_unique<DelayPredictor>(sys_);
  DelayPredictor& d = *delay_predictor_;
  const int nv = sys_.dofs(), n = sys_.joints();
  constexpr double eps = 1e-9;
  // RK4 steps no longer than the prediction model's own.
  const double max_step = settings_.horizon / settings_.intervals / settings_.solver.substeps;
  d.x << measured.q, measured.v;
  const VectorXd zero = VectorXd::Zero(n);
  for (double tau = t, end = t + delay; tau < end - eps;) {
    // The torque acting at tau: the last one sent at or before tau − delay.
    const VectorXd* u = &zero;
    double next = end;
    for (const auto& [sent_at, torque] : sent_) {
      if (sent_at + delay <= tau + eps) u = &torque;
      else next = std::min(next, sent_at + delay);
    }
    const double span = next - tau;
    const int steps = std::max(1, static_cast<int>(std::ceil(span / max_step - eps)));
    detail::rk4Interval(sys_, d.ws, d.b, d.x, *u, span, steps);
    tau = next;
  }
  State predicted = measured;
  predicted.q = d.x.head(nv);
  predicted.v = d.x.tail(nv);
  return predicted;
}

void NmpcController::takeMomenta(const State& measured, double t) {
  const ConservedMomenta m = conservedMomenta(sys_, measured);
  com_ = m.com;
  com_velocity_ = m.com_velocity;
  angular_momentum_ = m.angular;
  momenta_time_ = t;
}

VectorXd NmpcController::predictionState(const State& x) const {
  if (reduced_model_) return reducedState(x);
  VectorXd x0(2 * sys_.dofs());
  x0 << x.q, x.v;
  return x0;
}

OcpIterate NmpcController::initialGuess(const VectorXd& x0, const std::vector<VectorXd>& u_ref) {
  OcpIterate g;
  const int N = settings_.intervals;
  g.s.assign(N + 1, x0);
  g.u = u_ref;
  for (int k = 0; k < N; ++k) {
    VectorXd next;
    model_->step(g.s[k], g.u[k], next, nullptr, nullptr);
    g.s[k + 1] = next.allFinite() ? next : g.s[k];
  }
  return g;
}

void NmpcController::buildProblem(double t, const ControlInput& in, OcpProblem& p) {
  const int N = settings_.intervals, n = sys_.joints(), ny = model_->ny();
  const double dt = settings_.horizon / N;
  const NmpcWeights& W = settings_.weights;
  p.model = model_.get();
  p.N = N;
  p.y_ref.assign(N + 1, VectorXd::Zero(ny));
  p.wy.assign(N + 1, VectorXd::Zero(ny));
  p.u_ref.assign(N, VectorXd::Zero(n));
  for (int k = 0; k <= N; ++k) {
    const double tk = t + k * dt;
    const ReferencePoint r = in.reference ? in.reference->at(tk) : in.preview->at(std::min<size_t>(k, in.preview->size() - 1));
    if (k < N && feedforward_ && r.u_ff.size() == n) p.u_ref[k] = r.u_ff;
    if (k == 0) continue;
    VectorXd& yr = p.y_ref[k];
    VectorXd& w = p.wy[k];
    const double factor = k == N ? W.terminal : 1.0;
    if (r.has_ee) {
      yr.head<2>() = r.p;
      yr.segment<2>(2) = r.v;
      if (reduced_model_) {
        // The reduced outputs are about the centre of mass, which drifts at constant velocity.
        yr.head<2>() -= com_ + (tk - momenta_time_) * com_velocity_;
        yr.segment<2>(2) -= com_velocity_;
      }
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
  // The rate weight on (u_k − u_{k−1})/Δt_k: Δt_0 is the control period (the step of the
  // applied torque), the later ones the shooting interval.
  const double interval = settings_.horizon / settings_.intervals;
  p.wdu = VectorXd::Constant(n, W.torque_increments + W.torque_rate / (interval * interval));
  p.wdu_first = VectorXd::Constant(n, W.torque_increments + W.torque_rate / (in.control_period * in.control_period));
  p.u_prev = u_applied_;
  if (settings_.torque_rate_limit > 0) {
    // The rate limit bounds every torque step: the applied torque's over a control period,
    // the plan's over a shooting interval.
    p.du_max = VectorXd::Constant(n, settings_.torque_rate_limit * interval);
    p.du_max_first = VectorXd::Constant(n, settings_.torque_rate_limit * in.control_period);
  } else {
    p.du_max.resize(0);
    p.du_max_first.resize(0);
  }
  p.u_max = sys_.torque_limit;
  p.u_min = -sys_.torque_limit;
}

void NmpcController::warmGuess(double t, const VectorXd& x0, const OcpProblem& p, OcpIterate& guess) {
  if (have_previous_ && warm_start_) {
    guess = previous_;
    shiftPlan(guess, std::max(0.0, (t - previous_time_) / (settings_.horizon / settings_.intervals)), *model_);
    // The real-time iteration prepares on the predicted initial state and embeds the
    // measured one in its feedback; the converged solvers start from the measurement.
    if (!rti_) guess.s[0] = x0;
  } else {
    guess = initialGuess(x0, p.u_ref);
  }
  for (int k = 0; k < p.N; ++k) guess.u[k] = guess.u[k].cwiseMax(p.u_min).cwiseMin(p.u_max);
}

ControlOutput NmpcController::compute(const ControlInput& in) {
  const auto t_start = Clock::now();
  const int N = settings_.intervals;
  const double dt = settings_.horizon / N;
  const bool finite = in.state->q.allFinite() && in.state->v.allFinite();
  // With an actuation delay this call's torque acts from t + delay: the plan starts there,
  // from the state the torques already sent lead to.
  const double delay = settings_.solver.delay_compensation ? std::max(0.0, in.delay) : 0.0;
  const double t_plan = in.t + delay;
  const State predicted = delay > 0 && finite ? predictAcrossDelay(*in.state, in.t, delay) : State{};
  const State& measured = delay > 0 && finite ? predicted : *in.state;
  const VectorXd x0 = predictionState(measured);
  const bool first = !have_previous_;
  if (first) attitude_ref_ = measured.q[2];
  // Before the first plan the momenta come from this measurement; afterwards from the
  // previous one (a real-time iteration prepares before the state is known).
  if (reduced_model_ && first && finite) takeMomenta(measured, t_plan);
  if (reduced_model_) reduced_model_->setAngularMomentum(angular_momentum_);

  OcpProblem& p = problem_;
  buildProblem(t_plan, in, p);
  p.x0 = x0;
  // A non-finite measurement cannot seed the guess; the solver then refuses it.
  OcpIterate& guess = guess_;
  warmGuess(t_plan, finite ? x0 : (have_previous_ ? previous_.s[0] : x0), p, guess);

  const OcpBudget budget = nmpcBudget(settings_.solver, first);
  ControlOutput out;
  solveNmpcCall(rti_.get(), *solver_, first, p, guess, x0, budget, t_start, out, previous_);
  const OcpIterate* plan = &previous_;
  have_previous_ = true;
  previous_time_ = t_plan;
  out.torque = plan->u[0];
  if (p.hasIncrementBounds()) {
    // Held to the rate limit even when the shifted previous plan stands in for a failed
    // solve (a solved one is within it already).
    const VectorXd& b = p.incrementBound(0);
    out.torque = out.torque.cwiseMax(p.u_prev - b).cwiseMin(p.u_prev + b);
  }
  u_applied_ = out.torque.cwiseMax(p.u_min).cwiseMin(p.u_max);
  if (delay > 0) {
    sent_.emplace_back(in.t, u_applied_);
    // Keep the ones that still act within a delay from the next call on.
    while (sent_.size() > 1 && sent_[1].first + delay <= in.t + in.control_period + 1e-9) sent_.pop_front();
  }
  if (reduced_model_ && finite) takeMomenta(measured, t_plan);  // for the next preparation
  out.predicted_ee.reserve(N + 1);
  for (int k = 0; k <= N; ++k) {
    if (reduced_model_) {
      out.predicted_ee.push_back(endEffectorAboutCentreOfMass(reduced_model_->barycentric(), plan->s[k]) + com_ +
                                 (t_plan + k * dt - momenta_time_) * com_velocity_);
    } else {
      out.predicted_ee.push_back(endEffector(sys_, plan->s[k].head(sys_.dofs())));
    }
  }
  return out;
}

}  // namespace spacearm
