// --set key.path=value: every line of the input is one override of the paper's scenario.
#include <sstream>
#include <vector>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace spacearm;
  static const std::string paper = scenarioToJson(paperScenario());
  std::vector<std::string> overrides;
  std::istringstream in(fuzz::text(data, size));
  for (std::string line; std::getline(in, line);) overrides.push_back(line);
  try {
    parseScenario(paper, "/nonexistent", overrides);
  } catch (const InputError&) {
  }
  return 0;
}
