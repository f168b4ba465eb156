#include "cli.hpp"

#include <spacearm/csv.hpp>
#include <spacearm/dynamics.hpp>
#include <spacearm/files.hpp>
#include <spacearm/findings.hpp>
#include <spacearm/parameters.hpp>
#include <spacearm/planner.hpp>
#include <spacearm/tune.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/simulation.hpp>
#include <spacearm/spatial_simulation.hpp>
#include <spacearm/spatial.hpp>
#include <spacearm/study.hpp>
#ifdef SPACEARM_HAVE_RENDER
#include <spacearm/render/report.hpp>
#endif

#include <charconv>
#include <cmath>

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <functional>
#include <map>
#include <optional>
#include <sstream>
#include <unistd.h>

namespace spacearm::cli {

namespace fs = std::filesystem;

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

/// Parsed command line: a subcommand, positionals and --options (repeatable --set).
struct Args {
  std::string command;
  std::vector<std::string> positional;
  std::map<std::string, std::string> options;
  std::vector<std::string> sets;

  static Args parse(int argc, char** argv, const std::vector<std::string>& valued, const std::vector<std::string>& flags) {
    Args a;
    if (argc < 2) throw InputError("missing command (try: spacearm-cli help)");
    a.command = argv[1];
    for (int i = 2; i < argc; ++i) {
      std::string s = argv[i];
      if (s.rfind("--", 0) == 0) {
        std::string key = s.substr(2), value;
        const auto eq = key.find('=');
        const bool inline_value = eq != std::string::npos;
        if (inline_value) { value = key.substr(eq + 1); key = key.substr(0, eq); }
        if (std::find(flags.begin(), flags.end(), key) != flags.end()) {
          a.options[key] = "1";
          continue;
        }
        if (std::find(valued.begin(), valued.end(), key) == valued.end())
          throw InputError("unknown option --" + key + " for '" + a.command + "'");
        if (!inline_value) {
          if (i + 1 >= argc) throw InputError("--" + key + " needs a value");
          value = argv[++i];
        }
        if (key == "set") a.sets.push_back(value);
        else a.options[key] = value;
      } else {
        a.positional.push_back(s);
      }
    }
    return a;
  }
  std::string need(const std::string& key) const {
    auto it = options.find(key);
    if (it == options.end() || it->second.empty()) throw InputError("missing --" + key);
    return it->second;
  }
  std::string scenarioPath() const {
    if (positional.size() != 1) throw InputError("expected one SCENARIO file, got " + std::to_string(positional.size()));
    return positional[0];
  }
};

/// Progress on stderr, only when it is a terminal.
class Progress {
 public:
  explicit Progress(std::string label) : label_(std::move(label)), tty_(::isatty(2)) {}
  void update(int done, int total) {
    if (!tty_ || total <= 0 || (done != total && done % 20 != 0)) return;
    std::fprintf(stderr, "\r%s %3d%% (%d/%d)", label_.c_str(), 100 * done / total, done, total);
    if (done == total) std::fprintf(stderr, "\n");
  }

