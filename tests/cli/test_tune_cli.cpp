// spacearm-cli tune end to end: every run kept, the table, the tuned scenario that reads
// back and reproduces its best run; bad input refused with nothing written.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace {

struct Outcome {
  int status;
  std::string output;
};

Outcome tuneCli(const std::string& args) {
  const std::string cmd = std::string(SPACEARM_CLI) + " tune " + std::string(SPACEARM_SOURCE_DIR) +
                          "/resources/scenarios/paper_square.json " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  while (size_t n = fread(buf.data(), 1, buf.size(), p)) out.append(buf.data(), n);
  const int rc = pclose(p);
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, out};
}

std::string read(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace

TEST(TuneCli, KeepsEveryRunAndWritesATunedScenarioThatReproducesTheBest) {
  const fs::path out = fs::temp_directory_path() / ("spacearm_tune_cli_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const Outcome r = tuneCli("--out " + out.string() +
                            " --controllers msac:dynamic_inverse --vary controller.gains.kd0=5:200 --evaluations 9 "
                            "--constraint peak_torque\\<=30 --set simulation.duration=3 --jobs 2");
  ASSERT_EQ(r.status, 0) << r.output;
  const fs::path dir = out / "msac_dynamic_inverse";
  const std::string csv = read(dir / "tune.csv");
  int rows = -1;  // the header
  for (char c : csv) rows += c == '\n';
  EXPECT_GE(rows, 5);  // the grid at least
  EXPECT_LE(rows, 9);
  for (int i = 0; i < rows; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "eval_%03d", i);
    EXPECT_TRUE(fs::exists(dir / name / "metrics.json")) << name;
  }
  ASSERT_TRUE(fs::exists(dir / "best.json"));
  EXPECT_NE(read(out / "tune.md").find("controller.gains.kd0"), std::string::npos);
  // The tuned scenario runs to the best run's metrics, bit for bit.
  const fs::path again = out / "again";
  const std::string run = std::string(SPACEARM_CLI) + " run " + (dir / "best.json").string() + " --out " + again.string() +
                          " > /dev/null 2>&1";
  ASSERT_EQ(std::system(run.c_str()), 0);
  const nlohmann::json metrics = nlohmann::json::parse(read(again / "metrics.json"));
  bool matched = false;
  for (int i = 0; i < rows && !matched; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "eval_%03d", i);
    const nlohmann::json m = nlohmann::json::parse(read(dir / name / "metrics.json"));
    // Timings differ from run to run; the error and the torques do not.
    matched = m.at("rms_error_m") == metrics.at("rms_error_m") && m.at("max_abs_torque_Nm") == metrics.at("max_abs_torque_Nm");
  }
  EXPECT_TRUE(matched) << metrics;
  fs::remove_all(out);
}

TEST(TuneCli, BadInputExitsTwoAndWritesNothing) {
  const fs::path out = fs::temp_directory_path() / ("spacearm_tune_cli_bad_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const std::pair<std::string, std::string> cases[] = {
      {"--vary controller.gains.kd0=5", "KEY=LOW:HIGH"},
      {"--vary controller.no_such=1:2 --controllers msac:dynamic_inverse", "controller.no_such"},
      {"--constraint peak_torque=3", "peak_torque<=X"},
      {"--objective fastest", "--objective"},
      {"--evaluations 0", "--evaluations"},
  };
  for (const auto& [args, named] : cases) {
    const Outcome r = tuneCli("--out " + out.string() + " " + args);
    EXPECT_EQ(r.status, 2) << args << ": " << r.output;
    EXPECT_NE(r.output.find(named), std::string::npos) << args << ": " << r.output;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
}
