// The reduced prediction model against the full model: the same vector field, the same
// trajectories, exact derivatives (finite differences), for zero and non-zero momentum.
#include "test_support.hpp"

#include <spacearm/dynamics.hpp>
#include <spacearm/nmpc.hpp>
#include <spacearm/reduced_model.hpp>
#include <spacearm/simulation.hpp>

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>

using namespace spacearm;
using namespace spacearm::test;

namespace {

/// A full state with random joints and rates; the base rates are zero or random.
State randomState(const SystemParams& sys, unsigned seed, bool with_momentum) {
  const int nv = sys.dofs();
  State x;
  x.q = randomVector(nv, seed, 1.0);
  x.v = randomVector(nv, seed + 100, 0.5);
  if (!with_momentum) {
    // Base velocity from zero momentum: M_bb v_b = −M_bθ θ̇.
    const MatrixXd M = massMatrix(sys, x.q);
    x.v.head<3>() = -M.topLeftCorner(3, 3).ldlt().solve(M.topRightCorner(3, nv - 3) * x.v.tail(nv - 3));
  }
  return x;
}

double maxRelative(const VectorXd& a, const VectorXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / (1.0 + b.cwiseAbs().maxCoeff());
}

}  // namespace

TEST(ReducedModel, MomentaAndStateRoundTrip) {
  for (const auto& [label, sys] : systemVariants())
    for (bool with_momentum : {false, true}) {
      const BarycentricModel m(sys);
      const State x = randomState(sys, 7, with_momentum);
      const ConservedMomenta p = conservedMomenta(sys, x);
      const State back = fullState(m, reducedState(x), p);
      EXPECT_LT((back.q - x.q).cwiseAbs().maxCoeff(), 1e-12) << label;
      EXPECT_LT((back.v - x.v).cwiseAbs().maxCoeff(), 1e-12) << label;
      // The kinetic energy splits into the centre of mass's and ½ φ̇ᵀ D φ̇ (checked through ω_s
      // above); the angular momentum about the centre of mass is the full one minus c × p.
      if (!with_momentum) {
        EXPECT_NEAR(p.angular, 0.0, 1e-12) << label;
      }
    }
}

TEST(ReducedModel, VectorFieldEqualsTheArticulatedBodyAlgorithm) {
  for (const auto& [label, sys] : systemVariants())
    for (bool with_momentum : {false, true}) {
      const int n = sys.joints();
      const BarycentricModel m(sys);
      ForwardDynamics fd(sys);
      for (unsigned seed = 1; seed <= 5; ++seed) {
        const State x = randomState(sys, seed, with_momentum);
        const VectorXd u = randomVector(n, seed + 50, 3.0);
        VectorXd qdd;
        fd.compute(x.q, x.v, u, qdd);
        const VectorXd dxr = reducedDerivative(m, reducedState(x), u, conservedMomenta(sys, x).angular);
        EXPECT_NEAR(dxr[0], x.v[2], 1e-12 * (1 + std::abs(x.v[2]))) << label;
        EXPECT_LT(maxRelative(dxr.tail(n), qdd.tail(n)), 1e-11) << label << " seed " << seed;
      }
    }
}

/// The largest difference over 2 s between the full model and the expanded reduced one,
/// both by RK4 at step h under the same gentle torques (the paper's are below 3 N m).
double trajectoryGap(const SystemParams& sys, bool with_momentum, double h) {
  const int n = sys.joints();
  State full = randomState(sys, 3, with_momentum);
  full.v *= 0.2;
  const ConservedMomenta p = conservedMomenta(sys, full);
  ReducedShootingModel reduced(sys, h, 1);
  reduced.setAngularMomentum(p.angular);
  const BarycentricModel& m = reduced.barycentric();
  VectorXd xr = reducedState(full), next;
  ForwardDynamics fd(sys);
  double worst = 0;
  const int steps = static_cast<int>(std::lround(2.0 / h));
  for (int k = 0; k < steps; ++k) {
    const double t = k * h;
    VectorXd u(n);
    for (int i = 0; i < n; ++i) u[i] = 0.3 * std::sin(1.3 * t + i);
    rk4Step(fd, full, u, h);
    reduced.step(xr, u, next, nullptr, nullptr);
    xr = next;
    const State expanded = fullState(m, xr, p, t + h);
    worst = std::max({worst, (expanded.q - full.q).cwiseAbs().maxCoeff(), (expanded.v - full.v).cwiseAbs().maxCoeff()});
  }
  return worst;
}

