#pragma once
/// Tuning a controller on its own terms: the values of a few declared parameters (MSAC's
/// gains, NMPC's weights) that minimise a tracking error over a scenario, subject to a bound
/// on the peak torque. A coarse grid over the bounds runs in parallel; Nelder–Mead then
/// refines the best point, inside the bounds. Every evaluation is a whole run, kept; the
/// budget counts runs, so the result does not depend on the machine.
#include <spacearm/scenario.hpp>
#include <spacearm/simulation.hpp>
#include <spacearm/spatial_simulation.hpp>

#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace spacearm {

/// A tuned parameter: a declared number's key path, or a vector's without its component
/// ("controller.weights.ee_velocity": every component takes the value), and its bounds.
struct TunedParameter {
  std::string key;
  double low = 0, high = 0;
  bool log_scale = true;  ///< searched in log(value): gains and weights span decades
};

struct TuneSpec {
  std::vector<TunedParameter> parameters;
  /// rms_error (the whole run), corner_error (the windows around the reference's corners)
  /// or late_error (after the start transient).
  std::string objective = "rms_error";
  /// The peak torque's bound: max over joints and instants of |u_i| [N m]; +inf: none.
  double max_peak_torque = std::numeric_limits<double>::infinity();
  int grid_points = 0;      ///< per parameter; 0: 5 for one or two parameters, else 3
  int max_evaluations = 40;  ///< in all, the grid's included
  int jobs = 1;              ///< the grid's runs at once
};

/// "kp0=1:100" style bounds: "KEY=LOW:HIGH" or "KEY=LOW:HIGH:linear". Throws InputError.
TunedParameter parseTunedParameter(const std::string& text);
/// "peak_torque<=X". Throws InputError.
double parsePeakTorqueConstraint(const std::string& text);
/// The parameters tune varies for a controller type when none are given: MSAC's K_p0 and
/// K_d0, NMPC's end-effector position and velocity weights, each from a tenth to ten times
/// the scenario's value.
std::vector<TunedParameter> defaultTunedParameters(const Scenario& s);
/// The scenario with each tuned parameter set to values[i]. Throws InputError naming a key
/// that is not a number of the scenario.
Scenario withTunedValues(Scenario s, const std::vector<TunedParameter>& parameters, const std::vector<double>& values);

/// The peak torque of a run: max over joints and instants of |u_i| [N m].
double peakTorque(const Metrics& m);

struct TuneEvaluation {
  std::vector<double> values;
  std::string phase;     ///< "grid" or "nelder_mead"
  std::string status;    ///< "ok", "invalid" or "failed" (as in a sweep), with the reason
  std::string reason;
  Metrics metrics;
  double objective = std::numeric_limits<double>::quiet_NaN();
  double peak_torque = std::numeric_limits<double>::quiet_NaN();
  bool feasible = false;  ///< ok, and within the torque bound
};

struct TuneResult {
  std::vector<TuneEvaluation> evaluations;
  int best = -1;  ///< the feasible evaluation of least objective, −1 if none
};

/// Tunes `base`'s controller, planar or spatial. `done` (planar) or `spatial_done` sees
/// each evaluation's run as it finishes (index into the evaluations, its run), on the
/// thread that ran it. Throws InputError for a bad spec.
TuneResult tune(const Scenario& base, const TuneSpec& spec,
                const std::function<void(size_t, const SimulationResult&)>& done = {},
                const std::function<void(size_t, const SpatialSimulation&)>& spatial_done = {});

/// The evaluations as CSV: index, phase, status, the parameter values, objective, peak
/// torque, feasible, and the metrics' columns.
std::string tuneCsv(const TuneSpec& spec, const TuneResult& result);

}  // namespace spacearm
