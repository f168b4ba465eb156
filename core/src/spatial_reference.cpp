#include <spacearm/spatial_reference.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <stdexcept>

namespace spacearm {

SpatialReference::SpatialReference(std::shared_ptr<const Reference> planar, const Vector3d& origin,
                                   const Vector3d& first_axis, const Vector3d& second_axis)
    : planar_(std::move(planar)), origin_(origin) {
  constexpr double tol = 1e-9;
  if (!(std::abs(first_axis.norm() - 1) <= tol)) throw std::invalid_argument("the first axis is not a unit vector");
  if (!(std::abs(second_axis.norm() - 1) <= tol)) throw std::invalid_argument("the second axis is not a unit vector");
  if (!(std::abs(first_axis.dot(second_axis)) <= tol)) throw std::invalid_argument("the two axes are not orthogonal");
  axes_.col(0) = first_axis;
  axes_.col(1) = second_axis;
}

SpatialReferencePoint SpatialReference::at(double t) const {
  const ReferencePoint r = planar_->at(t);
  SpatialReferencePoint p;
  p.t = r.t;
  p.has_ee = r.has_ee;
  if (r.has_ee) {
    p.p = origin_ + axes_ * r.p;
    p.v = axes_ * r.v;
    p.a = axes_ * r.a;
  }
  p.has_joints = r.has_joints;
  p.q = r.q;
  p.dq = r.dq;
  p.ddq = r.ddq;
  return p;
}

std::vector<Vector3d> SpatialReference::path() const {
  std::vector<Vector3d> out;
  for (const Vector2d& p : planar_->path()) out.push_back(worldPoint(p));
  return out;
}

Vector3d SpatialReference::planeCoordinates(const Vector3d& world) const {
  const Vector3d d = world - origin_;
  return {axes_.col(0).dot(d), axes_.col(1).dot(d), axes_.col(0).cross(axes_.col(1)).dot(d)};
}

std::vector<SpatialReferencePoint> SpatialReference::preview(double t0, double dt, int count) const {
  std::vector<SpatialReferencePoint> out;
  out.reserve(count);
  for (int k = 0; k < count; ++k) out.push_back(at(t0 + k * dt));
  return out;
}

}  // namespace spacearm
