#pragma once
// The checks the planar and the spatial models make of their parameters and arguments,
// with the messages the scenario reader passes on.
#include <Eigen/Core>

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace spacearm::detail {

[[noreturn]] inline void fail(const std::string& what) { throw std::invalid_argument(what); }

inline void positive(double x, const std::string& name) {
  if (!std::isfinite(x) || x <= 0) {
    std::ostringstream os;
    os << name << ": expected a positive finite number, got " << x;
    fail(os.str());
  }
}

/// One positive limit per joint.
inline void checkTorqueLimits(const Eigen::VectorXd& torque_limit, int joints) {
  if (torque_limit.size() != joints) {
    std::ostringstream os;
    os << "torque_limit: expected " << joints << " values, got " << torque_limit.size();
    fail(os.str());
  }
  for (int i = 0; i < torque_limit.size(); ++i) positive(torque_limit[i], "torque_limit." + std::to_string(i));
}

inline void checkSize(const Eigen::VectorXd& x, int n, const char* name) {
  if (x.size() != n) {
    std::ostringstream os;
    os << name << ": expected size " << n << ", got " << x.size();
    fail(os.str());
  }
}

}  // namespace spacearm::detail
