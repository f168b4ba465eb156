#pragma once
/// Any recorded signal against time: a picker listing every column a run records (the
/// columns of timeseries.csv: state, torques, errors, momenta, controller time, iterations,
/// the controller's own such as MSAC's adaptive gains) and a plot of the picked ones, one
/// strip per unit, for every run on screen: a signal keeps its colour, a run its line style
/// (solid, dashed, and dotted for the pinned baseline). Picked sets are kept in the user's
/// settings as named layouts; the last one in use comes back at the next start.
#include <QPoint>
#include <QString>
#include <QStringList>
#include <QTimer>
#include <QWidget>
#include <array>
#include <spacearm/recorded_signals.hpp>
#include <vector>

class QComboBox;
class QCustomPlot;
class QCPAxisRect;
class QCPItemStraightLine;
class QSettings;
class QTreeWidget;
class QTreeWidgetItem;

namespace spacearm::ui {

class SignalPanel : public QWidget {
  Q_OBJECT
 public:
  static constexpr int kLanes = 3;  ///< the run, the compared run and the pinned baseline

  /// `settings` keeps the layouts (may be null: nothing is kept).
  explicit SignalPanel(QSettings* settings, QWidget* parent = nullptr);

  /// Starts a lane's run: its signals are those of an arm with `joints` joints whose
  /// controller records `extra_names`, planar or (`spatial`) in 3-D.
  void beginRun(int lane, const QString& label, int joints, const std::vector<std::string>& extra_names,
                bool spatial = false);
  void appendSamples(int lane, const std::vector<Sample>& samples);
  /// A spatial run's samples (after beginRun with `spatial`).
  void appendSamples(int lane, const std::vector<SpatialSample>& samples);
  void clearLane(int lane);
  /// Clears the run and the compared run (lanes 0 and 1); the baseline stays.
  void clearRuns();
  void setLaneLabel(int lane, const QString& label);
  void setLaneVisible(int lane, bool visible);
  void setDuration(double seconds);
  /// Whether samples are streaming in: the plot then draws faster and plainer.
  void setStreaming(bool on);

  /// The columns offered (by CSV name), in the picker's order.
  QStringList availableSignals() const;
  /// The picked columns.
  QStringList pickedSignals() const;
  void setPickedSignals(const QStringList& names);
  /// Saves the picked set as the layout `name` (replacing one of that name).
  void saveLayout(const QString& name);
  QStringList layoutNames() const;
  void applyLayout(const QString& name);

  /// The time cursor (t < 0 hides it), shared with the live plots.
  void setCursorTime(double t);
  void setTimeRange(double lo, double hi);
  /// Graphs drawn for a lane (one per picked signal the lane records).
  int graphCount(int lane) const;
  QCustomPlot* plot() const { return plot_; }
  QTreeWidget* picker() const { return picker_; }
  /// What the cursor reads out: one line per graph, "name  value".
  QString cursorReadout() const;

 Q_SIGNALS:
  void cursorMoved(double t);
  void timeRangeChanged(double lo, double hi);

 protected:
  void showEvent(QShowEvent* event) override;

 private:
  struct Lane {
    bool active = false, visible = true;
    QString label;
    /// The signals; a spatial run's hold their names, units and groups only, and
    /// spatial_columns the same with their values.
    std::vector<RecordedSignal> columns;
    std::vector<RecordedSpatialSignal> spatial_columns;
    std::vector<double> t;
    std::vector<std::vector<double>> values;  ///< per signal, per sample
  };
  /// Stores the samples' values of the lane's signals and adds them to its graphs.
  template <class SampleT>
  void append(int lane, const std::vector<SampleT>& samples, const std::vector<RecordedSignalOf<SampleT>>& columns);
  /// The picker's tree from the lanes' signals, keeping what is picked.
  void rebuildPicker();
  /// The strips and graphs for the picked signals, from the stored samples.
  void rebuildPlot();
  /// Replots soon (batches coalesce) while shown; marks the plot to draw when shown next.
  void requestReplot();
  /// Fits each strip's value axis to what its graphs show now, and replots.
  void replotNow();
  void persistCurrent();
  void updateCursor();
  /// The recorded signal of this name in whichever lane has it (label, unit), or null.
  const RecordedSignal* describe(const QString& name) const;

  QSettings* settings_ = nullptr;
  QTreeWidget* picker_ = nullptr;
  QComboBox* layouts_ = nullptr;
  class QLabel* readout_ = nullptr;  ///< the values at the time cursor
  QPoint press_at_;
  QCustomPlot* plot_ = nullptr;
  std::array<Lane, kLanes> lanes_;
  QStringList picked_;
  double lo_ = 0, hi_ = 22.0;
  double cursor_t_ = -1;
  bool replot_pending_ = false;
  QTimer replot_timer_;
  bool building_ = false;
  std::vector<QCPAxisRect*> strips_;
  std::vector<QCPItemStraightLine*> cursor_lines_;
  struct GraphRef {
    int lane, signal;
    class QCPGraph* graph;
  };
  std::vector<GraphRef> graphs_;
};

}  // namespace spacearm::ui
