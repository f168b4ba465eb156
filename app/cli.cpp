// spacearm-cli: the usage, the options every command shares and the dispatch to the commands.
#include "cli.hpp"
#include "cli_commands.hpp"

#include <spacearm/parameters.hpp>
#include <spacearm/planner.hpp>

#include <cstdlib>
#include <iostream>
#include <thread>

namespace spacearm::cli {

namespace {

const char* kUsage = R"(spacearm-cli — headless runs of spacearm scenarios

usage:
  spacearm-cli run SCENARIO --out DIR [--set key.path=value]...
  spacearm-cli compare SCENARIO --out DIR [--controllers nmpc,msac:dynamic_inverse,...] [--set ...]
  spacearm-cli sweep SCENARIO --out DIR --grid key.path=v1,v2,... [--grid ...] [--jobs N] [--resume] [--shard K/N] [--set ...]
  spacearm-cli montecarlo SCENARIO --out DIR [--runs N] [--seed S] [--controllers ...] [--jobs N] [--shard K/N] [--set ...]
  spacearm-cli tune SCENARIO --out DIR [--objective rms_error|corner_error|late_error] [--constraint peak_torque<=X]
                [--vary key.path=LOW:HIGH[:linear]]... [--evaluations N] [--grid-points N] [--controllers ...]
                [--jobs N] [--set ...]
  spacearm-cli findings SCENARIO --out DIR [--msac geometric_transpose,dynamic_inverse] [--evaluations N] [--jobs N]
                [--set ...]
  spacearm-cli merge DIR... --out DIR
  spacearm-cli plan SCENARIO --out DIR [--set key.path=value]...
  spacearm-cli model SCENARIO --states FILE [--set key.path=value]...
)"
#ifdef SPACEARM_HAVE_RENDER
R"(  spacearm-cli snapshot SCENARIO --out FILE.png [--t TIME] [--size WxH] [--view AZ,EL[,DIST]] [--set ...]
  spacearm-cli report SCENARIO --out DIR [--controllers nmpc,msac:dynamic_inverse,...] [--findings [--evaluations N] [--jobs N]]
                [--set ...]
)"
#endif
R"(  spacearm-cli schema
  spacearm-cli help

run     simulates the scenario and writes DIR/timeseries.csv, DIR/metrics.json, DIR/scenario.json
compare runs the same plant and reference under each controller (default: nmpc and the four
        MSAC variants), each into DIR/<controller>/, and tabulates them in DIR/compare.csv and .md
sweep   runs every combination of the --grid values on all cores into DIR/sweep.csv and .md;
        --resume keeps the points whose complete results are already in DIR
snapshot renders the scene (OSMesa, no display needed) at TIME, or at the start, to a PNG; a
        spatial scene in 3-D, seen from azimuth AZ and elevation EL (degrees) at DIST metres
        (default 35,25 and a distance that fits the scene)
report  runs the scenario (or compares the controllers) and writes DIR/report.html and DIR/report.pdf;
        a square is run the other way round too (DIR/other_square/), and --findings adds
        the paper's findings checked as `findings` does
montecarlo draws the scenario's "uncertainty" section N times (each run its own draw and
        noise seed) under each controller: DIR/montecarlo.csv (one row per run: drawn values,
        metrics) and DIR/montecarlo.json (p5, p50, p95 and max of every metric)
