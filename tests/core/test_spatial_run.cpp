// Runs of spatial scenarios: the planar arm embedded in 3-D runs as the planar simulator
// runs it, a free-floating run keeps its momentum and unit quaternion, the references lie
// in their planes, and MSAC's Jacobians are what they say.
#include "test_support.hpp"

#include <spacearm/msac.hpp>
#include <spacearm/simulation.hpp>
#include <spacearm/spatial_nmpc.hpp>
#include <spacearm/spatial_simulation.hpp>
#include <spacearm/study.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <cmath>
#include <filesystem>
#include <fstream>

using namespace spacearm;
using namespace spacearm::test;

namespace {

/// The paper's scenario under a controller (MSAC with one of its Jacobians, or PD), and the
/// same as a spatial scenario: the arm embedded in the x-y plane, the square laid into that
/// plane with its first side along −x and its second along −y (the planar square's
/// heading 180°, counter-clockwise).
std::pair<Scenario, Scenario> planarAndSpatialSquare(const std::string& type, const std::string& jacobian) {
  Scenario planar = paperScenario();
  planar.controller.type = type;
  if (type == "msac") planar.controller.msac.jacobian = jacobian;
  planar.simulation.duration = 6.0;
  planar.simulation.control_period = 0.002;
  Scenario spatial = planar;
  spatial.system = SystemParams{};
  spatial.spatial = spatialFromPlanar(planar.system);
  spatial.initial.q = spatialConfiguration(planar.initial.q);
  spatial.initial.v = spatialVelocity(planar.initial.v);
  spatial.reference.first_axis = -Vector3d::UnitX();
  spatial.reference.second_axis = -Vector3d::UnitY();
  return {planar, parseScenario(scenarioToJson(spatial), "/tmp")};
}

Scenario sixDofScenario() { return loadScenario(sourcePath("resources/scenarios/spatial_square_msac.json")); }

}  // namespace

TEST(SpatialRun, ThePlanarArmInThePlaneRunsAsThePlanarSimulatorRunsIt) {
  for (const auto& [type, jacobian] : std::vector<std::pair<std::string, std::string>>{
           {"msac", "geometric_transpose"}, {"msac", "dynamic_transpose"}, {"pd", "J*ᵀ"}}) {
    const auto [planar_scenario, spatial_scenario] = planarAndSpatialSquare(type, jacobian);
    Simulation planar(planar_scenario);
    SpatialSimulation spatial(spatial_scenario);
    planar.run();
    spatial.run();
    ASSERT_EQ(planar.samples().size(), spatial.samples().size());
    double ee = 0, ref = 0, torque = 0, base = 0, attitude = 0;
    for (size_t k = 0; k < planar.samples().size(); ++k) {
      const Sample& p = planar.samples()[k];
      const SpatialSample& s = spatial.samples()[k];
      ee = std::max(ee, (s.ee - Vector3d(p.ee.x(), p.ee.y(), 0)).norm());
      ref = std::max(ref, (s.ee_ref - Vector3d(p.ee_ref.x(), p.ee_ref.y(), 0)).norm());
      torque = std::max(torque, (s.u - p.u).cwiseAbs().maxCoeff());
      base = std::max(base, (s.x.q.head<2>() - p.x.q.head<2>()).norm());
      // The yaw of a rotation about z: 2 atan2(qz, qw).
      attitude = std::max(attitude, std::abs(2 * std::atan2(s.x.q[6], s.x.q[3]) - p.x.q[2]));
    }
    EXPECT_LT(ref, 1e-12) << jacobian;
    EXPECT_LT(ee, 1e-9) << jacobian;
    EXPECT_LT(base, 1e-9) << jacobian;
    EXPECT_LT(attitude, 1e-9) << jacobian;
    EXPECT_LT(torque, 1e-6) << jacobian << " (torques of up to "
                            << planar.metrics().max_abs_torque_Nm.maxCoeff() << " N m)";
    const Metrics mp = planar.metrics(), ms = spatial.metrics();
    EXPECT_NEAR(ms.rms_error_m, mp.rms_error_m, 1e-10) << jacobian;
    EXPECT_NEAR(ms.corner_rms_error_m, mp.corner_rms_error_m, 1e-10) << jacobian;
    EXPECT_NEAR(ms.effort, mp.effort, 1e-6 * mp.effort) << jacobian;
    EXPECT_NEAR(ms.base_drift_attitude, std::abs(mp.base_drift_attitude), 1e-9) << jacobian;
    EXPECT_EQ(ms.corner_times_s, mp.corner_times_s);
  }
}

TEST(SpatialRun, AFreeFloatingRunKeepsItsMomentumCentreOfMassAndUnitQuaternion) {
  // The 6-DoF arm under MSAC: the torques are internal, so the momentum about the world
  // origin and the centre of mass stay; the quaternion stays on the unit sphere.
  Scenario s = sixDofScenario();
  s.initial.v.tail(6) << 0.05, -0.1, 0.08, 0.2, -0.15, 0.1;  // the arm moving, the base at rest
  s.initial.v.head(6) = VectorXd::Zero(6);
  s.simulation.duration = 5.0;
  SpatialSimulation sim(s);
  sim.run();
  ASSERT_TRUE(sim.fault().empty()) << sim.fault();
  const Metrics m = sim.metrics();
  const SpatialMomentum p0 = momentum(*s.spatial, s.initial.q, s.initial.v);
  EXPECT_GT(p0.angular.norm(), 1e-3);  // not trivially zero
  EXPECT_LT(m.linear_momentum_drift, 1e-9 * (1 + p0.linear.norm()));
  EXPECT_LT(m.angular_momentum_drift, 1e-9 * (1 + p0.angular.norm()));
  double worst_norm = 0;
  for (const SpatialSample& smp : sim.samples())
    worst_norm = std::max(worst_norm, std::abs(smp.x.q.segment<4>(3).norm() - 1));
  EXPECT_LT(worst_norm, 1e-12);
  // A system that starts with momentum drifts its centre of mass at p/m, no more.
  EXPECT_NEAR(m.com_drift_m, p0.linear.norm() / s.spatial->totalMass() * sim.time(), 1e-9);
}

