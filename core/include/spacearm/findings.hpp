#pragma once
/// The paper's findings (Rybus, Seweryn and Sąsiadek 2018, §4 and §5) checked on a scenario
/// under the conditions that decide them: as given, MSAC tuned to NMPC's peak torque, MSAC
/// tuned within the joints' torque limit, and both controllers at one update rate and delay.
/// Each finding is a claim of the paper, the condition it is checked in, the figures
/// measured and whether the claim holds there.
#include <spacearm/scenario.hpp>
#include <spacearm/simulation.hpp>
#include <spacearm/study.hpp>

#include <functional>
#include <string>
#include <vector>

namespace spacearm {

struct FindingsSpec {
  /// The MSAC variants compared with NMPC; the paper's two by default.
  std::vector<std::string> msac_variants = {"geometric_transpose", "dynamic_inverse"};
  int evaluations = 30;  ///< runs per tuning (MSAC's K_p0 and K_d0, corner error)
  int jobs = 1;          ///< a tuning grid's runs at once
};

/// One run of the check: its condition, its controller, the run, and how it was tuned.
struct FindingsRun {
  std::string condition;  ///< as_given | equal_peak_torque | within_torque_limit | equal_rate_and_delay
  ControllerChoice controller;
  SimulationResult run;
  std::string tuned;     ///< "controller.gains.kp0 = …, …" for a tuned run, empty otherwise
  std::string tune_csv;  ///< the tuning's evaluations (tuneCsv), empty for an untuned run
  /// False when no tuned run kept within the peak torque: the run then has the scenario's
  /// gains and takes no part in the condition's findings.
  bool within_bound = true;
};

struct Finding {
  std::string claim;   ///< what the paper says
  std::string source;  ///< where it says it
  std::string condition;
  std::string measured;  ///< the figures that decide it
  bool holds = false;
  /// False when the condition has no run to decide it with (no MSAC gains within the bound).
  bool decided = true;
};

struct FindingsResult {
  std::vector<std::string> conditions;  ///< in order, each with its description below
  std::vector<std::string> descriptions;
  std::vector<FindingsRun> runs;
  std::vector<Finding> findings;
};

/// Throws InputError, naming the problem, if checkFindings would refuse the scenario or the
/// spec: a spatial scenario, a reference without corners, an unknown MSAC variant.
void checkFindingsInput(const Scenario& base, const FindingsSpec& spec);

/// Runs every condition and judges every finding. `progress` hears what is being run.
/// Throws InputError if the scenario is not planar or has no corners to judge tracking at.
FindingsResult checkFindings(const Scenario& base, const FindingsSpec& spec,
                             const std::function<void(const std::string&)>& progress = {});

/// The findings table, the conditions and the runs' metrics, in Markdown.
std::string findingsMarkdown(const Scenario& base, const FindingsResult& result);
/// One row per finding: claim, source, condition, measured, holds.
std::string findingsCsv(const FindingsResult& result);

}  // namespace spacearm
