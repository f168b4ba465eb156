// The states file of `spacearm-cli model`: rows of 12 numbers (paper's arm) or an InputError.
#include <spacearm/csv.hpp>

#include <cstdlib>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace spacearm;
  const fuzz::InputFile file(fuzz::text(data, size));
  try {
    std::vector<std::string> header;
    for (const auto& row : readNumericCsv(file.path(), 12, header))
      if (row.size() != 12) std::abort();
  } catch (const InputError&) {
  }
  return 0;
}
