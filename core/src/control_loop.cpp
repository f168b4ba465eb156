#include <spacearm/control_loop.hpp>

#include <spacearm/files.hpp>

#include <filesystem>
#include <sstream>

namespace spacearm::detail {

LoopTiming loopTiming(const SimulationSpec& sim, double controller_period, const std::string& controller_name,
                      std::vector<std::string>& warnings) {
  LoopTiming L;
  L.period = controller_period > 0 ? controller_period : sim.control_period;
  const double ratio = L.period / sim.step;
  if (ratio < 1 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-6)
    throw InputError("the controller's period (" + std::to_string(L.period) +
                     " s) must be a whole multiple of simulation.step (" + std::to_string(sim.step) + " s)");
  if (std::abs(L.period - sim.control_period) > 1e-12) {
    std::ostringstream os;
    os << controller_name << " runs every " << L.period << " s (its own period), not every simulation.control_period = "
       << sim.control_period << " s";
    warnings.push_back(os.str());
  }
  L.substeps = std::max(1, static_cast<int>(std::lround(L.period / sim.step)));
  // The delay must fall on a plant step: torques only change between steps.
  const double h = L.step();
  L.delay = sim.delayFor(L.period);
  const double delay_in_steps = L.delay / h;
  if (!std::isfinite(L.delay) || L.delay < 0 || std::abs(delay_in_steps - std::round(delay_in_steps)) > 1e-6) {
    std::ostringstream os;
    os << "simulation.delay: expected a non-negative whole multiple of the plant step (" << h << " s), got " << L.delay
       << " s";
    throw InputError(os.str());
  }
  L.delay_steps = static_cast<int>(std::lround(delay_in_steps));
  // Every control instant is recorded (some hundred bytes each): a run is held to 1e7 of
  // them, and the count must fit before it is converted.
  constexpr double kMaxControlSteps = 1e7;
  const double steps = std::ceil(sim.duration / L.period - 1e-9);
  if (!(steps <= kMaxControlSteps)) {
    std::ostringstream os;
    os << "simulation.duration: " << sim.duration << " s is " << steps << " control periods of " << L.period
       << " s; a run records at most " << kMaxControlSteps
       << " (shorten the duration or lengthen simulation.control_period)";
    throw InputError(os.str());
  }
  L.total_steps = static_cast<int>(steps);
  return L;
}

std::vector<double> cornerTimes(const std::vector<double>& key_times, double motion_end) {
  std::vector<double> corners;
  for (double t : key_times)
    if (t > 1e-9 && t <= motion_end + 1e-9) corners.push_back(t);
  return corners;
}

void Actuators::reset(int joints, int delay_steps) {
  delay_steps_ = delay_steps;
  in_flight_.clear();
  acting_ = VectorXd::Zero(joints);
  actuator_ = acting_;
}

VectorXd Actuators::checked(const ControlOutput& out, int n, const VectorXd& lim, ControlStatus& status,
                            std::string& message) {
  VectorXd u = out.torque.size() == n ? out.torque : VectorXd::Zero(n);
  if (out.torque.size() != n) {
    status = ControlStatus::SolverFailure;
    message = "controller returned " + std::to_string(out.torque.size()) + " torques, expected " + std::to_string(n);
  } else if (!u.allFinite()) {
    status = ControlStatus::NonFinite;
    message = "non-finite torque replaced by zero";
    u = u.unaryExpr([](double x) { return std::isfinite(x) ? x : 0.0; });
  }
  for (int i = 0; i < n; ++i) u[i] = std::clamp(u[i], -lim[i], lim[i]);
  return u;
}

const VectorXd& Actuators::at(long plant_step, double h, const VectorXd& slew) {
  // The torque reaches the plant delay_steps plant steps after it was computed and is held
  // until the next one arrives; before the first arrives the joints are unactuated.
  while (!in_flight_.empty() && in_flight_.front().first <= plant_step) {
    acting_ = std::move(in_flight_.front().second);
    in_flight_.pop_front();
  }
  // The actuators follow the command at their slew rate, if limited.
  for (int i = 0; i < acting_.size(); ++i)
    actuator_[i] = slew.size() ? actuator_[i] + std::clamp(acting_[i] - actuator_[i], -slew[i] * h, slew[i] * h)
                               : acting_[i];
  return actuator_;
}

void writeRunFiles(const std::string& dir, const std::string& timeseries, const std::string& metrics,
                   const std::string& scenario) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw InputError(dir + ": cannot create the results folder" + (ec ? ": " + ec.message() : ""));
  writeFileAtomic((fs::path(dir) / "timeseries.csv").string(), timeseries);
  writeFileAtomic((fs::path(dir) / "metrics.json").string(), metrics);
  // Last: a folder with scenario.json holds a complete run (completeResults).
  writeFileAtomic((fs::path(dir) / "scenario.json").string(), scenario);
}

}  // namespace spacearm::detail
