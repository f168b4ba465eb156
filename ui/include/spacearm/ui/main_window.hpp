#pragma once
/// The studio's main window: parameters (left dock), the live view (scene and
/// plots) and the trajectory designer (central tabs), run metrics and a log (bottom docks),
/// a toolbar for files, runs and exports, and a status bar with the run's progress.
#include <QElapsedTimer>
#include <QMainWindow>
#include <QMessageBox>
#include <QPointer>
#include <QTimer>
#include <functional>
#include <memory>
#include <spacearm/ui/run_slot.hpp>

class QAction;
class QComboBox;
class QLabel;
class QMenu;
class QPlainTextEdit;
class QProgressBar;
class QSettings;
class QTabWidget;

class QDockWidget;
class QDialog;

namespace spacearm::ui {

class EventsPanel;
class MetricsTable;
class StudyPanel;
class ParameterEditor;
class PlotPanel;
class SignalPanel;
class ScenarioDocument;
class SceneView;
class TrajectoryDesigner;

/// A reference's path as the views draw it: in the plane (a spatial one's in its plane's
/// coordinates) and, for a spatial one, in the world frame.
struct ReferencePaths {
  std::vector<Vector2d> plane;
  std::vector<Vector3d> world;
};

/// A run's name in the overlay and the metrics table, and the tool tip that lists what it
/// changed from the opened scenario.
struct RunTitle {
  QString name;
  QString tooltip;
};

/// Measures how long the event loop goes without running a timer: during a run, a 5 ms
/// timer notes the longest gap between its ticks beyond the interval. A frozen window
/// shows as a long gap.
class EventLoopProbe : public QObject {
  Q_OBJECT
 public:
  explicit EventLoopProbe(QObject* parent = nullptr);
  /// Starts measuring afresh (at the start of a run).
  void restart();
  /// Stops the timer (between runs the window is idle); the figure stays.
  void stop();
  /// Worst extra delay since restart() [ms].
  double worstStallMs() const { return worst_ms_; }

 private:
  void tick();
  QTimer timer_;
  QElapsedTimer clock_;
  qint64 last_ns_ = 0;
  double worst_ms_ = 0;
};

class MainWindow : public QMainWindow {
  Q_OBJECT
 public:
  /// `settings` holds geometry, dock layout, recent files and options; the window does not
  /// own it. Null uses the application's default QSettings.
  explicit MainWindow(QSettings* settings = nullptr, QWidget* parent = nullptr);
  ~MainWindow() override;

  ScenarioDocument* document() const { return doc_; }
  PlotPanel* plots() const { return plots_; }
  SignalPanel* signalPanel() const { return signals_; }
  /// The note that what the plots show ran before the latest edit (hidden when current).
  QLabel* staleNote() const { return stale_; }
  SceneView* scene() const { return scene_; }
  /// The latest finished run of a lane (empty before one).
  const RunResult& lastResult(int lane) const { return last_results_[lane]; }
  ParameterEditor* editor() const { return editor_; }
  TrajectoryDesigner* designer() const { return designer_; }
  MetricsTable* metrics() const { return metrics_; }
  StudyPanel* study() const { return study_; }
  EventsPanel* events() const { return events_; }
  RunSlot* lane(int i) const { return lanes_[i]; }
  EventLoopProbe* probe() const { return probe_; }

  /// Opens a scenario (after asking about unsaved changes when `ask`). Returns false with
  /// the reason on failure; the current scenario then stays.
  bool openFile(const QString& path, QString* error = nullptr, const std::vector<std::string>& overrides = {});
  /// The file named at start-up: if it cannot be opened the studio keeps its scenario and
  /// says why in the problem banner, for a launch from a file manager shows no terminal.
  bool openOnStartup(const QString& path, QString* error = nullptr, const std::vector<std::string>& overrides = {});
  bool saveFile(const QString& path, QString* error = nullptr);
  /// The file Save As proposes for the current document.
  QString saveAsSuggestion() const;
  QStringList recentFiles() const;

  bool isRunning() const;
  /// Controller key the compare action runs against: "nmpc" or "msac:<jacobian>".
  void setCompareWith(const QString& key);
  void setLiveTuning(bool on);
  bool liveTuning() const;
  /// Simulated seconds per wall second (0 = as fast as possible).
  void setPace(double pace);
  void showDesigner();
  /// Help → User guide (F1): the workflow, the shortcuts and the metrics (docs/user-guide.md).
  void showUserGuide();
  void showLive();
  void showSignals();

  /// What to answer to the unsaved-changes question (tests and scripted use); by default
  /// a message box asks.
  void setUnsavedPrompt(std::function<QMessageBox::StandardButton()> prompt) { prompt_ = std::move(prompt); }
  /// Asks about unsaved changes; true if it is fine to discard the current scenario.
  bool maybeSave();
  /// Writes report.html and report.pdf of the latest runs (or of a fresh run of the
  /// scenario) into `dir`, off the GUI thread; reportWritten follows. False if a report
  /// is already being written.
  bool writeReportTo(const QString& dir);

