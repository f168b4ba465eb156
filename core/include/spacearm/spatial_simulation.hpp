#pragma once
/// The simulator of a spatial scenario (system.dimension "spatial"): the same loop as the
/// planar Simulation (RK4 plant steps between control instants, zero-order hold, torques
/// clamped to the limit, the actuation delay), on the spatial model, whose quaternion is
/// kept unit by spatialRk4Step.
#include <spacearm/control_loop.hpp>
#include <spacearm/controller.hpp>
#include <spacearm/metrics.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/simulation.hpp>
#include <spacearm/spatial.hpp>
#include <spacearm/spatial_reference.hpp>

#include <atomic>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace spacearm {

/// One row per control instant, as Sample for the planar system, in the world frame.
struct SpatialSample {
  double t = 0;
  State x;  ///< q = [x, y, z, qw, qx, qy, qz, θ…], v = [v, ω_body, θ̇…]
  Vector3d ee = Vector3d::Zero(), ee_ref = Vector3d::Zero(), ee_vel = Vector3d::Zero();
  bool has_ee_ref = true;
  VectorXd u;  ///< the torque acting on the plant from this instant
  SpatialMomentum momentum;
  ControlStatus status = ControlStatus::Ok;
  std::string message;
  int iterations = 0;
  double cost = 0;
  double ctrl_ms = 0, prep_ms = 0, feedback_ms = 0;
  std::vector<double> extras;
  std::vector<Vector3d> predicted_ee;  ///< the NMPC's predicted end-effector path (world frame)
  double error_sq_sum = 0, error_max = 0;
  int error_count = 0;
  double corner_sq_sum = 0, corner_max = 0, late_sq_sum = 0, late_max = 0;
  int corner_count = 0, late_count = 0;
};

/// A spatial sample as 2-D views draw it (the studio's path, error and momentum plots): the
/// end effector and the reference in the coordinates of the reference's plane
/// (SpatialReference::planeCoordinates), their distance along its normal in
/// Sample::ee_off_plane, so that eeError is the 3-D distance; the linear momentum's
/// in-plane part and the angular momentum about the plane's normal through the world
/// origin; the predicted path in the plane's coordinates. The state (in the spatial layout),
/// torques and the controller's figures are the sample's own.
Sample planeView(const SpatialSample& s, const SpatialReference& plane);

/// The reference of a spatial scenario: a square or circle in the plane of
/// reference.centre and the two axes, a polyline, a joint motion, or a type another
/// library registered (the planner's "planned"). Throws InputError.
std::unique_ptr<SpatialReference> makeSpatialReference(const Scenario& s);

/// Serves spatial references of `type` to makeSpatialReference (replacing an earlier
/// factory of that type). Thread safe.
using SpatialReferenceFactory = std::function<std::unique_ptr<SpatialReference>(const Scenario&)>;
void registerSpatialReference(const std::string& type, SpatialReferenceFactory factory);

class SpatialSimulation {
 public:
  /// Throws InputError unless the scenario is spatial and its reference and controller can
  /// be made.
  explicit SpatialSimulation(const Scenario& s);
  SpatialSimulation(const Scenario& s, std::unique_ptr<SpatialController> controller);
  ~SpatialSimulation();

  bool finished() const;
  /// One control period; returns the sample of the instant it started from.
  const SpatialSample& step();
  void run(const std::atomic<bool>* cancel = nullptr, const std::function<void(const SpatialSample&)>& on_sample = {});

  double time() const { return t_; }
  const State& state() const { return x_; }
  const std::vector<SpatialSample>& samples() const { return samples_; }
  const SpatialReference& reference() const { return *reference_; }
  const Scenario& scenario() const { return scenario_; }
  const SpatialController& controller() const { return *controller_; }
  const std::vector<std::string>& warnings() const { return warnings_; }
  /// Why the run stopped before its end (the plant's state stopped being finite), or empty.
  const std::string& fault() const { return fault_; }
  /// Errors, torques, timing as for the planar system; the drifts in 3-D (the attitude's
  /// as the angle of the rotation from the initial attitude).
  Metrics metrics() const;
  int totalSteps() const { return total_steps_; }
  double controlPeriod() const { return period_; }
  double delay() const { return delay_; }

 private:
  void init();
  /// The state as the controller sees it: with disturbances.measurement_noise_std, noise on
  /// the position, the attitude (a rotation vector in the satellite frame), the joint angles
  /// and every velocity.
  State measuredState();
  Scenario scenario_;
  std::shared_ptr<const SpatialReference> reference_;
  std::unique_ptr<SpatialController> controller_;
  SpatialForwardDynamics plant_;
  State x_, before_step_;
  double t_ = 0, wall_s_ = 0, period_ = 0.05, delay_ = 0;
  int k_ = 0, total_steps_ = 0, substeps_ = 1;
  std::vector<SpatialSample> samples_;
  std::vector<std::string> warnings_;
  std::string fault_;
  std::vector<double> corners_;
  detail::Actuators actuators_;
  std::mt19937 rng_;
};

/// t and the state's columns: t,x,y,z,qw,qx,qy,qz,q1..qn,vx,vy,vz,wx,wy,wz,dq1..dqn.
std::string spatialStateCsvColumns(int joints);
/// The columns of a spatial timeseries.csv: t, the state
/// (x,y,z,qw,qx,qy,qz,q1..qn,vx,vy,vz,wx,wy,wz,dq1..dqn), the end effector and reference
/// (x_ee,…,z_ref), u1..un, error_m, the momentum (px,py,pz,Lx,Ly,Lz), the controller's time,
/// iterations, cost, status and extras.
std::string spatialTimeseriesCsv(const SpatialSimulation& sim);
/// Writes timeseries.csv, metrics.json and the resolved scenario.json into dir, each
/// atomically. Throws InputError if dir cannot be written.
void writeSpatialResults(const std::string& dir, const SpatialSimulation& sim);

}  // namespace spacearm
