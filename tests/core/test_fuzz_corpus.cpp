// The fuzz targets' corpora (seeds and every finding) replayed in the ordinary build: each
// input gives a valid result or an InputError, never another exception.
#include <spacearm/csv.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/simulation.hpp>
#include <spacearm/spatial_simulation.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "test_support.hpp"

using namespace spacearm;
namespace fs = std::filesystem;

namespace {

std::vector<std::pair<std::string, std::string>> corpus(const std::string& target) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& e : fs::directory_iterator(test::sourcePath("tests/fuzz/corpus/" + target))) {
    std::ifstream f(e.path(), std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    out.push_back({e.path().filename().string(), ss.str()});
  }
  return out;
}

}  // namespace

TEST(FuzzCorpus, ScenarioInputsReadOrAreRefused) {
  int read = 0;
  for (const auto& [name, text] : corpus("fuzz_scenario")) {
    try {
      const Scenario s = parseScenario(text, "/nonexistent");
      const std::string written = scenarioToJson(s);
      EXPECT_EQ(scenarioToJson(parseScenario(written, "/nonexistent")), written) << name;
      ++read;
    } catch (const InputError&) {
    }
  }
  EXPECT_GT(read, 0);
}

TEST(FuzzCorpus, OverridesApplyOrAreRefused) {
  const std::string paper = scenarioToJson(paperScenario());
  for (const auto& [name, text] : corpus("fuzz_set")) {
    std::vector<std::string> overrides;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) overrides.push_back(line);
    try {
      parseScenario(paper, "/nonexistent", overrides);
    } catch (const InputError& e) {
      // The first finding: a bare word of bytes that are not UTF-8 (it crashed the reader).
      if (name == "regression_not_utf8") {
        EXPECT_NE(std::string(e.what()).find("UTF-8"), std::string::npos) << e.what();
      }
    }
  }
}

TEST(FuzzCorpus, StateFilesReadOrAreRefused) {
  for (const auto& [name, text] : corpus("fuzz_states_csv")) {
    const std::string path = (fs::temp_directory_path() / ("spacearm_corpus_" + name)).string();
    std::ofstream(path, std::ios::binary) << text;
    try {
      std::vector<std::string> header;
      for (const auto& row : readNumericCsv(path, 12, header)) EXPECT_EQ(row.size(), 12u) << name;
    } catch (const InputError&) {
    }
    fs::remove(path);
  }
}

TEST(FuzzCorpus, RunInputsRunOrAreRefusedWithFiniteTorques) {
  // Among them a stiff scenario (a 5.6 m link, the base at 8 m/s) whose first NMPC call
  // spends its whole cold-start budget: the run goes on, on the torques it has.
  int ran = 0;
  for (const auto& [name, text] : corpus("fuzz_run")) {
    try {
      const Scenario s = parseScenario(text, "/nonexistent");
      if (s.reference.type == "planned") continue;
      checkControllerTiming(s);
      if (s.spatial) {
        SpatialSimulation sim(s);
        for (int k = 0; k < 5 && !sim.finished(); ++k) EXPECT_TRUE(sim.step().u.allFinite()) << name << " step " << k;
        ++ran;
        continue;
      }
      Simulation sim(s);
      for (int k = 0; k < 5 && !sim.finished(); ++k) EXPECT_TRUE(sim.step().u.allFinite()) << name << " step " << k;
      ++ran;
    } catch (const InputError&) {
    }
  }
  EXPECT_GE(ran, 5);
}
