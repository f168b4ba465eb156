#include "test_support.hpp"

#include <spacearm/dynamics.hpp>
#include <spacearm/files.hpp>
#include <spacearm/reach.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/simulation.hpp>

#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/resource.h>

using namespace spacearm;
using namespace spacearm::test;

namespace {
const std::string kExample = R"({
  "schema": "spacearm.scenario/1",
  "name": "paper_square",
  "system": {
    "dimension": "planar",
    "satellite": { "mass": 12.9, "inertia": 0.208, "mount": [0.327, 0.0] },
    "links": [
      { "mass": 4.5, "inertia": 0.32,  "length": 0.62, "com": 0.31 },
      { "mass": 1.5, "inertia": 0.049, "length": 0.60, "com": 0.30 }
    ],
    "torque_limit": 50.0
  },
  "initial_state": { "base": [0, 0, 0], "joints": [0.4, -0.2], "base_velocity": [0, 0, 0], "joint_velocity": [0, 0] },
  "reference": { "type": "square", "side": 0.2, "side_duration": 5.0, "heading_deg": 180, "direction": "ccw", "hold": 2.0 },
  "controller": { "type": "open_loop", "torques": "torques.csv" },
  "simulation": { "duration": 22.0, "step": 0.001, "control_period": 0.05 }
})";

/// The message of the InputError that parsing `text` with `sets` throws ("" if none).
std::string errorOf(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    parseScenario(text, "/tmp", sets);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Scenario, IssueExampleLoadsAsIs) {
  const Scenario s = parseScenario(kExample, "/data");
  EXPECT_EQ(s.system.joints(), 2);
  EXPECT_DOUBLE_EQ(s.system.satellite.mass, 12.9);
  EXPECT_DOUBLE_EQ(s.system.links[1].inertia, 0.049);
  EXPECT_DOUBLE_EQ(s.system.torque_limit[1], 50.0);
  EXPECT_DOUBLE_EQ(s.initial.q[3], 0.4);
  EXPECT_EQ(s.controller.type, "open_loop");
  EXPECT_EQ(s.controller.torques_file, "/data/torques.csv");
  EXPECT_EQ(s.reference.type, "square");
  EXPECT_FALSE(s.plant.has_value());
}

TEST(Scenario, ShippedPaperScenarioMatchesTheBuiltInOne) {
  const Scenario file = loadScenario(sourcePath("resources/scenarios/paper_square.json"));
  const Scenario code = paperScenario();
  EXPECT_TRUE(massMatrix(file.system, file.initial.q).isApprox(massMatrix(code.system, code.initial.q)));
  EXPECT_TRUE(file.initial.q.isApprox(code.initial.q));
  EXPECT_EQ(file.reference.type, code.reference.type);
  EXPECT_DOUBLE_EQ(file.reference.side, code.reference.side);
  EXPECT_DOUBLE_EQ(file.simulation.duration, code.simulation.duration);
  EXPECT_EQ(file.controller.type, "nmpc");
  EXPECT_DOUBLE_EQ(file.controller.nmpc.horizon, 1.0);
  EXPECT_EQ(file.controller.nmpc.intervals, 20);
  EXPECT_DOUBLE_EQ(file.controller.nmpc.weights.ee_position.x(), 10.0);
}

TEST(Scenario, ResolvedJsonRoundTrips) {
  Scenario s = parseScenario(kExample, "/data", {"plant.links=[{\"mass\": 5.85}, {}]", "disturbances.torque_noise_std=[0.1,0.2]"});
  const std::string once = scenarioToJson(s);
  const Scenario back = parseScenario(once, "/data");
  EXPECT_EQ(scenarioToJson(back), once);
  ASSERT_TRUE(back.plant.has_value());
  EXPECT_DOUBLE_EQ(back.plant->links[0].mass, 5.85);
  EXPECT_DOUBLE_EQ(back.plant->links[1].mass, 1.5);
  EXPECT_DOUBLE_EQ(back.disturbances.torque_noise_std[1], 0.2);
  for (const std::string type : {"circle", "nmpc", "msac"}) {
    Scenario v = paperScenario();
    if (type == "circle") v.reference.type = "circle";
    else v.controller.type = type;
    EXPECT_EQ(scenarioToJson(parseScenario(scenarioToJson(v))), scenarioToJson(v)) << type;
  }
}

