#include "test_support.hpp"

#include <spacearm/dynamics.hpp>
#include <spacearm/spatial.hpp>
#include <spacearm/spatial_impl.hpp>

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <cmath>
#include <random>

using namespace spacearm;
using namespace spacearm::test;

namespace {

Vector6d entries(double xx, double yy, double zz, double xy = 0, double xz = 0, double yz = 0) {
  return (Vector6d() << xx, yy, zz, xy, xz, yz).finished();
}

/// A 6-DoF arm of about 2.3 m reach on a 300 kg satellite, axes z-y-y-z-y-z as an
/// industrial arm's, with centres of mass and products of inertia a little off its axes
/// so that no term vanishes by symmetry.
SpatialSystem arm6() {
  SpatialSystem s;
  s.satellite.mass = 300;
  s.satellite.inertia = entries(60, 55, 45, 1.5, -0.8, 0.6);
  auto link = [](Vector3d origin, Vector3d axis, double m, Vector3d com, Vector6d I) {
    SpatialLink l;
    l.joint_origin = origin;
    l.joint_axis = axis;
    l.mass = m;
    l.com = com;
    l.inertia = I;
    return l;
  };
  const Vector3d z = Vector3d::UnitZ(), y = Vector3d::UnitY();
  s.links = {link({0.9, 0.1, 0.7}, z, 12, {0, 0.01, 0.12}, entries(0.20, 0.20, 0.12, 0, 0, 0.01)),
             link({0, 0.12, 0.25}, y, 15, {0.02, 0, 0.45}, entries(1.10, 1.12, 0.08, 0, 0.02, 0)),
             link({0, -0.1, 0.9}, y, 8, {0, 0.01, 0.40}, entries(0.45, 0.46, 0.04, 0, 0, 0.01)),
             link({0, 0, 0.8}, z, 3, {0, 0, 0.05}, entries(0.02, 0.02, 0.01)),
             link({0, 0, 0.1}, y, 2, {0.005, 0, 0.05}, entries(0.010, 0.010, 0.006)),
             link({0, 0, 0.1}, z, 1.5, {0, 0.01, 0.06}, entries(0.006, 0.006, 0.004, 0.0005, 0, 0))};
  s.ee = Vector3d(0, 0, 0.15);
  s.torque_limit = (VectorXd(6) << 200, 200, 100, 30, 30, 15).finished();
  return s;
}

Matrix3d randomRotation(std::mt19937& g) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Quaterniond r(n(g), n(g), n(g), n(g));
  return r.normalized().toRotationMatrix();
}

/// An n-link arm with random axes, offsets and inertias (each a box's, turned).
SpatialSystem randomArm(int n, unsigned seed) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> u(-1, 1), p(0.2, 1.5);
  auto box = [&](double m) {
    const double a = p(g), b = p(g), c = p(g);
    const Vector3d d(b * b + c * c, a * a + c * c, a * a + b * b);
    const Matrix3d R = randomRotation(g);
    const Matrix3d I = R * (m / 12.0 * d).asDiagonal() * R.transpose();
    return entries(I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2));
  };
  SpatialSystem s;
  s.satellite.mass = 40 * p(g);
  s.satellite.inertia = box(s.satellite.mass);
  for (int i = 0; i < n; ++i) {
    SpatialLink l;
    l.joint_origin = 0.4 * Vector3d(u(g), u(g), u(g));
    l.joint_axis = Vector3d(u(g), u(g), u(g)).normalized();
    l.mass = 3 * p(g);
    l.com = 0.2 * Vector3d(u(g), u(g), u(g));
    l.inertia = 0.1 * box(l.mass);
    s.links.push_back(l);
  }
  s.ee = 0.3 * Vector3d(u(g), u(g), u(g));
  s.torque_limit = VectorXd::Constant(n, 50);
  return s;
}

