#pragma once
/// Reference trajectories: each gives the end-effector (and, for joint-space
/// motions, the joint) position, velocity and acceleration at any time.
#include <spacearm/model.hpp>

#include <memory>
#include <string>
#include <vector>

namespace spacearm {

struct ReferencePoint {
  double t = 0;
  bool has_ee = true;       ///< false for joint-space references
  Vector2d p = Vector2d::Zero(), v = Vector2d::Zero(), a = Vector2d::Zero();
  bool has_joints = false;  ///< true for joint-space (and planned) references
  VectorXd q, dq, ddq;      ///< joint angles, rates, accelerations (size n) when has_joints
  VectorXd u_ff;            ///< feed-forward torque u_ref (eq. 13), empty if none
};

class Reference {
 public:
  virtual ~Reference() = default;
  virtual ReferencePoint at(double t) const = 0;
  /// End of the motion [s]; the reference holds its final point afterwards.
  virtual double duration() const = 0;
  /// Points of the end-effector path for drawing (dense enough for straight segments).
  virtual std::vector<Vector2d> path() const;
  /// The reference over a horizon: points at t0 + k dt, k = 0..count-1.
  std::vector<ReferencePoint> preview(double t0, double dt, int count) const;
  /// Times at which the motion changes character (corners, waypoints), for snapshots.
  virtual std::vector<double> keyTimes() const { return {0.0, duration()}; }
};

enum class TimeLaw { Constant, Trapezoidal, Quintic };
TimeLaw timeLawFromString(const std::string& s);  ///< throws std::invalid_argument
std::string toString(TimeLaw law);

/// Path parameter s ∈ [0, 1] of a time law at τ = t/T ∈ [0, 1], with ds/dτ and d²s/dτ².
struct TimeLawSample { double s, ds, dds; };
TimeLawSample evaluateTimeLaw(TimeLaw law, double tau);

/// A polyline through waypoints, each segment in its own duration with the given time law,
/// then a hold at the last point. The square is a closed polyline at constant speed.
class PolylineReference : public Reference {
 public:
  PolylineReference(std::vector<Vector2d> points, std::vector<double> segment_durations, TimeLaw law, double hold);
  ReferencePoint at(double t) const override;
  double duration() const override { return total_; }
  std::vector<Vector2d> path() const override { return points_; }
  std::vector<double> keyTimes() const override;
  const std::vector<Vector2d>& points() const { return points_; }

 private:
  std::vector<Vector2d> points_;
  std::vector<double> durations_, starts_;
  TimeLaw law_;
  double hold_, total_ = 0;
};

/// Square of side `side`, first corner at `start`, first side heading `heading_deg`
/// (180 = −x), turning counter-clockwise or clockwise, each side in side_duration.
std::unique_ptr<PolylineReference> makeSquare(const Vector2d& start, double side, double side_duration,
                                              double heading_deg, bool ccw, double hold);

/// Circle of given radius through `start`, centre at start + radius·(cos, sin)(centre_deg),
/// one revolution (ccw or cw) at constant speed in `period`, then a hold.
class CircleReference : public Reference {
 public:
  CircleReference(const Vector2d& start, double radius, double centre_deg, double period, bool ccw, double hold);
  ReferencePoint at(double t) const override;
  double duration() const override { return period_ + hold_; }
  std::vector<Vector2d> path() const override;
  std::vector<double> keyTimes() const override;

 private:
  Vector2d centre_;
  double radius_, phase0_, period_, hold_, sign_;
};

/// Joint-space motion from q0 to q1 in `duration` with a smooth time law, then a hold.
class JointReference : public Reference {
 public:
  JointReference(VectorXd q0, VectorXd q1, double duration, TimeLaw law, double hold);
  ReferencePoint at(double t) const override;
  double duration() const override { return duration_ + hold_; }
  std::vector<Vector2d> path() const override { return {}; }

 private:
  VectorXd q0_, q1_;
  double duration_, hold_;
  TimeLaw law_;
};

/// A sampled trajectory (e.g. the optimal planner's), linearly interpolated, with
/// end-effector, joint and feed-forward samples.
class SampledReference : public Reference {
 public:
  explicit SampledReference(std::vector<ReferencePoint> samples);
  ReferencePoint at(double t) const override;
  double duration() const override { return samples_.empty() ? 0.0 : samples_.back().t; }
  std::vector<Vector2d> path() const override;

 private:
  std::vector<ReferencePoint> samples_;
};

}  // namespace spacearm