TEST(Scenario, OverridesAddressNestedKeysAndArrayElements) {
  const Scenario s = parseScenario(kExample, "/data", {"system.links.1.mass=2", "simulation.duration=3",
                                                        "reference.direction=cw"});
  EXPECT_DOUBLE_EQ(s.system.links[1].mass, 2.0);
  EXPECT_DOUBLE_EQ(s.simulation.duration, 3.0);
  EXPECT_FALSE(s.reference.ccw);
  EXPECT_NE(errorOf(kExample, {"system.links.5.mass=2"}).find("system.links.5"), std::string::npos);
  EXPECT_NE(errorOf(kExample, {"nonsense"}).find("key.path=value"), std::string::npos);
}

struct BadInput {
  std::string override_or_text;
  std::string must_mention;
};

TEST(Scenario, EveryBadInputClassNamesTheKey) {
  const std::vector<BadInput> cases = {
      {"system.satelite={}", "system.satelite: unknown key"},
      {"system.links.0.colour=1", "system.links.0.colour: unknown key"},
      {"system.links.0.mass=\"heavy\"", "system.links.0.mass: expected a number"},
      {"system.links.0.mass=-1", "system.links.0.mass: expected a positive number"},
      {"system.links.1.inertia=0", "system.links.1.inertia: expected a positive number"},
      {"system.links.0.length=0", "system.links.0.length"},
      {"system.links.0.com=0.9", "system.links.0.com: expected a distance within the link"},
      {"simulation.step=0", "simulation.step: expected a positive number"},
      {"simulation.control_period=0.0015", "simulation.control_period: expected a whole multiple"},
      {"initial_state.joints=[0.4]", "initial_state.joints: expected 2 numbers, got 1"},
      {"system.torque_limit=[50]", "system.torque_limit: expected 2 numbers"},
      {"system.satellite.mount=[1e999, 0]", "system.satellite.mount: expected a finite number"},
      {"controller={\"type\":\"nmpc\",\"horizon\":0}", "controller.horizon: expected a positive number"},
      {"controller={\"type\":\"nmpc\",\"intervals\":0}", "controller.intervals: expected an integer >= 1"},
      {"controller={\"type\":\"nmpc\",\"weights\":{\"ee_position\":[-1,10]}}", "controller.weights.ee_position.0: expected a non-negative"},
      {"controller={\"type\":\"msac\",\"jacobian\":\"pseudo\"}", "controller.jacobian: expected one of"},
      {"reference.radius=0.1", "reference.radius: unknown key"},
      {"schema=\"other\"", "schema: expected \"spacearm.scenario/1\""},
      {"system.dimension=\"spatial\"", "system.dimension"},
  };
  for (const auto& c : cases) {
    const std::string e = errorOf(kExample, {c.override_or_text});
    EXPECT_NE(e.find(c.must_mention), std::string::npos) << c.override_or_text << " gave: \"" << e << "\"";
  }
  EXPECT_NE(errorOf("{ \"schema\": ").find("malformed JSON"), std::string::npos);
  EXPECT_NE(errorOf("[1, 2]").find("expected an object"), std::string::npos);
  std::string huge = kExample;
  huge.replace(huge.find("0.327"), 5, "1e999");
  EXPECT_NE(errorOf(huge).find("number overflow"), std::string::npos);
  try {
    loadScenario("/nonexistent/scenario.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/scenario.json"), std::string::npos);
  }
}

TEST(Reach, PaperStartIsWithinTheVirtualManipulatorsReach) {
  const Scenario s = paperScenario();
  const Reach r = computeReach(s.system, s.initial.q);
  EXPECT_NEAR(r.r_max, 1.296, 5e-4);
  EXPECT_NEAR((endEffector(s.system, s.initial.q) - r.centre).norm(), 1.283, 5e-4);
  EXPECT_DOUBLE_EQ(r.r_min, 0.0);
  // The virtual chain sums to r_ee − c for any configuration with the CoM as origin.
  for (unsigned k = 0; k < 10; ++k) {
    const VectorXd q = randomVector(5, 300 + k, 3.0);
    const Reach rk = computeReach(s.system, q);
    EXPECT_LE((endEffector(s.system, q) - rk.centre).norm(), rk.r_max + 1e-12);
  }
  // Stretched straight out along the mount, the arm reaches exactly r_max.
  VectorXd straight = VectorXd::Zero(5);
  EXPECT_NEAR((endEffector(s.system, straight) - computeReach(s.system, straight).centre).norm(), r.r_max, 1e-12);
}

