#include <spacearm/controller.hpp>
#include <spacearm/study.hpp>
#include <spacearm/spatial_simulation.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <functional>
#include <iomanip>
#include <sstream>
#include <thread>

namespace spacearm {

std::string ControllerChoice::folder() const {
  std::string f = label;
  for (char& c : f)
    if (c == ':' || c == '/') c = '_';
  return f;
}

namespace {
bool isRegistered(const std::string& type) {
  const std::vector<std::string> types = registeredControllers();
  return std::find(types.begin(), types.end(), type) != types.end();
}
/// "nmpc, msac:VARIANT, pd": what --controllers takes.
std::string registeredList() {
  std::string out;
  for (const std::string& t : registeredControllers()) out += (out.empty() ? "" : ", ") + t + (t == "msac" ? ":VARIANT" : "");
  return out;
}
}  // namespace

std::vector<ControllerChoice> parseControllerList(const std::string& list) {
  std::vector<ControllerChoice> out;
  std::stringstream ss(list);
  std::string item;
  const std::vector<std::string> variants = {"geometric_transpose", "geometric_inverse", "dynamic_transpose",
                                             "dynamic_inverse"};
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    ControllerChoice c;
    c.label = item;
    const auto colon = item.find(':');
    c.type = item.substr(0, colon);
    if (c.type == "msac") {
      c.jacobian = colon == std::string::npos ? "dynamic_inverse" : item.substr(colon + 1);
      if (std::find(variants.begin(), variants.end(), c.jacobian) == variants.end())
        throw InputError("--controllers: \"" + item + "\": expected msac:geometric_transpose, msac:geometric_inverse, "
                         "msac:dynamic_transpose or msac:dynamic_inverse");
    } else if (c.type != "none" && !isRegistered(c.type)) {
      throw InputError("--controllers: \"" + item + "\": expected " + registeredList() + " or none");
    } else if (colon != std::string::npos) {
      throw InputError("--controllers: \"" + item + "\": only msac takes a variant");
    }
    out.push_back(c);
  }
  if (out.empty()) throw InputError("--controllers: expected a comma-separated list, e.g. nmpc,msac:dynamic_inverse");
  return out;
}

std::vector<ControllerChoice> paperControllers() {
  return parseControllerList("nmpc,msac:geometric_transpose,msac:geometric_inverse,msac:dynamic_transpose,msac:dynamic_inverse");
}

Scenario withController(Scenario s, const ControllerChoice& c) {
  // An NMPC brought in for a scenario of another controller has its default weights, which
  // leave a redundant arm's torques undetermined: it gets the light torque weight an arm
  // gains with a third link.
  NmpcWeights& W = s.controller.nmpc.weights;
  const int determined = s.spatial ? 3 : 2;
  if (c.type == "nmpc" && s.controller.type != "nmpc" && s.joints() > determined && !W.weighsEveryTorque())
    W.torques = kRedundancyTorqueWeight;
  s.controller.type = c.type;
  if (c.type == "msac") s.controller.msac.jacobian = c.jacobian;
  s.name += " [" + c.label + "]";
  return s;
}

namespace {
std::string fmt(double x, int precision = 4) {
  std::ostringstream os;
  os << std::setprecision(precision) << x;
  return os.str();
}

struct Column {
  std::string header_csv, header_md;
  std::function<double(const Metrics&)> number;
  int precision = 4;  ///< significant digits; 0 for a count
  std::string value(const Metrics& m) const {
    return precision == 0 ? std::to_string(static_cast<long long>(number(m))) : fmt(number(m), precision);
  }
};

std::vector<Column> columns(int joints) {
  std::vector<Column> c = {
      {"rms_error_mm", "rms error [mm]", [](const Metrics& m) { return m.rms_error_m * 1e3; }},
      {"max_error_mm", "max error [mm]", [](const Metrics& m) { return m.max_error_m * 1e3; }},
      {"corner_rms_error_mm", "corner rms [mm]", [](const Metrics& m) { return m.corner_rms_error_m * 1e3; }},
      {"corner_max_error_mm", "corner max [mm]", [](const Metrics& m) { return m.corner_max_error_m * 1e3; }},
      {"late_max_error_mm", "max after start [mm]", [](const Metrics& m) { return m.late_max_error_m * 1e3; }},
  };
  for (int i = 0; i < joints; ++i)
    c.push_back({"max_abs_u" + std::to_string(i + 1) + "_Nm", "max abs(u" + std::to_string(i + 1) + ") [N m]",
                 [i](const Metrics& m) { return i < m.max_abs_torque_Nm.size() ? m.max_abs_torque_Nm[i] : 0.0; }});
  c.push_back({"min_sigma_J_m", "min σ(J*) [m]", [](const Metrics& m) { return m.min_dynamic_singular_value; }, 4});
  c.push_back({"effort", "effort [N² m² s]", [](const Metrics& m) { return m.effort; }});
  c.push_back({"max_torque_rate", "max torque rate [N m/s]", [](const Metrics& m) { return m.max_torque_rate; }});
  c.push_back({"ctrl_median_ms", "ctrl median [ms]", [](const Metrics& m) { return m.ctrl_median_ms; }, 3});
  c.push_back({"ctrl_p95_ms", "ctrl p95 [ms]", [](const Metrics& m) { return m.ctrl_p95_ms; }, 3});
  c.push_back({"ctrl_max_ms", "ctrl max [ms]", [](const Metrics& m) { return m.ctrl_max_ms; }, 3});
  c.push_back({"iterations_mean", "iterations/call", [](const Metrics& m) { return m.iterations_mean; }, 3});
  c.push_back({"failed_steps", "failed calls", [](const Metrics& m) { return double(m.failures); }, 0});
  c.push_back({"real_time_factor", "real-time factor", [](const Metrics& m) { return m.real_time_factor; }, 3});
  return c;
}
}  // namespace

