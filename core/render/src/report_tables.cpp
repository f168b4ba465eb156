// The report's tables: the metrics, what the runs say, and the parameters.
#include "report_parts.hpp"

#include <spacearm/parameters.hpp>

#include "canvas.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace spacearm::render::report_parts {

using namespace detail;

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

namespace {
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
}  // namespace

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
}  // namespace spacearm::render::report_parts