 private:
  std::string label_;
  bool tty_;
};

/// The run's summary; a spatial run's base drift has three coordinates.
void printMetrics(const Metrics& m, std::ostream& os, bool spatial = false) {
  os << std::setprecision(4);
  os << "rms error        " << m.rms_error_m * 1e3 << " mm\n";
  os << "max error        " << m.max_error_m * 1e3 << " mm\n";
  os << "max |u|          ";
  for (int i = 0; i < m.max_abs_torque_Nm.size(); ++i) os << (i ? ", " : "") << m.max_abs_torque_Nm[i];
  os << " N m\n";
  os << "effort           " << m.effort << " N^2 m^2 s\n";
  os << "max torque rate  " << m.max_torque_rate << " N m/s\n";
  os << "base drift       " << m.base_drift_position.x() << ", " << m.base_drift_position.y();
  if (spatial) os << ", " << m.base_drift_position.z();
  os << " m, " << m.base_drift_attitude << " rad\n";
  os << "momentum drift   " << m.linear_momentum_drift << " N s linear, " << m.angular_momentum_drift << " N m s angular\n";
  os << "controller time  median " << m.ctrl_median_ms << " ms, p95 " << m.ctrl_p95_ms << " ms, max " << m.ctrl_max_ms << " ms\n";
  os << "wall time        " << m.wall_time_s << " s (real-time factor " << m.real_time_factor << ")\n";
  if (m.failures) os << "failed steps     " << m.failures << " of " << m.steps << "\n";
}

/// Refuses, before a long run, an output folder that could not be created or written
/// (checked on its nearest existing ancestor; nothing is created here).
void checkOutputDir(const std::string& dir) {
  fs::path p = fs::absolute(dir);
  while (!p.empty() && !fs::exists(p)) p = p.parent_path();
  if (p.empty() || !fs::is_directory(p) || ::access(p.c_str(), W_OK) != 0)
    throw InputError(dir + ": cannot write the results there (" + (p.empty() ? std::string("no such place") : p.string() + " is not a writable folder") + ")");
}

/// Runs a simulation to its end with a progress line; warnings go to stderr.
void runSimulation(Simulation& sim, const std::string& label) {
  for (const auto& w : sim.warnings()) std::cerr << "warning: " << w << "\n";
  Progress progress(label);
  const int total = sim.totalSteps();
  int done = 0;
  sim.run(nullptr, [&](const Sample&) { progress.update(++done, total); });
}

/// A spatial scenario's run: the same output files and summary as a planar one.
int runSpatial(const Scenario& s, const std::string& out) {
  SpatialSimulation sim(s);
  checkOutputDir(out);
  for (const auto& w : sim.warnings()) std::cerr << "warning: " << w << "\n";
  Progress progress(s.name);
  int done = 0;
  sim.run(nullptr, [&](const SpatialSample&) { progress.update(++done, sim.totalSteps()); });
  writeSpatialResults(out, sim);
  std::cout << s.name << " (" << sim.controller().name() << ", spatial)\n";
  printMetrics(sim.metrics(), std::cout, true);
  std::cout << "results in " << out << "\n";
  if (!sim.fault().empty()) {
    std::cerr << "spacearm-cli: the run stopped: " << sim.fault() << "\n";
    return 3;
  }
  return 0;
}

int cmdRun(int argc, char** argv) {
  const Args a = Args::parse(argc, argv, {"out", "set"}, {});
  const std::string out = a.need("out");
  Scenario s = loadScenario(a.scenarioPath(), a.sets);
  if (s.spatial) return runSpatial(s, out);
  Simulation sim(s);
  checkOutputDir(out);
  runSimulation(sim, s.name);
  const SimulationResult run = sim.result();
  writeResults(out, run);
  std::cout << s.name << " (" << run.controllerName() << ")\n";
  printMetrics(run.metrics(), std::cout);
  std::cout << "results in " << out << "\n";
  if (!run.fault().empty()) {
    std::cerr << "spacearm-cli: the run stopped: " << run.fault() << "\n";
    return 3;
  }
  return 0;
}

/// The runs of a comparison, in the order asked.
struct Comparison {
  std::vector<ControllerChoice> choices;
  std::vector<SimulationResult> runs;
  std::vector<StudyRow> rows;
};

/// Runs the base scenario under each controller, one after another so that controller
/// timings stay comparable. Every simulation is built first, so a bad choice is refused
/// before anything runs.
Comparison runComparison(const Scenario& base, std::vector<ControllerChoice> choices) {
  Comparison c;
  c.choices = std::move(choices);
  std::vector<std::unique_ptr<Simulation>> sims;
  for (const auto& ch : c.choices) sims.push_back(std::make_unique<Simulation>(withController(base, ch)));
  for (size_t i = 0; i < c.choices.size(); ++i) {
    runSimulation(*sims[i], c.choices[i].label);
    c.runs.push_back(sims[i]->result());
    sims[i].reset();
    c.rows.push_back({c.choices[i].label, c.runs[i].metrics(), "", ""});
  }
  return c;
}

/// Tells the runs that stopped on a numerical fault; whether there was one.
bool reportFaults(const Comparison& c) {
  bool any = false;
  for (size_t i = 0; i < c.runs.size(); ++i)
    if (!c.runs[i].fault().empty()) {
      std::cerr << "spacearm-cli: " << c.choices[i].label << " stopped: " << c.runs[i].fault() << "\n";
      any = true;
    }
  return any;
}

/// Writes the tables compare.csv and .md of a comparison's rows; returns the Markdown.
std::string writeComparisonTables(const std::string& out, const Scenario& base, const std::vector<StudyRow>& rows) {
  const std::string md = metricsTableMarkdown(rows);
  writeFileAtomic((fs::path(out) / "compare.csv").string(), metricsTableCsv(rows));
  writeFileAtomic((fs::path(out) / "compare.md").string(), "# " + base.name + "\n\n" + md);
  return md;
}

/// Writes each run's results into DIR/<controller>/ and the tables compare.csv and .md.
std::string writeComparison(const std::string& out, const Scenario& base, const Comparison& c) {
  for (size_t i = 0; i < c.choices.size(); ++i) writeResults((fs::path(out) / c.choices[i].folder()).string(), c.runs[i]);
  return writeComparisonTables(out, base, c.rows);
}

/// A spatial scenario's comparison: each controller's run in DIR/<controller>/ as `run`
/// writes it, and the same tables. Every simulation is built before any runs.
/// Spatial runs of the same scenario under each controller, their results written into
/// out/<controller>/ and tabulated in out/compare.csv and .md.
struct SpatialComparison {
  std::vector<std::unique_ptr<SpatialSimulation>> sims;
  std::string markdown;
  bool faulted = false;
};

SpatialComparison runSpatialComparison(const Scenario& base, const std::vector<ControllerChoice>& choices,
                                       const std::string& out) {
  SpatialComparison c;
  for (const auto& ch : choices) c.sims.push_back(std::make_unique<SpatialSimulation>(withController(base, ch)));
  std::vector<StudyRow> rows;
  for (size_t i = 0; i < choices.size(); ++i) {
    SpatialSimulation& sim = *c.sims[i];
    for (const auto& w : sim.warnings()) std::cerr << "warning: " << w << "\n";
    Progress progress(choices[i].label);
    int done = 0;
    sim.run(nullptr, [&](const SpatialSample&) { progress.update(++done, sim.totalSteps()); });
    writeSpatialResults((fs::path(out) / choices[i].folder()).string(), sim);
    rows.push_back({choices[i].label, sim.metrics(), "", ""});
    if (!sim.fault().empty()) {
      std::cerr << "spacearm-cli: " << choices[i].label << " stopped: " << sim.fault() << "\n";
      c.faulted = true;
    }
  }
  c.markdown = writeComparisonTables(out, base, rows);
  return c;
}

int compareSpatial(const Scenario& base, const std::vector<ControllerChoice>& choices, const std::string& out) {
  const SpatialComparison c = runSpatialComparison(base, choices, out);
  std::cout << base.name << " (spatial)\n\n" << c.markdown << "\nresults in " << out << "\n";
  return c.faulted ? 3 : 0;
}

std::vector<ControllerChoice> controllerChoices(const Args& a, const std::vector<ControllerChoice>& fallback) {
  return a.options.count("controllers") ? parseControllerList(a.options.at("controllers")) : fallback;
}

int cmdCompare(int argc, char** argv) {
  const Args a = Args::parse(argc, argv, {"out", "set", "controllers"}, {});
  const std::string out = a.need("out");
  const Scenario base = loadScenario(a.scenarioPath(), a.sets);
  checkOutputDir(out);
  if (base.spatial) return compareSpatial(base, controllerChoices(a, paperControllers()), out);
  const Comparison c = runComparison(base, controllerChoices(a, paperControllers()));
  const std::string md = writeComparison(out, base, c);
  std::cout << base.name << "\n\n" << md << "\nresults in " << out << "\n";
  return reportFaults(c) ? 3 : 0;
}

int jobsOption(const Args& a);
void countOption(const Args& a, const char* key, int& into, int least);

#ifdef SPACEARM_HAVE_RENDER
int cmdSnapshot(int argc, char** argv) {
  const Args a = Args::parse(argc, argv, {"out", "set", "t", "size", "view"}, {});
  const std::string out = a.need("out");
  const Scenario s = loadScenario(a.scenarioPath(), a.sets);
  const auto [w, h] = render::parseSize(a.options.count("size") ? a.options.at("size") : "1200x800");
  double t = -1;
  if (a.options.count("t")) {
    char* end = nullptr;
    const std::string& text = a.options.at("t");
    t = std::strtod(text.c_str(), &end);
    if (text.empty() || *end || !std::isfinite(t)) throw InputError("--t: expected a time in seconds, got \"" + text + "\"");
  }
  std::optional<render::OrbitView> view;
  if (a.options.count("view")) view = render::parseOrbitView(a.options.at("view"));
  render::writeSnapshot(s, t, w, h, out, view ? &*view : nullptr);
  std::cout << "snapshot of " << s.name << (t >= 0 ? " at t = " + std::to_string(t) + " s" : " at the start")
            << " in " << out << "\n";
  return 0;
}

/// The report of a spatial scenario under each controller, and on the other admissible
/// square when the reference is a square.
int reportSpatial(const Scenario& base, const std::vector<ControllerChoice>& choices, const std::string& out) {
  const SpatialComparison c = runSpatialComparison(base, choices, out);
  std::vector<render::ReportRun> runs;
  for (const auto& sim : c.sims) runs.push_back({controllerDisplayName(sim->scenario().controller), nullptr, sim.get()});
  render::ReportExtras extras;
  SpatialComparison other;
  if (base.reference.type == "square") {
    std::cerr << "the other admissible square\n";
    other = runSpatialComparison(otherAdmissibleSquare(base), choices, (fs::path(out) / "other_square").string());
    for (const auto& sim : other.sims)
      extras.other_square.push_back({controllerDisplayName(sim->scenario().controller), nullptr, sim.get()});
  }
  const render::ReportFiles files = render::writeReport(out, base, runs, extras);
  std::cout << base.name << " (spatial)\n\n" << c.markdown << "\nreport in " << files.html << " and " << files.pdf << " ("
            << files.pdf_pages << " pages)\n";
  return c.faulted || other.faulted ? 3 : 0;
}

int cmdReport(int argc, char** argv) {
  const Args a = Args::parse(argc, argv, {"out", "set", "controllers", "jobs", "evaluations"}, {"findings"});
  const std::string out = a.need("out");
  const Scenario base = loadScenario(a.scenarioPath(), a.sets);
  ControllerChoice own;
  own.label = own.type = base.controller.type;
  own.jacobian = base.controller.msac.jacobian;
  if (own.type == "msac") own.label += ":" + own.jacobian;
  checkOutputDir(out);
  render::checkReportDir(out);
  const std::vector<ControllerChoice> choices = controllerChoices(a, {own});
  FindingsSpec findings_spec;
  findings_spec.jobs = jobsOption(a);
  countOption(a, "evaluations", findings_spec.evaluations, 4);
  if (a.options.count("findings")) checkFindingsInput(base, findings_spec);
  if (base.spatial) return reportSpatial(base, choices, out);
  const Comparison c = runComparison(base, choices);
  const std::string md = writeComparison(out, base, c);
  std::vector<render::ReportRun> runs;
  // The report names each run as the studio does ("MSAC J_Dyn⁻¹"); the tables keep the keys.
  for (size_t i = 0; i < c.choices.size(); ++i)
    runs.push_back({controllerDisplayName(c.runs[i].scenario().controller), &c.runs[i]});
  render::ReportExtras extras;
  Comparison other;
  if (base.reference.type == "square") {
    std::cerr << "the other admissible square\n";
    other = runComparison(otherAdmissibleSquare(base), choices);
    writeComparison((fs::path(out) / "other_square").string(), otherAdmissibleSquare(base), other);
    for (size_t i = 0; i < other.choices.size(); ++i)
      extras.other_square.push_back({controllerDisplayName(other.runs[i].scenario().controller), &other.runs[i]});
  }
  FindingsResult findings;
  if (a.options.count("findings")) {
    findings = checkFindings(base, findings_spec, [](const std::string& what) { std::cerr << "findings: " << what << "\n"; });
    writeFileAtomic((fs::path(out) / "findings.md").string(), findingsMarkdown(base, findings));
    writeFileAtomic((fs::path(out) / "findings.csv").string(), findingsCsv(findings));
    extras.findings = &findings;
  }
  const render::ReportFiles files = render::writeReport(out, base, runs, extras);
  std::cout << base.name << "\n\n" << md << "\nreport in " << files.html << " and " << files.pdf << " ("
            << files.pdf_pages << " pages)\n";
  return 0;
}
#endif

/// --jobs, or every core.
int jobsOption(const Args& a) {
  if (!a.options.count("jobs")) return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int jobs = std::atoi(a.options.at("jobs").c_str());
  if (jobs < 1) throw InputError("--jobs: expected a positive integer, got " + a.options.at("jobs"));
  return jobs;
}

/// A whole-number option from `least` to 10000 into `into`, if given.
void countOption(const Args& a, const char* key, int& into, int least) {
  if (!a.options.count(key)) return;
  char* end = nullptr;
  const long v = std::strtol(a.options.at(key).c_str(), &end, 10);
  if (a.options.at(key).empty() || *end || v < least || v > 10000)
    throw InputError(std::string("--") + key + ": expected a whole number from " + std::to_string(least) + " to 10000");
  into = static_cast<int>(v);
}

/// The progress of a study on a terminal: done/total, failures and the time left, from
/// the mean time per point so far (quiet when stderr is not a terminal).
class StudyProgress {
 public:
  StudyProgress(std::string label, int total) : label_(std::move(label)), total_(total), tty_(::isatty(2)) {}
  void point(bool failed) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++done_;
    failed_ += failed;
    if (!tty_) return;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    const int left = static_cast<int>(std::lround(elapsed / done_ * (total_ - done_)));
    std::fprintf(stderr, "\r%s %d/%d, %d failed, %d:%02d left   ", label_.c_str(), done_, total_, failed_, left / 60,
                 left % 60);
    if (done_ == total_) std::fprintf(stderr, "\n");
  }

