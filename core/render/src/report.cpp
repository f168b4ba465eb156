// The report of runs: what they say, their parameters, plots and snapshots, as a document
// (document.hpp) written to report.html and report.pdf.
#include <spacearm/render/report.hpp>

#include <spacearm/dynamics.hpp>
#include <spacearm/parameters.hpp>
#include <spacearm/render/scene3d.hpp>
#include <spacearm/spatial_simulation.hpp>

#include "canvas.hpp"
#include "document.hpp"
#include "files.hpp"
#include "geometry3d.hpp"
#include "inset.hpp"
#include "plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <sstream>

namespace spacearm::render {
namespace {

using namespace detail;

// ---------------------------------------------------------------------------------------
// What the runs say.

struct RunData {
  std::string label;
  const Scenario* scenario = nullptr;  // the run's own, resolved
  const SimulationResult* sim = nullptr;        // a planar run
  const SpatialSimulation* spatial = nullptr;   // or a spatial one
  Metrics m;
  std::uint32_t colour = 0;
  std::vector<double> t, err_mm, ctrl_ms;
  // The end-effector path in the path plot's coordinates: the world x, y of a planar run,
  // the reference plane's (e₁, e₂) of a spatial one, which also records the distance from
  // that plane.
  std::vector<double> ex, ey, off_plane_mm;
  std::vector<Vector2d> ref_path;  // the reference in the same coordinates
  std::vector<double> key_times;
  std::vector<std::string> warnings;
  double end_time = 0;
  int joints = 0;
  std::vector<std::vector<double>> u;  // per joint
  VectorXd limit;
  std::vector<double> at_limit;  // fraction of the instants at the limit, per joint
  double any_at_limit = 0;       // fraction of the instants with some joint at its limit
  bool hits_limit = false;
};

/// What both kinds of run record alike: errors, controller times and torques, and the path
/// through `toPlot` (an end-effector point to its path-plot coordinates).
template <class Samples, class ToPlot>
void gatherSamples(RunData& d, const Samples& samples, ToPlot toPlot) {
  const int n = d.joints;
  d.u.assign(n, {});
  d.at_limit.assign(n, 0);
  int any = 0;
  for (const auto& s : samples) {
    d.t.push_back(s.t);
    d.err_mm.push_back(s.has_ee_ref ? 1000.0 * (s.ee - s.ee_ref).norm() : std::nan(""));
    d.ctrl_ms.push_back(s.ctrl_ms);
    toPlot(s.ee);
    bool hit = false;
    for (int j = 0; j < n && j < s.u.size(); ++j) {
      d.u[j].push_back(s.u[j]);
      if (j < d.limit.size() && d.limit[j] > 0 && std::abs(s.u[j]) >= d.limit[j] * (1 - 1e-6)) {
        d.at_limit[j] += 1;
        hit = true;
      }
    }
    any += hit;
  }
  if (!samples.empty()) {
    for (auto& f : d.at_limit) f /= samples.size();
    d.any_at_limit = static_cast<double>(any) / samples.size();
  }
  d.hits_limit = any > 0;
}

RunData gather(const ReportRun& r, int index) {
  RunData d;
  d.label = r.label.empty() ? "run " + std::to_string(index + 1) : r.label;
  d.colour = Palette::run(index);
  if (r.spatial) {
    const SpatialSimulation& sim = *r.spatial;
    d.spatial = &sim;
    d.scenario = &sim.scenario();
    d.m = sim.metrics();
    d.warnings = sim.warnings();
    d.end_time = sim.time();
    d.key_times = sim.reference().keyTimes();
    d.ref_path = sim.reference().planePath();
    const SpatialSystem& sys = *d.scenario->spatial;
    d.joints = sys.joints();
    d.limit = sys.torque_limit;
    const SpatialReference& ref = sim.reference();
    auto toPlot = [&](const Vector3d& p) {
      const Vector3d e = ref.planeCoordinates(p);
      d.ex.push_back(e.x());
      d.ey.push_back(e.y());
      d.off_plane_mm.push_back(1000 * e.z());
    };
    gatherSamples(d, sim.samples(), toPlot);
    // The final state closes the path.
    if (!sim.samples().empty() && sim.time() > sim.samples().back().t)
      toPlot(kinematics(d.scenario->spatialPlant(), sim.state().q).ee);
    return d;
  }
  d.sim = r.run;
  d.scenario = &r.run->scenario();
  d.m = r.run->metrics();
  d.warnings = r.run->warnings();
  d.end_time = r.run->endTime();
  d.key_times = r.run->reference().keyTimes();
  d.ref_path = r.run->reference().path();
  const auto& sc = *d.scenario;
  d.joints = sc.system.joints();
  d.limit = sc.system.torque_limit;
  auto toPlot = [&](const Vector2d& p) {
    d.ex.push_back(p.x());
    d.ey.push_back(p.y());
  };
  gatherSamples(d, r.run->samples(), toPlot);
  if (!r.run->samples().empty() && r.run->endTime() > r.run->samples().back().t)
    toPlot(endEffector(sc.plantSystem(), r.run->endState().q));
  return d;
}

std::string jacobianName(const std::string& j) {
  if (j == "geometric_transpose") return "transpose of the geometric Jacobian";
  if (j == "geometric_inverse") return "inverse of the geometric Jacobian";
  if (j == "dynamic_transpose") return "transpose of the dynamic Jacobian";
  if (j == "dynamic_inverse") return "inverse of the dynamic Jacobian";
  return j;
}

std::string controllerSummary(const Scenario& s) {
  const ControllerSpec& c = s.controller;
  std::ostringstream os;
  if (c.type == "nmpc") {
    const NmpcWeights& w = c.nmpc.weights;
    const bool spatial = s.spatial.has_value();
    os << "NMPC: T " << sig(c.nmpc.horizon) << " s, N " << c.nmpc.intervals << ", W diag(" << sig(w.ee_position.x()) << ", "
       << sig(w.ee_position.y()) << (spatial ? ", " + sig(w.ee_position_z) : std::string()) << ")";
    if (c.nmpc.weights.torques > 0) os << ", torque weight " << sig(c.nmpc.weights.torques);
    if (c.nmpc.weights.torque_increments > 0) os << ", increment weight " << sig(c.nmpc.weights.torque_increments);
    if (c.nmpc.weights.torque_rate > 0) os << ", rate weight " << sig(c.nmpc.weights.torque_rate);
    if (w.ee_velocity.maxCoeff() > 0 || (spatial && w.ee_velocity_z > 0))
      os << ", velocity diag(" << sig(w.ee_velocity.x()) << ", " << sig(w.ee_velocity.y())
         << (spatial ? ", " + sig(w.ee_velocity_z) : std::string()) << ")";
    // Kept short: the table does not wrap.
    os << "; " << (c.nmpc.solver.method == "rti" ? "RTI" : c.nmpc.solver.method == "sqp" ? "SQP" : "Ipopt") << ", "
       << (spatial ? "full spatial" : c.nmpc.solver.prediction) << " model, ";
    if (c.nmpc.solver.budget == "wall_clock")
      os << "≤ " << c.nmpc.solver.max_iterations << " it. / " << sig(c.nmpc.solver.max_time_ms) << " ms";
    else
      os << "≤ " << c.nmpc.solver.max_iterations << " iterations";
  } else if (c.type == "msac") {
    os << "MSAC (" << jacobianName(c.msac.jacobian) << "): Kp0 " << sig(c.msac.gains.kp0) << ", Kd0 " << sig(c.msac.gains.kd0)
       << ", α " << sig(c.msac.gains.alpha) << ", σ " << sig(c.msac.gains.sigma);
  } else if (c.type == "open_loop") {
    os << "open loop from " << c.torques_file;
  } else {
    os << controllerDisplayName(c);
  }
  os << "; control period " << sig(1000 * s.simulation.control_period) << " ms";
  return os.str();
}

// ---------------------------------------------------------------------------------------
// Content.

Table metricsTable(const std::vector<RunData>& runs) {
  Table t;
  t.header.push_back({"Metric", kInk, true});
  for (const auto& r : runs) t.header.push_back({r.label, r.colour, true});
  t.widths.push_back(2.3);
  for (std::size_t i = 0; i < runs.size(); ++i) t.widths.push_back(1.0);
  const bool compare = runs.size() > 1;
  // lower: -1 lower is better, +1 higher is better, 0 no ranking.
  auto row = [&](const std::string& name, int better, auto value, auto text) {
    std::vector<Cell> cells{{name}};
    std::vector<double> v;
    for (const auto& r : runs) v.push_back(value(r));
    const std::size_t bi = better < 0 ? std::min_element(v.begin(), v.end()) - v.begin()
                                      : std::max_element(v.begin(), v.end()) - v.begin();
    const double best = v[bi];
    std::vector<std::string> shown;
    for (std::size_t i = 0; i < runs.size(); ++i) shown.push_back(text(runs[i], v[i]));
    // The best, and whatever ties with it as printed or within 1%; nothing when all tie.
    auto ties = [&](std::size_t i) { return shown[i] == shown[bi] || std::abs(v[i] - best) <= 0.01 * std::abs(best); };
    bool allTie = true;
    for (std::size_t i = 0; i < runs.size(); ++i) allTie &= ties(i);
    for (std::size_t i = 0; i < runs.size(); ++i) {
      Cell c{shown[i]};
      if (compare && better != 0 && !allTie && ties(i)) {
        c.colour = kGood;
        c.bold = true;
      }
      cells.push_back(c);
    }
    t.rows.push_back(cells);
  };
  auto section = [&](const std::string& name) {
    t.sections.push_back(static_cast<int>(t.rows.size()));
    t.rows.push_back({{name, kAccent, true}});
  };
  auto plain = [](const char* f) { return [f](const RunData&, double v) { return fmt(f, v); }; };
  auto sigText = [](const RunData&, double v) { return sig(v); };
  section("Tracking");
  row("RMS end-effector error [mm]", -1, [](const RunData& r) { return 1000 * r.m.rms_error_m; }, plain("%.2f"));
  row("Max end-effector error [mm]", -1, [](const RunData& r) { return 1000 * r.m.max_error_m; }, plain("%.2f"));
  if (!runs.front().m.corner_times_s.empty()) {
    const std::string w = fmt("%.2g", runs.front().m.corner_window_s);
    row("Corner RMS error, \xC2\xB1" + w + " s [mm]", -1, [](const RunData& r) { return 1000 * r.m.corner_rms_error_m; },
        plain("%.2f"));
    row("Corner max error, \xC2\xB1" + w + " s [mm]", -1, [](const RunData& r) { return 1000 * r.m.corner_max_error_m; },
        plain("%.2f"));
    row("Max error after " + w + " s [mm]", -1, [](const RunData& r) { return 1000 * r.m.late_max_error_m; },
        plain("%.2f"));
  }
  section("Torques");
  const int n = runs.front().joints;
  for (int j = 0; j < n; ++j) {
    std::vector<Cell> cells{{"Max |u" + std::to_string(j + 1) + "| [N m]"}};
    double best = 1e300;
    for (const auto& r : runs) best = std::min(best, j < r.m.max_abs_torque_Nm.size() ? r.m.max_abs_torque_Nm[j] : 0.0);
    for (const auto& r : runs) {
      const double v = j < r.m.max_abs_torque_Nm.size() ? r.m.max_abs_torque_Nm[j] : 0.0;
      Cell c{fmt("%.2f", v)};
      if (j < static_cast<int>(r.at_limit.size()) && r.at_limit[j] > 0) {
        c.text += " (limit)";
        c.colour = kBad;
        c.bold = true;
      } else if (compare && std::abs(v - best) < 1e-12) {
        c.colour = kGood;
        c.bold = true;
      }
      cells.push_back(c);
    }
    t.rows.push_back(cells);
  }
  {
    std::vector<Cell> cells{{"Time at the torque limit [%]"}};
    for (const auto& r : runs) {
      Cell c{fmt("%.1f", 100 * r.any_at_limit)};
      if (r.hits_limit) c.colour = kBad, c.bold = true;
      cells.push_back(c);
    }
    t.rows.push_back(cells);
  }
  row("Control effort [N² m² s]", -1, [](const RunData& r) { return r.m.effort; }, sigText);
  row("Max torque rate [N m/s]", -1, [](const RunData& r) { return r.m.max_torque_rate; }, sigText);
  section("Base and momentum");
  row("Base drift, position [mm]", -1, [](const RunData& r) { return 1000 * r.m.base_drift_position.norm(); }, plain("%.2f"));
  row("Base drift, attitude [mrad]", -1, [](const RunData& r) { return std::abs(r.m.base_drift_attitude) * 1e3; },
      plain("%.3f"));
  row("Linear momentum drift [kg m/s]", 0, [](const RunData& r) { return r.m.linear_momentum_drift; }, sigText);
  row("Angular momentum drift [kg m²/s]", 0, [](const RunData& r) { return r.m.angular_momentum_drift; }, sigText);
  row("Centre-of-mass drift [mm]", 0, [](const RunData& r) { return 1000 * r.m.com_drift_m; }, plain("%.4f"));
  // How near each run came to a dynamic singularity (J*'s translational rows losing rank).
  row("Min \xCF\x83_min(J*) [m/rad]", +1, [](const RunData& r) { return r.m.min_dynamic_singular_value; }, plain("%.4f"));
  section("Computation");
  row("Controller time, median [ms]", -1, [](const RunData& r) { return r.m.ctrl_median_ms; }, sigText);
  row("Controller time, p95 [ms]", -1, [](const RunData& r) { return r.m.ctrl_p95_ms; }, sigText);
  row("Controller time, max [ms]", -1, [](const RunData& r) { return r.m.ctrl_max_ms; }, sigText);
  row("Wall time [s]", 0, [](const RunData& r) { return r.m.wall_time_s; }, sigText);
  row("Real-time factor", 1, [](const RunData& r) { return r.m.real_time_factor; }, sigText);
  row("Control steps", 0, [](const RunData& r) { return double(r.m.steps); }, plain("%.0f"));
  {
    std::vector<Cell> cells{{"Failed control instants"}};
    for (const auto& r : runs) {
      Cell c{std::to_string(r.m.failures)};
      if (r.m.failures > 0) c.colour = kBad, c.bold = true;
      cells.push_back(c);
    }
    t.rows.push_back(cells);
  }
  {
    std::vector<Cell> cells{{"Completed"}};
    for (const auto& r : runs) cells.push_back(r.m.completed ? Cell{"yes"} : Cell{"no (stopped)", kBad, true});
    t.rows.push_back(cells);
  }
  return t;
}

std::vector<Line> summary(const std::vector<RunData>& runs) {
  std::vector<Line> out;
  // The comparison is about the corners where the reference has them (the start's velocity
  // step would dominate a whole-run maximum); the whole run's rms follows.
  const bool corners = !runs.front().m.corner_times_s.empty();
  auto headlineRms = [corners](const RunData& r) { return corners ? r.m.corner_rms_error_m : r.m.rms_error_m; };
  auto headlineMax = [corners](const RunData& r) { return corners ? r.m.corner_max_error_m : r.m.max_error_m; };
  const std::string where =
      corners ? "at the corners (\xC2\xB1" + fmt("%.2g", runs.front().m.corner_window_s) + " s)" : "over the run";
  const RunData* best = &runs.front();
  for (const auto& r : runs)
    if (headlineRms(r) < headlineRms(*best)) best = &r;
  if (runs.size() > 1) {
    Line l{{"Best tracking " + where + ": "}, {best->label, best->colour, true},
           {" \xE2\x80\x94 RMS end-effector error " + fmt("%.2f", 1000 * headlineRms(*best)) + " mm (max " +
            fmt("%.2f", 1000 * headlineMax(*best)) + " mm; whole run " + fmt("%.2f", 1000 * best->m.rms_error_m) + " mm)."}};
    std::vector<const RunData*> others;
    for (const auto& r : runs)
      if (&r != best) others.push_back(&r);
    std::sort(others.begin(), others.end(), [&](auto* a, auto* b) { return headlineRms(*a) < headlineRms(*b); });
    for (const auto* r : others) {
      l.push_back({" "});
      l.push_back({r->label, r->colour, true});
      const double ratio = headlineRms(*best) > 0 ? headlineRms(*r) / headlineRms(*best) : 0;
      l.push_back({": " + fmt("%.2f", 1000 * headlineRms(*r)) + " mm" + (ratio > 0 ? " (" + fmt("%.1f", ratio) + "\xC3\x97)" : "") + "."});
    }
    out.push_back(l);
  } else {
    out.push_back({{"Tracking " + where + ": RMS end-effector error " + fmt("%.2f", 1000 * headlineRms(*best)) + " mm, max " +
                    fmt("%.2f", 1000 * headlineMax(*best)) + " mm (whole run: rms " + fmt("%.2f", 1000 * best->m.rms_error_m) +
                    " mm, max " + fmt("%.2f", 1000 * best->m.max_error_m) + " mm)."}});
  }
  for (const auto& r : runs) {
    Line l{{r.label, r.colour, true}, {": "}};
    double peak = 0, lim = 0;
    int jointPeak = 0;
    for (int j = 0; j < r.m.max_abs_torque_Nm.size(); ++j) {
      const double limj = j < r.limit.size() ? r.limit[j] : 0;
      const double frac = limj > 0 ? r.m.max_abs_torque_Nm[j] / limj : 0;
      if (frac >= (lim > 0 ? peak / lim : 0)) peak = r.m.max_abs_torque_Nm[j], lim = limj, jointPeak = j;
    }
    if (r.hits_limit) {
      std::string joints;
      for (std::size_t j = 0; j < r.at_limit.size(); ++j)
        if (r.at_limit[j] > 0) joints += (joints.empty() ? "" : ", ") + std::to_string(j + 1);
      l.push_back({"torques hit the \xC2\xB1" + sig(lim) + " N m limit", kBad, true});
      l.push_back({" (joint " + joints + ", " + fmt("%.1f", 100 * r.any_at_limit) + "% of the time); max torque rate " +
                   sig(r.m.max_torque_rate) + " N m/s."});
    } else {
      l.push_back({"peak torque " + fmt("%.1f", peak) + " N m on joint " + std::to_string(jointPeak + 1)});
      if (lim > 0) l.push_back({" \xE2\x80\x94 " + fmt("%.0f", 100 * peak / lim) + "% of the limit", kGood, true});
      l.push_back({"; max torque rate " + sig(r.m.max_torque_rate) + " N m/s."});
    }
    out.push_back(l);
  }
  {
    Line l{{"Computation per control call (median): "}};
    for (std::size_t i = 0; i < runs.size(); ++i) {
      if (i) l.push_back({", "});
      l.push_back({runs[i].label, runs[i].colour, true});
      l.push_back({" " + sig(runs[i].m.ctrl_median_ms) + " ms"});
    }
    bool same = true;
    const double period_ms = 1000 * runs.front().scenario->simulation.control_period;
    for (const auto& r : runs) same &= std::abs(1000 * r.scenario->simulation.control_period - period_ms) < 1e-9;
    if (same) {
      l.push_back({" (control period " + sig(period_ms) + " ms)."});
    } else {
      l.push_back({" (control periods "});
      for (std::size_t i = 0; i < runs.size(); ++i)
        l.push_back({(i ? ", " : "") + sig(1000 * runs[i].scenario->simulation.control_period) + " ms"});
      l.push_back({")."});
    }
    out.push_back(l);
  }
  for (const auto& r : runs) {
    if (r.m.failures > 0 || !r.m.completed) {
      Line l{{r.label, r.colour, true}, {": "}};
      if (r.m.failures > 0) l.push_back({std::to_string(r.m.failures) + " control instants did not solve cleanly", kBad, true});
      if (!r.m.completed) l.push_back({std::string(r.m.failures ? "; " : "") + "the run was stopped early", kBad, true});
      l.push_back({"."});
      out.push_back(l);
    }
  }
  return out;
}

/// "label", "value unit" of every declared parameter of `groups` that applies to sc.
std::vector<std::pair<std::string, std::string>> declaredRows(const Scenario& sc, std::initializer_list<const char*> groups) {
  std::vector<std::pair<std::string, std::string>> rows;
  for (const char* group : groups)
    for (const Parameter& p : parametersOf(sc))
      if (p.group == group)
        rows.push_back({p.label, p.valueText(sc) + (p.unit.empty() ? "" : " " + p.unit)});
  return rows;
}

Table keyValueTable(const std::vector<std::pair<std::string, std::string>>& rows) {
  Table t;
  t.header = {{"Parameter", kInk, true}, {"Value", kInk, true}};
  t.widths = {1.4, 2.6};
  for (auto& [k, v] : rows) t.rows.push_back({{k}, {v}});
  return t;
}

std::string vectorText(const VectorXd& v, const char* f = "%.3f") {
  std::string s = "[";
  for (int i = 0; i < v.size(); ++i) s += (i ? ", " : "") + fmt(f, v[i]);
  return s + "]";
}

/// "(x, y, z)" to four digits, with what rounding left of a zero (1e-16 from a
/// normalisation) shown as 0.
std::string pointText(const Vector3d& p) {
  auto c = [](double x) { return fmt("%.4g", std::abs(x) < 1e-12 ? 0.0 : x); };
  return "(" + c(p.x()) + ", " + c(p.y()) + ", " + c(p.z()) + ")";
}

/// The planar system's tables; the initial state's rows go into `rows`.
void planarSystemTables(Document& doc, const Scenario& sc, const RunData& first,
                        std::vector<std::pair<std::string, std::string>>& rows) {
  const SystemParams& sys = sc.system;
  doc.table(keyValueTable({{"Satellite mass m_s", sig(sys.satellite.mass) + " kg"},
                           {"Satellite inertia I_s", sig(sys.satellite.inertia) + " kg m²"},
                           {"Mount r_g (satellite frame)",
                            "(" + sig(sys.satellite.mount.x()) + ", " + sig(sys.satellite.mount.y()) + ") m"},
                           {"Joints", std::to_string(sys.joints())},
                           {"Total mass", sig(sys.totalMass()) + " kg"},
                           {"Torque limit", vectorText(sys.torque_limit, "%.1f") + " N m"}}));
  Table links;
  links.header = {{"Link", kInk, true}, {"Mass [kg]", kInk, true}, {"Inertia [kg m²]", kInk, true},
                  {"Length [m]", kInk, true}, {"CoM from joint [m]", kInk, true}};
  links.widths = {0.6, 1, 1, 1, 1};
  auto addLinks = [&](const SystemParams& s, const std::string& prefix) {
    for (int i = 0; i < s.joints(); ++i) {
      const auto& l = s.links[i];
      links.rows.push_back({{prefix + std::to_string(i + 1)}, {sig(l.mass)}, {sig(l.inertia)}, {sig(l.length)}, {sig(l.com)}});
    }
  };
  addLinks(sys, "");
  if (sc.plant) {
    links.sections.push_back(static_cast<int>(links.rows.size()));
    links.rows.push_back({{"Plant (the real system, where it differs from the model)", kAccent, true}});
    addLinks(*sc.plant, "plant ");
  }
  doc.table(links);
  if (sc.plant) {
    doc.paragraph({{"The plant differs from the controllers' model: satellite mass " + sig(sc.plant->satellite.mass) +
                    " kg, inertia " + sig(sc.plant->satellite.inertia) + " kg m².", kBad}});
  }
  rows.push_back({"Initial q = [x_s, y_s, Θ_s, θ_1 …]", vectorText(sc.initial.q)});
  rows.push_back({"Initial velocities", vectorText(sc.initial.v)});
  const Vector2d ee0 = endEffector(sys, sc.initial.q);
  rows.push_back({"Initial end effector", "(" + fmt("%.3f", ee0.x()) + ", " + fmt("%.3f", ee0.y()) + ") m"});
  const SceneContent scene = sceneAt(*first.sim, -1);
  if (scene.reach)
    rows.push_back({"Reachable annulus about the CoM", fmt("%.3f", scene.reach->r_min) + " to " + fmt("%.3f", scene.reach->r_max) +
                                                        " m; start at " + fmt("%.3f", (ee0 - scene.reach->centre).norm()) + " m"});
}

/// The spatial system's tables (inertias as [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]); the initial
/// state's rows go into `rows`.
void spatialSystemTables(Document& doc, const Scenario& sc, std::vector<std::pair<std::string, std::string>>& rows) {
  const SpatialSystem& sys = *sc.spatial;
  doc.table(keyValueTable({{"Satellite mass", sig(sys.satellite.mass) + " kg"},
                           {"Satellite inertia [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]", vectorText(sys.satellite.inertia, "%.4g") + " kg m²"},
                           {"Joints", std::to_string(sys.joints())},
                           {"Total mass", sig(sys.totalMass()) + " kg"},
                           {"End effector (last link frame)", pointText(sys.ee) + " m"},
                           {"Torque limit", vectorText(sys.torque_limit, "%.1f") + " N m"}}));
  // The drives' inertias, where a link has one (model or plant).
  bool drives = false;
  for (const SpatialSystem* s : {&sys, sc.spatial_plant ? &*sc.spatial_plant : nullptr})
    if (s)
      for (const SpatialLink& l : s->links) drives = drives || l.armature != 0;
  Table links;
  links.header = {{"Link", kInk, true},      {"Joint origin [m]", kInk, true}, {"Axis", kInk, true},
                  {"Mass [kg]", kInk, true}, {"CoM [m]", kInk, true},          {"Inertia [kg m²]", kInk, true}};
  links.widths = {0.45, 1.05, 0.8, 0.6, 1.05, 2.2};
  if (drives) {
    links.header.push_back({"Drive [kg m²]", kInk, true});
    links.widths = {0.45, 1.0, 0.7, 0.55, 0.95, 2.0, 0.7};
  }
  auto addLinks = [&](const SpatialSystem& s, const std::string& prefix) {
    for (int i = 0; i < s.joints(); ++i) {
      const SpatialLink& l = s.links[i];
      links.rows.push_back({{prefix + std::to_string(i + 1)}, {pointText(l.joint_origin)}, {pointText(l.joint_axis)},
                            {sig(l.mass)}, {pointText(l.com)}, {vectorText(l.inertia, "%.4g")}});
      if (drives) links.rows.back().push_back({sig(l.armature)});
    }
  };
  addLinks(sys, "");
  if (sc.spatial_plant) {
    links.sections.push_back(static_cast<int>(links.rows.size()));
    links.rows.push_back({{"Plant (the real system, where it differs from the model)", kAccent, true}});
    addLinks(*sc.spatial_plant, "plant ");
  }
  doc.table(links);
  doc.paragraph({{"Link 1's joint origin is the mount, from the satellite's centre of mass in the satellite frame; each "
                  "other link's is in its parent's frame, and every frame is parallel to its parent's at zero joint angles.",
                  kMutedInk}});
  if (sc.spatial_plant) {
    doc.paragraph({{"The plant differs from the controllers' model: satellite mass " + sig(sc.spatial_plant->satellite.mass) +
                    " kg, inertia " + vectorText(sc.spatial_plant->satellite.inertia, "%.4g") + " kg m².", kBad}});
  }
  rows.push_back({"Initial q = [x, y, z, qw, qx, qy, qz, θ_1 …]", vectorText(sc.initial.q)});
  rows.push_back({"Initial v = [vx, vy, vz, ωx, ωy, ωz (body), θ̇_1 …]", vectorText(sc.initial.v)});
  rows.push_back({"Initial end effector", pointText(kinematics(sys, sc.initial.q).ee) + " m"});
}

void parameterTables(Document& doc, const Scenario& sc, const std::vector<RunData>& runs) {
  auto kv = keyValueTable;
  auto vec = [](const VectorXd& v) { return vectorText(v); };
  // Two parameters a row, for the long lists of declared settings.
  auto kv2 = [](const std::vector<std::pair<std::string, std::string>>& rows) {
    Table t;
    t.header = {{"Parameter", kInk, true}, {"Value", kInk, true}, {"Parameter", kInk, true}, {"Value", kInk, true}};
    t.widths = {1.5, 0.9, 1.5, 0.9};
    const std::size_t half = (rows.size() + 1) / 2;
    for (std::size_t i = 0; i < half; ++i) {
      std::vector<Cell> row{{rows[i].first}, {rows[i].second}};
      if (half + i < rows.size()) {
        row.push_back({rows[half + i].first});
        row.push_back({rows[half + i].second});
      }
      t.rows.push_back(row);
    }
    return t;
  };
  doc.heading("System", 3);
  std::vector<std::pair<std::string, std::string>> rows;
  if (sc.spatial) spatialSystemTables(doc, sc, rows);
  else planarSystemTables(doc, sc, runs.front(), rows);
  doc.heading("Initial state, reference and simulation", 3);
  const ReferenceSpec& r = sc.reference;
  if (r.type == "joint") rows.push_back({"Target joints", vec(r.target_joints) + " rad"});
  if (sc.disturbances.any()) {
    std::string d;
    if (sc.disturbances.torque_noise_std.size()) d += "torque noise " + vec(sc.disturbances.torque_noise_std) + " N m; ";
    if (sc.disturbances.measurement_noise_std.size()) d += "measurement noise; ";
    if (!sc.disturbances.impulses.empty()) d += std::to_string(sc.disturbances.impulses.size()) + " impulses; ";
    rows.push_back({"Disturbances", d + "seed " + std::to_string(sc.disturbances.seed)});
  }
  doc.table(kv(rows));
  auto settings = declaredRows(sc, {"Reference", "Planner"});
  if (r.type == "polyline") settings.push_back({"Waypoints", std::to_string(r.waypoints.size())});
  if (r.type == "planned")
    settings.push_back({"Keep-out zones", std::to_string(r.planner.obstacles.size() + r.planner.spatial_obstacles.size())});
  for (auto& row : declaredRows(sc, {"Simulation"})) settings.push_back(std::move(row));
  const SimulationSpec& S = sc.simulation;
  settings.push_back({"Actuation delay", S.delay == "none"         ? "none"
                                         : S.delay == "one_period" ? "one controller period"
                                                                   : sig(S.delay_seconds) + " s"});
  doc.table(kv2(settings));
  doc.heading("Controllers", 3);
  Table ct;
  ct.header = {{"Run", kInk, true}, {"Controller", kInk, true}};
  ct.widths = {1.0, 3.6};
  for (const auto& run : runs) ct.rows.push_back({{run.label, run.colour, true}, {controllerSummary(*run.scenario)}});
  doc.table(ct);
  // The controller's own section, whichever type registered it.
  std::vector<std::pair<std::string, std::string>> own;
  for (const Parameter& p : parametersOf(sc))
    if (p.key.rfind("controller.", 0) == 0)
      own.push_back({p.label, p.valueText(sc) + (p.unit.empty() ? "" : " " + p.unit)});
  if (own.size() > 1) {
    doc.heading("Settings of the scenario's controller", 3);
    doc.table(kv2(own));
  }
  bool anyWarning = false;
  for (const auto& run : runs) anyWarning |= !run.warnings.empty();
  if (anyWarning) {
    std::vector<Line> w;
    for (const auto& run : runs)
      for (const auto& msg : run.warnings) w.push_back({{run.label + ": ", run.colour, true}, {msg, kBad}});
    doc.heading("Warnings", 3);
    doc.bullets(w);
  }
}

Stroke runStroke(const RunData& r, double width = 1.1) { return Stroke{r.colour, width, {}}; }

/// One run's curve y(x) in the run's colour, labelled with its name.
Series runSeries(const RunData& r, const std::vector<double>& x, const std::vector<double>& y, double width = 1.1) {
  Series s;
  s.x = x;
  s.y = y;
  s.stroke = runStroke(r, width);
  s.label = r.label;
  return s;
}

/// The path plot's axis names: the world's x and y, or the reference plane's e₁ and e₂.
std::pair<std::string, std::string> pathAxes(const RunData& r) {
  if (r.spatial) return {"e\xE2\x82\x81", "e\xE2\x82\x82"};
  return {"x", "y"};
}

/// Each corner of a polyline reference, zoomed: where the controllers cut or overshoot.
void cornerDetails(Document& doc, const std::vector<RunData>& runs) {
  const std::vector<Vector2d>& path = runs.front().ref_path;
  if (path.size() < 3 || path.size() > 12) return;
  const std::vector<double>& keys = runs.front().key_times;
  double maxErr = 0, shortest = 1e300;
  for (const auto& r : runs) maxErr = std::max(maxErr, r.m.max_error_m);
  for (std::size_t i = 1; i < path.size(); ++i) shortest = std::min(shortest, (path[i] - path[i - 1]).norm());
  (void)maxErr;
  std::vector<PlotSpec> row;
  for (std::size_t c = 1; c < path.size() && row.size() < 4; ++c) {
    const Vector2d corner = path[c];
    // The window fits the largest error around this corner's time (not the start's transient).
    double local = 0;
    const double tc = c < keys.size() ? keys[c] : -1, span = c < keys.size() && c > 0 ? 0.3 * (keys[c] - keys[c - 1]) : 0;
    for (const auto& r : runs)
      for (std::size_t i = 0; i < r.t.size(); ++i)
        if (std::abs(r.t[i] - tc) < span && std::isfinite(r.err_mm[i])) local = std::max(local, r.err_mm[i] / 1000);
    if (local == 0) local = maxErr;
    const double half = std::clamp(1.6 * local, 0.0015, std::max(0.0015, 0.3 * shortest));
    PlotSpec p;
    p.title = "Corner " + std::to_string(c);
    if (c < keys.size()) p.title += " (t = " + sig(keys[c]) + " s)";
    const auto [ax, ay] = pathAxes(runs.front());
    p.xlabel = ax + " \xE2\x88\x92 " + ax + "_c [mm]";
    p.equal_aspect = true;
    p.xrange = std::make_pair(-1000 * half, 1000 * half);
    p.yrange = std::make_pair(-1000 * half, 1000 * half);
    Series ref;
    for (const auto& q : path) {
      ref.x.push_back(1000 * (q.x() - corner.x()));
      ref.y.push_back(1000 * (q.y() - corner.y()));
    }
    ref.stroke = Stroke{kRefInk, 0.9, {3, 2}};
    p.series.push_back(ref);
    for (const auto& r : runs) {
      Series s;
      // Only the part of the path near this corner (a path may pass one point twice).
      for (std::size_t i = 0; i < r.ex.size(); ++i) {
        const double dx = r.ex[i] - corner.x(), dy = r.ey[i] - corner.y();
        const bool near = std::abs(dx) < 3 * half && std::abs(dy) < 3 * half;
        s.x.push_back(near ? 1000 * dx : std::nan(""));
        s.y.push_back(near ? 1000 * dy : std::nan(""));
      }
      s.stroke = runStroke(r, 1.2);
      p.series.push_back(s);
    }
    row.push_back(p);
  }
  if (row.empty()) return;
  doc.heading("Corners, zoomed", 3);
  doc.plotRow(row, 140);
}

/// The end-effector paths of the runs against the reference, on equal axes.
void pathPlot(Document& doc, const std::vector<RunData>& runs) {
  {
    PlotSpec p;
    const auto [ax, ay] = pathAxes(runs.front());
    p.xlabel = ax + " [m]";
    p.ylabel = ay + " [m]";
    p.equal_aspect = true;
    Series ref;
    for (const auto& pt : runs.front().ref_path) {
      ref.x.push_back(pt.x());
      ref.y.push_back(pt.y());
    }
    ref.stroke = Stroke{kRefInk, 1.0, {4, 3}};
    ref.label = "reference";
    if (!ref.x.empty()) p.series.push_back(ref);
    for (const auto& r : runs) {
      p.series.push_back(runSeries(r, r.ex, r.ey, 1.3));
    }
    if (!runs.front().ex.empty()) {
      Series start;
      start.x = {runs.front().ex.front()};
      start.y = {runs.front().ey.front()};
      start.stroke = Stroke{kInk, 2.0, {}};
      start.markers = true;
      p.series.push_back(start);
    }
    doc.plot(p, 260);
    std::string where;
    if (const SpatialSimulation* sim = runs.front().spatial) {
      const SpatialReference& ref = sim->reference();
      where = "In the reference plane through c = " + pointText(ref.origin()) + " m spanned by e\xE2\x82\x81 = " +
              pointText(ref.axis(0)) + " and e\xE2\x82\x82 = " + pointText(ref.axis(1)) + " (world frame), about c. ";
    }
    doc.paragraph({{where + "Equal scale on both axes; the dot marks the start. Dashed lines over time mark the key times.",
                    kMutedInk}});
  }
  if (runs.front().spatial) {
    PlotSpec p;
    p.xlabel = "t [s]";
    p.ylabel = "distance from the plane [mm]";
    for (double t : runs.front().key_times)
      if (t > 1e-9 && t < runs.front().end_time - 1e-9) p.vlines.push_back(t);
    for (const auto& r : runs) {
      std::vector<double> t = r.t;
      t.resize(r.off_plane_mm.size(), r.end_time);  // the final state closes the path
      p.series.push_back(runSeries(r, t, r.off_plane_mm));
    }
    p.hlines.push_back({0.0, Stroke{kRefInk, 0.8, {4, 3}}, ""});
    doc.plot(p, 150);
  }
}

void plots(Document& doc, const std::vector<RunData>& runs) {
  const RunData& first = runs.front();
  std::vector<double> corners;
  for (double t : first.key_times)
    if (t > 1e-9 && t < first.end_time - 1e-9) corners.push_back(t);

  doc.heading("End-effector path");
  pathPlot(doc, runs);
  cornerDetails(doc, runs);
  doc.heading("Tracking error");
  {
    PlotSpec p;
    p.xlabel = "t [s]";
    p.ylabel = "|r_ee - r_ref| [mm]";
    p.vlines = corners;
    for (const auto& r : runs) {
      p.series.push_back(runSeries(r, r.t, r.err_mm));
    }
    p.y_padding = 0.04;
    doc.plot(p, 170);
  }
  doc.pageBreak();
  doc.heading("Joint torques");
  const int n = first.joints;
  for (int j = 0; j < n; ++j) {
    PlotSpec p;
    p.title = "Joint " + std::to_string(j + 1);
    p.xlabel = "t [s]";
    p.ylabel = "u" + std::to_string(j + 1) + " [N m]";
    p.vlines = corners;
    const VectorXd& lim = first.limit;
    double peak = 0;
    for (const auto& r : runs)
      if (j < r.m.max_abs_torque_Nm.size()) peak = std::max(peak, r.m.max_abs_torque_Nm[j]);
    if (j < lim.size() && lim[j] > 0 && peak < 0.3 * lim[j] && peak > 0) {
      // Far from the limit: zoom in, and say so.
      p.yrange = std::make_pair(-1.15 * peak, 1.15 * peak);
      p.title += "  \xE2\x80\x94 every run below 30% of the \xC2\xB1" + sig(lim[j]) + " N m limit (limit off scale)";
    }
    if (j < lim.size() && lim[j] > 0) {
      p.hlines.push_back({lim[j], Stroke{kLimit, 0.9, {5, 3}}, "+" + sig(lim[j]) + " N m limit"});
      p.hlines.push_back({-lim[j], Stroke{kLimit, 0.9, {5, 3}}, "\xE2\x88\x92" + sig(lim[j]) + " N m limit"});
    }
    for (const auto& r : runs) {
      Series s;
      s.x = r.t;
      s.y = j < static_cast<int>(r.u.size()) ? r.u[j] : std::vector<double>{};
      s.stroke = runStroke(r);
      s.label = j == 0 ? r.label : "";
      // Zero-order hold: draw the torque as steps.
      std::vector<double> sx, sy;
      for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        if (i > 0) {
          sx.push_back(s.x[i]);
          sy.push_back(s.y[i - 1]);
        }
        sx.push_back(s.x[i]);
        sy.push_back(s.y[i]);
      }
      s.x = sx;
      s.y = sy;
      p.series.push_back(s);
    }
    doc.plot(p, n <= 2 ? 205 : 190);
  }
  doc.heading("Controller time per call");
  {
    PlotSpec p;
    p.xlabel = "t [s]";
    p.ylabel = "wall time per control call [ms], log scale";
    p.log_y = true;
    for (const auto& r : runs) {
      p.series.push_back(runSeries(r, r.t, r.ctrl_ms, 0.9));
    }
    const double period = 1000 * first.scenario->simulation.control_period;
    p.hlines.push_back({period, Stroke{kMutedInk, 0.8, {5, 3}}, "control period " + sig(period) + " ms"});
    doc.plot(p, 200);
  }
}

std::string keyLabel(const std::string& type, int k) {
  if (type == "square") return "corner " + std::to_string(k);
  if (type == "polyline") return "waypoint " + std::to_string(k);
  if (type == "circle") return "quarter " + std::to_string(k);
  return "key time " + std::to_string(k);
}

/// When a run is shown: the start, the reference's key times within the run and the end,
/// at most nine of them.
std::vector<double> snapshotTimes(const RunData& r) {
  std::vector<double> t{0.0};
  for (double k : r.key_times)
    if (k > 0 && k <= r.end_time + 1e-9) t.push_back(k);
  t.push_back(r.end_time);
  std::sort(t.begin(), t.end());
  t.erase(std::unique(t.begin(), t.end(), [](double a, double b) { return std::abs(a - b) < 1e-6; }), t.end());
  if (t.size() > 9) {
    std::vector<double> keep;
    for (int k = 0; k < 9; ++k) keep.push_back(t[static_cast<std::size_t>(std::lround(k * (t.size() - 1) / 8.0))]);
    t = keep;
  }
  return t;
}

std::string snapshotCaption(const std::string& reference_type, const std::vector<double>& t, std::size_t k) {
  const std::string what =
      k == 0 ? "start" : k + 1 == t.size() ? "end" : keyLabel(reference_type, static_cast<int>(k));
  return "t = " + fmt("%.2f", t[k]) + " s \xE2\x80\x94 " + what;
}

/// The 3-D scene of each spatial run at its snapshot times, all from one orbit view that
/// holds every arm shown, with a zoomed inset of the path.
void spatialSnapshots(Document& doc, const Scenario& scenario, const std::vector<RunData>& runs) {
  constexpr int W = 640, H = 480;
  std::vector<std::vector<double>> times(runs.size());
  SpatialSceneContent frame = spatialSceneAt(*runs.front().spatial, -1);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    times[i] = snapshotTimes(runs[i]);
    for (double tk : times[i]) {
      const SpatialSceneContent c = spatialSceneAt(*runs[i].spatial, tk);
      const SpatialKinematics k = kinematics(c.system, c.q);
      for (const auto& j : k.joints) frame.trace.push_back(j);
      frame.trace.push_back(k.ee);
      frame.trace.push_back(k.base);
    }
  }
  const OrbitView view = fitOrbitView(frame, OrbitView{}, W, H);
  OffscreenRenderer renderer(W, H);
  constexpr int IW = 256, IH = 192;
  std::optional<OffscreenRenderer> insetRenderer;
  Decorations deco;
  deco.text_scale = 2;
  doc.heading("Snapshots");
  doc.paragraph({{"The scene at the start, at each key time of the reference and at the end, for every run, seen from azimuth " +
                  sig(view.azimuth_deg) + "\xC2\xB0 and elevation " + sig(view.elevation_deg) + "\xC2\xB0: "},
                 {"green", 0x2E9E45FF, true}, {" the reference, "}, {"blue", Palette::trace, true},
                 {" the end-effector trace; the inset in the bottom-right corner zooms on the path."}});
  for (std::size_t i = 0; i < runs.size(); ++i) {
    std::vector<Snap> snaps;
    const auto& t = times[i];
    for (std::size_t k = 0; k < t.size(); ++k) {
      const SpatialSceneContent c = spatialSceneAt(*runs[i].spatial, t[k]);
      Snap s;
      s.image = renderer.render(c, view, deco);
      if (auto zoom = detail::insetOrbitView(c, view, W, H, IW, IH)) {
        // Thin geometry and no satellite, so that nothing hides the path.
        SpatialSceneContent thin = c;
        thin.link_radius_m = 0.006 * zoom->distance_m;
        thin.satellite = false;
        if (!insetRenderer) insetRenderer.emplace(IW, IH);
        pasteInset(s.image, insetRenderer->render(thin, *zoom, Decorations{}));
      }
      s.png = encodePng(s.image);
      s.caption = snapshotCaption(scenario.reference.type, t, k);
      snaps.push_back(std::move(s));
    }
    doc.heading(runs[i].label, 3);
    doc.snaps(std::move(snaps), 3);
  }
}