std::vector<MetricName> metricNames(int joints) {
  std::vector<MetricName> out;
  for (const auto& c : columns(joints)) out.push_back({c.header_csv, c.header_md});
  return out;
}

double metricValue(const Metrics& m, const std::string& csv_name) {
  for (const auto& c : columns(static_cast<int>(m.max_abs_torque_Nm.size())))
    if (c.header_csv == csv_name) return c.number(m);
  return std::nan("");
}

namespace {

int jointsOf(const std::vector<StudyRow>& rows) {
  int n = 0;
  for (const auto& r : rows) n = std::max(n, static_cast<int>(r.metrics.max_abs_torque_Nm.size()));
  return n;
}

bool withStatus(const std::vector<StudyRow>& rows) {
  for (const auto& r : rows)
    if (!r.status.empty()) return true;
  return false;
}

/// A metric's cell: empty for a point that did not run to its end; in a CSV table, every
/// digit (the table can be read back exactly).
std::string cell(const Column& c, const StudyRow& r, bool exact = false) {
  if (!(r.status.empty() || r.status == "ok")) return std::string();
  if (!exact || c.precision == 0) return c.value(r.metrics);
  std::ostringstream os;
  os << std::setprecision(17) << c.number(r.metrics);
  return os.str();
}

std::string csvQuoted(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (const char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch == '\n' ? ' ' : ch);
  return q + "\"";
}

}  // namespace

std::string metricsTableCsv(const std::vector<StudyRow>& rows, const std::vector<std::string>& keys,
                            const std::vector<std::vector<std::string>>& key_values) {
  const auto cols = columns(jointsOf(rows));
  const bool status = withStatus(rows);
  std::ostringstream os;
  os << "controller";
  for (const auto& k : keys) os << "," << k;
  if (status) os << ",status,reason";
  for (const auto& c : cols) os << "," << c.header_csv;
  os << "\n";
  for (size_t r = 0; r < rows.size(); ++r) {
    os << rows[r].label;
    if (r < key_values.size())
      for (const auto& v : key_values[r]) os << "," << v;
    if (status) os << "," << rows[r].status << "," << csvQuoted(rows[r].reason);
    for (const auto& c : cols) os << "," << cell(c, rows[r], true);
    os << "\n";
  }
  return os.str();
}

std::string metricsTableMarkdown(const std::vector<StudyRow>& rows, const std::vector<std::string>& keys,
                                 const std::vector<std::vector<std::string>>& key_values) {
  const auto cols = columns(jointsOf(rows));
  const bool status = withStatus(rows);
  std::ostringstream os;
  os << "| controller |";
  for (const auto& k : keys) os << " " << k << " |";
  if (status) os << " status |";
  for (const auto& c : cols) os << " " << c.header_md << " |";
  os << "\n|---|";
  for (size_t i = 0; i < keys.size() + cols.size() + (status ? 1 : 0); ++i) os << "---:|";
  os << "\n";
  for (size_t r = 0; r < rows.size(); ++r) {
    os << "| " << rows[r].label << " |";
    if (r < key_values.size())
      for (const auto& v : key_values[r]) os << " " << v << " |";
    if (status) os << " " << rows[r].status << " |";
    for (const auto& c : cols) os << " " << cell(c, rows[r]) << " |";
    os << "\n";
  }
  // Why the points that did not run to their end stopped.
  if (status)
    for (size_t r = 0; r < rows.size(); ++r)
      if (rows[r].status != "ok") os << "\npoint " << r << " (" << rows[r].status << "): " << rows[r].reason << "\n";
  return os.str();
}