 private:
  using Clock = std::chrono::steady_clock;
  std::string label_;
  int total_, done_ = 0, failed_ = 0;
  bool tty_;
  Clock::time_point start_ = Clock::now();
  std::mutex mutex_;
};

/// The study's points on `jobs` threads (see runStudy), with a progress line on a terminal.
void runAll(const std::vector<std::function<Scenario()>>& points, std::vector<StudyRow>& rows, int jobs,
            const char* what, const std::string& path, const std::function<void(size_t, const SimulationResult&)>& done,
            const decltype(StudyCallbacks::skip)& skip = {}, const decltype(StudyCallbacks::spatial_done)& spatial_done = {}) {
  StudyProgress progress(what, static_cast<int>(points.size()));
  StudyCallbacks cb;
  cb.done = done;
  cb.skip = skip;
  cb.spatial_done = spatial_done;
  cb.progress = [&progress](bool failed) { progress.point(failed); };
  runStudy(points, rows, jobs, path, cb);
}

/// --shard K/N: this process runs the points i with i mod N = K − 1 (all of them without
/// the option); the shards of a study together are the study.
struct Shard {
  int k = 1, n = 1;
  bool has(size_t i) const { return static_cast<int>(i % n) == k - 1; }
};
Shard shardOption(const Args& a) {
  Shard s;
  if (!a.options.count("shard")) return s;
  const std::string& t = a.options.at("shard");
  const auto slash = t.find('/');
  auto whole = [](const std::string& part, int& out) {
    char* end = nullptr;
    out = static_cast<int>(std::strtol(part.c_str(), &end, 10));
    return !part.empty() && *end == 0;
  };
  const bool ok = slash != std::string::npos && whole(t.substr(0, slash), s.k) && whole(t.substr(slash + 1), s.n) &&
                  s.n >= 1 && s.k >= 1 && s.k <= s.n;
  if (!ok) throw InputError("--shard: expected K/N with 1 <= K <= N, got " + t);
  return s;
}

