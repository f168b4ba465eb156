#pragma once
/// Values that cross from the simulation thread to the GUI thread. Everything here is
/// copied (sent by value through queued signals); nothing is shared and mutable except
/// RunControl, whose members are atomics the running loop reads.
#include <QMetaType>
#include <QString>
#include <QStringList>
#include <atomic>
#include <memory>
#include <spacearm/simulation.hpp>
#include <spacearm/spatial_simulation.hpp>
#include <vector>

namespace spacearm::ui {

/// Flags the GUI sets and the worker's loop reads between control periods.
struct RunControl {
  std::atomic<bool> cancel{false};
  std::atomic<bool> paused{false};
  /// Simulated seconds per wall second; 0 runs as fast as the controller allows.
  std::atomic<double> pace{0.0};
  /// The run pauses itself when its time reaches this value (< 0: never).
  std::atomic<double> pause_at{-1.0};
};

/// Sent once the simulation has been built (reference made, controller ready).
struct RunInfo {
  int total_steps = 0;
  double duration = 0;
  /// The reference path; a spatial run's in the coordinates of the reference's plane
  /// (planeView), with the world frame's points in reference_world.
  std::vector<Vector2d> reference_path;
  std::vector<Vector3d> reference_world;
  std::vector<std::string> warnings;
  std::string controller;
  std::vector<std::string> extra_names;  ///< what the controller records of its own (Sample::extras)
};

/// A batch of consecutive samples (at most one batch per ~40 ms).
struct SampleBatch {
  /// As the 2-D views show them: a spatial run's seen in its reference's plane (planeView).
  std::vector<Sample> samples;
  /// A spatial run's own, one per sample (empty for a planar run).
  std::vector<SpatialSample> spatial;
  int done_steps = 0;  ///< samples produced so far in the run
};

enum class RunOutcome { Completed, Cancelled, Failed };

struct RunResult {
  RunOutcome outcome = RunOutcome::Completed;
  QString message;  ///< why it failed (the InputError's text), empty otherwise
  Metrics metrics;
  bool has_metrics = false;
  double wall_s = 0;
  /// The finished (or stopped) run's results, for reports (empty when it failed).
  std::shared_ptr<const SimulationResult> simulation;
  /// A spatial run's samples (then `simulation` is empty).
  std::shared_ptr<const std::vector<SpatialSample>> spatial_samples;
};

/// Registers the types above with Qt's meta-type system (idempotent).
void registerMetaTypes();

/// Short label of a scenario's controller: "NMPC", "MSAC J_Dyn⁻¹", …
QString controllerLabel(const Scenario& s);

/// NMPC's solver method as the user reads it: "Ipopt", "RTI", "SQP".
QString solverMethodLabel(const std::string& method);
/// The solver budget in force: "budget: iterations (max 50)" or "wall clock 40 ms".
QString solverBudgetLabel(const NmpcSolverSpec& solver);
/// Method and budget of a scenario's NMPC ("RTI · wall clock 40 ms"); empty for other controllers.
QString solverSummary(const Scenario& s);

}  // namespace spacearm::ui

Q_DECLARE_METATYPE(spacearm::ui::RunInfo)
Q_DECLARE_METATYPE(spacearm::ui::SampleBatch)
Q_DECLARE_METATYPE(spacearm::ui::RunResult)
