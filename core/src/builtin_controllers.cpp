#include <mutex>

namespace spacearm {

// Each in its own file, with its factory and its parameters.
void registerNmpc();
void registerMsac();
void registerPd();

void registerBuiltinControllers() {
  static std::once_flag once;
  std::call_once(once, [] {
    registerNmpc();
    registerMsac();
    registerPd();
  });
}

}  // namespace spacearm
