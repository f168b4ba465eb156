#include <spacearm/controller.hpp>
#include <spacearm/findings.hpp>
#include <spacearm/tune.hpp>

#include <algorithm>
#include <cstdio>
#include <sstream>

namespace spacearm {

namespace {

constexpr const char* kAsGiven = "as_given";
constexpr const char* kEqualPeak = "equal_peak_torque";
constexpr const char* kWithinLimit = "within_torque_limit";
constexpr const char* kEqualRate = "equal_rate_and_delay";

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}
std::string mm(double metres) { return fmt("%.3g", 1e3 * metres) + " mm"; }
std::string newtonMetres(double v) { return fmt("%.3g", v) + " N·m"; }

std::string displayName(const FindingsRun& r) { return controllerDisplayName(r.run.scenario().controller); }

/// MSAC's gains searched from a tenth to a hundred times the scenario's: the default tuning
/// box of `tune` stops at ten times, where the corner error is often still falling.
std::vector<TunedParameter> gainBox(const Scenario& s) {
  std::vector<TunedParameter> box = defaultTunedParameters(s);
  for (TunedParameter& p : box) p.high *= 10;
  return box;
}

std::string tunedValues(const std::vector<TunedParameter>& box, const std::vector<double>& values) {
  std::string out;
  for (size_t i = 0; i < box.size(); ++i) out += (i ? ", " : "") + box[i].key + " = " + fmt("%.4g", values[i]);
  return out;
}

class Checker {
 public:
  Checker(const Scenario& base, const FindingsSpec& spec, const std::function<void(const std::string&)>& progress)
      : base_(base), spec_(spec), progress_(progress) {}

  FindingsResult run() {
    checkFindingsInput(base_, spec_);
    const ControllerChoice nmpc{"nmpc", "nmpc", ""};
    std::vector<ControllerChoice> msac;
    for (const std::string& v : spec_.msac_variants) msac.push_back(parseControllerList("msac:" + v).at(0));
    const double limit = base_.system.torque_limit.minCoeff();
    const double msac_period = base_.controller.msac.gains.period;

    // Every condition's scenario is built (and so checked) before anything runs.
    Scenario equal_rate = base_;
    equal_rate.simulation.control_period = msac_period;
    equal_rate.simulation.delay = "one_period";
    std::vector<Scenario> checked{withController(base_, nmpc), withController(equal_rate, nmpc)};
    for (const ControllerChoice& c : msac) checked.push_back(withController(equal_rate, c));
    for (const Scenario& s : checked) checkControllerTiming(requirePlanar(s));

    const size_t nmpc_given = untuned(kAsGiven, nmpc, withController(base_, nmpc));
    const double nmpc_peak = peakTorque(result_.runs[nmpc_given].run.metrics());
    for (const ControllerChoice& c : msac) untuned(kAsGiven, c, withController(base_, c));
    for (const ControllerChoice& c : msac) tuned(kEqualPeak, c, withController(base_, c), nmpc_peak);
    for (const ControllerChoice& c : msac) tuned(kWithinLimit, c, withController(base_, c), limit);
    untuned(kEqualRate, nmpc, withController(equal_rate, nmpc));
    for (const ControllerChoice& c : msac) tuned(kEqualRate, c, withController(equal_rate, c), limit);

    const std::string runs = std::to_string(spec_.evaluations) + " runs";
    result_.conditions = {kAsGiven, kEqualPeak, kWithinLimit, kEqualRate};
    result_.descriptions = {
        "the scenario as given: NMPC re-plans every " + fmt("%g", base_.simulation.control_period) +
            " s, MSAC updates every " + fmt("%g", msac_period) + " s, each at the scenario's weights and gains",
        "MSAC's K_p0 and K_d0 tuned for the corner error (" + runs + ", from a tenth to a hundred times the scenario's) "
            "with its peak torque at most NMPC's as-given peak, " + newtonMetres(nmpc_peak),
        "the same tuning with the peak torque at most the joints' limit, " + newtonMetres(limit),
        "both controllers update every " + fmt("%g", msac_period) +
            " s and their torques act one period late; NMPC at the scenario's weights, MSAC tuned as in " +
            kWithinLimit};
    judge(limit);
    return std::move(result_);
  }

