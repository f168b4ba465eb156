#pragma once
/// Scenario files, "schema": "spacearm.scenario/1" (SPEC §8). The reader is strict: an
/// unknown key, a wrong type, a value out of range or a non-finite number throws
/// InputError naming the key path and what was expected.
#include <spacearm/model.hpp>
#include <spacearm/reference.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace spacearm {

/// Bad input from a user: a scenario, a file, an option. The CLI exits with status 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Obstacle {
  Vector2d centre = Vector2d::Zero();
  double radius = 0.1;
};

struct PlannerSpec {
  double duration = 6.0;
  int intervals = 60;
  bool target_is_ee = true;
  Vector2d target_ee = Vector2d::Zero();
  VectorXd target_joints;
  /// Keep-out zones: the planner's constraints; with other references drawn and checked
  /// after the run (JSON: reference.planner.obstacles, or reference.obstacles).
  std::vector<Obstacle> obstacles;
  double min_manipulability = 0.0;
  int max_iterations = 500;
  double obstacle_margin = 0.0;  ///< extra clearance added to each radius [m]
};

struct ReferenceSpec {
  std::string type = "square";  ///< square | circle | polyline | joint | planned
  // square
  double side = 0.2;
  double side_duration = 5.0;
  double heading_deg = 180.0;
  bool ccw = true;
  std::optional<Vector2d> start;  ///< first corner / start point; default the initial end effector
  // circle
  double radius = 0.1;
  double centre_deg = 180.0;  ///< direction from the start to the circle's centre
  double period = 10.0;
  // polyline
  std::vector<Vector2d> waypoints;   ///< visited after the start point
  std::vector<double> segment_durations;  ///< one per segment; empty = `speed`
  double speed = 0.04;               ///< [m/s] when segment durations are not given
  TimeLaw time_law = TimeLaw::Quintic;
  // joint
  VectorXd target_joints;
  double duration = 5.0;
  // planned
  PlannerSpec planner;
  bool feedforward = true;  ///< use the plan's torques as u_ref (eq. 13)
  // all
  double hold = 2.0;
};

struct NmpcWeights {
  Vector2d ee_position = Vector2d(10, 10);  ///< the paper's W
  Vector2d ee_velocity = Vector2d::Zero();
  double base_attitude = 0, base_rate = 0, joint_rates = 0;
  double torques = 0, torque_increments = 0;
  double torque_rate = 0;  ///< on ((u_k − u_{k−1})/Δt_k)², (N·m/s)⁻²: Δt_0 the control period, then T/N
  double terminal = 1.0;  ///< factor on the last node's position/velocity weights
  /// Some weight acts on every torque direction (torques, their increments or rates, or the
  /// joint rates), so a redundant arm's torques are unique.
  bool weighsEveryTorque() const { return torques > 0 || torque_increments > 0 || torque_rate > 0 || joint_rates > 0; }
};

struct NmpcSolverSpec {
  /// ipopt: interior point to convergence; rti: one Gauss-Newton SQP iteration per call
  /// (real-time iteration, split into preparation and feedback); sqp: the same QP iterated
  /// to convergence.
  std::string method = "ipopt";
  /// iterations: results never depend on the machine (time is measured, not enforced);
  /// wall_clock: max_time_ms is enforced, as on a flight computer.
  std::string budget = "iterations";
  /// reduced: the prediction runs on (base attitude, joint angles, joint rates) with the
  /// momenta held (exact for a free-floating system); full: on all 2(n+3) states.
  std::string prediction = "reduced";
  int max_iterations = 50;
  int qp_max_iterations = 200;  ///< of the box QP in each RTI or SQP iteration
  double max_time_ms = 40.0;
  std::string hessian = "gauss_newton";  ///< gauss_newton | exact
  int substeps = 1;
  double tolerance = 1e-8;
  /// Plan from the state predicted at t + delay (the model driven by the torques already
  /// sent), not from the measured one, when simulation.delay is not zero.
  bool delay_compensation = true;
};

struct MsacGains {
  double kp0 = 400.0;      ///< K_p0 [1/s² scale]
  double kd0 = 40.0;       ///< K_d0
  double alpha = 5.0;      ///< y_e = e_v + α e_p
  double sigma = 0.1;      ///< σ-modification [1/s]
  /// Adaptation rates Γ_pP, Γ_pI, Γ_dP, Γ_dI (scalar multiples of the identity).
  double gamma_pp = 1e3, gamma_pi = 1e3, gamma_dp = 1e3, gamma_di = 1e3;
  double damping = 0.05;   ///< damped least squares near singularities [m]
  double period = 0.002;   ///< MSAC's own update period [s] (cheap enough for a fast loop)
};

struct ControllerSpec {
  std::string type = "nmpc";  ///< nmpc | msac | open_loop | none
  // open_loop
  std::string torques_file;  ///< resolved against the scenario's folder
  // nmpc
  double horizon = 1.0;
  int intervals = 20;
  NmpcWeights weights;
  /// A hard bound on every joint torque's rate [N·m/s] (0: none), as an actuator's slew
  /// limit: the applied torque moves at most this much per second.
  double torque_rate_limit = 0.0;
  NmpcSolverSpec solver;
  // msac
  std::string jacobian = "dynamic_inverse";  ///< geometric_transpose | geometric_inverse | dynamic_transpose | dynamic_inverse
  MsacGains gains;
};

