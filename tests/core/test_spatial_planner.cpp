// The optimal planner on a spatial system: its derivatives against finite differences,
// and plans that reach their targets around keep-out spheres.
#include "planner_spatial.hpp"

#include <spacearm/planner.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/spatial.hpp>
#include <spacearm/spatial_simulation.hpp>

#include "test_support.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <random>

using namespace spacearm;

namespace {

Scenario spatialPlanned() {
  Scenario s = loadScenario(std::string(SPACEARM_SOURCE_DIR) + "/resources/scenarios/spatial_square.json");
  s.reference = ReferenceSpec{};
  s.reference.type = "planned";
  s.reference.planner.duration = 4.0;
  s.reference.planner.intervals = 8;
  s.reference.planner.spatial_target_ee = Vector3d(0.6, 0.5, 2.0);
  return s;
}

/// A point of the transcription's variables near a motion: the start state at every node,
/// moved by a random amount, quaternions included (off the unit sphere too).
VectorXd randomPoint(const planning::SpatialTranscription& tr, const VectorXd& x0, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 0.1);
  VectorXd z(tr.variables());
  for (int k = 0; k <= tr.K(); ++k) {
    z.segment(tr.stateOffset(k), tr.nx()) = x0;
    if (k < tr.K()) z.segment(tr.controlOffset(k), tr.nu()).setZero();
  }
  for (int i = 0; i < z.size(); ++i) z[i] += g(rng);
  return z;
}

}  // namespace

TEST(SpatialPlanner, TheTranscriptionsJacobianMatchesCentralDifferences) {
  const Scenario s = spatialPlanned();
  planning::SpatialProblemSpec spec;
  spec.duration = 2.0;
  spec.intervals = 3;
  spec.substeps = 2;
  spec.target_ee = Vector3d(0.6, 0.5, 2.0);
  spec.obstacles = {{Vector3d(0.3, 0.2, 1.6), 0.2}, {Vector3d(-0.2, 0.1, 2.2), 0.15}};
  spec.min_manipulability = 1e-3;
  VectorXd x0(s.spatial->configurations() + s.spatial->dofs());
  x0 << s.initial.q, s.initial.v;
  planning::SpatialTranscription tr(*s.spatial, spec, x0);
  const VectorXd z = randomPoint(tr, x0, 3);
  const int m = tr.constraints(), nnz = tr.jacobianNonzeros();
  std::vector<int> rows(nnz), cols(nnz);
  tr.jacobianStructure(rows.data(), cols.data());
  VectorXd values(nnz);
  ASSERT_TRUE(tr.jacobianValues(z.data(), values.data()));
  MatrixXd J = MatrixXd::Zero(m, tr.variables());
  for (int e = 0; e < nnz; ++e) J(rows[e], cols[e]) += values[e];
  MatrixXd Jfd(m, tr.variables());
  VectorXd gp(m), gm(m);
  for (int j = 0; j < tr.variables(); ++j) {
    VectorXd zp = z, zm = z;
    const double step = 1e-6;
    zp[j] += step;
    zm[j] -= step;
    ASSERT_TRUE(tr.constraintValues(zp.data(), gp.data()));
    ASSERT_TRUE(tr.constraintValues(zm.data(), gm.data()));
    Jfd.col(j) = (gp - gm) / (2 * step);
  }
  // Central differences of step 1e-6 are good to about 1e-8 on these magnitudes.
  EXPECT_LT((J - Jfd).cwiseAbs().maxCoeff(), 1e-6 * std::max(1.0, Jfd.cwiseAbs().maxCoeff()));
  // Every row has derivatives: the structure covers the continuity, terminal and path rows.
  for (int r = 0; r < m; ++r) EXPECT_GT(J.row(r).cwiseAbs().maxCoeff(), 0.0) << "row " << r;
}