SweepAxis parseSweepAxis(const std::string& spec) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size())
    throw InputError("--grid " + spec + ": expected key.path=v1,v2,...");
  SweepAxis a;
  a.key = spec.substr(0, eq);
  // Values split at commas outside brackets, so [1,2] stays one value.
  std::string cur;
  int depth = 0;
  for (char c : spec.substr(eq + 1)) {
    if (c == '[') ++depth;
    if (c == ']') --depth;
    if (c == ',' && depth == 0) {
      a.values.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  a.values.push_back(cur);
  for (const auto& x : a.values)
    if (x.empty()) throw InputError("--grid " + spec + ": empty value");
  return a;
}

std::vector<std::vector<std::string>> sweepPoints(const std::vector<SweepAxis>& axes) {
  std::vector<std::vector<std::string>> points{{}};
  for (const auto& a : axes) {
    std::vector<std::vector<std::string>> next;
    for (const auto& p : points)
      for (const auto& v : a.values) {
        auto q = p;
        q.push_back(a.key + "=" + v);
        next.push_back(q);
      }
    points = next;
  }
  return points;
}

namespace {

using nlohmann::json;

std::string exact(double v) {
  std::ostringstream os;
  os << std::setprecision(17) << v;
  return os.str();
}

/// Every numeric leaf of root at `path` ("*" for each index of an array), with its key.
void expand(const json& node, const std::vector<std::string>& parts, size_t i, const std::string& done,
            std::vector<std::pair<std::string, double>>& out, const std::string& what) {
  auto fail = [&](const std::string& why) { throw InputError(what + ": " + why); };
  if (i == parts.size()) {
    if (!node.is_number()) fail(done + " is not a number in the scenario");
    out.push_back({done, node.get<double>()});
    return;
  }
  const std::string& p = parts[i];
  const std::string prefix = done.empty() ? "" : done + ".";
  if (node.is_array()) {
    if (p == "*") {
      for (size_t k = 0; k < node.size(); ++k) expand(node[k], parts, i + 1, prefix + std::to_string(k), out, what);
      return;
    }
    char* end = nullptr;
    const long k = std::strtol(p.c_str(), &end, 10);
    if (*end || k < 0 || k >= static_cast<long>(node.size())) fail(prefix + p + ": no such index");
    expand(node[k], parts, i + 1, prefix + p, out, what);
  } else if (node.is_object() && node.contains(p)) {
    expand(node[p], parts, i + 1, prefix + p, out, what);
  } else {
    fail(prefix + p + " is not a key of the scenario");
  }
}

}  // namespace

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos)), hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

MonteCarloDraw monteCarloDraw(const Scenario& s, unsigned seed, int run) {
  json root = json::parse(scenarioToJson(s));
  MonteCarloDraw d;
  // Uncertainty of the plant without a plant section: the plant starts as the model.
  bool needs_plant = false;
  for (const auto& p : s.uncertainty.parameters) needs_plant = needs_plant || p.key.rfind("plant.", 0) == 0;
  if (needs_plant && !root.contains("plant")) {
    root["plant"] = root["system"];
    d.overrides.push_back("plant=" + root["plant"].dump());
  }
  std::seed_seq seq{seed, static_cast<unsigned>(run), 0x5a17u};
  std::mt19937_64 rng(seq);
  for (size_t i = 0; i < s.uncertainty.parameters.size(); ++i) {
    const UncertainParameter& p = s.uncertainty.parameters[i];
    const std::string what = "uncertainty.parameters." + std::to_string(i) + ".key";
    std::vector<std::string> parts;
    std::stringstream ss(p.key);
    for (std::string part; std::getline(ss, part, '.');) parts.push_back(part);
    std::vector<std::pair<std::string, double>> leaves;
    expand(root, parts, 0, "", leaves, what);
    for (const auto& [key, nominal] : leaves) {
      double x = 0;
      if (p.distribution == "uniform") x = std::uniform_real_distribution<double>(p.low, p.high)(rng);
      else x = std::normal_distribution<double>(p.mean, p.std)(rng);
      if (p.relative && nominal == 0) throw InputError(what + ": a relative spread of " + key + ", which is 0");
      const double v = p.distribution == "lognormal" ? (p.relative ? nominal * std::exp(x) : std::exp(x))
                       : p.relative                  ? nominal * (1 + x)
                                                     : nominal + x;
      d.keys.push_back(key);
      d.values.push_back(v);
      d.overrides.push_back(key + "=" + exact(v));
    }
  }
  if (s.uncertainty.noise_seed) d.overrides.push_back("disturbances.seed=" + std::to_string(s.disturbances.seed + run));
  return d;
}

