// `spacearm-cli run` on a spatial scenario (resources/scenarios/spatial_square_msac.json):
// the files a run writes, in the spatial columns, and the run's own consistency.
#include <gtest/gtest.h>

#include "cli_support.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace spacearm::test;

TEST(SpatialRunCli, RunWritesTheSpatialTimeseriesMetricsAndScenario) {
  const fs::path out = freshDir("spatial_run");
  const std::string scenario = source("resources/scenarios/spatial_square_msac.json");
  const Result r = cli("run " + scenario + " --out " + out.string() + " --set simulation.duration=6");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("(msac:geometric_transpose, spatial)"), std::string::npos) << r.output;

  std::istringstream csv(slurp(out / "timeseries.csv"));
  std::string header, line;
  std::getline(csv, header);
  std::string expected = "t,x,y,z,qw,qx,qy,qz,q1,q2,q3,q4,q5,q6,vx,vy,vz,wx,wy,wz,dq1,dq2,dq3,dq4,dq5,dq6,"
                         "x_ee,y_ee,z_ee,x_ref,y_ref,z_ref,u1,u2,u3,u4,u5,u6,error_m,px,py,pz,Lx,Ly,Lz,"
                         "ctrl_ms,ctrl_prep_ms,ctrl_feedback_ms,iterations,cost,status,kp_norm,kd_norm";
  EXPECT_EQ(header, expected);
  std::vector<std::string> names;
  {
    std::stringstream hs(header);
    std::string c;
    while (std::getline(hs, c, ',')) names.push_back(c);
  }
  int rows = 0;
  double worst_quaternion = 0, worst_error = 0;
  while (std::getline(csv, line)) {
    ++rows;
    std::map<std::string, std::string> v;
    std::stringstream ls(line);
    std::string cell;
    for (const std::string& name : names) {
      std::getline(ls, cell, ',');
      v[name] = cell;
    }
    const double qn = std::hypot(std::hypot(std::stod(v["qw"]), std::stod(v["qx"])),
                                 std::hypot(std::stod(v["qy"]), std::stod(v["qz"])));
    worst_quaternion = std::max(worst_quaternion, std::abs(qn - 1));
    // error_m is the distance of the end effector from the reference.
    const double dx = std::stod(v["x_ee"]) - std::stod(v["x_ref"]), dy = std::stod(v["y_ee"]) - std::stod(v["y_ref"]),
                 dz = std::stod(v["z_ee"]) - std::stod(v["z_ref"]);
    worst_error = std::max(worst_error, std::abs(std::sqrt(dx * dx + dy * dy + dz * dz) - std::stod(v["error_m"])));
    EXPECT_EQ(v["status"], "ok");
  }
  EXPECT_EQ(rows, 3000);  // 6 s at MSAC's 2 ms
  EXPECT_LT(worst_quaternion, 1e-9);
  EXPECT_LT(worst_error, 1e-9);

  const nlohmann::json m = nlohmann::json::parse(slurp(out / "metrics.json"));
  EXPECT_LT(m["rms_error_m"].get<double>(), 3e-3);
  EXPECT_TRUE(m["base_drift"].contains("z_m"));
  EXPECT_EQ(m["max_abs_torque_Nm"].size(), 6u);
  EXPECT_TRUE(m["completed"].get<bool>());
  // The resolved scenario runs again to the same results.
  const fs::path again = freshDir("spatial_run_again");
  ASSERT_EQ(cli("run " + (out / "scenario.json").string() + " --out " + again.string()).status, 0);
  EXPECT_EQ(slurp(again / "scenario.json"), slurp(out / "scenario.json"));
  const nlohmann::json m2 = nlohmann::json::parse(slurp(again / "metrics.json"));
  EXPECT_EQ(m2["rms_error_m"], m["rms_error_m"]);
  EXPECT_EQ(m2["max_abs_torque_Nm"], m["max_abs_torque_Nm"]);
  fs::remove_all(out);
  fs::remove_all(again);
}

TEST(SpatialRunCli, ARunOfAToolThatIsPlanarOnlyIsRefusedByName) {
  const std::string scenario = source("resources/scenarios/spatial_square_msac.json");
  const fs::path out = freshDir("spatial_compare");
  const Result r = cli("compare " + scenario + " --out " + out.string() + " --controllers msac");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("this needs a planar scenario"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

#ifdef SPACEARM_HAVE_RENDER
TEST(SpatialRunCli, SnapshotDrawsTheSpatialSceneFromTheViewAndRefusesABadOne) {
  const std::string scenario = source("resources/scenarios/spatial_square.json");
  const fs::path png = fs::temp_directory_path() / ("spacearm_spatial_snap_" + std::to_string(::getpid()) + ".png");
  fs::remove(png);
  const Result r = cli("snapshot " + scenario + " --out " + png.string() + " --view 200,35,9 --size 400x300");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(slurp(png).substr(1, 3), "PNG");
  fs::remove(png);
  for (const std::string view : {"200", "200,95", "200,35,-2", "east"}) {
    const Result bad = cli("snapshot " + scenario + " --out " + png.string() + " --view " + view);
    EXPECT_EQ(bad.status, 2) << view << "\n" << bad.output;
    EXPECT_NE(bad.output.find("--view \"" + view + "\""), std::string::npos) << bad.output;
    EXPECT_FALSE(fs::exists(png));
  }
  const Result planar = cli("snapshot " + source("resources/scenarios/paper_square.json") + " --out " + png.string() +
                            " --view 10,20");
  EXPECT_EQ(planar.status, 2) << planar.output;
  EXPECT_NE(planar.output.find("--view"), std::string::npos) << planar.output;
  EXPECT_FALSE(fs::exists(png));
}
#endif
