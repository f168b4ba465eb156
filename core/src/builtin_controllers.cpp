#include <spacearm/controller.hpp>

#include <mutex>

namespace spacearm {

void registerBuiltinControllers() {
  static std::once_flag once;
  std::call_once(once, [] {});
}

}  // namespace spacearm
