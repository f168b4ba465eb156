// End-to-end tests of spacearm-cli: exit status, messages, files written (or not).
#include <gtest/gtest.h>

#include "cli_support.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <csignal>
#include <fcntl.h>
#include <random>
#include <sys/wait.h>
#include <unistd.h>

namespace fs = std::filesystem;
using spacearm::test::cli;
using spacearm::test::Result;
using spacearm::test::source;
using spacearm::test::freshDir;
using spacearm::test::slurp;

namespace {



/// A study table without its timing columns (they measure the machine, not the study).
std::vector<std::vector<std::string>> untimedTable(const std::string& csv) {
  std::istringstream in(csv);
  std::vector<std::vector<std::string>> table;
  std::vector<size_t> keep;
  std::string line;
  for (bool header = true; std::getline(in, line); header = false) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (header)
      for (size_t i = 0; i < cells.size(); ++i)
        if (cells[i].rfind("ctrl_", 0) != 0 && cells[i] != "real_time_factor") keep.push_back(i);
    std::vector<std::string> kept;
    for (size_t i : keep) kept.push_back(i < cells.size() ? cells[i] : "");
    table.push_back(kept);
  }
  return table;
}


}  // namespace

TEST(Cli, RunsThePaperSquareOpenLoopAndWritesTheThreeFiles) {
  const fs::path out = freshDir("run");
  const Result r = cli("run " + source("resources/scenarios/paper_square_open_loop.json") + " --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("rms error"), std::string::npos);
  for (const char* f : {"timeseries.csv", "metrics.json", "scenario.json"}) EXPECT_TRUE(fs::exists(out / f)) << f;
  const auto m = nlohmann::json::parse(slurp(out / "metrics.json"));
  for (const char* k : {"rms_error_m", "max_error_m", "max_abs_torque_Nm", "effort", "max_torque_rate", "base_drift",
                        "linear_momentum_drift", "angular_momentum_drift", "controller_time_ms", "wall_time_s",
                        "real_time_factor"})
    EXPECT_TRUE(m.contains(k)) << k;
  EXPECT_LT(m["linear_momentum_drift"].get<double>(), 1e-8);
  EXPECT_LT(m["angular_momentum_drift"].get<double>(), 1e-8);
  std::istringstream csv(slurp(out / "timeseries.csv"));
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("t,x_s,y_s,th_s,q1,q2,vx_s,vy_s,w_s,dq1,dq2,x_ee,y_ee,x_ref,y_ref,u1,u2", 0), 0u) << header;
  int rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 440);  // 22 s at 0.05 s
  // The file holds the NMPC's torques on this square: replayed with zero-order hold on the
  // same plant they retrace the closed-loop run (rms 0.044 mm, max 0.67 mm there).
  EXPECT_LT(m["rms_error_m"].get<double>(), 0.05e-3);
  EXPECT_LT(m["max_error_m"].get<double>(), 0.7e-3);
  // The resolved scenario names the torque file absolutely.
  const auto sc = nlohmann::json::parse(slurp(out / "scenario.json"));
  EXPECT_TRUE(fs::path(sc["controller"]["torques"].get<std::string>()).is_absolute());
  // The files are in place, with no temporaries left beside them.
  for (const auto& e : fs::directory_iterator(out)) EXPECT_EQ(e.path().filename().string()[0] != '.', true) << e.path();
  fs::remove_all(out);
}