// The Hessian of the Lagrangian against central differences of its gradient, σ∇f + Jᵀλ,
// from the exact first derivatives.
TEST(SpatialPlanner, TheLagrangiansHessianMatchesDifferencesOfItsGradient) {
  Scenario s = spatialPlanned();
  planning::SpatialProblemSpec spec;
  spec.duration = 2.0;
  spec.intervals = 2;
  spec.substeps = 2;
  spec.target_ee = Vector3d(0.6, 0.5, 2.0);
  spec.obstacles = {{Vector3d(0.3, 0.2, 1.6), 0.2}};
  spec.min_manipulability = 1e-3;
  VectorXd x0(s.spatial->configurations() + s.spatial->dofs());
  x0 << s.initial.q, s.initial.v;
  planning::SpatialTranscription tr(*s.spatial, spec, x0);
  const VectorXd z = randomPoint(tr, x0, 5);
  const int n = tr.variables(), m = tr.constraints(), nnz = tr.jacobianNonzeros();
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  VectorXd lambda(m);
  for (int r = 0; r < m; ++r) lambda[r] = g(rng);
  const double sigma = 0.7;
  std::vector<int> jr(nnz), jc(nnz);
  tr.jacobianStructure(jr.data(), jc.data());
  auto gradient = [&](const VectorXd& x) {
    VectorXd grad(n), values(nnz);
    tr.objectiveGradient(x.data(), grad.data());
    grad *= sigma;
    EXPECT_TRUE(tr.jacobianValues(x.data(), values.data()));
    for (int e = 0; e < nnz; ++e) grad[jc[e]] += values[e] * lambda[jr[e]];
    return grad;
  };
  const int hn = tr.hessianNonzeros();
  std::vector<int> hr(hn), hc(hn);
  tr.hessianStructure(hr.data(), hc.data());
  VectorXd hv(hn);
  ASSERT_TRUE(tr.hessianValues(z.data(), sigma, lambda.data(), hv.data()));
  MatrixXd H = MatrixXd::Zero(n, n);
  for (int e = 0; e < hn; ++e) {
    ASSERT_GE(hr[e], hc[e]) << "the lower triangle";
    H(hr[e], hc[e]) += hv[e];
    if (hr[e] != hc[e]) H(hc[e], hr[e]) += hv[e];
  }
  MatrixXd Hfd(n, n);
  for (int j = 0; j < n; ++j) {
    VectorXd zp = z, zm = z;
    zp[j] += 1e-5;
    zm[j] -= 1e-5;
    Hfd.col(j) = (gradient(zp) - gradient(zm)) / 2e-5;
  }
  Hfd = 0.5 * (Hfd + Hfd.transpose()).eval();
  EXPECT_LT((H - Hfd).cwiseAbs().maxCoeff(), 1e-5 * std::max(1.0, Hfd.cwiseAbs().maxCoeff()))
      << "largest entry " << Hfd.cwiseAbs().maxCoeff();
}

// The paper's planar arm embedded in 3-D (every axis along z) is planned as the planar
// planner plans it: the same minimum effort, the same torques, the same end point. (Without
// the keep-out zones, whose sides make several local minima: a solver's path can end in either.)
TEST(SpatialPlanner, ThePlanarArmInSpaceIsPlannedAsThePlanarPlannerPlansIt) {
  registerPlanner();
  Scenario planar = loadScenario(std::string(SPACEARM_SOURCE_DIR) + "/resources/scenarios/plan_around_panel.json");
  planar.reference.planner.obstacles.clear();
  planar.reference.planner.intervals = 30;
  Scenario spatial = planar;
  spatial.system = SystemParams{};
  spatial.spatial = test::spatialFromPlanar(planar.system);
  spatial.initial.q = test::spatialConfiguration(planar.initial.q);
  spatial.initial.v = test::spatialVelocity(planar.initial.v);
  PlannerSpec& P = spatial.reference.planner;
  P.spatial_target_ee << planar.reference.planner.target_ee, 0.0;
  P.obstacles.clear();
  for (const Obstacle& o : planar.reference.planner.obstacles) P.spatial_obstacles.push_back({Vector3d(o.centre.x(), o.centre.y(), 0.0), o.radius});
  PlannerOptions options;
  options.substeps = 2;
  const PlanResult a = planTrajectory(planar, options);
  const PlanResult b = planTrajectory(spatial, options);
  ASSERT_TRUE(a.converged) << a.status;
  ASSERT_TRUE(b.converged) << b.status;
  EXPECT_NEAR(b.cost, a.cost, 1e-6 * a.cost);
  ASSERT_EQ(a.torques.size(), b.torques.size());
  double worst = 0;
  for (size_t k = 0; k < a.torques.size(); ++k) worst = std::max(worst, (a.torques[k] - b.torques[k]).cwiseAbs().maxCoeff());
  EXPECT_LT(worst, 1e-4) << "N m";
  EXPECT_LT(b.margins.terminal_position_error_m, 1e-9);
  EXPECT_LT(b.margins.continuity_error, 1e-6);
}

namespace {
Scenario aroundPanel() {
  return loadScenario(std::string(SPACEARM_SOURCE_DIR) + "/resources/scenarios/spatial_plan_around_panel.json");
}
}  // namespace

