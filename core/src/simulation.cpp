#include <spacearm/files.hpp>
#include <spacearm/reach.hpp>
#include <spacearm/simulation.hpp>
#include <spacearm/recorded_signals.hpp>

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

double eeError(const Sample& s) { return std::hypot((s.ee_ref - s.ee).norm(), s.ee_off_plane); }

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
  corners_ = detail::cornerTimes(reference_->keyTimes(), reference_->duration() - scenario_.reference.hold);
  x_ = scenario_.initial;
  t_ = 0;
  k_ = 0;
  const detail::LoopTiming timing = detail::loopTiming(sim, controller_->period(), controller_->name(), warnings_);
  period_ = timing.period;
  substeps_ = timing.substeps;
  delay_ = timing.delay;
  total_steps_ = timing.total_steps;
  actuators_.reset(scenario_.system.joints(), timing.delay_steps);
  samples_.clear();
  samples_.reserve(total_steps_);
  rng_.seed(scenario_.disturbances.seed);
  fault_.clear();
  controller_->reset();
}

bool Simulation::finished() const { return k_ >= total_steps_ || !fault_.empty(); }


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
  detail::takeOutput(smp, out, ctrl_ms);
  smp.predicted_ee = std::move(out.predicted_ee);
  const long first_step = static_cast<long>(k_) * substeps_;
  actuators_.command(first_step, detail::Actuators::checked(out, n, real.torque_limit, smp.status, smp.message));

  // The plant, with the torque in force at each plant step.
  const double h = period_ / substeps_;
  VectorXd u_plant;
  for (int s = 0; s < substeps_; ++s) {
    const double ts = t_ + s * h;
    const VectorXd& actuator = actuators_.at(first_step + s, h, dist.torque_rate_limit);
    if (s == 0) smp.u = actuator;
    u_plant = actuator;
    if (dist.torque_noise_std.size())
      for (int i = 0; i < n; ++i) u_plant[i] = actuator[i] + std::normal_distribution<double>(0.0, dist.torque_noise_std[i])(rng_);
    Wrench w;
    for (const Impulse& im : dist.impulses)
      if (ts >= im.t - 1e-12 && ts < im.t + im.duration - 1e-12) {
        w.force += im.force.head<2>();
        w.torque += im.torque.z();
      }
    const ReferencePoint r = reference_->at(ts);
    if (r.has_ee) detail::addError(smp, (endEffector(real, x_.q) - r.p).norm(), ts, corners_, sim_spec.corner_window);
    before_step_ = x_;  // same sizes every step: no allocation
    rk4Step(plant_, x_, u_plant, h, w);
    if (!detail::keepFinite(x_, before_step_, real, u_plant, ts, smp, fault_)) break;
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
  const SystemParams& real = scenario_.plantSystem();
  m.control_period_s = period_;
  m.corner_window_s = scenario_.simulation.corner_window;
  m.corner_times_s = corners_;
  m.delay_s = delay_;
  m.steps = static_cast<int>(samples_.size());
  m.completed = k_ >= total_steps_ && fault_.empty();
  m.fault = fault_;
  m.max_abs_torque_Nm = VectorXd::Zero(scenario_.system.joints());
  if (samples_.empty()) return m;
  detail::addSampleMetrics(m, samples_, period_, wall_s_, t_);
  const std::vector<Obstacle>& obstacles = scenario_.reference.planner.obstacles;
  const Momentum p0 = samples_.front().momentum;
  const Vector2d c0 = centreOfMass(real, samples_.front().x.q);
  auto momentumDrift = [&](const Momentum& p) {
    m.linear_momentum_drift = std::max(m.linear_momentum_drift, (p.linear - p0.linear).norm());
    m.angular_momentum_drift = std::max(m.angular_momentum_drift, std::abs(p.angular - p0.angular));
  };
  for (const Sample& s : samples_) {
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
  }
  momentumDrift(momentum(real, x_.q, x_.v));
  m.com_drift_m = std::max(m.com_drift_m, (centreOfMass(real, x_.q) - c0).norm());
  m.base_drift_position.head<2>() = x_.q.head<2>() - scenario_.initial.q.head<2>();
  m.base_drift_attitude = x_.q[2] - scenario_.initial.q[2];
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
  j["base_drift"] = {{"x_m", base_drift_position.x()},
                     {"y_m", base_drift_position.y()},
                     {"z_m", base_drift_position.z()},
                     {"attitude_rad", base_drift_attitude}};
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
    const auto& drift = j.at("base_drift");
    m.base_drift_position = Eigen::Vector3d(drift.at("x_m"), drift.at("y_m"), drift.value("z_m", 0.0));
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
  return signalsCsv(recordedSignals(sim.scenario().system.joints(), sim.extraNames()), sim.samples());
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
  detail::writeRunFiles(dir, timeseriesCsv(sim), sim.metrics().json(), scenarioToJson(sim.scenario()));
}

}  // namespace spacearm
