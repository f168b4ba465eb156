// The reference registry: the factory of each reference type (the planner's library adds
// "planned").
#include <spacearm/dynamics.hpp>
#include <spacearm/scenario.hpp>

#include <algorithm>
#include <map>
#include <mutex>

namespace spacearm {

namespace {
struct ReferenceRegistry {
  std::mutex mutex;
  std::map<std::string, ReferenceFactory> factories;
};

Vector2d referenceStart(const Scenario& s) {
  return s.reference.start ? *s.reference.start : endEffector(s.system, s.initial.q);
}

ReferenceRegistry& referenceRegistry() {
  static ReferenceRegistry registry;
  static const bool builtins = [] {
    std::map<std::string, ReferenceFactory>& f = registry.factories;
    f["square"] = [](const Scenario& s) -> std::unique_ptr<Reference> {
      const ReferenceSpec& R = s.reference;
      return makeSquare(referenceStart(s), R.side, R.side_duration, R.heading_deg, R.ccw, R.hold);
    };
    f["circle"] = [](const Scenario& s) -> std::unique_ptr<Reference> {
      const ReferenceSpec& R = s.reference;
      return std::make_unique<CircleReference>(referenceStart(s), R.radius, R.centre_deg, R.period, R.ccw, R.hold);
    };
    f["polyline"] = [](const Scenario& s) -> std::unique_ptr<Reference> {
      const ReferenceSpec& R = s.reference;
      std::vector<Vector2d> pts{referenceStart(s)};
      pts.insert(pts.end(), R.waypoints.begin(), R.waypoints.end());
      std::vector<double> d = R.segment_durations;
      if (d.empty())
        for (size_t i = 1; i < pts.size(); ++i) d.push_back(std::max(0.1, (pts[i] - pts[i - 1]).norm() / R.speed));
      return std::make_unique<PolylineReference>(pts, d, R.time_law, R.hold);
    };
    f["joint"] = [](const Scenario& s) -> std::unique_ptr<Reference> {
      const ReferenceSpec& R = s.reference;
      return std::make_unique<JointReference>(s.initial.q.tail(s.system.joints()), R.target_joints, R.duration,
                                              R.time_law, R.hold);
    };
    return true;
  }();
  (void)builtins;
  return registry;
}
}  // namespace

void registerReference(const std::string& type, ReferenceFactory factory) {
  ReferenceRegistry& r = referenceRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  r.factories[type] = std::move(factory);
}

std::vector<std::string> registeredReferences() {
  ReferenceRegistry& r = referenceRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  std::vector<std::string> types;
  for (const auto& f : r.factories) types.push_back(f.first);
  return types;
}

std::unique_ptr<Reference> makeReference(const Scenario& s) {
  requirePlanar(s);
  ReferenceFactory factory;
  {
    ReferenceRegistry& r = referenceRegistry();
    std::lock_guard<std::mutex> lock(r.mutex);
    auto it = r.factories.find(s.reference.type);
    if (it != r.factories.end()) factory = it->second;
  }
  if (!factory) {
    if (s.reference.type == "planned")
      throw InputError("reference.type: \"planned\" needs the optimal planner, which this program does not serve "
                       "(link spacearm::planner and call registerPlanner())");
    throw InputError("reference.type: unknown type \"" + s.reference.type + "\"");
  }
  try {
    return factory(s);
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("reference: ") + e.what());
  }
}

}  // namespace spacearm
