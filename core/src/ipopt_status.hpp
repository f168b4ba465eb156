#pragma once
// Internal to the Ipopt adaptors (ocp_ipopt.cpp, planner_ipopt.cpp).
#include <IpReturnCodes.hpp>

#include <mutex>
#include <string>

namespace spacearm {
/// Held around every use of Ipopt (creation, solves, destruction): Debian's sequential
/// MUMPS, Ipopt's linear solver, keeps global state and crashes when two threads use it.
std::mutex& ipoptMutex();
/// Ipopt's own name of an application return status, e.g. "Solve_Succeeded".
std::string ipoptStatusName(Ipopt::ApplicationReturnStatus st);
}  // namespace spacearm
