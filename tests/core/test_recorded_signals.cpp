// The signals a run records: the columns of timeseries.csv, in its order, and their values.
#include <gtest/gtest.h>

#include <spacearm/recorded_signals.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/simulation.hpp>
#include <spacearm/spatial_simulation.hpp>

#include "test_support.hpp"

#include <sstream>

namespace spacearm {
namespace {

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

/// A signal's value at sample k and its cell in the CSV row of that sample.
template <class SampleT>
std::pair<double, std::string> valueAndCell(const std::vector<RecordedSignalOf<SampleT>>& signals,
                                            const std::vector<std::string>& cells, const SampleT& k,
                                            const std::string& name) {
  for (size_t c = 0; c < signals.size(); ++c)
    if (signals[c].name == name) return {signals[c].value(k), cells[c]};
  ADD_FAILURE() << name << " is not a signal";
  return {0.0, std::string()};
}

TEST(RecordedSignals, AreTheTimeseriesColumnsInTheirOrderWithTheSamplesValues) {
  Scenario s = paperScenario();
  s.controller.type = "msac";
  s.simulation.duration = 0.5;
  Simulation sim(s);
  sim.run();
  const SimulationResult result = sim.result();
  const std::vector<RecordedSignal> signals = recordedSignals(2, result.extraNames());
  // The column list of timeseries.csv as the README documents it for the paper's two links.
  std::istringstream csv(timeseriesCsv(result));
  std::string header, row;
  std::getline(csv, header);
  EXPECT_EQ(header,
            "t,x_s,y_s,th_s,q1,q2,vx_s,vy_s,w_s,dq1,dq2,x_ee,y_ee,x_ref,y_ref,u1,u2,error_m,px,py,Lz,ctrl_ms,"
            "ctrl_prep_ms,ctrl_feedback_ms,iterations,cost,status,kp_norm,kd_norm");
  ASSERT_EQ(splitCsv(header).size(), signals.size());
  const Sample& k = result.samples().at(5);
  for (int i = 0; i <= 5; ++i) std::getline(csv, row);
  const std::vector<std::string> cells = splitCsv(row);
  ASSERT_EQ(cells.size(), signals.size());
  auto at = [&](const std::string& name) { return valueAndCell(signals, cells, k, name); };
  // Each against the sample's own field, read independently of the list.
  EXPECT_DOUBLE_EQ(at("t").first, k.t);
  EXPECT_DOUBLE_EQ(at("th_s").first, k.x.q(2));
  EXPECT_DOUBLE_EQ(at("dq2").first, k.x.v(4));
  EXPECT_DOUBLE_EQ(at("u2").first, k.u(1));
  EXPECT_DOUBLE_EQ(at("error_m").first, (k.ee - k.ee_ref).norm());
  EXPECT_DOUBLE_EQ(at("Lz").first, k.momentum.angular);
  EXPECT_DOUBLE_EQ(at("kd_norm").first, k.extras.at(1));
  EXPECT_EQ(at("status").second, "ok");
  // The file holds the same numbers to its ten digits.
  EXPECT_NEAR(std::stod(at("u1").second), k.u(0), 1e-9 * std::max(1.0, std::abs(k.u(0))));
  EXPECT_NEAR(std::stod(at("x_ee").second), k.ee.x(), 1e-9);
}

TEST(RecordedSignals, InstantsWithoutAReferenceLeaveItsColumnsEmpty) {
  Sample k;  // every field a value, so that only the missing reference is missing
  k.x.q = VectorXd::Zero(4);
  k.x.v = VectorXd::Zero(4);
  k.u = VectorXd::Zero(1);
  k.momentum.linear = Vector2d::Zero();
  k.momentum.angular = 0;
  k.extras.clear();
  k.has_ee_ref = false;
  for (const RecordedSignal& r : recordedSignals(1)) {
    const bool reference = r.name == "x_ref" || r.name == "y_ref" || r.name == "error_m";
    EXPECT_EQ(std::isnan(r.value(k)), reference) << r.name;
    EXPECT_FALSE(r.label.empty()) << r.name;
    EXPECT_FALSE(r.group.empty()) << r.name;
  }
}

TEST(RecordedSignals, TheSpatialOnesAreTheSpatialTimeseriesColumnsWithTheSamplesValues) {
  Scenario s = loadScenario(sourcePath("resources/scenarios/spatial_square_msac.json"));
  s.simulation.duration = 0.5;
  SpatialSimulation sim(s);
  sim.run();
  const std::vector<RecordedSpatialSignal> signals = recordedSpatialSignals(6, sim.controller().extraNames());
  std::istringstream csv(spatialTimeseriesCsv(sim));
  std::string header, row;
  std::getline(csv, header);
  // The column list of a spatial timeseries.csv as the README documents it, for six joints.
  std::string expected =
      "t,x,y,z,qw,qx,qy,qz,q1,q2,q3,q4,q5,q6,vx,vy,vz,wx,wy,wz,dq1,dq2,dq3,dq4,dq5,dq6,"
      "x_ee,y_ee,z_ee,x_ref,y_ref,z_ref,u1,u2,u3,u4,u5,u6,error_m,px,py,pz,Lx,Ly,Lz,ctrl_ms,"
      "ctrl_prep_ms,ctrl_feedback_ms,iterations,cost,status";
  for (const std::string& e : sim.controller().extraNames()) expected += "," + e;
  EXPECT_EQ(header, expected);
  ASSERT_EQ(splitCsv(header).size(), signals.size());
  const SpatialSample& k = sim.samples().at(5);
  for (int i = 0; i <= 5; ++i) std::getline(csv, row);
  const std::vector<std::string> cells = splitCsv(row);
  ASSERT_EQ(cells.size(), signals.size());
  auto at = [&](const std::string& name) { return valueAndCell(signals, cells, k, name); };
  EXPECT_DOUBLE_EQ(at("qx").first, k.x.q(4));
  EXPECT_DOUBLE_EQ(at("q6").first, k.x.q(12));
  EXPECT_DOUBLE_EQ(at("wz").first, k.x.v(5));
  EXPECT_DOUBLE_EQ(at("dq1").first, k.x.v(6));
  EXPECT_DOUBLE_EQ(at("z_ee").first, k.ee.z());
  EXPECT_DOUBLE_EQ(at("y_ref").first, k.ee_ref.y());
  EXPECT_DOUBLE_EQ(at("u6").first, k.u(5));
  EXPECT_DOUBLE_EQ(at("error_m").first, (k.ee - k.ee_ref).norm());
  EXPECT_DOUBLE_EQ(at("Ly").first, k.momentum.angular.y());
  EXPECT_EQ(at("status").second, "ok");
  EXPECT_NEAR(std::stod(at("z_ee").second), k.ee.z(), 1e-9);
}

TEST(RecordedSignals, ASpatialSampleSeenInItsReferencesPlaneKeepsItsDistanceInThreeDimensions) {
  Scenario s = loadScenario(sourcePath("resources/scenarios/spatial_square_msac.json"));
  s.simulation.duration = 1.0;
  SpatialSimulation sim(s);
  sim.run();
  const SpatialReference& plane = sim.reference();
  const Vector3d normal = plane.axis(0).cross(plane.axis(1));
  double largest_off_plane = 0;
  for (const SpatialSample& k : sim.samples()) {
    const Sample v = planeView(k, plane);
    ASSERT_TRUE(v.has_ee_ref);
    // Back into the world: the in-plane point plus its distance along the normal.
    const double off_plane = (k.ee - plane.origin()).dot(normal);
    EXPECT_NEAR((plane.worldPoint(v.ee) + off_plane * normal - k.ee).norm(), 0, 1e-12);
    EXPECT_NEAR((plane.worldPoint(v.ee_ref) - k.ee_ref).norm(), 0, 1e-12);  // the square lies in its plane
    EXPECT_NEAR(eeError(v), (k.ee - k.ee_ref).norm(), 1e-12);
    EXPECT_NEAR(v.ee_off_plane, off_plane, 1e-12);
    EXPECT_NEAR(v.momentum.angular, normal.dot(k.momentum.angular), 1e-12);
    EXPECT_NEAR(v.momentum.linear.x(), plane.axis(0).dot(k.momentum.linear), 1e-12);
    EXPECT_EQ(v.x.q, k.x.q);
    EXPECT_EQ(v.u, k.u);
    largest_off_plane = std::max(largest_off_plane, std::abs(off_plane));
  }
  EXPECT_GT(largest_off_plane, 1e-6);  // the arm does leave the plane: the third coordinate is tested
}

}  // namespace
}  // namespace spacearm
