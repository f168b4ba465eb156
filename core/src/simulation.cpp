#include <spacearm/files.hpp>
#include <spacearm/reach.hpp>
#include <spacearm/simulation.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <fstream>
#include <sstream>

#include <Eigen/Eigenvalues>

namespace spacearm {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

void rk4Step(ForwardDynamics& dyn, State& x, const VectorXd& u, double h, const Wrench& w) {
  thread_local VectorXd q, v, a1, a2, a3, a4, v2, v3, v4;
  const VectorXd& q0 = x.q;
  const VectorXd& v0 = x.v;
  dyn.compute(q0, v0, u, a1, w);
  q = q0 + 0.5 * h * v0;
  v2 = v0 + 0.5 * h * a1;
  dyn.compute(q, v2, u, a2, w);
  q = q0 + 0.5 * h * v2;
  v3 = v0 + 0.5 * h * a2;
  dyn.compute(q, v3, u, a3, w);
  q = q0 + h * v3;
  v4 = v0 + h * a3;
  dyn.compute(q, v4, u, a4, w);
  x.q += (h / 6.0) * (v0 + 2.0 * v2 + 2.0 * v3 + v4);
  x.v += (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
}

Simulation::Simulation(const Scenario& s) : scenario_(requirePlanar(s)), plant_(s.plantSystem()) {
  controller_ = makeController(scenario_);
  init();
}

Simulation::Simulation(const Scenario& s, std::unique_ptr<Controller> controller)
    : scenario_(requirePlanar(s)), controller_(std::move(controller)), plant_(s.plantSystem()) {
  init();
}

Simulation::~Simulation() = default;

void Simulation::init() {
  const SimulationSpec& sim = scenario_.simulation;
  reference_ = makeReference(scenario_);
  const Momentum p0 = momentum(scenario_.system, scenario_.initial.q, scenario_.initial.v);
  if (p0.linear.norm() > 1e-12 || std::abs(p0.angular) > 1e-12) {
    warnings_.push_back("the initial momentum is not zero: the reachable set about a fixed centre of mass does not apply");
  } else {
    const Reach reach = computeReach(scenario_.system, scenario_.initial.q);
    if (auto v = firstReachViolation(reach, *reference_)) {
      std::ostringstream os;
      os << std::fixed << std::setprecision(3) << "reference: leaves the reachable set at t = " << v->t << " s, point ("
         << v->point.x() << ", " << v->point.y() << ") m is " << v->distance
         << " m from the system's centre of mass (reach " << reach.r_min << " to " << reach.r_max << " m)";
      if (!sim.allow_unreachable) throw InputError(os.str() + "; set simulation.allow_unreachable to run it anyway");
      warnings_.push_back(os.str());
    }
  }
  // A reference the free-floating arm can only follow through a near-singular configuration:
  // said before the run (the inverse-Jacobian controllers then move by damped least squares).
  if (auto m = sim.singularity_warning > 0 ? dynamicSingularityMargin(scenario_.system, scenario_.initial.q, *reference_)
                                            : std::nullopt;
      m && m->sigma_min < sim.singularity_warning) {
    std::ostringstream os;
    os << std::setprecision(3) << "reference: passes near a dynamic singularity: σ_min(J*) = " << m->sigma_min
       << " m/rad at t = " << std::fixed << std::setprecision(2) << m->t << " s (joints";
    for (int i = 0; i < scenario_.system.joints(); ++i) os << " " << m->q[3 + i];
    os << " rad) in a zero-momentum motion along the reference";
    warnings_.push_back(os.str());
  }
  // Corners: the reference's key times after its start, up to the end of its motion (the
  // hold that follows changes nothing).
  corners_.clear();
  const double motion_end = reference_->duration() - scenario_.reference.hold;
  for (double t : reference_->keyTimes())
    if (t > 1e-9 && t <= motion_end + 1e-9) corners_.push_back(t);
  x_ = scenario_.initial;
  t_ = 0;
  k_ = 0;
  period_ = controller_->period() > 0 ? controller_->period() : sim.control_period;
  const double ratio = period_ / sim.step;
  if (ratio < 1 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-6)
    throw InputError("the controller's period (" + std::to_string(period_) +
                     " s) must be a whole multiple of simulation.step (" + std::to_string(sim.step) + " s)");
  if (std::abs(period_ - sim.control_period) > 1e-12) {
    std::ostringstream os;
    os << controller_->name() << " runs every " << period_ << " s (its own period), not every simulation.control_period = "
       << sim.control_period << " s";
    warnings_.push_back(os.str());
  }
  substeps_ = std::max(1, static_cast<int>(std::lround(period_ / sim.step)));
  // The delay must fall on a plant step: torques only change between steps.
  const double h = period_ / substeps_;
  delay_ = sim.delayFor(period_);
  const double delay_in_steps = delay_ / h;
  if (!std::isfinite(delay_) || delay_ < 0 || std::abs(delay_in_steps - std::round(delay_in_steps)) > 1e-6) {
    std::ostringstream os;
    os << "simulation.delay: expected a non-negative whole multiple of the plant step (" << h << " s), got " << delay_
       << " s";
    throw InputError(os.str());
  }
  delay_steps_ = static_cast<int>(std::lround(delay_in_steps));
  in_flight_.clear();
  acting_ = VectorXd::Zero(scenario_.system.joints());
  actuator_ = acting_;
  // Every control instant is recorded (some hundred bytes each): a run is held to 1e7 of
  // them, and the count must fit before it is converted.
  constexpr double kMaxControlSteps = 1e7;
  const double steps = std::ceil(sim.duration / period_ - 1e-9);
  if (!(steps <= kMaxControlSteps)) {
    std::ostringstream os;
    os << "simulation.duration: " << sim.duration << " s is " << steps << " control periods of " << period_
       << " s; a run records at most " << kMaxControlSteps
       << " (shorten the duration or lengthen simulation.control_period)";
    throw InputError(os.str());
  }
  total_steps_ = static_cast<int>(steps);
  samples_.clear();
  samples_.reserve(total_steps_);
  rng_.seed(scenario_.disturbances.seed);
  fault_.clear();
  controller_->reset();
}

bool Simulation::finished() const { return k_ >= total_steps_ || !fault_.empty(); }

namespace {

/// Why the plant's state stopped being finite after a step from x under torque u.
std::string faultCause(const SystemParams& plant, const State& x, const VectorXd& u) {
  if (!u.allFinite()) return "the torque was not finite";
  const Eigen::SelfAdjointEigenSolver<MatrixXd> eig(massMatrix(plant, x.q), Eigen::EigenvaluesOnly);
  const double lo = eig.eigenvalues().minCoeff(), hi = eig.eigenvalues().maxCoeff();
  std::ostringstream os;
  os.precision(3);
  if (!(lo > 1e-12 * hi))
    os << "the plant's mass matrix is singular there (eigenvalues " << lo << " to " << hi
       << "): check the plant's masses and inertias";
  else
    os << "its accelerations overflowed (max |u| " << u.cwiseAbs().maxCoeff() << " N m, max |q_dot| "
       << x.v.cwiseAbs().maxCoeff() << ")";
  return os.str();
}

}  // namespace

const Sample& Simulation::step() {
  const auto wall0 = Clock::now();
  const SystemParams& model = scenario_.system;
  const SystemParams& real = scenario_.plantSystem();
  const DisturbanceSpec& dist = scenario_.disturbances;
  const SimulationSpec& sim_spec = scenario_.simulation;
  const int n = model.joints();

  State measured = x_;
  if (dist.measurement_noise_std.size()) {
    const int nv = model.dofs();
    for (int i = 0; i < nv; ++i) {
      measured.q[i] += std::normal_distribution<double>(0.0, dist.measurement_noise_std[i])(rng_);
      measured.v[i] += std::normal_distribution<double>(0.0, dist.measurement_noise_std[nv + i])(rng_);
    }
  }
  const std::vector<ReferencePoint> preview =
      reference_->preview(t_, period_, std::max(1, controller_->previewCount()));
  ControlInput in;
  in.t = t_;
  in.state = &measured;
  in.preview = &preview;
  in.control_period = period_;
  in.delay = delay_;
  in.reference = reference_.get();

  const auto c0 = Clock::now();
  ControlOutput out = controller_->compute(in);
  const double ctrl_ms = std::chrono::duration<double, std::milli>(Clock::now() - c0).count();

  Sample smp;
  smp.t = t_;
  smp.x = x_;
  smp.ee = endEffector(model, x_.q);
  smp.ee_vel = endEffectorVelocity(model, x_.q, x_.v);
  smp.has_ee_ref = preview[0].has_ee;
  smp.ee_ref = preview[0].has_ee ? preview[0].p : Vector2d(NAN, NAN);
  smp.momentum = momentum(real, x_.q, x_.v);
  smp.status = out.status;
  smp.message = out.message;
  smp.iterations = out.iterations;
  smp.cost = out.cost;
  smp.ctrl_ms = ctrl_ms;
  smp.prep_ms = out.prep_ms;
  smp.feedback_ms = out.feedback_ms;
  smp.predicted_ee = std::move(out.predicted_ee);
  smp.extras = std::move(out.extras);
  VectorXd u = out.torque.size() == n ? out.torque : VectorXd::Zero(n);
  if (out.torque.size() != n) {
    smp.status = ControlStatus::SolverFailure;
    smp.message = "controller returned " + std::to_string(out.torque.size()) + " torques, expected " + std::to_string(n);
  } else if (!u.allFinite()) {
    smp.status = ControlStatus::NonFinite;
    smp.message = "non-finite torque replaced by zero";
    u = u.unaryExpr([](double x) { return std::isfinite(x) ? x : 0.0; });
  }
  const VectorXd& lim = real.torque_limit;
  for (int i = 0; i < n; ++i) u[i] = std::clamp(u[i], -lim[i], lim[i]);

  // The torque reaches the plant delay_steps_ plant steps from now and is held until the
  // next one arrives; before the first arrives the joints are unactuated (zero torque).
  const long first_step = static_cast<long>(k_) * substeps_;
  in_flight_.emplace_back(first_step + delay_steps_, std::move(u));
  auto arrivals = [this](long plant_step) {
    while (!in_flight_.empty() && in_flight_.front().first <= plant_step) {
      acting_ = std::move(in_flight_.front().second);
      in_flight_.pop_front();
    }
  };
  arrivals(first_step);

  // The plant, with the torque in force at each plant step: the actuators follow the
  // command at their slew rate, if limited.
  const double h = period_ / substeps_;
  const VectorXd& slew = dist.torque_rate_limit;
  VectorXd u_plant;
  for (int s = 0; s < substeps_; ++s) {
    const double ts = t_ + s * h;
    arrivals(first_step + s);
    for (int i = 0; i < n; ++i)
      actuator_[i] = slew.size() ? actuator_[i] + std::clamp(acting_[i] - actuator_[i], -slew[i] * h, slew[i] * h)
                                 : acting_[i];
    if (s == 0) smp.u = actuator_;
    u_plant = actuator_;
    if (dist.torque_noise_std.size())
      for (int i = 0; i < n; ++i) u_plant[i] = actuator_[i] + std::normal_distribution<double>(0.0, dist.torque_noise_std[i])(rng_);
    Wrench w;
    for (const Impulse& im : dist.impulses)
      if (ts >= im.t - 1e-12 && ts < im.t + im.duration - 1e-12) {
        w.force += im.force;
        w.torque += im.torque;
      }
    const ReferencePoint r = reference_->at(ts);
    if (r.has_ee) {
      const double e = (endEffector(real, x_.q) - r.p).norm();
      smp.error_sq_sum += e * e;
      smp.error_max = std::max(smp.error_max, e);
      ++smp.error_count;
      const double w = sim_spec.corner_window;
      if (std::any_of(corners_.begin(), corners_.end(), [&](double c) { return std::abs(ts - c) <= w + 1e-12; })) {
        smp.corner_sq_sum += e * e;
        smp.corner_max = std::max(smp.corner_max, e);
        ++smp.corner_count;
      }
      if (ts >= w - 1e-12) {
        smp.late_sq_sum += e * e;
        smp.late_max = std::max(smp.late_max, e);
        ++smp.late_count;
      }
    }
    before_step_ = x_;  // same sizes every step: no allocation
    rk4Step(plant_, x_, u_plant, h, w);
    if (!x_.q.allFinite() || !x_.v.allFinite()) {
      // Stop here and keep what was computed: the state stays the last finite one.
      std::ostringstream os;
      os << "t = " << ts << " s: the plant's state is no longer finite; " << faultCause(real, before_step_, u_plant);
      fault_ = os.str();
      x_ = before_step_;
      smp.status = ControlStatus::NonFinite;
      smp.message = fault_;
      break;
    }
  }
  ++k_;
  t_ = k_ * period_;
  samples_.push_back(std::move(smp));
  wall_s_ += std::chrono::duration<double>(Clock::now() - wall0).count();
  return samples_.back();
}

void Simulation::run(const std::atomic<bool>* cancel, const std::function<void(const Sample&)>& on_sample) {
  while (!finished()) {
    if (cancel && cancel->load(std::memory_order_relaxed)) break;
    const Sample& s = step();
    if (on_sample) on_sample(s);
  }
}

namespace {
double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = p * (v.size() - 1);
  const size_t i = static_cast<size_t>(pos);
  const double f = pos - i;
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}
}  // namespace

SimulationResult Simulation::result() const {
  SimulationResult r;
  r.scenario_ = scenario_;
  r.samples_ = samples_;
  r.reference_ = reference_;
  r.metrics_ = metrics();
  r.warnings_ = warnings_;
  r.fault_ = fault_;
  r.controller_name_ = controller_->name();
  r.extra_names_ = controller_->extraNames();
  r.total_steps_ = total_steps_;
  r.end_time_ = t_;
  r.end_state_ = x_;
  r.period_ = period_;
  r.delay_ = delay_;
  return r;
}

Metrics Simulation::metrics() const {
  Metrics m;
  const SystemParams& model = scenario_.system;
  const SystemParams& real = scenario_.plantSystem();
  const int n = model.joints();
  const double dt = period_;
  m.max_abs_torque_Nm = VectorXd::Zero(n);
  m.control_period_s = period_;
  m.corner_window_s = scenario_.simulation.corner_window;
  m.corner_times_s = corners_;
  m.delay_s = delay_;
  m.steps = static_cast<int>(samples_.size());
  m.completed = k_ >= total_steps_ && fault_.empty();
  m.fault = fault_;
  if (samples_.empty()) return m;
  double sq = 0, corner_sq = 0, late_sq = 0;
  int count = 0, corner_count = 0, late_count = 0;
  std::vector<double> ctrl, prep, feedback;
  const std::vector<Obstacle>& obstacles = scenario_.reference.planner.obstacles;
  const Momentum p0 = samples_.front().momentum;
  const Vector2d c0 = centreOfMass(real, samples_.front().x.q);
  auto momentumDrift = [&](const Momentum& p) {
    m.linear_momentum_drift = std::max(m.linear_momentum_drift, (p.linear - p0.linear).norm());
    m.angular_momentum_drift = std::max(m.angular_momentum_drift, std::abs(p.angular - p0.angular));
  };
  for (size_t k = 0; k < samples_.size(); ++k) {
    const Sample& s = samples_[k];
    // Errors at every plant step, so what happens between control instants counts.
    sq += s.error_sq_sum;
    count += s.error_count;
    m.max_error_m = std::max(m.max_error_m, s.error_max);
    corner_sq += s.corner_sq_sum;
    corner_count += s.corner_count;
    m.corner_max_error_m = std::max(m.corner_max_error_m, s.corner_max);
    late_sq += s.late_sq_sum;
    late_count += s.late_count;
    m.late_max_error_m = std::max(m.late_max_error_m, s.late_max);
    m.max_abs_torque_Nm = m.max_abs_torque_Nm.cwiseMax(s.u.cwiseAbs());
    m.effort += s.u.squaredNorm() * dt;
    if (k > 0) m.max_torque_rate = std::max(m.max_torque_rate, (s.u - samples_[k - 1].u).cwiseAbs().maxCoeff() / dt);
    momentumDrift(s.momentum);
    m.min_dynamic_singular_value = std::min(m.min_dynamic_singular_value, dynamicSingularValue(scenario_.system, s.x.q));
    if (!obstacles.empty()) {
      const Kinematics kin = kinematics(real, s.x.q);
      for (size_t i = 0; i < kin.joints.size(); ++i) {
        const Vector2d a = kin.joints[i], b = i + 1 < kin.joints.size() ? kin.joints[i + 1] : kin.ee;
        for (const Obstacle& o : obstacles)
          m.obstacle_clearance_m = std::min(m.obstacle_clearance_m, pointSegmentDistance(a, b, o.centre) - o.radius);
      }
    }
    m.com_drift_m = std::max(m.com_drift_m, (centreOfMass(real, s.x.q) - c0).norm());
    ctrl.push_back(s.ctrl_ms);
    prep.push_back(s.prep_ms);
    feedback.push_back(s.feedback_ms);
    m.iterations_mean += s.iterations;
    m.iterations_max = std::max(m.iterations_max, s.iterations);
    if (s.status != ControlStatus::Ok) ++m.failures;
  }
  momentumDrift(momentum(real, x_.q, x_.v));
  m.com_drift_m = std::max(m.com_drift_m, (centreOfMass(real, x_.q) - c0).norm());
  m.rms_error_m = count ? std::sqrt(sq / count) : 0.0;
  m.corner_rms_error_m = corner_count ? std::sqrt(corner_sq / corner_count) : 0.0;
  m.late_rms_error_m = late_count ? std::sqrt(late_sq / late_count) : 0.0;
  m.iterations_mean /= samples_.size();
  m.base_drift_position = x_.q.head<2>() - scenario_.initial.q.head<2>();
  m.base_drift_attitude = x_.q[2] - scenario_.initial.q[2];
  m.ctrl_median_ms = percentile(ctrl, 0.5);
  m.ctrl_p95_ms = percentile(ctrl, 0.95);
  m.ctrl_max_ms = *std::max_element(ctrl.begin(), ctrl.end());
  m.ctrl_prep_median_ms = percentile(prep, 0.5);
  m.ctrl_feedback_median_ms = percentile(feedback, 0.5);
  m.wall_time_s = wall_s_;
  m.real_time_factor = wall_s_ > 0 ? t_ / wall_s_ : 0.0;
  return m;
}

std::string Metrics::json() const {
  nlohmann::json j;
  j["rms_error_m"] = rms_error_m;
  j["max_error_m"] = max_error_m;
  j["corner_error"] = {{"rms_m", corner_rms_error_m}, {"max_m", corner_max_error_m}, {"window_s", corner_window_s},
                       {"corners_s", corner_times_s}};
  j["error_after_start"] = {{"rms_m", late_rms_error_m}, {"max_m", late_max_error_m}, {"from_s", corner_window_s}};
  j["max_abs_torque_Nm"] = std::vector<double>(max_abs_torque_Nm.data(), max_abs_torque_Nm.data() + max_abs_torque_Nm.size());
  j["effort"] = effort;
  j["max_torque_rate"] = max_torque_rate;
  j["base_drift"] = {{"x_m", base_drift_position.x()}, {"y_m", base_drift_position.y()}, {"attitude_rad", base_drift_attitude}};
  j["linear_momentum_drift"] = linear_momentum_drift;
  j["angular_momentum_drift"] = angular_momentum_drift;
  j["com_drift_m"] = com_drift_m;
  if (std::isfinite(obstacle_clearance_m)) j["min_obstacle_clearance_m"] = obstacle_clearance_m;
  if (std::isfinite(min_dynamic_singular_value)) j["min_dynamic_singular_value_m"] = min_dynamic_singular_value;
  j["controller_time_ms"] = {{"median", ctrl_median_ms}, {"p95", ctrl_p95_ms}, {"max", ctrl_max_ms},
                             {"preparation_median", ctrl_prep_median_ms}, {"feedback_median", ctrl_feedback_median_ms}};
  j["control_period_s"] = control_period_s;
  j["delay_s"] = delay_s;
  j["wall_time_s"] = wall_time_s;
  j["real_time_factor"] = real_time_factor;
  j["solver_iterations"] = {{"mean", iterations_mean}, {"max", iterations_max}};
  j["control_steps"] = steps;
  j["failed_steps"] = failures;
  j["completed"] = completed;
  if (!fault.empty()) j["fault"] = fault;
  return j.dump(2) + "\n";
}

Metrics Metrics::fromJson(const std::string& text) {
  Metrics m;
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    m.rms_error_m = j.at("rms_error_m");
    m.max_error_m = j.at("max_error_m");
    m.corner_rms_error_m = j.at("corner_error").at("rms_m");
    m.corner_max_error_m = j.at("corner_error").at("max_m");
    m.corner_window_s = j.at("corner_error").at("window_s");
    m.corner_times_s = j.at("corner_error").at("corners_s").get<std::vector<double>>();
    m.late_rms_error_m = j.at("error_after_start").at("rms_m");
    m.late_max_error_m = j.at("error_after_start").at("max_m");
    const auto u = j.at("max_abs_torque_Nm").get<std::vector<double>>();
    m.max_abs_torque_Nm = Eigen::Map<const VectorXd>(u.data(), static_cast<Eigen::Index>(u.size()));
    m.effort = j.at("effort");
    m.max_torque_rate = j.at("max_torque_rate");
    m.base_drift_position = Vector2d(j.at("base_drift").at("x_m"), j.at("base_drift").at("y_m"));
    m.base_drift_attitude = j.at("base_drift").at("attitude_rad");
    m.linear_momentum_drift = j.at("linear_momentum_drift");
    m.angular_momentum_drift = j.at("angular_momentum_drift");
    m.com_drift_m = j.at("com_drift_m");
    if (j.contains("min_obstacle_clearance_m")) m.obstacle_clearance_m = j.at("min_obstacle_clearance_m");
    if (j.contains("min_dynamic_singular_value_m")) m.min_dynamic_singular_value = j.at("min_dynamic_singular_value_m");
    const auto& c = j.at("controller_time_ms");
    m.ctrl_median_ms = c.at("median");
    m.ctrl_p95_ms = c.at("p95");
    m.ctrl_max_ms = c.at("max");
    m.ctrl_prep_median_ms = c.at("preparation_median");
    m.ctrl_feedback_median_ms = c.at("feedback_median");
    m.control_period_s = j.at("control_period_s");
    m.delay_s = j.at("delay_s");
    m.wall_time_s = j.at("wall_time_s");
    m.real_time_factor = j.at("real_time_factor");
    m.iterations_mean = j.at("solver_iterations").at("mean");
    m.iterations_max = j.at("solver_iterations").at("max");
    m.steps = j.at("control_steps");
    m.failures = j.at("failed_steps");
    m.completed = j.at("completed");
    if (j.contains("fault")) m.fault = j.at("fault");
  } catch (const nlohmann::json::exception& e) {
    throw InputError(std::string("metrics.json: ") + e.what());
  }
  return m;
}