TEST(Reach, OutwardSquareIsRefusedInwardAccepted) {
  Scenario s = paperScenario();
  s.controller.type = "none";
  EXPECT_NO_THROW(Simulation{s});
  s.reference.heading_deg = 0;  // +x first: out of reach after about 14 mm
  try {
    Simulation sim(s);
    FAIL() << "an unreachable square was accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("leaves the reachable set at t = 0.3"), std::string::npos) << m;
    EXPECT_NE(m.find("allow_unreachable"), std::string::npos) << m;
  }
  const Reach r = computeReach(s.system, s.initial.q);
  const auto v = firstReachViolation(r, *makeReference(s));
  ASSERT_TRUE(v.has_value());
  EXPECT_NEAR((v->point - endEffector(s.system, s.initial.q)).norm(), 0.014, 0.001);
  s.simulation.allow_unreachable = true;
  s.simulation.duration = 0.1;
  Simulation sim(s);
  // Beyond the rim of the reach the arm would have to pass its dynamic singularity first.
  ASSERT_EQ(sim.warnings().size(), 2u);
  EXPECT_NE(sim.warnings()[0].find("reachable set"), std::string::npos);
  EXPECT_NE(sim.warnings()[1].find("passes near a dynamic singularity"), std::string::npos);
}

TEST(References, SquareCornersSpeedsAndPreview) {
  const Vector2d start(1.486, 0.36);
  auto sq = makeSquare(start, 0.2, 5.0, 180, true, 2.0);
  EXPECT_DOUBLE_EQ(sq->duration(), 22.0);
  EXPECT_TRUE(sq->at(5.0).p.isApprox(start + Vector2d(-0.2, 0), 1e-12));
  EXPECT_TRUE(sq->at(10.0).p.isApprox(start + Vector2d(-0.2, -0.2), 1e-12));
  EXPECT_TRUE(sq->at(15.0).p.isApprox(start + Vector2d(0, -0.2), 1e-12));
  EXPECT_TRUE(sq->at(21.0).p.isApprox(start, 1e-12));
  EXPECT_TRUE(sq->at(2.5).v.isApprox(Vector2d(-0.04, 0), 1e-12));
  EXPECT_TRUE(sq->at(7.5).v.isApprox(Vector2d(0, -0.04), 1e-12));
  EXPECT_TRUE(sq->at(21.0).v.isZero());
  const auto pv = sq->preview(4.0, 0.05, 21);
  ASSERT_EQ(pv.size(), 21u);
  EXPECT_NEAR(pv[20].t, 5.0, 1e-12);
  EXPECT_TRUE(pv[20].p.isApprox(sq->at(5.0).p, 1e-12));
}

TEST(References, VelocityAndAccelerationAreDerivativesOfPosition) {
  const Vector2d start(1.4, 0.3);
  std::vector<std::unique_ptr<Reference>> refs;
  refs.push_back(std::make_unique<CircleReference>(start, 0.1, 180, 8, true, 1));
  refs.push_back(std::make_unique<PolylineReference>(std::vector<Vector2d>{start, start + Vector2d(-0.2, 0.05), start},
                                                     std::vector<double>{3, 4}, TimeLaw::Quintic, 1));
  refs.push_back(std::make_unique<PolylineReference>(std::vector<Vector2d>{start, start + Vector2d(-0.2, 0.05)},
                                                     std::vector<double>{3}, TimeLaw::Trapezoidal, 1));
  const double h = 1e-5;
  for (const auto& r : refs)
    for (double t : {0.4, 1.3, 2.2, 3.7, 5.1}) {
      const ReferencePoint a = r->at(t), p = r->at(t + h), m = r->at(t - h);
      EXPECT_LT((a.v - (p.p - m.p) / (2 * h)).norm(), 1e-6) << t;
      EXPECT_LT((a.a - (p.v - m.v) / (2 * h)).norm(), 1e-4) << t;
    }
  JointReference j(Eigen::Vector2d(0.4, -0.2), Eigen::Vector2d(1.0, 0.3), 4.0, TimeLaw::Quintic, 1.0);
  EXPECT_TRUE(j.at(4.0).q.isApprox(Eigen::Vector2d(1.0, 0.3)));
  EXPECT_LT((j.at(2.0).dq - (j.at(2.0 + h).q - j.at(2.0 - h).q) / (2 * h)).norm(), 1e-6);
  EXPECT_TRUE(j.at(0.0).dq.isZero());
}