std::vector<std::pair<std::string, SpatialSystem>> spatialVariants() {
  return {{"arm6", arm6()}, {"random1", randomArm(1, 21)}, {"random3", randomArm(3, 22)}, {"random7", randomArm(7, 23)}};
}

/// A configuration with a random unit quaternion.
VectorXd randomConfiguration(const SpatialSystem& sys, unsigned seed, double scale = 1.5) {
  VectorXd q = randomVector(sys.configurations(), seed, scale);
  q.segment<4>(3).normalize();
  return q;
}

VectorXd vdotOf(const SpatialSystem& sys, const VectorXd& q, const VectorXd& v, const VectorXd& u,
                const SpatialWrench& w = {}) {
  SpatialForwardDynamics fd(sys);
  VectorXd a;
  fd.compute(q, v, u, a, w);
  return a;
}

/// The generalized force of joint torques u and a wrench w at state q: [f, Rᵀ n, u].
VectorXd generalizedForce(const SpatialSystem& sys, const VectorXd& q, const VectorXd& u, const SpatialWrench& w) {
  const Matrix3d R = kinematics(sys, q).base_rotation;
  VectorXd Q(sys.dofs());
  Q << w.force, R.transpose() * w.torque, u;
  return Q;
}

/// Unit quaternion (w, x, y, z) of the rotation vector phi.
Eigen::Vector4d quaternionExp(const Vector3d& phi) {
  const double a = phi.norm();
  const double s = a < 1e-8 ? 0.5 : std::sin(0.5 * a) / a;
  return Eigen::Vector4d(std::cos(0.5 * a), s * phi.x(), s * phi.y(), s * phi.z());
}
Eigen::Vector4d quaternionProduct(const Eigen::Vector4d& a, const Eigen::Vector4d& b) {
  const Vector3d va = a.tail<3>(), vb = b.tail<3>();
  Eigen::Vector4d r;
  r[0] = a[0] * b[0] - va.dot(vb);
  r.tail<3>() = a[0] * vb + b[0] * va + va.cross(vb);
  return r;
}
Matrix3d hat(const Vector3d& r) {
  Matrix3d m;
  m << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
  return m;
}

/// Sinusoidal torques u_i = amplitude M_ii sin((0.7 + 0.3 i) t + i), M_ii the joint's
/// diagonal entry of the mass matrix at the start (so that no joint is driven much harder
/// than another), piecewise constant over 0.1 s so that runs with different steps see the
/// same input.
VectorXd sinusoidalTorque(const VectorXd& joint_inertia, double t, double amplitude) {
  const double tk = std::floor(t / 0.1 + 1e-9) * 0.1;
  VectorXd u(joint_inertia.size());
  for (int i = 0; i < u.size(); ++i) u[i] = amplitude * joint_inertia[i] * std::sin((0.7 + 0.3 * i) * tk + i);
  return u;
}

}  // namespace

