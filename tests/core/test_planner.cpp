#include "test_support.hpp"

#include <spacearm/dynamics.hpp>
#include <spacearm/planner.hpp>
#include <spacearm/reach.hpp>
#include <spacearm/simulation.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace spacearm;
using namespace spacearm::test;

namespace {

/// One link on a satellite so heavy that it stays put: the fixed-base limit.
Scenario fixedBaseScenario(double dtheta, double T, int K) {
  Scenario s;
  s.name = "fixed_base";
  s.system.satellite = SatelliteParams{1e9, 1e9, Vector2d(0.3, 0.0)};
  s.system.links = {LinkParams{1.0, 0.1, 0.5, 0.25}};
  s.system.torque_limit = VectorXd::Constant(1, 50.0);
  s.initial.q = VectorXd::Zero(4);
  s.initial.v = VectorXd::Zero(4);
  s.reference.type = "planned";
  s.reference.hold = 0.0;
  s.reference.planner.duration = T;
  s.reference.planner.intervals = K;
  s.reference.planner.target_is_ee = false;
  s.reference.planner.target_joints = VectorXd::Constant(1, dtheta);
  return s;
}

/// The paper's system from its initial state to an end-effector target.
Scenario paperPlan(const Vector2d& target, double T, int K) {
  Scenario s = paperScenario();
  s.name = "paper_plan";
  s.reference.type = "planned";
  s.reference.hold = 0.5;
  s.reference.planner.duration = T;
  s.reference.planner.intervals = K;
  s.reference.planner.target_is_ee = true;
  s.reference.planner.target_ee = target;
  s.simulation.duration = T + 0.5;
  return s;
}

/// The smallest distance minus radius of any link segment to any obstacle, along the plan's
/// torques integrated open loop by the simulator's RK4 at 1 ms (independent of the planner's
/// grid).
double finelyCheckedClearance(const Scenario& s, const PlanResult& plan, const std::vector<Obstacle>& obstacles) {
  ForwardDynamics fd(s.system);
  State x = s.initial;
  double worst = INFINITY;
  const double dt = 0.001;
  const int n = s.system.joints();
  auto check = [&](const State& st) {
    const Kinematics k = kinematics(s.system, st.q);
    for (const Obstacle& o : obstacles)
      for (int i = 0; i < n; ++i) {
        const Vector2d b = i + 1 < n ? k.joints[i + 1] : k.ee;
        worst = std::min(worst, pointSegmentDistance(k.joints[i], b, o.centre) - o.radius);
      }
  };
  for (size_t k = 0; k < plan.torques.size(); ++k) {
    const int steps = static_cast<int>(std::lround((plan.times[k + 1] - plan.times[k]) / dt));
    for (int j = 0; j < steps; ++j) {
      check(x);
      rk4Step(fd, x, plan.torques[k], dt);
    }
  }
  check(x);
  return worst;
}

double minManipulability(const Scenario& s, const PlanResult& plan) {
  double w = INFINITY;
  for (const State& x : plan.dense_states) w = std::min(w, manipulability(s.system, x.q));
  return w;
}

template <typename F>
std::string inputErrorOf(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Planner, FixedBaseLimitMatchesTheMinimumEnergyProfile) {
  const double dth = 1.0, T = 2.0;
  const double J = 0.1 + 1.0 * 0.25 * 0.25;  // I + m c² about the joint
  const double cost_exact = 6 * J * J * dth * dth / (T * T * T);
  auto u_exact = [&](double t) { return J * (6 * dth / (T * T) - 12 * dth * t / (T * T * T)); };
  double prev_cost_err = INFINITY, prev_u_err = INFINITY;
  for (int K : {10, 20, 40}) {
    const PlanResult r = planTrajectory(fixedBaseScenario(dth, T, K));
    const double cost_err = std::abs(r.cost - cost_exact) / cost_exact;
    double u_err = 0;
    for (int k = 0; k < K; ++k) {
      const double tm = 0.5 * (r.times[k] + r.times[k + 1]);
      u_err = std::max(u_err, std::abs(r.torques[k][0] - u_exact(tm)));
    }
    u_err /= u_exact(0);
    std::printf("[fixed base] K = %2d: cost %.6f (exact %.6f, error %.3f %%), torque error %.3f %% of peak, %d iterations, %.0f ms\n",
                K, r.cost, cost_exact, 100 * cost_err, 100 * u_err, r.iterations, r.solve_ms);
    EXPECT_TRUE(r.converged) << r.status;
    EXPECT_LT(cost_err, prev_cost_err) << "K = " << K;
    EXPECT_LT(u_err, prev_u_err) << "K = " << K;
    prev_cost_err = cost_err;
    prev_u_err = u_err;
    // The satellite stays put and the arm ends at rest at the target.
    EXPECT_LT(r.states.back().q.head<3>().cwiseAbs().maxCoeff(), 1e-6);
    EXPECT_NEAR(r.states.back().q[3], dth, 1e-8);
    EXPECT_LT(r.margins.terminal_velocity, 1e-8);
  }
  EXPECT_LT(prev_cost_err, 2e-3);
  EXPECT_LT(prev_u_err, 2e-2);
}

TEST(Planner, KeepsEveryLinkOutOfAnObstacleTheFreePlanEnters) {
  Scenario free = paperPlan(Vector2d(1.2, 0.1), 4.0, 30);
  const PlanResult r0 = planTrajectory(free);
  // An obstacle across the free plan's path, centred just outward of its end effector at mid-time.
  const Kinematics mid = kinematics(free.system, r0.states[15].q);
  const Vector2d outward = (mid.ee - centreOfMass(free.system, free.initial.q)).normalized();
  const Obstacle ob{mid.ee + 0.03 * outward, 0.06};
  const double free_clearance = finelyCheckedClearance(free, r0, {ob});
  EXPECT_LT(free_clearance, -0.02) << "the free plan should enter the obstacle";

  Scenario avoid = free;
  avoid.reference.planner.obstacles = {ob};
  avoid.reference.planner.obstacle_margin = 0.005;
  const PlanResult r = planTrajectory(avoid);
  const double clearance = finelyCheckedClearance(avoid, r, {ob});
  std::printf("[obstacle] free plan: cost %.5f, clearance %.4f m; avoiding: cost %.5f, clearance %.4f m (planner's %.4f m), "
              "%d iterations, %.0f ms, %s\n",
              r0.cost, free_clearance, r.cost, clearance, r.margins.obstacle_clearance_m, r.iterations, r.solve_ms,
              r.status.c_str());
  EXPECT_GE(clearance, 0.0);
  EXPECT_GE(r.margins.obstacle_clearance_m, 0.0);
  EXPECT_GT(r.cost, r0.cost);  // the detour costs effort
  EXPECT_LT(r.margins.terminal_position_error_m, 1e-6);
  // planMargins judges the free plan against the obstacle too.
  EXPECT_LT(planMargins(avoid, r0).obstacle_clearance_m, 0.0);
}

TEST(Planner, KeepsManipulabilityAboveItsBound) {
  // A three-link arm on a free-floating satellite folding its elbows the other way: the
  // straight joint-space line passes the stretched, singular configuration (θ2 = θ3 = 0) and
  // the free minimum-effort plan comes close to it; with three joints it can keep away.
  Scenario free;
  free.name = "three_links";
  free.system.satellite = SatelliteParams{30.0, 2.0, Vector2d(0.3, 0.0)};
  free.system.links.assign(3, LinkParams{1.0, 0.05, 0.5, 0.25});
  free.system.torque_limit = VectorXd::Constant(3, 50.0);
  free.initial.q = VectorXd::Zero(6);
  free.initial.q.tail(3) << 0.3, -0.6, 0.6;
  free.initial.v = VectorXd::Zero(6);
  free.reference.type = "planned";
  free.reference.hold = 0;
  PlannerSpec& P = free.reference.planner;
  P.duration = 2.0;
  P.intervals = 20;
  P.target_is_ee = false;
  P.target_joints = Eigen::Vector3d(0.3, 0.6, -0.6);
  constexpr double kBound = 0.06;
  const PlanResult r0 = planTrajectory(free);
  const double w_free = minManipulability(free, r0);
  Scenario bounded = free;
  bounded.reference.planner.min_manipulability = kBound;
  const PlanResult r = planTrajectory(bounded);
  const double w = minManipulability(bounded, r);
  std::printf("[manipulability] free plan min %.4f (cost %.4f); bounded (%.3f): min %.4f on nodes and substeps, %.4f on the fine "
              "grid (cost %.4f, %d iterations, %.0f ms)\n",
              w_free, r0.cost, kBound, w, r.margins.manipulability_min, r.cost, r.iterations, r.solve_ms);
  EXPECT_LT(w_free, 0.5 * kBound);
  EXPECT_GE(w, kBound - 1e-6);
  for (const State& x : r.states) EXPECT_GE(manipulability(bounded.system, x.q), kBound - 1e-6);
  EXPECT_GT(r.margins.manipulability_min, 0.98 * kBound);  // between the substeps too, nearly
  EXPECT_GE(r.cost, r0.cost);
  EXPECT_LT(r.margins.terminal_joint_error_rad, 1e-8);
}

TEST(Planner, ReferenceTypesAreServedByTheirRegisteredFactories) {
  registerPlanner();
  registerPlanner();  // idempotent
  const std::vector<std::string> types = registeredReferences();
  for (const char* t : {"square", "circle", "polyline", "joint", "planned"})
    EXPECT_NE(std::find(types.begin(), types.end(), t), types.end()) << t;
  // A type of one's own: makeReference builds it, and errors it throws name the reference.
  Scenario s = paperScenario();
  s.reference.type = "test_hold_start";
  EXPECT_NE(inputErrorOf([&] { makeReference(s); }).find("unknown type \"test_hold_start\""), std::string::npos);
  registerReference("test_hold_start", [](const Scenario& sc) -> std::unique_ptr<Reference> {
    const Vector2d start = endEffector(sc.system, sc.initial.q);
    return std::make_unique<PolylineReference>(std::vector<Vector2d>{start, start}, std::vector<double>{1.0},
                                               TimeLaw::Constant, sc.reference.hold);
  });
  const auto ref = makeReference(s);
  EXPECT_NEAR((ref->at(0.5).p - endEffector(s.system, s.initial.q)).norm(), 0.0, 1e-15);
  registerReference("test_hold_start", [](const Scenario&) -> std::unique_ptr<Reference> {
    throw std::invalid_argument("no such path");
  });
  EXPECT_NE(inputErrorOf([&] { makeReference(s); }).find("reference: no such path"), std::string::npos);
}

TEST(Planner, OpenLoopReplayAndFeedForwardTracking) {
  Scenario s = paperPlan(Vector2d(1.25, 0.3), 2.0, 20);
  s.simulation.duration = 2.0;
  const PlanResult plan = planTrajectory(s);

  // The planned torques alone reproduce the planned states.
  {
    std::vector<double> t(plan.times.begin(), plan.times.end() - 1);
    Simulation sim(s, std::make_unique<OpenLoopController>(t, plan.torques));
    sim.run();
    double worst = 0;
    for (const Sample& smp : sim.samples()) {
      const double k = smp.t / (plan.times[1] - plan.times[0]);
      if (std::abs(k - std::round(k)) > 1e-6) continue;
      const State& xp = plan.states[static_cast<size_t>(std::lround(k))];
      worst = std::max({worst, (smp.x.q - xp.q).cwiseAbs().maxCoeff(), (smp.x.v - xp.v).cwiseAbs().maxCoeff()});
    }
    const State& end = sim.state();
    worst = std::max({worst, (end.q - plan.states.back().q).cwiseAbs().maxCoeff()});
    std::printf("[open loop] largest state difference to the plan %.2e\n", worst);
    EXPECT_LT(worst, 1e-5);
  }

  // Tracking with the plan's torques as feed-forward beats tracking without, for both
  // controllers; the plant is 5 % heavier than the model so the feedback has work to do.
  SystemParams plant = s.system;
  for (LinkParams& l : plant.links) { l.mass *= 1.05; l.inertia *= 1.05; }
  s.plant = plant;
  for (const std::string type : {"msac", "nmpc"}) {
    double rms[2];
    for (int ff = 0; ff < 2; ++ff) {
      Scenario c = s;
      c.controller.type = type;
      c.controller.nmpc.weights.torques = 0.01;  // NMPC: torques are penalized about u_ref
      c.reference.feedforward = ff == 1;
      Simulation sim(c);
      sim.run();
      rms[ff] = sim.metrics().rms_error_m;
    }
    std::printf("[tracking] %s: rms error %.3g mm without feed-forward, %.3g mm with\n", type.c_str(), 1e3 * rms[0],
                1e3 * rms[1]);
    EXPECT_LT(rms[1], rms[0]) << type;
  }
}

TEST(Planner, ComparisonWithAStraightLineIsLikeForLike) {
  registerPlanner();
  const double T = 4.0;
  const Scenario planned = paperPlan(Vector2d(1.2, 0.1), T, 10);
  const PlanResult plan = planTrajectory(planned);
  const PlanComparison c = comparePlanWithLine(planned, plan);
  const Vector2d end = endEffector(planned.system, plan.states.back().q);

  // The open-loop row is the planner's own figure.
  EXPECT_EQ(c.open_loop.effort, plan.effort);
  EXPECT_FALSE(c.open_loop.tracked);

  // The tracked plan is the scenario as is, run on its own.
  Simulation tracked(planned);
  tracked.run();
  EXPECT_LT((tracked.reference().at(T).p - end).norm(), 1e-9);  // it tracks this plan
  ASSERT_TRUE(c.tracked_plan.ok) << c.tracked_plan.note;
  EXPECT_EQ(c.tracked_plan.effort, tracked.metrics().effort);
  EXPECT_EQ(c.tracked_plan.rms_error_m, tracked.metrics().rms_error_m);

  // The straight line, built here as a quintic polyline to the plan's final end-effector
  // position, run on its own.
  Scenario line = planned;
  line.reference.type = "polyline";
  line.reference.waypoints = {end};
  line.reference.segment_durations = {T};
  line.reference.time_law = TimeLaw::Quintic;
  Simulation straight(line);
  straight.run();
  EXPECT_LT((c.line_end - end).norm(), 1e-9);
  EXPECT_LT((c.line_scenario.reference.waypoints.back() - end).norm(), 1e-9);
  EXPECT_LT((straight.reference().at(T).p - end).norm(), 1e-9);
  EXPECT_LT((c.line_start - endEffector(planned.system, planned.initial.q)).norm(), 1e-12);
  ASSERT_TRUE(c.tracked_line.ok) << c.tracked_line.note;
  EXPECT_EQ(c.tracked_line.effort, straight.metrics().effort);

  std::printf("[straight line] plan open loop %.6f N²m²s; tracked by %s: plan %.6f, straight line %.6f (%+.1f %%); line's "
              "closest approach %s\n",
              c.open_loop.effort, c.controller.c_str(), c.tracked_plan.effort, c.tracked_line.effort, 100 * c.effort_change,
              std::isinf(c.line_path_clearance_m) ? "(no zones)" : std::to_string(c.line_path_clearance_m).c_str());
  EXPECT_LT(c.tracked_plan.effort, c.tracked_line.effort);
  EXPECT_NEAR(c.effort_change, (c.tracked_plan.effort - c.tracked_line.effort) / c.tracked_line.effort, 1e-15);
  EXPECT_LT(c.tracked_plan.terminal_error_m, 1e-3);
  EXPECT_LT(c.tracked_line.terminal_error_m, 1e-3);

  const std::string md = planComparisonMarkdown(c);
  for (const PlanComparisonRow* r : {&c.open_loop, &c.tracked_plan, &c.tracked_line})
    EXPECT_NE(md.find("| " + r->label + " |"), std::string::npos) << md;
  EXPECT_NE(md.find("the plan costs"), std::string::npos) << md;

  // A controller that cannot be built: both tracked rows say so, nothing is thrown.
  Scenario broken = planned;
  broken.controller.type = "no_such_controller";
  const PlanComparison b = comparePlanWithLine(broken, plan);
  EXPECT_FALSE(b.tracked_plan.ok);
  EXPECT_FALSE(b.tracked_line.ok);
  EXPECT_FALSE(b.tracked_plan.note.empty());
  EXPECT_TRUE(std::isnan(b.effort_change));
  EXPECT_EQ(b.open_loop.effort, plan.effort);
  EXPECT_NE(planComparisonMarkdown(b).find("No like-for-like comparison"), std::string::npos);
}

TEST(Planner, RefusesInfeasibleRequestsNamingTheCause) {
  {
    Scenario s = paperPlan(Vector2d(2.5, 0.0), 4.0, 20);
    const std::string e = inputErrorOf([&] { planTrajectory(s); });
    EXPECT_NE(e.find("out of reach"), std::string::npos) << e;
    EXPECT_NE(e.find("target.ee"), std::string::npos) << e;
  }
  {
    // (0, 0), the default target, is the satellite's centre: no plan into the body.
    Scenario s = paperPlan(Vector2d(0.0, 0.0), 4.0, 20);
    const std::string e = inputErrorOf([&] { planTrajectory(s); });
    EXPECT_NE(e.find("inside the satellite"), std::string::npos) << e;
    EXPECT_NE(e.find("target.ee"), std::string::npos) << e;
    s.reference.planner.target_ee = Vector2d(0.3, 0.1);  // 0.316 m from the centre, the mount is at 0.327
    EXPECT_NE(inputErrorOf([&] { planTrajectory(s); }).find("inside the satellite"), std::string::npos);
  }
  {
    Scenario s = paperPlan(Vector2d(1.2, 0.1), 4.0, 20);
    const Kinematics k = kinematics(s.system, s.initial.q);
    s.reference.planner.obstacles = {Obstacle{Vector2d(1.2, 0.1) + Vector2d(0.5, 0.5), 0.05}, Obstacle{k.joints[1], 0.05}};
    const std::string e = inputErrorOf([&] { planTrajectory(s); });
    EXPECT_NE(e.find("obstacles.1"), std::string::npos) << e;
    EXPECT_NE(e.find("start configuration"), std::string::npos) << e;
  }
  {
    Scenario s = paperPlan(Vector2d(1.2, 0.1), 4.0, 20);
    s.reference.planner.obstacles = {Obstacle{Vector2d(1.2, 0.12), 0.05}};
    const std::string e = inputErrorOf([&] { planTrajectory(s); });
    EXPECT_NE(e.find("inside the keep-out zone"), std::string::npos) << e;
  }
  {
    Scenario s = paperPlan(Vector2d(1.2, 0.1), 4.0, 20);
    s.reference.planner.min_manipulability = 0.5;
    const std::string e = inputErrorOf([&] { planTrajectory(s); });
    EXPECT_NE(e.find("min_manipulability"), std::string::npos) << e;
  }
  {
    Scenario s = fixedBaseScenario(1.0, 1.0, 20);
    s.reference.planner.target_joints = VectorXd::Zero(3);
    const std::string e = inputErrorOf([&] { planTrajectory(s); });
    EXPECT_NE(e.find("target.joints"), std::string::npos) << e;
  }
  {
    // Rest to rest through 1 rad in 1 s needs at least 4 J Δθ / T² = 0.65 N m (bang-bang).
    Scenario s = fixedBaseScenario(1.0, 1.0, 20);
    s.system.torque_limit[0] = 0.3;
    s.reference.planner.max_iterations = 200;
    const std::string e = inputErrorOf([&] { planTrajectory(s); });
    std::printf("[infeasible] %s\n", e.c_str());
    EXPECT_NE(e.find("no feasible plan"), std::string::npos) << e;
    EXPECT_NE(e.find("torque limit"), std::string::npos) << e;
  }
}

TEST(Planner, ShippedPanelScenarioPlansAndWritesItsFiles) {
  registerPlanner();
  const Scenario s = loadScenario(sourcePath("resources/scenarios/plan_around_panel.json"));
  const PlanResult r = planTrajectory(s);
  const PlanMargins& m = r.margins;
  std::printf("[panel] cost %.5f (effort %.5f), %s, %d iterations, %.0f ms; clearance %.4f m (margin %.3f), manipulability min "
              "%.4f (bound %.3f), torque margin %.2f N m (peak %.3f), terminal error %.2e m, terminal |v| %.2e\n",
              r.cost, r.effort, r.status.c_str(), r.iterations, r.solve_ms, m.obstacle_clearance_m,
              s.reference.planner.obstacle_margin, m.manipulability_min, s.reference.planner.min_manipulability,
              m.torque_margin_Nm, m.max_abs_torque_Nm, m.terminal_position_error_m, m.terminal_velocity);
  EXPECT_GE(m.obstacle_clearance_m, s.reference.planner.obstacle_margin - 1e-4);
  EXPECT_GE(m.manipulability_margin, -1e-4);
  EXPECT_GE(m.torque_margin_Nm, 0.0);
  EXPECT_LT(m.terminal_position_error_m, 1e-6);
  EXPECT_LT(m.terminal_velocity, 1e-6);

  const std::string dir = (std::filesystem::temp_directory_path() / "spacearm_plan_test").string();
  std::filesystem::remove_all(dir);
  writePlan(dir, s, r);
  std::ifstream csv(dir + "/plan.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "t,x_s,y_s,th_s,q1,q2,vx_s,vy_s,w_s,dq1,dq2,x_ee,y_ee,u1,u2");
  int rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, s.reference.planner.intervals + 1);
  std::ifstream js(dir + "/plan.json");
  std::stringstream text;
  text << js.rdbuf();
  EXPECT_NE(text.str().find("\"obstacle_clearance_m\""), std::string::npos);
  EXPECT_NE(text.str().find("\"status\""), std::string::npos);

  // The planned reference serves makeReference through the hook, from the cache.
  const std::unique_ptr<Reference> ref = makeReference(s);
  EXPECT_NEAR(ref->duration(), s.reference.planner.duration + s.reference.hold, 1e-12);
  const ReferencePoint end = ref->at(s.reference.planner.duration);
  EXPECT_LT((end.p - s.reference.planner.target_ee).norm(), 1e-6);
  EXPECT_EQ(ref->at(1.0).u_ff.size(), 2);
}