 private:
  void say(const std::string& what) const {
    if (progress_) progress_(what);
  }

  size_t untuned(const std::string& condition, const ControllerChoice& c, const Scenario& s) {
    say(condition + ": " + c.label);
    Simulation sim(s);
    sim.run();
    result_.runs.push_back({condition, c, sim.result(), "", ""});
    return result_.runs.size() - 1;
  }

  /// MSAC tuned within a peak torque; the best run is run again (a run is deterministic) to
  /// keep it. Without a run within the bound, the scenario's gains run and the note says so.
  void tuned(const std::string& condition, const ControllerChoice& c, const Scenario& s, double max_peak) {
    say(condition + ": tuning " + c.label + " (peak torque <= " + newtonMetres(max_peak) + ")");
    TuneSpec t;
    t.parameters = gainBox(s);
    t.objective = "corner_error";
    t.max_peak_torque = max_peak;
    t.max_evaluations = spec_.evaluations;
    // The grid as fine as the budget allows, leaving Nelder–Mead some runs.
    t.grid_points = spec_.evaluations >= 30 ? 5 : spec_.evaluations >= 12 ? 3 : 2;
    t.jobs = spec_.jobs;
    const TuneResult tr = tune(s, t);
    const bool found = tr.best >= 0;
    Simulation sim(found ? withTunedValues(s, t.parameters, tr.evaluations[tr.best].values) : s);
    sim.run();
    std::string note;
    if (found) {
      note = tunedValues(t.parameters, tr.evaluations[tr.best].values);
    } else {
      // The gentlest run says how far from the bound the search stayed.
      const TuneEvaluation* gentlest = nullptr;
      for (const TuneEvaluation& e : tr.evaluations)
        if (e.status == "ok" && (!gentlest || e.peak_torque < gentlest->peak_torque)) gentlest = &e;
      note = "no run within " + newtonMetres(max_peak) +
             (gentlest ? " (the least peak, " + newtonMetres(gentlest->peak_torque) + ", at " +
                             tunedValues(t.parameters, gentlest->values) + ")"
                       : "") +
             "; the run kept has the scenario's gains";
    }
    result_.runs.push_back({condition, c, sim.result(), note, tuneCsv(t, tr), found});
  }

  std::vector<const FindingsRun*> of(const std::string& condition) const {
    std::vector<const FindingsRun*> out;
    for (const FindingsRun& r : result_.runs)
      if (r.condition == condition) out.push_back(&r);
    return out;
  }
  const FindingsRun* find(const std::string& condition, const std::string& label) const {
    for (const FindingsRun* r : of(condition))
      if (r->controller.label == label) return r;
    return nullptr;
  }

  void add(std::string claim, std::string source, std::string condition, std::string measured, bool holds,
           bool decided = true) {
    result_.findings.push_back(
        {std::move(claim), std::move(source), std::move(condition), std::move(measured), holds, decided});
  }

  /// What a condition's runs that kept no tuned gains within the bound leave undecided.
  std::string outOfBound(const std::string& condition) const {
    std::string out;
    for (const FindingsRun* r : of(condition))
      if (!r->within_bound) out += "; " + displayName(*r) + ": " + r->tuned;
    return out;
  }

