#pragma once
/// Kinematics and dynamics of the planar free-floating system, for double precision.
/// The templated implementations (any scalar, e.g. ad::Dual for exact derivatives) live
/// in dynamics_impl.hpp; include that only where derivatives are needed.
#include <spacearm/model.hpp>

#include <Eigen/Core>
#include <memory>

namespace spacearm {

/// Positions of one configuration, all in the inertial frame.
struct Kinematics {
  std::vector<Vector2d> joints;  ///< n joint positions (joint i at the start of link i)
  std::vector<Vector2d> coms;    ///< n link centres of mass
  std::vector<double> angles;    ///< n absolute link angles Θ_s + θ_1 + … + θ_i
  Vector2d base;                 ///< satellite centre of mass r_s
  double base_angle = 0;         ///< Θ_s
  Vector2d ee;                   ///< end effector (tip of link n)
};

Kinematics kinematics(const SystemParams& sys, const VectorXd& q);
Vector2d endEffector(const SystemParams& sys, const VectorXd& q);
/// End-effector velocity (2) from q and v.
Vector2d endEffectorVelocity(const SystemParams& sys, const VectorXd& q, const VectorXd& v);
/// System centre of mass c.
Vector2d centreOfMass(const SystemParams& sys, const VectorXd& q);

/// Translational Jacobian (2 x nv) of link i's centre of mass (J_Ti over all of q).
MatrixXd comJacobian(const SystemParams& sys, const VectorXd& q, int link);
/// Geometric Jacobian of the manipulator J_M (3 x n: rows vx, vy, ω of the end effector
/// per joint rate, base held still).
MatrixXd manipulatorJacobian(const SystemParams& sys, const VectorXd& q);
/// Jacobian of the satellite J_S (3 x 3: end-effector twist per [vx_s, vy_s, ω_s]).
MatrixXd satelliteJacobian(const SystemParams& sys, const VectorXd& q);
/// eq. (21): J_Dyn = J_M - J_S H2^{-1} H3 (3 x n), joint rates to end-effector twist
/// when the system's momentum is zero.
MatrixXd dynamicJacobian(const SystemParams& sys, const VectorXd& q);

/// Generalized mass matrix by the paper's block formula, eqs. (3)-(9) (nv x nv).
MatrixXd massMatrixBlocks(const SystemParams& sys, const VectorXd& q);
/// Generalized mass matrix by the composite-rigid-body recursion (nv x nv).
MatrixXd massMatrix(const SystemParams& sys, const VectorXd& q);
/// Coriolis/centrifugal vector C(q, q̇) q̇ (nv) by the recursive Newton-Euler algorithm.
VectorXd biasForces(const SystemParams& sys, const VectorXd& q, const VectorXd& v);
/// Kinetic energy ½ q̇ᵀ M q̇.
double kineticEnergy(const SystemParams& sys, const VectorXd& q, const VectorXd& v);

/// Linear momentum (px, py) and angular momentum Lz about the inertial origin.
struct Momentum {
  Vector2d linear = Vector2d::Zero();
  double angular = 0;
};
Momentum momentum(const SystemParams& sys, const VectorXd& q, const VectorXd& v);

/// Generalized forces on the system: joint torques u and an external force and torque
/// on the satellite at its centre of mass (paper eq. 11).
struct Wrench {
  Vector2d force = Vector2d::Zero();
  double torque = 0;
};

/// Forward dynamics (eq. 15), q̈ = M⁻¹(Q − C q̇), by the articulated-body algorithm.
/// Owns its workspace: make one per thread and reuse it; nothing allocates per call.
class ForwardDynamics {
 public:
  explicit ForwardDynamics(const SystemParams& sys);
  ~ForwardDynamics();
  ForwardDynamics(ForwardDynamics&&) noexcept;
  ForwardDynamics& operator=(ForwardDynamics&&) noexcept;

  /// \param[in] q, v  size nv; \param[in] u size n; \param[out] qdd size nv.
  void compute(const VectorXd& q, const VectorXd& v, const VectorXd& u, VectorXd& qdd,
               const Wrench& external = {});
  const SystemParams& system() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace spacearm