TEST(SpatialRun, TheSixDofArmTracksItsSquareUnderMsacAndTheSamplesAgreeWithTheModel) {
  Scenario s = sixDofScenario();
  s.simulation.duration = 10.5;  // two sides and the second corner
  SpatialSimulation sim(s);
  sim.run();
  const Metrics m = sim.metrics();
  EXPECT_TRUE(m.completed);
  EXPECT_EQ(m.failures, 0);
  // The 0.2 m square within a few millimetres, with torques well inside their limits.
  EXPECT_LT(m.rms_error_m, 3e-3);
  EXPECT_LT(m.max_error_m, 10e-3);
  const VectorXd& limit = sim.scenario().spatial->torque_limit;
  EXPECT_TRUE((m.max_abs_torque_Nm.array() < 0.5 * limit.array()).all()) << m.max_abs_torque_Nm.transpose();
  // Each sample's end effector, velocity and momentum are the model's at its state.
  const SpatialSystem& sys = *sim.scenario().spatial;
  for (size_t k = 0; k < sim.samples().size(); k += 997) {
    const SpatialSample& s = sim.samples()[k];
    EXPECT_EQ(s.ee, kinematics(sys, s.x.q).ee);
    EXPECT_EQ(s.ee_vel, endEffectorVelocity(sys, s.x.q, s.x.v).head<3>());
    EXPECT_EQ(s.momentum.angular, momentum(sys, s.x.q, s.x.v).angular);
  }
  // The corners are the square's: at the initial end effector, then along +y, then +z.
  const Vector3d p0 = kinematics(sys, sim.scenario().initial.q).ee;
  const SpatialReference& r = sim.reference();
  EXPECT_LT((r.at(0).p - p0).norm(), 1e-12);
  EXPECT_LT((r.at(5).p - (p0 + Vector3d(0, 0.2, 0))).norm(), 1e-12);
  EXPECT_LT((r.at(10).p - (p0 + Vector3d(0, 0.2, 0.2))).norm(), 1e-12);
  EXPECT_LT((r.at(15).p - (p0 + Vector3d(0, 0, 0.2))).norm(), 1e-12);
  EXPECT_EQ(m.corner_times_s, (std::vector<double>{5, 10, 15, 20}));
  EXPECT_LT((r.at(20).p - p0).norm(), 1e-12);
}

TEST(SpatialReference, PathsLieInTheirPlaneAndTheAxesAreOrthonormalised) {
  Scenario s = sixDofScenario();
  s.reference.first_axis = Vector3d(2, 0, 0);       // scaled to unit length
  s.reference.second_axis = Vector3d(1, 1, 1);      // its part orthogonal to x: (0, 1, 1)/√2
  s.reference.centre = Vector3d(0.5, -0.3, 2.0);
  const Vector3d e1 = Vector3d::UnitX(), e2 = Vector3d(0, 1, 1).normalized(), normal = e1.cross(e2);
  for (const char* type : {"square", "circle"}) {
    s.reference.type = type;
    const auto r = makeSpatialReference(s);
    double off_plane = 0, off_side = 0, speed_error = 0;
    // From just after the start, where the reference is at rest.
    for (double t = 0.005; t <= r->duration(); t += 0.01) {
      const SpatialReferencePoint p = r->at(t);
      off_plane = std::max(off_plane, std::abs((p.p - *s.reference.centre).dot(normal)));
      off_plane = std::max(off_plane, std::abs(p.v.dot(normal)));
      const Vector3d d = p.p - *s.reference.centre;
      if (std::string(type) == "circle") {
        off_side = std::max(off_side, std::abs(d.norm() - s.reference.radius));
      } else {
        // On the square's outline: the larger in-plane coordinate is half the side.
        off_side = std::max(off_side, std::abs(std::max(std::abs(d.dot(e1)), std::abs(d.dot(e2))) - 0.1));
        if (t < 4 * s.reference.side_duration - 1e-9) speed_error = std::max(speed_error, std::abs(p.v.norm() - 0.2 / 5));
      }
    }
    EXPECT_LT(off_plane, 1e-12) << type;
    EXPECT_LT(off_side, 1e-12) << type;
    EXPECT_LT(speed_error, 1e-12) << type;
  }
  // The circle starts at centre + r e₁, heading along e₂.
  s.reference.type = "circle";
  const auto circle = makeSpatialReference(s);
  EXPECT_LT((circle->at(0).p - (*s.reference.centre + s.reference.radius * e1)).norm(), 1e-12);
  EXPECT_GT(circle->at(0.01).v.dot(e2), 0);
  // Without a centre the path starts at the initial end effector.
  s.reference.centre.reset();
  const Vector3d ee0 = kinematics(*s.spatial, s.initial.q).ee;
  for (const char* type : {"square", "circle"}) {
    s.reference.type = type;
    EXPECT_LT((makeSpatialReference(s)->at(0).p - ee0).norm(), 1e-12) << type;
  }
}

TEST(SpatialReference, PlaneCoordinatesInvertWorldPointsAndMeasureTheDistanceFromThePlane) {
  Scenario s = sixDofScenario();
  s.reference.first_axis = Vector3d(0, 3, 0);
  s.reference.second_axis = Vector3d(1, 1, 1);  // its part orthogonal to y: (1, 0, 1)/√2, so e₁ × e₂ = (1, 0, −1)/√2
  s.reference.centre = Vector3d(0.4, 0.1, 1.9);
  const auto r = makeSpatialReference(s);
  const Vector3d normal = r->axis(0).cross(r->axis(1));
  EXPECT_LT(std::abs(normal.norm() - 1), 1e-12);
  for (const Vector2d& in_plane : {Vector2d(0, 0), Vector2d(0.3, -0.2), Vector2d(-1.5, 2.5)})
    for (const double off : {0.0, 0.25, -0.7}) {
      const Vector3d world = r->worldPoint(in_plane) + off * normal;
      const Vector3d c = r->planeCoordinates(world);
      EXPECT_LT((c.head<2>() - in_plane).norm(), 1e-12) << in_plane.transpose() << " " << off;
      EXPECT_NEAR(c.z(), off, 1e-12);
      // The same distance as measured from the centre along the axes' own cross product.
      EXPECT_NEAR(c.z(), (world - *s.reference.centre).dot(Vector3d(1, 0, -1).normalized()), 1e-12);
    }
}

TEST(SpatialReference, TheOtherAdmissibleSquareVisitsTheSameCornersTheOtherWayRound) {
  Scenario s = sixDofScenario();
  s.reference.type = "square";
  for (const bool centred : {false, true}) {
    s.reference.first_axis = Vector3d(0, 2, 0);
    s.reference.second_axis = Vector3d(0.3, 0.4, 1);  // not orthogonal: its orthogonal part is the second side
    if (centred) s.reference.centre = Vector3d(0.2, 0.1, 2.6);
    const Scenario other = otherAdmissibleSquare(s);
    const std::vector<Vector3d> a = makeSpatialReference(s)->path(), b = makeSpatialReference(other)->path();
    ASSERT_EQ(a.size(), b.size());
    ASSERT_GE(a.size(), 5u);
    for (size_t i = 0; i < a.size(); ++i) EXPECT_LT((a[i] - b[a.size() - 1 - i]).norm(), 1e-12) << centred << " " << i;
    // It turns the other way: the first sides leave the start in different directions.
    EXPECT_LT(std::abs((a[1] - a[0]).dot(b[1] - b[0])), 1e-12);
    // Twice: the same square as the first.
    const std::vector<Vector3d> c = makeSpatialReference(otherAdmissibleSquare(other))->path();
    for (size_t i = 0; i < a.size(); ++i) EXPECT_LT((a[i] - c[i]).norm(), 1e-12) << centred << " " << i;
  }
}

