// Spatial scenario files: resources/scenarios/spatial_arm.json against the same system
// built in code, the writer against the reader, every class of bad input named by its key,
// the planar and spatial keys kept apart, and runs refused.
#include "test_support.hpp"

#include <spacearm/controller.hpp>
#include <spacearm/parameters.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/simulation.hpp>
#include <spacearm/spatial.hpp>
#include <spacearm/spatial_simulation.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

using namespace spacearm;
using namespace spacearm::test;

namespace {

Vector6d entries(double xx, double yy, double zz, double xy = 0, double xz = 0, double yz = 0) {
  return (Vector6d() << xx, yy, zz, xy, xz, yz).finished();
}

SpatialLink link(Vector3d origin, Vector3d axis, double mass, Vector3d com, Vector6d inertia) {
  SpatialLink l;
  l.joint_origin = origin;
  l.joint_axis = axis;
  l.mass = mass;
  l.com = com;
  l.inertia = inertia;
  return l;
}

/// The system spatial_arm.json describes, written out here from its values.
SpatialSystem spatialArm() {
  SpatialSystem s;
  s.satellite.mass = 400.0;
  s.satellite.inertia = entries(113.3, 113.3, 96.0);
  const Vector3d z = Vector3d::UnitZ(), y = Vector3d::UnitY();
  s.links = {link({0, 0, 0.7}, z, 4.0, {0, 0, 0.1}, entries(0.01693, 0.01693, 0.0072)),
             link({0, 0, 0.2}, y, 8.0, {0, 0, 0.45}, entries(0.545, 0.545, 0.01)),
             link({0, 0, 0.9}, y, 6.0, {0, 0, 0.4}, entries(0.323, 0.323, 0.006075)),
             link({0, 0, 0.8}, z, 2.0, {0, 0, 0.05}, entries(0.002467, 0.002467, 0.0016)),
             link({0, 0, 0.1}, y, 1.5, {0, 0, 0.05}, entries(0.00185, 0.00185, 0.0012)),
             link({0, 0, 0.1}, z, 1.5, {0, 0, 0.06}, entries(0.003, 0.003, 0.0015))};
  s.ee = Vector3d(0, 0, 0.15);
  s.torque_limit = (VectorXd(6) << 50, 50, 30, 10, 10, 5).finished();
  return s;
}

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

const std::string& armText() {
  static const std::string text = slurp(sourcePath("resources/scenarios/spatial_arm.json"));
  return text;
}

std::string errorOf(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    parseScenario(text, "/tmp", sets);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void expectSameSystem(const SpatialSystem& a, const SpatialSystem& b) {
  EXPECT_EQ(a.satellite.mass, b.satellite.mass);
  EXPECT_EQ(a.satellite.inertia, b.satellite.inertia);
  ASSERT_EQ(a.joints(), b.joints());
  for (int i = 0; i < a.joints(); ++i) {
    const SpatialLink &l = a.links[i], &m = b.links[i];
    EXPECT_EQ(l.joint_origin, m.joint_origin) << "link " << i;
    EXPECT_EQ(l.joint_axis, m.joint_axis) << "link " << i;
    EXPECT_EQ(l.mass, m.mass) << "link " << i;
    EXPECT_EQ(l.com, m.com) << "link " << i;
    EXPECT_EQ(l.inertia, m.inertia) << "link " << i;
  }
  EXPECT_EQ(a.ee, b.ee);
  EXPECT_EQ(a.torque_limit, b.torque_limit);
}

}  // namespace

TEST(SpatialScenario, TheArmFileReadsAsTheSystemBuiltInCode) {
  const Scenario s = parseScenario(armText(), "/tmp");
  ASSERT_TRUE(s.spatial.has_value());
  expectSameSystem(*s.spatial, spatialArm());
  EXPECT_EQ(s.name, "spatial_arm");
  EXPECT_EQ(s.system.joints(), 0);  // no planar model
  const VectorXd q = (VectorXd(13) << 0, 0, 0, 1, 0, 0, 0, 0, 0.6, -1.2, 0, 0.6, 0).finished();
  EXPECT_EQ(s.initial.q, q);
  EXPECT_EQ(s.initial.v, VectorXd::Zero(12));
  // Stretched out (all joints at 0) the arm stands along the satellite's z axis: its tool
  // point is the sum of the joint origins and ee, about 2 m beyond the shoulder (joint 2).
  VectorXd stretched = VectorXd::Zero(13);
  stretched[3] = 1.0;
  const SpatialKinematics k = kinematics(*s.spatial, stretched);
  EXPECT_NEAR(k.ee.z(), 0.7 + 0.2 + 0.9 + 0.8 + 0.1 + 0.1 + 0.15, 1e-12);
  EXPECT_NEAR((k.ee - k.joints[1]).norm(), 2.05, 1e-12);
}

TEST(SpatialScenario, WritingAndReadingBackGivesTheSameValues) {
  // Values that no decimal rounding of the writer would keep: a skewed axis and attitude.
  Scenario s;
  s.name = "round_trip";
  SpatialSystem sys = spatialArm();
  sys.satellite.inertia = entries(113.3 / 3, 40.1, 60.0 / 1.1, 1.0 / 3, -0.7, 0.2);
  sys.links[2].joint_axis = Vector3d(1, 2, 3).normalized();
  sys.links[4].joint_origin = Vector3d(0.1 / 3, -0.02, 0.1);
  sys.links[1].com = Vector3d(0.01, 1.0 / 7, 0.45);
  sys.links[3].inertia = entries(0.0025, 0.0024, 0.0016, 1e-4 / 3, -2e-5, 3e-5);
  sys.ee = Vector3d(0.02, -1.0 / 3, 0.15);
  sys.torque_limit[2] = 100.0 / 3;
  s.spatial = sys;
  s.initial.q = VectorXd::Zero(13);
  s.initial.q.head<3>() = Vector3d(0.1, -1.0 / 3, 2.0);
  s.initial.q.segment<4>(3) = Eigen::Vector4d(0.9, 0.1, -0.3, 0.2).normalized();
  s.initial.q.tail<6>() << 0.1, 0.2 / 3, -0.3, 0.4, -0.5, 0.6;
  s.initial.v = (VectorXd(12) << 0.01, -0.02, 0.03, 0.004 / 3, -0.005, 0.006, 0.1, -0.2, 0.3, -0.4, 0.5, -0.6).finished();

  const std::string text = scenarioToJson(s);
  const Scenario r = parseScenario(text, "/tmp");
  ASSERT_TRUE(r.spatial.has_value());
  expectSameSystem(*r.spatial, sys);
  EXPECT_EQ(r.initial.q, s.initial.q);
  EXPECT_EQ(r.initial.v, s.initial.v);
  EXPECT_EQ(r.name, "round_trip");
  EXPECT_EQ(scenarioToJson(r), text);  // and the text is a fixed point
  // The file holds the spatial keys only.
  EXPECT_NE(text.find("\"spatial\""), std::string::npos);
  for (const char* planar : {"\"mount\"", "\"length\"", "\"heading_deg\"", "\"direction\"", "\"obstacles\"",
                             "\"allow_unreachable\"", "\"prediction\"", "\"torque_rate\""})
    EXPECT_EQ(text.find(planar), std::string::npos) << planar;
  // A run's sections, the path's plane with them; the centre only when given.
  for (const char* run : {"\"controller\"", "\"reference\"", "\"simulation\"", "\"first_axis\"", "\"base\"",
                          "\"base_velocity\""})
    EXPECT_NE(text.find(run), std::string::npos) << run;
  EXPECT_EQ(text.find("\"centre\""), std::string::npos);
  Scenario centred = s;
  centred.reference.centre = Vector3d(0.5, -0.25, 1.5);
  centred.reference.first_axis = Vector3d(2, 0, 0);
  const Scenario back = parseScenario(scenarioToJson(centred), "/tmp");
  ASSERT_TRUE(back.reference.centre.has_value());
  EXPECT_EQ(*back.reference.centre, *centred.reference.centre);
  EXPECT_EQ(back.reference.first_axis, Vector3d(2, 0, 0));

  // The shipped file reads back as it was read.
  const Scenario arm = parseScenario(armText(), "/tmp");
  const Scenario again = parseScenario(scenarioToJson(arm), "/tmp");
  expectSameSystem(*again.spatial, *arm.spatial);
  EXPECT_EQ(again.initial.q, arm.initial.q);
  EXPECT_EQ(again.initial.v, arm.initial.v);
}

TEST(SpatialScenario, TheDeclaredParametersAreTheSpatialOnes) {
  const Scenario s = parseScenario(armText(), "/tmp");
  std::set<std::string> keys;
  for (const Parameter& p : parametersOf(s)) keys.insert(p.key);
  for (const char* k : {"system.satellite.mass", "system.satellite.inertia.5", "system.links.5.joint_axis.2",
                        "system.links.0.inertia.3", "system.links.3.com.1", "system.links.2.mass", "system.ee.2",
                        "system.torque_limit.5", "initial_state.attitude.3", "initial_state.base_rate.2",
                        "initial_state.joints.5", "initial_state.joint_velocity.0", "initial_state.base.0",
                        "initial_state.base_velocity.2", "controller.type", "simulation.step", "reference.type",
                        "reference.side", "reference.first_axis.0", "reference.second_axis.1", "controller.horizon",
                        "controller.weights.ee_position.z", "controller.weights.ee_orientation",
                        "controller.weights.base_attitude"})
    EXPECT_TRUE(keys.count(k)) << k;
  for (const char* k : {"system.satellite.inertia", "system.satellite.mount.x", "system.links.0.length", "system.links.0.com",
                        "reference.heading_deg", "reference.direction",
                        "simulation.allow_unreachable", "controller.solver.prediction", "controller.weights.base_rate"})
    EXPECT_FALSE(keys.count(k)) << k;
  // The base's third entry is the satellite's z, not the planar attitude Θ_s.
  EXPECT_EQ(findParameter(s, "initial_state.base.2")->unit, "m");
  EXPECT_EQ(findParameter(s, "initial_state.base_velocity.2")->unit, "m/s");
  // Entry 3's component of a link vector is that link's.
  const std::optional<Parameter> axis = findParameter(s, "system.links.3.joint_axis.2");
  ASSERT_TRUE(axis.has_value());
  EXPECT_EQ(axis->get(s), 1.0);
  EXPECT_EQ(findParameter(s, "system.links.2.joint_axis.2")->get(s), 0.0);
  EXPECT_EQ(findParameter(s, "system.links.2.joint_origin.2")->get(s), 0.9);
}

TEST(SpatialScenario, EveryBadInputClassNamesTheKey) {
  const std::pair<std::string, std::string> cases[] = {
      // unknown keys
      {"system.links.0.colour=1", "system.links.0.colour: unknown key"},
      {"system.satelite={}", "system.satelite: unknown key"},
      // wrong types and sizes
      {"system.links.1.mass=\"heavy\"", "system.links.1.mass: expected a number"},
      {"system.links.0.joint_axis=1", "system.links.0.joint_axis: expected an array of 3 numbers"},
      {"system.satellite.inertia=[100, 100, 90]", "system.satellite.inertia: expected an array of 6 numbers"},
      {"system.links.2.com=[0, 0, \"x\"]", "system.links.2.com.2: expected a number"},
      {"system.ee=[0, 0, 1e999]", "system.ee: expected a finite number"},
      {"initial_state.joints=[0, 0]", "initial_state.joints: expected 6 numbers, got 2"},
      {"system.torque_limit=[50, 50]", "system.torque_limit: expected 6 numbers"},
      {"system.links=[]", "system.links: expected a non-empty array"},
      // missing values
      {"system.links.4={\"mass\": 1}", "system.links.4.joint_origin: missing (expected an array of 3 numbers)"},
      {"system.satellite={\"inertia\": [100, 100, 90, 0, 0, 0]}", "system.satellite.mass: missing"},
      // non-unit axis and attitude
      {"system.links.2.joint_axis=[0, 1.000001, 0]", "system.links.2.joint_axis: expected a unit vector"},
      {"system.links.2.joint_axis=[0, 0, 0]", "system.links.2.joint_axis: expected a unit vector"},
      {"initial_state.attitude=[1, 0.01, 0, 0]", "initial_state.attitude: expected a unit quaternion"},
      // non-positive masses and limits
      {"system.links.3.mass=0", "system.links.3.mass: expected a positive number"},
      {"system.satellite.mass=-400", "system.satellite.mass: expected a positive number"},
      {"system.torque_limit=[50, 50, 30, 10, 10, 0]", "system.torque_limit.5: expected a positive number"},
      // inertias that no body has
      {"system.links.1.inertia=[0.545, 0, 0.01, 0, 0, 0]", "system.links.1.inertia.1: expected a positive number"},
      {"system.links.1.inertia=[0.5, 0.5, 0.01, 0.6, 0, 0]", "system.links.1.inertia: expected a positive definite tensor"},
      {"system.links.0.inertia=[0.01, 0.01, 0.03, 0, 0, 0]", "system.links.0.inertia: principal moments"},
      {"system.satellite.inertia=[10, 10, 30, 0, 0, 0]", "system.satellite.inertia: principal moments"},
      // what a spatial run does not have yet
      {"controller={\"type\": \"nmpc\", \"solver\": {\"prediction\": \"full\"}}", "controller.solver.prediction: unknown key"},
      {"controller={\"type\": \"nmpc\", \"solver\": {\"prediction\": \"full\"}}", "controller.solver.prediction: unknown key"},
      {"plant={\"dimension\": \"planar\"}", "plant.dimension: expected \"spatial\", as the system's"},
      {"plant={\"links\": [{\"mass\": 4}]}", "plant.links: expected 6 links (as in system), got 1"},
      {"plant={\"urdf\": \"arm.urdf\"}", "plant.urdf: a plant is the model's values"},
      {"plant={\"satellite\": {\"inertia\": [10, 10, 30, 0, 0, 0]}}", "plant.satellite.inertia: principal moments"},
      {"plant={\"links\": [{}, {\"joint_axis\": [0, 2, 0]}, {}, {}, {}, {}]}", "plant.links.1.joint_axis"},
      {"uncertainty={\"runs\": 2}", "uncertainty.parameters: expected at least one uncertain parameter"},
      {"disturbances.torque_noise_std=[1, 1]", "disturbances.torque_noise_std: expected 6 numbers, got 2"},
      {"reference={\"type\": \"planned\"}", "reference.planner: missing (expected the planner's settings)"},
      {"reference={\"type\": \"planned\", \"planner\": {\"target\": {\"ee\": [1, 2]}}}", "reference.planner.target.ee"},
      {"reference={\"type\": \"planned\", \"planner\": {\"target\": {\"ee\": [1, 2, 3]}, \"obstacles\": [{\"center\": [1, 2], \"radius\": 0.1}]}}",
       "reference.planner.obstacles.0.center: expected 3 numbers, got 2"},
      {"reference={\"type\": \"planned\", \"feedforward\": true, \"planner\": {\"target\": {\"ee\": [1, 2, 3]}}}", "reference.feedforward: unknown key"},
      {"reference={\"type\": \"polyline\"}", "reference.waypoints: missing (expected an array of [x, y, z])"},
      // the plane of a square or circle
      {"reference.first_axis=[0, 0, 0]", "reference.first_axis: expected a non-zero vector"},
      {"reference.second_axis=[-2, 0, 0]", "reference.second_axis: expected a vector not parallel to reference.first_axis"},
      {"reference.centre=[0, 0]", "reference.centre: expected an array of 3 numbers"},
  };
  for (const auto& [set, named] : cases) {
    const std::string e = errorOf(armText(), {set});
    EXPECT_NE(e.find(named), std::string::npos) << set << " gave: \"" << e << "\"";
  }
  // Within the tolerance an axis is unit.
  EXPECT_EQ(errorOf(armText(), {"system.links.2.joint_axis=[0, 1.0000000005, 0]"}), "");
  EXPECT_EQ(errorOf(armText(), {"initial_state.attitude=[1.0000000005, 0, 0, 0]"}), "");
  // A planar model with a spatial plant.
  const std::string planar = scenarioToJson(paperScenario());
  EXPECT_NE(errorOf(planar, {"plant={\"dimension\": \"spatial\"}"}).find("plant.dimension: expected \"planar\", as the system's"),
            std::string::npos);
}

TEST(SpatialScenario, PlanarKeysAreUnknownInASpatialFileAndViceVersa) {
  const std::pair<std::string, std::string> spatial_file[] = {
      {"system.satellite.mount=[0.3, 0]", "system.satellite.mount: unknown key"},
      {"system.links.0.length=0.5", "system.links.0.length: unknown key"},
      {"initial_state.position=[0, 0, 0]", "initial_state.position: unknown key"},
  };
  for (const auto& [set, named] : spatial_file) {
    const std::string e = errorOf(armText(), {set});
    EXPECT_NE(e.find(named), std::string::npos) << set << " gave: \"" << e << "\"";
    EXPECT_NE(e.find("system.dimension is \"spatial\""), std::string::npos) << e;
  }
  // The base is the satellite's centre of mass [x, y, z], not the planar [x, y, Θ].
  EXPECT_NE(errorOf(armText(), {"initial_state.base=[0, 0]"}).find("initial_state.base: expected an array of 3"),
            std::string::npos);
  // The planar scalar inertia is the spatial key's wrong type.
  EXPECT_NE(errorOf(armText(), {"system.satellite.inertia=10"}).find("system.satellite.inertia: expected an array of 6"),
            std::string::npos);
  const std::string planar = scenarioToJson(paperScenario());
  const std::pair<std::string, std::string> planar_file[] = {
      {"system.links.0.joint_axis=[0, 0, 1]", "system.links.0.joint_axis: unknown key"},
      {"system.links.1.joint_origin=[0, 0, 0]", "system.links.1.joint_origin: unknown key"},
      {"system.ee=[0, 0, 0.1]", "system.ee: unknown key"},
      {"initial_state.attitude=[1, 0, 0, 0]", "initial_state.attitude: unknown key"},
      {"initial_state.base_rate=[0, 0, 0]", "initial_state.base_rate: unknown key"},
  };
  for (const auto& [set, named] : planar_file) {
    const std::string e = errorOf(planar, {set});
    EXPECT_NE(e.find(named), std::string::npos) << set << " gave: \"" << e << "\"";
  }
  // Switching a planar file to spatial meets its planar values, and says why.
  const std::string switched = errorOf(planar, {"system.dimension=\"spatial\""});
  EXPECT_NE(switched.find("system.satellite.inertia: expected an array of 6 numbers"), std::string::npos) << switched;
  EXPECT_NE(switched.find("system.dimension is \"spatial\""), std::string::npos) << switched;
}

TEST(SpatialScenario, RunningASpatialScenarioIsRefusedByName) {
  const Scenario s = parseScenario(armText(), "/tmp");
  const std::string expected = "this needs a planar scenario; spatial ones work with `spacearm-cli run`";
  auto refused = [&](const std::function<void()>& f, const char* what) {
    try {
      f();
      ADD_FAILURE() << what << " accepted a spatial scenario";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << what << ": " << e.what();
    }
  };
  refused([&] { Simulation sim(s); }, "Simulation");
  refused([&] { makeReference(s); }, "makeReference");
  refused([&] { makeController(s); }, "makeController");
  refused([&] { requirePlanar(s); }, "requirePlanar");
  const Scenario planar = paperScenario();
  EXPECT_EQ(&requirePlanar(planar), &planar);
}

TEST(SpatialScenario, ALinkAddedReachesOnFromTheToolPointAndRemovingItGivesTheArmBack) {
  Scenario s = loadScenario(
      sourcePath("resources/scenarios/spatial_square.json"),
      {"plant={\"satellite\": {\"mass\": 420}}",
       "disturbances.measurement_noise_std=" + std::string("[0,0,0,0,0,0,1,2,3,4,5,6,0,0,0,0,0,0,7,8,9,10,11,12]")});
  ASSERT_TRUE(s.spatial_plant);
  const Scenario seven = withLinkAdded(s);
  ASSERT_EQ(seven.joints(), 7);
  EXPECT_EQ(seven.spatial_plant->joints(), 7);
  const SpatialLink& added = seven.spatial->links[6];
  EXPECT_EQ(added.joint_origin, s.spatial->ee);
  EXPECT_EQ(added.joint_axis, s.spatial->links[5].joint_axis);
  EXPECT_EQ(added.mass, s.spatial->links[5].mass);
  EXPECT_EQ(seven.spatial->ee, s.spatial->ee);
  EXPECT_EQ(seven.spatial->torque_limit[6], s.spatial->torque_limit[5]);
  // The new joint (at 0 rad) sits where the tool was.
  ASSERT_EQ(seven.initial.q.size(), 14);
  ASSERT_EQ(seven.initial.v.size(), 13);
  EXPECT_EQ(seven.initial.q[13], 0.0);
  EXPECT_EQ(seven.initial.q.head(13), s.initial.q);
  EXPECT_NEAR((kinematics(*seven.spatial, seven.initial.q).joints[6] - kinematics(*s.spatial, s.initial.q).ee).norm(),
              0, 1e-12);
  // The noise's halves (pose and joints, then velocities) each gain the joint, noiseless
  // as a planar arm's new joint.
  const VectorXd& noise = seven.disturbances.measurement_noise_std;
  ASSERT_EQ(noise.size(), 2 * 13);
  EXPECT_EQ(noise[11], 6.0);
  EXPECT_EQ(noise[12], 0.0);
  EXPECT_EQ(noise[24], 12.0);
  EXPECT_EQ(noise[25], 0.0);
  // A valid scenario: it reads back and runs (its NMPC keeps its torque weight).
  Scenario back = parseScenario(scenarioToJson(seven), s.base_dir);
  EXPECT_EQ(scenarioToJson(back), scenarioToJson(seven));
  back.simulation.duration = 0.1;
  SpatialSimulation sim(back);
  sim.run();
  EXPECT_TRUE(sim.fault().empty()) << sim.fault();
  EXPECT_EQ(scenarioToJson(withLastLinkRemoved(seven)), scenarioToJson(s));
  // Removed from the arm as shipped: the tool goes where the last link was attached.
  const Scenario five = withLastLinkRemoved(s);
  EXPECT_EQ(five.spatial->ee, s.spatial->links[5].joint_origin);
  EXPECT_EQ(five.initial.q.size(), 12);
}