void snapshots(Document& doc, const Scenario& scenario, const std::vector<RunData>& runs) {
  constexpr int W = 640, H = 480;
  // One view for every snapshot: the satellite, the arm and the paths of all runs.
  std::vector<std::vector<double>> times(runs.size());
  SceneContent frame = sceneAt(*runs.front().sim, -1);
  frame.reach.reset();
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const SimulationResult& sim = *runs[i].sim;
    const std::vector<double> t = snapshotTimes(runs[i]);
    times[i] = t;
    for (double tk : t) {
      const SceneContent c = sceneAt(sim, tk);
      const Kinematics k = kinematics(c.system, c.q);
      for (const auto& j : k.joints) frame.trace.push_back(j);
      frame.trace.push_back(k.ee);
      frame.trace.push_back(k.base);
    }
  }
  const View view = fitView(frame, W, H);
  OffscreenRenderer renderer(W, H);
  constexpr int IW = 256, IH = 192;
  const auto iview = insetView(frame, view, W, IW, IH);
  std::optional<OffscreenRenderer> insetRenderer;
  if (iview) insetRenderer.emplace(IW, IH);
  Decorations insetDeco;
  insetDeco.text_scale = 2;
  Decorations deco;
  deco.text_scale = 2;
  doc.heading("Snapshots");
  doc.paragraph({{"The scene at the start, at each key time of the reference and at the end, for every run: "},
                 {"dashed green", 0x2E9E45FF, true}, {" the reference, "}, {"blue", Palette::trace, true},
                 {" the end-effector trace, "}, {"yellow dots", 0xB8A200FF, true},
                 {" the NMPC's predicted path, the shaded annulus the reachable set; the scale bar is in the bottom-left corner."}});
  for (std::size_t i = 0; i < runs.size(); ++i) {
    std::vector<Snap> snaps;
    const auto& t = times[i];
    for (std::size_t k = 0; k < t.size(); ++k) {
      SceneContent c = sceneAt(*runs[i].sim, t[k]);
      Snap s;
      s.image = renderer.render(c, view, deco);
      if (iview) {
        SceneContent zoom = c;
        zoom.reach.reset();
        pasteInset(s.image, insetRenderer->render(zoom, *iview, insetDeco));
      }
      s.png = encodePng(s.image);
      s.caption = snapshotCaption(scenario.reference.type, t, k);
      snaps.push_back(std::move(s));
    }
    doc.heading(runs[i].label, 3);
    doc.snaps(std::move(snaps), 3);
  }
}

}  // namespace

