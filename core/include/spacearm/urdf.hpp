#pragma once
/// A spatial system from a URDF file: the chain of links from a base link (the satellite)
/// to a tip link (the arm's last), with revolute (or continuous) joints only.
#include <spacearm/spatial.hpp>

#include <Eigen/Core>
#include <string>

namespace spacearm {

/// The arm of a URDF file in spatial.hpp's frames, whose link frames are parallel to the
/// satellite's when every joint is at 0 (URDF's joint frames may be rotated: their axes,
/// centres of mass and inertias are turned into those frames).
struct UrdfArm {
  SpatialSystem system;  ///< satellite, links, ee at the tip link's origin, torque limits 50 N m
  /// The tip link's URDF frame in the last link frame (at zero joint angles): an end-effector
  /// point p in the tip link's URDF frame is tip_rotation · p in the last link frame.
  Eigen::Matrix3d tip_rotation = Eigen::Matrix3d::Identity();
  /// Each joint's <limit effort>, where every joint in the chain has one above zero.
  Eigen::VectorXd effort_limits;
};

/// Reads the URDF text. Throws InputError naming the link or joint for a chain that does
/// not exist, a joint that is not revolute or continuous, or a link without mass.
UrdfArm urdfArm(const std::string& urdf_text, const std::string& base_link, const std::string& tip_link);

}  // namespace spacearm
