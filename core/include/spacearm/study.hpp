#pragma once
/// Studies over one scenario: the same plant and reference under several controllers
/// (compare), and a grid of parameter values (sweep), tabulated.
#include <spacearm/scenario.hpp>
#include <spacearm/simulation.hpp>

#include <string>
#include <vector>

namespace spacearm {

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
/// The scenario with its controller switched (the other settings kept).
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

/// One axis of a sweep: "controller.horizon=0.5,1,2".
struct SweepAxis {
  std::string key;
  std::vector<std::string> values;
};
SweepAxis parseSweepAxis(const std::string& spec);  ///< throws InputError
/// All combinations, each as a list of "key=value" overrides.
std::vector<std::vector<std::string>> sweepPoints(const std::vector<SweepAxis>& axes);

}  // namespace spacearm
