#pragma once
/// Each controller's own settings, as plain values: what NmpcController and MsacController
/// are made from, in a scenario (ControllerSpec) or in code of one's own.
#include <Eigen/Core>

#include <optional>
#include <string>

namespace spacearm {

struct NmpcWeights {
  Eigen::Vector2d ee_position = Eigen::Vector2d(10, 10);  ///< the paper's W
  double ee_position_z = 10;  ///< a spatial system's third coordinate
  Eigen::Vector2d ee_velocity = Eigen::Vector2d::Zero();
  double ee_velocity_z = 0;  ///< a spatial system's third coordinate
  double base_attitude = 0, base_rate = 0, joint_rates = 0;
  double ee_orientation = 0;  ///< a spatial end effector's orientation, from its target [1/rad²]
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
  /// Threads that linearise the intervals in RTI and SQP (a spatial system's; the planar
  /// intervals are too cheap to share). The plan does not depend on it.
  int threads = 1;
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

/// The NMPC's settings: the prediction horizon and grid, the weights, the hard torque-rate
/// bound and the solver.
struct NmpcSettings {
  double horizon = 1.0;  ///< T [s]
  int intervals = 20;    ///< N shooting intervals of T/N
  NmpcWeights weights;
  /// A hard bound on every joint torque's rate [N·m/s] (0: none), as an actuator's slew
  /// limit: the applied torque moves at most this much per second.
  double torque_rate_limit = 0.0;
  NmpcSolverSpec solver;
  /// A spatial end effector's target orientation, the unit quaternion [qw, qx, qy, qz] that
  /// turns the last link's frame into the world's; none: its orientation at the first call.
  std::optional<Eigen::Vector4d> ee_orientation_target;
};

/// The MSAC's settings: which Jacobian maps the task-space law to joint torques, and the gains.
struct MsacSettings {
  std::string jacobian = "dynamic_inverse";  ///< geometric_transpose | geometric_inverse | dynamic_transpose | dynamic_inverse
  MsacGains gains;
};

}  // namespace spacearm
