#include <spacearm/reference.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace spacearm {

std::vector<Vector2d> Reference::path() const {
  std::vector<Vector2d> pts;
  const double T = duration();
  const int n = std::max(2, static_cast<int>(T / 0.02));
  for (int i = 0; i <= n; ++i) {
    const ReferencePoint r = at(T * i / n);
    if (r.has_ee) pts.push_back(r.p);
  }
  return pts;
}

std::vector<ReferencePoint> Reference::preview(double t0, double dt, int count) const {
  std::vector<ReferencePoint> out;
  out.reserve(count);
  for (int k = 0; k < count; ++k) out.push_back(at(t0 + k * dt));
  return out;
}

TimeLaw timeLawFromString(const std::string& s) {
  if (s == "constant") return TimeLaw::Constant;
  if (s == "trapezoidal") return TimeLaw::Trapezoidal;
  if (s == "quintic") return TimeLaw::Quintic;
  throw std::invalid_argument("expected \"constant\", \"trapezoidal\" or \"quintic\", got \"" + s + "\"");
}

std::string toString(TimeLaw law) {
  switch (law) {
    case TimeLaw::Constant: return "constant";
    case TimeLaw::Trapezoidal: return "trapezoidal";
    case TimeLaw::Quintic: return "quintic";
  }
  return "?";
}

TimeLawSample evaluateTimeLaw(TimeLaw law, double tau) {
  tau = std::clamp(tau, 0.0, 1.0);
  switch (law) {
    case TimeLaw::Constant: return {tau, 1.0, 0.0};
    case TimeLaw::Quintic: {
      // s = 10τ³ − 15τ⁴ + 6τ⁵: zero velocity and acceleration at both ends.
      const double t2 = tau * tau, t3 = t2 * tau;
      return {t3 * (10 - 15 * tau + 6 * t2), 30 * t2 * (1 - 2 * tau + t2), 60 * tau * (1 - 3 * tau + 2 * t2)};
    }
    case TimeLaw::Trapezoidal: {
      // Accelerate over the first quarter, cruise, decelerate over the last quarter.
      const double ta = 0.25, vmax = 1.0 / (1.0 - ta), acc = vmax / ta;
      if (tau < ta) return {0.5 * acc * tau * tau, acc * tau, acc};
      if (tau > 1 - ta) {
        const double r = 1 - tau;
        return {1 - 0.5 * acc * r * r, acc * r, -acc};
      }
      return {0.5 * acc * ta * ta + vmax * (tau - ta), vmax, 0.0};
    }
  }
  return {tau, 1.0, 0.0};
}

PolylineReference::PolylineReference(std::vector<Vector2d> points, std::vector<double> segment_durations,
                                     TimeLaw law, double hold)
    : points_(std::move(points)), durations_(std::move(segment_durations)), law_(law), hold_(hold) {
  if (points_.size() < 2) throw std::invalid_argument("a polyline needs at least two points");
  if (durations_.size() != points_.size() - 1)
    throw std::invalid_argument("expected " + std::to_string(points_.size() - 1) + " segment durations, got " +
                                std::to_string(durations_.size()));
  double t = 0;
  for (double d : durations_) {
    if (!(d > 0)) throw std::invalid_argument("segment durations must be positive");
    starts_.push_back(t);
    t += d;
  }
  total_ = t + hold_;
}

ReferencePoint PolylineReference::at(double t) const {
  ReferencePoint r;
  r.t = t;
  const int nseg = static_cast<int>(durations_.size());
  if (t <= 0) {
    r.p = points_.front();
    return r;
  }
  int k = static_cast<int>(std::upper_bound(starts_.begin(), starts_.end(), t) - starts_.begin()) - 1;
  k = std::clamp(k, 0, nseg - 1);
  const double T = durations_[k];
  const double tau = (t - starts_[k]) / T;
  if (tau >= 1.0) {  // past the last segment: hold
    r.p = points_.back();
    return r;
  }
  const TimeLawSample s = evaluateTimeLaw(law_, tau);
  const Vector2d d = points_[k + 1] - points_[k];
  r.p = points_[k] + s.s * d;
  r.v = d * (s.ds / T);
  r.a = d * (s.dds / (T * T));
  return r;
}

std::vector<double> PolylineReference::keyTimes() const {
  std::vector<double> t = starts_;
  t.push_back(starts_.back() + durations_.back());
  if (hold_ > 0) t.push_back(total_);
  return t;
}

