// The actuation delay (simulation.delay): what acts on the plant, and when.
#include "test_support.hpp"

#include <spacearm/controller.hpp>
#include <spacearm/dynamics.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/simulation.hpp>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

using namespace spacearm;
using namespace spacearm::test;

namespace {

/// A controller whose output is a known function of the time alone, so the torque acting
/// at any instant says exactly when it was computed. It also reports a fixed split of its
/// time into the two phases of a real-time iteration.
class ClockController : public Controller {
 public:
  explicit ClockController(double own_period = 0.0) : own_period_(own_period) {}
  std::string name() const override { return "clock"; }
  double period() const override { return own_period_; }
  ControlOutput compute(const ControlInput& in) override {
    ControlOutput out;
    out.torque = torqueAt(in.t);
    out.prep_ms = 1.0 + in.t;
    out.feedback_ms = 2.0;
    return out;
  }
  /// Well inside the 50 N m limit over the short runs here, and never zero.
  static VectorXd torqueAt(double t) { return Eigen::Vector2d(1.0 + 10.0 * t, -0.5 - 5.0 * t); }

 private:
  double own_period_;
};

/// The paper's system at rest, a short run on a 2 ms control period over 1 ms plant steps.
Scenario shortRun(const std::string& delay = "none", double delay_seconds = 0.0) {
  Scenario s = paperScenario();
  s.controller.type = "none";
  s.simulation.duration = 0.1;
  s.simulation.step = 0.001;
  s.simulation.control_period = 0.002;
  s.simulation.delay = delay;
  s.simulation.delay_seconds = delay_seconds;
  return s;
}

std::vector<Sample> runWith(const Scenario& s, std::unique_ptr<Controller> c) {
  Simulation sim(s, std::move(c));
  sim.run();
  return sim.samples();
}

double largestStateDifference(const State& a, const State& b) {
  return std::max((a.q - b.q).cwiseAbs().maxCoeff(), (a.v - b.v).cwiseAbs().maxCoeff());
}

}  // namespace

TEST(Delay, NoneAppliesEachTorqueAtItsOwnInstant) {
  Simulation sim(shortRun(), std::make_unique<ClockController>());
  sim.run();
  EXPECT_DOUBLE_EQ(sim.delay(), 0.0);
  ASSERT_EQ(sim.samples().size(), 50u);
  for (const Sample& s : sim.samples()) EXPECT_TRUE(s.u.isApprox(ClockController::torqueAt(s.t), 1e-15)) << s.t;
}

TEST(Delay, OnePeriodActsFromTheNextInstantWithZeroBefore) {
  Simulation sim(shortRun("one_period"), std::make_unique<ClockController>());
  sim.run();
  EXPECT_DOUBLE_EQ(sim.delay(), 0.002);
  const auto& smp = sim.samples();
  ASSERT_EQ(smp.size(), 50u);
  EXPECT_TRUE(smp[0].u.isZero());
  for (size_t k = 1; k < smp.size(); ++k)
    EXPECT_TRUE(smp[k].u.isApprox(ClockController::torqueAt(smp[k - 1].t), 1e-15)) << k;
}

TEST(Delay, FourMillisecondsOnATwoMillisecondPeriodShiftsByTwoInstants) {
  Simulation sim(shortRun("seconds", 0.004), std::make_unique<ClockController>());
  sim.run();
  const auto& smp = sim.samples();
  ASSERT_EQ(smp.size(), 50u);
  EXPECT_TRUE(smp[0].u.isZero());
  EXPECT_TRUE(smp[1].u.isZero());
  for (size_t k = 2; k < smp.size(); ++k)
    EXPECT_TRUE(smp[k].u.isApprox(ClockController::torqueAt(smp[k - 2].t), 1e-15)) << k;
  // The metrics are about what acted: the last two torques computed never reached the plant.
  const Metrics m = sim.metrics();
  EXPECT_DOUBLE_EQ(m.max_abs_torque_Nm[0], ClockController::torqueAt(smp[47].t)[0]);
  EXPECT_DOUBLE_EQ(m.delay_s, 0.004);
  EXPECT_DOUBLE_EQ(m.control_period_s, 0.002);
}

