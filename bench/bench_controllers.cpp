// Benchmarks of the controllers on the paper's scenario: NMPC per call over a whole run
// (median, p95, max and Ipopt iterations as counters) across N and T, and one MSAC call.
#include <spacearm/msac.hpp>
#include <spacearm/reduced_model.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/simulation.hpp>
#include <spacearm/spatial_nmpc.hpp>
#include <spacearm/spatial_simulation.hpp>

#include <benchmark/benchmark.h>

#include <algorithm>

using namespace spacearm;

namespace {
Scenario paperFile() { return loadScenario(SPACEARM_SOURCE_DIR "/resources/scenarios/paper_square.json"); }
}  // namespace

/// Args: intervals N, horizon T in tenths of a second.
static void BM_NmpcPaperRun(benchmark::State& st) {
  Scenario s = paperFile();
  s.controller.nmpc.intervals = static_cast<int>(st.range(0));
  s.controller.nmpc.horizon = st.range(1) / 10.0;
  s.simulation.control_period = std::min(0.05, s.controller.nmpc.horizon / s.controller.nmpc.intervals);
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

namespace {
/// Runs a scenario's simulation (planar or spatial) and reports its NMPC calls: Google
/// Benchmark's time is the mean controller call (manual time); the median, p95 and the two
/// phases are counters.
template <class Sim = Simulation>
void reportControllerCalls(benchmark::State& st, const Scenario& s) {
  Metrics m;
  for (auto _ : st) {
    Sim sim(s);
    double total = 0;
    int count = 0;
    while (!sim.finished()) {
      const auto& smp = sim.step();
      total += smp.ctrl_ms;
      ++count;
    }
    st.SetIterationTime(total / count * 1e-3);
    m = sim.metrics();
  }
  st.counters["median_us"] = m.ctrl_median_ms * 1e3;
  st.counters["p95_us"] = m.ctrl_p95_ms * 1e3;
  st.counters["prep_median_us"] = m.ctrl_prep_median_ms * 1e3;
  st.counters["feedback_median_us"] = m.ctrl_feedback_median_ms * 1e3;
  st.counters["rms_error_mm"] = m.rms_error_m * 1e3;
  st.counters["run_wall_s"] = m.wall_time_s;
  st.counters["failed"] = m.failures;
}
}  // namespace

/// The real-time iteration on the paper's scenario (N = 20, T = 1 s, re-planning every 50 ms).
static void BM_NmpcRti(benchmark::State& st) {
  Scenario s = paperFile();
  s.controller.nmpc.solver.method = "rti";
  reportControllerCalls(st, s);
}
BENCHMARK(BM_NmpcRti)->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(3);

/// Converged SQP and Ipopt on the same problem (per call).
static void BM_NmpcSqp(benchmark::State& st) {
  Scenario s = paperFile();
  s.controller.nmpc.solver.method = "sqp";
  reportControllerCalls(st, s);
}
BENCHMARK(BM_NmpcSqp)->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(1);
static void BM_NmpcIpopt(benchmark::State& st) {
  Scenario s = paperFile();
  s.controller.nmpc.solver.method = "ipopt";
  reportControllerCalls(st, s);
}
BENCHMARK(BM_NmpcIpopt)->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(1);

/// Args: intervals N, joints n. The paper's arm with copies of its last link (which bring
/// a light torque weight beyond two joints), T = 1 s, re-planning every 10 ms over 4 s of
/// the square.
static void BM_NmpcRtiScaling(benchmark::State& st) {
  Scenario s = paperFile();
  while (s.system.joints() < st.range(1)) s = withLinkAdded(s);
  s.controller.nmpc.solver.method = "rti";
  s.controller.nmpc.intervals = static_cast<int>(st.range(0));
  s.simulation.control_period = 0.01;
  s.simulation.duration = 4.0;
  s.simulation.allow_unreachable = true;
  reportControllerCalls(st, s);
}
BENCHMARK(BM_NmpcRtiScaling)
    ->ArgsProduct({{10, 20, 40, 80}, {2, 4, 8}})
    ->ArgNames({"N", "n"})
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond)
    ->Iterations(1);

/// One shooting interval of the reduced prediction model with ∂F/∂x and ∂F/∂u, and its
/// outputs with their Jacobian (paper system, 50 ms, one RK4 step).
static void BM_ReducedIntervalSensitivities(benchmark::State& st) {
  const Scenario s = paperFile();
  ReducedShootingModel model(s.system, 0.05, 1);
  VectorXd x = reducedState(s.initial), u = VectorXd::Constant(2, 0.5), next;
  x[3] = 0.1;
  MatrixXd Fx, Fu;
  for (auto _ : st) {
    model.step(x, u, next, &Fx, &Fu);
    benchmark::DoNotOptimize(Fx.data());
  }
}
BENCHMARK(BM_ReducedIntervalSensitivities);
static void BM_ReducedOutputJacobian(benchmark::State& st) {
  const Scenario s = paperFile();
  ReducedShootingModel model(s.system, 0.05, 1);
  VectorXd x = reducedState(s.initial), y;
  MatrixXd Jy;
  for (auto _ : st) {
    model.output(x, y, Jy);
    benchmark::DoNotOptimize(Jy.data());
  }
}
BENCHMARK(BM_ReducedOutputJacobian);

namespace {
Scenario spatialSquareFile() {
  return loadScenario(SPACEARM_SOURCE_DIR "/resources/scenarios/spatial_square.json");
}
}  // namespace

/// The real-time iteration on the 6-DoF square (N = 20, T = 1 s, re-planning every 50 ms),
/// over its first 4 s.
static void BM_SpatialNmpcRti(benchmark::State& st) {
  Scenario s = spatialSquareFile();
  s.simulation.duration = 4.0;
  reportControllerCalls<SpatialSimulation>(st, s);
}
BENCHMARK(BM_SpatialNmpcRti)->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(1);

/// The same with the intervals linearised on two threads (the plan is the same).
static void BM_SpatialNmpcRtiTwoThreads(benchmark::State& st) {
  Scenario s = spatialSquareFile();
  s.simulation.duration = 4.0;
  s.controller.nmpc.solver.threads = 2;
  reportControllerCalls<SpatialSimulation>(st, s);
}
BENCHMARK(BM_SpatialNmpcRtiTwoThreads)->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(1);

/// One 50 ms shooting interval of the 6-DoF model with ∂F/∂x and ∂F/∂u (one RK4 step).
static void BM_SpatialIntervalSensitivities(benchmark::State& st) {
  const Scenario s = spatialSquareFile();
  SpatialShootingModel model(*s.spatial, 0.05, 1);
  VectorXd x(model.nx()), next;
  x << s.initial.q, s.initial.v;
  x.tail(6).setConstant(0.1);
  const VectorXd u = VectorXd::Constant(model.nu(), 0.5);
  MatrixXd Fx, Fu;
  for (auto _ : st) {
    model.step(x, u, next, &Fx, &Fu);
    benchmark::DoNotOptimize(Fx.data());
  }
}
BENCHMARK(BM_SpatialIntervalSensitivities)->Unit(benchmark::kMicrosecond);
