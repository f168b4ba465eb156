#pragma once
/// Kinematics and dynamics of the spatial (3-D) free-floating system, for double
/// precision: a satellite with an n-link serial arm of revolute joints. The templated
/// implementations (any scalar, e.g. ad::Dual) live in spatial_impl.hpp.
///
/// Frames. The satellite frame has its origin at the satellite's centre of mass. Each link
/// frame has its origin on the link's joint, and is parallel to its parent's frame when
/// the joint angle is 0; link 1's parent is the satellite, link i's is link i-1.
///
/// State. q = [x, y, z, qw, qx, qy, qz, θ_1 … θ_n] (size 7 + n): the satellite's centre of
/// mass in the world frame and the unit quaternion (scalar first) that rotates
/// satellite-frame vectors into the world frame. v = [vx, vy, vz, wx, wy, wz, θ̇_1 … θ̇_n]
/// (size 6 + n): the velocity of the satellite's centre of mass in the world frame, the
/// satellite's angular velocity in its own (body) frame, and the joint rates.
///
/// Generalized forces pair with v: Q = [f, n_b, τ], f the force on the satellite in the
/// world frame (through its centre of mass), n_b the torque on it in its body frame, τ the
/// joint torques; so the power is vᵀQ. M(q) v̇ + C(q, v) v = Q.
#include <spacearm/model.hpp>

#include <Eigen/Core>
#include <memory>
#include <vector>

namespace spacearm {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Vector6d = Eigen::Matrix<double, 6, 1>;

/// One link and the revolute joint that carries it.
struct SpatialLink {
  /// The link frame's origin (on its joint) in the parent's frame [m]. For link 1 it is
  /// relative to the satellite's centre of mass, in the satellite frame: it is the mount.
  Vector3d joint_origin = Vector3d::Zero();
  /// Unit vector, the same in the parent's and the link's frame.
  Vector3d joint_axis = Vector3d::UnitZ();
  double mass = 1.0;                ///< [kg]
  Vector3d com = Vector3d::Zero();  ///< centre of mass in the link frame [m]
  /// [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]: the entries of the symmetric inertia tensor about the
  /// link's centre of mass in the link frame, so Ixy = −∫ x y dm [kg m²].
  Vector6d inertia = (Vector6d() << 0.1, 0.1, 0.1, 0, 0, 0).finished();
  /// The joint's drive inertia felt about its axis alone [kg m²]: a geared motor's rotor
  /// inertia times the gear ratio squared. It adds to M's diagonal entry of the joint (and
  /// to the joint's articulated inertia), not to the momentum of the system, the usual model
  /// of a high-ratio drive whose rotor's own inertia is negligible.
  double armature = 0.0;
};

/// A keep-out zone of a spatial system: a sphere in the world frame.
struct SphereObstacle {
  Vector3d centre = Vector3d::Zero();
  double radius = 0.1;  ///< [m]
};

/// The satellite. It has no mount of its own: link 1's joint_origin places joint 1.
struct SpatialSatellite {
  double mass = 100.0;  ///< [kg]
  /// The same six entries as SpatialLink::inertia, about the satellite's centre of mass in
  /// the satellite frame [kg m²].
  Vector6d inertia = (Vector6d() << 10, 10, 10, 0, 0, 0).finished();
};

/// The system's parameters (constant during a run).
struct SpatialSystem {
  SpatialSatellite satellite;
  std::vector<SpatialLink> links;
  Vector3d ee = Vector3d::Zero();  ///< end-effector point in the last link's frame [m]
  VectorXd torque_limit;           ///< one per joint [N m]