std::string stateCsvColumns(int n) {
  std::ostringstream os;
  os << "t,x_s,y_s,th_s";
  for (int i = 1; i <= n; ++i) os << ",q" << i;
  os << ",vx_s,vy_s,w_s";
  for (int i = 1; i <= n; ++i) os << ",dq" << i;
  return os.str();
}

void writeStateCsv(std::ostream& os, double t, const State& x) {
  os << t;
  for (int i = 0; i < x.q.size(); ++i) os << "," << x.q[i];
  for (int i = 0; i < x.v.size(); ++i) os << "," << x.v[i];
}

std::string timeseriesCsv(const SimulationResult& sim) {
  const SystemParams& sys = sim.scenario().system;
  const int n = sys.joints();
  std::ostringstream os;
  os << std::setprecision(10);
  os << stateCsvColumns(n) << ",x_ee,y_ee,x_ref,y_ref";
  for (int i = 1; i <= n; ++i) os << ",u" << i;
  os << ",error_m,px,py,Lz,ctrl_ms,ctrl_prep_ms,ctrl_feedback_ms,iterations,cost,status";
  const std::vector<std::string>& extras = sim.extraNames();
  for (const auto& e : extras) os << "," << e;
  os << "\n";
  for (const Sample& s : sim.samples()) {
    writeStateCsv(os, s.t, s.x);
    os << "," << s.ee.x() << "," << s.ee.y();
    if (s.has_ee_ref) os << "," << s.ee_ref.x() << "," << s.ee_ref.y();
    else os << ",,";
    for (int i = 0; i < n; ++i) os << "," << s.u[i];
    if (s.has_ee_ref) os << "," << (s.ee - s.ee_ref).norm();
    else os << ",";
    os << "," << s.momentum.linear.x() << "," << s.momentum.linear.y() << "," << s.momentum.angular;
    os << "," << s.ctrl_ms << "," << s.prep_ms << "," << s.feedback_ms << "," << s.iterations << "," << s.cost << ","
       << toString(s.status);
    for (size_t i = 0; i < extras.size(); ++i) os << "," << (i < s.extras.size() ? s.extras[i] : NAN);
    os << "\n";
  }
  return os.str();
}

bool completeResults(const std::string& dir, const Scenario& scenario, Metrics* metrics) {
  const fs::path d(dir);
  if (!fs::exists(d / "timeseries.csv") || !fs::exists(d / "metrics.json") || !fs::exists(d / "scenario.json")) return false;
  auto slurp = [](const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    std::ostringstream ss;
    ss << f.rdbuf();
    return ss.str();
  };
  if (slurp(d / "scenario.json") != scenarioToJson(scenario)) return false;
  try {
    const Metrics m = Metrics::fromJson(slurp(d / "metrics.json"));
    if (metrics) *metrics = m;
    return true;
  } catch (const InputError&) {
    return false;
  }
}

void writeResults(const std::string& dir, const SimulationResult& sim) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw InputError(dir + ": cannot create the results folder" + (ec ? ": " + ec.message() : ""));
  const std::string csv = timeseriesCsv(sim), metrics = sim.metrics().json(), scenario = scenarioToJson(sim.scenario());
  writeFileAtomic((fs::path(dir) / "timeseries.csv").string(), csv);
  writeFileAtomic((fs::path(dir) / "metrics.json").string(), metrics);
  writeFileAtomic((fs::path(dir) / "scenario.json").string(), scenario);
}

}  // namespace spacearm