TEST(SpatialPlanar, ArmNormalToThePlaneEqualsThePlanarModel) {
  // The planar system's numbers as a spatial system: joint axes along z, links along their
  // x axes, out-of-plane principal moments Ixx = Iyy = Izz (any such values keep the motion
  // planar), the base moving in x, y and yaw.
  const SystemParams planar = paperSystem();
  const SpatialSystem sys = spatialFromPlanar(planar);
  ASSERT_NO_THROW(sys.validate());
  const int n = planar.joints();
  // Spatial v indices of the planar [vx, vy, ω, θ̇...].
  std::vector<int> idx = {0, 1, 5};
  for (int i = 0; i < n; ++i) idx.push_back(6 + i);
  auto toSpatialQ = [](const VectorXd& qp) { return spatialConfiguration(qp); };
  auto toSpatialV = [](const VectorXd& vp) { return spatialVelocity(vp); };
  for (unsigned k = 0; k < 10; ++k) {
    const VectorXd qp = randomVector(planar.dofs(), 300 + k, 3.0), vp = randomVector(planar.dofs(), 400 + k, 2.0);
    const VectorXd u = randomVector(n, 500 + k, 10.0);
    const VectorXd q = toSpatialQ(qp), v = toSpatialV(vp);

    const MatrixXd Mp = massMatrix(planar, qp), Ms = massMatrix(sys, q);
    const MatrixXd Msub = Ms(idx, idx);
    EXPECT_LT((Msub - Mp).cwiseAbs().maxCoeff(), 1e-12 * Mp.cwiseAbs().maxCoeff()) << "\n" << Msub << "\n\n" << Mp;

    const VectorXd bp = biasForces(planar, qp, vp), bs = biasForces(sys, q, v);
    EXPECT_LT((VectorXd(bs(idx)) - bp).cwiseAbs().maxCoeff(), 1e-12 * (1 + bp.cwiseAbs().maxCoeff()));

    Wrench wp;
    wp.force = randomVector(2, 600 + k, 5.0);
    wp.torque = 2.0;
    SpatialWrench ws;
    ws.force << wp.force, 0;
    ws.torque << 0, 0, wp.torque;
    ForwardDynamics fdp(planar);
    VectorXd ap;
    fdp.compute(qp, vp, u, ap, wp);
    const VectorXd as = vdotOf(sys, q, v, u, ws);
    const double scale = 1 + ap.cwiseAbs().maxCoeff();
    EXPECT_LT((VectorXd(as(idx)) - ap).cwiseAbs().maxCoeff(), 1e-12 * scale) << as.transpose() << "\n" << ap.transpose();
    // The motion stays in the plane: no vz, wx, wy acceleration.
    EXPECT_LT(std::abs(as[2]) + std::abs(as[3]) + std::abs(as[4]), 1e-12 * scale);

    // Kinematics, energy, momentum and the dynamic Jacobian agree too.
    const Kinematics kp = kinematics(planar, qp);
    const SpatialKinematics ks = kinematics(sys, q);
    EXPECT_LT((ks.ee.head<2>() - kp.ee).norm() + std::abs(ks.ee.z()), 1e-12);
    for (int i = 0; i < n; ++i) EXPECT_LT((ks.coms[i].head<2>() - kp.coms[i]).norm(), 1e-12);
    EXPECT_NEAR(kineticEnergy(sys, q, v), kineticEnergy(planar, qp, vp), 1e-12 * (1 + kineticEnergy(planar, qp, vp)));
    const Momentum hp = momentum(planar, qp, vp);
    const SpatialMomentum hs = momentum(sys, q, v);
    EXPECT_LT((hs.linear.head<2>() - hp.linear).norm() + std::abs(hs.linear.z()), 1e-12 * (1 + hp.linear.norm()));
    EXPECT_NEAR(hs.angular.z(), hp.angular, 1e-12 * (1 + std::abs(hp.angular)));
    const MatrixXd Jp = dynamicJacobian(planar, qp), Js = dynamicJacobian(sys, q);
    const std::vector<int> rows = {0, 1, 5};
    EXPECT_LT((MatrixXd(Js(rows, Eigen::all)) - Jp).cwiseAbs().maxCoeff(), 1e-12 * (1 + Jp.cwiseAbs().maxCoeff()));
  }
}