TEST(SpatialReference, APolylineInSpaceReachesEachPointAtItsTimeAndMovesAlongItsSegments) {
  Scenario s = sixDofScenario();
  s.reference = ReferenceSpec{};
  s.reference.type = "polyline";
  const Vector3d ee0 = kinematics(*s.spatial, s.initial.q).ee;
  // A rectangle in a plane tilted about x by 30°, from the initial end effector.
  const Vector3d u(0.2, 0, 0), w = 0.1 * Vector3d(0, std::cos(0.5236), std::sin(0.5236));
  s.reference.spatial_waypoints = {ee0 + u, ee0 + u + w, ee0 + w, ee0};
  s.reference.segment_durations = {4, 2, 4, 2};
  s.reference.hold = 1;
  for (const TimeLaw law : {TimeLaw::Quintic, TimeLaw::Constant}) {
    s.reference.time_law = law;
    // Through the file and back.
    const Scenario read = parseScenario(scenarioToJson(s), "/tmp");
    ASSERT_EQ(read.reference.spatial_waypoints.size(), 4u);
    const auto r = makeSpatialReference(read);
    const std::vector<double> keys = r->keyTimes();
    ASSERT_EQ(keys.size(), 6u);  // the start, the four points, the end of the hold
    const std::vector<Vector3d> points{ee0, ee0 + u, ee0 + u + w, ee0 + w, ee0};
    for (int i = 0; i < 5; ++i) EXPECT_LT((r->at(keys[i]).p - points[i]).norm(), 1e-12) << i;
    EXPECT_NEAR(r->duration(), 13.0, 1e-12);
    double off_segment = 0, velocity = 0, acceleration = 0, off_plane = 0;
    const Vector3d normal = r->axis(0).cross(r->axis(1));
    for (double t = 0.013; t < 12; t += 0.05) {
      const SpatialReferencePoint p = r->at(t);
      const int k = static_cast<int>(std::upper_bound(keys.begin(), keys.end(), t) - keys.begin()) - 1;
      const Vector3d d = (points[k + 1] - points[k]).normalized();
      // On its segment, moving along it, the rates the derivatives of the position.
      off_segment = std::max(off_segment, ((p.p - points[k]) - (p.p - points[k]).dot(d) * d).norm());
      off_segment = std::max(off_segment, (p.v - p.v.dot(d) * d).norm());
      const double h = 1e-5;
      velocity = std::max(velocity, ((r->at(t + h).p - r->at(t - h).p) / (2 * h) - p.v).norm());
      if (law == TimeLaw::Quintic) acceleration = std::max(acceleration, ((r->at(t + h).v - r->at(t - h).v) / (2 * h) - p.a).norm());
      off_plane = std::max(off_plane, std::abs((p.p - r->origin()).dot(normal)));
    }
    EXPECT_LT(off_segment, 1e-12);
    EXPECT_LT(velocity, 1e-8);
    EXPECT_LT(acceleration, 1e-6);
    // The rectangle's plane is the points' best fit: every point of the path lies in it.
    EXPECT_LT(off_plane, 1e-12);
    EXPECT_LT(std::abs(std::abs(normal.dot(Vector3d(0, -std::sin(0.5236), std::cos(0.5236)))) - 1), 1e-9);
    const std::vector<Vector2d> flat = r->planePath();
    ASSERT_EQ(flat.size(), 5u);
    EXPECT_NEAR((flat[1] - flat[0]).norm(), 0.2, 1e-12);
    EXPECT_NEAR((flat[2] - flat[1]).norm(), 0.1, 1e-12);
  }
  // Rest-to-rest under the quintic law: at rest at every point.
  s.reference.time_law = TimeLaw::Quintic;
  const auto r = makeSpatialReference(s);
  for (double t : r->keyTimes()) EXPECT_LT(r->at(t).v.norm(), 1e-12) << t;
  // A waypoint of two coordinates is refused by name.
  nlohmann::json j = nlohmann::json::parse(scenarioToJson(s));
  j["reference"]["waypoints"][1] = {0.1, 0.2};
  try {
    parseScenario(j.dump(), "/tmp");
    ADD_FAILURE() << "a planar waypoint was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("reference.waypoints.1"), std::string::npos) << e.what();
  }
}

TEST(SpatialMsac, TheJacobiansAreTheEndEffectorsMotionAndTheInversesRightInverses) {
  const Scenario s = sixDofScenario();
  const SpatialSystem& sys = *s.spatial;
  VectorXd q = s.initial.q;
  q.tail(6) << 0.3, 0.7, -1.1, 0.4, 0.5, -0.2;
  q.segment<4>(3) = Eigen::Vector4d(0.9, 0.2, -0.1, 0.3).normalized();
  // J_M: central differences of the end effector in each joint with the satellite held.
  const MatrixXd Jm = manipulatorJacobian(sys, q);
  const double h = 1e-6;
  for (int i = 0; i < 6; ++i) {
    VectorXd qp = q, qm = q;
    qp[7 + i] += h;
    qm[7 + i] -= h;
    const Vector3d fd = (kinematics(sys, qp).ee - kinematics(sys, qm).ee) / (2 * h);
    EXPECT_LT((Jm.col(i).head<3>() - fd).norm(), 1e-8) << "joint " << i + 1;
  }
  // The inverse variants: J 𝒥 = 1 on the position task, away from a singularity.
  for (const auto& [variant, rows] : {std::pair{MsacJacobian::GeometricInverse, Jm},
                                      std::pair{MsacJacobian::DynamicInverse, dynamicJacobian(sys, q)}}) {
    const MatrixXd map = msacMapping(sys, q, variant, 0.05);
    ASSERT_EQ(map.rows(), 6);
    ASSERT_EQ(map.cols(), 3);
    EXPECT_LT((rows.topRows(3) * map - Eigen::Matrix3d::Identity()).norm(), 1e-9);
  }
  EXPECT_EQ(msacMapping(sys, q, MsacJacobian::GeometricTranspose, 0.05), Jm.topRows(3).transpose());
}

