#pragma once
/// The planner's starting point, for a planar or a spatial system (internal to the planner
/// library): a joint-space path from the start (straight, or through one via point if the
/// straight path enters a keep-out zone or a low-manipulability region), its final angles
/// adjusted so that the end effector reaches an end-effector target, followed while the
/// base moves so that the momentum stays zero (the base's pose is then a geometric phase
/// of the path). The system-specific pieces are the overloads endPoint,
/// zeroMomentumVelocity, advance and pathConstraints.
#include "planner_spatial.hpp"
#include "planner_transcription.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <random>
#include <utility>
#include <vector>

namespace spacearm::planning {

/// The end-effector point of configuration q.
Vector2d endPoint(const SystemParams& sys, const VectorXd& q);
Vector3d endPoint(const SpatialSystem& sys, const VectorXd& q);
/// The velocity (size of v) with joint rates dq and the base moving so that the momentum
/// is zero: the base rows of M v vanish.
VectorXd zeroMomentumVelocity(const SystemParams& sys, const VectorXd& q, const VectorXd& dq);
VectorXd zeroMomentumVelocity(const SpatialSystem& sys, const VectorXd& q, const VectorXd& dq);
/// The configuration after moving with velocity v for ds (a spatial attitude along its
/// rate and back onto the unit sphere).
VectorXd advance(const SystemParams& sys, const VectorXd& q, const VectorXd& v, double ds);
VectorXd advance(const SpatialSystem& sys, const VectorXd& q, const VectorXd& v, double ds);

/// A piecewise-linear path in joint space through waypoints, by its normalized arc length σ ∈ [0, 1].
struct JointPath {
  std::vector<VectorXd> pts;
  std::vector<double> cum;  ///< arc length at each waypoint, normalized to end at 1
  explicit JointPath(std::vector<VectorXd> p) : pts(std::move(p)) {
    cum.assign(pts.size(), 0.0);
    for (size_t i = 1; i < pts.size(); ++i) cum[i] = cum[i - 1] + (pts[i] - pts[i - 1]).norm();
    const double L = cum.back();
    for (double& c : cum) c = L > 0 ? c / L : 0.0;
    if (L == 0 && cum.size() > 1) cum.back() = 1.0;
  }
  size_t segment(double sigma) const {
    size_t i = 1;
    while (i + 1 < pts.size() && sigma > cum[i]) ++i;
    return i;
  }
  VectorXd at(double sigma) const {
    const size_t i = segment(sigma);
    const double len = cum[i] - cum[i - 1];
    const double w = len > 0 ? std::clamp((sigma - cum[i - 1]) / len, 0.0, 1.0) : 1.0;
    return pts[i - 1] + w * (pts[i] - pts[i - 1]);
  }
  /// dθ/dσ on the segment holding σ.
  VectorXd tangent(double sigma) const {
    const size_t i = segment(sigma);
    const double len = cum[i] - cum[i - 1];
    return len > 0 ? VectorXd((pts[i] - pts[i - 1]) / len) : VectorXd(VectorXd::Zero(pts[0].size()));
  }
};

/// The configurations along a joint path with the base moving so that the momentum stays
/// zero, at σ = i/S, i = 0..S (a midpoint rule in σ).
template <class System>
std::vector<VectorXd> followPath(const System& sys, const VectorXd& q0, const JointPath& path, int S) {
  std::vector<VectorXd> qs(S + 1);
  qs[0] = q0;
  VectorXd q = q0;
  const double ds = 1.0 / S;
  for (int i = 0; i < S; ++i) {
    const double sg = i * ds;
    const VectorXd k1 = zeroMomentumVelocity(sys, q, path.tangent(sg + 0.25 * ds));
    const VectorXd k2 = zeroMomentumVelocity(sys, advance(sys, q, k1, 0.5 * ds), path.tangent(sg + 0.5 * ds));
    q = advance(sys, q, k2, ds);
    q.tail(sys.joints()) = path.at(sg + ds);
    qs[i + 1] = q;
  }
  return qs;
}

/// Adjusts the last waypoint (the final joint angles) so that the end effector ends at the
/// target: Levenberg-Marquardt with finite-difference Jacobians of the whole path (the base's
/// final pose depends on the path, so this is not the fixed-base inverse kinematics).
template <class System, class Point>
void solveFinalJoints(const System& sys, const VectorXd& q0, std::vector<VectorXd>& pts, const Point& target,
                      int iterations, int S) {
  constexpr int D = Point::RowsAtCompileTime;
  using Square = Eigen::Matrix<double, D, D>;
  const int n = sys.joints();
  auto endAt = [&](const std::vector<VectorXd>& p) -> Point {
    return endPoint(sys, followPath(sys, q0, JointPath(p), S).back());
  };
  Point e = target - endAt(pts);
  double lambda2 = 1e-3;
  for (int it = 0; it < iterations && e.norm() > 1e-7; ++it) {
    MatrixXd J(D, n);
    for (int j = 0; j < n; ++j) {
      std::vector<VectorXd> p = pts;
      p.back()[j] += 1e-6;
      J.col(j) = (endAt(p) - (target - e)) / 1e-6;
    }
    for (int tries = 0; tries < 8; ++tries) {
      const Square JJt = J * J.transpose() + lambda2 * Square::Identity();
      VectorXd step = J.transpose() * JJt.ldlt().solve(e);
      const double mx = step.cwiseAbs().maxCoeff();
      if (mx > 0.5) step *= 0.5 / mx;
      std::vector<VectorXd> p = pts;
      p.back() += step;
      const Point e2 = target - endAt(p);
      if (e2.norm() < e.norm()) {
        pts = p;
        e = e2;
        lambda2 = std::max(1e-12, lambda2 / 10);
        break;
      }
      lambda2 *= 10;
    }
  }
}

/// How badly a path violates the keep-out zones and the manipulability bound (0 if not at all).
template <class System, class Spec>
double pathPenalty(const System& sys, const Spec& spec, const std::vector<VectorXd>& qs) {
  double pen = 0;
  VectorXd c;
  const int nobs = static_cast<int>(spec.obstacles.size()) * sys.joints();
  for (size_t i = 1; i < qs.size(); ++i) {
    pathConstraints(sys, spec, qs[i], c);
    for (int r = 0; r < c.size(); ++r) {
      const double weight = r < nobs ? 1.0 : 10.0;
      if (c[r] < 0.02) pen += weight * (0.02 - c[r]) * (0.02 - c[r]);
    }
  }
  return pen / qs.size();
}

/// The joint waypoints of the starting path: from the start's angles to the target's (an
/// end-effector target: angles that reach it along the followed path), through a via
/// point if the straight path violates the path constraints. `S` substeps follow the path.
template <class System, class Spec, class Point>
std::vector<VectorXd> jointWaypoints(const System& sys, const Spec& spec, const VectorXd& q0, bool target_is_ee,
                                     const Point& target_ee, const VectorXd& target_joints, int S) {
  const int n = sys.joints();
  const VectorXd th0 = q0.tail(n);
  std::vector<VectorXd> pts{th0, target_is_ee ? th0 : target_joints};
  if (target_is_ee) solveFinalJoints(sys, q0, pts, target_ee, 40, S);
  double best = pathPenalty(sys, spec, followPath(sys, q0, JointPath(pts), S / 4));
  if (best > 0) {
    // Via points: the midpoint moved along a deterministic set of directions and distances.
    std::vector<VectorXd> bestPts = pts;
    const VectorXd mid = 0.5 * (pts.front() + pts.back());
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> uni(-1.0, 1.0);
    for (int c = 0; c < 60 && best > 0; ++c) {
      VectorXd dir(n);
      for (int i = 0; i < n; ++i) dir[i] = uni(rng);
      const double scale = 0.3 + 1.7 * (c / 60.0);
      std::vector<VectorXd> cand{pts.front(), mid + scale * dir, pts.back()};
      if (target_is_ee) solveFinalJoints(sys, q0, cand, target_ee, 6, S / 4);
      const double pen = pathPenalty(sys, spec, followPath(sys, q0, JointPath(cand), S / 4));
      if (pen < best) {
        best = pen;
        bestPts = cand;
      }
    }
    pts = bestPts;
    if (target_is_ee) solveFinalJoints(sys, q0, pts, target_ee, 20, S);
  }
  return pts;
}

}  // namespace spacearm::planning
