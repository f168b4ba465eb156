// spacearm-cli sweep, montecarlo, tune, findings and merge: studies of many runs, on several threads.
#include "cli_commands.hpp"

#include <spacearm/csv.hpp>
#include <spacearm/files.hpp>
#include <spacearm/findings.hpp>
#include <spacearm/parameters.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/simulation.hpp>
#include <spacearm/study.hpp>
#include <spacearm/tune.hpp>
#ifdef SPACEARM_HAVE_RENDER
#include <spacearm/render/report.hpp>
#endif

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>
#include <unistd.h>

namespace spacearm::cli {

namespace fs = std::filesystem;

namespace {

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

}  // namespace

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
  checkCreatableDir(out);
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

namespace {

/// The metrics a Monte Carlo study's summary table shows.
const std::vector<std::string> kMonteCarloSummary = {"rms_error_mm", "corner_rms_error_mm", "max_abs_u1_Nm",
                                                     "max_torque_rate"};

#ifdef SPACEARM_HAVE_RENDER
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
#endif

/// report.html and report.pdf of a Monte Carlo table, where the render library is built.
void writeMonteCarloReport(const std::string& out, const std::string& name, const std::string& csv) {
#ifdef SPACEARM_HAVE_RENDER
  const std::vector<StudyGroup> groups = studyGroupsFromCsv(csv);
  render::writeMonteCarloReport(out, name, monteCarloDescription(csv, groups), groups);
#else
  (void)out, (void)name, (void)csv;
#endif
}

}  // namespace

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
  checkCreatableDir(out);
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
  checkCreatableDir(out);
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
  checkCreatableDir(out);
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
  checkCreatableDir(out);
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

}  // namespace spacearm::cli
