// Benchmarks of the model: forward dynamics (ABA) against n, its AD Jacobian, the RK4
// interval Jacobian the NMPC uses, the mass matrix both ways, and a whole open-loop run.
#include <spacearm/derivatives.hpp>
#include <spacearm/dynamics.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/simulation.hpp>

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