void checkReportDir(const std::string& dir) { checkCreatableDir(dir); }

/// The same controllers on the other admissible square: which way it turns, its summary,
/// metrics and path.
void otherSquare(Document& doc, const Scenario& scenario, const std::vector<RunData>& runs) {
  const ReferenceSpec& other = runs.front().scenario->reference;
  doc.heading("The other admissible square");
  if (scenario.spatial)
    doc.paragraph({{"The same start and corners visited the other way round: the first side along e\xE2\x82\x81 = " +
                    pointText(other.first_axis) + ", the second along e\xE2\x82\x82 = " + pointText(other.second_axis) +
                    " (this report's square: first along " + pointText(scenario.reference.first_axis.normalized()) + ")."}});
  else
    doc.paragraph({{"The same start and corners visited the other way round: " +
                  std::string(other.ccw ? "counter-clockwise" : "clockwise") + ", the first side heading " +
                  sig(other.heading_deg) + "\xC2\xB0 (this report's square: " +
                  (scenario.reference.ccw ? "counter-clockwise" : "clockwise") + ", heading " +
                  sig(scenario.reference.heading_deg) + "\xC2\xB0)."}});
  doc.bullets(summary(runs));
  doc.table(metricsTable(runs));
  pathPlot(doc, runs);
}

