// `spacearm-cli run` on a spatial scenario (resources/scenarios/spatial_square_msac.json):
// the files a run writes, in the spatial columns, and the run's own consistency.
#include <gtest/gtest.h>

#include "cli_support.hpp"

#include <nlohmann/json.hpp>

#include <fstream>

#include <algorithm>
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

namespace {
/// A column of a CSV file with a header row, by name.
std::vector<std::string> csvColumn(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  std::string line, cell;
  std::getline(in, line);
  std::stringstream header(line);
  int index = -1;
  for (int i = 0; std::getline(header, cell, ','); ++i)
    if (cell == name) index = i;
  std::vector<std::string> out;
  if (index < 0) return out;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    for (int i = 0; std::getline(row, cell, ','); ++i)
      if (i == index) out.push_back(cell);
  }
  return out;
}
}  // namespace

TEST(SpatialRunCli, CompareRunsEachControllerAsRunDoesAndTabulatesThem) {
  const fs::path out = freshDir("spatial_compare"), single = freshDir("spatial_compare_single");
  const std::string scenario = source("resources/scenarios/spatial_square.json");
  const std::string sets = " --set simulation.duration=1.5";
  const Result r = cli("compare " + scenario + " --out " + out.string() + sets +
                       " --controllers nmpc,msac:dynamic_transpose");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string table = slurp(out / "compare.csv");
  EXPECT_EQ(csvColumn(table, "controller"), (std::vector<std::string>{"nmpc", "msac:dynamic_transpose"})) << table;
  ASSERT_EQ(csvColumn(table, "max_abs_u6_Nm").size(), 2u) << table;
  // Each controller's folder holds what `run` writes, and the same run gives the same numbers.
  for (const std::string folder : {"nmpc", "msac_dynamic_transpose"}) {
    EXPECT_TRUE(fs::exists(out / folder / "timeseries.csv")) << folder;
    EXPECT_TRUE(fs::exists(out / folder / "metrics.json")) << folder;
  }
  ASSERT_EQ(cli("run " + scenario + " --out " + single.string() + sets).status, 0);
  const std::string alone = slurp(single / "timeseries.csv"), compared = slurp(out / "nmpc" / "timeseries.csv");
  for (const std::string column : {"x_ee", "z_ee", "u1", "u6"}) {
    EXPECT_FALSE(csvColumn(alone, column).empty()) << column;
    EXPECT_EQ(csvColumn(alone, column), csvColumn(compared, column)) << column;
  }
  const double rms_mm = nlohmann::json::parse(slurp(single / "metrics.json")).at("rms_error_m").get<double>() * 1e3;
  EXPECT_NEAR(std::stod(csvColumn(table, "rms_error_mm").at(0)), rms_mm, 1e-3 * rms_mm) << table;
}

TEST(SpatialRunCli, TheNmpcOnTwoSolverThreadsWritesTheRunOfOneToTheDigit) {
  // Every column but the timings; run under ThreadSanitizer too (scripts/tsan.sh).
  const fs::path one = freshDir("spatial_threads_1"), two = freshDir("spatial_threads_2");
  const std::string scenario = source("resources/scenarios/spatial_square.json");
  const std::string sets = " --set simulation.duration=1";
  ASSERT_EQ(cli("run " + scenario + " --out " + one.string() + sets).status, 0);
  const Result r = cli("run " + scenario + " --out " + two.string() + sets + " --set controller.solver.threads=2");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string a = slurp(one / "timeseries.csv"), b = slurp(two / "timeseries.csv");
  std::istringstream header(a.substr(0, a.find('\n')));
  std::string column;
  int compared = 0;
  while (std::getline(header, column, ',')) {
    if (column.size() > 3 && column.compare(column.size() - 3, 3, "_ms") == 0) continue;
    EXPECT_EQ(csvColumn(a, column), csvColumn(b, column)) << column;
    ++compared;
  }
  EXPECT_GT(compared, 40);
}

TEST(SpatialRunCli, SweepRunsSpatialPointsResumesThemAndFindingsRefusesByName) {
  const fs::path out = freshDir("spatial_sweep");
  const std::string scenario = source("resources/scenarios/spatial_square.json");
  const std::string args = "sweep " + scenario + " --out " + out.string() +
                           " --set simulation.duration=1 --grid controller.intervals=10,20 --jobs 2";
  const Result r = cli(args);
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string table = slurp(out / "sweep.csv");
  EXPECT_EQ(csvColumn(table, "status"), (std::vector<std::string>{"ok", "ok"})) << table;
  EXPECT_EQ(csvColumn(table, "controller.intervals"), (std::vector<std::string>{"10", "20"})) << table;
  // Each point's folder is a spatial run's.
  const std::string header = slurp(out / "point_1" / "timeseries.csv").substr(0, 40);
  EXPECT_EQ(header.rfind("t,x,y,z,qw,qx,qy,qz,q1", 0), 0u) << header;
  // Resumed, the points are taken from their folders and the table is the same.
  const Result again = cli(args + " --resume");
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_NE(again.output.find("2 points taken from the earlier results"), std::string::npos) << again.output;
  EXPECT_EQ(csvColumn(slurp(out / "sweep.csv"), "rms_error_mm"), csvColumn(table, "rms_error_mm"));
  const fs::path none = freshDir("spatial_refused");
  const Result refused = cli("findings " + scenario + " --out " + none.string());
  EXPECT_EQ(refused.status, 2) << refused.output;
  EXPECT_NE(refused.output.find("system.dimension: this needs a planar scenario"), std::string::npos) << refused.output;
  EXPECT_TRUE(!fs::exists(none) || fs::is_empty(none));
}