TEST(SpatialDynamics, MassMatrixIsSpdAndArticulatedBodyEqualsItsSolve) {
  for (const auto& [name, sys] : spatialVariants()) {
    ASSERT_NO_THROW(sys.validate()) << name;
    for (unsigned k = 0; k < 5; ++k) {
      const VectorXd q = randomConfiguration(sys, 700 + k), v = randomVector(sys.dofs(), 710 + k);
      const VectorXd u = randomVector(sys.joints(), 720 + k, 5.0);
      SpatialWrench w;
      w.force = randomVector(3, 730 + k, 20.0);
      w.torque = randomVector(3, 740 + k, 5.0);
      const MatrixXd M = massMatrix(sys, q);
      EXPECT_LT((M - M.transpose()).norm(), 1e-13 * M.norm()) << name;
      const Eigen::SelfAdjointEigenSolver<MatrixXd> es(M);
      EXPECT_GT(es.eigenvalues().minCoeff(), 0.0) << name;
      EXPECT_NEAR(kineticEnergy(sys, q, v), 0.5 * v.dot(M * v), 1e-12 * (1 + v.squaredNorm() * M.norm())) << name;

      const VectorXd Q = generalizedForce(sys, q, u, w);
      const VectorXd expected = M.llt().solve(Q - biasForces(sys, q, v));
      const VectorXd a = vdotOf(sys, q, v, u, w);
      EXPECT_TRUE(a.isApprox(expected, 1e-10)) << name << "\n" << a.transpose() << "\n" << expected.transpose();
      EXPECT_TRUE(inverseDynamics(sys, q, v, a).isApprox(Q, 1e-10)) << name;
    }
  }
}

TEST(SpatialDynamics, InverseDynamicsIsGalileanInvariant) {
  // Moving the whole system, or adding a uniform velocity to every body (the satellite's
  // linear velocity), changes no force: the NMPC's sensitivities rely on it.
  for (const auto& [name, sys] : spatialVariants()) {
    for (unsigned k = 0; k < 3; ++k) {
      VectorXd q = randomConfiguration(sys, 750 + k), v = randomVector(sys.dofs(), 760 + k);
      const VectorXd a = randomVector(sys.dofs(), 770 + k);
      const VectorXd Q = inverseDynamics(sys, q, v, a);
      q.head<3>() += randomVector(3, 780 + k, 5.0);
      v.head<3>() += randomVector(3, 790 + k, 3.0);
      EXPECT_LT((inverseDynamics(sys, q, v, a) - Q).norm(), 1e-12 * (1 + Q.norm())) << name;
    }
  }
}

TEST(SpatialEnergy, PowerBalanceAlongTheFlow) {
  // dT/dt = vᵀ Q with Q = [f, Rᵀ n, u]: the body-frame rate pairs with the body-frame torque.
  for (const auto& [name, sys] : spatialVariants()) {
    for (bool with_wrench : {false, true}) {
      SpatialForwardDynamics fd(sys);
      VectorXd q = randomConfiguration(sys, 800), v = randomVector(sys.dofs(), 801);
      const VectorXd u = randomVector(sys.joints(), 802, 5.0);
      SpatialWrench w;
      if (with_wrench) {
        w.force = randomVector(3, 803, 20.0);
        w.torque = randomVector(3, 804, 5.0);
      }
      for (int k = 0; k < 200; ++k) spatialRk4Step(fd, q, v, u, 1e-3, w);  // get moving
      const double h = 1e-4;
      VectorXd qp = q, vp = v, qm = q, vm = v;
      spatialRk4Step(fd, qp, vp, u, h, w);
      spatialRk4Step(fd, qm, vm, u, -h, w);
      const double dTdt = (kineticEnergy(sys, qp, vp) - kineticEnergy(sys, qm, vm)) / (2 * h);
      const double power = v.dot(generalizedForce(sys, q, u, w));
      EXPECT_NEAR(dTdt, power, 1e-6 * (1 + std::abs(power))) << name << (with_wrench ? " with wrench" : "");
    }
  }
}