TEST(Scenario, KeepOutZonesOfAnyReferenceAreKeptAndTheirClearanceMeasured) {
  Scenario s = parseScenario(kExample, "/data",
                             {"reference.obstacles=[{\"center\": [0.6, 0.5], \"radius\": 0.05}]", "controller={\"type\": \"none\"}",
                              "simulation.duration=0.5"});
  ASSERT_EQ(s.reference.planner.obstacles.size(), 1u);
  const Scenario back = parseScenario(scenarioToJson(s), "/data");
  ASSERT_EQ(back.reference.planner.obstacles.size(), 1u);
  EXPECT_DOUBLE_EQ(back.reference.planner.obstacles[0].radius, 0.05);
  // At rest the arm stays put: the clearance is the distance of link 1 (from r_g along 0.4
  // rad) or link 2 to (0.6, 0.5), less the radius, by hand.
  Simulation sim(s);
  sim.run();
  const Vector2d c(0.6, 0.5), j1(0.327, 0), j2 = j1 + 0.62 * Vector2d(std::cos(0.4), std::sin(0.4)),
                 ee = j2 + 0.6 * Vector2d(std::cos(0.2), std::sin(0.2));
  auto dist = [](const Vector2d& a, const Vector2d& b, const Vector2d& p) {
    const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    return (a + t * (b - a) - p).norm();
  };
  const double expected = std::min(dist(j1, j2, c), dist(j2, ee, c)) - 0.05;
  EXPECT_NEAR(sim.metrics().obstacle_clearance_m, expected, 1e-9);
  EXPECT_NE(sim.metrics().json().find("min_obstacle_clearance_m"), std::string::npos);
  // A planned reference keeps them in its planner section, and the other key is unknown there.
  EXPECT_NE(errorOf(kExample, {"reference={\"type\": \"planned\", \"planner\": {\"target\": {\"ee\": [1.4, 0.3]}}, \"obstacles\": []}"})
                .find("reference.obstacles: unknown key"),
            std::string::npos);
}

TEST(Scenario, LinksAreAddedAndRemovedWithEveryPerJointValue) {
  Scenario s = parseScenario(kExample, "/data",
                             {"plant.links=[{\"mass\": 5}, {}]", "disturbances.torque_noise_std=[0.1, 0.2]",
                              "system.torque_limit=[40, 30]"});
  const Scenario three = withLinkAdded(s);
  EXPECT_EQ(three.system.joints(), 3);
  EXPECT_EQ(three.plant->joints(), 3);
  EXPECT_DOUBLE_EQ(three.system.links[2].length, s.system.links[1].length);
  EXPECT_DOUBLE_EQ(three.system.torque_limit[0], 40);
  EXPECT_DOUBLE_EQ(three.system.torque_limit[2], 30);
  EXPECT_EQ(three.initial.q.size(), 6);
  EXPECT_DOUBLE_EQ(three.initial.q[3], 0.4);
  EXPECT_DOUBLE_EQ(three.initial.q[5], 0.0);
  EXPECT_EQ(three.disturbances.torque_noise_std.size(), 3);
  // The result is a valid scenario: it reads back and simulates.
  Scenario back = parseScenario(scenarioToJson(three), "/data");
  EXPECT_EQ(scenarioToJson(back), scenarioToJson(three));
  back.controller.type = "none";
  back.simulation.duration = 0.1;
  back.simulation.allow_unreachable = true;
  EXPECT_NO_THROW(Simulation{back});
  const Scenario two = withLastLinkRemoved(three);
  EXPECT_EQ(scenarioToJson(two), scenarioToJson(s));
  const Scenario one = withLastLinkRemoved(two);
  EXPECT_EQ(one.system.joints(), 1);
  EXPECT_THROW(withLastLinkRemoved(one), InputError);
}

