// spacearm-cli findings end to end: the table and every run on disk; bad input refused with
// nothing written.
#include <gtest/gtest.h>

#include "cli_support.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>

namespace fs = std::filesystem;

namespace {

using spacearm::test::cli;
using spacearm::test::freshDir;
using spacearm::test::Result;
using spacearm::test::slurp;
using spacearm::test::source;

const char* kShortSquare =
    " --set reference.side_duration=1 --set reference.hold=0 --set simulation.duration=4.5 --evaluations 4 --jobs 2";

}  // namespace

TEST(FindingsCli, WritesTheTableAndEveryRunOfEachCondition) {
  const fs::path out = freshDir("findings");
  const Result r = cli("findings " + source("resources/scenarios/paper_square.json") + " --out " + out.string() + kShortSquare);
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string md = slurp(out / "findings.md");
  for (const char* condition : {"as_given", "equal_peak_torque", "within_torque_limit", "equal_rate_and_delay"}) {
    EXPECT_NE(md.find(std::string("`") + condition + "`"), std::string::npos) << condition;
    for (const char* controller : {"msac_geometric_transpose", "msac_dynamic_inverse"})
      EXPECT_TRUE(fs::exists(out / condition / controller / "metrics.json")) << condition << "/" << controller;
  }
  for (const char* condition : {"equal_peak_torque", "within_torque_limit", "equal_rate_and_delay"})
    EXPECT_TRUE(fs::exists(out / condition / "msac_dynamic_inverse" / "tune.csv")) << condition;
  // The equal-rate NMPC re-plans at MSAC's 2 ms, its torques one period late.
  const nlohmann::json fast = nlohmann::json::parse(slurp(out / "equal_rate_and_delay" / "nmpc" / "scenario.json"));
  EXPECT_EQ(fast.at("simulation").at("control_period"), 0.002);
  EXPECT_EQ(fast.at("simulation").at("delay"), "one_period");
  const std::string csv = slurp(out / "findings.csv");
  EXPECT_EQ(csv.rfind("claim,source,condition,measured,holds\n", 0), 0u) << csv;
  EXPECT_NE(r.output.find("findings in"), std::string::npos) << r.output;
  fs::remove_all(out);
}

TEST(FindingsCli, BadInputExitsTwoAndWritesNothing) {
  const fs::path out = freshDir("findings_bad");
  const std::pair<std::string, std::string> cases[] = {
      {"resources/scenarios/paper_square.json --msac sideways", "sideways"},
      {"resources/scenarios/paper_square.json --evaluations 0", "--evaluations"},
      {"resources/scenarios/paper_square.json --jobs 0", "--jobs"},
      {"resources/scenarios/no_such.json", "no_such.json"},
  };
  for (const auto& [args, named] : cases) {
    const Result r = cli("findings " + source("") + args + " --out " + out.string());
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(named), std::string::npos) << args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
}
