#include <spacearm/dynamics.hpp>
#include <spacearm/dynamics_impl.hpp>
#include <spacearm/reach.hpp>

#include <algorithm>
#include <numeric>

namespace spacearm {

bool Reach::contains(const Vector2d& p, double margin) const {
  const double d = (p - centre).norm();
  return d <= r_max - margin && d >= r_min + margin;
}

Reach computeReach(const SystemParams& sys, const VectorXd& q0) {
  Reach r;
  r.centre = centreOfMass(sys, q0);
  const double M = sys.totalMass();
  // r_ee − c = R_0 r_g m_s/M + Σ_j R_j e_x (l_j Σ_{i<j} m_i + m_j (l_j − c_j))/M.
  r.virtual_links.push_back(sys.satellite.mount.norm() * sys.satellite.mass / M);
  double before = sys.satellite.mass;
  for (const LinkParams& L : sys.links) {
    r.virtual_links.push_back((L.length * before + L.mass * (L.length - L.com)) / M);
    before += L.mass;
  }
  r.r_max = std::accumulate(r.virtual_links.begin(), r.virtual_links.end(), 0.0);
  const double longest = *std::max_element(r.virtual_links.begin(), r.virtual_links.end());
  r.r_min = std::max(0.0, 2 * longest - r.r_max);
  return r;
}

std::optional<ReachViolation> firstReachViolation(const Reach& reach, const Reference& ref, double dt) {
  const double T = ref.duration();
  const int n = static_cast<int>(std::ceil(T / dt));
  for (int k = 0; k <= n; ++k) {
    const double t = std::min(T, k * dt);
    const ReferencePoint p = ref.at(t);
    if (!p.has_ee) continue;
    if (!reach.contains(p.p)) return ReachViolation{t, p.p, (p.p - reach.centre).norm()};
  }
  return std::nullopt;
}

double pointSegmentDistance(const Vector2d& a, const Vector2d& b, const Vector2d& c) {
  return detail::segmentDistance<double>(a, b, c);
}

}  // namespace spacearm
