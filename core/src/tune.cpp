#include <spacearm/parameters.hpp>
#include <spacearm/study.hpp>
#include <spacearm/tune.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <numeric>
#include <sstream>

namespace spacearm {

namespace {

double parseNumber(const std::string& text, const std::string& what) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end || !std::isfinite(v)) throw InputError(what + ": expected a number, got \"" + text + "\"");
  return v;
}

std::string number(double v) {
  std::ostringstream os;
  os << std::setprecision(17) << v;
  return os.str();
}

/// The declared numbers a tuned key sets in s: the key itself, or every component of the
/// vector it names.
std::vector<Parameter> targets(const Scenario& s, const std::string& key) {
  std::vector<Parameter> out;
  for (Parameter& p : parametersOf(s))
    if ((p.key == key || (p.component() >= 0 && p.section() + "." + p.name() == key)) &&
        (p.type == Parameter::Type::Number))
      out.push_back(std::move(p));
  return out;
}

double objectiveOf(const Metrics& m, const std::string& objective) {
  if (objective == "corner_error") return m.corner_rms_error_m;
  if (objective == "late_error") return m.late_rms_error_m;
  return m.rms_error_m;
}


/// Search coordinates: each parameter's bounds mapped onto [0, 1] (in log for log scales).
struct Coordinates {
  const std::vector<TunedParameter>& params;
  std::vector<double> values(const std::vector<double>& z) const {
    std::vector<double> v(z.size());
    for (size_t i = 0; i < z.size(); ++i) {
      const TunedParameter& p = params[i];
      const double t = std::clamp(z[i], 0.0, 1.0);
      v[i] = p.log_scale ? std::exp(std::log(p.low) + t * (std::log(p.high) - std::log(p.low)))
                         : p.low + t * (p.high - p.low);
      if (t == 0.0) v[i] = p.low;  // the bounds exactly, not their round trip through log
      if (t == 1.0) v[i] = p.high;
    }
    return v;
  }
};

/// A run's merit for the search: the objective, raised in proportion to how far the peak
/// torque exceeds its bound, so the search turns back towards the feasible side; +inf for
/// a run that did not complete.
double merit(const TuneEvaluation& e, double bound) {
  if (e.status != "ok" || !std::isfinite(e.objective)) return std::numeric_limits<double>::infinity();
  const double excess = std::isfinite(bound) ? std::max(0.0, e.peak_torque / bound - 1.0) : 0.0;
  return e.objective * (1.0 + 100.0 * excess) + (excess > 0 ? excess : 0.0);
}

}  // namespace

double peakTorque(const Metrics& m) { return m.max_abs_torque_Nm.size() ? m.max_abs_torque_Nm.maxCoeff() : 0.0; }

TunedParameter parseTunedParameter(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) throw InputError("--vary " + text + ": expected KEY=LOW:HIGH[:linear]");
  TunedParameter p;
  p.key = text.substr(0, eq);
  std::vector<std::string> parts;
  std::stringstream ss(text.substr(eq + 1));
  for (std::string part; std::getline(ss, part, ':');) parts.push_back(part);
  if (parts.size() < 2 || parts.size() > 3) throw InputError("--vary " + text + ": expected KEY=LOW:HIGH[:linear]");
  p.low = parseNumber(parts[0], "--vary " + p.key + " low");
  p.high = parseNumber(parts[1], "--vary " + p.key + " high");
  if (parts.size() == 3) {
    if (parts[2] != "linear" && parts[2] != "log")
      throw InputError("--vary " + text + ": the scale is \"linear\" or \"log\", got \"" + parts[2] + "\"");
    p.log_scale = parts[2] == "log";
  }
  if (!(p.low < p.high)) throw InputError("--vary " + p.key + ": expected LOW < HIGH, got " + parts[0] + ":" + parts[1]);
  if (p.log_scale && !(p.low > 0))
    throw InputError("--vary " + p.key + ": a log scale needs LOW > 0 (or add :linear), got " + parts[0]);
  return p;
}

double parsePeakTorqueConstraint(const std::string& text) {
  const std::string prefix = "peak_torque<=";
  if (text.rfind(prefix, 0) != 0) throw InputError("--constraint " + text + ": expected peak_torque<=X (N m)");
  const double x = parseNumber(text.substr(prefix.size()), "--constraint peak_torque");
  if (!(x > 0)) throw InputError("--constraint " + text + ": expected a positive bound");
  return x;
}

