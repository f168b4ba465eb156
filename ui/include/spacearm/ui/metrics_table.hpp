#pragma once
/// The metrics of the runs side by side: one row per run (newest first, a compared pair
/// together), one column per figure of metrics.json, each to three significant digits. A
/// run in progress has a live row, worked out from the samples received so far, which the
/// core's own metrics replace when the run ends.
///
/// The table is also where runs are managed (a row's context menu, or double-click its
/// name): rename a run, hide or show it on the plots, pin it as the baseline (it then stays
/// on the plots across runs, and every other row is coloured by whether it is better or
/// worse than it), and list what a run changed from the baseline, parameter by parameter
/// and metric by metric.
#include <QColor>
#include <QString>
#include <QWidget>
#include <map>
#include <memory>
#include <spacearm/simulation.hpp>
#include <vector>

class QTableWidget;

namespace spacearm::ui {

class MetricsTable : public QWidget {
  Q_OBJECT
 public:
  static constexpr int kMaxRuns = 12;

  explicit MetricsTable(QWidget* parent = nullptr);

  /// Starts the live row of a run in `lane` (replacing that lane's previous live row).
  /// `tooltip` says on its name what the run changed (parameter by parameter).
  void beginRun(int lane, const QString& label, const QColor& colour, double control_period,
                const QString& tooltip = {}, const Scenario* scenario = nullptr);
  /// Folds samples into the lane's live row (refreshed at most every 250 ms).
  void addSamples(int lane, const std::vector<Sample>& samples);
  /// Replaces the lane's live row by the finished (or stopped) run's metrics.
  /// `result` (optional) is what a pinned baseline draws on the plots.
  void finishRun(int lane, const Metrics& m, const QString& note = {},
                 std::shared_ptr<const SimulationResult> result = nullptr);
  /// Drops the lane's live row (the run failed before it produced anything).
  void dropRun(int lane);
  /// Adds a finished run directly.
  void addRun(const QString& label, const Metrics& m, const QColor& colour, const QString& note = {});
  void clear();
  /// Rows of finished runs (live rows not counted).
  int runCount() const;
  QTableWidget* table() const { return table_; }
  /// The table as CSV text (one row per run).
  QString toCsv() const;

  /// The runs on the plots (of `lane`, or all when -1) leave them, as on Reset: their rows
  /// stay, but cannot be hidden.
  void leavePlots(int lane = -1);
  /// The name of the run in `row` (without the notes the row header adds).
  QString runName(int row) const;
  void renameRun(int row, const QString& name);
  /// Asks for a new name (a dialog), then renames.
  void askToRename(int row);
  /// Hides or shows the run of `row` on the plots (a run on the plots or the baseline).
  bool setRunHidden(int row, bool hidden);
  bool runHidden(int row) const;
  /// Pins the finished run of `row` as the baseline (false if it has no result to draw).
  bool pinBaseline(int row);
  void unpinBaseline();
  /// The baseline's row, or -1.
  int baselineRow() const;
  /// What the run of `row` changed from the baseline: one entry per parameter that differs,
  /// then one per metric, each {what, baseline, this run}. Empty without a baseline.
  struct Difference {
    QString what, baseline, run;
  };
  std::vector<Difference> differencesFromBaseline(int row) const;
  /// Shows differencesFromBaseline(row) in a dialog.
  void showDifferences(int row);

 Q_SIGNALS:
  /// A run on the plots was renamed: lane 0 or 1, or -1 for the baseline.
  void laneRenamed(int lane, const QString& name);
  void laneHidden(int lane, bool hidden);
  /// The baseline changed: its result and name, or null when unpinned.
  void baselineChanged(std::shared_ptr<const SimulationResult> result, const QString& name);

 private:
  struct Live {
    bool active = false;
    int row = -1;
    double dt = 0.05;
    Metrics m;
    double sum_e2 = 0;
    std::vector<double> ctrl_ms;
    VectorXd last_u;
    double last_t = -1;
    qint64 shown_ms = 0;
  };
  /// A run with a row: what it is called, what it ran and what came of it.
  struct Record {
    QString name, note, tooltip;
    QColor colour;
    bool live = false, finished = false, hidden = false;
    int lane = -1;  ///< the lane it is on the plots in, or -1
    Metrics m;
    Scenario scenario;
    bool has_scenario = false;
    std::shared_ptr<const SimulationResult> result;
    std::vector<int> widths;  ///< what each cell's text needs [px], measured when it is filled
  };
  int insertRow(Record record, int at);
  /// Removes a row and its record. A finished run's record holds its recorded samples,
  /// which take milliseconds to free: while a run is live they wait for the runs' end, not
  /// to stall the pass of the event loop that starts the next run.
  void removeRecordRow(int row);
  /// Frees the removed records once no run is live.
  void releaseRemovedWhenIdle();
  int idOf(int row) const;
  int rowOf(int id) const;
  Record* recordAt(int row);
  const Record* recordAt(int row) const;
  /// The row header from its record: name, note, "baseline", "hidden", live mark.
  void updateHeader(int row);
  /// Colours and tool tips of every finished row against the baseline.
  void updateComparisons();
  void showMenu(int row, const QPoint& global);
  /// Stretches the columns over the width while the figures fit, else sizes them to their
  /// contents (the table then scrolls sideways).
  void fitColumns();
  void resizeEvent(QResizeEvent* event) override;
  void fill(int row, const Metrics& m, bool live);
  /// The column headers for the current joint count.
  void setHeaders();
  void updateLiveRows();
  void changeEvent(QEvent* event) override;

  QTableWidget* table_ = nullptr;
  Live live_[2];
  int joints_ = 2;
  std::vector<int> header_widths_;  ///< each column header's size hint [px]
  std::map<int, Record> records_;
  std::vector<Record> removed_;  ///< removed while a run was live, not yet freed
  int next_id_ = 1;
  int baseline_id_ = 0;
};

}  // namespace spacearm::ui