  void judge(double limit) {
    static const char* kBoth = "§4 and §5 (conclusions)";
    for (const std::string& cond : result_.conditions) {
      const FindingsRun* nmpc = find(cond, "nmpc");
      const FindingsRun* best = nullptr;
      for (const FindingsRun* r : of(cond))
        if (r->controller.type == "msac" && r->within_bound &&
            (!best || r->run.metrics().corner_rms_error_m < best->run.metrics().corner_rms_error_m))
          best = r;
      const std::string excluded = outOfBound(cond);
      const FindingsRun* given_nmpc = nmpc ? nmpc : find(kAsGiven, "nmpc");
      const double e_nmpc = given_nmpc->run.metrics().corner_rms_error_m;
      const std::string nmpc_text = "corner rms: NMPC " + mm(e_nmpc) + (nmpc ? "" : " (as given)");
      if (best)
        add("NMPC tracks the reference better than MSAC", kBoth, cond,
            nmpc_text + ", best MSAC (" + displayName(*best) + ") " + mm(best->run.metrics().corner_rms_error_m) + excluded,
            e_nmpc < best->run.metrics().corner_rms_error_m);
      else
        add("NMPC tracks the reference better than MSAC", kBoth, cond, nmpc_text + excluded, false, false);
      const FindingsRun* inverse = find(cond, "msac:dynamic_inverse");
      const FindingsRun* transpose = find(cond, "msac:geometric_transpose");
      if (inverse && transpose) {
        static const char* claim =
            "MSAC with the inverse of the dynamic Jacobian tracks better than with the transpose of the geometric one";
        const double ei = inverse->run.metrics().corner_rms_error_m, et = transpose->run.metrics().corner_rms_error_m;
        if (inverse->within_bound && transpose->within_bound)
          add(claim, "§4", cond, "corner rms: " + displayName(*inverse) + " " + mm(ei) + ", " + displayName(*transpose) + " " + mm(et),
              ei < et);
        else
          add(claim, "§4", cond, excluded.substr(2), false, false);
      }
    }

    const std::vector<const FindingsRun*> given = of(kAsGiven);
    const FindingsRun& nmpc = *find(kAsGiven, "nmpc");
    std::string peaks;
    bool all_reach = true;
    for (const FindingsRun* r : given)
      if (r->controller.type == "msac") {
        const double peak = peakTorque(r->run.metrics());
        peaks += (peaks.empty() ? "" : ", ") + displayName(*r) + " " + newtonMetres(peak);
        all_reach = all_reach && peak >= 0.99 * limit;
      }
    add("MSAC's torques reach the joints' limit at the corners", "§4", kAsGiven,
        "peak |u|: " + peaks + "; limit " + newtonMetres(limit), all_reach);

    for (const char* cond : {kAsGiven, kEqualRate}) {
      const FindingsRun& n = *find(cond, "nmpc");
      const double n_peak = peakTorque(n.run.metrics()), n_rate = n.run.metrics().max_torque_rate;
      double least_peak = INFINITY, least_rate = INFINITY;
      for (const FindingsRun* r : of(cond))
        if (r->controller.type == "msac" && r->within_bound) {
          least_peak = std::min(least_peak, peakTorque(r->run.metrics()));
          least_rate = std::min(least_rate, r->run.metrics().max_torque_rate);
        }
      add("NMPC's torques change gently and peak lower than MSAC's", kBoth, cond,
          "peak |u|: NMPC " + newtonMetres(n_peak) + ", MSAC's least " + newtonMetres(least_peak) +
              "; max torque rate: NMPC " + fmt("%.3g", n_rate) + " N·m/s, MSAC's least " + fmt("%.3g", least_rate) + " N·m/s",
          n_peak < least_peak && n_rate < least_rate);
    }

    // Cost per simulated second: the median call times the calls per second.
    const Metrics& nm = nmpc.run.metrics();
    const double nmpc_call = nm.ctrl_median_ms, nmpc_second = nm.ctrl_median_ms / nm.control_period_s;
    double msac_call = 0, msac_second = 0;
    for (const FindingsRun* r : given)
      if (r->controller.type == "msac") {
        const Metrics& m = r->run.metrics();
        msac_call = std::max(msac_call, m.ctrl_median_ms);
        msac_second = std::max(msac_second, m.ctrl_median_ms / m.control_period_s);
      }
    // Machine-dependent: the medians of this run, per call and at each one's own rate. A
    // ratio within a factor of two, which a loaded machine can turn, decides nothing.
    auto cost = [&](const std::string& per, const std::string& figures, double ratio) {
      const bool decided = ratio >= 2 || ratio <= 0.5;
      add("NMPC's computation costs much more than MSAC's, " + per, kBoth, kAsGiven,
          figures + " (" + fmt("%.3g", ratio) + "×" + (decided ? "" : ", within a factor of two") + "); this machine's medians",
          ratio >= 2, decided);
    };
    cost("per control call",
         "median per call: NMPC " + fmt("%.3g", 1e3 * nmpc_call) + " µs, MSAC's most " + fmt("%.3g", 1e3 * msac_call) + " µs",
         nmpc_call / msac_call);
    cost("per simulated second",
         "at each one's own rate (NMPC every " + fmt("%g", nm.control_period_s) + " s): NMPC " + fmt("%.3g", nmpc_second) +
             " ms, MSAC's most " + fmt("%.3g", msac_second) + " ms",
         nmpc_second / msac_second);
  }