TEST(SpatialRunCli, TuneSearchesASpatialControllersGainsAndItsBestRunsAgainAsFound) {
  const fs::path out = freshDir("spatial_tune"), again = freshDir("spatial_tune_again");
  const std::string scenario = source("resources/scenarios/spatial_square_msac.json");
  const Result r = cli("tune " + scenario + " --out " + out.string() +
                       " --set simulation.duration=6 --evaluations 6 --grid-points 2 --jobs 2");
  ASSERT_EQ(r.status, 0) << r.output;
  const fs::path dir = out / "msac_geometric_transpose";
  const std::string table = slurp(dir / "tune.csv");
  const std::vector<std::string> status = csvColumn(table, "status");
  EXPECT_EQ(status, std::vector<std::string>(6, "ok")) << table;
  // Each evaluation's folder is a spatial run's.
  EXPECT_EQ(slurp(dir / "eval_000" / "timeseries.csv").rfind("t,x,y,z,qw,qx,qy,qz,q1", 0), 0u);
  // The grid (the first four runs) is the corners of a tenth to ten times the file's gains
  // (400 and 40).
  const std::vector<std::string> phase = csvColumn(table, "phase"), kp = csvColumn(table, "controller.gains.kp0"),
                                 kd = csvColumn(table, "controller.gains.kd0");
  std::vector<std::string> corners;
  for (size_t i = 0; i < phase.size(); ++i)
    if (phase[i] == "grid") corners.push_back(kp[i] + "," + kd[i]);
  std::sort(corners.begin(), corners.end());
  EXPECT_EQ(corners, (std::vector<std::string>{"40,4", "40,400", "4000,4", "4000,400"})) << table;
  // The best scenario, run again, gives the objective the search found for it.
  double best = 1e300;
  for (const std::string& v : csvColumn(table, "objective_rms_error_m")) best = std::min(best, std::stod(v));
  ASSERT_EQ(cli("run " + (dir / "best.json").string() + " --out " + again.string()).status, 0);
  const double rerun = nlohmann::json::parse(slurp(again / "metrics.json")).at("rms_error_m").get<double>();
  EXPECT_NEAR(rerun, best, 1e-12 * best);
}

TEST(SpatialRunCli, MonteCarloDrawsTheSpatialPlantAndRunsEachDraw) {
  nlohmann::json j = nlohmann::json::parse(slurp(source("resources/scenarios/spatial_square.json")));
  j["simulation"]["duration"] = 1.0;
  j["uncertainty"] = nlohmann::json::parse(R"({"runs": 3, "seed": 7, "parameters": [
      {"key": "plant.links.*.mass", "distribution": "uniform", "low": -0.2, "high": 0.2},
      {"key": "plant.ee.2", "distribution": "normal", "relative": false, "mean": 0, "std": 0.005}]})");
  const fs::path file = fs::temp_directory_path() / ("spacearm_spatial_mc_" + std::to_string(::getpid()) + ".json");
  std::ofstream(file) << j.dump();
  const fs::path out = freshDir("spatial_montecarlo");
  const Result r = cli("montecarlo " + file.string() + " --out " + out.string() + " --controllers nmpc,msac:dynamic_transpose");
  fs::remove(file);
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string table = slurp(out / "montecarlo.csv");
  EXPECT_EQ(csvColumn(table, "status"), std::vector<std::string>(6, "ok")) << table;
  // Each draw's masses within ±20 % of the model's, and the draws differ.
  const double nominal[6] = {4.0, 8.0, 6.0, 2.0, 1.5, 1.5};
  for (int link = 0; link < 6; ++link) {
    const std::vector<std::string> masses = csvColumn(table, "plant.links." + std::to_string(link) + ".mass");
    ASSERT_EQ(masses.size(), 6u) << table;
    for (const std::string& m : masses) {
      EXPECT_GE(std::stod(m), 0.8 * nominal[link] - 1e-9) << m;
      EXPECT_LE(std::stod(m), 1.2 * nominal[link] + 1e-9) << m;
    }
    EXPECT_NE(masses[0], masses[2]);
  }
  const std::vector<std::string> tool = csvColumn(table, "plant.ee.2");
  ASSERT_EQ(tool.size(), 6u);
  EXPECT_NE(tool[0], tool[2]);
  // A longer or shorter tool the model does not know: the NMPC's error differs per draw.
  const std::vector<std::string> rms = csvColumn(table, "rms_error_mm");
  EXPECT_NE(rms[0], rms[2]);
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