TEST(Cli, SetOverridesAValue) {
  const fs::path out = freshDir("set");
  const Result r = cli("run " + source("resources/scenarios/paper_square_open_loop.json") + " --out " + out.string() +
                       " --set simulation.duration=1 --set system.links.1.mass=2");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto sc = nlohmann::json::parse(slurp(out / "scenario.json"));
  EXPECT_DOUBLE_EQ(sc["simulation"]["duration"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(sc["system"]["links"][1]["mass"].get<double>(), 2.0);
  fs::remove_all(out);
}

TEST(Cli, BadInputExitsTwoNamesTheProblemAndWritesNothing) {
  const std::string scen = source("resources/scenarios/paper_square_open_loop.json");
  struct Case { std::string args, mention; };
  const std::vector<Case> cases = {
      {"run " + scen + " --set system.links.0.mass=-1", "system.links.0.mass"},
      {"run " + scen + " --set system.links.0.colour=1", "system.links.0.colour: unknown key"},
      {"run " + scen + " --set simulation.step=\\\"fast\\\"", "simulation.step: expected a number"},
      {"run " + scen + " --set initial_state.joints=[1,2,3]", "initial_state.joints: expected 2 numbers"},
      {"run " + scen + " --set controller.torques=missing.csv", "missing.csv"},
      {"run " + scen + " --set reference.heading_deg=0", "leaves the reachable set at t = 0.3"},
      {"run /nonexistent.json", "/nonexistent.json"},
      {"run " + scen + " --bogus 1", "unknown option --bogus"},
      {"frobnicate", "unknown command"},
  };
  for (const auto& c : cases) {
    const fs::path out = freshDir("bad");
    const Result r = cli(c.args + " --out " + out.string());
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.mention), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  const fs::path bad_json = fs::temp_directory_path() / "spacearm_bad.json";
  std::ofstream(bad_json) << "{ \"schema\": \"spacearm.scenario/1\", ";
  const Result r = cli("run " + bad_json.string() + " --out /tmp/never");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("malformed JSON"), std::string::npos) << r.output;
  fs::remove(bad_json);
}

TEST(Cli, BadSolverDelayAndTimingExitTwoNamingTheKeyAndWriteNothing) {
  const std::string nmpc = source("resources/scenarios/paper_square.json");
  const std::string open_loop = source("resources/scenarios/paper_square_open_loop.json");
  struct Case { std::string args, mention; };
  const std::vector<Case> cases = {
      {"run " + nmpc + " --set controller.solver.method=newton", "controller.solver.method: expected one of"},
      {"run " + nmpc + " --set controller.solver.budget=cpu", "controller.solver.budget: expected one of"},
      {"run " + nmpc + " --set controller.solver.prediction=partial", "controller.solver.prediction: expected one of"},
      {"run " + nmpc + " --set controller.solver.hessian=exact", "controller.solver.hessian"},
      {"run " + nmpc + " --set controller.intervals=40", "simulation.control_period"},
      {"run " + nmpc + " --set controller.solver.budget=wall_clock --set controller.solver.max_time_ms=60",
       "controller.solver.max_time_ms"},
      {"run " + open_loop + " --set simulation.delay=0.0015", "simulation.delay: expected a whole multiple"},
      {"run " + open_loop + " --set simulation.delay=-0.001", "simulation.delay: expected a non-negative number"},
      {"run " + open_loop + " --set simulation.delay=later", "simulation.delay"},
  };
  for (const auto& c : cases) {
    const fs::path out = freshDir("bad_timing");
    const Result r = cli(c.args + " --out " + out.string());
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.mention), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
}

TEST(Cli, DelayIsSetFromTheCommandLineAndReportedInTheMetrics) {
  struct Case { std::string value; nlohmann::json written; double seconds; };
  for (const Case& c : {Case{"one_period", "one_period", 0.05}, Case{"0.004", 0.004, 0.004}}) {
    const fs::path out = freshDir("delay");
    const Result r = cli("run " + source("resources/scenarios/paper_square_open_loop.json") + " --out " + out.string() +
                         " --set simulation.duration=0.5 --set simulation.delay=" + c.value);
    ASSERT_EQ(r.status, 0) << r.output;
    const auto sc = nlohmann::json::parse(slurp(out / "scenario.json"));
    EXPECT_EQ(sc["simulation"]["delay"], c.written) << c.value;
    const auto m = nlohmann::json::parse(slurp(out / "metrics.json"));
    EXPECT_DOUBLE_EQ(m["delay_s"].get<double>(), c.seconds);
    EXPECT_DOUBLE_EQ(m["control_period_s"].get<double>(), 0.05);
    EXPECT_TRUE(m["controller_time_ms"].contains("preparation_median"));
    EXPECT_TRUE(m["controller_time_ms"].contains("feedback_median"));
    fs::remove_all(out);
  }
}

namespace {
/// The rows of a CSV file as cells, without the columns named in `skip`.
std::vector<std::vector<std::string>> csvWithout(const std::string& text, const std::vector<std::string>& skip) {
  std::istringstream in(text);
  std::vector<std::vector<std::string>> rows;
  std::vector<bool> keep;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells, kept;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    if (keep.empty())
      for (const auto& name : cells) keep.push_back(std::find(skip.begin(), skip.end(), name) == skip.end());
    for (size_t i = 0; i < cells.size(); ++i)
      if (i >= keep.size() || keep[i]) kept.push_back(cells[i]);
    rows.push_back(kept);
  }
  return rows;
}
}  // namespace

