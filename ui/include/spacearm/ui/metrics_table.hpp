#pragma once
/// The metrics of the runs side by side: one row per run (newest first, a compared pair
/// together), one column per figure of metrics.json. A run in progress has a live row, worked
/// out from the samples received so far, which the core's own metrics replace when the run
/// ends.
#include <QColor>
#include <QString>
#include <QWidget>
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
                const QString& tooltip = {});
  /// Folds samples into the lane's live row (refreshed at most every 250 ms).
  void addSamples(int lane, const std::vector<Sample>& samples);
  /// Replaces the lane's live row by the finished (or stopped) run's metrics.
  void finishRun(int lane, const Metrics& m, const QString& note = {});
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

 private:
  struct Live {
    bool active = false;
    int row = -1;
    QString label, tooltip;
    QColor colour;
    double dt = 0.05;
    Metrics m;
    double sum_e2 = 0;
    std::vector<double> ctrl_ms;
    VectorXd last_u;
    double last_t = -1;
    qint64 shown_ms = 0;
  };
  int insertRow(const QString& label, const QColor& colour, bool live, int at);
  void fill(int row, const Metrics& m, bool live);
  /// The column headers for the current joint count.
  void setHeaders();
  void updateLiveRows();

  QTableWidget* table_ = nullptr;
  Live live_[2];
  int joints_ = 2;
};

}  // namespace spacearm::ui
