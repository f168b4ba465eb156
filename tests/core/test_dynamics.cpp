#include "test_support.hpp"

#include <spacearm/derivatives.hpp>
#include <spacearm/dynamics.hpp>
#include <spacearm/simulation.hpp>

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>

using namespace spacearm;
using namespace spacearm::test;

namespace {

VectorXd qddOf(const SystemParams& sys, const VectorXd& q, const VectorXd& v, const VectorXd& u) {
  ForwardDynamics fd(sys);
  VectorXd a;
  fd.compute(q, v, u, a);
  return a;
}

}  // namespace

TEST(Kinematics, PaperInitialEndEffector) {
  const Scenario s = paperScenario();
  const Vector2d ee = endEffector(s.system, s.initial.q);
  EXPECT_NEAR(ee.x(), 1.486, 5e-4);
  EXPECT_NEAR(ee.y(), 0.360, 1e-3);
  // By hand: r_g + l1 (cos .4, sin .4) + l2 (cos .2, sin .2).
  EXPECT_NEAR(ee.x(), 0.327 + 0.62 * std::cos(0.4) + 0.6 * std::cos(0.2), 1e-12);
  EXPECT_NEAR(ee.y(), 0.62 * std::sin(0.4) + 0.6 * std::sin(0.2), 1e-12);
}

TEST(MassMatrix, BlockFormulaEqualsRecursionAndIsSpd) {
  for (const auto& [name, sys] : systemVariants()) {
    for (unsigned k = 0; k < 5; ++k) {
      const VectorXd q = randomVector(sys.dofs(), 100 + k, 2.0);
      const MatrixXd Mb = massMatrixBlocks(sys, q), Mr = massMatrix(sys, q);
      EXPECT_TRUE(Mb.isApprox(Mr, 1e-12)) << name << "\n" << Mb << "\n\n" << Mr;
      EXPECT_LT((Mr - Mr.transpose()).norm(), 1e-12 * Mr.norm()) << name;
      Eigen::LLT<MatrixXd> llt(Mr);
      EXPECT_EQ(llt.info(), Eigen::Success) << name;
      // Kinetic energy from the spatial velocities equals ½ vᵀ M v.
      const VectorXd v = randomVector(sys.dofs(), 200 + k);
      EXPECT_NEAR(kineticEnergy(sys, q, v), 0.5 * v.dot(Mb * v), 1e-12 * (1 + v.squaredNorm())) << name;
    }
  }
}

TEST(ForwardDynamics, ArticulatedBodyEqualsMassMatrixSolve) {
  for (const auto& [name, sys] : systemVariants()) {
    const VectorXd q = randomVector(sys.dofs(), 1, 1.5), v = randomVector(sys.dofs(), 2), u = randomVector(sys.joints(), 3, 5);
    VectorXd Q = VectorXd::Zero(sys.dofs());
    Q.tail(sys.joints()) = u;
    const VectorXd expected = massMatrixBlocks(sys, q).llt().solve(Q - biasForces(sys, q, v));
    EXPECT_TRUE(qddOf(sys, q, v, u).isApprox(expected, 1e-10)) << name;
  }
}

TEST(Coriolis, BiasEqualsLagrangianByFiniteDifferences) {
  // C(q, q̇) q̇ = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q with Ṁ = Σ_k ∂M/∂q_k q̇_k.
  for (const auto& [name, sys] : systemVariants()) {
    const int nv = sys.dofs();
    const VectorXd q = randomVector(nv, 5, 1.5), v = randomVector(nv, 6);
    const double h = 1e-6;
    MatrixXd Mdot = MatrixXd::Zero(nv, nv);
    VectorXd dT(nv);
    for (int k = 0; k < nv; ++k) {
      VectorXd qp = q, qm = q;
      qp[k] += h;
      qm[k] -= h;
      const MatrixXd dM = (massMatrixBlocks(sys, qp) - massMatrixBlocks(sys, qm)) / (2 * h);
      Mdot += dM * v[k];
      dT[k] = 0.5 * v.dot(dM * v);
    }
    const VectorXd expected = Mdot * v - dT;
    EXPECT_LT((biasForces(sys, q, v) - expected).norm(), 1e-7 * (1 + expected.norm())) << name;
  }
}

TEST(Energy, PowerBalanceAlongSimulatedMotion) {
  // dT/dt = q̇ᵀ Q along the motion, Q = [0, 0, 0, u].
  for (const auto& [name, sys] : systemVariants()) {
    ForwardDynamics fd(sys);
    State x{randomVector(sys.dofs(), 7, 1.0), VectorXd::Zero(sys.dofs())};
    const VectorXd u = randomVector(sys.joints(), 8, 2.0);
    const double h = 1e-4;
    for (int k = 0; k < 2000; ++k) rk4Step(fd, x, u, h);  // get moving
    State xm = x, xp = x;
    // T(t + h) − T(t − h) over 2h, with the backward step integrated from x as well.
    rk4Step(fd, xp, u, h);
    // Backward: integrate with −h.
    rk4Step(fd, xm, u, -h);
    const double dTdt = (kineticEnergy(sys, xp.q, xp.v) - kineticEnergy(sys, xm.q, xm.v)) / (2 * h);
    const double power = x.v.tail(sys.joints()).dot(u);
    EXPECT_NEAR(dTdt, power, 1e-6 * (1 + std::abs(power))) << name;
  }
}