TEST(Cli, TwoRunsGiveTheSameTimeSeriesApartFromTheTimes) {
  // Nothing in a run depends on the machine but the measured controller times.
  std::vector<std::vector<std::vector<std::string>>> runs;
  for (int i = 0; i < 2; ++i) {
    const fs::path out = freshDir("repeat" + std::to_string(i));
    const Result r = cli("run " + source("resources/scenarios/paper_square.json") + " --out " + out.string() +
                         " --set 'controller={\"type\": \"msac\"}'");
    ASSERT_EQ(r.status, 0) << r.output;
    const std::string csv = slurp(out / "timeseries.csv");
    EXPECT_NE(csv.find(",ctrl_ms,ctrl_prep_ms,ctrl_feedback_ms,"), std::string::npos);
    runs.push_back(csvWithout(csv, {"ctrl_ms", "ctrl_prep_ms", "ctrl_feedback_ms"}));
    fs::remove_all(out);
  }
  ASSERT_EQ(runs[0].size(), 11001u);  // the header and 22 s at MSAC's 2 ms
  const auto& header = runs[0][0];
  EXPECT_NE(std::find(header.begin(), header.end(), "iterations"), header.end());
  EXPECT_EQ(std::find(header.begin(), header.end(), "ctrl_ms"), header.end());
  for (size_t k = 0; k < runs[0].size(); ++k) ASSERT_EQ(runs[0][k], runs[1][k]) << "row " << k;
}

