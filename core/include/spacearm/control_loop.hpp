#pragma once
/// What the planar and the spatial simulators share: the timing of the control loop, the
/// actuators (delay, saturation, slew rate), the error windows and the metrics of a run.
#include <spacearm/controller.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/metrics.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <deque>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace spacearm::detail {

/// The loop's timing for a controller whose own period is `controller_period` (0: the
/// scenario's). Throws InputError for a period or delay off the plant's step grid, or a run
/// too long to record.
struct LoopTiming {
  double period = 0.05;  ///< the control period in force [s]
  int substeps = 1;      ///< plant steps per control period
  double delay = 0;      ///< the actuation delay in force [s]
  int delay_steps = 0;   ///< the delay in plant steps
  int total_steps = 0;   ///< control periods in the run
  double step() const { return period / substeps; }
};
LoopTiming loopTiming(const SimulationSpec& sim, double controller_period, const std::string& controller_name,
                      std::vector<std::string>& warnings);

/// The corners a run's corner error is measured at: the reference's key times after its
/// start, up to the end of its motion (the hold that follows changes nothing).
std::vector<double> cornerTimes(const std::vector<double>& key_times, double motion_end);

/// The torque as the plant receives it: the controller's output checked (size, finite) and
/// clamped to the limit, delayed, held, and followed at the actuators' slew rate.
class Actuators {
 public:
  void reset(int joints, int delay_steps);
  /// The checked and clamped torque of a controller's output; a wrong size or a non-finite
  /// value sets status and message.
  static VectorXd checked(const ControlOutput& out, int joints, const VectorXd& limit, ControlStatus& status,
                          std::string& message);
  /// A torque computed at plant step `plant_step`, acting delay_steps later.
  void command(long plant_step, VectorXd u) { in_flight_.emplace_back(plant_step + delay_steps_, std::move(u)); }
  /// The actuators' torque at plant step `plant_step` of length h (slew: per joint, empty
  /// for none).
  const VectorXd& at(long plant_step, double h, const VectorXd& slew);

 private:
  int delay_steps_ = 0;
  /// Computed torques on their way to the plant: (first plant step they act at, torque).
  std::deque<std::pair<long, VectorXd>> in_flight_;
  VectorXd acting_;    ///< the commanded torque in force (after the delay)
  VectorXd actuator_;  ///< the torque the actuators deliver (the command, slew-limited)
};

/// Adds the end-effector error e at plant time ts to a sample's sums: every step, the
/// corner windows and after the start transient.
template <class SampleT>
void addError(SampleT& smp, double e, double ts, const std::vector<double>& corners, double window) {
  smp.error_sq_sum += e * e;
  smp.error_max = std::max(smp.error_max, e);
  ++smp.error_count;
  if (std::any_of(corners.begin(), corners.end(), [&](double c) { return std::abs(ts - c) <= window + 1e-12; })) {
    smp.corner_sq_sum += e * e;
    smp.corner_max = std::max(smp.corner_max, e);
    ++smp.corner_count;
  }
  if (ts >= window - 1e-12) {
    smp.late_sq_sum += e * e;
    smp.late_max = std::max(smp.late_max, e);
    ++smp.late_count;
  }
}

/// Why the plant's state stopped being finite after a step from x under torque u (System:
/// SystemParams or SpatialSystem, whose massMatrix it reads).
template <class System>
std::string faultCause(const System& plant, const State& x, const VectorXd& u) {
  if (!u.allFinite()) return "the torque was not finite";
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(massMatrix(plant, x.q), Eigen::EigenvaluesOnly);
  const double lo = eig.eigenvalues().minCoeff(), hi = eig.eigenvalues().maxCoeff();
  std::ostringstream os;
  os.precision(3);
  if (!(lo > 1e-12 * hi))
    os << "the plant's mass matrix is singular there (eigenvalues " << lo << " to " << hi
       << "): check the plant's masses and inertias";
  else
    os << "its accelerations overflowed (max |u| " << u.cwiseAbs().maxCoeff() << " N m, max |q_dot| "
       << x.v.cwiseAbs().maxCoeff() << ")";
  return os.str();
}

