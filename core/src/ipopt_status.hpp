#pragma once
// Internal to the Ipopt adaptors (ocp_ipopt.cpp, planner_ipopt.cpp).
#include <IpReturnCodes.hpp>

#include <string>

namespace spacearm {
/// Ipopt's own name of an application return status, e.g. "Solve_Succeeded".
std::string ipoptStatusName(Ipopt::ApplicationReturnStatus st);
}  // namespace spacearm
