#pragma once
/// The parts of a report (internal to the renderer): each run's data as the sections read
/// it (report_runs.cpp), the tables (report_tables.cpp) and the figures
/// (report_figures.cpp) that report.cpp puts together.
#include <spacearm/render/report.hpp>

#include "document.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace spacearm::render::report_parts {

using detail::Document;
using detail::Line;
using detail::Table;

/// What the sections read of one run, planar or spatial.
struct RunData {
  std::string label;
  const Scenario* scenario = nullptr;  // the run's own, resolved
  const SimulationResult* sim = nullptr;        // a planar run
  const SpatialSimulation* spatial = nullptr;   // or a spatial one
  Metrics m;
  std::uint32_t colour = 0;
  std::vector<double> t, err_mm, ctrl_ms;
  // The end-effector path in the path plot's coordinates: the world x, y of a planar run,
  // the reference plane's (e₁, e₂) of a spatial one, which also records the distance from
  // that plane.
  std::vector<double> ex, ey, off_plane_mm;
  std::vector<Vector2d> ref_path;  // the reference in the same coordinates
  std::vector<double> key_times;
  std::vector<std::string> warnings;
  double end_time = 0;
  int joints = 0;
  std::vector<std::vector<double>> u;  // per joint
  VectorXd limit;
  std::vector<double> at_limit;  // fraction of the instants at the limit, per joint
  double any_at_limit = 0;       // fraction of the instants with some joint at its limit
  bool hits_limit = false;
};

/// The data of run `index` of a report (its colour, and its name when it has none).
RunData gather(const ReportRun& r, int index);
/// The controller and its settings in one line.
std::string controllerSummary(const Scenario& s);
/// "(x, y, z)" to four digits, with what rounding left of a zero (1e-16 from a
/// normalisation) shown as 0.
std::string pointText(const Vector3d& p);

// The tables (report_tables.cpp).
Table metricsTable(const std::vector<RunData>& runs);
/// What the runs say, a line each: the best tracking, each run's torques against their limits,
/// the computation per call, and the runs that failed or stopped.
std::vector<Line> summary(const std::vector<RunData>& runs);
void parameterTables(Document& doc, const Scenario& sc, const std::vector<RunData>& runs);

// The figures (report_figures.cpp).
void plots(Document& doc, const std::vector<RunData>& runs);
/// The end-effector paths of the runs against the reference, on equal axes.
void pathPlot(Document& doc, const std::vector<RunData>& runs);
void snapshots(Document& doc, const Scenario& scenario, const std::vector<RunData>& runs);
void spatialSnapshots(Document& doc, const Scenario& scenario, const std::vector<RunData>& runs);

}  // namespace spacearm::render::report_parts