/// A sample's controller fields from the controller's output (whose extras it takes).
template <class SampleT>
void takeOutput(SampleT& smp, ControlOutput& out, double ctrl_ms) {
  smp.status = out.status;
  smp.message = out.message;
  smp.iterations = out.iterations;
  smp.cost = out.cost;
  smp.ctrl_ms = ctrl_ms;
  smp.prep_ms = out.prep_ms;
  smp.feedback_ms = out.feedback_ms;
  smp.extras = std::move(out.extras);
}

/// After a plant step from `before` under u: whether the state x stayed finite. If not, x
/// is put back, fault says when (plant time ts) and the likely cause, and the sample is
/// marked with it.
template <class SampleT, class System>
bool keepFinite(State& x, const State& before, const System& plant, const VectorXd& u, double ts, SampleT& smp,
                std::string& fault) {
  if (x.q.allFinite() && x.v.allFinite()) return true;
  std::ostringstream os;
  os << "t = " << ts << " s: the plant's state is no longer finite; " << faultCause(plant, before, u);
  fault = os.str();
  x = before;
  smp.status = ControlStatus::NonFinite;
  smp.message = fault;
  return false;
}

/// Writes a run's timeseries.csv, metrics.json and scenario.json (last) into dir, each
/// atomically. Throws InputError if dir cannot be written.
void writeRunFiles(const std::string& dir, const std::string& timeseries, const std::string& metrics,
                   const std::string& scenario);


/// The metrics every run has, from its samples (errors, torques, effort, torque rate,
/// controller time, iterations, failures); the caller adds the system's own (drifts).
template <class SampleT>
void addSampleMetrics(Metrics& m, const std::vector<SampleT>& samples, double dt, double wall_s, double end_t) {
  if (samples.empty()) return;
  double sq = 0, corner_sq = 0, late_sq = 0;
  int count = 0, corner_count = 0, late_count = 0;
  std::vector<double> ctrl, prep, feedback;
  m.max_abs_torque_Nm = VectorXd::Zero(samples.front().u.size());
  for (size_t k = 0; k < samples.size(); ++k) {
    const SampleT& s = samples[k];
    // Errors at every plant step, so what happens between control instants counts.
    sq += s.error_sq_sum;
    count += s.error_count;
    m.max_error_m = std::max(m.max_error_m, s.error_max);
    corner_sq += s.corner_sq_sum;
    corner_count += s.corner_count;
    m.corner_max_error_m = std::max(m.corner_max_error_m, s.corner_max);
    late_sq += s.late_sq_sum;
    late_count += s.late_count;
    m.late_max_error_m = std::max(m.late_max_error_m, s.late_max);
    m.max_abs_torque_Nm = m.max_abs_torque_Nm.cwiseMax(s.u.cwiseAbs());
    m.effort += s.u.squaredNorm() * dt;
    if (k > 0) m.max_torque_rate = std::max(m.max_torque_rate, (s.u - samples[k - 1].u).cwiseAbs().maxCoeff() / dt);
    ctrl.push_back(s.ctrl_ms);
    prep.push_back(s.prep_ms);
    feedback.push_back(s.feedback_ms);
    m.iterations_mean += s.iterations;
    m.iterations_max = std::max(m.iterations_max, s.iterations);
    if (s.status != ControlStatus::Ok) ++m.failures;
  }
  m.rms_error_m = count ? std::sqrt(sq / count) : 0.0;
  m.corner_rms_error_m = corner_count ? std::sqrt(corner_sq / corner_count) : 0.0;
  m.late_rms_error_m = late_count ? std::sqrt(late_sq / late_count) : 0.0;
  m.iterations_mean /= samples.size();
  m.ctrl_median_ms = percentile(ctrl, 0.5);
  m.ctrl_p95_ms = percentile(ctrl, 0.95);
  m.ctrl_max_ms = *std::max_element(ctrl.begin(), ctrl.end());
  m.ctrl_prep_median_ms = percentile(prep, 0.5);
  m.ctrl_feedback_median_ms = percentile(feedback, 0.5);
  m.wall_time_s = wall_s;
  m.real_time_factor = wall_s > 0 ? end_t / wall_s : 0.0;
}

}  // namespace spacearm::detail