TEST(Cli, ModelPrintsDynamicsPerStateRow) {
  const fs::path states = fs::temp_directory_path() / "spacearm_states.csv";
  std::ofstream(states) << "x_s,y_s,th_s,q1,q2,vx_s,vy_s,w_s,dq1,dq2,u1,u2\n"
                        << "0,0,0,0.4,-0.2,0,0,0,0,0,1,0\n"
                        << "0.1,0.2,0.3,0.5,0.6,0.01,0.02,0.03,0.4,-0.5,0.5,-1\n";
  const Result r = cli("model " + source("resources/scenarios/paper_square_open_loop.json") + " --states " + states.string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::istringstream in(r.output);
  std::string header, row1;
  std::getline(in, header);
  std::getline(in, row1);
  EXPECT_NE(header.find("qacc_1"), std::string::npos);
  EXPECT_NE(header.find("bias_5"), std::string::npos);
  EXPECT_NE(header.find("M_5_5"), std::string::npos);
  EXPECT_NE(header.find(",x_ee,y_ee,px,py,Lz"), std::string::npos);
  // At rest, momenta are zero and the end effector is the paper's (1.486, 0.360).
  std::vector<double> v;
  std::stringstream ss(row1);
  std::string cell;
  while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
  ASSERT_EQ(v.size(), 12u + 5 + 5 + 25 + 5 + 3 * 2);
  const std::vector<std::string> names = [&] {
    std::vector<std::string> out;
    std::stringstream hs(header);
    while (std::getline(hs, cell, ',')) out.push_back(cell);
    return out;
  }();
  ASSERT_EQ(names.size(), v.size());
  auto at = [&](const std::string& name) {
    const auto it = std::find(names.begin(), names.end(), name);
    EXPECT_NE(it, names.end()) << name;
    return it == names.end() ? NAN : v[it - names.begin()];
  };
  EXPECT_NEAR(at("x_ee"), 1.486, 5e-4);
  EXPECT_NEAR(at("y_ee"), 0.360, 1e-3);
  EXPECT_NEAR(at("Lz"), 0.0, 1e-12);
  // The generalized Jacobian, rows x, y (linear) and z (angular): the spatial model's rows
  // x, y and ω_z for the same arm with its axes normal to the plane (an independent
  // computation, from the spatial mass matrix's blocks).
  const nlohmann::json planar = nlohmann::json::parse(slurp(source("resources/scenarios/paper_square_open_loop.json")));
  const nlohmann::json& ps = planar["system"];
  const double Is = ps["satellite"]["inertia"];
  nlohmann::json links = nlohmann::json::array();
  nlohmann::json origin = {ps["satellite"]["mount"][0], ps["satellite"]["mount"][1], 0};
  for (const auto& L : ps["links"]) {
    const double I = L["inertia"];
    links.push_back({{"joint_origin", origin}, {"joint_axis", {0, 0, 1}}, {"mass", L["mass"]},
                     {"com", {L["com"], 0, 0}}, {"inertia", {0.7 * I, 0.9 * I, I, 0, 0, 0}}});
    origin = {L["length"], 0, 0};
  }
  const nlohmann::json spatial = {
      {"schema", "spacearm.scenario/1"},
      {"system",
       {{"dimension", "spatial"},
        {"satellite", {{"mass", ps["satellite"]["mass"]}, {"inertia", {0.3, 0.25, Is, 0, 0, 0}}}},
        {"links", links},
        {"ee", origin}}}};
  const fs::path spatial_file = fs::temp_directory_path() / ("spacearm_planar_as_spatial_" + std::to_string(::getpid()) + ".json");
  std::ofstream(spatial_file) << spatial.dump();
  // Row 1 of the planar states, as a spatial state (a yaw of 0).
  std::ofstream(states) << "0,0,0,1,0,0,0,0.4,-0.2,0,0,0,0,0,0,0,0,1,0\n";
  const Result rs = cli("model " + spatial_file.string() + " --states " + states.string());
  ASSERT_EQ(rs.status, 0) << rs.output;
  std::istringstream sin(rs.output);
  std::string sheader, srow;
  std::getline(sin, sheader);
  std::getline(sin, srow);
  std::map<std::string, double> sp;
  {
    std::stringstream hs(sheader), vs(srow);
    std::string name, value;
    while (std::getline(hs, name, ',') && std::getline(vs, value, ',')) sp[name] = std::stod(value);
  }
  const int spatial_row[3] = {1, 2, 6};  // x, y linear; z angular
  for (int r = 0; r < 3; ++r)
    for (int c = 1; c <= 2; ++c) {
      const double expected = sp.at("Jstar_" + std::to_string(spatial_row[r]) + "_" + std::to_string(c));
      EXPECT_NEAR(at("Jstar_" + std::to_string(r + 1) + "_" + std::to_string(c)), expected, 1e-9 * (1 + std::abs(expected)))
          << "row " << r + 1 << ", joint " << c;
    }
  fs::remove(spatial_file);
  std::ofstream(states) << "1,2,3\n";
  EXPECT_EQ(cli("model " + source("resources/scenarios/paper_square_open_loop.json") + " --states " + states.string()).status, 2);
  fs::remove(states);
}

#ifdef SPACEARM_HAVE_RENDER
TEST(Cli, SnapshotWritesAPngWithoutADisplay) {
  const fs::path png = fs::temp_directory_path() / ("spacearm_snap_" + std::to_string(::getpid()) + ".png");
  const Result r = cli("snapshot " + source("resources/scenarios/paper_square_open_loop.json") + " --out " + png.string() +
                       " --t 1.0 --size 320x200");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string bytes = slurp(png);
  ASSERT_GT(bytes.size(), 100u);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
  fs::remove(png);
}

TEST(Cli, SnapshotAndReportRefuseBadInputAndWriteNothing) {
  const std::string scen = source("resources/scenarios/paper_square_open_loop.json");
  const fs::path png = fs::temp_directory_path() / ("spacearm_bad_" + std::to_string(::getpid()) + ".png");
  for (const std::string size : {"0x100", "100", "axb", "100000x10"}) {
    const Result r = cli("snapshot " + scen + " --out " + png.string() + " --size " + size);
    EXPECT_EQ(r.status, 2) << size << "\n" << r.output;
    EXPECT_NE(r.output.find(size), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(png));
  }
  EXPECT_EQ(cli("snapshot " + scen + " --out " + png.string() + " --t soon").status, 2);
  const Result r = cli("report " + scen + " --out /proc/spacearm_report");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("/proc/spacearm_report"), std::string::npos) << r.output;
}