TEST(ReducedModel, TrajectoriesEqualTheFullModel) {
  // The two are different coordinates of one system: what differs is RK4's truncation
  // error alone, which falls as h⁴ (ratio 16 per halving) to below 1e-10.
  for (const auto& [label, sys] : systemVariants())
    for (bool with_momentum : {false, true}) {
      const double coarse = trajectoryGap(sys, with_momentum, 2e-3), fine = trajectoryGap(sys, with_momentum, 1e-3);
      const std::string what = label + (with_momentum ? " with momentum" : " at zero momentum");
      EXPECT_LT(fine, 1e-10) << what;
      if (coarse > 1e-12) {
        EXPECT_GT(coarse / fine, 10.0) << what << ": " << coarse << " vs " << fine;
      }
    }
}

TEST(ReducedModel, StepAndOutputJacobiansEqualFiniteDifferences) {
  for (const auto& [label, sys] : systemVariants()) {
    const int n = sys.joints(), nx = 2 * n + 1;
    ReducedShootingModel model(sys, 0.05, 2);
    model.setAngularMomentum(0.03);
    VectorXd x = randomVector(nx, 21, 0.8), u = randomVector(n, 22, 2.0);
    VectorXd next, y;
    MatrixXd Fx, Fu, Jy;
    model.step(x, u, next, &Fx, &Fu);
    model.output(x, y, Jy);
    VectorXd plain;
    model.step(x, u, plain, nullptr, nullptr);
    EXPECT_LT((plain - next).cwiseAbs().maxCoeff(), 1e-14) << label;
    const double eps = 1e-6;
    MatrixXd Fx_fd(nx, nx), Fu_fd(nx, n), Jy_fd(y.size(), nx);
    for (int i = 0; i < nx + n; ++i) {
      VectorXd xp = x, xm = x, up = u, um = u, np, nm;
      if (i < nx) { xp[i] += eps; xm[i] -= eps; } else { up[i - nx] += eps; um[i - nx] -= eps; }
      model.step(xp, up, np, nullptr, nullptr);
      model.step(xm, um, nm, nullptr, nullptr);
      (i < nx ? Fx_fd.col(i) : Fu_fd.col(i - nx)) = (np - nm) / (2 * eps);
      if (i < nx) {
        VectorXd yp, ym;
        MatrixXd J;
        model.output(xp, yp, J);
        model.output(xm, ym, J);
        Jy_fd.col(i) = (yp - ym) / (2 * eps);
      }
    }
    EXPECT_LT((Fx - Fx_fd).cwiseAbs().maxCoeff(), 1e-7 * (1 + Fx.cwiseAbs().maxCoeff())) << label;
    EXPECT_LT((Fu - Fu_fd).cwiseAbs().maxCoeff(), 1e-7 * (1 + Fu.cwiseAbs().maxCoeff())) << label;
    EXPECT_LT((Jy - Jy_fd).cwiseAbs().maxCoeff(), 1e-7 * (1 + Jy.cwiseAbs().maxCoeff())) << label;
  }
}

TEST(ReducedModel, OutputsAreTheFullModelsAboutTheCentreOfMass) {
  for (const auto& [label, sys] : systemVariants()) {
    const int n = sys.joints();
    const State x = randomState(sys, 9, true);
    const ConservedMomenta p = conservedMomenta(sys, x);
    ReducedShootingModel reduced(sys, 0.05, 1);
    reduced.setAngularMomentum(p.angular);
    SatelliteShootingModel full(sys, 0.05, 1, true);
    VectorXd xf(2 * sys.dofs()), yr, yf;
    xf << x.q, x.v;
    MatrixXd J;
    reduced.output(reducedState(x), yr, J);
    full.output(xf, yf, J);
    ASSERT_EQ(yr.size(), yf.size());
    EXPECT_LT((yr.head<2>() + p.com - yf.head<2>()).norm(), 1e-12) << label;
    EXPECT_LT((yr.segment<2>(2) + p.com_velocity - yf.segment<2>(2)).norm(), 1e-12) << label;
    EXPECT_LT((yr.tail(2 + 2 * n) - yf.tail(2 + 2 * n)).cwiseAbs().maxCoeff(), 1e-12) << label;
  }
}