namespace {
/// The mass matrix in the chart ξ = [p, φ, θ] around q0, whose attitude is q0 ⊗ exp(φ):
/// there v = B(φ) ξ̇ with B = diag(1, J_r(φ), 1), J_r the right Jacobian of SO(3), so
/// T = ½ ξ̇ᵀ Bᵀ M B ξ̇.
MatrixXd chartMassMatrix(const SpatialSystem& sys, const VectorXd& q0, const VectorXd& xi) {
  const int n = sys.joints();
  VectorXd q = q0;
  q.head<3>() += xi.head<3>();
  q.segment<4>(3) = quaternionProduct(q0.segment<4>(3), quaternionExp(xi.segment<3>(3)));
  q.tail(n) += xi.tail(n);
  const Vector3d phi = xi.segment<3>(3);
  const double a = phi.norm();
  // (1 − cos a)/a² and (a − sin a)/a³, by their series where the quotients lose digits.
  const double c1 = a < 1e-2 ? 0.5 - a * a / 24 + a * a * a * a / 720 : (1 - std::cos(a)) / (a * a);
  const double c2 = a < 1e-2 ? 1.0 / 6 - a * a / 120 + a * a * a * a / 5040 : (a - std::sin(a)) / (a * a * a);
  const Matrix3d P = hat(phi);
  MatrixXd B = MatrixXd::Identity(sys.dofs(), sys.dofs());
  B.block<3, 3>(3, 3) = Matrix3d::Identity() - c1 * P + c2 * P * P;
  return B.transpose() * massMatrix(sys, q) * B;
}
}  // namespace

TEST(SpatialCoriolis, BiasEqualsEulerLagrangeInALocalChart) {
  // The quaternion is no set of generalized coordinates, but ξ = [p, φ, θ] with attitude
  // q0 ⊗ exp(φ) is one near φ = 0, with Lagrangian T(ξ, ξ̇) = ½ ξ̇ᵀ M̃(ξ) ξ̇ (chartMassMatrix).
  // Euler-Lagrange there: M̃ ξ̈ + Ṁ̃ ξ̇ − ½ ∂(ξ̇ᵀ M̃ ξ̇)/∂ξ = Bᵀ Q. At φ = 0, B = 1 and
  // Ḃ ξ̇ = −½ φ̇ × φ̇ = 0, so ξ̇ = v, ξ̈ = v̇ and the bracket is C(q, v) v.
  for (const auto& [name, sys] : spatialVariants()) {
    const int nv = sys.dofs();
    const VectorXd q = randomConfiguration(sys, 900), v = randomVector(nv, 901, 1.5);
    const VectorXd xi0 = VectorXd::Zero(nv);
    ASSERT_LT((chartMassMatrix(sys, q, xi0) - massMatrix(sys, q)).norm(), 1e-14 * massMatrix(sys, q).norm());
    const double h = 1e-6;
    MatrixXd Mdot = MatrixXd::Zero(nv, nv);
    VectorXd dT(nv);
    for (int k = 0; k < nv; ++k) {
      VectorXd xp = xi0, xm = xi0;
      xp[k] += h;
      xm[k] -= h;
      const MatrixXd dM = (chartMassMatrix(sys, q, xp) - chartMassMatrix(sys, q, xm)) / (2 * h);
      Mdot += dM * v[k];
      dT[k] = 0.5 * v.dot(dM * v);
    }
    const VectorXd expected = Mdot * v - dT;
    const VectorXd bias = biasForces(sys, q, v);
    EXPECT_LT((bias - expected).norm(), 1e-7 * (1 + expected.norm())) << name << "\n"
                                                                      << bias.transpose() << "\n"
                                                                      << expected.transpose();
  }
}