TEST(Delay, OnePeriodIsTheControllersOwnPeriod) {
  Scenario s = shortRun("one_period");
  s.simulation.control_period = 0.05;  // not the one in force: the controller runs every 4 ms
  Simulation sim(s, std::make_unique<ClockController>(0.004));
  sim.run();
  EXPECT_DOUBLE_EQ(sim.controlPeriod(), 0.004);
  EXPECT_DOUBLE_EQ(sim.delay(), 0.004);
  const auto& smp = sim.samples();
  ASSERT_EQ(smp.size(), 25u);
  EXPECT_TRUE(smp[0].u.isZero());
  for (size_t k = 1; k < smp.size(); ++k)
    EXPECT_TRUE(smp[k].u.isApprox(ClockController::torqueAt(smp[k - 1].t), 1e-15)) << k;
}

TEST(Delay, DelayedClosedLoopIsTheShiftedOpenLoopOnThePlant) {
  // With a 4 ms delay the plant sees no torque for 4 ms, then the torque computed at t − 4 ms:
  // exactly an undelayed open-loop run of that shifted sequence.
  const std::vector<Sample> delayed = runWith(shortRun("seconds", 0.004), std::make_unique<ClockController>());
  std::vector<double> times{0.0};
  std::vector<VectorXd> torques{VectorXd::Zero(2)};
  for (int k = 0; k + 2 < 50; ++k) {
    times.push_back((k + 2) * 0.002);
    torques.push_back(ClockController::torqueAt(k * 0.002));
  }
  const std::vector<Sample> shifted = runWith(shortRun(), std::make_unique<OpenLoopController>(times, torques));
  const std::vector<Sample> undelayed = runWith(shortRun(), std::make_unique<ClockController>());
  ASSERT_EQ(delayed.size(), shifted.size());
  for (size_t k = 0; k < delayed.size(); ++k) {
    EXPECT_LT(largestStateDifference(delayed[k].x, shifted[k].x), 1e-12) << k;
    EXPECT_EQ(delayed[k].u, shifted[k].u) << k;
  }
  // The check can tell: without the delay the trajectory is another one.
  EXPECT_GT(largestStateDifference(delayed.back().x, undelayed.back().x), 1e-6);
}

TEST(Delay, HalfAPeriodChangesTheTorqueWithinThePeriodAndIntegratesIt) {
  // 1 ms on a 2 ms period: the torque computed at t_k acts from t_k + 1 ms to t_{k+1} + 1 ms.
  const std::vector<Sample> delayed = runWith(shortRun("seconds", 0.001), std::make_unique<ClockController>());
  ASSERT_EQ(delayed.size(), 50u);
  // Recorded at each instant: the torque acting at its start, the previous one.
  EXPECT_TRUE(delayed[0].u.isZero());
  for (size_t k = 1; k < delayed.size(); ++k)
    EXPECT_TRUE(delayed[k].u.isApprox(ClockController::torqueAt(delayed[k - 1].t), 1e-15)) << k;
  // The same torques, open loop, on a 1 ms control period: zero for 1 ms, then each one
  // from 1 ms after the instant it was computed at.
  std::vector<double> times{0.0};
  std::vector<VectorXd> torques{VectorXd::Zero(2)};
  for (int k = 0; k < 50; ++k) {
    times.push_back((2 * k + 1) * 0.001);
    torques.push_back(ClockController::torqueAt(k * 0.002));
  }
  Scenario fine = shortRun();
  fine.simulation.control_period = 0.001;
  const std::vector<Sample> shifted = runWith(fine, std::make_unique<OpenLoopController>(times, torques));
  ASSERT_EQ(shifted.size(), 100u);
  for (size_t k = 0; k < delayed.size(); ++k)
    EXPECT_LT(largestStateDifference(delayed[k].x, shifted[2 * k].x), 1e-12) << k;
}

TEST(Delay, OffThePlantGridIsRefusedByTheSimulator) {
  for (const double d : {0.0015, -0.001}) {
    try {
      Simulation sim(shortRun("seconds", d), std::make_unique<ClockController>());
      FAIL() << "a delay of " << d << " s was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("simulation.delay"), std::string::npos) << e.what();
    }
  }
}

