#pragma once
/// What the planner's messages are written with: the key they name and fixed-point numbers.
#include <spacearm/model.hpp>

#include <iomanip>
#include <sstream>
#include <string>

namespace spacearm::planning {

/// The scenario key the planner's messages name.
inline constexpr const char* kPlannerKey = "reference.planner";

/// x with `digits` decimals.
inline std::string fixed(double x, int digits = 3) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(digits) << x;
  return os.str();
}

/// "(p_1, …, p_n)", each with `digits` decimals.
inline std::string fixed(const VectorXd& p, int digits = 3) {
  std::string out = "(";
  for (int i = 0; i < p.size(); ++i) out += (i ? ", " : "") + fixed(p[i], digits);
  return out + ")";
}

}  // namespace spacearm::planning