TEST(Cli, ReportComparesControllersIntoHtmlAndPdf) {
  const fs::path out = freshDir("report");
  const Result r = cli("report " + source("resources/scenarios/paper_square.json") + " --out " + out.string() +
                       " --controllers nmpc,msac:dynamic_inverse --set simulation.duration=2 --set reference.side_duration=1 --set reference.hold=0"
                       " --findings --evaluations 4 --jobs 2");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(out / "report.html"));
  const std::string pdf = slurp(out / "report.pdf");
  EXPECT_EQ(pdf.substr(0, 5), "%PDF-");
  EXPECT_TRUE(fs::exists(out / "compare.md"));
  EXPECT_TRUE(fs::exists(out / "nmpc" / "timeseries.csv"));
  EXPECT_TRUE(fs::exists(out / "msac_dynamic_inverse" / "metrics.json"));
  // The report names the runs as the studio does.
  const std::string html = slurp(out / "report.html");
  EXPECT_NE(html.find("MSAC J_Dyn⁻¹"), std::string::npos);
  EXPECT_NE(html.find("NMPC RTI"), std::string::npos);
  // A square is run the other way round too, and --findings adds the paper's claims.
  EXPECT_NE(html.find("The other admissible square"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "other_square" / "msac_dynamic_inverse" / "metrics.json"));
  const std::string other = slurp(out / "other_square" / "nmpc" / "scenario.json");
  EXPECT_NE(other.find("\"cw\""), std::string::npos) << other;
  EXPECT_NE(html.find("The paper's findings, checked"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "findings.md"));
  fs::remove_all(out);
}
#endif

TEST(Cli, PlanRefusesWhatItCannotPlan) {
  const fs::path out = freshDir("plan");
  Result r = cli("plan " + source("resources/scenarios/plan_around_panel.json") + " --out " + out.string() +
                 " --set reference.planner.target.ee=[3,0]");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("reach"), std::string::npos) << r.output;
  r = cli("plan " + source("resources/scenarios/paper_square.json") + " --out " + out.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("reference.type"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, PlanWritesItsComparisonWithAStraightLine) {
  // The panel scenario, shortened so that the plan takes about a second.
  const fs::path out = freshDir("plan_comparison");
  const Result r = cli("plan " + source("resources/scenarios/plan_around_panel.json") + " --out " + out.string() +
                       " --set reference.planner.duration=3 --set reference.planner.intervals=10 --set simulation.duration=4");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(out / "plan.csv"));
  EXPECT_TRUE(fs::exists(out / "plan.json"));
  const std::string md = slurp(out / "comparison.md");
  for (const char* label : {"| plan's own torques (open loop, the free path) |", "| plan tracked by NMPC", "| straight line tracked by NMPC"})
    EXPECT_NE(md.find(label), std::string::npos) << label << "\n" << md;
  EXPECT_NE(md.find("the plan costs"), std::string::npos) << md;
  EXPECT_NE(md.find("keep-out zones"), std::string::npos) << md;
  // The table is printed after the plan's own summary.
  EXPECT_LT(r.output.find("plan in "), r.output.find("| straight line tracked by NMPC")) << r.output;
  fs::remove_all(out);
}

TEST(Cli, SweepRunsIpoptPointsOnTwoThreadsAndMarksAnInvalidPoint) {
  // Ipopt (with MUMPS, which is not thread-safe) on two threads, and a point whose shooting
  // interval is shorter than the control period: the sweep finishes, the point is marked.
  const fs::path out = freshDir("sweep");
  const Result r = cli("sweep " + source("resources/scenarios/paper_square.json") + " --out " + out.string() +
                       " --set controller.solver.method=ipopt --set simulation.duration=3 --jobs 2" +
                       " --grid controller.intervals=10,20 --grid controller.horizon=0.5,1,2");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("5 of 6 points ran"), std::string::npos) << r.output;
  std::istringstream csv(slurp(out / "sweep.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line.rfind("controller,point,controller.intervals,controller.horizon,status,reason,rms_error_mm", 0), 0u) << line;
  int ok = 0, invalid = 0, rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
    if (line.find(",ok,") != std::string::npos) ++ok;
    if (line.find(",20,0.5,invalid,") != std::string::npos) {
      ++invalid;
      EXPECT_NE(line.find("simulation.control_period"), std::string::npos) << line;
    }
  }
  EXPECT_EQ(rows, 6);
  EXPECT_EQ(ok, 5);
  EXPECT_EQ(invalid, 1);
  for (int i = 0; i < 6; ++i)
    EXPECT_EQ(fs::exists(out / ("point_" + std::to_string(i)) / "metrics.json"), i != 3) << i;
  fs::remove_all(out);
}