std::vector<TunedParameter> defaultTunedParameters(const Scenario& s) {
  std::vector<std::string> keys;
  if (s.controller.type == "msac") keys = {"controller.gains.kp0", "controller.gains.kd0"};
  else if (s.controller.type == "nmpc") keys = {"controller.weights.ee_position", "controller.weights.ee_velocity"};
  else throw InputError("controller.type: \"" + s.controller.type + "\" has nothing to tune (nmpc or msac)");
  std::vector<TunedParameter> out;
  for (const auto& k : keys) {
    const std::vector<Parameter> t = targets(s, k);
    double v = 0;
    for (const Parameter& p : t) v = std::max(v, p.get(s));
    if (!(v > 0)) v = 1e-3;  // a weight switched off: search from a light one
    out.push_back({k, v / 10, v * 10, true});
  }
  return out;
}

Scenario withTunedValues(Scenario s, const std::vector<TunedParameter>& parameters, const std::vector<double>& values) {
  for (size_t i = 0; i < parameters.size(); ++i) {
    const std::vector<Parameter> t = targets(s, parameters[i].key);
    if (t.empty())
      throw InputError("--vary " + parameters[i].key + ": not a number of this scenario's " + s.controller.type +
                       " controller (see docs/scenario.md)");
    for (const Parameter& p : t) {
      const std::string refused = p.checkRange(values[i]);
      if (!refused.empty()) throw InputError("--vary " + p.key + ": expected " + refused + ", got " + number(values[i]));
      p.set(s, values[i]);
    }
  }
  return s;
}