namespace {
/// Largest momentum and CoM drift of a run from rest under time-varying torques.
struct Drift { double linear, angular, com; };
Drift driftOfRun(const SystemParams& sys, double h, double T, double amplitude = 8.0) {
  ForwardDynamics fd(sys);
  State x{VectorXd::Zero(sys.dofs()), VectorXd::Zero(sys.dofs())};
  x.q.tail(sys.joints()).setConstant(0.3);
  const Vector2d c0 = centreOfMass(sys, x.q);
  Drift d{0, 0, 0};
  const int steps = static_cast<int>(std::lround(T / h));
  VectorXd u(sys.joints());
  for (int k = 0; k < steps; ++k) {
    // Torques piecewise constant over 0.1 s so both step sizes see the same input.
    const double tk = std::floor(k * h / 0.1) * 0.1;
    for (int i = 0; i < sys.joints(); ++i) u[i] = amplitude * std::sin(3.0 * tk + i);
    rk4Step(fd, x, u, h);
    const Momentum p = momentum(sys, x.q, x.v);
    d.linear = std::max(d.linear, p.linear.norm());
    d.angular = std::max(d.angular, std::abs(p.angular));
    d.com = std::max(d.com, (centreOfMass(sys, x.q) - c0).norm());
  }
  return d;
}
}  // namespace

TEST(Momentum, ConservedFromRestToRk4OrderFour) {
  const SystemParams sys = paperSystem();
  const Drift coarse = driftOfRun(sys, 0.01, 4.0, 2.0), fine = driftOfRun(sys, 0.005, 4.0, 2.0);
  // Torques large enough that the truncation error stands above round-off.
  EXPECT_GT(coarse.angular, 1e-8);
  EXPECT_LT(coarse.angular, 1e-4);
  const double ratio_angular = coarse.angular / fine.angular, ratio_linear = coarse.linear / fine.linear;
  EXPECT_GT(ratio_angular, 12.0) << coarse.angular << " vs " << fine.angular;
  EXPECT_LT(ratio_angular, 20.0);
  EXPECT_GT(ratio_linear, 12.0) << coarse.linear << " vs " << fine.linear;
  EXPECT_LT(ratio_linear, 20.0);
  EXPECT_LT(fine.com, 1e-6);
}

TEST(Jacobians, ManipulatorAndSatelliteAgainstFiniteDifferences) {
  for (const auto& variant : systemVariants()) {
    // Plain references, which lambdas capture (structured bindings they may not, in C++17).
    const std::string& name = variant.first;
    const SystemParams& sys = variant.second;
    const int n = sys.joints();
    const VectorXd q = randomVector(sys.dofs(), 9, 1.5);
    auto eeOfJoints = [&](const VectorXd& th) {
      VectorXd qq = q;
      qq.tail(n) = th;
      VectorXd out(3);
      out << endEffector(sys, qq), qq[2] + th.sum();
      return out;
    };
    auto eeOfBase = [&](const VectorXd& b) {
      VectorXd qq = q;
      qq.head<3>() = b;
      VectorXd out(3);
      out << endEffector(sys, qq), b[2] + q.tail(n).sum();
      return out;
    };
    EXPECT_TRUE(manipulatorJacobian(sys, q).isApprox(numericJacobian(eeOfJoints, VectorXd(q.tail(n))), 1e-8)) << name;
    EXPECT_TRUE(satelliteJacobian(sys, q).isApprox(numericJacobian(eeOfBase, VectorXd(q.head<3>())), 1e-8)) << name;
    for (int i = 0; i < n; ++i) {
      auto com = [&](const VectorXd& qq) { return VectorXd(kinematics(sys, qq).coms[i]); };
      EXPECT_TRUE(comJacobian(sys, q, i).isApprox(numericJacobian(com, q), 1e-8)) << name << " link " << i;
    }
    MatrixXd J;
    Vector2d ee;
    endEffectorJacobian(sys, q, ee, J);
    EXPECT_TRUE(J.isApprox(numericJacobian([&](const VectorXd& qq) { return VectorXd(endEffector(sys, qq)); }, q), 1e-8));
  }
}

TEST(Jacobians, DynamicJacobianGivesEndEffectorVelocityUnderZeroMomentum) {
  for (const auto& [name, sys] : systemVariants()) {
    ForwardDynamics fd(sys);
    State x{VectorXd::Zero(sys.dofs()), VectorXd::Zero(sys.dofs())};
    x.q.tail(sys.joints()) = randomVector(sys.joints(), 10, 1.0);
    const VectorXd u = randomVector(sys.joints(), 11, 1.0);
    for (int k = 0; k < 500; ++k) rk4Step(fd, x, u, 1e-3);
    const MatrixXd JDyn = dynamicJacobian(sys, x.q);
    const VectorXd twist = JDyn * x.v.tail(sys.joints());
    const Vector2d vee = endEffectorVelocity(sys, x.q, x.v);
    EXPECT_LT((twist.head<2>() - vee).norm(), 1e-9 * (1 + vee.norm())) << name;
    // Its rotation row gives the last link's angular rate ω_s + Σ θ̇.
    EXPECT_NEAR(twist[2], x.v[2] + x.v.tail(sys.joints()).sum(), 1e-9) << name;
  }
}