namespace {
/// kExample under NMPC with the given solver settings (JSON object text).
std::string nmpcWithSolver(const std::string& solver) {
  return "controller={\"type\": \"nmpc\", \"solver\": " + solver + "}";
}
}  // namespace

TEST(Scenario, SolverMethodBudgetAndPredictionAreStrict) {
  const std::vector<BadInput> cases = {
      {nmpcWithSolver("{\"method\": \"newton\"}"), "controller.solver.method: expected one of \"ipopt\", \"rti\", \"sqp\""},
      {nmpcWithSolver("{\"budget\": \"cpu\"}"), "controller.solver.budget: expected one of \"iterations\", \"wall_clock\""},
      {nmpcWithSolver("{\"prediction\": \"partial\"}"), "controller.solver.prediction: expected one of \"reduced\", \"full\""},
      {nmpcWithSolver("{\"method\": 1}"), "controller.solver.method: expected a string"},
      {nmpcWithSolver("{\"hessian\": \"exact\"}"), "controller.solver.hessian: \"exact\""},
      {nmpcWithSolver("{\"hessian\": \"exact\", \"prediction\": \"reduced\"}"), "set prediction to \"full\""},
  };
  for (const auto& c : cases) {
    const std::string e = errorOf(kExample, {c.override_or_text});
    EXPECT_NE(e.find(c.must_mention), std::string::npos) << c.override_or_text << " gave: \"" << e << "\"";
  }
  const Scenario s = parseScenario(kExample, "/data", {nmpcWithSolver("{\"hessian\": \"exact\", \"prediction\": \"full\"}")});
  EXPECT_EQ(s.controller.nmpc.solver.hessian, "exact");
  EXPECT_EQ(s.controller.nmpc.solver.prediction, "full");
  const Scenario d = parseScenario(kExample, "/data", {"controller={\"type\": \"nmpc\"}"});
  EXPECT_EQ(d.controller.nmpc.solver.method, "ipopt");
  EXPECT_EQ(d.controller.nmpc.solver.budget, "iterations");
  EXPECT_EQ(d.controller.nmpc.solver.prediction, "reduced");
}

TEST(Scenario, NmpcControlPeriodMayNotExceedTheShootingInterval) {
  // T/N = 1 / 40 = 0.025 s against a 0.05 s control period: both numbers are named.
  const std::string e = errorOf(kExample, {"controller={\"type\": \"nmpc\", \"horizon\": 1, \"intervals\": 40}"});
  EXPECT_EQ(e.rfind("simulation.control_period: ", 0), 0u) << e;
  EXPECT_NE(e.find("0.025"), std::string::npos) << e;
  EXPECT_NE(e.find("0.05"), std::string::npos) << e;
  // Equal (up to rounding: 0.3 / 6 is 0.049999999999999996) and shorter periods are kept.
  EXPECT_EQ(errorOf(kExample, {"controller={\"type\": \"nmpc\", \"horizon\": 0.3, \"intervals\": 6}"}), "");
  EXPECT_EQ(errorOf(kExample, {"controller={\"type\": \"nmpc\", \"horizon\": 1, \"intervals\": 40}",
                               "simulation.control_period=0.025"}),
            "");
  EXPECT_EQ(errorOf(kExample, {"controller={\"type\": \"nmpc\", \"horizon\": 2, \"intervals\": 20}"}), "");
  // Other controllers keep their own timing.
  EXPECT_EQ(errorOf(kExample, {"controller={\"type\": \"msac\"}", "simulation.control_period=0.2"}), "");
  // A scenario built in code gets the same check.
  Scenario s = paperScenario();
  s.controller.nmpc.intervals = 40;
  EXPECT_THROW(checkControllerTiming(s), InputError);
  s.simulation.control_period = 0.025;
  EXPECT_NO_THROW(checkControllerTiming(s));
}

