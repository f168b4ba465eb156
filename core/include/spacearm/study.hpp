#pragma once
/// Studies over one scenario: the same plant and reference under several controllers
/// (compare), and a grid of parameter values (sweep), tabulated.
#include <spacearm/metrics.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/simulation.hpp>

#include <atomic>
#include <functional>
#include <string>
#include <vector>

namespace spacearm {

class SpatialSimulation;

/// A controller of a comparison: "nmpc", "msac:dynamic_inverse", …
struct ControllerChoice {
  std::string label;     ///< as given, e.g. "msac:dynamic_inverse"
  std::string type;      ///< nmpc | msac | open_loop | none
  std::string jacobian;  ///< the MSAC variant
  std::string folder() const;  ///< label with ':' as '_'
};
/// Parses "nmpc,msac:geometric_transpose,…". Throws InputError naming a bad entry.
std::vector<ControllerChoice> parseControllerList(const std::string& list);
/// The paper's comparison: NMPC and the four MSAC variants.
std::vector<ControllerChoice> paperControllers();
/// The scenario with its controller switched (the other settings kept). An NMPC switched to
/// on a redundant arm (more joints than the end effector's coordinates) without a torque,
/// increment or joint-rate weight gets the torque weight kRedundancyTorqueWeight.
Scenario withController(Scenario s, const ControllerChoice& c);

struct StudyRow {
  std::string label;
  Metrics metrics;
  /// In a sweep: "ok", "invalid" (the point's scenario was refused) or "failed" (the run
  /// stopped with an error), and why; the tables then carry status and reason columns and
  /// leave a point's metrics empty unless it is ok. Empty elsewhere.
  std::string status, reason;
};
/// The metrics table: rms and max error, max |u_i|, effort, max torque rate, controller
/// time per call (median, p95, max), solver iterations, real-time factor.
std::string metricsTableCsv(const std::vector<StudyRow>& rows, const std::vector<std::string>& key_columns = {},
                            const std::vector<std::vector<std::string>>& key_values = {});
std::string metricsTableMarkdown(const std::vector<StudyRow>& rows, const std::vector<std::string>& key_columns = {},
                                 const std::vector<std::vector<std::string>>& key_values = {});

/// What runStudy tells about its points, each on the worker's thread that ran it.
struct StudyCallbacks {
  /// A point ran (ok or failed): its run.
  std::function<void(size_t, const SimulationResult&)> done;
  /// A spatial point ran (SpatialSimulation): its simulation.
  std::function<void(size_t, const SpatialSimulation&)> spatial_done;
  /// May take a point's results from elsewhere before it runs (true: it is not run); it
  /// sees the point's scenario and the controller's name.
  std::function<bool(size_t, const Scenario&, const std::string& controller)> skip;
  /// A point is over (run, skipped, invalid, failed or cancelled); `failed` unless ok.
  std::function<void(bool failed)> progress;
  /// Once set, no further point starts; those not started are "cancelled".
  const std::atomic<bool>* cancel = nullptr;
};
/// Makes and runs the simulation of every point into rows[i] (rows.size() == points.size()),
/// on `jobs` threads, one point at a time per thread so that only `jobs` are alive at once.
/// A point whose scenario is refused is marked "invalid", a run that throws or stops on a
/// numerical fault "failed", each with the reason (`scenario_path` and ": " left out of it).
/// Threads share the process: Ipopt's solves take turns (MUMPS is not thread-safe).
void runStudy(const std::vector<std::function<Scenario()>>& points, std::vector<StudyRow>& rows, int jobs,
              const std::string& scenario_path, const StudyCallbacks& callbacks = {});

/// A study table's metric columns for `joints` joints: CSV name and Markdown heading.
struct MetricName {
  std::string csv, heading;
};
std::vector<MetricName> metricNames(int joints);
/// The metric of `m` by its CSV column name (as in metricsTableCsv); NaN for an unknown name.
double metricValue(const Metrics& m, const std::string& csv_name);

/// One axis of a sweep: "controller.horizon=0.5,1,2".
struct SweepAxis {
  std::string key;
  std::vector<std::string> values;
};
SweepAxis parseSweepAxis(const std::string& spec);  ///< throws InputError
/// All combinations, each as a list of "key=value" overrides.
std::vector<std::vector<std::string>> sweepPoints(const std::vector<SweepAxis>& axes);

/// One run of a Monte Carlo study: the drawn key paths ("*" expanded), their values, and
/// the --set overrides that make the run's scenario from the nominal one.
struct MonteCarloDraw {
  std::vector<std::string> keys;
  std::vector<double> values;
  std::vector<std::string> overrides;
};
/// The draws of run `run` (from 0) of s.uncertainty with `seed`: a run's draws depend on
/// the seed and its own index only, never on the other runs. Throws InputError naming an
/// uncertain key that is not a number of the scenario, or a relative spread of a zero.
MonteCarloDraw monteCarloDraw(const Scenario& s, unsigned seed, int run);

/// A label's runs in a study: how many completed and how many did not (invalid or failed),
/// and every metric of the completed ones by its CSV column name, values[c][k] being metric
/// c of completed run k.
struct StudyGroup {
  std::string label;
  std::vector<std::string> names;
  std::vector<std::vector<double>> values;
  size_t runs = 0, failed = 0;
  /// The values of the metric `name`, or null if the table has no such column.
  const std::vector<double>* metric(const std::string& name) const;
};
/// The groups of a study's rows, in the order their labels first appear.
std::vector<StudyGroup> studyGroups(const std::vector<StudyRow>& rows);
/// The same from a table metricsTableCsv wrote (with status columns); throws InputError if
/// it is not one.
std::vector<StudyGroup> studyGroupsFromCsv(const std::string& csv);

/// p5, p50, p95 and max of every metric of the table, per label, as JSON text.
std::string metricsPercentilesJson(const std::vector<StudyRow>& rows);
/// The same for the named metrics (CSV column names, e.g. "rms_error_mm"), as Markdown.
std::string metricsPercentilesMarkdown(const std::vector<StudyRow>& rows, const std::vector<std::string>& metrics);
/// Both, from a table metricsTableCsv wrote (with status columns): the same figures as
/// from the rows, since the table holds every metric exactly.
struct StudySummary {
  std::string json, markdown;
};
StudySummary summariseStudyCsv(const std::string& csv, const std::vector<std::string>& metrics);

}  // namespace spacearm