TEST(FixedBase, HugeSatelliteEqualsTextbookTwoLinkArm) {
  SystemParams sys = paperSystem();
  sys.satellite.mass = 1e12;
  sys.satellite.inertia = 1e12;
  const LinkParams& L1 = sys.links[0];
  const LinkParams& L2 = sys.links[1];
  const double m1 = L1.mass, m2 = L2.mass, l1 = L1.length, c1 = L1.com, c2 = L2.com, I1 = L1.inertia, I2 = L2.inertia;
  for (unsigned k = 0; k < 5; ++k) {
    VectorXd q = VectorXd::Zero(5), v = VectorXd::Zero(5);
    q.tail<2>() = randomVector(2, 30 + k, 2.0);
    v.tail<2>() = randomVector(2, 40 + k, 1.5);
    const VectorXd u = randomVector(2, 50 + k, 3.0);
    const double cq2 = std::cos(q[4]), sq2 = std::sin(q[4]);
    Eigen::Matrix2d M;
    M(0, 0) = I1 + I2 + m1 * c1 * c1 + m2 * (l1 * l1 + c2 * c2 + 2 * l1 * c2 * cq2);
    M(0, 1) = M(1, 0) = I2 + m2 * (c2 * c2 + l1 * c2 * cq2);
    M(1, 1) = I2 + m2 * c2 * c2;
    const double hh = m2 * l1 * c2 * sq2;
    const Eigen::Vector2d c(-hh * (2 * v[3] * v[4] + v[4] * v[4]), hh * v[3] * v[3]);
    const Eigen::Vector2d expected = M.inverse() * (u - c);
    const VectorXd qdd = qddOf(sys, q, v, u);
    EXPECT_LT((qdd.tail<2>() - expected).norm(), 1e-9 * (1 + expected.norm()));
    EXPECT_LT(qdd.head<3>().norm(), 1e-9);
    const MatrixXd Mq = massMatrix(sys, q);
    EXPECT_TRUE(Mq.bottomRightCorner(2, 2).isApprox(MatrixXd(M), 1e-12));
    // On a fixed base the dynamic Jacobian is the geometric one.
    EXPECT_TRUE(dynamicJacobian(sys, q).isApprox(manipulatorJacobian(sys, q), 1e-9));
  }
}

TEST(AutomaticDifferentiation, ForwardDynamicsJacobianEqualsFiniteDifferences) {
  for (const auto& variant : systemVariants()) {
    // Plain references, which lambdas capture (structured bindings they may not, in C++17).
    const std::string& name = variant.first;
    const SystemParams& sys = variant.second;
    const int nv = sys.dofs(), n = sys.joints();
    const VectorXd q = randomVector(nv, 60, 1.5), v = randomVector(nv, 61), u = randomVector(n, 62, 3);
    DynamicsDerivatives dd(sys);
    VectorXd qdd;
    MatrixXd J;
    dd.compute(q, v, u, qdd, J);
    EXPECT_TRUE(qdd.isApprox(qddOf(sys, q, v, u), 1e-13)) << name;
    VectorXd x(2 * nv + n);
    x << q, v, u;
    const MatrixXd Jfd = numericJacobian(
        [&](const VectorXd& z) { return qddOf(sys, z.head(nv), z.segment(nv, nv), z.tail(n)); }, x);
    EXPECT_LT((J - Jfd).norm(), 1e-6 * (1 + J.norm())) << name;  // chunked when 2nv + n > 12
  }
}

TEST(AutomaticDifferentiation, Rk4StepJacobianEqualsFiniteDifferences) {
  for (const auto& [name, sys] : systemVariants()) {
    const int nv = sys.dofs(), n = sys.joints();
    Rk4Derivatives rk(sys, 0.05, 2);
    const VectorXd x = randomVector(2 * nv, 70, 1.0), u = randomVector(n, 71, 2.0);
    VectorXd next, next_plain;
    MatrixXd Fx, Fu;
    rk.compute(x, u, next, &Fx, &Fu);
    rk.compute(x, u, next_plain, nullptr, nullptr);
    EXPECT_TRUE(next.isApprox(next_plain, 1e-14)) << name;
    auto F = [&](const VectorXd& z) {
      VectorXd out;
      rk.compute(z.head(2 * nv), z.tail(n), out, nullptr, nullptr);
      return out;
    };
    VectorXd z(2 * nv + n);
    z << x, u;
    const MatrixXd Jfd = numericJacobian(F, z);
    EXPECT_LT((Fx - Jfd.leftCols(2 * nv)).norm(), 1e-6 * (1 + Fx.norm())) << name;
    EXPECT_LT((Fu - Jfd.rightCols(n)).norm(), 1e-6 * (1 + Fu.norm())) << name;
  }
}
