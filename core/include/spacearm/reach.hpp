#pragma once
/// The free-floating reachable set (Vafa & Dubowsky's virtual manipulator): with zero
/// momentum the system's centre of mass c stays put and r_ee − c is a chain of virtual
/// links of fixed lengths, so the end effector stays in the annulus
/// r_min ≤ |r_ee − c| ≤ r_max.
#include <spacearm/model.hpp>
#include <spacearm/reference.hpp>

#include <optional>

namespace spacearm {

struct Reach {
  Vector2d centre;                  ///< system centre of mass c [m]
  std::vector<double> virtual_links;  ///< satellite's, then one per link [m]
  double r_min = 0, r_max = 0;      ///< annulus radii about c [m]
  bool contains(const Vector2d& p, double margin = 0.0) const;
};

/// Virtual link lengths: satellite |r_g| m_s/M; link j (l_j Σ_{i<j} m_i + m_j (l_j − c_j))/M,
/// the sum over the satellite and the links before j.
Reach computeReach(const SystemParams& sys, const VectorXd& q0);

struct ReachViolation {
  double t;
  Vector2d point;
  double distance;  ///< |p − c|
};
/// The first time the reference's end-effector path leaves the reachable annulus,
/// checked every `dt` seconds; nullopt if it stays inside.
std::optional<ReachViolation> firstReachViolation(const Reach& reach, const Reference& ref, double dt = 0.001);

/// Distance from point c to the segment [a, b] (a link's clearance from a keep-out zone's
/// centre).
double pointSegmentDistance(const Vector2d& a, const Vector2d& b, const Vector2d& c);

}  // namespace spacearm
