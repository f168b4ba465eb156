#pragma once
/// The summary of a run, planar or spatial, and its metrics.json.
#include <Eigen/Core>

#include <limits>
#include <string>
#include <vector>

namespace spacearm {

using Eigen::VectorXd;

struct Metrics {
  double rms_error_m = 0, max_error_m = 0;
  /// Over the windows of ±corner_window_s around each corner (corner_times_s) and over
  /// the run after the start transient (t ≥ corner_window_s), every plant step.
  double corner_rms_error_m = 0, corner_max_error_m = 0, late_rms_error_m = 0, late_max_error_m = 0;
  double corner_window_s = 0;
  std::vector<double> corner_times_s;
  VectorXd max_abs_torque_Nm;
  double effort = 0;           ///< ∫ uᵀu dt [N² m² s]
  double max_torque_rate = 0;  ///< max over joints and instants of |Δu|/Δt [N m/s]
  Eigen::Vector3d base_drift_position = Eigen::Vector3d::Zero();  ///< z = 0 for a planar run
  /// The satellite's attitude change [rad]: Θ_s(end) − Θ_s(0) planar, the rotation angle spatial.
  double base_drift_attitude = 0;
  double linear_momentum_drift = 0, angular_momentum_drift = 0;
  double com_drift_m = 0;
  /// Smallest distance of any link segment from any keep-out zone's rim over the run
  /// (negative inside), +inf without zones.
  double obstacle_clearance_m = std::numeric_limits<double>::infinity();
  /// Smallest σ_min of J*'s translational rows (dynamicSingularValue) at the control
  /// instants [m/rad]: how near the run came to a dynamic singularity; +inf without samples.
  double min_dynamic_singular_value = std::numeric_limits<double>::infinity();
  double ctrl_median_ms = 0, ctrl_p95_ms = 0, ctrl_max_ms = 0;
  double ctrl_prep_median_ms = 0, ctrl_feedback_median_ms = 0;  ///< medians of the two phases
  double control_period_s = 0, delay_s = 0;  ///< the values in force for the run
  double wall_time_s = 0, real_time_factor = 0;  ///< simulated time / wall time
  double iterations_mean = 0;  ///< solver iterations per control call
  int iterations_max = 0;
  int steps = 0;
  int failures = 0;  ///< control instants whose status was not Ok
  bool completed = true;
  std::string fault;  ///< why the run stopped early (a numerical fault), empty otherwise
  std::string json() const;
  /// The metrics of a metrics.json that json() wrote. Throws InputError if it is not one.
  static Metrics fromJson(const std::string& text);
};

/// The q-quantile (0 ≤ q ≤ 1) of v, interpolated between neighbouring values; NaN if empty.
double percentile(std::vector<double> v, double q);

}  // namespace spacearm