tune    finds the values of --vary parameters (default: MSAC's kp0 and kd0, NMPC's end-effector
        position and velocity weights, each from a tenth to ten times the scenario's) that
        minimise the objective within the torque bound, per controller: a grid, then
        Nelder-Mead, at most --evaluations runs (40; the grid has --grid-points per parameter,
        5 for one or two parameters, else 3); every run in DIR/<controller>/eval_NNN,
        DIR/<controller>/tune.csv and best.json, the summary in DIR/tune.md
findings checks the paper's findings on the scenario: as given, with each MSAC variant tuned to
        NMPC's peak torque and within the torque limit, and with both controllers at MSAC's rate
        and a one-period delay; DIR/findings.md and .csv say where each claim holds, every run
        in DIR/<condition>/<controller>/
--shard K/N runs the K-th of N parts of a sweep or a Monte Carlo study (points or runs i
        with i mod N = K-1); merge puts the parts' folders back together into one study
plan    runs the optimal planner of a "planned" reference into DIR/plan.csv and DIR/plan.json, and
        in DIR/comparison.md compares the plan with a straight line, both tracked by the scenario's controller
model   for each row x_s,y_s,th_s,q1..qn,vx_s,vy_s,w_s,dq1..dqn,u1..un of FILE prints the
        accelerations, bias forces C(q,q̇)q̇, mass matrix, end effector and momenta; for a
        spatial scenario the rows are x,y,z,qw,qx,qy,qz,q1..qn,vx,vy,vz,wx,wy,wz,dq1..dqn,
        u1..un (w in the body frame) and the generalized Jacobian J* is printed too
schema  prints the reference of the scenario's declared parameters (docs/scenario.md)
--set   overrides a scenario value, e.g. --set controller.horizon=2 --set system.links.1.mass=2

exit status: 0 success, 2 bad input (the message names the problem), 3 a run stopped on a
numerical fault (its results up to then are written), 1 internal failure
)";

}  // namespace

int jobsOption(const Args& a) {
  if (!a.options.count("jobs")) return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int jobs = std::atoi(a.options.at("jobs").c_str());
  if (jobs < 1) throw InputError("--jobs: expected a positive integer, got " + a.options.at("jobs"));
  return jobs;
}

void countOption(const Args& a, const char* key, int& into, int least) {
  if (!a.options.count(key)) return;
  char* end = nullptr;
  const long v = std::strtol(a.options.at(key).c_str(), &end, 10);
  if (a.options.at(key).empty() || *end || v < least || v > 10000)
    throw InputError(std::string("--") + key + ": expected a whole number from " + std::to_string(least) + " to 10000");
  into = static_cast<int>(v);
}

std::vector<ControllerChoice> controllerChoices(const Args& a, const std::vector<ControllerChoice>& fallback) {
  return a.options.count("controllers") ? parseControllerList(a.options.at("controllers")) : fallback;
}

int main(int argc, char** argv) {
  registerPlanner();  // "planned" references for every command
  try {
    const std::string cmd = argc > 1 ? argv[1] : "";
    if (cmd == "run") return cmdRun(argc, argv);
    if (cmd == "model") return cmdModel(argc, argv);
    if (cmd == "compare") return cmdCompare(argc, argv);
    if (cmd == "sweep") return cmdSweep(argc, argv);
    if (cmd == "montecarlo") return cmdMonteCarlo(argc, argv);
    if (cmd == "tune") return cmdTune(argc, argv);
    if (cmd == "merge") return cmdMerge(argc, argv);
    if (cmd == "plan") return cmdPlan(argc, argv);
    if (cmd == "findings") return cmdFindings(argc, argv);
#ifdef SPACEARM_HAVE_RENDER
    if (cmd == "snapshot") return cmdSnapshot(argc, argv);
    if (cmd == "report") return cmdReport(argc, argv);
#endif
    if (cmd == "schema") {
      if (argc > 2) throw InputError(std::string("schema: unexpected argument '") + argv[2] + "'");
      std::cout << parametersMarkdown();
      return 0;
    }
    if (cmd == "help" || cmd == "--help" || cmd == "-h") {
      std::cout << kUsage;
      return 0;
    }
    std::cerr << "spacearm-cli: " << (cmd.empty() ? "missing command" : "unknown command '" + cmd + "'") << "\n\n" << kUsage;
    return 2;
  } catch (const InputError& e) {
    std::cerr << "spacearm-cli: error: " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "spacearm-cli: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "spacearm-cli: internal error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace spacearm::cli
