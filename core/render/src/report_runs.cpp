// The data of a report's runs, planar or spatial, as its sections read them.
#include "report_parts.hpp"

#include <spacearm/dynamics.hpp>
#include <spacearm/render/scene.hpp>
#include <spacearm/spatial_simulation.hpp>

#include "canvas.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace spacearm::render::report_parts {

using namespace detail;

namespace {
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
}  // namespace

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

namespace {
std::string jacobianName(const std::string& j) {
  if (j == "geometric_transpose") return "transpose of the geometric Jacobian";
  if (j == "geometric_inverse") return "inverse of the geometric Jacobian";
  if (j == "dynamic_transpose") return "transpose of the dynamic Jacobian";
  if (j == "dynamic_inverse") return "inverse of the dynamic Jacobian";
  return j;
}
}  // namespace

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

/// "(x, y, z)" to four digits, with what rounding left of a zero (1e-16 from a
/// normalisation) shown as 0.
std::string pointText(const Vector3d& p) {
  auto c = [](double x) { return fmt("%.4g", std::abs(x) < 1e-12 ? 0.0 : x); };
  return "(" + c(p.x()) + ", " + c(p.y()) + ", " + c(p.z()) + ")";
}

}  // namespace spacearm::render::report_parts
