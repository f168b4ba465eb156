#pragma once
/// References of a spatial (3-D) system: the planar references laid into a plane of the
/// world, p = c + [e₁ e₂] p_plane, with c the plane's origin and e₁, e₂ two orthonormal
/// in-plane axes; a joint-space motion passes through unchanged.
#include <spacearm/reference.hpp>

#include <Eigen/Core>
#include <memory>
#include <vector>

namespace spacearm {

using Eigen::Vector3d;

struct SpatialReferencePoint {
  double t = 0;
  bool has_ee = true;  ///< false for joint-space references
  Vector3d p = Vector3d::Zero(), v = Vector3d::Zero(), a = Vector3d::Zero();  ///< world frame
  bool has_joints = false;
  VectorXd q, dq, ddq;  ///< joint angles, rates, accelerations (size n) when has_joints
};

class SpatialReference {
 public:
  /// `planar` in the plane through `origin` spanned by `first_axis` (the planar x) and
  /// `second_axis` (the planar y). Throws std::invalid_argument unless the axes are unit
  /// and orthogonal within 1e-9.
  SpatialReference(std::shared_ptr<const Reference> planar, const Vector3d& origin, const Vector3d& first_axis,
                   const Vector3d& second_axis);
  SpatialReferencePoint at(double t) const;
  double duration() const { return planar_->duration(); }
  std::vector<double> keyTimes() const { return planar_->keyTimes(); }
  /// Points of the end-effector path for drawing, in the world frame.
  std::vector<Vector3d> path() const;
  /// The reference at t0 + k dt, k = 0..count-1.
  std::vector<SpatialReferencePoint> preview(double t0, double dt, int count) const;
  const Reference& planar() const { return *planar_; }
  Vector3d worldPoint(const Vector2d& in_plane) const { return origin_ + axes_ * in_plane; }
  /// A world point's coordinates along the two in-plane axes and along their cross product
  /// (its signed distance from the plane).
  Vector3d planeCoordinates(const Vector3d& world) const;
  const Vector3d& origin() const { return origin_; }
  Vector3d axis(int i) const { return axes_.col(i); }  ///< e₁ (i = 0) or e₂ (i = 1), world frame

 private:
  std::shared_ptr<const Reference> planar_;
  Vector3d origin_;
  Eigen::Matrix<double, 3, 2> axes_;
};

}  // namespace spacearm