TEST(SpatialRunCli, ReportRunsBothAdmissibleSquaresAndRefusesTheFindings) {
  const std::string scenario = source("resources/scenarios/spatial_square.json");
  const fs::path out = freshDir("spatial_report");
  const Result r = cli("report " + scenario + " --out " + out.string() + " --set simulation.duration=1.5");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const fs::path& file : {out / "report.html", out / "report.pdf", out / "compare.csv", out / "nmpc" / "timeseries.csv",
                              out / "other_square" / "compare.csv", out / "other_square" / "nmpc" / "timeseries.csv"})
    EXPECT_TRUE(fs::exists(file)) << file;
  // This square's first side runs along e₁ = +y, the other's along e₂ = +z: on each, the
  // other coordinate of the reference stays where it started.
  auto spread = [](const std::vector<std::string>& column) {
    double low = 1e300, high = -1e300;
    for (const std::string& v : column) low = std::min(low, std::stod(v)), high = std::max(high, std::stod(v));
    return high - low;
  };
  const std::string own = slurp(out / "nmpc" / "timeseries.csv"), other = slurp(out / "other_square" / "nmpc" / "timeseries.csv");
  EXPECT_GT(spread(csvColumn(own, "y_ref")), 1e-3);
  EXPECT_LT(spread(csvColumn(own, "z_ref")), 1e-12);
  EXPECT_GT(spread(csvColumn(other, "z_ref")), 1e-3);
  EXPECT_LT(spread(csvColumn(other, "y_ref")), 1e-12);
  EXPECT_EQ(csvColumn(own, "x_ref").front(), csvColumn(other, "x_ref").front());
  const nlohmann::json axes = nlohmann::json::parse(slurp(out / "other_square" / "nmpc" / "scenario.json")).at("reference");
  EXPECT_EQ(axes.at("first_axis"), nlohmann::json::parse("[0, 0, 1]")) << axes;
  EXPECT_EQ(axes.at("second_axis"), nlohmann::json::parse("[0, 1, 0]")) << axes;

  const fs::path none = freshDir("spatial_report_findings");
  const Result refused = cli("report " + scenario + " --out " + none.string() + " --findings");
  EXPECT_EQ(refused.status, 2) << refused.output;
  EXPECT_NE(refused.output.find("system.dimension: this needs a planar scenario"), std::string::npos) << refused.output;
  EXPECT_TRUE(!fs::exists(none) || fs::is_empty(none));
}
#endif


TEST(SpatialRunCli, PlanWritesTheSpatialPlanToItsTargetAtRest) {
  const fs::path out = freshDir("spatial_plan");
  const std::string scenario = source("resources/scenarios/spatial_plan_around_panel.json");
  const Result r = cli("plan " + scenario + " --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::istringstream csv(slurp(out / "plan.csv"));
  std::string header, line, last;
  std::getline(csv, header);
  EXPECT_EQ(header, "t,x,y,z,qw,qx,qy,qz,q1,q2,q3,q4,q5,q6,vx,vy,vz,wx,wy,wz,dq1,dq2,dq3,dq4,dq5,dq6,x_ee,y_ee,z_ee,"
                    "u1,u2,u3,u4,u5,u6");
  int rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
    last = line;
  }
  EXPECT_EQ(rows, 31);
  std::vector<double> v;
  std::stringstream ls(last);
  for (std::string cell; std::getline(ls, cell, ',');) v.push_back(std::stod(cell));
  ASSERT_EQ(v.size(), 35u);
  EXPECT_NEAR(v[0], 6.0, 1e-12);
  for (int i = 20; i < 26; ++i) EXPECT_NEAR(v[i], 0.0, 1e-9) << "joint rate " << i - 19;
  EXPECT_NEAR(v[26], 0.6, 1e-6);
  EXPECT_NEAR(v[27], 0.5, 1e-6);
  EXPECT_NEAR(v[28], 2.0, 1e-6);
  const nlohmann::json plan = nlohmann::json::parse(slurp(out / "plan.json"));
  EXPECT_EQ(plan["target"]["ee"], nlohmann::json({0.6, 0.5, 2.0}));
  EXPECT_TRUE(plan["converged"].get<bool>());
  EXPECT_GT(plan["margins"]["obstacle_clearance_m"].get<double>(), 0.0);
  // The straight line to the same point, tracked by the same NMPC, runs the links through the sphere.
  const std::string comparison = slurp(out / "comparison.md");
  EXPECT_NE(comparison.find("(0.000, 0.000, 2.636) m to the plan's end point (0.600, 0.500, 2.000) m"), std::string::npos)
      << comparison;
  EXPECT_NE(comparison.find("tracking it, the arm's links enter a keep-out zone"), std::string::npos) << comparison;
  EXPECT_NE(comparison.find("less than the straight line"), std::string::npos) << comparison;
}