 public Q_SLOTS:
  void run();
  void compare();
  void stop();
  void togglePause();
  void reset();
  void newScenario();
  void open();
  bool save();
  bool saveAs();
  void exportPlots();
  void exportReport();

 Q_SIGNALS:
  /// Every lane is idle after a run (completed, stopped or failed).
  void runsFinished();
  void runPaused();
  /// A report was written (error empty) or could not be (error says why).
  void reportWritten(const QString& html, const QString& error);

 protected:
  void closeEvent(QCloseEvent* event) override;
  bool eventFilter(QObject* watched, QEvent* event) override;

 private:
  void buildActions();
  void buildMenus();
  void buildToolBar();
  void buildDocks();
  void buildStatusBar();
  void restoreSettings();
  void saveSettings();
  void startLanes(bool compare);
  void prepareLane(int lane, const Scenario& s, const RunTitle& title);
  void onPrepared(int lane, const RunInfo& info);
  void onSamples(int lane, const SampleBatch& batch);
  void onFinished(int lane, const RunResult& result);
  /// After a run, the scene shows the arm of the first lane's run at the time cursor's t.
  void showInstant(double t);
  void updateActions();
  void updateTitle();
  void updateStatus();
  void addRecent(const QString& path);
  void rebuildRecentMenu();
  void log(const QString& text, bool error = false);
  void showBanner(const QString& text);
  void showSceneAtRest();
  /// The scene view and, with `with_plots`, the plots on a scenario and its reference.
  void showScene(const Scenario& s, const ReferencePaths& paths, bool with_plots = true);
  /// Shows or hides the stale note: whether the runs on screen ran another scenario than
  /// the one being edited, and what differs.
  void updateStale();
  /// The metrics table's run management reaching the plots, the signals and the scene.
  void connectRunManagement();
  /// Whether the lane's current (or last) run is on screen: false once Reset cleared it.
  bool onScreen(int lane) const;
  Scenario compareScenario(const Scenario& base) const;

  QSettings* settings_ = nullptr;
  std::unique_ptr<QSettings> own_settings_;
  ScenarioDocument* doc_ = nullptr;
  RunSlot* lanes_[2] = {nullptr, nullptr};
  PlotPanel* plots_ = nullptr;
  SignalPanel* signals_ = nullptr;
  QLabel* stale_ = nullptr;
  SceneView* scene_ = nullptr;
  QDialog* guide_ = nullptr;
  ParameterEditor* editor_ = nullptr;
  TrajectoryDesigner* designer_ = nullptr;
  MetricsTable* metrics_ = nullptr;
  StudyPanel* study_ = nullptr;
  EventsPanel* events_ = nullptr;
  QDockWidget* events_dock_ = nullptr;
  QPlainTextEdit* log_ = nullptr;
  QTabWidget* tabs_ = nullptr;
  QLabel* banner_ = nullptr;
  QLabel* state_label_ = nullptr;
  QLabel* time_label_ = nullptr;
  QLabel* solver_label_ = nullptr;  ///< NMPC's method and budget in force
  QLabel* ctrl_label_ = nullptr;
  QLabel* stall_label_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QComboBox* compare_with_ = nullptr;
  QComboBox* speed_ = nullptr;
  QMenu* recent_menu_ = nullptr;
  QAction *new_ = nullptr, *open_ = nullptr, *save_ = nullptr, *save_as_ = nullptr, *export_plots_ = nullptr,
          *export_report_ = nullptr, *quit_ = nullptr, *undo_ = nullptr, *redo_ = nullptr, *run_ = nullptr,
          *pause_ = nullptr, *stop_ = nullptr, *reset_ = nullptr, *compare_ = nullptr, *live_ = nullptr,
          *add_link_ = nullptr, *remove_link_ = nullptr;
  EventLoopProbe* probe_ = nullptr;
  QTimer live_timer_;
  QTimer status_timer_;
  bool last_was_compare_ = false;
  bool report_busy_ = false;
  double last_t_[2] = {0, 0};
  int cleared_run_[2] = {0, 0};   ///< per lane, the id of the run Reset took off the screen
  int doc_revision_ = 0;          ///< counts the scenario's changes
  int run_revision_[2] = {0, 0};  ///< the revision each lane's run was started from
  double last_ctrl_ms_ = 0;
  double last_prep_ms_ = 0, last_feedback_ms_ = 0;
  int last_iterations_ = 0, not_ok_ = 0;
  QString last_status_;
  RunResult last_results_[2];  ///< the latest finished run of each lane (for the report)
  std::function<QMessageBox::StandardButton()> prompt_;
};

}  // namespace spacearm::ui
