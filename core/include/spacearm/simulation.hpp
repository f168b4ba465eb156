#pragma once
/// The simulator: the plant integrated by RK4 at a fixed step between control
/// instants, the controller called every control period with zero-order hold, torques
/// clamped to the limit, and acting on the plant from the control instant plus the
/// actuation delay (simulation.delay). A run yields a time series and a metrics summary.
#include <spacearm/control_loop.hpp>
#include <spacearm/controller.hpp>
#include <spacearm/dynamics.hpp>
#include <spacearm/scenario.hpp>

#include <atomic>
#include <deque>
#include <functional>
#include <limits>
#include <iosfwd>
#include <memory>
#include <random>

namespace spacearm {

/// One row per control instant: the state at that instant and the torque acting on the
/// plant from it (with a delay, one computed earlier).
struct Sample {
  double t = 0;
  State x;
  Vector2d ee = Vector2d::Zero(), ee_ref = Vector2d::Zero();
  Vector2d ee_vel = Vector2d::Zero();
  bool has_ee_ref = true;
  /// The (saturated) torque acting on the plant at this instant: the one computed here
  /// without a delay, an earlier one with it (zero before the first arrives).
  VectorXd u;
  Momentum momentum;
  ControlStatus status = ControlStatus::Ok;
  std::string message;
  int iterations = 0;
  double cost = 0;
  double ctrl_ms = 0;
  double prep_ms = 0, feedback_ms = 0;  ///< the controller's own split of its time (real-time iteration)
  std::vector<Vector2d> predicted_ee;
  std::vector<double> extras;  ///< named by Controller::extraNames()
  /// Of a spatial run seen in its reference's plane (planeView, spatial_simulation.hpp): ee
  /// and ee_ref are then coordinates in that plane, and this is the end effector's distance
  /// from the reference along the plane's normal [m]. 0 for a planar run.
  double ee_off_plane = 0;
  /// End-effector error over the plant steps of this control period (between instants too).
  double error_sq_sum = 0, error_max = 0;
  int error_count = 0;
  /// The same within the corner windows, and after the start transient.
  double corner_sq_sum = 0, corner_max = 0, late_sq_sum = 0, late_max = 0;
  int corner_count = 0, late_count = 0;
};

/// The end effector's distance from the reference at the sample's instant [m] (in 3-D for a
/// spatial run seen in a plane); meaningful only when has_ee_ref.
double eeError(const Sample& s);

/// RK4 step of the plant: x ← x + h·f(x, u, w) with the torque and wrench held.
void rk4Step(ForwardDynamics& dyn, State& x, const VectorXd& u, double h, const Wrench& w = {});

/// A run as a value: the scenario as it ran, every sample, the metrics and what was said
/// about it, with no controller or plant attached. Copy it freely (the reference it
/// tracked is shared, and never changes). The command line, the studio, the studies and
/// the report consume it; Simulation::result() gives it.
class SimulationResult {
 public:
  const Scenario& scenario() const { return scenario_; }
  const std::vector<Sample>& samples() const { return samples_; }
  const Reference& reference() const { return *reference_; }
  const Metrics& metrics() const { return metrics_; }
  /// Warnings gathered while setting up (e.g. an allowed unreachable reference).
  const std::vector<std::string>& warnings() const { return warnings_; }
  /// Why the run stopped before its end (see Simulation::fault), empty otherwise.
  const std::string& fault() const { return fault_; }
  /// The controller's name ("NMPC", …) and the names of the extras its samples carry.
  const std::string& controllerName() const { return controller_name_; }
  const std::vector<std::string>& extraNames() const { return extra_names_; }
  int totalSteps() const { return total_steps_; }
  /// Where the plant was when the run ended (one control period after the last sample).
  double endTime() const { return end_time_; }
  const State& endState() const { return end_state_; }
  double controlPeriod() const { return period_; }  ///< the control period in force [s]
  double delay() const { return delay_; }           ///< the actuation delay in force [s]

 private:
  friend class Simulation;
  Scenario scenario_;
  std::vector<Sample> samples_;
  std::shared_ptr<const Reference> reference_;
  Metrics metrics_;
  std::vector<std::string> warnings_;
  std::string fault_, controller_name_;
  std::vector<std::string> extra_names_;
  int total_steps_ = 0;
  double end_time_ = 0;
  State end_state_;
  double period_ = 0, delay_ = 0;
};

class Simulation {
 public:
  /// Builds the reference (refusing one that leaves the reachable set unless
  /// simulation.allow_unreachable) and the controller. Throws InputError.
  explicit Simulation(const Scenario& s);
  /// With a controller of the caller's choice (and the scenario's reference).
  Simulation(const Scenario& s, std::unique_ptr<Controller> controller);
  ~Simulation();

  bool finished() const;
  /// One control period: compute the control at the current state, integrate the plant.
  /// Returns the sample of the instant it started from.
  const Sample& step();
  /// Runs to the end or until *cancel becomes true; on_sample sees every sample.
  void run(const std::atomic<bool>* cancel = nullptr, const std::function<void(const Sample&)>& on_sample = {});

  double time() const { return t_; }
  const State& state() const { return x_; }
  const std::vector<Sample>& samples() const { return samples_; }
  const Reference& reference() const { return *reference_; }
  const Scenario& scenario() const { return scenario_; }
  const Controller& controller() const { return *controller_; }
  /// Warnings gathered while setting up (e.g. an allowed unreachable reference).
  const std::vector<std::string>& warnings() const { return warnings_; }
  /// Why the run stopped before its end: the plant's state stopped being finite (the time
  /// and the likely cause). Empty while it runs normally.
  const std::string& fault() const { return fault_; }
  Metrics metrics() const;
  /// The run so far (the whole run once finished) as a value.
  SimulationResult result() const;
  int totalSteps() const { return total_steps_; }
  /// The control period in force: the controller's own, else the scenario's.
  double controlPeriod() const { return period_; }
  /// The actuation delay in force [s] (simulation.delay for that period).
  double delay() const { return delay_; }

 private:
  void init();
  Scenario scenario_;
  std::shared_ptr<const Reference> reference_;
  std::unique_ptr<Controller> controller_;
  ForwardDynamics plant_;
  State x_;
  double t_ = 0;
  int k_ = 0, total_steps_ = 0, substeps_ = 0;
  std::vector<Sample> samples_;
  std::vector<std::string> warnings_;
  std::string fault_;
  State before_step_;  ///< the plant's state before its current step (kept if the step is not finite)
  std::mt19937 rng_;
  double wall_s_ = 0;
  double period_ = 0.05;
  std::vector<double> corners_;  ///< the reference's corners, where the corner error is measured
  double delay_ = 0;
  detail::Actuators actuators_;
};

/// Writes timeseries.csv, metrics.json and the resolved scenario.json into dir
/// (created if missing), each atomically. Throws InputError if dir cannot be written.
void writeResults(const std::string& dir, const SimulationResult& run);
/// Whether dir holds complete results of a run of exactly this scenario (the three files,
/// scenario.json, written last, equal to this one's); then *metrics are its metrics.
bool completeResults(const std::string& dir, const Scenario& scenario, Metrics* metrics);
std::string timeseriesCsv(const SimulationResult& run);
/// The state's CSV columns, "t,x_s,y_s,th_s,q1…qn,vx_s,vy_s,w_s,dq1…dqn", shared by
/// timeseries.csv and the planner's plan.csv; and one row's values in that order.
std::string stateCsvColumns(int joints);
void writeStateCsv(std::ostream& os, double t, const State& x);

}  // namespace spacearm