namespace {
/// Largest change of the momentum over a run under joint torques and no external wrench.
struct MomentumDrift {
  double linear = 0, angular = 0, quaternion_norm = 0, attitude_angle = 0;
  double initial_linear = 0, initial_angular = 0;  ///< |P0|, |L0|
};
MomentumDrift momentumDrift(const SpatialSystem& sys, double h, double T, double amplitude) {
  SpatialForwardDynamics fd(sys);
  VectorXd q = VectorXd::Zero(sys.configurations()), v(sys.dofs());
  q.segment<4>(3) = Eigen::Vector4d(1, 0.2, -0.3, 0.1).normalized();
  q.tail(sys.joints()).setConstant(0.3);
  for (int i = 0; i < sys.dofs(); ++i) v[i] = 0.05 * std::sin(1.0 + i);
  const VectorXd joint_inertia = massMatrix(sys, q).diagonal().tail(sys.joints());
  const SpatialMomentum h0 = momentum(sys, q, v);
  const Eigen::Quaterniond att0(q[3], q[4], q[5], q[6]);
  MomentumDrift d;
  d.initial_linear = h0.linear.norm();
  d.initial_angular = h0.angular.norm();
  const int steps = static_cast<int>(std::lround(T / h));
  for (int k = 0; k < steps; ++k) {
    spatialRk4Step(fd, q, v, sinusoidalTorque(joint_inertia, k * h, amplitude), h);
    const SpatialMomentum p = momentum(sys, q, v);
    d.linear = std::max(d.linear, (p.linear - h0.linear).norm());
    d.angular = std::max(d.angular, (p.angular - h0.angular).norm());
    d.quaternion_norm = std::max(d.quaternion_norm, std::abs(q.segment<4>(3).norm() - 1));
    const Eigen::Quaterniond att(q[3], q[4], q[5], q[6]);
    d.attitude_angle = std::max(d.attitude_angle, att0.angularDistance(att));
  }
  return d;
}
}  // namespace

TEST(SpatialMomentum, ConservedToRk4OrderFour) {
  const SpatialSystem sys = arm6();
  const MomentumDrift coarse = momentumDrift(sys, 0.02, 4.0, 0.2), fine = momentumDrift(sys, 0.01, 4.0, 0.2);
  // Truncation error well above round-off, and small.
  EXPECT_GT(coarse.angular, 1e-9);
  EXPECT_LT(coarse.angular, 1e-4);
  const double ratio_angular = coarse.angular / fine.angular, ratio_linear = coarse.linear / fine.linear;
  EXPECT_GT(ratio_angular, 10.0) << coarse.angular << " vs " << fine.angular;
  EXPECT_LT(ratio_angular, 22.0) << coarse.angular << " vs " << fine.angular;
  EXPECT_GT(ratio_linear, 10.0) << coarse.linear << " vs " << fine.linear;
  EXPECT_LT(ratio_linear, 22.0) << coarse.linear << " vs " << fine.linear;
}

TEST(SpatialJacobian, DynamicJacobianGivesTheSimulatedEndEffectorVelocityAtZeroMomentum) {
  for (const auto& [name, sys] : spatialVariants()) {
    const int n = sys.joints();
    VectorXd q = randomConfiguration(sys, 1100), v(sys.dofs());
    // The satellite's velocity that makes the momentum zero for these joint rates.
    v.tail(n) = randomVector(n, 1101, 1.0);
    const MatrixXd M = massMatrix(sys, q);
    v.head<6>() = -M.topLeftCorner(6, 6).llt().solve(M.topRightCorner(6, n) * v.tail(n));
    const SpatialMomentum h0 = momentum(sys, q, v);
    ASSERT_LT(h0.linear.norm() + h0.angular.norm(), 1e-10) << name;
    SpatialForwardDynamics fd(sys);
    // Gentle torques: the motion only has to reach another zero-momentum state. Strong ones
    // spin the light links of the 7-link arm up until the motion is chaotic, and RK4's
    // truncation (and round-off, which differs from compiler to compiler) then dominates.
    const VectorXd u = randomVector(n, 1102, 0.2).cwiseProduct(M.diagonal().tail(n));
    for (int k = 0; k < 300; ++k) spatialRk4Step(fd, q, v, u, 1e-3);
    const SpatialMomentum h1 = momentum(sys, q, v);
    // Zero to round-off and truncation against the arm's share of it, which the
    // satellite's motion cancels.
    const double arm_share = (massMatrix(sys, q).topRightCorner(6, n) * v.tail(n)).norm();
    EXPECT_LT(h1.linear.norm() + h1.angular.norm(), 1e-10 * arm_share) << name;

    const VectorXd twist = dynamicJacobian(sys, q) * v.tail(n);
    // The end effector's velocity along the simulated motion, by central differences.
    const double dt = 1e-4;
    VectorXd qp = q, vp = v, qm = q, vm = v;
    spatialRk4Step(fd, qp, vp, u, dt);
    spatialRk4Step(fd, qm, vm, u, -dt);
    const SpatialKinematics kp = kinematics(sys, qp), km = kinematics(sys, qm);
    const Vector3d lin = (kp.ee - km.ee) / (2 * dt);
    const Eigen::AngleAxisd turn(Matrix3d(kp.ee_rotation * km.ee_rotation.transpose()));
    const Vector3d ang = turn.angle() * turn.axis() / (2 * dt);
    EXPECT_LT((twist.head<3>() - lin).norm(), 1e-6 * (1 + lin.norm())) << name;
    EXPECT_LT((twist.tail<3>() - ang).norm(), 1e-6 * (1 + ang.norm())) << name;
    // And the velocity recursion's twist.
    EXPECT_LT((twist - endEffectorVelocity(sys, q, v)).norm(), 1e-10 * (1 + twist.norm())) << name;
  }
}

