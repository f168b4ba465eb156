// Rendering the 3-D scene off screen (OSMesa): one 1200x800 image of the 6-DoF square.
#ifdef SPACEARM_HAVE_RENDER
#include <spacearm/render/scene.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/spatial_simulation.hpp>

#include <benchmark/benchmark.h>

using namespace spacearm;

/// The scene 6 s into the run, with its trail and the reference, drawn and read back.
static void BM_RenderSpatialScene1200x800(benchmark::State& st) {
  Scenario s = loadScenario(SPACEARM_SOURCE_DIR "/resources/scenarios/spatial_square.json");
  s.controller.type = "none";
  SpatialSimulation sim(s);
  while (sim.time() < 6.0 - 1e-9) sim.step();
  const render::SpatialSceneContent content = render::spatialSceneAt(sim, sim.time());
  const render::OrbitView view = render::fitOrbitView(content, render::OrbitView{}, 1200, 800);
  render::OffscreenRenderer renderer(1200, 800);
  for (auto _ : st) benchmark::DoNotOptimize(renderer.render(content, view, render::Decorations{}).rgba.data());
}
BENCHMARK(BM_RenderSpatialScene1200x800)->Unit(benchmark::kMillisecond);
#endif
