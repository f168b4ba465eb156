// Scenes from simulations, and the CLI's snapshot.
#include <spacearm/render/report.hpp>

#include <spacearm/dynamics.hpp>
#include <spacearm/reach.hpp>
#include <spacearm/spatial_simulation.hpp>

#include "files.hpp"
#include "geometry3d.hpp"
#include "inset.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace spacearm::render {

std::pair<int, int> parseSize(const std::string& text) {
  const auto x = text.find_first_of("xX");
  auto bad = [&]() { return InputError("bad image size '" + text + "': expected WxH, e.g. 800x600, each 16..4096"); };
  if (x == std::string::npos || x == 0 || x + 1 >= text.size()) throw bad();
  auto parse = [&](const std::string& s) {
    if (s.empty() || s.size() > 5) throw bad();
    for (char c : s)
      if (c < '0' || c > '9') throw bad();
    return std::atoi(s.c_str());
  };
  const int w = parse(text.substr(0, x)), h = parse(text.substr(x + 1));
  if (w < 16 || h < 16 || w > 4096 || h > 4096) throw bad();
  return {w, h};
}

SceneContent sceneAt(const SimulationResult& sim, double t) {
  const Scenario& sc = sim.scenario();
  SceneContent c;
  c.system = sc.plantSystem();
  const auto& samples = sim.samples();
  std::size_t last = 0;
  bool any = false;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (samples[i].t <= t + 1e-9) {
      last = i;
      any = true;
    } else {
      break;
    }
  }
  const bool atEnd = !samples.empty() && t >= sim.endTime() - 1e-9 && sim.endTime() > samples.back().t;
  if (samples.empty()) {
    c.q = sim.endState().q;
  } else if (atEnd) {
    c.q = sim.endState().q;
    last = samples.size() - 1;
  } else {
    if (!any) last = 0;
    c.q = samples[last].x.q;
  }
  if (!samples.empty()) {
    for (std::size_t i = 0; i <= last; ++i) c.trace.push_back(samples[i].ee);
    if (atEnd) c.trace.push_back(endEffector(c.system, c.q));
    else c.predicted = samples[last].predicted_ee;
  }
  c.reference = sim.reference().path();
  c.obstacles = sc.reference.planner.obstacles;
  if (sc.initial.q.size() == c.system.dofs()) c.reach = computeReach(c.system, sc.initial.q);
  return c;
}

namespace {

std::string captionAt(const Scenario& scenario, double shown) {
  char caption[160];
  std::snprintf(caption, sizeof caption, "%s  t = %.2f s", scenario.name.c_str(), shown);
  return caption;
}

void writeSpatialSnapshot(const Scenario& scenario, double t, int width_px, int height_px, const std::string& png_path,
                          const OrbitView* view) {
  SpatialSimulation sim(scenario);
  if (t > 0)
    while (!sim.finished() && sim.time() < t - 1e-9) sim.step();
  const SpatialSceneContent content = spatialSceneAt(sim, t > 0 ? sim.time() : -1.0);
  const OrbitView chosen = view ? *view : OrbitView{};
  const OrbitView fitted = fitOrbitView(content, chosen, width_px, height_px, chosen.distance_m > 0 && view);
  OffscreenRenderer renderer(width_px, height_px);
  Decorations deco;
  char where[96];
  std::snprintf(where, sizeof where, "  view %.0f°, %.0f°, %.2f m", fitted.azimuth_deg, fitted.elevation_deg,
                fitted.distance_m);
  deco.caption = captionAt(scenario, t > 0 ? sim.time() : 0.0) + where;
  deco.legend.push_back({Palette::reference, "reference"});
  if (content.trace.size() >= 2) deco.legend.push_back({Palette::trace, "end effector"});
  Image im = renderer.render(content, fitted, deco);
  const int iw = width_px * 3 / 10, ih = iw * 3 / 4;
  if (width_px >= 320 && height_px >= 240) {
    if (auto zoom = detail::insetOrbitView(content, fitted, width_px, height_px, iw, ih)) {
      // Thin geometry and no satellite, so that nothing hides the path.
      SpatialSceneContent thin = content;
      thin.link_radius_m = 0.006 * zoom->distance_m;
      thin.satellite = false;
      OffscreenRenderer small(iw, ih);
      detail::pasteInset(im, small.render(thin, *zoom, Decorations{}));
    }
  }
  writePng(im, png_path);
}

}  // namespace

void writeSnapshot(const Scenario& scenario, double t, int width_px, int height_px, const std::string& png_path,
                   const OrbitView* orbit) {
  if (width_px <= 0 || height_px <= 0 || width_px > 4096 || height_px > 4096)
    throw InputError("bad image size " + std::to_string(width_px) + "x" + std::to_string(height_px) +
                     ": each side must be 1..4096 pixels");
  detail::checkWritableFile(png_path);
  if (scenario.spatial) return writeSpatialSnapshot(scenario, t, width_px, height_px, png_path, orbit);
  if (orbit) throw InputError("--view: a planar scenario is drawn in its own plane; the view is for spatial scenarios");
  Simulation sim(scenario);
  if (t > 0)
    while (!sim.finished() && sim.time() < t - 1e-9) sim.step();
  const double shown = t > 0 ? sim.time() : 0.0;
  SceneContent content = sceneAt(sim.result(), t > 0 ? sim.time() : -1.0);
  OffscreenRenderer renderer(width_px, height_px);
  Decorations deco;
  deco.caption = captionAt(scenario, shown);
  deco.legend.push_back({Palette::reference, "reference"});
  if (content.trace.size() >= 2) deco.legend.push_back({Palette::trace, "end effector"});
  if (!content.predicted.empty()) deco.legend.push_back({Palette::predicted, "predicted"});
  const View view = fitView(content, width_px, height_px);
  Image im = renderer.render(content, view, deco);
  // A zoomed inset of the reference path in the bottom-right corner.
  const int iw = width_px * 3 / 10, ih = iw * 3 / 4;
  if (width_px >= 320 && height_px >= 240) {
    if (auto iv = detail::insetView(content, view, width_px, iw, ih)) {
      OffscreenRenderer small(iw, ih);
      Decorations d;
      d.text_scale = 1;
      SceneContent zoom = content;
      zoom.reach.reset();
      detail::pasteInset(im, small.render(zoom, *iv, d));
    }
  }
  writePng(im, png_path);
}

}  // namespace spacearm::render