TEST(SpatialRun, BadRunsAreRefusedByName) {
  Scenario s = sixDofScenario();
  // A type registered with a planar form only.
  registerController({"planar_only_test", "Planar only", "a planar controller of the tests",
                      [](const Scenario&) -> std::unique_ptr<Controller> { return nullptr; }, {}});
  s.controller.type = "planar_only_test";
  try {
    SpatialSimulation sim(s);
    ADD_FAILURE() << "a planar-only type ran a spatial scenario";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.type: \"planar_only_test\" has no spatial form yet"),
              std::string::npos)
        << e.what();
  }
  s = sixDofScenario();
  s.reference.type = "joint";
  s.reference.target_joints = VectorXd::Zero(6);
  try {
    SpatialSimulation sim(s);
    ADD_FAILURE() << "MSAC ran a joint motion";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("reference.type \"joint\""), std::string::npos) << e.what();
  }
  // A joint motion runs open loop, or unactuated.
  s.controller.type = "none";
  s.simulation.duration = 1.0;
  SpatialSimulation unactuated(s);
  unactuated.run();
  EXPECT_EQ(unactuated.metrics().max_abs_torque_Nm.maxCoeff(), 0.0);
}


namespace {

/// The shooting model's step and output and their derivatives against the model's own
/// integrator and finite differences, for an arm `sys` at a random state. The step with
/// sensitivities takes its accelerations from M⁻¹ (composite-rigid-body M) and the plain
/// step from the articulated-body algorithm: the two agree to `step_tolerance`, relative.
void expectShootingDerivativesAreFiniteDifferences(const SpatialSystem& sys, unsigned seed, double step_tolerance) {
  SpatialShootingModel model(sys, 0.05, 2);
  const int nq = sys.configurations(), nx = model.nx(), nu = model.nu();
  VectorXd x = randomVector(nx, seed, 0.5), u = randomVector(nu, seed + 1, 2.0);
  x.segment<4>(3).normalize();
  VectorXd next, y;
  MatrixXd Fx, Fu, Jy;
  model.step(x, u, next, &Fx, &Fu);
  VectorXd plain;
  model.step(x, u, plain, nullptr, nullptr);
  EXPECT_LT((next - plain).norm(), step_tolerance * (1 + plain.norm()));
  // One interval is two RK4 steps of the model's own integrator.
  VectorXd q = x.head(nq), v = x.tail(nx - nq);
  SpatialForwardDynamics fd(sys);
  spatialRk4Step(fd, q, v, u, 0.025);
  spatialRk4Step(fd, q, v, u, 0.025);
  EXPECT_LT((plain.head(nq) - q).norm() + (plain.tail(nx - nq) - v).norm(), 1e-12);
  auto stepOf = [&](const VectorXd& xu) {
    VectorXd out;
    model.step(xu.head(nx), xu.tail(nu), out, nullptr, nullptr);
    return out;
  };
  VectorXd xu(nx + nu);
  xu << x, u;
  const MatrixXd J = numericJacobian(stepOf, xu);
  EXPECT_LT((Fx - J.leftCols(nx)).norm(), 1e-6 * (1 + Fx.norm()));
  EXPECT_LT((Fu - J.rightCols(nu)).norm(), 1e-6 * (1 + Fu.norm()));
  model.output(x, y, Jy);
  EXPECT_LT((y.head<3>() - kinematics(sys, x.head(nq)).ee).norm(), 1e-14);
  EXPECT_LT((y.segment<3>(3) - endEffectorVelocity(sys, x.head(nq), x.tail(nx - nq)).head<3>()).norm(), 1e-13);
  auto outputOf = [&](const VectorXd& xx) {
    VectorXd yy;
    MatrixXd unused;
    model.output(xx, yy, unused);
    return yy;
  };
  EXPECT_LT((Jy - numericJacobian(outputOf, x)).norm(), 1e-7 * (1 + Jy.norm()));
}

/// A chain of n links with axes turned off the coordinate axes (so every joint takes the
/// general-axis path), each link a rod of 0.3 m.
SpatialSystem skewedChain(int n) {
  SpatialSystem s;
  s.satellite.mass = 200;
  s.satellite.inertia << 30, 25, 20, 0.5, -0.3, 0.2;
  for (int i = 0; i < n; ++i) {
    SpatialLink l;
    l.joint_origin = i == 0 ? Vector3d(0.4, 0.1, 0.6) : Vector3d(0, 0.02, 0.3);
    l.joint_axis = Vector3d(0.3 * std::sin(i), 1.0, 0.4 * std::cos(i)).normalized();
    l.mass = 2.0 + 0.1 * i;
    l.com = Vector3d(0.01, 0, 0.15);
    l.inertia << 0.02, 0.021, 0.003, 0.0004, 0, 0.0001;
    s.links.push_back(l);
  }
  s.ee = Vector3d(0, 0, 0.1);
  s.torque_limit = VectorXd::Constant(n, 20);
  return s;
}

}  // namespace

TEST(SpatialNmpc, TheShootingModelsDerivativesAreItsFiniteDifferences) {
  // The 6-DoF arm (axes along the coordinate axes; the mass matrix's size, 12, among the
  // sizes the kernels are compiled for), an arm of general axes, and one of 13 joints,
  // whose size (19) they are not compiled for.
  expectShootingDerivativesAreFiniteDifferences(sixDofScenario().spatial.value(), 41, 1e-14);
  for (const auto& [joints, seed] : {std::pair{3, 43u}, std::pair{13, 45u}}) {
    SCOPED_TRACE(std::to_string(joints) + " joints");
    const SpatialSystem chain = skewedChain(joints);
    // The two accelerations differ by rounding amplified by M's condition number (1e4
    // and 1e5 for these light chains on a heavy satellite).
    VectorXd q = randomVector(chain.configurations(), seed, 0.5);
    q.segment<4>(3).normalize();
    const Eigen::SelfAdjointEigenSolver<MatrixXd> es(massMatrix(chain, q));
    const double condition = es.eigenvalues().maxCoeff() / es.eigenvalues().minCoeff();
    expectShootingDerivativesAreFiniteDifferences(chain, seed, 10 * 2.2e-16 * condition);
  }
}