std::unique_ptr<PolylineReference> makeSquare(const Vector2d& start, double side, double side_duration,
                                              double heading_deg, bool ccw, double hold) {
  std::vector<Vector2d> pts{start};
  const double turn = ccw ? M_PI / 2 : -M_PI / 2;
  double heading = heading_deg * M_PI / 180.0;
  for (int i = 0; i < 4; ++i) {
    pts.push_back(pts.back() + side * Vector2d(std::cos(heading), std::sin(heading)));
    heading += turn;
  }
  pts.back() = start;  // close exactly
  return std::make_unique<PolylineReference>(pts, std::vector<double>(4, side_duration), TimeLaw::Constant, hold);
}

CircleReference::CircleReference(const Vector2d& start, double radius, double centre_deg, double period, bool ccw,
                                 double hold)
    : radius_(radius), period_(period), hold_(hold), sign_(ccw ? 1.0 : -1.0) {
  const double a = centre_deg * M_PI / 180.0;
  centre_ = start + radius * Vector2d(std::cos(a), std::sin(a));
  phase0_ = a + M_PI;
}

ReferencePoint CircleReference::at(double t) const {
  ReferencePoint r;
  r.t = t;
  const double tc = std::clamp(t, 0.0, period_);
  const double w = sign_ * 2 * M_PI / period_;
  const double phi = phase0_ + w * tc;
  const Vector2d e(std::cos(phi), std::sin(phi));
  r.p = centre_ + radius_ * e;
  if (t > 0 && t < period_) {
    r.v = radius_ * w * Vector2d(-e.y(), e.x());
    r.a = -radius_ * w * w * e;
  }
  return r;
}

std::vector<Vector2d> CircleReference::path() const {
  std::vector<Vector2d> pts;
  for (int i = 0; i <= 180; ++i) pts.push_back(at(period_ * i / 180.0).p);
  return pts;
}

std::vector<double> CircleReference::keyTimes() const {
  return {0.0, period_ / 4, period_ / 2, 3 * period_ / 4, period_ + hold_};
}

JointReference::JointReference(VectorXd q0, VectorXd q1, double duration, TimeLaw law, double hold)
    : q0_(std::move(q0)), q1_(std::move(q1)), duration_(duration), hold_(hold), law_(law) {
  if (q0_.size() != q1_.size()) throw std::invalid_argument("joint reference: start and target sizes differ");
}

ReferencePoint JointReference::at(double t) const {
  ReferencePoint r;
  r.t = t;
  r.has_ee = false;
  r.has_joints = true;
  const TimeLawSample s = evaluateTimeLaw(law_, t / duration_);
  const VectorXd d = q1_ - q0_;
  r.q = q0_ + s.s * d;
  const bool moving = t > 0 && t < duration_;
  r.dq = moving ? VectorXd(d * (s.ds / duration_)) : VectorXd::Zero(d.size());
  r.ddq = moving ? VectorXd(d * (s.dds / (duration_ * duration_))) : VectorXd::Zero(d.size());
  return r;
}

SampledReference::SampledReference(std::vector<ReferencePoint> samples) : samples_(std::move(samples)) {
  if (samples_.size() < 2) throw std::invalid_argument("a sampled reference needs at least two samples");
}

ReferencePoint SampledReference::at(double t) const {
  if (t <= samples_.front().t) return samples_.front();
  if (t >= samples_.back().t) {
    ReferencePoint r = samples_.back();
    r.t = t;
    r.v.setZero();
    r.a.setZero();
    if (r.has_joints) { r.dq.setZero(); r.ddq.setZero(); }
    if (r.u_ff.size()) r.u_ff.setZero();
    return r;
  }
  auto it = std::upper_bound(samples_.begin(), samples_.end(), t,
                             [](double x, const ReferencePoint& p) { return x < p.t; });
  const ReferencePoint& b = *it;
  const ReferencePoint& a = *(it - 1);
  const double w = (t - a.t) / (b.t - a.t);
  ReferencePoint r = a;
  r.t = t;
  r.p = a.p + w * (b.p - a.p);
  r.v = a.v + w * (b.v - a.v);
  r.a = a.a + w * (b.a - a.a);
  if (a.has_joints) {
    r.q = a.q + w * (b.q - a.q);
    r.dq = a.dq + w * (b.dq - a.dq);
    r.ddq = a.ddq + w * (b.ddq - a.ddq);
  }
  // Torques are piecewise constant over the planner's intervals: hold, do not interpolate.
  return r;
}

std::vector<Vector2d> SampledReference::path() const {
  std::vector<Vector2d> pts;
  for (const auto& s : samples_)
    if (s.has_ee) pts.push_back(s.p);
  return pts;
}

}  // namespace spacearm