TEST(Scenario, WallClockBudgetMustFitInTheControlPeriod) {
  const std::string e = errorOf(kExample, {nmpcWithSolver("{\"budget\": \"wall_clock\", \"max_time_ms\": 60}")});
  EXPECT_EQ(e.rfind("controller.solver.max_time_ms: ", 0), 0u) << e;
  EXPECT_NE(e.find("60"), std::string::npos) << e;
  EXPECT_NE(e.find("50"), std::string::npos) << e;
  EXPECT_EQ(errorOf(kExample, {nmpcWithSolver("{\"budget\": \"wall_clock\", \"max_time_ms\": 50}")}), "");
  // An iterations budget never stops for time, so any max_time_ms is allowed.
  EXPECT_EQ(errorOf(kExample, {nmpcWithSolver("{\"budget\": \"iterations\", \"max_time_ms\": 60}")}), "");
}

TEST(Scenario, DelayIsNoneOnePeriodOrSecondsOnThePlantGrid) {
  const Scenario none = parseScenario(kExample, "/data");
  EXPECT_EQ(none.simulation.delay, "none");
  EXPECT_DOUBLE_EQ(none.simulation.delayFor(0.05), 0.0);
  // --set takes a bare word as a string and a number as a number.
  const Scenario one = parseScenario(kExample, "/data", {"simulation.delay=one_period"});
  EXPECT_EQ(one.simulation.delay, "one_period");
  EXPECT_DOUBLE_EQ(one.simulation.delayFor(0.05), 0.05);
  const Scenario secs = parseScenario(kExample, "/data", {"simulation.delay=0.004"});
  EXPECT_EQ(secs.simulation.delay, "seconds");
  EXPECT_DOUBLE_EQ(secs.simulation.delay_seconds, 0.004);
  EXPECT_DOUBLE_EQ(secs.simulation.delayFor(0.05), 0.004);
  EXPECT_EQ(parseScenario(kExample, "/data", {"simulation.delay=0"}).simulation.delay, "none");
  EXPECT_EQ(parseScenario(kExample, "/data", {"simulation.delay=none"}).simulation.delay, "none");
  const std::vector<BadInput> cases = {
      {"simulation.delay=0.0015", "simulation.delay: expected a whole multiple of simulation.step"},
      {"simulation.delay=-0.001", "simulation.delay: expected a non-negative number"},
      {"simulation.delay=two_periods", "simulation.delay: expected \"none\", \"one_period\" or a non-negative number"},
      {"simulation.delay=true", "simulation.delay: expected \"none\", \"one_period\" or a non-negative number"},
      {"simulation.delay=[0.001]", "simulation.delay: expected \"none\""},
  };
  for (const auto& c : cases) {
    const std::string e = errorOf(kExample, {c.override_or_text});
    EXPECT_NE(e.find(c.must_mention), std::string::npos) << c.override_or_text << " gave: \"" << e << "\"";
  }
  // A multiple of a finer step is fine.
  EXPECT_EQ(errorOf(kExample, {"simulation.step=0.0005", "simulation.delay=0.0015"}), "");
}

TEST(Scenario, NewSolverAndDelayKeysRoundTrip) {
  Scenario s = paperScenario();
  s.controller.nmpc.solver.method = "rti";
  s.controller.nmpc.solver.budget = "wall_clock";
  s.controller.nmpc.solver.prediction = "full";
  s.controller.nmpc.solver.hessian = "exact";
  s.simulation.delay = "seconds";
  s.simulation.delay_seconds = 0.004;
  const std::string once = scenarioToJson(s);
  const Scenario back = parseScenario(once);
  EXPECT_EQ(scenarioToJson(back), once);
  EXPECT_EQ(back.controller.nmpc.solver.method, "rti");
  EXPECT_EQ(back.controller.nmpc.solver.budget, "wall_clock");
  EXPECT_EQ(back.controller.nmpc.solver.prediction, "full");
  EXPECT_EQ(back.controller.nmpc.solver.hessian, "exact");
  EXPECT_EQ(back.simulation.delay, "seconds");
  EXPECT_DOUBLE_EQ(back.simulation.delay_seconds, 0.004);
  // Written back as the reader takes it: a number of seconds, or a word.
  EXPECT_NE(once.find("\"delay\": 0.004"), std::string::npos) << once;
  for (const std::string delay : {"none", "one_period"}) {
    Scenario w = paperScenario();
    w.controller.nmpc.solver.method = "sqp";
    w.simulation.delay = delay;
    const std::string text = scenarioToJson(w);
    EXPECT_NE(text.find("\"delay\": \"" + delay + "\""), std::string::npos) << text;
    const Scenario r = parseScenario(text);
    EXPECT_EQ(r.simulation.delay, delay);
    EXPECT_EQ(r.controller.nmpc.solver.method, "sqp");
    EXPECT_EQ(scenarioToJson(r), text);
  }
}