/// The paper's claims, each with the condition it was checked in and whether it holds.
void findingsSection(Document& doc, const FindingsResult& f) {
  doc.heading("The paper's findings, checked");
  doc.paragraph({{"Each claim of the paper (Rybus, Seweryn and S\xC4\x85siadek, Archives of Control Sciences 28(1), 2018) "
                  "judged on this scenario by the corner rms error, under these conditions:"}});
  std::vector<Line> conditions;
  for (size_t i = 0; i < f.conditions.size(); ++i) conditions.push_back({{f.conditions[i], kInk, true}, {": " + f.descriptions[i] + "."}});
  doc.bullets(conditions);
  // One line per finding (the measured figures are too long for a table's cells).
  std::vector<Line> lines;
  for (const Finding& x : f.findings)
    lines.push_back({{!x.decided ? "not decided" : x.holds ? "holds" : "does not hold",
                      !x.decided ? kMutedInk : x.holds ? kGood : kBad, true},
                     {" (" + x.condition + "): "}, {x.claim, kInk, true}, {" [" + x.source + "]. " + x.measured + "."}});
  doc.bullets(lines);
}

ReportFiles writeReport(const std::string& dir, const Scenario& scenario, const std::vector<ReportRun>& runs,
                        const ReportExtras& extras) {
  if (runs.empty()) throw InputError("report: no runs to report");
  const bool spatial = scenario.spatial.has_value();
  auto check = [&](const ReportRun& r, const std::string& where) {
    if (!(spatial ? r.spatial != nullptr : r.run != nullptr) || (r.run && r.spatial))
      throw InputError("report: run '" + r.label + "'" + where + " has no " + (spatial ? "spatial" : "planar") +
                       " results, as its scenario '" + scenario.name + "' needs");
  };
  for (const auto& r : runs) check(r, "");
  for (const auto& r : extras.other_square) check(r, " on the other square");
  if (extras.findings && spatial) throw InputError("report: the paper's findings are checked on planar scenarios only");
  return writeReportFiles(dir, [&](std::string& footer) {
    std::vector<RunData> data;
    for (std::size_t i = 0; i < runs.size(); ++i) data.push_back(gather(runs[i], static_cast<int>(i)));

    Document doc;
    doc.title = "spacearm report \xE2\x80\x94 " + scenario.name;
    doc.heading(doc.title, 1);
    std::string runsText;
    for (std::size_t i = 0; i < data.size(); ++i) runsText += (i ? ", " : "") + data[i].label;
    doc.paragraph({{"Scenario '" + scenario.name + "', " + std::to_string(data.size()) + (data.size() == 1 ? " run" : " runs") +
                        " (" + runsText + "), " + sig(scenario.simulation.duration) + " s simulated with a " +
                        sig(1000 * scenario.simulation.control_period) + " ms control period. Generated " + utcNow() + ".",
                    kMutedInk}});
    doc.heading("At a glance");
    doc.bullets(summary(data));
    doc.heading("Metrics");
    doc.table(metricsTable(data));
    doc.paragraph({{"Green: the best value of a row; red: a torque at its limit or a failure.", kMutedInk}});
    doc.pageBreak();
    doc.heading("Parameters");
    parameterTables(doc, scenario, data);
    doc.pageBreak();
    plots(doc, data);
    if (!extras.other_square.empty()) {
      std::vector<RunData> other;
      for (std::size_t i = 0; i < extras.other_square.size(); ++i)
        other.push_back(gather(extras.other_square[i], static_cast<int>(i)));
      doc.pageBreak();
      otherSquare(doc, scenario, other);
    }
    if (extras.findings) {
      doc.pageBreak();
      findingsSection(doc, *extras.findings);
    }
    doc.pageBreak();
    if (scenario.spatial) spatialSnapshots(doc, scenario, data);
    else snapshots(doc, scenario, data);
    footer = "spacearm \xE2\x80\x94 " + scenario.name + " \xE2\x80\x94 " + runsText;
    return doc;
  });
}

}  // namespace spacearm::render