TEST(SpatialNmpc, TheOrientationOutputsAreSinThetaTimesTheAxisAndTheirJacobiansTheirFiniteDifferences) {
  const SpatialSystem sys = sixDofScenario().spatial.value();
  SpatialShootingModel model(sys, 0.05, 1, true);
  const int nq = sys.configurations(), nx = model.nx(), n = sys.joints();
  ASSERT_EQ(model.ny(), 12 + 2 * n);
  VectorXd x = randomVector(nx, 43, 0.5);
  x.segment<4>(3).normalize();
  const SpatialKinematics k = kinematics(sys, x.head(nq));
  // Targets turned from the present orientations by known rotations (θ about an axis, in
  // the target's frame): the outputs are sin θ times that axis, reversed.
  const Vector3d ee_axis = Vector3d(1, -2, 0.5).normalized(), base_axis = Vector3d(0.3, 0.2, -1).normalized();
  const double ee_angle = 0.4, base_angle = 1.1;
  const Matrix3d ee_target = k.ee_rotation * Eigen::AngleAxisd(-ee_angle, ee_axis).toRotationMatrix();
  const Matrix3d base_target = k.base_rotation * Eigen::AngleAxisd(-base_angle, base_axis).toRotationMatrix();
  model.setOrientationTargets(ee_target, base_target);
  VectorXd y;
  MatrixXd Jy;
  model.output(x, y, Jy);
  // The joint rates and angles are states, ahead of the orientations.
  EXPECT_EQ(y.segment(6, n), x.segment(nq + 6, n));
  EXPECT_EQ(y.segment(6 + n, n), x.segment(7, n));
  EXPECT_LT((y.segment<3>(6 + 2 * n) - std::sin(ee_angle) * ee_axis).norm(), 1e-13);
  EXPECT_LT((y.segment<3>(9 + 2 * n) - std::sin(base_angle) * base_axis).norm(), 1e-13);
  // At their targets, zero.
  model.setOrientationTargets(k.ee_rotation, k.base_rotation);
  model.output(x, y, Jy);
  EXPECT_LT(y.tail<6>().norm(), 1e-14);
  model.setOrientationTargets(ee_target, base_target);
  model.output(x, y, Jy);
  auto outputOf = [&](const VectorXd& xx) {
    VectorXd yy;
    MatrixXd unused;
    model.output(xx, yy, unused);
    return yy;
  };
  const MatrixXd J = numericJacobian(outputOf, x);
  EXPECT_LT((Jy.bottomRows(6) - J.bottomRows(6)).norm(), 1e-7 * (1 + Jy.norm()));
  EXPECT_LT((Jy - J).norm(), 1e-7 * (1 + Jy.norm()));
  // The joints do not turn the satellite.
  EXPECT_LT(Jy.block(9 + 2 * n, 7, 3, n).norm(), 1e-14);
}

TEST(SpatialNmpc, TheOrientationWeightsHoldTheToolAndTheSatelliteAsTheyStarted) {
  // The 6-DoF square under RTI: the tool's largest turn from its start over the first side
  // and corner, and the satellite's attitude drift over the whole square, without and with
  // their weights.
  const Scenario s = loadScenario(sourcePath("resources/scenarios/spatial_square.json"));
  auto run = [](const Scenario& sc) {
    SpatialSimulation sim(sc);
    sim.run();
    const SpatialSystem& sys = *sc.spatial;
    const Matrix3d ee0 = kinematics(sys, sc.initial.q).ee_rotation;
    double tool = 0;
    for (const SpatialSample& smp : sim.samples())
      tool = std::max(tool, Eigen::AngleAxisd(ee0.transpose() * kinematics(sys, smp.x.q).ee_rotation).angle());
    const Metrics m = sim.metrics();
    EXPECT_EQ(m.failures, 0);
    EXPECT_LT(m.rms_error_m, 0.5e-3);  // still on the square
    return std::pair{tool, m.base_drift_attitude};
  };
  Scenario first_side = s;
  first_side.simulation.duration = 7.0;
  const double tool_free = run(first_side).first;
  first_side.controller.nmpc.weights.ee_orientation = 1.0;
  const double tool_held = run(first_side).first;
  // Nothing holds the last joint's turn about the tool's own axis but the weight.
  EXPECT_GT(tool_free, 1.0);
  EXPECT_LT(tool_held, 0.01);
  const double base_free = run(s).second;
  Scenario base_held = s;
  base_held.controller.nmpc.weights.base_attitude = 0.01;
  const double base_with = run(base_held).second;
  std::printf("tool turn %.4g -> %.4g rad, satellite drift %.4g -> %.4g rad\n", tool_free, tool_held, base_free, base_with);
  EXPECT_LT(base_with, 0.2 * base_free);
}

