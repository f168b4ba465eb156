#include <spacearm/study.hpp>

#include <algorithm>
#include <functional>
#include <iomanip>
#include <sstream>

namespace spacearm {

std::string ControllerChoice::folder() const {
  std::string f = label;
  for (char& c : f)
    if (c == ':' || c == '/') c = '_';
  return f;
}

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
    } else if (c.type != "nmpc" && c.type != "none") {
      throw InputError("--controllers: \"" + item + "\": expected nmpc, msac:VARIANT or none");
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
  s.controller.type = c.type;
  if (c.type == "msac") s.controller.jacobian = c.jacobian;
  s.name += " [" + c.label + "]";
  return s;
}

namespace {
struct Column {
  std::string header_csv, header_md;
  std::function<std::string(const Metrics&)> value;
};

std::string fmt(double x, int precision = 4) {
  std::ostringstream os;
  os << std::setprecision(precision) << x;
  return os.str();
}

std::vector<Column> columns(int joints) {
  std::vector<Column> c = {
      {"rms_error_mm", "rms error [mm]", [](const Metrics& m) { return fmt(m.rms_error_m * 1e3); }},
      {"max_error_mm", "max error [mm]", [](const Metrics& m) { return fmt(m.max_error_m * 1e3); }},
      {"corner_rms_error_mm", "corner rms [mm]", [](const Metrics& m) { return fmt(m.corner_rms_error_m * 1e3); }},
      {"corner_max_error_mm", "corner max [mm]", [](const Metrics& m) { return fmt(m.corner_max_error_m * 1e3); }},
      {"late_max_error_mm", "max after start [mm]", [](const Metrics& m) { return fmt(m.late_max_error_m * 1e3); }},
  };
  for (int i = 0; i < joints; ++i)
    c.push_back({"max_abs_u" + std::to_string(i + 1) + "_Nm", "max abs(u" + std::to_string(i + 1) + ") [N m]",
                 [i](const Metrics& m) { return fmt(m.max_abs_torque_Nm[i]); }});
  c.push_back({"effort", "effort [N² m² s]", [](const Metrics& m) { return fmt(m.effort); }});
  c.push_back({"max_torque_rate", "max torque rate [N m/s]", [](const Metrics& m) { return fmt(m.max_torque_rate); }});
  c.push_back({"ctrl_median_ms", "ctrl median [ms]", [](const Metrics& m) { return fmt(m.ctrl_median_ms, 3); }});
  c.push_back({"ctrl_p95_ms", "ctrl p95 [ms]", [](const Metrics& m) { return fmt(m.ctrl_p95_ms, 3); }});
  c.push_back({"ctrl_max_ms", "ctrl max [ms]", [](const Metrics& m) { return fmt(m.ctrl_max_ms, 3); }});
  c.push_back({"iterations_mean", "iterations/call", [](const Metrics& m) { return fmt(m.iterations_mean, 3); }});
  c.push_back({"failed_steps", "failed calls", [](const Metrics& m) { return std::to_string(m.failures); }});
  c.push_back({"real_time_factor", "real-time factor", [](const Metrics& m) { return fmt(m.real_time_factor, 3); }});
  return c;
}
}  // namespace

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

/// A metric's cell: empty for a point that did not run to its end.
std::string cell(const Column& c, const StudyRow& r) {
  return r.status.empty() || r.status == "ok" ? c.value(r.metrics) : std::string();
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
    for (const auto& c : cols) os << "," << cell(c, rows[r]);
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

}  // namespace spacearm
