#pragma once
#include <spacearm/model.hpp>
#include <spacearm/scenario.hpp>

#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace spacearm::test {

/// The paper's planar 2-link system.
inline SystemParams paperSystem() { return paperScenario().system; }

/// A randomised n-link system with physical parameters.
inline SystemParams randomSystem(int n, unsigned seed) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> u(0.2, 1.5);
  SystemParams s;
  s.satellite.mass = 5 + 10 * u(g);
  s.satellite.inertia = 0.2 * u(g);
  s.satellite.mount = Vector2d(0.3 * u(g), 0.1 * (u(g) - 0.8));
  for (int i = 0; i < n; ++i) {
    LinkParams l;
    l.mass = u(g);
    l.length = 0.4 * u(g);
    l.inertia = 0.05 * u(g);
    l.com = l.length * (0.2 + 0.5 * (u(g) - 0.2) / 1.3);
    s.links.push_back(l);
  }
  s.torque_limit = VectorXd::Constant(n, 50);
  return s;
}

/// The model variants every generic check runs over.
inline std::vector<std::pair<std::string, SystemParams>> systemVariants() {
  return {{"paper", paperSystem()},
          {"n1", randomSystem(1, 11)},
          {"n3", randomSystem(3, 12)},
          {"n5", randomSystem(5, 13)}};
}

inline VectorXd randomVector(int n, unsigned seed, double scale = 1.0) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> u(-scale, scale);
  VectorXd x(n);
  for (int i = 0; i < n; ++i) x[i] = u(g);
  return x;
}

/// A planar system as a spatial one: joint axes along z, links along their x axes, the
/// out-of-plane principal moments chosen freely (any keep the motion planar), so that a base
/// moving in x, y and yaw moves as the planar model's.
inline SpatialSystem spatialFromPlanar(const SystemParams& planar) {
  auto entries = [](double xx, double yy, double zz) { return (Vector6d() << xx, yy, zz, 0, 0, 0).finished(); };
  SpatialSystem sys;
  sys.satellite.mass = planar.satellite.mass;
  sys.satellite.inertia = entries(0.3, 0.25, planar.satellite.inertia);
  Vector3d origin(planar.satellite.mount.x(), planar.satellite.mount.y(), 0);
  for (const LinkParams& L : planar.links) {
    SpatialLink l;
    l.joint_origin = origin;
    l.joint_axis = Vector3d::UnitZ();
    l.mass = L.mass;
    l.com = Vector3d(L.com, 0, 0);
    l.inertia = entries(0.7 * L.inertia, 0.9 * L.inertia, L.inertia);
    sys.links.push_back(l);
    origin = Vector3d(L.length, 0, 0);
  }
  sys.ee = origin;
  sys.torque_limit = planar.torque_limit;
  return sys;
}
/// The spatial q of a planar [x_s, y_s, Θ_s, θ…]: the attitude a yaw by Θ_s.
inline VectorXd spatialConfiguration(const VectorXd& qp) {
  const int n = static_cast<int>(qp.size()) - 3;
  VectorXd q = VectorXd::Zero(7 + n);
  q << qp[0], qp[1], 0, std::cos(0.5 * qp[2]), 0, 0, std::sin(0.5 * qp[2]), qp.tail(n);
  return q;
}
/// The spatial v of a planar [vx, vy, ω, θ̇…] (ω about the body z axis).
inline VectorXd spatialVelocity(const VectorXd& vp) {
  const int n = static_cast<int>(vp.size()) - 3;
  VectorXd v = VectorXd::Zero(6 + n);
  v[0] = vp[0];
  v[1] = vp[1];
  v[5] = vp[2];
  v.tail(n) = vp.tail(n);
  return v;
}

/// Central finite difference of a vector function f at x (columns per input).
template <typename F>
MatrixXd numericJacobian(F f, const VectorXd& x, double h = 1e-6) {
  const VectorXd f0 = f(x);
  MatrixXd J(f0.size(), x.size());
  for (int i = 0; i < x.size(); ++i) {
    VectorXd xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    J.col(i) = (f(xp) - f(xm)) / (2 * h);
  }
  return J;
}

inline std::string sourcePath(const std::string& rel) { return std::string(SPACEARM_SOURCE_DIR) + "/" + rel; }

}  // namespace spacearm::test