TEST(Cli, MonteCarloRunsEveryDrawUnderEachControllerReproducibly) {
  const fs::path a = freshDir("mc_a"), b = freshDir("mc_b");
  const std::string args = "montecarlo " + source("resources/scenarios/paper_square_montecarlo.json") +
                           " --runs 6 --seed 5 --jobs 2 --controllers nmpc,msac:dynamic_inverse --set simulation.duration=2";
  const Result r = cli(args + " --out " + a.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("12 of 12 runs completed"), std::string::npos) << r.output;
  ASSERT_EQ(cli(args + " --out " + b.string()).status, 0);
  // The same draws and metrics, apart from the timing columns.
  const auto ta = untimedTable(slurp(a / "montecarlo.csv"));
  EXPECT_EQ(ta.size(), 13u);
  EXPECT_EQ(ta, untimedTable(slurp(b / "montecarlo.csv")));
  EXPECT_EQ(ta[0][1], "run");
  const auto summary = nlohmann::json::parse(slurp(a / "montecarlo.json"));
  EXPECT_EQ(summary["nmpc"]["runs"].get<int>(), 6);
  EXPECT_EQ(summary["msac:dynamic_inverse"]["runs"].get<int>(), 6);
  const auto& rms = summary["nmpc"]["metrics"]["rms_error_mm"];
  EXPECT_LE(rms["p5"].get<double>(), rms["p50"].get<double>());
  EXPECT_LE(rms["p50"].get<double>(), rms["p95"].get<double>());
  EXPECT_LE(rms["p95"].get<double>(), rms["max"].get<double>());
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(Cli, MonteCarloRefusesBadInputAndWritesNothing) {
  const fs::path out = freshDir("mc_bad");
  const std::string mc = source("resources/scenarios/paper_square_montecarlo.json");
  const std::pair<std::string, std::string> bad[] = {
      {"montecarlo " + mc + " --runs 0", "--runs"},
      {"montecarlo " + source("resources/scenarios/paper_square.json"), "uncertainty"},
      {"montecarlo " + mc + " --set uncertainty.parameters.0.key=plant.links.9.mass", "uncertainty.parameters.0.key"},
      {"montecarlo " + mc + " --set uncertainty.parameters.1.distribution=normal --set uncertainty.parameters.1.std=-1",
       "uncertainty.parameters.1"}};
  for (const auto& [args, named] : bad) {
    const Result r = cli(args + " --out " + out.string());
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(named), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
}

TEST(Cli, SweepResumeKeepsCompletePointsAndRerunsTheOthers) {
  const fs::path out = freshDir("resume");
  const std::string args = "sweep " + source("resources/scenarios/paper_square.json") + " --out " + out.string() +
                           " --set simulation.duration=2 --jobs 2 --grid controller.horizon=0.5,1 --grid controller.intervals=5,10";
  ASSERT_EQ(cli(args).status, 0);
  const std::string first = slurp(out / "sweep.csv");
  const auto kept = fs::last_write_time(out / "point_0" / "timeseries.csv");
  // A run killed before its last file, and one whose metrics were cut short.
  fs::remove(out / "point_1" / "scenario.json");
  { std::ofstream(out / "point_2" / "metrics.json") << "{\"rms_error_m\": 1"; }
  const Result r = cli(args + " --resume");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("2 points taken from the earlier results"), std::string::npos) << r.output;
  EXPECT_EQ(fs::last_write_time(out / "point_0" / "timeseries.csv"), kept);
  EXPECT_TRUE(fs::exists(out / "point_1" / "scenario.json"));
  // The table is the first one but for the re-run points' timing columns.
  std::istringstream a(first), b(slurp(out / "sweep.csv"));
  std::string la, lb;
  while (std::getline(a, la) && std::getline(b, lb)) {
    // controller, the two keys, status, reason and the error columns: identical.
    auto head = [](const std::string& l) {
      std::string h;
      int commas = 0;
      for (char c : l) {
        if (c == ',' && ++commas == 10) break;
        h += c;
      }
      return h;
    };
    EXPECT_EQ(head(la), head(lb));
  }
  fs::remove_all(out);
}

TEST(Cli, ARunKilledAtAnyMomentLeavesNoResultOrACompleteOne) {
  // SIGKILL at 20 moments spread over a run of about half a second: every result file is
  // absent or whole, never cut short under its final name.
  const std::string scenario = source("resources/scenarios/paper_square.json");
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> delay_us(0, 700000);
  int complete = 0, absent = 0;
  for (int k = 0; k < 20; ++k) {
    const fs::path out = freshDir("kill_" + std::to_string(k));
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const int devnull = ::open("/dev/null", O_WRONLY);
      ::dup2(devnull, 1);
      ::dup2(devnull, 2);
      ::execl(SPACEARM_CLI, SPACEARM_CLI, "run", scenario.c_str(), "--out", out.c_str(), "--set",
              "simulation.control_period=0.002", "--set", "controller.intervals=40", "--set", "simulation.duration=10",
              static_cast<char*>(nullptr));
      ::_exit(127);
    }
    ::usleep(static_cast<useconds_t>(delay_us(rng)));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    const fs::path ts = out / "timeseries.csv", metrics = out / "metrics.json", sc = out / "scenario.json";
    if (fs::exists(metrics)) {
      const auto m = nlohmann::json::parse(slurp(metrics));  // throws if cut short
      EXPECT_TRUE(m.at("completed").get<bool>());
      EXPECT_EQ(m.at("control_steps").get<int>(), 5000);
    }
    if (fs::exists(sc)) {
      EXPECT_NO_THROW(nlohmann::json::parse(slurp(sc)));
    }
    if (fs::exists(ts)) {
      const std::string csv = slurp(ts);
      EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5001) << k;  // header and every instant
      EXPECT_EQ(csv.back(), '\n');
    }
    const bool all = fs::exists(ts) && fs::exists(metrics) && fs::exists(sc);
    complete += all;
    absent += !fs::exists(ts) && !fs::exists(metrics) && !fs::exists(sc);
    fs::remove_all(out);
  }
  std::cout << "[ kill    ] 20 runs killed: " << absent << " left nothing, " << complete << " complete results\n";
  EXPECT_GT(absent, 0);  // some kills landed before the results were written
}