struct SimulationSpec {
  double duration = 22.0;
  double step = 0.001;
  double control_period = 0.05;
  bool allow_unreachable = false;
  /// Half-width of the windows around the reference's corners (its key times after the
  /// start) over which the corner error is measured, and the length of the start
  /// transient left out of the error after the start [s].
  double corner_window = 0.5;
  /// Actuation delay: the torque computed from the state at t_k acts from t_k + delay.
  /// "none", "one_period" (the controller's period in force) or "seconds" (delay_seconds,
  /// a whole multiple of step).
  std::string delay = "none";
  double delay_seconds = 0.0;
  /// The delay in seconds for a controller running every `period` seconds.
  double delayFor(double period) const {
    return delay == "one_period" ? period : delay == "seconds" ? delay_seconds : 0.0;
  }
};

struct Impulse {
  double t = 0, duration = 0.01;
  Vector2d force = Vector2d::Zero();  ///< on the satellite's CoM [N]
  double torque = 0;                  ///< on the satellite [N m]
};

struct DisturbanceSpec {
  VectorXd torque_noise_std;       ///< per joint, white noise held over each plant step [N m]
  /// Per joint, the fastest the actuators change their torque [N m/s]; empty = unlimited.
  /// The commanded torque is reached at this slew rate, step by plant step.
  VectorXd torque_rate_limit;
  VectorXd measurement_noise_std;  ///< on q and v as the controller sees them (size 2 nv), empty = none
  std::vector<Impulse> impulses;
  unsigned seed = 1;
  bool any() const {
    return torque_noise_std.size() || torque_rate_limit.size() || measurement_noise_std.size() || !impulses.empty();
  }
};

/// One uncertain value of a Monte Carlo study: a scenario key path (as in --set; "*" for
/// every index of an array, e.g. "plant.links.*.mass") and its distribution.
struct UncertainParameter {
  std::string key;
  std::string distribution = "uniform";  ///< uniform | normal | lognormal
  /// Relative: the draw scales the nominal value, v·(1 + x) (lognormal: v·eˣ); absolute:
  /// it is added to it (lognormal: replaces it by eˣ).
  bool relative = true;
  double low = 0, high = 0;   ///< uniform: x in [low, high]
  double mean = 0, std = 0;   ///< normal, lognormal: x ~ N(mean, std²)
};

/// The "uncertainty" section: what a Monte Carlo study draws for each run.
struct UncertaintySpec {
  std::vector<UncertainParameter> parameters;
  int runs = 100;          ///< unless --runs says otherwise
  unsigned seed = 1;       ///< of the draws, unless --seed says otherwise
  bool noise_seed = true;  ///< each run its own disturbances.seed (seed + run)
  bool any() const { return !parameters.empty(); }
};

struct Scenario {
  std::string name = "scenario";
  SystemParams system;                ///< the controller's model
  std::optional<SystemParams> plant;  ///< the real system, if it differs
  State initial;
  ReferenceSpec reference;
  ControllerSpec controller;
  SimulationSpec simulation;
  DisturbanceSpec disturbances;
  UncertaintySpec uncertainty;
  std::string base_dir = ".";  ///< folder relative paths resolve against

  const SystemParams& plantSystem() const { return plant ? *plant : system; }
};

/// Reads a scenario file; `overrides` are "key.path=value" (value as JSON, else a string).
/// Throws InputError.
Scenario loadScenario(const std::string& path, const std::vector<std::string>& overrides = {});
/// Parses scenario JSON text; relative paths resolve against base_dir. Throws InputError.
Scenario parseScenario(const std::string& json_text, const std::string& base_dir = ".",
                       const std::vector<std::string>& overrides = {});
/// The checks across sections that parseScenario makes once everything is read, for
/// scenarios built in code: NMPC's control period may not exceed its shooting interval
/// T/N, and a wall-clock budget must fit in the control period. Throws InputError.
void checkControllerTiming(const Scenario& s);
/// The resolved scenario (all defaults filled in) as JSON text that parseScenario reads back.
std::string scenarioToJson(const Scenario& s);
/// Writes the scenario atomically (temporary name, then rename). Throws InputError on I/O failure.
void saveScenario(const Scenario& s, const std::string& path);
/// The paper's reference scenario (SPEC §4) built in code.
Scenario paperScenario();

/// The torque weight a redundant NMPC gets from withLinkAdded.
constexpr double kRedundancyTorqueWeight = 1e-6;

/// The scenario with one more link at the tip (a copy of the last, joint at 0 rad) or one
/// fewer (at least one stays): every per-joint value (initial state, torque limits, plant,
/// noise, joint targets) follows. An NMPC that becomes redundant (more than two joints, no
/// torque, increment or joint-rate weight) gets the torque weight kRedundancyTorqueWeight.
/// Throws InputError when removing the only link.
Scenario withLinkAdded(const Scenario& s);
Scenario withLastLinkRemoved(const Scenario& s);

/// Builds the reference of a scenario (the planner runs for "planned"). Throws InputError.
std::unique_ptr<Reference> makeReference(const Scenario& s);

/// The optimal planner registers itself here to serve "planned" references.
void setPlannerHook(std::function<std::unique_ptr<Reference>(const Scenario&)> hook);


}  // namespace spacearm
