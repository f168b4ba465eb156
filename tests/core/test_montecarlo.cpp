// Monte Carlo draws: reproducible per run, within their distributions, over the keys they
// name; bad uncertainty sections refused by name.
#include <spacearm/scenario.hpp>
#include <spacearm/study.hpp>

#include <gtest/gtest.h>

#include <cmath>

#include "test_support.hpp"

using namespace spacearm;
using spacearm::test::sourcePath;

namespace {

Scenario monteCarlo(const std::vector<std::string>& overrides = {}) {
  return loadScenario(sourcePath("resources/scenarios/paper_square_montecarlo.json"), overrides);
}

UncertainParameter uniform(const std::string& key, double low, double high) {
  UncertainParameter p;
  p.key = key;
  p.low = low;
  p.high = high;
  return p;
}

}  // namespace

TEST(MonteCarlo, TheShippedStudyDrawsEveryPlantMassAndInertiaWithinTenPercent) {
  const Scenario s = monteCarlo();
  ASSERT_FALSE(s.plant.has_value());  // the plant starts as the model
  const MonteCarloDraw d = monteCarloDraw(s, 1, 0);
  const std::vector<std::string> keys = {"plant.satellite.mass", "plant.satellite.inertia", "plant.links.0.mass",
                                         "plant.links.1.mass",   "plant.links.0.inertia",   "plant.links.1.inertia"};
  EXPECT_EQ(d.keys, keys);
  const double nominal[] = {s.system.satellite.mass,  s.system.satellite.inertia, s.system.links[0].mass,
                            s.system.links[1].mass,   s.system.links[0].inertia,  s.system.links[1].inertia};
  for (int run = 0; run < 200; ++run) {
    const MonteCarloDraw r = monteCarloDraw(s, 1, run);
    for (size_t i = 0; i < keys.size(); ++i) {
      EXPECT_GE(r.values[i], 0.9 * nominal[i] - 1e-12) << keys[i];
      EXPECT_LE(r.values[i], 1.1 * nominal[i] + 1e-12) << keys[i];
    }
  }
  // The overrides make the run's plant, and the run its own noise seed.
  std::vector<std::string> sets = d.overrides;
  const Scenario run = monteCarlo(sets);
  ASSERT_TRUE(run.plant.has_value());
  EXPECT_DOUBLE_EQ(run.plant->satellite.mass, d.values[0]);
  EXPECT_DOUBLE_EQ(run.plant->links[1].inertia, d.values[5]);
  EXPECT_EQ(run.system.satellite.mass, s.system.satellite.mass);  // the model is untouched
  EXPECT_EQ(run.disturbances.seed, s.disturbances.seed);          // run 0
  EXPECT_EQ(monteCarlo(monteCarloDraw(s, 1, 7).overrides).disturbances.seed, s.disturbances.seed + 7);
}

