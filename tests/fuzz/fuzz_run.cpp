// A resolved scenario's reference, controller and plant: the reader's checks and the
// simulation's together either refuse it (InputError) or run it; nothing non-finite reaches
// the plant in the first steps.
#include <spacearm/simulation.hpp>
#include <spacearm/spatial_simulation.hpp>

#include <algorithm>
#include <cstdlib>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace spacearm;
  try {
    Scenario s = parseScenario(fuzz::text(data, size), "/nonexistent");
    // Robustness, not speed, is checked here: the optimal planner's own solve and budgets a
    // user may choose large (iterations, intervals, plant steps per control period) are
    // kept to what runs within the fuzzer's per-input time.
    if (s.reference.type == "planned" || s.simulation.control_period / s.simulation.step > 1000) return 0;
    // The first call's cold start gets ten times the iterations: a stiff scenario (a 5.6 m
    // link moving at 8 m/s) spent them all, 200 SQP iterations of 200 QP iterations each,
    // and took seconds under the sanitizers.
    const bool ipopt = s.controller.type == "nmpc" && s.controller.nmpc.solver.method == "ipopt";
    s.controller.nmpc.solver.max_iterations = std::min(s.controller.nmpc.solver.max_iterations, ipopt ? 2 : 5);
    s.controller.nmpc.solver.qp_max_iterations = std::min(s.controller.nmpc.solver.qp_max_iterations, 50);
    s.controller.nmpc.intervals = std::min(s.controller.nmpc.intervals, 100);
    s.controller.nmpc.solver.substeps = std::min(s.controller.nmpc.solver.substeps, 10);
    checkControllerTiming(s);
    if (s.spatial) {
      SpatialSimulation sim(s);
      for (int k = 0; k < 5 && !sim.finished(); ++k)
        if (!sim.step().u.allFinite()) std::abort();
      return 0;
    }
    Simulation sim(s);
    // An Ipopt solve costs about 100 ms under the sanitizers (MUMPS's large work arrays are
    // poisoned and unpoisoned each time; the default scenario's five steps took a second):
    // two steps of it, with fewer iterations above.
    for (int k = 0; k < (ipopt ? 2 : 5) && !sim.finished(); ++k)
      if (!sim.step().u.allFinite()) std::abort();
  } catch (const InputError&) {
  }
  return 0;
}