int okRows(const std::vector<StudyRow>& rows) {
  return static_cast<int>(std::count_if(rows.begin(), rows.end(), [](const StudyRow& r) { return r.status == "ok"; }));
}

int cmdSweep(int argc, char** argv) {
  const Args a = Args::parse(argc, argv, {"out", "set", "grid", "jobs", "shard"}, {"resume"});
  const Shard shard = shardOption(a);
  const std::string out = a.need("out");
  const std::string path = a.scenarioPath();
  std::vector<SweepAxis> axes;
  // --grid may repeat: Args keeps the last, so collect them from argv directly.
  for (int i = 2; i < argc; ++i) {
    const std::string s = argv[i];
    if (s == "--grid" && i + 1 < argc) axes.push_back(parseSweepAxis(argv[++i]));
    else if (s.rfind("--grid=", 0) == 0) axes.push_back(parseSweepAxis(s.substr(7)));
  }
  if (axes.empty()) throw InputError("missing --grid key.path=v1,v2,...");
  const auto points = sweepPoints(axes);
  // The scenario without the grid must be valid; a point the reader or the simulation
  // refuses is marked invalid with the reason, and the others run.
  loadScenario(path, a.sets);
  std::vector<std::function<Scenario()>> make;
  std::vector<std::vector<std::string>> values;
  std::vector<size_t> index;  // the points of this shard
  for (size_t i = 0; i < points.size(); ++i) {
    if (!shard.has(i)) continue;
    std::vector<std::string> sets = a.sets;
    sets.insert(sets.end(), points[i].begin(), points[i].end());
    make.push_back([path, sets] { return loadScenario(path, sets); });
    std::vector<std::string> v{std::to_string(i)};
    for (const auto& kv : points[i]) v.push_back(kv.substr(kv.find('=') + 1));
    values.push_back(v);
    index.push_back(i);
  }
  const int jobs = jobsOption(a);
  checkOutputDir(out);
  std::vector<StudyRow> rows(make.size());
  auto folder = [&](size_t i) { return (fs::path(out) / ("point_" + std::to_string(index[i]))).string(); };
  std::atomic<int> resumed{0};
  runAll(
      make, rows, jobs, "sweep", path,
      [&](size_t i, const SimulationResult& run) {
        rows[i].label = run.controllerName();
        writeResults(folder(i), run);
      },
      [&](size_t i, const Scenario& scenario, const std::string& controller) {
        // --resume: a point whose folder holds complete results of the same scenario.
        if (!a.options.count("resume") || !completeResults(folder(i), scenario, &rows[i].metrics)) return false;
        rows[i].label = controller;
        ++resumed;
        return true;
      },
      [&](size_t i, const SpatialSimulation& sim) {
        rows[i].label = sim.controller().name();
        writeSpatialResults(folder(i), sim);
      });
  if (resumed > 0) std::cerr << resumed << " points taken from the earlier results in " << out << "\n";
  std::vector<std::string> keys{"point"};
  for (const auto& ax : axes) keys.push_back(ax.key);
  fs::create_directories(out);
  const std::string md = metricsTableMarkdown(rows, keys, values);
  writeFileAtomic((fs::path(out) / "sweep.csv").string(), metricsTableCsv(rows, keys, values));
  writeFileAtomic((fs::path(out) / "sweep.md").string(), md);
  std::cout << md << "\n" << okRows(rows) << " of " << rows.size() << " points ran"
            << (shard.n > 1 ? " (shard " + std::to_string(shard.k) + "/" + std::to_string(shard.n) + " of " +
                                  std::to_string(points.size()) + ")"
                            : std::string())
            << "; results in " << out << "\n";
  return 0;
}

