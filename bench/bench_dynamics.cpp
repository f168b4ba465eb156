// Benchmarks of the model: forward dynamics (ABA) against n, its AD Jacobian, the RK4
// interval Jacobian the NMPC uses, the mass matrix both ways, and a whole open-loop run.
#include <spacearm/derivatives.hpp>
#include <spacearm/dynamics.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/simulation.hpp>
#include <spacearm/spatial.hpp>

#include <benchmark/benchmark.h>

#include <random>

using namespace spacearm;

namespace {
SystemParams chain(int n) {
  if (n == 2) return paperScenario().system;
  SystemParams s = paperScenario().system;
  s.links.clear();
  for (int i = 0; i < n; ++i) s.links.push_back(LinkParams{1.0 + 0.1 * i, 0.05, 1.2 / n, 0.6 / n});
  s.torque_limit = VectorXd::Constant(n, 50);
  return s;
}
VectorXd rnd(int n, unsigned seed) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  VectorXd x(n);
  for (int i = 0; i < n; ++i) x[i] = u(g);
  return x;
}
}  // namespace

static void BM_ForwardDynamics(benchmark::State& st) {
  const SystemParams sys = chain(static_cast<int>(st.range(0)));
  ForwardDynamics fd(sys);
  const VectorXd q = rnd(sys.dofs(), 1), v = rnd(sys.dofs(), 2), u = rnd(sys.joints(), 3);
  VectorXd qdd(sys.dofs());
  for (auto _ : st) {
    fd.compute(q, v, u, qdd);
    benchmark::DoNotOptimize(qdd.data());
  }
  st.SetComplexityN(st.range(0));
}
BENCHMARK(BM_ForwardDynamics)->Arg(2)->Arg(4)->Arg(8)->Arg(16)->Complexity();

static void BM_ForwardDynamicsJacobian(benchmark::State& st) {
  const SystemParams sys = chain(static_cast<int>(st.range(0)));
  DynamicsDerivatives dd(sys);
  const VectorXd q = rnd(sys.dofs(), 1), v = rnd(sys.dofs(), 2), u = rnd(sys.joints(), 3);
  VectorXd qdd;
  MatrixXd J;
  for (auto _ : st) {
    dd.compute(q, v, u, qdd, J);
    benchmark::DoNotOptimize(J.data());
  }
}
BENCHMARK(BM_ForwardDynamicsJacobian)->Arg(2)->Arg(4);

static void BM_Rk4IntervalJacobian(benchmark::State& st) {
  const SystemParams sys = chain(2);
  Rk4Derivatives rk(sys, 0.05, static_cast<int>(st.range(0)));
  const VectorXd x = rnd(2 * sys.dofs(), 4), u = rnd(2, 5);
  VectorXd next;
  MatrixXd Fx, Fu;
  for (auto _ : st) {
    rk.compute(x, u, next, &Fx, &Fu);
    benchmark::DoNotOptimize(Fx.data());
  }
}
BENCHMARK(BM_Rk4IntervalJacobian)->Arg(1)->Arg(2);

static void BM_MassMatrixRecursion(benchmark::State& st) {
  const SystemParams sys = chain(static_cast<int>(st.range(0)));
  const VectorXd q = rnd(sys.dofs(), 1);
  for (auto _ : st) benchmark::DoNotOptimize(massMatrix(sys, q));
}
BENCHMARK(BM_MassMatrixRecursion)->Arg(2)->Arg(8);

static void BM_MassMatrixBlocks(benchmark::State& st) {
  const SystemParams sys = chain(static_cast<int>(st.range(0)));
  const VectorXd q = rnd(sys.dofs(), 1);
  for (auto _ : st) benchmark::DoNotOptimize(massMatrixBlocks(sys, q));
}
BENCHMARK(BM_MassMatrixBlocks)->Arg(2)->Arg(8);

static void BM_OpenLoopRunPaper22s(benchmark::State& st) {
  Scenario s = paperScenario();
  s.controller.type = "none";
  for (auto _ : st) {
    Simulation sim(s);
    sim.run();
    benchmark::DoNotOptimize(sim.state().q.data());
  }
  st.SetLabel("22 s of simulated time at 1 ms");
}
BENCHMARK(BM_OpenLoopRunPaper22s)->Unit(benchmark::kMillisecond);

// timeseries.csv of a 22 s MSAC run: 11000 rows with the adaptive gains.
static void BM_TimeseriesCsvMsac22s(benchmark::State& st) {
  Scenario s = paperScenario();
  s.controller.type = "msac";
  Simulation sim(s);
  sim.run();
  const SimulationResult run = sim.result();
  for (auto _ : st) benchmark::DoNotOptimize(timeseriesCsv(run).size());
  st.SetLabel(std::to_string(run.samples().size()) + " rows");
}
BENCHMARK(BM_TimeseriesCsvMsac22s)->Unit(benchmark::kMillisecond);

namespace {
/// A 6-DoF arm of about 2 m reach, axes z-y-y-z-y-z, on a 300 kg satellite.
SpatialSystem spatialArm6() {
  SpatialSystem s;
  s.satellite.mass = 300;
  s.satellite.inertia << 60, 55, 45, 1.5, -0.8, 0.6;
  const double mass[] = {12, 15, 8, 3, 2, 1.5}, length[] = {0.25, 0.9, 0.8, 0.1, 0.1, 0.15};
  const char axis[] = "zyyzyz";
  Vector3d origin(0.9, 0.1, 0.7);
  for (int i = 0; i < 6; ++i) {
    SpatialLink l;
    l.joint_origin = origin;
    l.joint_axis = axis[i] == 'z' ? Vector3d::UnitZ() : Vector3d::UnitY();
    l.mass = mass[i];
    l.com = Vector3d(0.01, 0.005, 0.5 * length[i]);
    const double I = mass[i] * length[i] * length[i] / 12;
    l.inertia << I + 0.01, I + 0.012, 0.01, 0.0005, 0, 0.0002;
    s.links.push_back(l);
    origin = Vector3d(0, 0, length[i]);
  }
  s.ee = Vector3d(0, 0, 0.15);
  s.torque_limit = VectorXd::Constant(6, 100);
  return s;
}
}  // namespace

static void BM_ForwardDynamicsSpatial(benchmark::State& st) {
  const SpatialSystem sys = spatialArm6();
  SpatialForwardDynamics fd(sys);
  VectorXd q = rnd(sys.configurations(), 1);
  q.segment<4>(3).normalize();
  const VectorXd v = rnd(sys.dofs(), 2), u = rnd(sys.joints(), 3);
  VectorXd vdot(sys.dofs());
  for (auto _ : st) {
    fd.compute(q, v, u, vdot);
    benchmark::DoNotOptimize(vdot.data());
  }
  st.SetLabel("6-DoF arm, free base");
}
BENCHMARK(BM_ForwardDynamicsSpatial);
