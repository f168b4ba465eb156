// The open-loop controller's torque file (t,u1,u2): rows or an InputError; its torques
// are finite at any time asked.
#include <spacearm/controller.hpp>

#include <cstdlib>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace spacearm;
  const fuzz::InputFile file(fuzz::text(data, size));
  try {
    auto c = OpenLoopController::fromCsv(file.path(), 2);
    const State x = paperScenario().initial;
    for (const double t : {-1.0, 0.0, 0.5, 1e9}) {
      ControlInput in;
      in.t = t;
      in.state = &x;
      if (!c->compute(in).torque.allFinite()) std::abort();
    }
  } catch (const InputError&) {
  }
  return 0;
}
