#pragma once
#include <spacearm/model.hpp>
#include <spacearm/scenario.hpp>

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

inline std::string sourcePath(const std::string& rel) { return std::string(SPACEARM_SOURCE_DIR) + "/" + rel; }

}  // namespace spacearm::test
