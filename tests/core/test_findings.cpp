// The paper's findings checked on a short square: each condition runs what it says (the
// bound, the rate, the delay), and each verdict follows from the runs' own metrics.
#include <spacearm/findings.hpp>
#include <spacearm/tune.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>

using namespace spacearm;

namespace {

/// The paper's square at 1 s a side with no hold: four corners in 4.5 s.
Scenario shortSquare() {
  Scenario s = paperScenario();
  s.reference.side_duration = 1.0;
  s.reference.hold = 0.0;
  s.simulation.duration = 4.5;
  return s;
}

const FindingsResult& shortSquareFindings() {
  static const FindingsResult r = [] {
    FindingsSpec spec;
    spec.evaluations = 6;
    spec.jobs = 2;
    return checkFindings(shortSquare(), spec);
  }();
  return r;
}

const FindingsRun& runOf(const FindingsResult& r, const std::string& condition, const std::string& label) {
  for (const FindingsRun& run : r.runs)
    if (run.condition == condition && run.controller.label == label) return run;
  throw std::runtime_error("no run " + condition + " " + label);
}

}  // namespace

/// Each condition runs within its bound, at its rate and delay.
static void checkConditions(const FindingsResult& r) {
  ASSERT_EQ(r.conditions.size(), 4u);
  ASSERT_EQ(r.descriptions.size(), 4u);
  // NMPC and two MSAC variants as given and at equal rate; the two variants tuned twice more.
  EXPECT_EQ(r.runs.size(), 3u + 2u + 2u + 3u);
  const Metrics& nmpc = runOf(r, "as_given", "nmpc").run.metrics();
  const double limit = paperScenario().system.torque_limit.minCoeff();
  for (const FindingsRun& run : r.runs) {
    const Metrics& m = run.run.metrics();
    EXPECT_TRUE(m.completed) << run.condition << " " << run.controller.label;
    EXPECT_EQ(m.corner_times_s.size(), 4u);
    if (run.condition == "as_given") {
      EXPECT_TRUE(run.tune_csv.empty());
      EXPECT_EQ(m.delay_s, 0.0);
    }
    if (run.condition == "equal_rate_and_delay") {
      // Both at MSAC's own period, each torque acting one period late.
      EXPECT_DOUBLE_EQ(m.control_period_s, 0.002) << run.controller.label;
      EXPECT_DOUBLE_EQ(m.delay_s, 0.002) << run.controller.label;
    }
    if (!run.tune_csv.empty() && run.within_bound) {
      const double bound = run.condition == "equal_peak_torque" ? peakTorque(nmpc) : limit;
      EXPECT_LE(peakTorque(m), bound) << run.condition << " " << run.controller.label;
      EXPECT_NE(run.tuned.find("controller.gains.kp0 = "), std::string::npos) << run.tuned;
      // The gains the note names are the kept run's own.
      const std::string key = "controller.gains.kp0 = ";
      const double kp0 = std::strtod(run.tuned.c_str() + run.tuned.find(key) + key.size(), nullptr);
      EXPECT_NEAR(kp0, run.run.scenario().controller.msac.gains.kp0, 1e-3 * kp0) << run.tuned;
    }
    if (!run.within_bound) {
      EXPECT_NE(run.tuned.find("no run within"), std::string::npos) << run.tuned;
    }
  }
  // The tuned MSAC's gains differ from the scenario's: the search moved.
  const Scenario& tuned = runOf(r, "within_torque_limit", "msac:dynamic_inverse").run.scenario();
  EXPECT_NE(tuned.controller.msac.gains.kp0, paperScenario().controller.msac.gains.kp0);
}

/// Every tracking verdict follows from the runs' corner errors.
static void checkVerdicts(const FindingsResult& r) {
  std::map<std::string, int> tracking;
  for (const Finding& f : r.findings) {
    EXPECT_FALSE(f.source.empty()) << f.claim;
    EXPECT_NE(std::find(r.conditions.begin(), r.conditions.end(), f.condition), r.conditions.end()) << f.condition;
    if (f.claim == "NMPC tracks the reference better than MSAC") {
      ++tracking[f.condition];
      const std::string nmpc_condition = f.condition == "equal_rate_and_delay" ? f.condition : "as_given";
      const double nmpc = runOf(r, nmpc_condition, "nmpc").run.metrics().corner_rms_error_m;
      double best = INFINITY;
      for (const FindingsRun& run : r.runs)
        if (run.condition == f.condition && run.controller.type == "msac" && run.within_bound)
          best = std::min(best, run.run.metrics().corner_rms_error_m);
      EXPECT_EQ(f.decided, std::isfinite(best)) << f.condition;
      if (f.decided) {
        EXPECT_EQ(f.holds, nmpc < best) << f.condition << ": " << f.measured;
      }
    }
    if (f.claim.rfind("MSAC with the inverse of the dynamic Jacobian", 0) == 0 && f.decided) {
      const double inverse = runOf(r, f.condition, "msac:dynamic_inverse").run.metrics().corner_rms_error_m;
      const double transpose = runOf(r, f.condition, "msac:geometric_transpose").run.metrics().corner_rms_error_m;
      EXPECT_EQ(f.holds, inverse < transpose) << f.condition;
    }
    if (f.claim == "MSAC's torques reach the joints' limit at the corners") {
      const double limit = paperScenario().system.torque_limit.minCoeff();
      const bool reach = peakTorque(runOf(r, "as_given", "msac:dynamic_inverse").run.metrics()) >= 0.99 * limit &&
                         peakTorque(runOf(r, "as_given", "msac:geometric_transpose").run.metrics()) >= 0.99 * limit;
      EXPECT_EQ(f.holds, reach);
    }
  }
  // One tracking verdict per condition.
  EXPECT_EQ(tracking.size(), r.conditions.size());
  for (const auto& [condition, count] : tracking) EXPECT_EQ(count, 1) << condition;
  const std::string md = findingsMarkdown(shortSquare(), r);
  EXPECT_NE(md.find("Archives of Control Sciences"), std::string::npos);
  EXPECT_NE(md.find("| the paper's claim |"), std::string::npos);
  // A table cell never breaks its row: "|u|" is escaped.
  EXPECT_EQ(md.find("peak |u|"), std::string::npos);
  const std::string csv = findingsCsv(r);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), static_cast<long>(r.findings.size()) + 1);
}

TEST(Findings, EachConditionRunsAsItSaysAndEachVerdictFollowsFromItsRuns) {
  // Both checks on one computation of the findings (a test runs in a process of its own).
  const FindingsResult& r = shortSquareFindings();
  checkConditions(r);
  checkVerdicts(r);
}

TEST(Findings, RefusesAReferenceWithoutCornersAndAnUnknownVariant) {
  Scenario circle = shortSquare();
  circle.reference.type = "circle";
  FindingsSpec spec;
  spec.evaluations = 4;
  try {
    checkFindings(circle, spec);
    ADD_FAILURE() << "a circle was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("corners"), std::string::npos) << e.what();
  }
  spec.msac_variants = {"dynamic_sideways"};
  try {
    checkFindings(shortSquare(), spec);
    ADD_FAILURE() << "an unknown variant was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("dynamic_sideways"), std::string::npos) << e.what();
  }
}