/// The metrics a Monte Carlo study's summary table shows.
const std::vector<std::string> kMonteCarloSummary = {"rms_error_mm", "corner_rms_error_mm", "max_abs_u1_Nm",
                                                     "max_torque_rate"};

/// What a Monte Carlo table drew, for its report: the runs per controller and the drawn
/// key paths (the columns between "run" and "status").
std::string monteCarloDescription(const std::string& csv, const std::vector<StudyGroup>& groups) {
  std::string header = csv.substr(0, csv.find('\n'));
  std::vector<std::string> keys;
  std::stringstream ss(header);
  bool drawn = false;
  for (std::string c; std::getline(ss, c, ',');) {
    if (c == "status") break;
    if (drawn) keys.push_back(c);
    drawn = drawn || c == "run";
  }
  size_t runs = 0;
  for (const auto& g : groups) runs = std::max(runs, g.runs + g.failed);
  std::string text = std::to_string(runs) + " runs per controller";
  if (!keys.empty()) {
    text += ", each with its own draw of ";
    for (size_t i = 0; i < keys.size(); ++i) text += (i ? ", " : "") + keys[i];
  }
  return text + ".";
}

/// report.html and report.pdf of a Monte Carlo table, where the render library is built.
void writeMonteCarloReport(const std::string& out, const std::string& name, const std::string& csv) {
#ifdef SPACEARM_HAVE_RENDER
  const std::vector<StudyGroup> groups = studyGroupsFromCsv(csv);
  render::writeMonteCarloReport(out, name, monteCarloDescription(csv, groups), groups);
#else
  (void)out, (void)name, (void)csv;
#endif
}

int cmdTune(int argc, char** argv) {
  const Args a = Args::parse(argc, argv, {"out", "set", "vary", "objective", "constraint", "evaluations", "grid-points",
                                          "jobs", "controllers"},
                             {});
  const std::string out = a.need("out");
  const std::string path = a.scenarioPath();
  const Scenario base = loadScenario(path, a.sets);
  TuneSpec spec;
  // --vary may repeat: Args keeps the last, so collect them from argv directly.
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--vary" && i + 1 < argc) spec.parameters.push_back(parseTunedParameter(argv[++i]));
    else if (arg.rfind("--vary=", 0) == 0) spec.parameters.push_back(parseTunedParameter(arg.substr(7)));
  }
  if (a.options.count("objective")) {
    spec.objective = a.options.at("objective");
    if (spec.objective != "rms_error" && spec.objective != "corner_error" && spec.objective != "late_error")
      throw InputError("--objective: expected rms_error, corner_error or late_error, got " + spec.objective);
  }
  if (a.options.count("constraint")) spec.max_peak_torque = parsePeakTorqueConstraint(a.options.at("constraint"));
  countOption(a, "evaluations", spec.max_evaluations, 1);
  countOption(a, "grid-points", spec.grid_points, 1);
  spec.jobs = jobsOption(a);
  ControllerChoice own;
  own.label = own.type = base.controller.type;
  own.jacobian = base.controller.msac.jacobian;
  if (own.type == "msac") own.label += ":" + own.jacobian;
  const std::vector<ControllerChoice> choices = controllerChoices(a, {own});
  // Every controller's search is checked before any runs.
  std::vector<Scenario> scenarios;
  std::vector<TuneSpec> specs;
  for (const auto& ch : choices) {
    scenarios.push_back(withController(base, ch));
    TuneSpec t = spec;
    if (t.parameters.empty()) t.parameters = defaultTunedParameters(scenarios.back());
    for (const auto& p : t.parameters) {
      withTunedValues(scenarios.back(), {p}, {p.low});
      withTunedValues(scenarios.back(), {p}, {p.high});
    }
    specs.push_back(t);
  }
  checkOutputDir(out);
  std::ostringstream md;
  md << "# Tuning " << base.name << "\n\nObjective: " << spec.objective << " (rms, m)";
  if (std::isfinite(spec.max_peak_torque)) md << ", subject to peak torque <= " << spec.max_peak_torque << " N m";
  md << ". Each controller's runs are in its folder (eval_NNN), with tune.csv and the best scenario in best.json.\n";
  std::vector<StudyRow> best_rows;
  for (size_t c = 0; c < choices.size(); ++c) {
    const fs::path dir = fs::path(out) / choices[c].folder();
    std::cerr << "tuning " << choices[c].label << " (" << specs[c].parameters.size() << " parameters, at most "
              << specs[c].max_evaluations << " runs)\n";
    auto folder = [&](size_t i) {
      char name[32];
      std::snprintf(name, sizeof name, "eval_%03zu", i);
      return (dir / name).string();
    };
    const TuneResult r = tune(
        scenarios[c], specs[c], [&](size_t i, const SimulationResult& run) { writeResults(folder(i), run); },
        [&](size_t i, const SpatialSimulation& run) { writeSpatialResults(folder(i), run); });
    writeFileAtomic((dir / "tune.csv").string(), tuneCsv(specs[c], r));
    md << "\n## " << choices[c].label << "\n\n" << r.evaluations.size() << " runs. ";
    if (r.best < 0) {
      md << "No run met the constraint.\n";
      std::cout << choices[c].label << ": no run met the constraint (" << r.evaluations.size() << " runs)\n";
      continue;
    }
    const TuneEvaluation& b = r.evaluations[r.best];
    const Scenario tuned = withTunedValues(scenarios[c], specs[c].parameters, b.values);
    saveScenario(tuned, (dir / "best.json").string());
    md << "Best: run " << r.best << " (" << b.phase << ").\n\n| parameter | low | high | best |\n|---|---|---|---|\n";
    std::cout << choices[c].label << ": best of " << r.evaluations.size() << " runs, " << spec.objective << " "
              << b.objective * 1e3 << " mm, peak torque " << b.peak_torque << " N m;";
    for (size_t i = 0; i < b.values.size(); ++i) {
      const TunedParameter& p = specs[c].parameters[i];
      md << "| `" << p.key << "` | " << p.low << " | " << p.high << " | " << b.values[i] << " |\n";
      std::cout << " " << p.key << " = " << b.values[i];
    }
    std::cout << "\n";
    best_rows.push_back({choices[c].label, b.metrics, "", ""});
  }
  if (!best_rows.empty()) md << "\n## The tuned controllers\n\n" << metricsTableMarkdown(best_rows);
  writeFileAtomic((fs::path(out) / "tune.md").string(), md.str());
  std::cout << "results in " << out << "\n";
  return 0;
}