// The shipped approach: the plan reaches its target at rest around the keep-out sphere,
// which the plan without it runs through; the NMPC then tracks it, links clear of the sphere.
TEST(SpatialPlanner, TheApproachGoesAroundThePanelThatTheFreePlanRunsThrough) {
  registerPlanner();
  const Scenario s = aroundPanel();
  const PlannerSpec& P = s.reference.planner;
  ASSERT_EQ(P.spatial_obstacles.size(), 1u);
  const PlanResult plan = planTrajectory(s);
  ASSERT_TRUE(plan.converged) << plan.status;
  const PlanMargins& m = plan.margins;
  EXPECT_LT(m.terminal_position_error_m, 1e-6);
  EXPECT_LT(m.terminal_velocity, 1e-6);
  EXPECT_LT(m.continuity_error, 1e-6);
  EXPECT_GT(m.torque_margin_Nm, 0.0);
  // At the nodes the clearance is at least the margin; between them, on a grid eight times
  // finer than the integrator's, it stays clear.
  EXPECT_GT(m.obstacle_clearance_m, 0.0);
  for (const State& x : plan.states) {
    VectorXd c;
    planning::SpatialProblemSpec spec;
    spec.obstacles = {{P.spatial_obstacles[0].centre, P.spatial_obstacles[0].radius + P.obstacle_margin}};
    planning::pathConstraints(*s.spatial, spec, x.q, c);
    EXPECT_GT(c.minCoeff(), -1e-7);
  }
  Scenario free = s;
  free.reference.planner.spatial_obstacles.clear();
  const PlanResult unconstrained = planTrajectory(free);
  ASSERT_TRUE(unconstrained.converged) << unconstrained.status;
  EXPECT_LT(unconstrained.cost, plan.cost);
  EXPECT_LT(planMargins(s, unconstrained).obstacle_clearance_m, -0.1) << "the free plan runs through the sphere";

  SpatialSimulation sim(s);
  sim.run();
  ASSERT_TRUE(sim.fault().empty()) << sim.fault();
  EXPECT_LT(sim.metrics().rms_error_m, 1e-3);
  double closest = INFINITY;
  for (const SpatialSample& x : sim.samples()) {
    const SpatialKinematics k = kinematics(*s.spatial, x.x.q);
    for (int i = 0; i < s.spatial->joints(); ++i) {
      const Vector3d a = k.joints[i], b = i + 1 < s.spatial->joints() ? k.joints[i + 1] : k.ee;
      const Vector3d c = P.spatial_obstacles[0].centre;
      const double t = std::clamp((c - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
      closest = std::min(closest, (a + t * (b - a) - c).norm() - P.spatial_obstacles[0].radius);
    }
  }
  EXPECT_GT(closest, 0.0);
}

// Requests that cannot be met are refused by name before any solve.
TEST(SpatialPlanner, ImpossibleRequestsAreRefusedNamingTheCause) {
  registerPlanner();
  auto refusal = [](Scenario s) {
    try {
      planTrajectory(s);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  Scenario s = aroundPanel();
  s.reference.planner.spatial_target_ee = Vector3d(0.3, 0.25, 2.3);
  EXPECT_NE(refusal(s).find("lies inside the keep-out sphere"), std::string::npos) << refusal(s);
  s = aroundPanel();
  s.reference.planner.spatial_target_ee = Vector3d(0.1, 0.1, 0.3);
  EXPECT_NE(refusal(s).find("lies inside the satellite"), std::string::npos) << refusal(s);
  s = aroundPanel();
  s.reference.planner.spatial_target_ee = Vector3d(3.0, 0.0, 2.0);
  EXPECT_NE(refusal(s).find("out of reach"), std::string::npos) << refusal(s);
  s = aroundPanel();
  s.reference.planner.spatial_obstacles[0].centre = kinematics(*s.spatial, s.initial.q).joints[2];
  EXPECT_NE(refusal(s).find("covers link"), std::string::npos) << refusal(s);
  s = aroundPanel();
  s.reference.planner.min_manipulability = 10.0;
  EXPECT_NE(refusal(s).find("min_manipulability"), std::string::npos) << refusal(s);
}

// A drive's inertia adds to M's diagonal entry of its joint alone, and the articulated-body
// algorithm, the composite-rigid-body algorithm and Newton-Euler agree on it.
TEST(SpatialPlanner, ADrivesInertiaAddsToItsJointsDiagonalAndTheAlgorithmsAgree) {
  const Scenario s = aroundPanel();
  SpatialSystem bare = *s.spatial;
  for (SpatialLink& l : bare.links) l.armature = 0;
  std::mt19937 rng(2);
  std::normal_distribution<double> g(0.0, 0.5);
  VectorXd q = s.initial.q, v(s.spatial->dofs()), u(s.spatial->joints());
  for (int i = 7; i < q.size(); ++i) q[i] += g(rng);
  for (int i = 0; i < v.size(); ++i) v[i] = g(rng);
  for (int i = 0; i < u.size(); ++i) u[i] = g(rng);
  const MatrixXd difference = massMatrix(*s.spatial, q) - massMatrix(bare, q);
  MatrixXd expected = MatrixXd::Zero(v.size(), v.size());
  for (int i = 0; i < s.spatial->joints(); ++i) expected(6 + i, 6 + i) = s.spatial->links[i].armature;
  EXPECT_LT((difference - expected).cwiseAbs().maxCoeff(), 1e-12);
  SpatialForwardDynamics fd(*s.spatial);
  VectorXd vdot;
  fd.compute(q, v, u, vdot);
  VectorXd tau = VectorXd::Zero(v.size());
  tau.tail(u.size()) = u;
  const VectorXd expected_vdot = massMatrix(*s.spatial, q).llt().solve(tau - biasForces(*s.spatial, q, v));
  EXPECT_LT((vdot - expected_vdot).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LT((inverseDynamics(*s.spatial, q, v, vdot) - tau).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_NEAR(kineticEnergy(*s.spatial, q, v), 0.5 * v.dot(massMatrix(*s.spatial, q) * v), 1e-12);
}