  int joints() const { return static_cast<int>(links.size()); }
  int dofs() const { return 6 + joints(); }        ///< size of v
  int configurations() const { return 7 + joints(); }  ///< size of q
  double totalMass() const;
  /// Throws std::invalid_argument naming the first parameter that is not physical: a
  /// non-unit joint axis, a non-positive mass, an inertia tensor that is not positive
  /// definite or whose principal moments violate the triangle inequality, a torque limit
  /// that is missing or not positive, a non-finite vector.
  void validate() const;
};

/// The symmetric 3x3 tensor of the six entries [Ixx, Iyy, Izz, Ixy, Ixz, Iyz].
Matrix3d inertiaTensor(const Vector6d& entries);

/// Poses of one configuration, all in the world frame.
struct SpatialKinematics {
  Vector3d base = Vector3d::Zero();                  ///< satellite centre of mass
  Matrix3d base_rotation = Matrix3d::Identity();     ///< satellite frame → world
  std::vector<Vector3d> joints;     ///< n link frame origins (on the joints)
  std::vector<Matrix3d> rotations;  ///< n link frames → world
  std::vector<Vector3d> axes;       ///< n joint axes
  std::vector<Vector3d> coms;       ///< n link centres of mass
  Vector3d ee = Vector3d::Zero();
  Matrix3d ee_rotation = Matrix3d::Identity();       ///< the last link's frame → world
};

SpatialKinematics kinematics(const SpatialSystem& sys, const VectorXd& q);
/// System centre of mass.
Vector3d centreOfMass(const SpatialSystem& sys, const VectorXd& q);
/// End-effector twist (6): its point's linear velocity, then the last link's angular
/// velocity, both in the world frame.
Vector6d endEffectorVelocity(const SpatialSystem& sys, const VectorXd& q, const VectorXd& v);

/// q̇ (size 7 + n) from v: [v_lin, ½ q ⊗ (0, w_b), θ̇].
VectorXd configurationRate(const SpatialSystem& sys, const VectorXd& q, const VectorXd& v);

/// Generalized mass matrix by the composite-rigid-body algorithm ((6 + n) x (6 + n)).
MatrixXd massMatrix(const SpatialSystem& sys, const VectorXd& q);
/// C(q, v) v (6 + n) by the recursive Newton-Euler algorithm with zero acceleration.
VectorXd biasForces(const SpatialSystem& sys, const VectorXd& q, const VectorXd& v);
/// Q = M(q) v̇ + C(q, v) v (6 + n), by the recursive Newton-Euler algorithm.
VectorXd inverseDynamics(const SpatialSystem& sys, const VectorXd& q, const VectorXd& v, const VectorXd& vdot);
/// ½ vᵀ M v.
double kineticEnergy(const SpatialSystem& sys, const VectorXd& q, const VectorXd& v);

/// Linear momentum and angular momentum about the world origin, in the world frame.
struct SpatialMomentum {
  Vector3d linear = Vector3d::Zero();
  Vector3d angular = Vector3d::Zero();
};
SpatialMomentum momentum(const SpatialSystem& sys, const VectorXd& q, const VectorXd& v);

/// The generalized Jacobian J* (Umetani and Yoshida; 6 x n): end-effector linear then
/// angular velocity in the world frame per joint rate, when the system's momentum is zero
/// (the satellite's velocity then follows from the joint rates).
MatrixXd dynamicJacobian(const SpatialSystem& sys, const VectorXd& q);

/// The manipulator's (geometric) Jacobian J_M (6 x n): the end effector's linear then
/// angular velocity in the world frame per joint rate with the satellite held still.
MatrixXd manipulatorJacobian(const SpatialSystem& sys, const VectorXd& q);

/// An external force and torque on the satellite, both in the world frame, the force
/// through the satellite's centre of mass. As a generalized force: [force, Rᵀ torque].
struct SpatialWrench {
  Vector3d force = Vector3d::Zero();
  Vector3d torque = Vector3d::Zero();
};

/// Forward dynamics v̇ = M⁻¹(Q − C v) by the articulated-body algorithm.
/// Owns its workspace: make one per thread and reuse it; nothing allocates per call.
class SpatialForwardDynamics {
 public:
  explicit SpatialForwardDynamics(const SpatialSystem& sys);
  ~SpatialForwardDynamics();
  SpatialForwardDynamics(SpatialForwardDynamics&&) noexcept;
  SpatialForwardDynamics& operator=(SpatialForwardDynamics&&) noexcept;

  /// \param[in] q size 7 + n, v size 6 + n, u size n; \param[out] vdot size 6 + n.
  void compute(const VectorXd& q, const VectorXd& v, const VectorXd& u, VectorXd& vdot,
               const SpatialWrench& external = {});
  const SpatialSystem& system() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One RK4 step of length h with u and the wrench held, q̇ from configurationRate; the
/// quaternion is scaled back to unit length after the step.
void spatialRk4Step(SpatialForwardDynamics& dyn, VectorXd& q, VectorXd& v, const VectorXd& u, double h,
                    const SpatialWrench& external = {});

}  // namespace spacearm