TEST(Scenario, ShippedScenariosStillLoad) {
  for (const char* f : {"paper_square.json", "paper_square_msac_high_gain.json", "paper_square_open_loop.json",
                        "paper_square_plant_30pc.json", "paper_square_torque_noise.json", "plan_around_panel.json",
                        "paper_square_cw.json", "paper_square_paper_weights.json", "paper_square_montecarlo.json"})
    EXPECT_NO_THROW(loadScenario(sourcePath(std::string("resources/scenarios/") + f))) << f;
}

TEST(Scenario, TheClockwiseSquareIsThePapersSquareTravelledTheOtherWay) {
  // The other admissible square: first side along −y, turning right; the same corners as
  // the paper's (first side −x, turning left), in the opposite order.
  const Scenario ccw = loadScenario(sourcePath("resources/scenarios/paper_square.json"));
  const Scenario cw = loadScenario(sourcePath("resources/scenarios/paper_square_cw.json"));
  std::vector<Vector2d> a = makeReference(ccw)->path(), b = makeReference(cw)->path();
  ASSERT_EQ(a.size(), 5u);
  ASSERT_EQ(b.size(), 5u);
  EXPECT_LT((a.front() - b.front()).norm(), 1e-12);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_LT((a[i] - b[a.size() - 1 - i]).norm(), 1e-12) << i;
  EXPECT_LT((b[1] - b[0] - Vector2d(0, -0.2)).norm(), 1e-12);  // first side −y
  // Everything else as the paper's scenario.
  Scenario same = cw;
  same.name = ccw.name;
  same.reference.heading_deg = ccw.reference.heading_deg;
  same.reference.ccw = ccw.reference.ccw;
  EXPECT_EQ(scenarioToJson(same), scenarioToJson(ccw));
}

TEST(Scenario, TheOtherAdmissibleSquareOfThePapersIsTheShippedClockwiseOne) {
  const Scenario ccw = loadScenario(sourcePath("resources/scenarios/paper_square.json"));
  Scenario other = otherAdmissibleSquare(ccw);
  other.name = "paper_square_cw";
  EXPECT_EQ(scenarioToJson(other), scenarioToJson(loadScenario(sourcePath("resources/scenarios/paper_square_cw.json"))));
  // Every heading and both ways: the same corners in the opposite order, and back again.
  for (double heading : {0.0, 45.0, 180.0, 300.0})
    for (bool turn_left : {true, false}) {
      Scenario s = ccw;
      s.reference.heading_deg = heading;
      s.reference.ccw = turn_left;
      const std::vector<Vector2d> a = makeReference(s)->path(), b = makeReference(otherAdmissibleSquare(s))->path();
      ASSERT_EQ(a.size(), b.size());
      for (size_t i = 0; i < a.size(); ++i)
        EXPECT_LT((a[i] - b[a.size() - 1 - i]).norm(), 1e-12) << heading << " " << turn_left << " " << i;
      EXPECT_EQ(scenarioToJson(otherAdmissibleSquare(otherAdmissibleSquare(s))), scenarioToJson(s));
    }
  Scenario circle = ccw;
  circle.reference.type = "circle";
  EXPECT_THROW(otherAdmissibleSquare(circle), InputError);
}

