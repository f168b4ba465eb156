#pragma once
// What every fuzz target shares: the input as text, in a file when the reader takes a path.
#include <spacearm/scenario.hpp>

#include <cstdint>
#include <cstdio>
#include <string>
#include <unistd.h>

namespace spacearm::fuzz {

inline std::string text(const uint8_t* data, size_t size) { return std::string(reinterpret_cast<const char*>(data), size); }

/// A file holding the input, removed when it goes out of scope.
class InputFile {
 public:
  explicit InputFile(const std::string& contents) {
    path_ = "/tmp/spacearm_fuzz_" + std::to_string(::getpid()) + ".csv";
    if (FILE* f = std::fopen(path_.c_str(), "wb")) {
      std::fwrite(contents.data(), 1, contents.size(), f);
      std::fclose(f);
    }
  }
  ~InputFile() { std::remove(path_.c_str()); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace spacearm::fuzz