TEST(SpatialNmpc, TheToolTurnsToItsTargetOrientationAndHoldsIt) {
  // The first side and corner of the 6-DoF square with the tool's target 0.3 rad from its
  // start, about an axis off the tool's own: the tool turns to it and stays within 0.01 rad
  // while the end effector keeps to the square within its usual error at the corner
  // (0.65 mm at most over the whole square without a target).
  Scenario s = loadScenario(sourcePath("resources/scenarios/spatial_square.json"));
  s.simulation.duration = 7.0;
  s.controller.nmpc.weights.ee_orientation = 0.1;
  const SpatialSystem& sys = *s.spatial;
  const Matrix3d start = kinematics(sys, s.initial.q).ee_rotation;
  const Matrix3d target = start * Eigen::AngleAxisd(0.3, Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  const Eigen::Quaterniond quaternion(target);
  s.controller.nmpc.ee_orientation_target =
      Eigen::Vector4d(quaternion.w(), quaternion.x(), quaternion.y(), quaternion.z());
  s = parseScenario(scenarioToJson(s), "/tmp");  // as a file gives it
  SpatialSimulation sim(s);
  sim.run();
  double late = 0, late_position = 0, early_position = 0;
  for (const SpatialSample& smp : sim.samples()) {
    const double off = (smp.ee - smp.ee_ref).norm();
    if (smp.t < 3.0) {
      early_position = std::max(early_position, off);
      continue;
    }
    late = std::max(late, Eigen::AngleAxisd(target.transpose() * kinematics(sys, smp.x.q).ee_rotation).angle());
    late_position = std::max(late_position, off);
  }
  const Metrics m = sim.metrics();
  std::printf("after 3 s: %.3g rad off the target, %.3g mm off the square (%.3g mm before)\n", late,
              1e3 * late_position, 1e3 * early_position);
  EXPECT_LT(late, 0.01);
  EXPECT_EQ(m.failures, 0);
  EXPECT_LT(late_position, 1e-3);
}

TEST(SpatialNmpc, ATargetOrientationMustBeUnitAndWeighed) {
  Scenario s = loadScenario(sourcePath("resources/scenarios/spatial_square.json"));
  auto error = [&s](const std::vector<std::string>& overrides) {
    try {
      const Scenario bad = parseScenario(scenarioToJson(s), "/tmp", overrides);
      SpatialSimulation sim(bad);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error({"controller.ee_orientation_target=[1, 0, 0, 0]"})
                .find("controller.ee_orientation_target: holds the end effector only with "
                      "controller.weights.ee_orientation > 0"),
            std::string::npos);
  EXPECT_NE(error({"controller.weights.ee_orientation=1", "controller.ee_orientation_target=[1, 0.1, 0, 0]"})
                .find("controller.ee_orientation_target: expected a unit quaternion"),
            std::string::npos);
  EXPECT_EQ(error({"controller.weights.ee_orientation=1", "controller.ee_orientation_target=[0, 0.6, 0, 0.8]"}), "");
  EXPECT_NE(error({"controller.ee_orientation_target=[1, 0, 0]"}).find("controller.ee_orientation_target: expected an array of 4"),
            std::string::npos);
}

TEST(SpatialNmpc, ThePlanarArmInThePlanePlansAsThePlanarNmpcDoes) {
  // Converged SQP on both models, the full planar prediction: the same optimal control
  // problem, so the same torques at every instant to the solvers' tolerance (the two
  // integrators differ by RK4's error in the attitude's parametrisation only).
  auto [planar_scenario, spatial_scenario] = planarAndSpatialSquare("msac", "dynamic_inverse");
  for (Scenario* s : {&planar_scenario, &spatial_scenario}) {
    s->controller.type = "nmpc";
    s->controller.nmpc.solver.method = "sqp";
    s->controller.nmpc.solver.prediction = "full";
    s->controller.nmpc.solver.tolerance = 1e-10;
    s->simulation.control_period = 0.05;
    s->simulation.duration = 1.0;
  }
  // The same settings (the helper's round trip under MSAC kept the NMPC's defaults).
  spatial_scenario.controller.nmpc = planar_scenario.controller.nmpc;
  spatial_scenario = parseScenario(scenarioToJson(spatial_scenario), "/tmp");
  EXPECT_EQ(spatial_scenario.controller.nmpc.weights.ee_velocity, planar_scenario.controller.nmpc.weights.ee_velocity);
  Simulation planar(planar_scenario);
  SpatialSimulation spatial(spatial_scenario);
  planar.run();
  spatial.run();
  ASSERT_EQ(planar.samples().size(), spatial.samples().size());
  double torque = 0, ee = 0, peak = 0;
  for (size_t k = 0; k < planar.samples().size(); ++k) {
    const Sample& p = planar.samples()[k];
    const SpatialSample& s = spatial.samples()[k];
    EXPECT_EQ(s.status, ControlStatus::Ok) << s.message;
    torque = std::max(torque, (s.u - p.u).cwiseAbs().maxCoeff());
    peak = std::max(peak, p.u.cwiseAbs().maxCoeff());
    ee = std::max(ee, (s.ee.head<2>() - p.ee).norm());
  }
  EXPECT_GT(peak, 0.1);
  EXPECT_LT(torque, 1e-5 * peak);
  EXPECT_LT(ee, 1e-8);
}

TEST(SpatialNmpc, TheSixDofArmTracksItsSquareByRealTimeIterations) {
  Scenario s = loadScenario(sourcePath("resources/scenarios/spatial_square.json"));
  ASSERT_EQ(s.controller.nmpc.solver.method, "rti");
  s.simulation.duration = 1.5;  // the first side's first 1.5 s
  SpatialSimulation sim(s);
  sim.run();
  const Metrics m = sim.metrics();
  EXPECT_EQ(m.failures, 0);
  EXPECT_LT(m.rms_error_m, 0.5e-3);
  EXPECT_LT(m.max_error_m, 2e-3);
  EXPECT_GT(m.ctrl_prep_median_ms, 0.0);  // the real-time iteration's two phases
  EXPECT_GT(m.ctrl_feedback_median_ms, 0.0);
  // The planar-only settings are unknown keys here, and the spatial z weight unknown in a planar file.
  auto error = [](const std::string& text, const std::string& set) {
    try {
      parseScenario(text, "/tmp", {set});
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string spatial_text = scenarioToJson(s), planar_text = scenarioToJson(paperScenario());
  EXPECT_NE(error(spatial_text, "controller.solver.prediction=\"full\"").find("controller.solver.prediction: unknown key"),
            std::string::npos);
  EXPECT_NE(error(spatial_text, "controller.weights.base_rate=1").find("controller.weights.base_rate: unknown key"),
            std::string::npos);
  EXPECT_NE(error(planar_text, "controller.weights.ee_orientation=1").find("controller.weights.ee_orientation: unknown key"),
            std::string::npos);
  EXPECT_NE(error(planar_text, "controller.weights.ee_position=[10, 10, 10]").find("controller.weights.ee_position"),
            std::string::npos);
  // Six joints for three coordinates: a torque or joint-rate weight makes the torques unique,
  // which the run checks before it starts.
  Scenario unweighted = s;
  unweighted.controller.nmpc.weights.torques = 0;
  try {
    SpatialSimulation refused(unweighted);
    ADD_FAILURE() << "ran with torque directions unweighted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.weights: an arm of 6 joints tracking 3"), std::string::npos) << e.what();
  }
}

TEST(SpatialNmpc, TheIntervalsLinearisedOnMoreThreadsGiveTheSamePlanToTheBit) {
  // Each thread takes a contiguous run of intervals with its own copy of the model: the
  // torques, costs and states are those of one thread, exactly. Three threads split the
  // 20 intervals unevenly (6, 7, 7); the first call (SQP, to convergence) and the real-time
  // iterations after it both share the work, with the orientations held as every copy's.
  Scenario s = loadScenario(sourcePath("resources/scenarios/spatial_square.json"));
  s.simulation.duration = 0.5;
  s.controller.nmpc.weights.ee_orientation = 0.5;
  s.controller.nmpc.weights.base_attitude = 0.5;
  std::vector<std::vector<SpatialSample>> runs;
  for (const int threads : {1, 3}) {
    s.controller.nmpc.solver.threads = threads;
    SpatialSimulation sim(s);
    sim.run();
    runs.push_back(sim.samples());
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  ASSERT_GT(runs[0].size(), 5u);
  for (size_t i = 0; i < runs[0].size(); ++i) {
    EXPECT_EQ(runs[0][i].u, runs[1][i].u) << "sample " << i;
    EXPECT_EQ(runs[0][i].cost, runs[1][i].cost) << "sample " << i;
    EXPECT_EQ(runs[0][i].x.q, runs[1][i].x.q) << "sample " << i;
    EXPECT_EQ(runs[0][i].status, runs[1][i].status);
  }
  // Out of range, named.
  s.controller.nmpc.solver.threads = 17;
  try {
    SpatialSimulation refused(s);
    ADD_FAILURE() << "ran on 17 threads";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.solver.threads"), std::string::npos) << e.what();
  }
  // The planar NMPC's intervals are not shared: the key is not one of a planar scenario's.
  try {
    parseScenario(scenarioToJson(paperScenario()), "/tmp", {"controller.solver.threads=2"});
    ADD_FAILURE() << "a planar scenario took controller.solver.threads";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.solver.threads: unknown key"), std::string::npos) << e.what();
  }
}

TEST(SpatialNmpc, ThePredictedPathStartsAtTheToolAndItsNextPointIsWhereTheToolGoes) {
  // The plant is the model and nothing disturbs it, the shooting interval is the control
  // period: one interval ahead, the plan's end effector is where the simulated one gets to,
  // but for the NMPC's coarser integrator (RK4 in `substeps` steps against the plant's 1 ms).
  Scenario s = loadScenario(sourcePath("resources/scenarios/spatial_square.json"));
  s.simulation.duration = 1.0;
  ASSERT_EQ(s.controller.nmpc.horizon / s.controller.nmpc.intervals, s.simulation.control_period);
  SpatialSimulation sim(s);
  sim.run();
  const auto& samples = sim.samples();
  double largest_step = 0, largest_miss = 0;
  for (size_t i = 0; i + 1 < samples.size(); ++i) {
    const std::vector<Vector3d>& p = samples[i].predicted_ee;
    ASSERT_EQ(p.size(), size_t(s.controller.nmpc.intervals + 1)) << "sample " << i;
    EXPECT_LT((p[0] - samples[i].ee).norm(), 1e-9) << "sample " << i;
    largest_miss = std::max(largest_miss, (p[1] - samples[i + 1].ee).norm());
    largest_step = std::max(largest_step, (samples[i + 1].ee - samples[i].ee).norm());
  }
  EXPECT_LT(largest_miss, 1e-5 * largest_step) << largest_miss << " m off, steps up to " << largest_step << " m";
  // Seen in the reference's plane, as the studio's path plot draws it.
  const Sample v = planeView(samples[5], sim.reference());
  ASSERT_EQ(v.predicted_ee.size(), samples[5].predicted_ee.size());
  for (size_t k = 0; k < v.predicted_ee.size(); ++k)
    EXPECT_EQ(v.predicted_ee[k], sim.reference().planeCoordinates(samples[5].predicted_ee[k]).head<2>());
}

namespace {
/// Applies a fixed torque and keeps the states it was shown.
class RecordingController : public SpatialController {
 public:
  explicit RecordingController(VectorXd torque) : torque_(std::move(torque)) {}
  std::string name() const override { return "recording"; }
  ControlOutput compute(const SpatialControlInput& in) override {
    seen.push_back(*in.state);
    ControlOutput out;
    out.torque = torque_;
    return out;
  }
  std::vector<State> seen;

 private:
  VectorXd torque_;
};
}  // namespace

TEST(SpatialRun, MeasurementNoiseIsWhatTheControllerSeesAndTheActuatorsSlewAtTheirLimit) {
  Scenario s = sixDofScenario();
  s.simulation.duration = 4.0;
  s.simulation.control_period = 0.01;
  const int n = s.spatial->joints(), nv = s.spatial->dofs();
  VectorXd sigma(2 * nv);
  for (int i = 0; i < 2 * nv; ++i) sigma[i] = 1e-3 * (1 + i % 4);
  s.disturbances.measurement_noise_std = sigma;
  s.disturbances.torque_rate_limit = VectorXd::Constant(n, 5.0);
  s = parseScenario(scenarioToJson(s), "/tmp");  // the file's form reads back
  ASSERT_EQ(s.disturbances.measurement_noise_std, sigma);
  auto controller = std::make_unique<RecordingController>(VectorXd::Constant(n, 2.0));
  RecordingController& recorder = *controller;
  SpatialSimulation sim(s, std::move(controller));
  sim.run();
  ASSERT_EQ(recorder.seen.size(), sim.samples().size());
  // Per coordinate: the noise's mean near 0 and its spread near σ (400 draws: within 20 %).
  // The attitude's noise is the rotation from the true attitude to the seen one, in the
  // satellite frame; the seen quaternion is a unit one.
  const int count = static_cast<int>(recorder.seen.size());
  VectorXd sum = VectorXd::Zero(2 * nv), sum_sq = VectorXd::Zero(2 * nv);
  double worst_norm = 0;
  for (int k = 0; k < count; ++k) {
    const State& truth = sim.samples()[k].x;
    const State& seen = recorder.seen[k];
    VectorXd e(2 * nv);
    e.head<3>() = seen.q.head<3>() - truth.q.head<3>();
    const Eigen::Quaterniond qt(truth.q[3], truth.q[4], truth.q[5], truth.q[6]), qs(seen.q[3], seen.q[4], seen.q[5], seen.q[6]);
    const Eigen::AngleAxisd turn(qt.conjugate() * qs);
    e.segment<3>(3) = turn.angle() * turn.axis();
    e.segment(6, n) = seen.q.tail(n) - truth.q.tail(n);
    e.tail(nv) = seen.v - truth.v;
    sum += e;
    sum_sq += e.cwiseAbs2();
    worst_norm = std::max(worst_norm, std::abs(qs.norm() - 1));
  }
  for (int i = 0; i < 2 * nv; ++i) {
    const double mean = sum[i] / count, spread = std::sqrt(sum_sq[i] / count - mean * mean);
    EXPECT_LT(std::abs(mean), 4 * sigma[i] / std::sqrt(count)) << i;
    EXPECT_NEAR(spread, sigma[i], 0.2 * sigma[i]) << i;
  }
  EXPECT_LT(worst_norm, 1e-14);
  // From zero, the commanded 2 N m is reached at 5 N m/s, plant step by plant step: an
  // instant's first step acts with 5 N m/s · (t + 1 ms).
  for (int k = 0; k < 60; ++k)
    EXPECT_NEAR(sim.samples()[k].u[0], std::min(2.0, 5.0 * (0.01 * k + 0.001)), 1e-12) << k;
}

TEST(SpatialRun, AnImpulseChangesTheMomentaByItsForceAndTorqueTimesItsDuration) {
  // Between the plant steps that the impulse covers the momenta change by exactly what the
  // external wrench gives: ΔP = F Δt, and ΔL about the world origin = (τ + r_s × F) Δt with
  // r_s the satellite's centre of mass (the force acts through it). A pure torque leaves P
  // alone and changes L by τ Δt.
  Scenario s = sixDofScenario();
  s.controller.type = "none";
  s.simulation.duration = 0.3;
  s.simulation.control_period = 0.01;
  // Turned, so that a wrench taken in the satellite's frame instead of the world's shows.
  s.initial.q.segment<4>(3) = Eigen::Vector4d(0.9, 0.1, -0.3, 0.2).normalized();
  const Vector3d force(3.0, -2.0, 1.5), torque(0.4, 0.7, -0.9);
  Impulse push;
  push.t = 0.1;
  push.duration = 0.02;
  push.force = force;
  Impulse twist;
  twist.t = 0.2;
  twist.duration = 0.05;
  twist.torque = torque;
  s.disturbances.impulses = {push, twist};
  // Through the file: the spatial impulse's force and torque are 3-vectors.
  s = parseScenario(scenarioToJson(s), "/tmp");
  ASSERT_EQ(s.disturbances.impulses.size(), 2u);
  EXPECT_EQ(s.disturbances.impulses[1].torque, torque);
  SpatialSimulation sim(s);
  sim.run();
  const auto& smp = sim.samples();
  auto at = [&](double t) -> const SpatialSample& { return smp.at(static_cast<size_t>(std::lround(t / 0.01))); };
  const SpatialMomentum before_push = at(0.1).momentum, after_push = at(0.12).momentum;
  EXPECT_LT((after_push.linear - before_push.linear - force * 0.02).norm(), 1e-9);
  // The satellite barely moves in 20 ms: r_s × F at its start, to the drift's order.
  const Vector3d r_s = at(0.1).x.q.head<3>();
  EXPECT_LT((after_push.angular - before_push.angular - r_s.cross(force) * 0.02).norm(), 1e-5);
  const SpatialMomentum before_twist = at(0.2).momentum, after_twist = at(0.25).momentum;
  EXPECT_LT((after_twist.linear - before_twist.linear).norm(), 1e-9);
  EXPECT_LT((after_twist.angular - before_twist.angular - torque * 0.05).norm(), 1e-9);
  // Outside the impulses nothing acts: the momenta hold.
  EXPECT_LT((at(0.1).momentum.linear - smp.front().momentum.linear).norm(), 1e-9);
  EXPECT_LT((smp.back().momentum.angular - after_twist.angular).norm(), 1e-9);
}

TEST(SpatialRun, APlanarSizedImpulseOrNoiseIsRefusedByName) {
  const std::string file = scenarioToJson(sixDofScenario());
  auto errorOf = [&](const std::string& key, const std::string& value) {
    nlohmann::json j = nlohmann::json::parse(file);
    j["disturbances"][key] = nlohmann::json::parse(value);
    try {
      parseScenario(j.dump(), "/tmp");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const std::string impulses = errorOf("impulses", R"([{"t": 1, "force": [1, 0], "torque": [0, 0, 0]}])");
  EXPECT_NE(impulses.find("disturbances.impulses.0.force: expected 3 numbers"), std::string::npos) << impulses;
  const std::string torque = errorOf("impulses", R"([{"t": 1, "force": [1, 0, 0], "torque": 0}])");
  EXPECT_NE(torque.find("disturbances.impulses.0.torque"), std::string::npos) << torque;
  const std::string planar_size = errorOf("measurement_noise_std", "[0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]");
  EXPECT_NE(planar_size.find("disturbances.measurement_noise_std"), std::string::npos) << planar_size;
  EXPECT_NE(planar_size.find("24"), std::string::npos) << planar_size;
}

TEST(SpatialRun, ThePlantIsWhatMovesAndTheModelWhatTheControllerKnows) {
  // A heavier wrist and a longer tool on the plant. Under a controller that ignores its
  // model the run is the run of the plant's values as the model; NMPC plans on the model.
  Scenario mismatched = sixDofScenario();
  mismatched.simulation.duration = 1.0;
  SpatialSystem plant = *mismatched.spatial;
  plant.links[5].mass *= 1.5;
  plant.links[4].com.z() += 0.02;
  plant.ee.z() += 0.03;
  mismatched.spatial_plant = plant;
  mismatched = parseScenario(scenarioToJson(mismatched), "/tmp");  // the file's form reads back
  ASSERT_TRUE(mismatched.spatial_plant.has_value());
  EXPECT_EQ(mismatched.spatial_plant->links[5].mass, plant.links[5].mass);
  EXPECT_EQ(mismatched.spatial_plant->ee, plant.ee);
  Scenario as_model = mismatched;
  as_model.spatial = plant;
  as_model.spatial_plant.reset();
  const VectorXd torque = (VectorXd(6) << 0.5, -0.4, 0.3, 0.1, -0.1, 0.05).finished();
  SpatialSimulation a(mismatched, std::make_unique<RecordingController>(torque));
  SpatialSimulation b(as_model, std::make_unique<RecordingController>(torque));
  a.run();
  b.run();
  ASSERT_EQ(a.samples().size(), b.samples().size());
  for (size_t k = 0; k < a.samples().size(); ++k) {
    EXPECT_EQ(a.samples()[k].x.q, b.samples()[k].x.q) << k;
    EXPECT_EQ(a.samples()[k].ee, b.samples()[k].ee) << k;
  }
  EXPECT_EQ(a.metrics().angular_momentum_drift, b.metrics().angular_momentum_drift);
  // The model's NMPC sees the mismatch as a tracking error it did not plan for.
  Scenario nmpc = sixDofScenario();
  nmpc.controller.type = "nmpc";
  nmpc.controller.nmpc.weights.torques = 1e-6;
  nmpc.controller.nmpc.solver.method = "rti";
  nmpc.simulation.control_period = 0.05;
  nmpc.simulation.duration = 1.0;
  Scenario nmpc_mismatched = nmpc;
  nmpc_mismatched.spatial_plant = plant;
  SpatialSimulation exact(nmpc), off(nmpc_mismatched);
  exact.run();
  off.run();
  EXPECT_GT(off.metrics().rms_error_m, 10 * exact.metrics().rms_error_m)
      << off.metrics().rms_error_m << " vs " << exact.metrics().rms_error_m;
}

TEST(SpatialRun, AnNmpcSwitchedToOnTheRedundantArmGetsTheRedundancyWeight) {
  // The MSAC file has no NMPC weights: switched to NMPC (a comparison's lane), its six
  // joints for three coordinates get the light torque weight, and it runs.
  const Scenario msac = sixDofScenario();
  const Scenario nmpc = withController(msac, parseControllerList("nmpc").front());
  EXPECT_EQ(nmpc.controller.nmpc.weights.torques, kRedundancyTorqueWeight);
  Scenario shorter = nmpc;
  shorter.simulation.duration = 0.2;
  shorter.controller.nmpc.solver.method = "rti";
  shorter.simulation.control_period = 0.05;
  SpatialSimulation sim(shorter);
  sim.run();
  EXPECT_TRUE(sim.metrics().completed);
  // Weights of its own are kept, and the paper's two-joint arm is not redundant.
  Scenario weighted = msac;
  weighted.controller.nmpc.weights.joint_rates = 0.1;
  EXPECT_EQ(withController(weighted, parseControllerList("nmpc").front()).controller.nmpc.weights.torques, 0.0);
  Scenario paper = paperScenario();
  paper.controller.type = "msac";
  EXPECT_EQ(withController(paper, parseControllerList("nmpc").front()).controller.nmpc.weights.torques, 0.0);
}