TEST(Scenario, RedundantNmpcNeedsAWeightBeyondTheEndEffector) {
  // Three joints, the end effector's two coordinates weighted and nothing else: the optimal
  // torques are not unique, so the scenario is refused naming the weights.
  Scenario s = loadScenario(sourcePath("resources/scenarios/paper_square.json"));
  Scenario three = s;
  three.system.links.push_back(three.system.links.back());
  three.system.torque_limit = VectorXd::Constant(3, 50.0);
  try {
    checkControllerTiming(three);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.weights"), std::string::npos) << e.what();
  }
  // A torque, increment or joint-rate weight, or a weighted attitude, settles it.
  for (int which = 0; which < 4; ++which) {
    Scenario ok = three;
    NmpcWeights& W = ok.controller.nmpc.weights;
    (which == 0 ? W.torques : which == 1 ? W.torque_increments : which == 2 ? W.joint_rates : W.base_attitude) = 1e-6;
    EXPECT_NO_THROW(checkControllerTiming(ok)) << which;
  }
  // Adding a link in code gives the light torque weight, and the result runs.
  const Scenario added = withLinkAdded(s);
  EXPECT_EQ(added.controller.nmpc.weights.torques, kRedundancyTorqueWeight);
  EXPECT_NO_THROW(checkControllerTiming(added));
  EXPECT_EQ(withLinkAdded(withLastLinkRemoved(s)).controller.nmpc.weights.torques, 0.0);  // two joints: none needed
}

TEST(Scenario, BuiltInPaperScenarioIsTheShippedFileKeyForKey) {
  // The studio's fallback and many tests use the built-in scenario: it must be the file,
  // weights and solver included.
  const Scenario file = loadScenario(sourcePath("resources/scenarios/paper_square.json"));
  EXPECT_EQ(scenarioToJson(paperScenario()), scenarioToJson(file));
}

TEST(Scenario, TorqueRateLimitIsReadCheckedAndWritten) {
  const std::string file = sourcePath("resources/scenarios/paper_square.json");
  const Scenario s = loadScenario(file, {"disturbances.torque_rate_limit=[100, 200]"});
  ASSERT_EQ(s.disturbances.torque_rate_limit.size(), 2);
  EXPECT_EQ(s.disturbances.torque_rate_limit[1], 200.0);
  const Scenario back = parseScenario(scenarioToJson(s));
  EXPECT_EQ(back.disturbances.torque_rate_limit, s.disturbances.torque_rate_limit);
  for (const std::string bad : {"[0, 100]", "[100]", "[-1, 5]"}) {
    try {
      loadScenario(file, {"disturbances.torque_rate_limit=" + bad});
      FAIL() << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("disturbances.torque_rate_limit"), std::string::npos) << e.what();
    }
  }
}

TEST(Files, AFailedWriteKeepsThePreviousFileAndLeavesNoTemporary) {
  // RLIMIT_FSIZE makes writes past 64 bytes fail (EFBIG), as a full disk would.
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "spacearm_atomic_write";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "metrics.json").string();
  writeFileAtomic(path, "previous");
  auto* handler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit old{};
  getrlimit(RLIMIT_FSIZE, &old);
  rlimit small = old;
  small.rlim_cur = 64;
  setrlimit(RLIMIT_FSIZE, &small);
  std::string message;
  try {
    writeFileAtomic(path, std::string(4096, 'x'));
  } catch (const InputError& e) {
    message = e.what();
  }
  setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, handler);
  EXPECT_NE(message.find("metrics.json"), std::string::npos) << message;
  EXPECT_NE(message.find("too large"), std::string::npos) << message;  // strerror(EFBIG)
  std::ifstream in(path);
  std::stringstream kept;
  kept << in.rdbuf();
  EXPECT_EQ(kept.str(), "previous");
  int entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1);
  // A folder in the way, and a folder that does not exist: refused by name.
  EXPECT_THROW(writeFileAtomic(dir.string(), "x"), InputError);
  EXPECT_THROW(writeFileAtomic((dir / "missing" / "f.json").string(), "x"), InputError);
  std::filesystem::remove_all(dir);
}

TEST(Scenario, ARunTooLongToRecordIsRefusedByName) {
  // 1e9 s at a 50 ms control period would be 2e10 recorded instants (the count overflowed
  // an int before): refused, naming the key and the limit.
  Scenario s = loadScenario(spacearm::test::sourcePath("resources/scenarios/paper_square.json"));
  s.simulation.duration = 1e9;
  std::string message;
  try {
    Simulation sim(s);
  } catch (const InputError& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("simulation.duration"), std::string::npos) << message;
  EXPECT_NE(message.find("1e+07"), std::string::npos) << message;
  s.simulation.duration = 1e4;  // a long run well inside the limit: accepted
  EXPECT_NO_THROW(Simulation{s});
}
