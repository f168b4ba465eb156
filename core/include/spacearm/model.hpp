#pragma once
/// Parameters of a free-floating satellite with an n-link serial arm of revolute joints.
///
/// Planar case (the paper's): the base has the generalized coordinates x_s, y_s, Θ_s
/// (position of the satellite's centre of mass and its attitude) and each joint one angle,
/// so q = [x_s, y_s, Θ_s, θ_1 … θ_n] (paper eq. 1) and nv = 3 + n.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace spacearm {

using Eigen::Vector2d;
using Eigen::VectorXd;
using Eigen::MatrixXd;

enum class Dimension { Planar, Spatial };

struct LinkParams {
  double mass = 1.0;     ///< [kg]
  double inertia = 0.1;  ///< about the link's centre of mass, [kg m^2]
  double length = 0.5;   ///< joint to the next joint (or the end effector), [m]
  double com = 0.25;     ///< centre of mass distance from the link's own joint, [m]
};

struct SatelliteParams {
  double mass = 10.0;                      ///< m_s [kg]
  double inertia = 1.0;                    ///< I_s about the satellite's CoM [kg m^2]
  Vector2d mount = Vector2d(0.3, 0.0);     ///< r_g: first joint in the satellite frame [m]
};

/// The system's parameters (constant during a run).
struct SystemParams {
  Dimension dimension = Dimension::Planar;
  SatelliteParams satellite;
  std::vector<LinkParams> links;
  VectorXd torque_limit;  ///< one per joint [N m]

  int joints() const { return static_cast<int>(links.size()); }
  int dofs() const { return 3 + joints(); }  ///< nv: generalized velocities
  double totalMass() const;
  /// Throws std::invalid_argument naming the first parameter that is not physical.
  void validate() const;
};

/// The state of the system: generalized positions and velocities.
struct State {
  VectorXd q;  ///< [x_s, y_s, Θ_s, θ_1 … θ_n]
  VectorXd v;  ///< [vx_s, vy_s, ω_s, θ̇_1 … θ̇_n]
};

}  // namespace spacearm
