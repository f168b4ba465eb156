#pragma once
/// Snapshots and reports without a display: `spacearm-cli snapshot` and
/// `spacearm-cli report` call these; the GUI's Export does too. Drawn with Qt's QPainter back
/// ends (no widgets) on the offscreen platform: no display is needed.
#include <spacearm/findings.hpp>
#include <spacearm/render/scene.hpp>
#include <spacearm/simulation.hpp>
#include <spacearm/study.hpp>

#include <string>
#include <utility>
#include <vector>

namespace spacearm {
class SpatialSimulation;
}

namespace spacearm::render {

/// Parses an image size "WxH" (e.g. "800x600"). Throws InputError naming the text for
/// anything else, or for sides outside 16..4096 pixels.
std::pair<int, int> parseSize(const std::string& text);

/// The scene of a run at time t from its recorded samples: the state of the last sample at
/// or before t, the end-effector trace up to it, its predicted path, the reference path,
/// the obstacles and the reachable annulus. t < 0 or before the first sample: the first
/// sample (or the initial state when there is none).
SceneContent sceneAt(const SimulationResult& run, double t);

/// Renders a scenario at time t to a PNG: simulates it with Simulation up to t (t < 0: the
/// initial state, nothing simulated; t past the end: the final state). Throws InputError
/// for a bad size (1..4096 on each side), an output path that cannot be written, or a
/// scenario that cannot run; nothing is written then (the PNG is written atomically).
/// A spatial scenario is simulated with SpatialSimulation and drawn in 3-D from `view`
/// (nullptr: the default orbit; a zero distance is fitted to the scene); a planar scenario
/// refuses a view with InputError, its scene being the plane itself.
void writeSnapshot(const Scenario& scenario, double t, int width_px, int height_px, const std::string& png_path,
                   const OrbitView* view = nullptr);

/// One run of a report: its label (e.g. "NMPC", "MSAC dynamic inverse") and the results
/// of a finished (or stopped) simulation, planar (`run`) or spatial (`spatial`), which
/// must outlive the call.
struct ReportRun {
  std::string label;
  const SimulationResult* run = nullptr;
  const SpatialSimulation* spatial = nullptr;
};

struct ReportFiles {
  std::string html;   ///< path of report.html
  std::string pdf;    ///< path of report.pdf
  int pdf_pages = 0;  ///< pages in report.pdf
};

/// Throws InputError unless writeReport could write into `dir` (an existing writable
/// folder, or one that can be created). Creates nothing: call it before long simulations.
void checkReportDir(const std::string& dir);

/// Writes report.html (self-contained: inline SVG plots, snapshots as data: URIs, a link to
/// report.pdf) and report.pdf (A4, vector plots) into `dir`, created if missing: the
/// scenario's parameters, a summary of which run tracked best and whose torques reached
/// the limit, the metrics table (one column per run), the end-effector path against the
/// reference, the error, the torques with the limit lines and the controller time per call
/// against time, and snapshots of each run at the reference's key times (start, corners,
/// end). A spatial scenario's runs are drawn in the reference plane's coordinates, with
/// their distance from that plane, the system's 3-D parameters and 3-D snapshots. Both
/// files are written to temporary names first and renamed only when both are complete.
/// Throws InputError if `dir` cannot be created or written, or `runs` is empty, holds a run
/// without results, or a run of the other dimension than the scenario's.
/// What a report adds to its runs when given.
struct ReportExtras {
  /// The same controllers on otherAdmissibleSquare(scenario): its own summary, metrics and
  /// path. Each run must outlive the call.
  std::vector<ReportRun> other_square;
  /// The paper's findings checked on the scenario (checkFindings): the table of claims.
  const FindingsResult* findings = nullptr;
};

ReportFiles writeReport(const std::string& dir, const Scenario& scenario, const std::vector<ReportRun>& runs,
                        const ReportExtras& extras = {});

/// Writes report.html and report.pdf of a Monte Carlo study (`name`, a sentence saying what
/// was drawn) into `dir`, as writeReport does: per controller the runs completed and not,
/// the p50 / p95 / max of the rms and corner errors, the peak torque and the torque rate,
/// and histograms and CDFs of the rms error and the peak torque. Throws InputError if `dir`
/// cannot be written or there are no groups.
ReportFiles writeMonteCarloReport(const std::string& dir, const std::string& name, const std::string& description,
                                  const std::vector<StudyGroup>& groups);

}  // namespace spacearm::render
