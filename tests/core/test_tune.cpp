// tune against brute force: on one gain, the tuner's best run is as good as the best of a
// fine scan of the same range, and it respects the torque bound.
#include <spacearm/simulation.hpp>
#include <spacearm/tune.hpp>

#include <gtest/gtest.h>

#include <cmath>

using namespace spacearm;

namespace {

/// MSAC on the paper's arm on a satellite heavy enough to be a fixed base, for 3 s of the
/// square: a one-gain problem whose runs are cheap.
Scenario fixedBaseMsac() {
  Scenario s = paperScenario();
  s.system.satellite.mass = 1e6;
  s.system.satellite.inertia = 1e6;
  s.controller.type = "msac";
  s.controller.msac.jacobian = "geometric_transpose";
  s.simulation.duration = 3.0;
  return s;
}

struct Scan {
  double best_value = NAN, best_objective = INFINITY;
};

/// Runs every one of `count` log-spaced values of `key` and keeps the best feasible one.
Scan bruteForce(const Scenario& s, const TunedParameter& p, int count, double max_peak) {
  Scan scan;
  for (int i = 0; i < count; ++i) {
    const double v = std::exp(std::log(p.low) + i * (std::log(p.high) - std::log(p.low)) / (count - 1));
    Simulation sim(withTunedValues(s, {p}, {v}));
    sim.run();
    const Metrics m = sim.metrics();
    if (m.max_abs_torque_Nm.maxCoeff() > max_peak) continue;
    if (m.rms_error_m < scan.best_objective) {
      scan.best_objective = m.rms_error_m;
      scan.best_value = v;
    }
  }
  return scan;
}

}  // namespace

TEST(Tune, OneGainMatchesAFineScanAndRespectsTheTorqueBound) {
  const Scenario s = fixedBaseMsac();
  // Unconstrained first; then with a bound below that optimum's peak, so that it binds.
  double bound = std::numeric_limits<double>::infinity(), unconstrained = 0;
  for (int pass = 0; pass < 2; ++pass) {
    TuneSpec spec;
    spec.parameters = {{"controller.gains.kd0", 1.0, 1000.0, true}};
    spec.max_peak_torque = bound;
    spec.max_evaluations = 20;
    spec.jobs = 2;
    const TuneResult r = tune(s, spec);
    ASSERT_GE(r.best, 0) << "bound " << bound;
    EXPECT_LE(static_cast<int>(r.evaluations.size()), spec.max_evaluations);
    const TuneEvaluation& best = r.evaluations[r.best];
    EXPECT_TRUE(best.feasible);
    EXPECT_LE(best.peak_torque, bound);
    // The best run is what a fresh run of its values gives.
    Simulation again(withTunedValues(s, spec.parameters, best.values));
    again.run();
    EXPECT_EQ(again.metrics().rms_error_m, best.objective);
    // At least as good as 61 log-spaced values (within 1 %), none of which it ran.
    const Scan scan = bruteForce(s, spec.parameters[0], 61, bound);
    ASSERT_TRUE(std::isfinite(scan.best_objective));
    EXPECT_LE(best.objective, scan.best_objective * 1.01)
        << "bound " << bound << ": tuned kd0 " << best.values[0] << ", scan's " << scan.best_value;
    std::printf("[tune] bound %g: kd0 %.4g (rms %.5f mm, peak %.3f N m, %zu runs); scan kd0 %.4g (rms %.5f mm)\n", bound,
                best.values[0], best.objective * 1e3, best.peak_torque, r.evaluations.size(), scan.best_value,
                scan.best_objective * 1e3);
    // A bound that binds costs accuracy.
    if (pass == 1) {
      EXPECT_GT(best.objective, unconstrained);
    }
    unconstrained = best.objective;
    bound = 0.8 * best.peak_torque;
  }
}

TEST(Tune, RefusesBoundsTheScenarioDoesNotAdmitAndKeysItDoesNotHave) {
  const Scenario s = fixedBaseMsac();
  TuneSpec spec;
  spec.parameters = {{"controller.weights.torques", 1e-3, 1.0, true}};  // an NMPC weight under MSAC
  EXPECT_THROW(tune(s, spec), InputError);
  spec.parameters = {parseTunedParameter("controller.gains.kd0=-5:5:linear")};
  try {
    tune(s, spec);
    ADD_FAILURE() << "a negative gain was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.gains.kd0"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parseTunedParameter("controller.gains.kd0=0:5"), InputError);  // log scale from 0
  EXPECT_THROW(parseTunedParameter("controller.gains.kd0=5:1"), InputError);
  EXPECT_THROW(parsePeakTorqueConstraint("peak_torque<50"), InputError);
  EXPECT_EQ(parsePeakTorqueConstraint("peak_torque<=12.5"), 12.5);
}
