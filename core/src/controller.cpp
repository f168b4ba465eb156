#include <spacearm/controller.hpp>
#include <spacearm/scenario.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <mutex>
#include <sstream>

namespace spacearm {

std::string toString(ControlStatus s) {
  switch (s) {
    case ControlStatus::Ok: return "ok";
    case ControlStatus::IterationLimit: return "iteration_limit";
    case ControlStatus::TimeLimit: return "time_limit";
    case ControlStatus::SolverFailure: return "solver_failure";
    case ControlStatus::NonFinite: return "non_finite";
  }
  return "?";
}

void registerBuiltinControllers();  // the controllers that ship with the core (builtin_controllers.cpp)

namespace {
struct Registry {
  std::mutex mutex;
  std::vector<ControllerType> types;
  int generation = 0;
};
Registry& registry() {
  static Registry r;
  return r;
}
}  // namespace

void registerController(ControllerType type) {
  std::lock_guard<std::mutex> lock(registry().mutex);
  auto& types = registry().types;
  auto it = std::find_if(types.begin(), types.end(), [&](const ControllerType& t) { return t.type == type.type; });
  if (it != types.end()) *it = std::move(type);
  else types.push_back(std::move(type));
  ++registry().generation;
}

std::vector<ControllerType> registeredControllerTypes() {
  registerBuiltinControllers();
  std::lock_guard<std::mutex> lock(registry().mutex);
  return registry().types;
}

std::vector<std::string> registeredControllers() {
  std::vector<std::string> names;
  for (const ControllerType& t : registeredControllerTypes()) names.push_back(t.type);
  return names;
}

int controllerRegistryGeneration() {
  registerBuiltinControllers();
  std::lock_guard<std::mutex> lock(registry().mutex);
  return registry().generation;
}

std::unique_ptr<Controller> makeController(const Scenario& s) {
  requirePlanar(s);
  registerBuiltinControllers();
  const std::string& type = s.controller.type;
  if (type == "open_loop") return OpenLoopController::fromCsv(s.controller.torques_file, s.system.joints());
  if (type == "none") return std::make_unique<OpenLoopController>(std::vector<double>{0.0},
                                                                  std::vector<VectorXd>{VectorXd::Zero(s.system.joints())});
  ControllerFactory f;
  {
    std::lock_guard<std::mutex> lock(registry().mutex);
    for (const ControllerType& t : registry().types)
      if (t.type == type) f = t.factory;
  }
  if (!f) throw InputError("controller.type: \"" + type + "\" is not available in this build");
  return f(s);
}

std::unique_ptr<SpatialController> makeSpatialController(const Scenario& s) {
  registerBuiltinControllers();
  const std::string& type = s.controller.type;
  const int n = s.spatial ? s.spatial->joints() : 0;
  if (type == "open_loop") return SpatialOpenLoopController::fromCsv(s.controller.torques_file, n);
  if (type == "none")
    return std::make_unique<SpatialOpenLoopController>(std::vector<double>{0.0}, std::vector<VectorXd>{VectorXd::Zero(n)});
  SpatialControllerFactory f;
  bool known = false;
  {
    std::lock_guard<std::mutex> lock(registry().mutex);
    for (const ControllerType& t : registry().types)
      if (t.type == type) {
        known = true;
        f = t.spatial_factory;
      }
  }
  if (!known) throw InputError("controller.type: \"" + type + "\" is not available in this build");
  if (!f)
    throw InputError("controller.type: \"" + type +
                     "\" has no spatial form yet (system.dimension is \"spatial\"); use a type that has one, e.g. \"msac\"");
  return f(s);
}

template <class Input>
OpenLoopFor<Input>::OpenLoopFor(std::vector<double> times, std::vector<VectorXd> torques)
    : times_(std::move(times)), torques_(std::move(torques)) {}

template <class Input>
std::unique_ptr<OpenLoopFor<Input>> OpenLoopFor<Input>::fromCsv(const std::string& path, int joints) {
  std::ifstream f(path);
  if (!f) throw InputError("controller.torques: cannot open " + path);
  std::string line;
  std::vector<double> times;
  std::vector<VectorXd> torques;
  int lineno = 0;
  bool header_seen = false;
  while (std::getline(f, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::vector<double> vals;
    std::stringstream ss(line);
    std::string cell;
    bool numeric = true;
    while (std::getline(ss, cell, ',')) {
      char* end = nullptr;
      const double x = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str()) { numeric = false; break; }
      vals.push_back(x);
    }
    if (!numeric) {
      if (times.empty() && !header_seen) {  // the header, before any row
        header_seen = true;
        continue;
      }
      throw InputError(path + ":" + std::to_string(lineno) + ": expected numbers t,u1,...,u" + std::to_string(joints));
    }
    if (static_cast<int>(vals.size()) != joints + 1)
      throw InputError(path + ":" + std::to_string(lineno) + ": expected " + std::to_string(joints + 1) +
                       " columns (t,u1,...,u" + std::to_string(joints) + "), got " + std::to_string(vals.size()));
    for (double v : vals)
      if (!std::isfinite(v)) throw InputError(path + ":" + std::to_string(lineno) + ": non-finite value");
    if (!times.empty() && vals[0] <= times.back())
      throw InputError(path + ":" + std::to_string(lineno) + ": times must increase");
    times.push_back(vals[0]);
    torques.push_back(Eigen::Map<VectorXd>(vals.data() + 1, joints));
  }
  if (times.empty()) throw InputError(path + ": no torque rows");
  return std::make_unique<OpenLoopFor>(times, torques);
}

template <class Input>
ControlOutput OpenLoopFor<Input>::compute(const Input& in) {
  ControlOutput out;
  // Zero-order hold: the last row at or before t (the first row before it starts).
  auto it = std::upper_bound(times_.begin(), times_.end(), in.t + 1e-12);
  const size_t k = it == times_.begin() ? 0 : static_cast<size_t>(it - times_.begin() - 1);
  out.torque = torques_[k];
  return out;
}

template class OpenLoopFor<ControlInput>;
template class OpenLoopFor<SpatialControlInput>;

std::string solverMethodName(const std::string& method) {
  if (method == "rti") return "RTI";
  if (method == "sqp") return "SQP";
  if (method == "ipopt") return "Ipopt";
  return method;
}

std::string controllerDisplayName(const ControllerSpec& c) {
  // The method is named when it is not the default, so that runs of two methods differ.
  if (c.type == "nmpc") return c.nmpc.solver.method == "ipopt" ? "NMPC" : "NMPC " + solverMethodName(c.nmpc.solver.method);
  if (c.type == "msac") {
    if (c.msac.jacobian == "geometric_transpose") return "MSAC J_Mᵀ";
    if (c.msac.jacobian == "geometric_inverse") return "MSAC J_M⁻¹";
    if (c.msac.jacobian == "dynamic_transpose") return "MSAC J_Dynᵀ";
    return "MSAC J_Dyn⁻¹";
  }
  if (c.type == "open_loop") return "Open loop";
  if (c.type == "none") return "No control";
  for (const ControllerType& t : registeredControllerTypes())
    if (t.type == c.type && !t.label.empty()) return t.label;
  return c.type;
}

}  // namespace spacearm