/// The paper's findings, each judged under the conditions that decide it.
int cmdFindings(int argc, char** argv) {
  const Args a = Args::parse(argc, argv, {"out", "set", "msac", "evaluations", "jobs"}, {});
  const std::string out = a.need("out");
  const Scenario base = requirePlanar(loadScenario(a.scenarioPath(), a.sets));
  FindingsSpec spec;
  if (a.options.count("msac")) {
    spec.msac_variants.clear();
    std::stringstream list(a.options.at("msac"));
    for (std::string v; std::getline(list, v, ',');) spec.msac_variants.push_back(v);
  }
  countOption(a, "evaluations", spec.evaluations, 4);
  spec.jobs = jobsOption(a);
  checkFindingsInput(base, spec);
  checkOutputDir(out);
  const FindingsResult r = checkFindings(base, spec, [](const std::string& what) { std::cerr << what << "\n"; });
  for (const FindingsRun& run : r.runs) {
    const fs::path dir = fs::path(out) / run.condition / run.controller.folder();
    writeResults(dir.string(), run.run);
    if (!run.tune_csv.empty()) writeFileAtomic((dir / "tune.csv").string(), run.tune_csv);
  }
  writeFileAtomic((fs::path(out) / "findings.csv").string(), findingsCsv(r));
  const std::string md = findingsMarkdown(base, r);
  writeFileAtomic((fs::path(out) / "findings.md").string(), md);
  for (const Finding& f : r.findings)
    std::cout << (!f.decided ? "undecided " : f.holds ? "holds     " : "fails     ") << f.condition << ": " << f.claim << " (" << f.measured << ")\n";
  std::cout << "findings in " << (fs::path(out) / "findings.md").string() << "\n";
  return 0;
}

int cmdMonteCarlo(int argc, char** argv) {
  const Args a = Args::parse(argc, argv, {"out", "set", "runs", "seed", "jobs", "controllers", "shard"}, {});
  const Shard shard = shardOption(a);
  const std::string out = a.need("out");
  const std::string path = a.scenarioPath();
  const Scenario nominal = loadScenario(path, a.sets);
  if (!nominal.uncertainty.any())
    throw InputError("uncertainty: missing (expected the scenario's \"uncertainty\" section, with parameters)");
  auto integerOption = [&](const char* name, long fallback, long min) {
    if (!a.options.count(name)) return fallback;
    const std::string& t = a.options.at(name);
    char* end = nullptr;
    const long v = std::strtol(t.c_str(), &end, 10);
    if (t.empty() || *end || v < min)
      throw InputError(std::string("--") + name + ": expected an integer >= " + std::to_string(min) + ", got " + t);
    return v;
  };
  const int runs = static_cast<int>(integerOption("runs", nominal.uncertainty.runs, 1));
  const unsigned seed = static_cast<unsigned>(integerOption("seed", nominal.uncertainty.seed, 0));
  std::vector<ControllerChoice> controllers;
  if (a.options.count("controllers")) controllers = parseControllerList(a.options.at("controllers"));
  const int jobs = jobsOption(a);
  // Every draw first: a key the scenario does not have fails before anything runs.
  std::vector<MonteCarloDraw> draws;
  for (int r = 0; r < runs; ++r) draws.push_back(monteCarloDraw(nominal, seed, r));
  const size_t lanes = controllers.empty() ? 1 : controllers.size();
  std::vector<std::function<Scenario()>> make;
  std::vector<StudyRow> rows;
  std::vector<std::vector<std::string>> values;
  for (int r = 0; r < runs; ++r) {
    if (!shard.has(r)) continue;
    std::vector<std::string> sets = a.sets;
    sets.insert(sets.end(), draws[r].overrides.begin(), draws[r].overrides.end());
    std::vector<std::string> v{std::to_string(r)};
    for (const double x : draws[r].values) {
      std::ostringstream os;
      os << std::setprecision(6) << x;
      v.push_back(os.str());
    }
    for (size_t c = 0; c < lanes; ++c) {
      std::optional<ControllerChoice> choice;
      if (!controllers.empty()) choice = controllers[c];
      make.push_back([path, sets, choice] {
        Scenario s = loadScenario(path, sets);
        return choice ? withController(s, *choice) : s;
      });
      StudyRow row;
      row.label = choice ? choice->label : nominal.controller.type;
      rows.push_back(row);
      values.push_back(v);
    }
  }
  checkOutputDir(out);
  runAll(make, rows, jobs, "montecarlo", path, [](size_t, const SimulationResult&) {});
  std::vector<std::string> keys{"run"};
  keys.insert(keys.end(), draws.front().keys.begin(), draws.front().keys.end());
  fs::create_directories(out);
  const std::string csv = metricsTableCsv(rows, keys, values);
  writeFileAtomic((fs::path(out) / "montecarlo.csv").string(), csv);
  writeFileAtomic((fs::path(out) / "montecarlo.json").string(), metricsPercentilesJson(rows));
  writeFileAtomic((fs::path(out) / "scenario.json").string(), scenarioToJson(nominal));
  writeMonteCarloReport(out, nominal.name, csv);
  const std::string md = metricsPercentilesMarkdown(rows, kMonteCarloSummary);
  writeFileAtomic((fs::path(out) / "montecarlo.md").string(), md);
  std::cout << md << "\n"
            << okRows(rows) << " of " << rows.size() << " runs completed (" << runs << " draws, seed " << seed
            << (shard.n > 1 ? ", shard " + std::to_string(shard.k) + "/" + std::to_string(shard.n) : std::string())
            << "); results in " << out << "\n";
  return 0;
}

