#include <spacearm/dynamics.hpp>
#include <spacearm/dynamics_impl.hpp>
#include <spacearm/reach.hpp>

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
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

double dynamicSingularValue(const SystemParams& sys, const VectorXd& q) {
  const MatrixXd J = dynamicJacobian(sys, q).topRows(2);
  return Eigen::JacobiSVD<MatrixXd>(J).singularValues().minCoeff();
}

std::optional<SingularityMargin> dynamicSingularityMargin(const SystemParams& sys, const VectorXd& q0,
                                                          const Reference& ref, double dt) {
  if (!ref.at(0).has_ee) return std::nullopt;
  const int n = sys.joints();
  constexpr double kGain = 20.0;     // [1/s] pulls the motion back onto the reference
  constexpr double kDamping = 1e-2;  // [m] bounds the joint rates right at a singularity
  constexpr double kLost = 1e-2;     // [m] beyond this the arm no longer follows the reference
  SingularityMargin out;
  VectorXd q = q0;
  out.sigma_min = dynamicSingularValue(sys, q);
  out.q = q;
  // q̇ of the zero-momentum motion with joint rates dq: the base's rows of M v vanish.
  auto rate = [&](const VectorXd& at, double t) {
    const ReferencePoint r = ref.at(t);
    const MatrixXd J = dynamicJacobian(sys, at).topRows(2);
    const Vector2d e = r.p - endEffector(sys, at);
    const Eigen::Matrix2d JJt = J * J.transpose() + kDamping * kDamping * Eigen::Matrix2d::Identity();
    const VectorXd dq = J.transpose() * JJt.ldlt().solve(r.v + kGain * e);
    const MatrixXd M = massMatrix(sys, at);
    VectorXd v(3 + n);
    v.tail(n) = dq;
    v.head<3>() = -M.topLeftCorner<3, 3>().ldlt().solve(M.topRightCorner(3, n) * dq);
    return v;
  };
  // Steps of at most dt that end on the reference's key times: its velocity jumps at a
  // corner, and a step across the jump would cut the corner.
  const double T = ref.duration();
  std::vector<double> grid{0.0};
  std::vector<double> keys = ref.keyTimes();
  keys.push_back(T);
  std::sort(keys.begin(), keys.end());
  for (const double key : keys) {
    if (!(key > grid.back() + 1e-9) || key > T + 1e-9) continue;
    const double from = grid.back();
    const int pieces = std::max(1, static_cast<int>(std::ceil((key - from) / dt - 1e-9)));
    for (int i = 1; i <= pieces; ++i) grid.push_back(from + (key - from) * i / pieces);
  }
  for (size_t k = 0; k + 1 < grid.size(); ++k) {
    const double t = grid[k], h = grid[k + 1] - grid[k];
    // RK4 on the configuration (for this planar model q̇ = v).
    const VectorXd k1 = rate(q, t), k2 = rate(q + 0.5 * h * k1, t + 0.5 * h), k3 = rate(q + 0.5 * h * k2, t + 0.5 * h),
                   k4 = rate(q + h * k3, t + h);
    q += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    const double sigma = dynamicSingularValue(sys, q);
    if (sigma < out.sigma_min) {
      out.sigma_min = sigma;
      out.t = t + h;
      out.q = q;
    }
    out.worst_tracking_m = std::max(out.worst_tracking_m, (ref.at(t + h).p - endEffector(sys, q)).norm());
    // Past a singularity (or out of reach) the motion stops following: what it met so far
    // is the answer.
    if (out.worst_tracking_m > kLost) break;
  }
  return out;
}

double pointSegmentDistance(const Vector2d& a, const Vector2d& b, const Vector2d& c) {
  return detail::segmentDistance<double, 2>(a, b, c);
}

}  // namespace spacearm
