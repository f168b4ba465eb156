#pragma once
/// The live plots (QCustomPlot): end-effector path against the reference (XY, equal
/// aspect) with the NMPC's predicted path over the horizon, joint torques against time
/// with the limit lines, end-effector error against time, and controller time per call
/// (with its preparation and feedback phases when the controller reports them).
/// Three lanes: the run (lane 0), the run it is compared with (lane 1), each in its own
/// colour, and a pinned baseline (lane 2, grey and dotted) that stays across runs; each
/// named in the legends, and each can be hidden. Data arrive in batches; every batch ends with one
/// queued replot, so bursts merge into one repaint.
#include <QString>
#include <QTimer>
#include <QWidget>
#include <functional>
#include <array>
#include <spacearm/simulation.hpp>
#include <vector>

class QCustomPlot;
class QCPAbstractPlottable;
class QCPCurve;
class QCPGraph;
class QCPItemStraightLine;
class QCPItemText;

namespace spacearm::ui {

class PlotPanel : public QWidget {
  Q_OBJECT
 public:
  static constexpr int kLanes = 3;
  static constexpr int kBaselineLane = 2;

  explicit PlotPanel(QWidget* parent = nullptr);

  /// The reference path and the limits (time span, torque limits) of what will run.
  void setScenario(const Scenario& s, const std::vector<Vector2d>& reference_path);
  /// Removes a lane's series (and its legend entries).
  void clearLane(int lane);
  /// Clears the run and the compared run; the pinned baseline stays.
  void clearAll();
  /// Renames a lane's series in every legend.
  void setLaneLabel(int lane, const QString& label);
  /// Shows or hides every series of a lane (and its legend entries).
  void setLaneVisible(int lane, bool visible);
  bool laneVisible(int lane) const;
  /// Whether samples are streaming in (a run is on): the plots then draw faster and plainer.
  void setStreaming(bool on);
  /// The time axes' span (all three time plots).
  void setTimeRange(double lo, double hi);
  /// Creates the series of a run in `lane`, named `label`.
  void beginRun(int lane, const QString& label, int joints);
  void appendSamples(int lane, const std::vector<Sample>& samples);
  /// Frames the XY plot on the reference and the traces (equal scale on both axes).
  void fitPath();

  /// Samples a lane has received (every one reaches the time plots).
  int pointCount(int lane) const;
  /// Calls of a lane that reported their preparation and feedback times (real-time
  /// iteration); 0 when the controller reports none (no phase curves are drawn).
  int phasePointCount(int lane) const;
  /// Whether a lane holds a run.
  bool hasRun(int lane) const;
  /// Number of lanes that currently hold a run.
  int seriesCount() const;
  QString laneLabel(int lane) const;

  QCustomPlot* pathPlot() const { return xy_; }
  QCustomPlot* torquePlot() const { return torque_; }
  QCustomPlot* errorPlot() const { return error_; }
  QCustomPlot* timingPlot() const { return timing_; }

  /// The time cursor: a line at t on the three time plots, each plot's values at t read
  /// out beside it, and each run's end effector at t marked on the path. t < 0 hides it.
  void setCursorTime(double t);
  double cursorTime() const { return cursor_t_; }
  /// What the cursor reads out on a time plot (one line per series: its name and value).
  QString cursorReadout(const QCustomPlot* plot) const;

  /// All four plots in a 2 x 2 sheet, as PNG or as vector PDF. Returns false with a reason.
  bool exportPng(const QString& path, QString* error = nullptr, int width = 1800, int height = 1200);
  bool exportPdf(const QString& path, QString* error = nullptr);

 Q_SIGNALS:
  /// The user put the time cursor at t: a click on a time plot, or a drag of its line.
  void cursorMoved(double t);
  /// The user zoomed or panned the time axes.
  void timeRangeChanged(double lo, double hi);

 protected:
  bool eventFilter(QObject* watched, QEvent* event) override;
  void showEvent(QShowEvent* event) override;

 private:
  unsigned replot_pending_ = 0;  ///< plots (bits 0-3: path, torques, error, timing) to replot
  bool replot_scheduled_ = false;
  bool streaming_ = false;
  QTimer stream_timer_;  ///< paces the replots while samples stream in
  /// Starts the next plot's replot one pass of the event loop later, after the timers due
  /// (a posted call would run in the same pass, the four replots back to back).
  QTimer next_replot_timer_;
  /// Set while setTimeRange moves the time axes: their own range changes then are its
  /// echo, not a new span to pass on.
  bool moving_time_axes_ = false;
  struct Lane {
    QString label;
    bool visible = true;
    QCPCurve* path = nullptr;
    QCPCurve* predicted = nullptr;
    QCPGraph* marker = nullptr;
    QCPGraph* ref_marker = nullptr;  ///< where the reference is now
    QCPGraph* error = nullptr;
    QCPGraph* timing = nullptr;
    QCPGraph* prep = nullptr;      ///< preparation phase per call, once a call reports one
    QCPGraph* feedback = nullptr;  ///< feedback phase per call
    std::vector<QCPGraph*> torques;
    /// Every series of the lane that has a legend entry of its own.
    std::vector<QCPAbstractPlottable*> named() const;
    double max_error_mm = 0, max_ms = 0, min_ms = 1e9;
    double max_u = 0;
    int received = 0;  ///< samples received (the path keeps fewer points)
    Vector2d last_kept = Vector2d::Zero();
  };
  QCustomPlot* makePlot(const QString& title, const QString& xlabel, const QString& ylabel);
  /// The three plots against time, whose x axes zoom and pan together.
  std::array<QCustomPlot*, 3> timePlots() const { return {torque_, error_, timing_}; }
  void makeCursor();
  /// Clicks and drags of the cursor on a time plot; whether the event was the cursor's.
  bool cursorMouseEvent(QCustomPlot* plot, QEvent* event);
  void updateCursor();
  /// Runs `render` with the path plot framed for an export of width × height pixels.
  void withEqualAspectAt(int width, int height, const std::function<void()>& render);
  void applyEqualAspect();
  /// Replots the plots of `which` (bits 0-3: path, torques, error, timing), one per pass.
  void replotAll(unsigned which = 0xF);
  void replotNext();
  void updateLegends();
  void fitLegend(QCustomPlot* plot);
  void updateValueRanges();
  /// The preparation and feedback curves of a lane in the timing plot, created when the
  /// first call reports its phases.
  void addPhaseGraphs(int lane);

  QCustomPlot* xy_ = nullptr;
  QCustomPlot* torque_ = nullptr;
  QCustomPlot* error_ = nullptr;
  QCustomPlot* timing_ = nullptr;
  QCPCurve* reference_ = nullptr;
  std::vector<QCPItemStraightLine*> limit_lines_;
  QCPItemText* limit_note_ = nullptr;
  std::array<Lane, kLanes> lanes_;
  double duration_ = 22.0;
  double torque_limit_ = 50.0;
  double xy_cx_ = 0, xy_cy_ = 0, xy_w_ = 1, xy_h_ = 1;  ///< what the XY plot must show [m]
  double cursor_t_ = -1;
  std::array<QCPItemStraightLine*, 3> cursor_lines_{};  ///< on the time plots, in timePlots() order
  std::array<QCPItemText*, 3> cursor_texts_{};
  std::array<QCPGraph*, kLanes> cursor_marks_{};  ///< each lane's end effector at the cursor
  QPoint press_at_;
  bool dragging_cursor_ = false;
};

}  // namespace spacearm::ui