namespace {

std::vector<StudyGroup> labelled(const std::vector<StudyRow>& rows, const std::vector<Column>& cols) {
  std::vector<StudyGroup> out;
  for (const auto& r : rows) {
    auto it = std::find_if(out.begin(), out.end(), [&](const StudyGroup& l) { return l.label == r.label; });
    if (it == out.end()) {
      StudyGroup g;
      g.label = r.label;
      for (const auto& c : cols) g.names.push_back(c.header_csv);
      g.values.resize(cols.size());
      out.push_back(std::move(g));
      it = out.end() - 1;
    }
    if (!(r.status.empty() || r.status == "ok")) {
      ++it->failed;
      continue;
    }
    for (size_t c = 0; c < cols.size(); ++c) it->values[c].push_back(cols[c].number(r.metrics));
    ++it->runs;
  }
  return out;
}

struct Spread {
  double p5, p50, p95, max;
};

Spread spread(std::vector<double> v) {
  if (v.empty()) v.push_back(std::nan(""));
  return {percentile(v, 0.05), percentile(v, 0.5), percentile(v, 0.95), *std::max_element(v.begin(), v.end())};
}

std::string percentilesJson(const std::vector<std::string>& headers, const std::vector<StudyGroup>& groups) {
  json out = json::object();
  for (const StudyGroup& g : groups) {
    json metrics = json::object();
    for (size_t c = 0; c < headers.size(); ++c) {
      const Spread s = spread(g.values[c]);
      metrics[headers[c]] = {{"p5", s.p5}, {"p50", s.p50}, {"p95", s.p95}, {"max", s.max}};
    }
    out[g.label] = {{"runs", g.runs}, {"metrics", metrics}};
  }
  return out.dump(2) + "\n";
}

std::string percentilesMarkdown(const std::vector<std::string>& headers, const std::vector<StudyGroup>& groups,
                                const std::vector<std::string>& metrics) {
  std::ostringstream os;
  os << "| controller | runs |";
  for (const auto& m : metrics) os << " " << m << " p50 | p95 | max |";
  os << "\n|---|---:|";
  for (size_t i = 0; i < metrics.size(); ++i) os << "---:|---:|---:|";
  os << "\n";
  for (const StudyGroup& g : groups) {
    os << "| " << g.label << " | " << g.runs << " |";
    for (const auto& m : metrics)
      for (size_t c = 0; c < headers.size(); ++c)
        if (headers[c] == m) {
          const Spread s = spread(g.values[c]);
          os << " " << fmt(s.p50) << " | " << fmt(s.p95) << " | " << fmt(s.max) << " |";
        }
    os << "\n";
  }
  return os.str();
}

std::vector<std::string> headersOf(const std::vector<Column>& cols) {
  std::vector<std::string> h;
  for (const auto& c : cols) h.push_back(c.header_csv);
  return h;
}

/// The cells of one CSV line (quoted cells as metricsTableCsv writes them).
std::vector<std::string> csvCells(const std::string& line) {
  std::vector<std::string> cells(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char ch = line[i];
    if (quoted) {
      if (ch == '"' && i + 1 < line.size() && line[i + 1] == '"') cells.back() += '"', ++i;
      else if (ch == '"') quoted = false;
      else cells.back() += ch;
    } else if (ch == '"') {
      quoted = true;
    } else if (ch == ',') {
      cells.emplace_back();
    } else {
      cells.back() += ch;
    }
  }
  return cells;
}

}  // namespace

std::string metricsPercentilesJson(const std::vector<StudyRow>& rows) {
  const auto cols = columns(jointsOf(rows));
  return percentilesJson(headersOf(cols), labelled(rows, cols));
}

std::string metricsPercentilesMarkdown(const std::vector<StudyRow>& rows, const std::vector<std::string>& metrics) {
  const auto cols = columns(jointsOf(rows));
  return percentilesMarkdown(headersOf(cols), labelled(rows, cols), metrics);
}

