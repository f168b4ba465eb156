// A spatial system from URDF: the shipped arm's URDF and JSON forms give the same model,
// URDF joint frames rotated any way give the same physics, and bad files are refused by name.
#include "test_support.hpp"

#include <spacearm/spatial.hpp>
#include <spacearm/urdf.hpp>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <fstream>
#include <sstream>

using namespace spacearm;
using namespace spacearm::test;

namespace {

/// Every value of a within tol of b's (tol 0: equal).
void expectSameSystem(const SpatialSystem& a, const SpatialSystem& b, double tol) {
  ASSERT_EQ(a.joints(), b.joints());
  EXPECT_NEAR(a.satellite.mass, b.satellite.mass, tol);
  EXPECT_LE((a.satellite.inertia - b.satellite.inertia).norm(), tol);
  for (int i = 0; i < a.joints(); ++i) {
    const SpatialLink &x = a.links[i], &y = b.links[i];
    EXPECT_LE((x.joint_origin - y.joint_origin).norm(), tol) << "link " << i + 1;
    EXPECT_LE((x.joint_axis - y.joint_axis).norm(), tol) << "link " << i + 1;
    EXPECT_NEAR(x.mass, y.mass, tol) << "link " << i + 1;
    EXPECT_LE((x.com - y.com).norm(), tol) << "link " << i + 1;
    EXPECT_LE((x.inertia - y.inertia).norm(), tol) << "link " << i + 1;
  }
  EXPECT_LE((a.ee - b.ee).norm(), tol);
  EXPECT_LE((a.torque_limit - b.torque_limit).norm(), tol);
}

Eigen::Matrix3d rpy(double r, double p, double y) {
  return (Eigen::AngleAxisd(y, Vector3d::UnitZ()) * Eigen::AngleAxisd(p, Vector3d::UnitY()) *
          Eigen::AngleAxisd(r, Vector3d::UnitX()))
      .toRotationMatrix();
}

std::string xyz(const Vector3d& v) {
  std::ostringstream os;
  os.precision(17);
  os << v.x() << " " << v.y() << " " << v.z();
  return os.str();
}

std::string inertiaXml(const Eigen::Matrix3d& I) {
  std::ostringstream os;
  os.precision(17);
  os << "<inertia ixx=\"" << I(0, 0) << "\" iyy=\"" << I(1, 1) << "\" izz=\"" << I(2, 2) << "\" ixy=\"" << I(0, 1)
     << "\" ixz=\"" << I(0, 2) << "\" iyz=\"" << I(1, 2) << "\"/>";
  return os.str();
}

/// The system as URDF whose joint frames are turned by rotations[i] (rpy) against their
/// parents', and whose inertials are turned once more by inertial_rpy: every vector and
/// tensor written in those frames. The satellite's centre of mass sits off its link origin.
std::string rotatedUrdf(const SpatialSystem& sys, const std::vector<Vector3d>& rotations, const Vector3d& inertial_rpy,
                        const Vector3d& base_com, Vector3d* ee_in_tip) {
  auto tensor = [](const Vector6d& e) {
    Eigen::Matrix3d I;
    I << e[0], e[3], e[4], e[3], e[1], e[5], e[4], e[5], e[2];
    return I;
  };
  const Eigen::Matrix3d Rin = rpy(inertial_rpy.x(), inertial_rpy.y(), inertial_rpy.z());
  std::ostringstream os;
  os.precision(17);
  os << "<robot name=\"rotated\">\n<link name=\"base\"><inertial><origin xyz=\"" << xyz(base_com) << "\"/><mass value=\""
     << sys.satellite.mass << "\"/>" << inertiaXml(tensor(sys.satellite.inertia)) << "</inertial></link>\n";
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // the parent's URDF frame in the model's
  std::string parent = "base";
  for (int i = 0; i < sys.joints(); ++i) {
    const SpatialLink& l = sys.links[i];
    const Vector3d origin = R.transpose() * (l.joint_origin + (i == 0 ? base_com : Vector3d::Zero()));
    const Vector3d& a = rotations[i];
    R = R * rpy(a.x(), a.y(), a.z());
    const Eigen::Matrix3d Rl = R * Rin;  // the inertial's frame in the model's
    const std::string name = "l" + std::to_string(i + 1);
    os << "<link name=\"" << name << "\"><inertial><origin xyz=\"" << xyz(R.transpose() * l.com) << "\" rpy=\""
       << xyz(inertial_rpy) << "\"/><mass value=\"" << l.mass << "\"/>"
       << inertiaXml(Rl.transpose() * tensor(l.inertia) * Rl) << "</inertial></link>\n";
    os << "<joint name=\"j" << i + 1 << "\" type=\"" << (i % 2 ? "revolute" : "continuous") << "\"><parent link=\""
       << parent << "\"/><child link=\"" << name << "\"/><origin xyz=\"" << xyz(origin) << "\" rpy=\"" << xyz(a)
       << "\"/><axis xyz=\"" << xyz(2.0 * (R.transpose() * l.joint_axis)) << "\"/>"
       << "<limit lower=\"-3\" upper=\"3\" effort=\"" << sys.torque_limit[i] << "\" velocity=\"1\"/></joint>\n";
    parent = name;
  }
  os << "</robot>\n";
  *ee_in_tip = R.transpose() * sys.ee;
  return os.str();
}

std::string errorOf(const std::string& json_text) {
  try {
    parseScenario(json_text, sourcePath("resources/scenarios"));
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Urdf, TheShippedArmsUrdfAndJsonFormsAreTheSameModel) {
  const Scenario json = loadScenario(sourcePath("resources/scenarios/spatial_arm.json"));
  const Scenario urdf = loadScenario(sourcePath("resources/scenarios/spatial_arm_urdf.json"));
  ASSERT_TRUE(urdf.spatial.has_value());
  expectSameSystem(*urdf.spatial, *json.spatial, 0.0);
  EXPECT_EQ(urdf.initial.q, json.initial.q);
  // The resolved file is the JSON form: it reads back to the same system.
  const Scenario again = parseScenario(scenarioToJson(urdf), "/tmp");
  expectSameSystem(*again.spatial, *json.spatial, 0.0);
}

TEST(Urdf, RotatedJointAndInertialFramesGiveTheSamePhysics) {
  const SpatialSystem sys = loadScenario(sourcePath("resources/scenarios/spatial_arm.json")).spatial.value();
  const std::vector<Vector3d> rotations = {{0.3, -0.2, 0.5}, {0, 0, 1.5707963267948966}, {-0.7, 0.4, 0.1},
                                           {1.2, 0.0, -0.3}, {0.05, 0.9, 0.2}, {3.0, -1.0, 0.6}};
  Vector3d ee;
  const std::string text = rotatedUrdf(sys, rotations, Vector3d(0.2, -0.4, 0.7), Vector3d(0.01, -0.02, 0.05), &ee);
  const UrdfArm arm = urdfArm(text, "base", "l6");
  SpatialSystem read = arm.system;
  read.ee = arm.tip_rotation * ee;
  read.torque_limit = arm.effort_limits;
  expectSameSystem(read, sys, 1e-12);
  // And so the same dynamics at any state.
  for (unsigned k = 0; k < 3; ++k) {
    VectorXd q = randomVector(sys.configurations(), 70 + k, 1.0);
    q.segment<4>(3).normalize();
    const VectorXd v = randomVector(sys.dofs(), 80 + k, 1.0);
    EXPECT_LT((massMatrix(read, q) - massMatrix(sys, q)).norm(), 1e-10);
    EXPECT_LT((biasForces(read, q, v) - biasForces(sys, q, v)).norm(), 1e-10);
    EXPECT_LT((kinematics(read, q).ee - kinematics(sys, q).ee).norm(), 1e-12);
  }
}

TEST(Urdf, BadFilesAreRefusedNamingTheKeyJointOrLink) {
  const std::string base = R"({"schema": "spacearm.scenario/1", "system": {"dimension": "spatial", )";
  auto system = [&](const std::string& inner) { return base + inner + "}}"; };
  const std::string arm = R"("urdf": "../urdf/spatial_arm.urdf", "base_link": "satellite", )";
  const std::pair<std::string, std::string> cases[] = {
      {system(arm + R"("tip_link": "wrist_3")"), "system.ee: missing"},
      {system(arm + R"("tip_link": "gripper", "ee": [0, 0, 0])"), "no link \"gripper\" in the URDF"},
      {system(R"("urdf": "../urdf/spatial_arm.urdf", "base_link": "wrist_3", "tip_link": "satellite", "ee": [0, 0, 0])"),
       "\"satellite\" is not below base_link \"wrist_3\""},
      {system(arm + R"("ee": [0, 0, 0])"), "system.tip_link: missing"},
      {system(R"("urdf": "nowhere.urdf", "base_link": "a", "tip_link": "b", "ee": [0, 0, 0])"),
       "system.urdf: cannot open the URDF file"},
      {system(arm + R"("tip_link": "wrist_3", "ee": [0, 0, 0], "satellite": {"mass": 1})"),
       "system.satellite: not with system.urdf"},
      {system(arm + R"("tip_link": "wrist_3", "ee": [0, 0, 0], "colour": 1)"), "system.colour: unknown key"},
  };
  for (const auto& [text, named] : cases) {
    const std::string e = errorOf(text);
    EXPECT_NE(e.find(named), std::string::npos) << text << " gave: \"" << e << "\"";
  }
  // A joint that is not revolute, a link without mass.
  std::ifstream f(sourcePath("resources/urdf/spatial_arm.urdf"));
  std::stringstream ss;
  ss << f.rdbuf();
  std::string prismatic = ss.str();
  prismatic.replace(prismatic.find("name=\"elbow_pitch\" type=\"revolute\""), 34, "name=\"elbow_pitch\" type=\"prismatic\"");
  try {
    urdfArm(prismatic, "satellite", "wrist_3");
    ADD_FAILURE() << "a prismatic joint was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("joint \"elbow_pitch\": only revolute and continuous joints"), std::string::npos)
        << e.what();
  }
  std::string massless = ss.str();
  const std::string eight = "<mass value=\"8.0\"/>";
  massless.replace(massless.find(eight), eight.size(), "<mass value=\"0\"/>");
  try {
    urdfArm(massless, "satellite", "wrist_3");
    ADD_FAILURE() << "a massless link was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("link \"upper_arm\": no <inertial> with a positive mass"), std::string::npos)
        << e.what();
  }
  // Not URDF: the parser's own reason.
  try {
    urdfArm("<robot name=\"r\"><link name=\"a\"/><link name=\"a\"/></robot>", "a", "b");
    ADD_FAILURE() << "a broken URDF was read";
  } catch (const InputError& e) {
    const std::string what = e.what(), prefix = "not a URDF robot description: ";
    EXPECT_EQ(what.rfind(prefix, 0), 0u) << what;
    EXPECT_GT(what.size(), prefix.size() + 5) << what;
  }
}