TEST(Cli, ShardsOfASweepAndOfAMonteCarloStudyMergeIntoTheWholeStudy) {
  const fs::path whole = freshDir("shard_whole"), merged = freshDir("shard_merged");
  const std::string sweep = "sweep " + source("resources/scenarios/paper_square.json") +
                            " --set simulation.duration=2 --jobs 2 --grid controller.horizon=0.5,1,2 --grid "
                            "controller.intervals=5,10";
  ASSERT_EQ(cli(sweep + " --out " + whole.string()).status, 0);
  std::string parts;
  for (int k = 1; k <= 3; ++k) {
    const fs::path part = freshDir("shard_part" + std::to_string(k));
    const Result r = cli(sweep + " --shard " + std::to_string(k) + "/3 --out " + part.string());
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find("2 of 2 points ran (shard " + std::to_string(k) + "/3 of 6)"), std::string::npos) << r.output;
    parts += " " + part.string();
  }
  Result m = cli("merge" + parts + " --out " + merged.string());
  ASSERT_EQ(m.status, 0) << m.output;
  EXPECT_EQ(untimedTable(slurp(merged / "sweep.csv")), untimedTable(slurp(whole / "sweep.csv")));
  for (int i = 0; i < 6; ++i)
    EXPECT_EQ(slurp(merged / ("point_" + std::to_string(i)) / "scenario.json"),
              slurp(whole / ("point_" + std::to_string(i)) / "scenario.json"));
  // A shard merged twice (a copy of it, or the same folder again) is refused.
  const fs::path copy = freshDir("shard_copy");
  fs::copy(parts.substr(1, parts.find(' ', 1) - 1), copy, fs::copy_options::recursive);
  const fs::path refused = freshDir("merge_refused");
  const Result twice = cli("merge" + parts + " " + copy.string() + " --out " + refused.string());
  EXPECT_EQ(twice.status, 2) << twice.output;
  EXPECT_NE(twice.output.find("is also in"), std::string::npos) << twice.output;
  EXPECT_FALSE(fs::exists(refused));
  const Result again = cli("merge" + parts + parts.substr(0, parts.find(' ', 1)) + " --out " + refused.string());
  EXPECT_EQ(again.status, 2) << again.output;
  EXPECT_NE(again.output.find("listed twice"), std::string::npos) << again.output;
  EXPECT_FALSE(fs::exists(refused));

  const fs::path mc_whole = freshDir("mc_whole"), mc_merged = freshDir("mc_merged");
  const std::string mc = "montecarlo " + source("resources/scenarios/paper_square_montecarlo.json") +
                         " --runs 7 --jobs 2 --controllers nmpc,msac:dynamic_inverse --set simulation.duration=2";
  ASSERT_EQ(cli(mc + " --out " + mc_whole.string()).status, 0);
  std::string mc_parts;
  for (int k = 1; k <= 4; ++k) {
    const fs::path part = freshDir("mc_part" + std::to_string(k));
    ASSERT_EQ(cli(mc + " --shard " + std::to_string(k) + "/4 --out " + part.string()).status, 0);
    mc_parts += " " + part.string();
  }
  m = cli("merge" + mc_parts + " --out " + mc_merged.string());
  ASSERT_EQ(m.status, 0) << m.output;
  EXPECT_EQ(untimedTable(slurp(mc_merged / "montecarlo.csv")), untimedTable(slurp(mc_whole / "montecarlo.csv")));
  // The percentiles too, every digit, but for the timing metrics.
  auto a = nlohmann::json::parse(slurp(mc_whole / "montecarlo.json")), b = nlohmann::json::parse(slurp(mc_merged / "montecarlo.json"));
  for (auto* j : {&a, &b})
    for (auto& [label, entry] : j->items())
      for (const char* timing : {"ctrl_median_ms", "ctrl_p95_ms", "ctrl_max_ms", "real_time_factor"})
        entry["metrics"].erase(timing);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a["nmpc"]["runs"].get<int>(), 7);