TEST(SpatialAutomaticDifferentiation, ForwardDynamicsJacobianEqualsFiniteDifferences) {
  constexpr int kChunk = 8;
  using D = ad::Dual<kChunk>;
  using VecD = spatial_detail::Vec<D>;
  for (const auto& variant : spatialVariants()) {
    // Plain references, which lambdas capture (structured bindings they may not, in C++17).
    const std::string& name = variant.first;
    const SpatialSystem& sys = variant.second;
    const int nq = sys.configurations(), nv = sys.dofs(), n = sys.joints();
    const int nin = nq + nv + n + 6;  // q, v, u, force, torque
    VectorXd x(nin);
    x << randomConfiguration(sys, 1200), randomVector(nv, 1201), randomVector(n, 1202, 5.0),
        randomVector(6, 1203, 10.0);
    spatial_detail::Workspace<D> ws(sys);
    VecD z(nin), out(nv);
    VectorXd value(nv);
    MatrixXd J(nv, nin);
    for (int base = 0; base < nin; base += kChunk) {
      for (int i = 0; i < nin; ++i) {
        z[i] = D(x[i]);
        if (i >= base && i < base + kChunk) z[i].der[i - base] = 1.0;
      }
      const VecD q = z.head(nq), v = z.segment(nq, nv), u = z.segment(nq + nv, n);
      const spatial_detail::V3<D> f = z.segment<3>(nq + nv + n), t = z.tail<3>();
      spatial_detail::forwardDynamics(sys, ws, q, v, u, out, f, t);
      const int cols = std::min(kChunk, nin - base);
      for (int i = 0; i < nv; ++i) {
        value[i] = out[i].val;
        J.row(i).segment(base, cols) = out[i].der.head(cols).transpose();
      }
    }
    auto plain = [&](const VectorXd& y) {
      SpatialWrench w;
      w.force = y.segment<3>(nq + nv + n);
      w.torque = y.tail<3>();
      return vdotOf(sys, y.head(nq), y.segment(nq, nv), y.segment(nq + nv, n), w);
    };
    EXPECT_TRUE(value.isApprox(plain(x), 1e-13)) << name;
    const MatrixXd Jfd = numericJacobian(plain, x);
    EXPECT_LT((J - Jfd).norm(), 1e-6 * (1 + J.norm())) << name;
  }
}

TEST(SpatialIntegrator, QuaternionStaysUnitOverA100sRun) {
  const SpatialSystem sys = arm6();
  const MomentumDrift d = momentumDrift(sys, 1e-3, 100.0, 0.05);
  EXPECT_LT(d.quaternion_norm, 1e-12);
  EXPECT_GT(d.attitude_angle, 0.5);  // the satellite did turn
  EXPECT_LT(d.angular, 1e-8 * d.initial_angular);
  EXPECT_LT(d.linear, 1e-8 * d.initial_linear);
}

