#pragma once
// Running spacearm-cli from the tests: its exit status and everything it printed.
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace spacearm::test {

struct Result {
  int status;
  std::string output;  // stdout and stderr
};

inline Result cli(const std::string& args) {
  const std::string cmd = std::string(SPACEARM_CLI) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  while (size_t n = fread(buf.data(), 1, buf.size(), p)) out.append(buf.data(), n);
  const int rc = pclose(p);
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, out};
}

inline std::string source(const std::string& rel) { return std::string(SPACEARM_SOURCE_DIR) + "/" + rel; }

/// An empty place for a test's output, named after the test and this process.
inline std::filesystem::path freshDir(const std::string& name) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / ("spacearm_cli_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d;
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace spacearm::test
