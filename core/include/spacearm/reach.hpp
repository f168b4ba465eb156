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

/// σ_min of the translational rows of the dynamic Jacobian J_Dyn (eq. 21; the generalized
/// Jacobian J*) at q: the end effector's slowest direction per unit joint rate [m/rad] when
/// the momentum is zero. It vanishes at a dynamic singularity, where the free-floating
/// arm cannot move its end effector in some direction whatever its joints do.
double dynamicSingularValue(const SystemParams& sys, const VectorXd& q);

/// The smallest dynamicSingularValue along the motion that follows the reference from q0
/// at zero momentum: resolved rates θ̇ = J⁺(ṙ_ref + k (r_ref − r_ee)) (k = 20/s, J the
/// translational J_Dyn, damped near σ = 0), the base moving so that the momentum stays
/// zero, in RK4 steps of at most dt that end on the reference's key times; the instant and
/// the configuration where it occurs, up to where the motion stops following the reference
/// (1 cm off: a singularity crossed, or out of reach). What a controller tracking the
/// reference will meet, known before the run; 20 ms steps cost a run about a tenth of the
/// paper's NMPC run and follow its square to 0.25 mm.
struct SingularityMargin {
  double sigma_min = 0;  ///< [m/rad]
  double t = 0;
  VectorXd q;
  double worst_tracking_m = 0;  ///< the resolved-rate motion's largest departure from the reference
};
/// nullopt for a reference without an end-effector path (a joint motion).
std::optional<SingularityMargin> dynamicSingularityMargin(const SystemParams& sys, const VectorXd& q0,
                                                          const Reference& ref, double dt = 0.02);

/// Distance from point c to the segment [a, b] (a link's clearance from a keep-out zone's
/// centre).
double pointSegmentDistance(const Vector2d& a, const Vector2d& b, const Vector2d& c);

}  // namespace spacearm