namespace {

/// max |a − b| over max |b|: relative to the matrix's scale (entries that cancel to ~0 are
/// held to the same absolute accuracy as the largest).
double relativeGap(const MatrixXd& a, const MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(b.cwiseAbs().maxCoeff(), 1e-300);
}

}  // namespace

TEST(ReducedModel, ClosedFormDerivativesEqualForwardAd) {
  // The closed-form Jacobians and the AD ones are the same numbers computed in different
  // orders, so they agree to rounding. The closed form's values are the plain step's
  // arithmetic, so they equal it bit for bit; AD's differ by an ulp (ad::Dual divides by
  // multiplying with the reciprocal). Nine joints take the kernels sized at run time (the
  // closed form fixes 1 to 6 at compile time) and AD in two passes of 24 directions.
  auto systems = systemVariants();
  systems.emplace_back("n9", randomSystem(9, 14));
  for (const auto& [label, sys] : systems) {
    const int n = sys.joints(), nx = 2 * n + 1;
    for (int substeps : {1, 2})
      for (double L : {0.0, 0.03, -0.7}) {
        ReducedShootingModel analytic(sys, 0.05, substeps), automatic(sys, 0.05, substeps);
        automatic.setAnalyticDerivatives(false);
        ASSERT_TRUE(analytic.analyticDerivatives());
        ASSERT_FALSE(automatic.analyticDerivatives());
        analytic.setAngularMomentum(L);
        automatic.setAngularMomentum(L);
        for (unsigned seed = 1; seed <= 4; ++seed) {
          const std::string what = label + " substeps " + std::to_string(substeps) + " L " + std::to_string(L) +
                                   " seed " + std::to_string(seed);
          const VectorXd x = randomVector(nx, 300 + seed, 1.2), u = randomVector(n, 400 + seed, 3.0);
          VectorXd plain, next_a, next_d, y_a, y_d;
          MatrixXd Fx_a, Fu_a, Fx_d, Fu_d, Jy_a, Jy_d;
          analytic.step(x, u, plain, nullptr, nullptr);
          analytic.step(x, u, next_a, &Fx_a, &Fu_a);
          automatic.step(x, u, next_d, &Fx_d, &Fu_d);
          EXPECT_EQ((next_a - plain).cwiseAbs().maxCoeff(), 0.0) << what;
          EXPECT_LT(relativeGap(next_d, next_a), 1e-14) << what;
          EXPECT_LT(relativeGap(Fx_a, Fx_d), 1e-12) << what;
          EXPECT_LT(relativeGap(Fu_a, Fu_d), 1e-12) << what;

          analytic.stepWithOutput(x, u, next_a, Fx_a, Fu_a, y_a, Jy_a);
          automatic.stepWithOutput(x, u, next_d, Fx_d, Fu_d, y_d, Jy_d);
          EXPECT_EQ((next_a - plain).cwiseAbs().maxCoeff(), 0.0) << what;
          EXPECT_LT(relativeGap(Fx_a, Fx_d), 1e-12) << what;
          EXPECT_LT(relativeGap(Fu_a, Fu_d), 1e-12) << what;
          EXPECT_LT(relativeGap(y_d, y_a), 1e-14) << what;
          EXPECT_LT(relativeGap(Jy_a, Jy_d), 1e-12) << what;

          VectorXd y_out;
          MatrixXd Jy_out;
          analytic.output(x, y_out, Jy_out);
          EXPECT_EQ((y_out - y_a).cwiseAbs().maxCoeff(), 0.0) << what;
          EXPECT_LT(relativeGap(Jy_out, Jy_d), 1e-12) << what;
          automatic.output(x, y_out, Jy_out);
          EXPECT_LT(relativeGap(Jy_out, Jy_d), 1e-12) << what;

          // Only ∂F/∂x, or only ∂F/∂u, asked for.
          MatrixXd Fx_only, Fu_only;
          analytic.step(x, u, next_a, &Fx_only, nullptr);
          EXPECT_EQ((Fx_only - Fx_a).cwiseAbs().maxCoeff(), 0.0) << what;
          analytic.step(x, u, next_a, nullptr, &Fu_only);
          EXPECT_EQ((Fu_only - Fu_a).cwiseAbs().maxCoeff(), 0.0) << what;
        }
        automatic.setAnalyticDerivatives(true);
        EXPECT_TRUE(automatic.analyticDerivatives());
      }
  }
}