int cmdMerge(int argc, char** argv) {
  const Args a = Args::parse(argc, argv, {"out"}, {});
  const std::string out = a.need("out");
  if (a.positional.empty()) throw InputError("merge: expected the folders of a study's shards");
  for (size_t i = 0; i < a.positional.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (fs::weakly_canonical(a.positional[i]) == fs::weakly_canonical(a.positional[j]))
        throw InputError(a.positional[i] + ": listed twice");
  const bool sweep = fs::exists(fs::path(a.positional[0]) / "sweep.csv");
  const std::string table = sweep ? "sweep.csv" : "montecarlo.csv";
  std::string header;
  // (index, order within the shard's table) → row; an index is the point or the run.
  std::map<std::pair<long, int>, std::string> rows;
  std::map<long, std::string> owner;
  std::vector<fs::path> point_dirs;
  for (const auto& dir : a.positional) {
    const fs::path file = fs::path(dir) / table;
    if (!fs::exists(file)) throw InputError(dir + ": no " + table + " (the shards must be of one kind of study)");
    std::ifstream in(file);
    std::string h, line;
    std::getline(in, h);
    if (header.empty()) header = h;
    if (h != header) throw InputError(file.string() + ": its columns differ from " + a.positional[0] + "'s");
    std::map<long, int> order;
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      const auto first = line.find(','), second = line.find(',', first + 1);
      const long index = std::strtol(line.substr(first + 1, second - first - 1).c_str(), nullptr, 10);
      if (owner.count(index) && owner[index] != dir)
        throw InputError(dir + ": " + (sweep ? "point " : "run ") + std::to_string(index) + " is also in " + owner[index]);
      owner[index] = dir;
      rows[{index, order[index]++}] = line;
    }
    if (sweep)
      for (const auto& e : fs::directory_iterator(dir))
        if (e.is_directory() && e.path().filename().string().rfind("point_", 0) == 0) point_dirs.push_back(e.path());
  }
  // Every shard checked: now write.
  std::string csv = header + "\n";
  for (const auto& [key, line] : rows) csv += line + "\n";
  checkOutputDir(out);
  fs::create_directories(out);
  for (const auto& d : point_dirs)
    fs::copy(d, fs::path(out) / d.filename(), fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  writeFileAtomic((fs::path(out) / table).string(), csv);
  if (!sweep) {
    const StudySummary s = summariseStudyCsv(csv, kMonteCarloSummary);
    writeFileAtomic((fs::path(out) / "montecarlo.json").string(), s.json);
    writeFileAtomic((fs::path(out) / "montecarlo.md").string(), s.markdown);
    // The nominal scenario of the first shard names the study.
    std::string name = fs::path(out).filename().string();
    const fs::path nominal = fs::path(a.positional[0]) / "scenario.json";
    if (fs::exists(nominal)) {
      std::ifstream f(nominal, std::ios::binary);
      const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
      name = parseScenario(text).name;
      writeFileAtomic((fs::path(out) / "scenario.json").string(), text);
    }
    writeMonteCarloReport(out, name, csv);
    std::cout << s.markdown << "\n";
  }
  std::cout << owner.size() << (sweep ? " points" : " runs") << " from " << a.positional.size() << " folders in " << out
            << "\n";
  return 0;
}

int cmdPlan(int argc, char** argv) {
  const Args a = Args::parse(argc, argv, {"out", "set"}, {});
  const std::string out = a.need("out");
  const Scenario s = loadScenario(a.scenarioPath(), a.sets);
  if (s.reference.type != "planned")
    throw InputError("reference.type: expected \"planned\" (with a reference.planner section), got \"" + s.reference.type + "\"");
  checkOutputDir(out);
  const PlanResult plan = planTrajectory(s);
  writePlan(out, s, plan);
  const PlanMargins& m = plan.margins;
  std::cout << std::setprecision(4) << s.name << ": " << plan.status << " after " << plan.iterations << " iterations, "
            << plan.solve_ms / 1e3 << " s\n"
            << "cost ∫½uᵀu dt   " << plan.cost << " N² m² s\n"
            << "max |u|          " << m.max_abs_torque_Nm << " N m (margin " << m.torque_margin_Nm << " N m)\n"
            << "clearance        " << m.obstacle_clearance_m << " m\n"
            << "manipulability   min " << m.manipulability_min << " (margin " << m.manipulability_margin << ")\n"
            << "terminal error   " << m.terminal_position_error_m << " m, velocity " << m.terminal_velocity << "\n"
            << "plan in " << out << "\n";
  // The plan and the straight line to the same end point, tracked by the same controller.
  const PlanComparison comparison = comparePlanWithLine(s, plan);
  writePlanComparison(out, comparison);
  std::cout << "\n" << planComparisonMarkdown(comparison);
  return 0;
}

/// `model` for a spatial scenario: rows x,y,z,qw,qx,qy,qz,q1..qn,vx,vy,vz,wx,wy,wz,
/// dq1..dqn,u1..un (ω in the body frame), the outputs over the 6 + n velocity coordinates.
/// The shortest text that reads back as x: the spatial model's columns are checked
/// against each other.
std::string shortest(double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

int modelSpatial(const std::string& path, const SpatialSystem& sys) {
  const int n = sys.joints(), nq = sys.configurations(), nv = sys.dofs();
  std::vector<std::string> header;
  const auto rows = readNumericCsv(path, nq + nv + n, header);
  std::vector<std::string> cols{"x", "y", "z", "qw", "qx", "qy", "qz"};
  for (int i = 1; i <= n; ++i) cols.push_back("q" + std::to_string(i));
  for (const char* c : {"vx", "vy", "vz", "wx", "wy", "wz"}) cols.push_back(c);
  for (int i = 1; i <= n; ++i) cols.push_back("dq" + std::to_string(i));
  for (int i = 1; i <= n; ++i) cols.push_back("u" + std::to_string(i));
  // Every row is checked before anything is printed: bad input prints no table.
  for (size_t k = 0; k < rows.size(); ++k) {
    const std::string where = path + ": data row " + std::to_string(k + 1);
    for (size_t c = 0; c < rows[k].size(); ++c)
      if (!std::isfinite(rows[k][c])) throw InputError(where + ", column " + cols[c] + ": expected a finite number");
    const double norm = Eigen::Map<const Eigen::Vector4d>(rows[k].data() + 3).norm();
    if (std::abs(norm - 1.0) > 1e-9) {
      std::ostringstream os;
      os << std::setprecision(17) << where << ", columns qw,qx,qy,qz: expected a unit quaternion (norm 1 within 1e-9), got norm "
         << norm;
      throw InputError(os.str());
    }
  }
  for (int i = 0; i < nv; ++i) cols.push_back("qacc_" + std::to_string(i + 1));
  for (int i = 0; i < nv; ++i) cols.push_back("bias_" + std::to_string(i + 1));
  for (int i = 0; i < nv; ++i)
    for (int j = 0; j < nv; ++j) cols.push_back("M_" + std::to_string(i + 1) + "_" + std::to_string(j + 1));
  for (const char* c : {"x_ee", "y_ee", "z_ee", "px", "py", "pz", "Lx", "Ly", "Lz"}) cols.push_back(c);
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < n; ++c) cols.push_back("Jstar_" + std::to_string(r + 1) + "_" + std::to_string(c + 1));
  std::ostringstream os;
  for (size_t i = 0; i < cols.size(); ++i) os << (i ? "," : "") << cols[i];
  os << "\n";
  SpatialForwardDynamics fd(sys);
  VectorXd qacc;
  for (const auto& r : rows) {
    const Eigen::Map<const VectorXd> all(r.data(), r.size());
    const VectorXd q = all.segment(0, nq), v = all.segment(nq, nv), u = all.segment(nq + nv, n);
    fd.compute(q, v, u, qacc);
    const VectorXd bias = biasForces(sys, q, v);
    const MatrixXd M = massMatrix(sys, q);
    const Vector3d ee = kinematics(sys, q).ee;
    const SpatialMomentum p = momentum(sys, q, v);
    const MatrixXd J = dynamicJacobian(sys, q);
    for (size_t i = 0; i < r.size(); ++i) os << (i ? "," : "") << shortest(r[i]);
    for (int i = 0; i < nv; ++i) os << "," << shortest(qacc[i]);
    for (int i = 0; i < nv; ++i) os << "," << shortest(bias[i]);
    for (int i = 0; i < nv; ++i)
      for (int j = 0; j < nv; ++j) os << "," << shortest(M(i, j));
    for (const Vector3d& x : {ee, p.linear, p.angular})
      for (int k = 0; k < 3; ++k) os << "," << shortest(x[k]);
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < n; ++j) os << "," << shortest(J(i, j));
    os << "\n";
  }
  std::cout << os.str();
  return 0;
}

