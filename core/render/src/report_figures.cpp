// The report's figures: the plots, the corners zoomed and the snapshots of the scene.
#include "report_parts.hpp"

#include <spacearm/dynamics.hpp>
#include <spacearm/render/scene3d.hpp>
#include <spacearm/spatial_simulation.hpp>

#include "canvas.hpp"
#include "geometry3d.hpp"
#include "inset.hpp"
#include "plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace spacearm::render::report_parts {

using namespace detail;

namespace {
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
}  // namespace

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

namespace {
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
}  // namespace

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

}  // namespace spacearm::render::report_parts