std::vector<StudyGroup> studyGroups(const std::vector<StudyRow>& rows) { return labelled(rows, columns(jointsOf(rows))); }

const std::vector<double>* StudyGroup::metric(const std::string& name) const {
  for (size_t c = 0; c < names.size(); ++c)
    if (names[c] == name) return &values[c];
  return nullptr;
}

std::vector<StudyGroup> studyGroupsFromCsv(const std::string& csv) {
  std::istringstream in(csv);
  std::string line;
  if (!std::getline(in, line)) throw InputError("the study table is empty");
  const std::vector<std::string> header = csvCells(line);
  const auto status = std::find(header.begin(), header.end(), "status");
  const auto first_metric = std::find(header.begin(), header.end(), "rms_error_mm");
  if (status == header.end() || first_metric == header.end())
    throw InputError("the study table has no status or rms_error_mm column");
  const size_t status_at = status - header.begin(), metrics_at = first_metric - header.begin();
  const std::vector<std::string> names(first_metric, header.end());
  std::vector<StudyGroup> groups;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const auto cells = csvCells(line);
    if (cells.size() != header.size()) throw InputError("a row of the study table has " + std::to_string(cells.size()) +
                                                        " cells, the header " + std::to_string(header.size()));
    auto it = std::find_if(groups.begin(), groups.end(), [&](const StudyGroup& g) { return g.label == cells[0]; });
    if (it == groups.end()) {
      groups.push_back({cells[0], names, std::vector<std::vector<double>>(names.size()), 0, 0});
      it = groups.end() - 1;
    }
    if (cells[status_at] != "ok") {
      ++it->failed;
      continue;
    }
    for (size_t c = 0; c < names.size(); ++c) it->values[c].push_back(std::strtod(cells[metrics_at + c].c_str(), nullptr));
    ++it->runs;
  }
  return groups;
}

StudySummary summariseStudyCsv(const std::string& csv, const std::vector<std::string>& metrics) {
  const std::vector<StudyGroup> groups = studyGroupsFromCsv(csv);
  const std::vector<std::string> names = groups.empty() ? std::vector<std::string>{} : groups.front().names;
  return {percentilesJson(names, groups), percentilesMarkdown(names, groups, metrics)};
}

void runStudy(const std::vector<std::function<Scenario()>>& points, std::vector<StudyRow>& rows, int jobs,
              const std::string& scenario_path, const StudyCallbacks& cb) {
  rows.resize(points.size());
  const std::string prefix = scenario_path + ": ";
  auto reason = [&](const std::exception& e) {
    std::string r = e.what();
    if (!scenario_path.empty() && r.rfind(prefix, 0) == 0) r.erase(0, prefix.size());
    return r;
  };
  auto over = [&](bool failed) {
    if (cb.progress) cb.progress(failed);
  };
  std::atomic<size_t> next{0};
  auto worker = [&] {
    for (size_t i = next++; i < points.size(); i = next++) {
      StudyRow& row = rows[i];
      if (cb.cancel && cb.cancel->load()) {
        row.status = "cancelled";
        row.reason = "the study was stopped before this point ran";
        over(true);
        continue;
      }
      row.status = "ok";
      // Runs a made simulation of either kind into the row; whether it ran (not skipped).
      auto runMade = [&](auto& sim, const auto& finish) {
        if (cb.skip && cb.skip(i, sim.scenario(), sim.controller().name())) return;
        try {
          sim.run();
          finish(sim);
          if (!sim.fault().empty()) {
            row.status = "failed";
            row.reason = sim.fault();
          }
        } catch (const std::exception& e) {
          row.status = "failed";
          row.reason = reason(e);
        }
      };
      try {
        Scenario scenario = points[i]();
        if (scenario.spatial) {
          SpatialSimulation sim(scenario);
          runMade(sim, [&](const SpatialSimulation& done) {
            row.metrics = done.metrics();
            if (cb.spatial_done) cb.spatial_done(i, done);
          });
        } else {
          Simulation sim(scenario);
          runMade(sim, [&](Simulation& done) {
            // The metrics once: result() computes them too.
            const SimulationResult run = cb.done ? done.result() : SimulationResult();
            row.metrics = cb.done ? run.metrics() : done.metrics();
            if (cb.done) cb.done(i, run);
          });
        }
      } catch (const InputError& e) {
        row.status = "invalid";
        row.reason = reason(e);
      }
      over(row.status != "ok");
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < std::min<int>(std::max(1, jobs), static_cast<int>(points.size())); ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
}

}  // namespace spacearm