TEST(Delay, PhasesOfTheControllersTimeAreRecordedAndSummarised) {
  Scenario s = shortRun("one_period");
  Simulation sim(s, std::make_unique<ClockController>());
  sim.run();
  const auto& smp = sim.samples();
  EXPECT_DOUBLE_EQ(smp[3].prep_ms, 1.0 + smp[3].t);
  EXPECT_DOUBLE_EQ(smp[3].feedback_ms, 2.0);
  const Metrics m = sim.metrics();
  // 50 instants 0, 2, ..., 98 ms: the median of 1 + t is 1 + 49 ms.
  EXPECT_NEAR(m.ctrl_prep_median_ms, 1.049, 1e-12);
  EXPECT_DOUBLE_EQ(m.ctrl_feedback_median_ms, 2.0);
  const auto j = nlohmann::json::parse(m.json());
  EXPECT_NEAR(j["controller_time_ms"]["preparation_median"].get<double>(), 1.049, 1e-12);
  EXPECT_DOUBLE_EQ(j["controller_time_ms"]["feedback_median"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(j["control_period_s"].get<double>(), 0.002);
  EXPECT_DOUBLE_EQ(j["delay_s"].get<double>(), 0.002);
  const std::string csv = timeseriesCsv(sim.result());
  EXPECT_NE(csv.substr(0, csv.find('\n')).find(",ctrl_ms,ctrl_prep_ms,ctrl_feedback_ms,iterations,"), std::string::npos);
}

TEST(ErrorWindows, CornerAndAfterStartErrorsOfAStillArm) {
  // With no torque and no momentum the arm stays still, so the error at each plant step is
  // the reference's distance from the start point: the metrics' windows are checked against
  // that profile, summed here independently.
  Scenario s = loadScenario(sourcePath("resources/scenarios/paper_square.json"));
  s.controller.type = "none";
  s.simulation.corner_window = 0.3;
  Simulation sim(s);
  sim.run();
  const Metrics m = sim.metrics();
  ASSERT_EQ(m.corner_times_s.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(m.corner_times_s[i], 5.0 * (i + 1), 1e-12);
  const auto ref = makeReference(s);
  const Vector2d start = endEffector(s.system, s.initial.q);
  const double h = s.simulation.step;
  double corner_sq = 0, corner_max = 0, late_sq = 0, late_max = 0;
  int corner_n = 0, late_n = 0;
  const int steps = static_cast<int>(std::lround(s.simulation.duration / h));
  for (int k = 0; k < steps; ++k) {
    const double t = k * h, e = (ref->at(t).p - start).norm();
    bool near_corner = false;
    for (double c : {5.0, 10.0, 15.0, 20.0}) near_corner = near_corner || std::abs(t - c) <= 0.3 + 1e-12;
    if (near_corner) {
      corner_sq += e * e;
      corner_max = std::max(corner_max, e);
      ++corner_n;
    }
    if (t >= 0.3 - 1e-12) {
      late_sq += e * e;
      late_max = std::max(late_max, e);
      ++late_n;
    }
  }
  EXPECT_EQ(corner_n, 4 * 601);  // ±0.3 s at 1 ms, both ends included
  EXPECT_NEAR(m.corner_rms_error_m, std::sqrt(corner_sq / corner_n), 1e-12);
  EXPECT_NEAR(m.corner_max_error_m, corner_max, 1e-12);
  EXPECT_NEAR(m.late_rms_error_m, std::sqrt(late_sq / late_n), 1e-12);
  EXPECT_NEAR(m.late_max_error_m, late_max, 1e-12);
  // The corner at 10 s is the square's far corner, √2 · 0.2 m from the start.
  EXPECT_NEAR(m.corner_max_error_m, std::sqrt(2.0) * 0.2, 1e-6);
}

TEST(Actuators, ASlewRateLimitRampsTheTorqueAtThatRate) {
  // The command jumps to 1 N m (and −0.5) at t = 0; the actuators may change by 10 N m/s:
  // 0.01 N m per 1 ms plant step, so the torque reads min(1, 10 (t + h)) at each instant.
  Scenario s = shortRun();
  s.disturbances.torque_rate_limit = Eigen::Vector2d(10.0, 10.0);
  class Step : public Controller {
   public:
    std::string name() const override { return "step"; }
    ControlOutput compute(const ControlInput&) override {
      ControlOutput out;
      out.torque = Eigen::Vector2d(1.0, -0.5);
      return out;
    }
  };
  const std::vector<Sample> samples = runWith(s, std::make_unique<Step>());
  for (const Sample& smp : samples) {
    EXPECT_NEAR(smp.u[0], std::min(1.0, 10.0 * (smp.t + 0.001)), 1e-12) << smp.t;
    EXPECT_NEAR(smp.u[1], -std::min(0.5, 10.0 * (smp.t + 0.001)), 1e-12) << smp.t;
  }
  // Without the limit the command acts at once.
  s.disturbances.torque_rate_limit.resize(0);
  for (const Sample& smp : runWith(s, std::make_unique<Step>())) EXPECT_EQ(smp.u[0], 1.0);
}

TEST(Actuators, ZeroNoiseIsTheNoiseFreeRunAndASeedReproducesARun) {
  Scenario s = loadScenario(sourcePath("resources/scenarios/paper_square.json"));
  s.controller.type = "msac";
  s.simulation.duration = 2.0;
  auto columns = [](const Scenario& sc) {
    Simulation sim(sc);
    sim.run();
    std::vector<double> v;
    for (const Sample& smp : sim.samples()) {
      v.insert(v.end(), smp.x.q.data(), smp.x.q.data() + smp.x.q.size());
      v.insert(v.end(), smp.u.data(), smp.u.data() + smp.u.size());
    }
    return v;
  };
  const std::vector<double> clean = columns(s);
  Scenario zero = s;
  zero.disturbances.torque_noise_std = VectorXd::Zero(2);
  zero.disturbances.measurement_noise_std = VectorXd::Zero(10);
  EXPECT_EQ(columns(zero), clean);  // bit for bit
  Scenario noisy = s;
  noisy.disturbances.torque_noise_std = VectorXd::Constant(2, 0.2);
  noisy.disturbances.measurement_noise_std = VectorXd::Constant(10, 1e-4);
  noisy.disturbances.seed = 7;
  const std::vector<double> a = columns(noisy), b = columns(noisy);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, clean);
  noisy.disturbances.seed = 8;
  EXPECT_NE(columns(noisy), a);
}

TEST(NumericalFaults, ASingularPlantStopsTheRunNamingTheTimeAndTheCause) {
  // The plant's second link nearly massless and without inertia: its mass matrix is
  // singular and, under the paper's torques, the first plant step's accelerations are not
  // finite.
  Scenario s = loadScenario(test::sourcePath("resources/scenarios/paper_square_open_loop.json"));
  SystemParams plant = s.system;
  plant.links[1].mass = 1e-300;
  plant.links[1].inertia = 1e-300;
  plant.links[0].inertia = 1e-300;
  plant.links[0].com = 0;
  s.plant = plant;
  Simulation sim(s);
  sim.run();
  EXPECT_TRUE(sim.finished());
  EXPECT_NE(sim.fault().find("t = 0 s"), std::string::npos) << sim.fault();
  EXPECT_NE(sim.fault().find("mass matrix is singular"), std::string::npos) << sim.fault();
  const Metrics m = sim.metrics();
  EXPECT_FALSE(m.completed);
  EXPECT_EQ(m.fault, sim.fault());
  EXPECT_LT(m.steps, sim.totalSteps());
  // What was computed stays finite, and the metrics say so when read back.
  for (const Sample& x : sim.samples()) EXPECT_TRUE(x.x.q.allFinite() && x.x.v.allFinite());
  EXPECT_TRUE(sim.state().q.allFinite());
  EXPECT_EQ(Metrics::fromJson(m.json()).fault, m.fault);
  // The same system as the model runs to its end without a fault.
  s.plant.reset();
  Simulation nominal(s);
  nominal.run();
  EXPECT_TRUE(nominal.fault().empty());
  EXPECT_TRUE(nominal.metrics().completed);
}
