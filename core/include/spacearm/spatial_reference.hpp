#pragma once
/// References of a spatial (3-D) system: the planar references laid into a plane of the
/// world, p = c + [e₁ e₂] p_plane, with c the plane's origin and e₁, e₂ two orthonormal
/// in-plane axes; a joint-space motion passes through unchanged; and polylines through
/// points anywhere in space.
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
  /// A polyline through world points, each segment in its own duration with the time law,
  /// then a hold at the last point, as PolylineReference in the plane. Its plane (for
  /// drawing) is the points' best fit through the first point. Throws
  /// std::invalid_argument as PolylineReference does.
  static std::unique_ptr<SpatialReference> polyline(std::vector<Vector3d> points, std::vector<double> segment_durations,
                                                    TimeLaw law, double hold);
  /// A trajectory through samples (e.g. a plan's, in time order, at least two), linear
  /// between them and held at the last, at rest, after it. Its plane is the best fit of the
  /// end-effector points, as for a polyline. Throws std::invalid_argument for fewer than two
  /// samples or times that do not increase.
  static std::unique_ptr<SpatialReference> sampled(std::vector<SpatialReferencePoint> samples);
  SpatialReferencePoint at(double t) const;
  double duration() const { return planar_->duration(); }
  std::vector<double> keyTimes() const { return planar_->keyTimes(); }
  /// Points of the end-effector path for drawing, in the world frame.
  std::vector<Vector3d> path() const;
  /// The same points in the plane's coordinates (planeCoordinates' first two).
  std::vector<Vector2d> planePath() const;
  /// The reference at t0 + k dt, k = 0..count-1.
  std::vector<SpatialReferencePoint> preview(double t0, double dt, int count) const;
  Vector3d worldPoint(const Vector2d& in_plane) const { return origin_ + axes_ * in_plane; }
  /// A world point's coordinates along the two in-plane axes and along their cross product
  /// (its signed distance from the plane).
  Vector3d planeCoordinates(const Vector3d& world) const;
  const Vector3d& origin() const { return origin_; }
  Vector3d axis(int i) const { return axes_.col(i); }  ///< e₁ (i = 0) or e₂ (i = 1), world frame

 private:
  SpatialReference() = default;
  /// origin_ and axes_: the plane through points[0] that fits the points best, its first
  /// axis towards `toward`.
  void fitPlane(const std::vector<Vector3d>& points, const Vector3d& toward);
  /// The planar path laid into the plane; for a polyline in space, its timing: the polyline
  /// unrolled along its length, x the distance travelled.
  std::shared_ptr<const Reference> planar_;
  std::vector<Vector3d> points_;  ///< a polyline's points in space; empty otherwise
  std::vector<double> lengths_;   ///< the distance travelled at each of them
  std::vector<SpatialReferencePoint> samples_;  ///< a sampled trajectory's; empty otherwise
  Vector3d origin_;
  Eigen::Matrix<double, 3, 2> axes_;
};

}  // namespace spacearm
