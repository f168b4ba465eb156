#include <spacearm/spatial_reference.hpp>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>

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

std::unique_ptr<SpatialReference> SpatialReference::polyline(std::vector<Vector3d> points,
                                                             std::vector<double> segment_durations, TimeLaw law,
                                                             double hold) {
  std::unique_ptr<SpatialReference> r(new SpatialReference);
  std::vector<Vector2d> unrolled;
  double travelled = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (i > 0) travelled += (points[i] - points[i - 1]).norm();
    r->lengths_.push_back(travelled);
    unrolled.emplace_back(travelled, 0.0);
  }
  r->planar_ = std::make_shared<PolylineReference>(std::move(unrolled), std::move(segment_durations), law, hold);
  r->fitPlane(points, points[1]);
  r->points_ = std::move(points);
  return r;
}

void SpatialReference::fitPlane(const std::vector<Vector3d>& points, const Vector3d& toward) {
  // The plane that fits the points best, through the first: its two principal directions.
  origin_ = points.front();
  Eigen::Matrix<double, 3, Eigen::Dynamic> spread(3, points.size());
  for (std::size_t i = 0; i < points.size(); ++i) spread.col(i) = points[i] - origin_;
  const Eigen::JacobiSVD<Eigen::Matrix<double, 3, Eigen::Dynamic>> svd(spread, Eigen::ComputeFullU);
  const Vector3d s = svd.singularValues();
  Vector3d e1 = s[0] > 1e-12 ? Vector3d(svd.matrixU().col(0)) : Vector3d::UnitX();
  Vector3d e2 = s[1] > 1e-12 * std::max(1.0, s[0]) ? Vector3d(svd.matrixU().col(1)) : e1.unitOrthogonal();
  // Signs that read naturally: e₁ towards `toward`, e₂ completing a frame whose normal
  // points up (world z) where it can.
  if (e1.dot(toward - origin_) < 0) e1 = -e1;
  if (e1.cross(e2).z() < 0) e2 = -e2;
  axes_.col(0) = e1;
  axes_.col(1) = e2;
}

std::unique_ptr<SpatialReference> SpatialReference::sampled(std::vector<SpatialReferencePoint> samples) {
  if (samples.size() < 2) throw std::invalid_argument("a sampled reference needs at least two samples");
  for (std::size_t i = 1; i < samples.size(); ++i)
    if (!(samples[i].t > samples[i - 1].t)) throw std::invalid_argument("the samples' times do not increase");
  std::unique_ptr<SpatialReference> r(new SpatialReference);
  std::vector<Vector3d> points;
  for (const SpatialReferencePoint& p : samples) points.push_back(p.p);
  r->fitPlane(points, points.back());
  // The planar twin in the plane's coordinates: the duration, the key times and the plane path.
  std::vector<ReferencePoint> planar;
  for (const SpatialReferencePoint& p : samples) {
    ReferencePoint q;
    q.t = p.t;
    q.has_ee = p.has_ee;
    q.p = r->planeCoordinates(p.p).head<2>();
    planar.push_back(q);
  }
  r->planar_ = std::make_shared<SampledReference>(std::move(planar));
  r->samples_ = std::move(samples);
  return r;
}

SpatialReferencePoint SpatialReference::at(double t) const {
  if (!samples_.empty()) {
    if (t <= samples_.front().t) return samples_.front();
    if (t >= samples_.back().t) {
      SpatialReferencePoint p = samples_.back();
      p.t = t;
      p.v.setZero();
      p.a.setZero();
      if (p.has_joints) {
        p.dq.setZero();
        p.ddq.setZero();
      }
      return p;
    }
    const auto it = std::upper_bound(samples_.begin(), samples_.end(), t,
                                     [](double x, const SpatialReferencePoint& p) { return x < p.t; });
    const SpatialReferencePoint &a = *(it - 1), &b = *it;
    const double w = (t - a.t) / (b.t - a.t);
    SpatialReferencePoint p = a;
    p.t = t;
    p.p += w * (b.p - a.p);
    p.v += w * (b.v - a.v);
    p.a += w * (b.a - a.a);
    if (p.has_joints) {
      p.q += w * (b.q - a.q);
      p.dq += w * (b.dq - a.dq);
      p.ddq += w * (b.ddq - a.ddq);
    }
    return p;
  }
  const ReferencePoint r = planar_->at(t);
  SpatialReferencePoint p;
  p.t = r.t;
  p.has_ee = r.has_ee;
  if (!points_.empty()) {
    // The distance travelled s and its rates, along the segment that holds s.
    const double s = r.p.x();
    std::size_t k = std::upper_bound(lengths_.begin(), lengths_.end(), s) - lengths_.begin();
    k = std::clamp<std::size_t>(k, 1, points_.size() - 1) - 1;
    const Vector3d d = points_[k + 1] - points_[k];
    const double length = d.norm();
    const Vector3d unit = length > 0 ? Vector3d(d / length) : Vector3d::Zero();
    p.p = points_[k] + (s - lengths_[k]) * unit;
    p.v = r.v.x() * unit;
    p.a = r.a.x() * unit;
    return p;
  }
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
  if (!points_.empty()) return points_;
  if (!samples_.empty()) {
    std::vector<Vector3d> out;
    for (const SpatialReferencePoint& p : samples_) out.push_back(p.p);
    return out;
  }
  std::vector<Vector3d> out;
  for (const Vector2d& p : planar_->path()) out.push_back(worldPoint(p));
  return out;
}

std::vector<Vector2d> SpatialReference::planePath() const {
  if (points_.empty()) return planar_->path();
  std::vector<Vector2d> out;
  for (const Vector3d& p : points_) out.push_back(planeCoordinates(p).head<2>());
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
