// Benchmarks of the controllers on the paper's scenario: NMPC per call over a whole run
// (median, p95, max and Ipopt iterations as counters) across N and T, and one MSAC call.
#include <spacearm/msac.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/simulation.hpp>

#include <benchmark/benchmark.h>

using namespace spacearm;

namespace {
Scenario paperFile() { return loadScenario(SPACEARM_SOURCE_DIR "/resources/scenarios/paper_square.json"); }
}  // namespace

/// Args: intervals N, horizon T in tenths of a second.
static void BM_NmpcPaperRun(benchmark::State& st) {
  Scenario s = paperFile();
  s.controller.intervals = static_cast<int>(st.range(0));
  s.controller.horizon = st.range(1) / 10.0;
  Metrics m;
  for (auto _ : st) {
    Simulation sim(s);
    sim.run();
    m = sim.metrics();
  }
  st.counters["ctrl_median_ms"] = m.ctrl_median_ms;
  st.counters["ctrl_p95_ms"] = m.ctrl_p95_ms;
  st.counters["ctrl_max_ms"] = m.ctrl_max_ms;
  st.counters["iters_per_call"] = m.iterations_mean;
  st.counters["rms_error_mm"] = m.rms_error_m * 1e3;
  st.counters["failed"] = m.failures;
}
BENCHMARK(BM_NmpcPaperRun)
    ->Args({20, 10})
    ->Args({10, 10})
    ->Args({40, 10})
    ->Args({20, 5})
    ->Args({20, 20})
    ->Args({10, 5})
    ->Args({40, 20})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->ArgNames({"N", "T_ds"});

static void BM_MsacCall(benchmark::State& st) {
  const Scenario s = paperFile();
  const auto variant = static_cast<MsacJacobian>(st.range(0));
  MsacController c(s.system, MsacGains{}, variant);
  auto ref = makeReference(s);
  State x = s.initial;
  x.v[3] = 0.01;
  std::vector<ReferencePoint> preview{ref->at(1.0)};
  ControlInput in{1.0, &x, &preview, 0.002, ref.get()};
  for (auto _ : st) {
    in.t += 0.002;
    benchmark::DoNotOptimize(c.compute(in).torque.data());
  }
  st.SetLabel(c.name());
}
BENCHMARK(BM_MsacCall)->DenseRange(0, 3);