  const Scenario& base_;
  const FindingsSpec& spec_;
  const std::function<void(const std::string&)>& progress_;
  FindingsResult result_;
};

/// A Markdown table cell: "|" escaped so that "|u|" does not end the cell.
std::string cell(const std::string& s) {
  std::string out;
  for (char c : s) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

}  // namespace

void checkFindingsInput(const Scenario& base, const FindingsSpec& spec) {
  requirePlanar(base);
  if (base.reference.type != "square" && base.reference.type != "polyline")
    throw InputError("reference.type: \"" + base.reference.type +
                     "\" has no corners; the paper's findings are judged at a square's or a polyline's corners");
  if (spec.msac_variants.empty()) throw InputError("findings: expected at least one MSAC variant");
  if (spec.evaluations < 4) throw InputError("findings: --evaluations: expected at least 4 runs per tuning (a 2 x 2 grid)");
  for (const std::string& v : spec.msac_variants) parseControllerList("msac:" + v);
}

FindingsResult checkFindings(const Scenario& base, const FindingsSpec& spec,
                             const std::function<void(const std::string&)>& progress) {
  return Checker(base, spec, progress).run();
}

std::string findingsMarkdown(const Scenario& base, const FindingsResult& r) {
  std::ostringstream os;
  os << "# The paper's findings on " << base.name << "\n\n"
     << "The paper: T. Rybus, K. Seweryn and J. Z. Sąsiadek, \"Application of predictive control for manipulator "
        "mounted on a satellite\", Archives of Control Sciences 28(1), 2018, pp. 105–118. Tracking is judged by the "
        "rms end-effector error within ±"
     << base.simulation.corner_window << " s of each corner of the reference.\n\n## Conditions\n\n";
  for (size_t i = 0; i < r.conditions.size(); ++i) os << "- `" << r.conditions[i] << "`: " << r.descriptions[i] << ".\n";
  os << "\n## Findings\n\n| the paper's claim | where | condition | measured | holds here |\n|---|---|---|---|---|\n";
  for (const Finding& f : r.findings)
    os << "| " << cell(f.claim) << " | " << f.source << " | `" << f.condition << "` | " << cell(f.measured) << " | "
       << (!f.decided ? "not decided" : f.holds ? "yes" : "**no**") << " |\n";
  std::vector<StudyRow> rows;
  for (const FindingsRun& run : r.runs) rows.push_back({run.condition + " " + run.controller.label, run.run.metrics(), "", ""});
  os << "\n## Runs\n\nEach in its folder `<condition>/<controller>/`, a tuned one with its `tune.csv`.\n\n"
     << metricsTableMarkdown(rows) << "\n## Tuned gains\n\n";
  for (const FindingsRun& run : r.runs)
    if (!run.tune_csv.empty()) os << "- `" << run.condition << "` " << run.controller.label << ": " << run.tuned << "\n";
  return os.str();
}

std::string findingsCsv(const FindingsResult& r) {
  auto quoted = [](const std::string& s) {
    std::string out = "\"";
    for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
    return out + "\"";
  };
  std::string out = "claim,source,condition,measured,holds\n";
  for (const Finding& f : r.findings)
    out += quoted(f.claim) + "," + quoted(f.source) + "," + f.condition + "," + quoted(f.measured) + "," +
           (!f.decided ? "not decided" : f.holds ? "yes" : "no") + "\n";
  return out;
}

}  // namespace spacearm
