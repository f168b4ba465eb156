#include <spacearm/controller.hpp>
#include <spacearm/msac.hpp>
#include <spacearm/nmpc.hpp>
#include <spacearm/scenario.hpp>

#include <mutex>

namespace spacearm {

void registerBuiltinControllers() {
  static std::once_flag once;
  std::call_once(once, [] {
    registerController("nmpc", [](const Scenario& s) {
      const bool ff = s.reference.type == "planned" && s.reference.feedforward;
      return std::make_unique<NmpcController>(s.system, s.controller.nmpc, ff);
    });
    registerController("msac", [](const Scenario& s) {
      if (s.reference.type == "joint")
        throw InputError("controller.type: \"msac\" tracks end-effector references; reference.type \"joint\" needs \"nmpc\"");
      const bool ff = s.reference.type == "planned" && s.reference.feedforward;
      return std::make_unique<MsacController>(s.system, s.controller.msac, ff);
    });
  });
}

}  // namespace spacearm