#ifdef SPACEARM_HAVE_RENDER
  // Both the study and the merged one have a report naming the nominal scenario.
  for (const fs::path& d : {mc_whole, mc_merged}) {
    const std::string html = slurp(d / "report.html");
    EXPECT_NE(html.find("Monte Carlo study \xE2\x80\x94 paper_square_montecarlo"), std::string::npos) << d;
    EXPECT_NE(html.find("7 runs per controller"), std::string::npos) << d;
    EXPECT_TRUE(fs::exists(d / "report.pdf")) << d;
  }
#endif
}

TEST(Cli, BadShardsAreRefusedByName) {
  const fs::path out = freshDir("bad_shard");
  for (const std::string spec : {"5/4", "0/3", "2/", "/2", "a/b", "1/0"}) {
    const Result r = cli("sweep " + source("resources/scenarios/paper_square.json") + " --grid controller.horizon=1,2" +
                         " --shard " + spec + " --out " + out.string());
    EXPECT_EQ(r.status, 2) << spec << ": " << r.output;
    EXPECT_NE(r.output.find("--shard"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out));
  }
}

TEST(Cli, ASweepPointThatFaultsIsMarkedFailedAndTheOthersRun) {
  // The point whose last link has neither mass nor inertia stops at once (the plant's mass
  // matrix is singular): marked failed with the reason; the study goes on and exits 0.
  const fs::path out = freshDir("sweep_fault");
  const Result r = cli("sweep " + source("resources/scenarios/paper_square_plant_30pc.json") + " --out " + out.string() +
                       " --set simulation.duration=1 --jobs 2 --grid plant.links.1.mass=1.95,1e-300" +
                       " --grid plant.links.1.inertia=0.0637,1e-300");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("3 of 4 points ran"), std::string::npos) << r.output;
  const auto table = untimedTable(slurp(out / "sweep.csv"));
  ASSERT_EQ(table.size(), 5u);
  const auto& header = table[0];
  const size_t status = std::find(header.begin(), header.end(), "status") - header.begin();
  ASSERT_LT(status, header.size());
  for (size_t i = 1; i < table.size(); ++i) EXPECT_EQ(table[i][status], i == 4 ? "failed" : "ok") << i;
  EXPECT_NE(table[4][status + 1].find("mass matrix is singular"), std::string::npos) << table[4][status + 1];
  fs::remove_all(out);
}

TEST(Cli, ARunStoppedOnANumericalFaultExitsThreeAndWritesWhatItComputed) {
  const fs::path out = freshDir("fault");
  const Result r = cli("run " + source("resources/scenarios/paper_square_open_loop.json") + " --out " + out.string() +
                       " --set 'plant={\"links\":[{\"mass\":4.5,\"inertia\":1e-300,\"length\":0.62,\"com\":0},"
                       "{\"mass\":1e-300,\"inertia\":1e-300,\"length\":0.6,\"com\":0.3}]}'");
  EXPECT_EQ(r.status, 3) << r.output;
  EXPECT_NE(r.output.find("the run stopped: t = 0 s"), std::string::npos) << r.output;
  const auto m = nlohmann::json::parse(slurp(out / "metrics.json"));
  EXPECT_FALSE(m["completed"].get<bool>());
  EXPECT_NE(m["fault"].get<std::string>().find("mass matrix is singular"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "timeseries.csv"));
  fs::remove_all(out);
}
