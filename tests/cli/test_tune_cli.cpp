// spacearm-cli tune end to end: every run kept, the table, the tuned scenario that reads
// back and reproduces its best run; bad input refused with nothing written.
#include <gtest/gtest.h>

#include "cli_support.hpp"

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

using spacearm::test::cli;
using spacearm::test::Result;
using spacearm::test::slurp;

Result tuneCli(const std::string& args) {
  return cli("tune " + spacearm::test::source("resources/scenarios/paper_square.json") + " " + args);
}

}  // namespace

TEST(TuneCli, KeepsEveryRunAndWritesATunedScenarioThatReproducesTheBest) {
  const fs::path out = fs::temp_directory_path() / ("spacearm_tune_cli_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const Result r = tuneCli("--out " + out.string() +
                            " --controllers msac:dynamic_inverse --vary controller.gains.kd0=5:200 --evaluations 9 "
                            "--constraint peak_torque\\<=30 --set simulation.duration=3 --jobs 2");
  ASSERT_EQ(r.status, 0) << r.output;
  const fs::path dir = out / "msac_dynamic_inverse";
  const std::string csv = slurp(dir / "tune.csv");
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
  EXPECT_NE(slurp(out / "tune.md").find("controller.gains.kd0"), std::string::npos);
  // The tuned scenario runs to the best run's metrics, bit for bit.
  const fs::path again = out / "again";
  const std::string run = std::string(SPACEARM_CLI) + " run " + (dir / "best.json").string() + " --out " + again.string() +
                          " > /dev/null 2>&1";
  ASSERT_EQ(std::system(run.c_str()), 0);
  const nlohmann::json metrics = nlohmann::json::parse(slurp(again / "metrics.json"));
  bool matched = false;
  for (int i = 0; i < rows && !matched; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "eval_%03d", i);
    const nlohmann::json m = nlohmann::json::parse(slurp(dir / name / "metrics.json"));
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
    const Result r = tuneCli("--out " + out.string() + " " + args);
    EXPECT_EQ(r.status, 2) << args << ": " << r.output;
    EXPECT_NE(r.output.find(named), std::string::npos) << args << ": " << r.output;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
}
