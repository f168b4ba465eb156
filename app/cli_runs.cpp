// spacearm-cli run, compare, snapshot and report: one scenario under one controller or several.
#include "cli_commands.hpp"

#include <spacearm/files.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/simulation.hpp>
#include <spacearm/spatial_simulation.hpp>
#include <spacearm/study.hpp>
#ifdef SPACEARM_HAVE_RENDER
#include <spacearm/render/report.hpp>
#endif

#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <unistd.h>

namespace spacearm::cli {

namespace fs = std::filesystem;

namespace {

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
  checkCreatableDir(out);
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

}  // namespace

int cmdRun(int argc, char** argv) {
  const Args a = Args::parse(argc, argv, {"out", "set"}, {});
  const std::string out = a.need("out");
  Scenario s = loadScenario(a.scenarioPath(), a.sets);
  if (s.spatial) return runSpatial(s, out);
  Simulation sim(s);
  checkCreatableDir(out);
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

namespace {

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

}  // namespace

int cmdCompare(int argc, char** argv) {
  const Args a = Args::parse(argc, argv, {"out", "set", "controllers"}, {});
  const std::string out = a.need("out");
  const Scenario base = loadScenario(a.scenarioPath(), a.sets);
  checkCreatableDir(out);
  if (base.spatial) return compareSpatial(base, controllerChoices(a, paperControllers()), out);
  const Comparison c = runComparison(base, controllerChoices(a, paperControllers()));
  const std::string md = writeComparison(out, base, c);
  std::cout << base.name << "\n\n" << md << "\nresults in " << out << "\n";
  return reportFaults(c) ? 3 : 0;
}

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

namespace {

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

}  // namespace

int cmdReport(int argc, char** argv) {
  const Args a = Args::parse(argc, argv, {"out", "set", "controllers", "jobs", "evaluations"}, {"findings"});
  const std::string out = a.need("out");
  const Scenario base = loadScenario(a.scenarioPath(), a.sets);
  ControllerChoice own;
  own.label = own.type = base.controller.type;
  own.jacobian = base.controller.msac.jacobian;
  if (own.type == "msac") own.label += ":" + own.jacobian;
  checkCreatableDir(out);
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

}  // namespace spacearm::cli