int cmdModel(int argc, char** argv) {
  const Args a = Args::parse(argc, argv, {"states", "set"}, {});
  const Scenario s = loadScenario(a.scenarioPath(), a.sets);
  if (s.spatial) return modelSpatial(a.need("states"), *s.spatial);
  const SystemParams& sys = s.system;
  const int n = sys.joints(), nv = sys.dofs();
  std::vector<std::string> header;
  const auto rows = readNumericCsv(a.need("states"), 2 * nv + n, header);
  const std::vector<std::string> qn = [&] {
    std::vector<std::string> v{"x_s", "y_s", "th_s"};
    for (int i = 1; i <= n; ++i) v.push_back("q" + std::to_string(i));
    return v;
  }();
  std::vector<std::string> vn{"vx_s", "vy_s", "w_s"}, un;
  for (int i = 1; i <= n; ++i) { vn.push_back("dq" + std::to_string(i)); un.push_back("u" + std::to_string(i)); }
  std::ostringstream os;
  os << std::setprecision(12);
  auto cols = qn;
  cols.insert(cols.end(), vn.begin(), vn.end());
  cols.insert(cols.end(), un.begin(), un.end());
  for (int i = 0; i < nv; ++i) cols.push_back("qacc_" + std::to_string(i + 1));
  for (int i = 0; i < nv; ++i) cols.push_back("bias_" + std::to_string(i + 1));
  for (int i = 0; i < nv; ++i)
    for (int j = 0; j < nv; ++j) cols.push_back("M_" + std::to_string(i + 1) + "_" + std::to_string(j + 1));
  for (const char* c : {"x_ee", "y_ee", "px", "py", "Lz"}) cols.push_back(c);
  // J* at zero momentum (eq. 21), rows x, y (linear) then z (angular), columns the joints.
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < n; ++c) cols.push_back("Jstar_" + std::to_string(r + 1) + "_" + std::to_string(c + 1));
  for (size_t i = 0; i < cols.size(); ++i) os << (i ? "," : "") << cols[i];
  os << "\n";
  ForwardDynamics fd(sys);
  VectorXd qdd;
  for (const auto& r : rows) {
    const Eigen::Map<const VectorXd> all(r.data(), r.size());
    const VectorXd q = all.segment(0, nv), v = all.segment(nv, nv), u = all.segment(2 * nv, n);
    fd.compute(q, v, u, qdd);
    const VectorXd bias = biasForces(sys, q, v);
    const MatrixXd M = massMatrix(sys, q);
    const Vector2d ee = endEffector(sys, q);
    const Momentum p = momentum(sys, q, v);
    for (size_t i = 0; i < r.size(); ++i) os << (i ? "," : "") << r[i];
    for (int i = 0; i < nv; ++i) os << "," << qdd[i];
    for (int i = 0; i < nv; ++i) os << "," << bias[i];
    for (int i = 0; i < nv; ++i)
      for (int j = 0; j < nv; ++j) os << "," << M(i, j);
    os << "," << ee.x() << "," << ee.y() << "," << p.linear.x() << "," << p.linear.y() << "," << p.angular;
    const MatrixXd J = dynamicJacobian(sys, q);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < n; ++j) os << "," << J(i, j);
    os << "\n";
  }
  std::cout << os.str();
  return 0;
}

}  // namespace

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
