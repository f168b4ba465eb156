// Dynamic singularities: the margin predicted before a run against the one the run meets,
// and the warning for a reference that leads through one.
#include <spacearm/reach.hpp>
#include <spacearm/simulation.hpp>

#include <gtest/gtest.h>

#include <Eigen/LU>

#include <algorithm>

#include "test_support.hpp"

using namespace spacearm;
using spacearm::test::sourcePath;

TEST(Singularity, ThePredictedMarginIsWhatTheNmpcRunMeets) {
  // NMPC tracks the square to a few hundredths of a millimetre from rest, so its joints
  // follow the zero-momentum motion the prediction integrates: the same σ_min along it.
  const Scenario s = loadScenario(sourcePath("resources/scenarios/paper_square.json"));
  const auto predicted = dynamicSingularityMargin(s.system, s.initial.q, *makeReference(s));
  ASSERT_TRUE(predicted);
  // Its 20 ms steps follow the square to a fraction of a millimetre: σ changes by about
  // 1e-4 m/rad per millimetre here, so that is far closer than the margin needs.
  EXPECT_LT(predicted->worst_tracking_m, 5e-4);
  Simulation sim(s);
  sim.run();
  const Metrics m = sim.metrics();
  EXPECT_NEAR(predicted->sigma_min, m.min_dynamic_singular_value, 2e-4);
  EXPECT_GT(m.min_dynamic_singular_value, s.simulation.singularity_warning);  // the paper's square keeps clear
  for (const auto& w : sim.warnings()) EXPECT_EQ(w.find("singularity"), std::string::npos) << w;
  // The run's value is the smallest over its instants.
  double smallest = 1e9;
  for (const Sample& x : sim.samples()) smallest = std::min(smallest, dynamicSingularValue(s.system, x.x.q));
  EXPECT_EQ(smallest, m.min_dynamic_singular_value);
  EXPECT_EQ(Metrics::fromJson(m.json()).min_dynamic_singular_value, m.min_dynamic_singular_value);
}

TEST(Singularity, AReferenceThatStretchesTheArmIsWarnedOfBeforeTheRun) {
  // Outward from the start, towards the rim of the reach: the free-floating arm meets its
  // dynamic singularity (J*'s translational rows lose rank) before the end of the line.
  Scenario s = loadScenario(sourcePath("resources/scenarios/paper_square.json"));
  s.reference.type = "polyline";
  s.reference.waypoints = {Vector2d(1.55, 0.38)};
  s.reference.speed = 0.05;
  s.simulation.allow_unreachable = true;
  s.simulation.duration = 1.0;
  const auto margin = dynamicSingularityMargin(s.system, s.initial.q, *makeReference(s));
  ASSERT_TRUE(margin);
  EXPECT_LT(margin->sigma_min, s.simulation.singularity_warning);
  // Where it is, J*'s translational rows are (nearly) rank one.
  const MatrixXd J = dynamicJacobian(s.system, margin->q).topRows(2);
  EXPECT_LT(std::abs(J.determinant()) / J.squaredNorm(), 0.02);
  Simulation sim(s);
  const auto& w = sim.warnings();
  EXPECT_TRUE(std::any_of(w.begin(), w.end(), [](const std::string& x) {
    return x.find("passes near a dynamic singularity") != std::string::npos;
  }));
  // Switched off, nothing is said.
  s.simulation.singularity_warning = 0;
  const Simulation quiet(s);
  EXPECT_TRUE(std::none_of(quiet.warnings().begin(), quiet.warnings().end(), [](const std::string& x) {
    return x.find("singularity") != std::string::npos;
  }));
  // A joint motion has no end-effector path to follow.
  s.reference.type = "joint";
  s.reference.target_joints = Vector2d(0.5, -0.3);
  EXPECT_FALSE(dynamicSingularityMargin(s.system, s.initial.q, *makeReference(s)));
}