TEST(Percentile, InterpolatesBetweenTheSortedValuesAndIsNaNWithNone) {
  // The sorted values 1 … 5 sit at q = 0, 0.25, 0.5, 0.75, 1; in between, linearly.
  const std::vector<double> v{5, 1, 4, 2, 3};
  EXPECT_DOUBLE_EQ(percentile(v, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(percentile(v, 0.25), 2.0);
  EXPECT_DOUBLE_EQ(percentile(v, 0.5), 3.0);
  EXPECT_DOUBLE_EQ(percentile(v, 0.1), 1.4);
  EXPECT_DOUBLE_EQ(percentile(v, 0.95), 4.8);
  EXPECT_DOUBLE_EQ(percentile(v, 1.0), 5.0);
  EXPECT_DOUBLE_EQ(percentile({7.0}, 0.95), 7.0);
  EXPECT_TRUE(std::isnan(percentile({}, 0.5)));
}

TEST(MonteCarlo, ARunsDrawDependsOnTheSeedAndItsIndexOnly) {
  const Scenario s = monteCarlo();
  const MonteCarloDraw a = monteCarloDraw(s, 3, 41), b = monteCarloDraw(s, 3, 41);
  EXPECT_EQ(a.values, b.values);
  EXPECT_NE(a.values, monteCarloDraw(s, 3, 42).values);
  EXPECT_NE(a.values, monteCarloDraw(s, 4, 41).values);
}

TEST(MonteCarlo, NormalAndLognormalDrawsHaveTheirMoments) {
  Scenario s = monteCarlo();
  UncertainParameter normal;
  normal.key = "initial_state.joints.0";  // 0.4 rad
  normal.distribution = "normal";
  normal.relative = false;
  normal.std = 0.01;
  UncertainParameter lognormal = normal;
  lognormal.key = "plant.satellite.mass";
  lognormal.distribution = "lognormal";
  lognormal.relative = true;
  lognormal.std = 0.1;
  s.uncertainty.parameters = {normal, lognormal};
  const int runs = 4000;
  double sum = 0, sq = 0, log_sum = 0, log_sq = 0;
  for (int r = 0; r < runs; ++r) {
    const MonteCarloDraw d = monteCarloDraw(s, 9, r);
    sum += d.values[0];
    sq += d.values[0] * d.values[0];
    const double l = std::log(d.values[1] / s.system.satellite.mass);
    log_sum += l;
    log_sq += l * l;
  }
  const double mean = sum / runs, sd = std::sqrt(sq / runs - mean * mean);
  const double log_mean = log_sum / runs, log_sd = std::sqrt(log_sq / runs - log_mean * log_mean);
  // Four standard errors.
  EXPECT_NEAR(mean, 0.4, 4 * 0.01 / std::sqrt(runs));
  EXPECT_NEAR(sd, 0.01, 4 * 0.01 / std::sqrt(2.0 * runs));
  EXPECT_NEAR(log_mean, 0.0, 4 * 0.1 / std::sqrt(runs));
  EXPECT_NEAR(log_sd, 0.1, 4 * 0.1 / std::sqrt(2.0 * runs));
}

TEST(MonteCarlo, BadUncertaintyIsRefusedByName) {
  Scenario s = monteCarlo();
  auto refusal = [&](const UncertainParameter& p) {
    s.uncertainty.parameters = {p};
    try {
      monteCarloDraw(s, 1, 0);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(refusal(uniform("plant.links.5.mass", -0.1, 0.1)).find("uncertainty.parameters.0.key"), std::string::npos);
  EXPECT_NE(refusal(uniform("plant.satellite.weight", -0.1, 0.1)).find("not a key"), std::string::npos);
  EXPECT_NE(refusal(uniform("reference.type", -0.1, 0.1)).find("not a number"), std::string::npos);
  EXPECT_NE(refusal(uniform("initial_state.base.0", -0.1, 0.1)).find("which is 0"), std::string::npos);
  // In the file: a negative std, high below low, an unknown distribution, a spread of -100 %.
  const std::string base = "uncertainty.parameters=";
  const std::pair<std::string, std::string> bad[] = {
      {R"([{"key":"plant.satellite.mass","distribution":"normal","std":-0.1}])", "uncertainty.parameters.0.std"},
      {R"([{"key":"plant.satellite.mass","low":0.1,"high":-0.1}])", "uncertainty.parameters.0.high"},
      {R"([{"key":"plant.satellite.mass","distribution":"beta","std":1}])", "uncertainty.parameters.0.distribution"},
      {R"([{"key":"plant.satellite.mass","low":-1,"high":0}])", "uncertainty.parameters.0.low"},
      {R"([])", "uncertainty.parameters"},
      {R"([{"key":"plant.satellite.mass","low":0,"high":0.1,"sigma":1}])", "uncertainty.parameters.0.sigma"}};
  for (const auto& [value, key] : bad) {
    try {
      monteCarlo({base + value});
      ADD_FAILURE() << value;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

TEST(MonteCarlo, TheUncertaintySectionIsWrittenAndReadBack) {
  const Scenario s = monteCarlo();
  const Scenario r = parseScenario(scenarioToJson(s), s.base_dir);
  ASSERT_EQ(r.uncertainty.parameters.size(), s.uncertainty.parameters.size());
  for (size_t i = 0; i < s.uncertainty.parameters.size(); ++i) {
    EXPECT_EQ(r.uncertainty.parameters[i].key, s.uncertainty.parameters[i].key);
    EXPECT_EQ(r.uncertainty.parameters[i].low, s.uncertainty.parameters[i].low);
    EXPECT_EQ(r.uncertainty.parameters[i].high, s.uncertainty.parameters[i].high);
  }
  EXPECT_EQ(r.uncertainty.runs, s.uncertainty.runs);
  for (int run = 0; run < 5; ++run) EXPECT_EQ(monteCarloDraw(r, 2, run).values, monteCarloDraw(s, 2, run).values);
}

TEST(MonteCarlo, StudyGroupsFromTheTableEqualThoseFromTheRows) {
  // Rows of two labels, one run not completed: the table holds every metric exactly
  // (17 digits), so the groups read back are the rows' to the last bit.
  std::vector<StudyRow> rows(5);
  for (int i = 0; i < 5; ++i) {
    StudyRow& r = rows[i];
    r.label = i % 2 ? "msac:dynamic_inverse" : "nmpc";
    r.status = i == 3 ? "failed" : "ok";
    r.reason = i == 3 ? "non-finite state, \"q\"" : "";
    r.metrics.rms_error_m = 1e-4 * (1 + i) / 3.0;
    r.metrics.max_error_m = 1e-3 / (7.0 + i);
    r.metrics.max_abs_torque_Nm = Eigen::Vector2d(1.0 / 3 + i, 2.0 / 7);
    r.metrics.max_torque_rate = 100.0 / (1 + i);
  }
  const std::vector<StudyGroup> direct = studyGroups(rows);
  const std::vector<StudyGroup> read = studyGroupsFromCsv(metricsTableCsv(rows, {"run"}, {{"0"}, {"0"}, {"1"}, {"1"}, {"2"}}));
  ASSERT_EQ(direct.size(), 2u);
  ASSERT_EQ(read.size(), 2u);
  for (size_t g = 0; g < 2; ++g) {
    EXPECT_EQ(read[g].label, direct[g].label);
    EXPECT_EQ(read[g].runs, direct[g].runs);
    EXPECT_EQ(read[g].failed, direct[g].failed);
    EXPECT_EQ(read[g].names, direct[g].names);
    EXPECT_EQ(read[g].values, direct[g].values);
  }
  EXPECT_EQ(direct[0].runs, 3u);
  EXPECT_EQ(direct[1].runs, 1u);
  EXPECT_EQ(direct[1].failed, 1u);
  ASSERT_NE(direct[0].metric("rms_error_mm"), nullptr);
  EXPECT_DOUBLE_EQ((*direct[0].metric("rms_error_mm"))[1], 1e-1 * 3 / 3.0);
  EXPECT_EQ(direct[0].metric("no_such_metric"), nullptr);
  EXPECT_THROW(studyGroupsFromCsv("controller,run\nnmpc,0\n"), InputError);
}