TuneResult tune(const Scenario& base, const TuneSpec& spec, const std::function<void(size_t, const SimulationResult&)>& done,
                const std::function<void(size_t, const SpatialSimulation&)>& spatial_done) {
  const std::vector<TunedParameter>& params = spec.parameters;
  if (params.empty()) throw InputError("tune: no parameter to vary");
  const int d = static_cast<int>(params.size());
  // The bounds must be values the scenario admits: refused here, before anything runs.
  for (const auto& p : params) {
    withTunedValues(base, {p}, {p.low});
    withTunedValues(base, {p}, {p.high});
  }
  const Coordinates coords{params};
  TuneResult result;

  // Runs a batch of points (search coordinates) in parallel; returns their merits.
  auto evaluate = [&](const std::vector<std::vector<double>>& batch, const std::string& phase) {
    const size_t first = result.evaluations.size();
    std::vector<std::function<Scenario()>> points;
    for (const auto& z : batch) {
      TuneEvaluation e;
      e.values = coords.values(z);
      e.phase = phase;
      result.evaluations.push_back(e);
      const std::vector<double> values = e.values;
      points.push_back([&base, &params, values] { return withTunedValues(base, params, values); });
    }
    std::vector<StudyRow> rows(batch.size());
    StudyCallbacks cb;
    cb.done = [&](size_t i, const SimulationResult& run) {
      if (done) done(first + i, run);
    };
    cb.spatial_done = [&](size_t i, const SpatialSimulation& run) {
      if (spatial_done) spatial_done(first + i, run);
    };
    runStudy(points, rows, spec.jobs, "", cb);
    std::vector<double> merits;
    for (size_t i = 0; i < batch.size(); ++i) {
      TuneEvaluation& e = result.evaluations[first + i];
      e.status = rows[i].status;
      e.reason = rows[i].reason;
      e.metrics = rows[i].metrics;
      if (e.status == "ok" && !e.metrics.completed) {
        e.status = "failed";
        e.reason = "the run stopped early";
      }
      if (e.status == "ok") {
        e.objective = objectiveOf(e.metrics, spec.objective);
        e.peak_torque = peakTorque(e.metrics);
        e.feasible = !(e.peak_torque > spec.max_peak_torque);
      }
      merits.push_back(merit(e, spec.max_peak_torque));
    }
    return merits;
  };

  // 1. The grid.
  const int g = spec.grid_points > 0 ? spec.grid_points : (d <= 2 ? 5 : 3);
  std::vector<std::vector<double>> grid;
  std::vector<int> index(d, 0);
  for (bool more = true; more;) {
    std::vector<double> z(d);
    for (int i = 0; i < d; ++i) z[i] = g == 1 ? 0.5 : static_cast<double>(index[i]) / (g - 1);
    grid.push_back(z);
    more = false;
    for (int i = 0; i < d && !more; ++i) {
      if (++index[i] < g) more = true;
      else index[i] = 0;
    }
  }
  if (static_cast<int>(grid.size()) > spec.max_evaluations)
    throw InputError("tune: the grid of " + std::to_string(grid.size()) + " runs exceeds --evaluations " +
                     std::to_string(spec.max_evaluations));
  const std::vector<double> grid_merits = evaluate(grid, "grid");

  // 2. Nelder–Mead from the best grid point, a simplex of one grid step, clamped to the box.
  const size_t start = std::min_element(grid_merits.begin(), grid_merits.end()) - grid_merits.begin();
  const double step = g > 1 ? 1.0 / (g - 1) : 0.25;
  std::vector<std::vector<double>> simplex{grid[start]};
  std::vector<double> f{grid_merits[start]};
  auto clampBox = [](std::vector<double> z) {
    for (double& x : z) x = std::clamp(x, 0.0, 1.0);
    return z;
  };
  auto budgetLeft = [&] { return spec.max_evaluations - static_cast<int>(result.evaluations.size()); };
  // A point already run (the simplex starts on grid points) is not run again.
  auto one = [&](const std::vector<double>& z) {
    const std::vector<double> v = coords.values(z);
    for (const TuneEvaluation& e : result.evaluations)
      if (e.values == v) return merit(e, spec.max_peak_torque);
    return evaluate({z}, "nelder_mead").front();
  };
  for (int i = 0; i < d && budgetLeft() > 0; ++i) {
    std::vector<double> z = grid[start];
    z[i] += z[i] + step <= 1.0 ? step : -step;
    simplex.push_back(clampBox(z));
    f.push_back(one(simplex.back()));
  }
  // Points taken from earlier runs cost nothing, so the iterations are bounded too.
  for (int iteration = 0; static_cast<int>(simplex.size()) == d + 1 && budgetLeft() > 0 && iteration < 10 * spec.max_evaluations;
       ++iteration) {
    std::vector<size_t> order(d + 1);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return f[a] < f[b]; });
    const size_t best = order.front(), worst = order.back(), second = order[d - 1];
    // Converged: the simplex spans less than a thousandth of the box.
    double span = 0;
    for (int k = 0; k < d; ++k)
      for (const auto& z : simplex) span = std::max(span, std::abs(z[k] - simplex[best][k]));
    if (span < 1e-3) break;
    std::vector<double> centroid(d, 0.0);
    for (size_t j : order)
      if (j != worst)
        for (int k = 0; k < d; ++k) centroid[k] += simplex[j][k] / d;
    auto along = [&](double t) {
      std::vector<double> z(d);
      for (int k = 0; k < d; ++k) z[k] = centroid[k] + t * (simplex[worst][k] - centroid[k]);
      return clampBox(z);
    };
    const std::vector<double> reflected = along(-1.0);
    const double fr = one(reflected);
    if (fr < f[best] && budgetLeft() > 0) {
      const std::vector<double> expanded = along(-2.0);
      const double fe = one(expanded);
      simplex[worst] = fe < fr ? expanded : reflected;
      f[worst] = std::min(fe, fr);
    } else if (fr < f[second]) {
      simplex[worst] = reflected;
      f[worst] = fr;
    } else if (budgetLeft() > 0) {
      const bool outside = fr < f[worst];
      const std::vector<double> contracted = along(outside ? -0.5 : 0.5);
      const double fc = one(contracted);
      if (fc < std::min(fr, f[worst])) {
        simplex[worst] = contracted;
        f[worst] = fc;
      } else {
        // Shrink towards the best point.
        for (size_t j : order) {
          if (j == best || budgetLeft() <= 0) continue;
          for (int k = 0; k < d; ++k) simplex[j][k] = simplex[best][k] + 0.5 * (simplex[j][k] - simplex[best][k]);
          f[j] = one(simplex[j]);
        }
      }
    }
  }

  for (size_t i = 0; i < result.evaluations.size(); ++i) {
    const TuneEvaluation& e = result.evaluations[i];
    if (e.feasible && (result.best < 0 || e.objective < result.evaluations[result.best].objective))
      result.best = static_cast<int>(i);
  }
  return result;
}

std::string tuneCsv(const TuneSpec& spec, const TuneResult& result) {
  std::vector<std::string> keys{"evaluation", "phase"};
  for (const auto& p : spec.parameters) keys.push_back(p.key);
  keys.insert(keys.end(), {"objective_" + spec.objective + "_m", "peak_torque_Nm", "feasible"});
  std::vector<StudyRow> rows;
  std::vector<std::vector<std::string>> values;
  for (size_t i = 0; i < result.evaluations.size(); ++i) {
    const TuneEvaluation& e = result.evaluations[i];
    rows.push_back({"tune", e.metrics, e.status, e.reason});
    std::vector<std::string> v{std::to_string(i), e.phase};
    for (double x : e.values) v.push_back(number(x));
    v.push_back(e.status == "ok" ? number(e.objective) : "");
    v.push_back(e.status == "ok" ? number(e.peak_torque) : "");
    v.push_back(e.feasible ? "true" : "false");
    values.push_back(v);
  }
  return metricsTableCsv(rows, keys, values);
}

}  // namespace spacearm
