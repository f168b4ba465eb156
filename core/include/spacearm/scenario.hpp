#pragma once
/// Scenario files, "schema": "spacearm.scenario/1". The reader is strict: an
/// unknown key, a wrong type, a value out of range or a non-finite number throws
/// InputError naming the key path and what was expected.
#include <spacearm/controller_settings.hpp>
#include <spacearm/model.hpp>
#include <spacearm/reference.hpp>
#include <spacearm/spatial.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <map>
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
  /// A spatial scenario's target and keep-out spheres (world frame; JSON: the same keys
  /// with three coordinates).
  Vector3d spatial_target_ee = Vector3d::Zero();
  std::vector<SphereObstacle> spatial_obstacles;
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
  std::vector<Vector3d> spatial_waypoints;  ///< a spatial polyline's, in the world frame
  std::vector<double> segment_durations;  ///< one per segment; empty = `speed`
  double speed = 0.04;               ///< [m/s] when segment durations are not given
  TimeLaw time_law = TimeLaw::Quintic;
  // joint
  VectorXd target_joints;
  double duration = 5.0;
  // planned
  PlannerSpec planner;
  bool feedforward = true;  ///< use the plan's torques as u_ref (eq. 13)
  // spatial square and circle: the planar path in the plane through `centre` spanned by the
  // two directions (e₁ = first_axis scaled to unit length, e₂ the unit part of second_axis
  // orthogonal to it: the square's first side along e₁, its second along e₂; the circle
  // starts at centre + radius·e₁, heading along e₂)
  std::optional<Vector3d> centre;  ///< default: the path starts at the initial end effector
  Vector3d first_axis = Vector3d::UnitX(), second_axis = Vector3d::UnitY();
  // all
  double hold = 2.0;
};

struct ControllerSpec {
  std::string type = "nmpc";  ///< a registered controller type (nmpc, msac, pd, …), open_loop or none
  NmpcSettings nmpc;          ///< controller.horizon, .intervals, .weights, .torque_rate_limit, .solver
  MsacSettings msac;          ///< controller.jacobian, .gains
  std::string torques_file;   ///< open_loop: resolved against the scenario's folder
  /// The numbers of the other registered controllers, by key path ("controller.pd.kp"),
  /// declared with ParameterDeclarer::setting; a number absent here has its default.
  std::map<std::string, double> settings;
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
  /// A run whose reference leads the arm below this σ_min(J*) [m/rad] is warned of before
  /// it starts (a dynamic singularity ahead); 0 says nothing.
  double singularity_warning = 0.02;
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

/// A force and torque on the satellite from t for `duration`, in the world frame, the force
/// through the satellite's centre of mass. A planar system uses the force's x, y and the
/// torque's z.
struct Impulse {
  double t = 0, duration = 0.01;
  Vector3d force = Vector3d::Zero();   ///< [N]
  Vector3d torque = Vector3d::Zero();  ///< [N m]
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
  /// The system of a spatial scenario (system.dimension "spatial"): `system` is then empty.
  /// It runs in a SpatialSimulation (spatial_simulation.hpp); the planar-only tools (the
  /// planner, tune, findings, the report, the studio) refuse it (requirePlanar).
  std::optional<SpatialSystem> spatial;
  /// The real spatial system, if it differs from `spatial` (a spatial `plant` section).
  std::optional<SpatialSystem> spatial_plant;
  /// Planar: as State says. Spatial: q = [x, y, z, qw, qx, qy, qz, θ…], v = [v, ω_body, θ̇…]
  /// as in spatial.hpp.
  State initial;
  ReferenceSpec reference;
  ControllerSpec controller;
  SimulationSpec simulation;
  DisturbanceSpec disturbances;
  UncertaintySpec uncertainty;
  std::string base_dir = ".";  ///< folder relative paths resolve against

  const SystemParams& plantSystem() const { return plant ? *plant : system; }
  /// The arm's joints, planar or spatial.
  int joints() const { return spatial ? spatial->joints() : system.joints(); }
  /// The real system of a spatial scenario: its plant, or its model when they are the same.
  const SpatialSystem& spatialPlant() const { return spatial_plant ? *spatial_plant : *spatial; }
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
/// s itself when it is planar; for a spatial scenario throws InputError: it runs only in a
/// SpatialSimulation so far.
const Scenario& requirePlanar(const Scenario& s);
/// Throws InputError naming `key` unless q = [qw, qx, qy, qz] has norm 1 within 1e-9.
void requireUnitQuaternion(const std::string& key, const Eigen::Vector4d& q);
/// The resolved scenario (all defaults filled in) as JSON text that parseScenario reads back.
std::string scenarioToJson(const Scenario& s);
/// Writes the scenario atomically (temporary name, then rename). Throws InputError on I/O failure.
void saveScenario(const Scenario& s, const std::string& path);
/// The paper's reference scenario (its planar test-bed and square trajectory) built in code.
Scenario paperScenario();
/// The other admissible square of a square reference: the same start and corners visited the
/// other way round (counter-clockwise with its first side along the heading becomes clockwise
/// with its first side along the last side reversed); a spatial square's two in-plane axes
/// exchanged (the second made orthogonal to the first beforehand). Applied twice it gives
/// the same square back. Throws InputError unless reference.type is "square".
Scenario otherAdmissibleSquare(Scenario s);

/// The torque weight a redundant NMPC gets from withLinkAdded.
constexpr double kRedundancyTorqueWeight = 1e-6;

/// The scenario with one more link at the tip (a copy of the last, joint at 0 rad; a spatial
/// one's joint at the last link's end-effector point, the end effector kept on the new
/// link at that offset) or one fewer (at least one stays; a spatial end effector goes to
/// where the removed link was attached): every per-joint value (initial state, torque
/// limits, plant, noise, joint targets) follows. An NMPC that becomes redundant (more
/// joints than the end effector's two coordinates, three in space, and no torque,
/// increment or joint-rate weight) gets the torque weight kRedundancyTorqueWeight.
/// Throws InputError when removing the only link.
Scenario withLinkAdded(const Scenario& s);
Scenario withLastLinkRemoved(const Scenario& s);

/// Builds the reference of a scenario by the factory registered for reference.type.
/// Throws InputError (also for a type no factory serves).
std::unique_ptr<Reference> makeReference(const Scenario& s);

/// Makes the reference of a scenario whose reference.type it serves. Throws InputError.
using ReferenceFactory = std::function<std::unique_ptr<Reference>(const Scenario&)>;
/// Serves reference.type `type` from now on (replacing an earlier factory). The core
/// serves square, circle, polyline and joint; the optimal planner's library serves
/// "planned" once registerPlanner() (planner.hpp) is called. Thread safe.
void registerReference(const std::string& type, ReferenceFactory factory);
/// The reference types served now.
std::vector<std::string> registeredReferences();


}  // namespace spacearm