TEST(SpatialKinematics, ConfigurationRateAndPosesByHand) {
  const SpatialSystem sys = arm6();
  VectorXd q = VectorXd::Zero(sys.configurations());
  q[3] = 1;
  // All joints at zero: the offsets add up in the satellite frame.
  Vector3d ee = sys.ee;
  for (const auto& l : sys.links) ee += l.joint_origin;
  EXPECT_LT((kinematics(sys, q).ee - ee).norm(), 1e-15);
  // Joint 2 (about y) at +90° turns the rest of the arm's z offsets into +x.
  q[7 + 1] = M_PI / 2;
  Vector3d tail = sys.ee;
  for (int i = 2; i < sys.joints(); ++i) tail += sys.links[i].joint_origin;
  const Vector3d expected = sys.links[0].joint_origin + sys.links[1].joint_origin +
                            Vector3d(tail.z(), tail.y(), -tail.x());
  EXPECT_LT((kinematics(sys, q).ee - expected).norm(), 1e-14);
  // q̇ from v: the quaternion's rate turns the satellite at the body rate w.
  q = randomConfiguration(sys, 1300);
  const VectorXd v = randomVector(sys.dofs(), 1301);
  const VectorXd qdot = configurationRate(sys, q, v);
  EXPECT_LT((qdot.head<3>() - v.head<3>()).norm(), 1e-15);
  EXPECT_LT((qdot.tail(sys.joints()) - v.tail(sys.joints())).norm(), 1e-15);
  const double dt = 1e-6;
  VectorXd qp = q + dt * qdot, qm = q - dt * qdot;
  const Matrix3d R = kinematics(sys, q).base_rotation;
  const Matrix3d Rdot = (kinematics(sys, qp).base_rotation - kinematics(sys, qm).base_rotation) / (2 * dt);
  EXPECT_LT((R.transpose() * Rdot - hat(v.segment<3>(3))).norm(), 1e-8);
}

TEST(SpatialSystem, ValidateNamesTheUnphysicalParameter) {
  EXPECT_NO_THROW(arm6().validate());
  auto message = [](const SpatialSystem& s) {
    try {
      s.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  auto expectMessage = [&](const SpatialSystem& s, const std::string& part) {
    const std::string m = message(s);
    EXPECT_NE(m.find(part), std::string::npos) << "'" << m << "' lacks '" << part << "'";
  };
  SpatialSystem s = arm6();
  s.links[2].joint_axis = Vector3d(0, 1.01, 0);
  expectMessage(s, "links.2.joint_axis: expected a unit vector (|a| = 1 within 1e-9)");
  s = arm6();
  s.links[1].mass = 0;
  expectMessage(s, "links.1.mass: expected a positive finite number");
  s = arm6();
  s.satellite.mass = -3;
  expectMessage(s, "satellite.mass: expected a positive finite number");
  s = arm6();
  s.links[3].inertia = entries(1, 1, 1, 1.2, 0, 0);  // principal moments −0.2, 1, 2.2
  expectMessage(s, "links.3.inertia: expected a positive definite tensor");
  s = arm6();
  s.links[0].inertia = entries(1, 1, 2.5, 0, 0, 0);
  expectMessage(s, "links.0.inertia: principal moments (1, 1, 2.5) violate the triangle inequality");
  s = arm6();
  s.satellite.inertia = entries(10, 10, 10, 0, 0, 9.9);  // principal moments 0.1, 10, 19.9
  expectMessage(s, "satellite.inertia: principal moments");
  s = arm6();
  s.links[4].inertia = entries(1, 2, 3, 0, 0, 0);  // a flat plate: the limiting case
  EXPECT_NO_THROW(s.validate());
  s = arm6();
  s.torque_limit.resize(5);
  expectMessage(s, "torque_limit: expected 6 values");
}
