// The scenario reader: any text gives a resolved scenario or an InputError, and a resolved
// scenario is written and read back to itself.
#include <cstdlib>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace spacearm;
  try {
    const Scenario s = parseScenario(fuzz::text(data, size), "/nonexistent");
    const std::string written = scenarioToJson(s);
    if (scenarioToJson(parseScenario(written, "/nonexistent")) != written) std::abort();
  } catch (const InputError&) {
  }
  return 0;
}
