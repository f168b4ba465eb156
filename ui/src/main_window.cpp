#include <QAction>
#include <QActionGroup>
#include <QApplication>
#include <QComboBox>
#include <QDateTime>
#include <QDialog>
#include <QDockWidget>
#include <QFile>
#include <QFileInfo>
#include <QHBoxLayout>
#include <QKeyEvent>
#include <QLabel>
#include <QMenuBar>
#include <QPlainTextEdit>
#include <QProgressBar>
#include <QSettings>
#include <QSplitter>
#include <QStatusBar>
#include <QGuiApplication>
#include <QScreen>
#include <QTabWidget>
#include <QTextBrowser>
#include <QToolBar>
#include <QToolButton>
#include <QUndoStack>
#include <QVBoxLayout>
#include <spacearm/ui/designer_canvas.hpp>
#include <spacearm/ui/main_window.hpp>
#include <spacearm/ui/events_panel.hpp>
#include <spacearm/ui/metrics_table.hpp>
#include <spacearm/ui/signal_panel.hpp>
#include <spacearm/ui/study_panel.hpp>
#include <spacearm/ui/parameter_editor.hpp>
#include <spacearm/ui/plot_panel.hpp>
#include <spacearm/ui/scenario_document.hpp>
#include <spacearm/ui/scene_view.hpp>
#include <spacearm/ui/theme.hpp>
#include <spacearm/ui/trajectory_designer.hpp>

#include <spacearm/planner.hpp>

#include <algorithm>

// The icons resource lives in a static library: make sure its registration is linked in.
static void initUiResources() { Q_INIT_RESOURCE(icons); }

namespace spacearm::ui {

namespace {
// Edits are committed one value at a time (Enter), so a short pause is enough to merge a
// burst of them into one run.
constexpr int kLiveTuningDelayMs = 150;
}  // namespace

// ---------------------------------------------------------------------------------------
EventLoopProbe::EventLoopProbe(QObject* parent) : QObject(parent) {
  timer_.setTimerType(Qt::PreciseTimer);
  timer_.setInterval(5);
  connect(&timer_, &QTimer::timeout, this, &EventLoopProbe::tick);
  clock_.start();
}

void EventLoopProbe::restart() {
  worst_ms_ = 0;
  last_ns_ = clock_.nsecsElapsed();
  timer_.start();
}

void EventLoopProbe::stop() {
  tick();  // a stall that ends now still counts
  timer_.stop();
}

void EventLoopProbe::tick() {
  const qint64 now = clock_.nsecsElapsed();
  if (last_ns_ > 0) worst_ms_ = std::max(worst_ms_, (now - last_ns_) / 1e6 - timer_.interval());
  last_ns_ = now;
}

// ---------------------------------------------------------------------------------------
MainWindow::MainWindow(QSettings* settings, QWidget* parent) : QMainWindow(parent), settings_(settings) {
  registerMetaTypes();
  registerPlanner();  // "planned" references for the designer and the runs
  if (!settings_) {
    own_settings_ = std::make_unique<QSettings>();
    settings_ = own_settings_.get();
  }
  setObjectName(QStringLiteral("spacearmMainWindow"));
  initUiResources();
  const QIcon app_icon(QStringLiteral(":/icons/spacearm.png"));
  setWindowIcon(app_icon.isNull() ? theme::icon(QStringLiteral("app")) : app_icon);
  setDockNestingEnabled(true);
  doc_ = new ScenarioDocument(this);
  doc_->setNormalizer(&TrajectoryDesigner::followReferenceDuration);
  QString path;
  const Scenario s = defaultScenario(&path);
  doc_->reset(s);  // the paper's scenario as a template: Save asks for a file name
  if (!path.isEmpty()) {
    Scenario t = doc_->scenario();
    t.base_dir = QFileInfo(path).absolutePath().toStdString();
    doc_->reset(t);
  }

  for (int i = 0; i < 2; ++i) {
    lanes_[i] = new RunSlot(i == 0 ? QStringLiteral("a") : QStringLiteral("b"), this);
    connect(lanes_[i], &RunSlot::prepared, this, [this, i](const RunInfo& info) { onPrepared(i, info); });
    connect(lanes_[i], &RunSlot::samplesArrived, this, [this, i](const SampleBatch& b) { onSamples(i, b); });
    connect(lanes_[i], &RunSlot::finished, this, [this, i](const RunResult& r) { onFinished(i, r); });
    connect(lanes_[i], &RunSlot::stateChanged, this, [this, i](RunSlot::State st) {
      updateActions();
      updateStatus();
      if (st == RunSlot::State::Paused && i == 0) Q_EMIT runPaused();
    });
  }
  probe_ = new EventLoopProbe(this);

  // Central area: a banner for problems, then the live view and the designer as tabs.
  scene_ = new SceneView(this);
  scene_->setObjectName(QStringLiteral("sceneView"));
  // A click in the scene takes the keyboard from the field edited last.
  scene_->setFocusPolicy(Qt::ClickFocus);
  plots_ = new PlotPanel(this);
  connect(plots_, &PlotPanel::cursorMoved, this, &MainWindow::showInstant);
  auto* live = new QSplitter(Qt::Horizontal, this);
  live->setObjectName(QStringLiteral("liveSplitter"));
  live->addWidget(scene_);
  live->addWidget(plots_);
  live->setStretchFactor(0, 2);
  live->setStretchFactor(1, 3);
  live->setSizes({420, 680});
  designer_ = new TrajectoryDesigner(doc_, this);
  tabs_ = new QTabWidget(this);
  tabs_->setDocumentMode(true);
  signals_ = new SignalPanel(settings_, this);
  // One time cursor and one time span for the live plots and the signals.
  connect(plots_, &PlotPanel::cursorMoved, signals_, &SignalPanel::setCursorTime);
  connect(signals_, &SignalPanel::cursorMoved, this, [this](double t) {
    plots_->setCursorTime(t);
    showInstant(t);
  });
  connect(plots_, &PlotPanel::timeRangeChanged, signals_, &SignalPanel::setTimeRange);
  connect(signals_, &SignalPanel::timeRangeChanged, plots_, &PlotPanel::setTimeRange);
  tabs_->addTab(live, theme::icon(QStringLiteral("run")), tr("Live"));
  tabs_->addTab(signals_, theme::icon(QStringLiteral("fit")), tr("Signals"));
  tabs_->addTab(designer_, theme::icon(QStringLiteral("waypoint")), tr("Trajectory designer"));
  banner_ = new QLabel(this);
  banner_->setObjectName(QStringLiteral("problemBanner"));
  banner_->setWordWrap(true);
  banner_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  banner_->setStyleSheet(
      QStringLiteral("QLabel { background: #3a1d20; color: #ffc9c9; border-bottom: 1px solid #7a2e33;"
                     " padding: 6px 10px; }"));
  banner_->hide();
  stale_ = new QLabel(this);
  stale_->setObjectName(QStringLiteral("staleNote"));
  stale_->setWordWrap(true);
  stale_->setStyleSheet(
      QStringLiteral("QLabel { background: #3a3118; color: #ffe2a8; border-bottom: 1px solid #7a6530;"
                     " padding: 4px 10px; }"));
  stale_->hide();
  auto* central = new QWidget(this);
  auto* cv = new QVBoxLayout(central);
  cv->setContentsMargins(0, 0, 0, 0);
  cv->setSpacing(0);
  cv->addWidget(banner_);
  cv->addWidget(stale_);
  cv->addWidget(tabs_, 1);
  setCentralWidget(central);

  buildActions();
  buildDocks();
  buildMenus();
  buildToolBar();
  buildStatusBar();

  live_timer_.setSingleShot(true);
  live_timer_.setInterval(kLiveTuningDelayMs);
  connect(&live_timer_, &QTimer::timeout, this, [this] {
    if (live_->isChecked()) startLanes(last_was_compare_);
  });
  connect(doc_, &ScenarioDocument::edited, this, [this] {
    if (live_->isChecked()) live_timer_.start();  // debounced: typing several values runs once
  });
  connect(doc_, &ScenarioDocument::scenarioChanged, this, [this] {
    // A banner speaks of the scenario that ran; this is another one (an undo included).
    ++doc_revision_;
    banner_->hide();
    updateStale();
    updateTitle();
    updateStatus();  // the solver method and budget shown follow the edit
    if (!isRunning()) showSceneAtRest();
    if (study_) study_->setScenario(doc_->scenario());
  });
  connect(doc_, &ScenarioDocument::modifiedChanged, this, [this] { updateTitle(); });
  // A planned reference, once the designer has it, is shown in the live view before the run.
  connect(designer_, &TrajectoryDesigner::planReady, this, [this](bool ok) {
    if (!ok || isRunning() || plots_->hasRun(0) || plots_->hasRun(1) || !designer_->canvas()->reference()) return;
    showScene(doc_->scenario(), {designer_->canvas()->reference()->path(), {}});
  });
  connect(doc_, &ScenarioDocument::filePathChanged, this, [this] { updateTitle(); });
  status_timer_.setInterval(250);
  connect(&status_timer_, &QTimer::timeout, this, &MainWindow::updateStatus);
  status_timer_.start();

  restoreSettings();
  // The window's shortcuts come before the keys a child keeps for itself (see eventFilter).
  qApp->installEventFilter(this);
  showSceneAtRest();
  updateTitle();
  updateActions();
  updateStatus();
  log(tr("spacearm %1 ready; scenario \u201c%2\u201d, controllers: %3")
          .arg(QStringLiteral(SPACEARM_VERSION), doc_->displayName(), [] {
            QStringList l;
            for (const auto& c : registeredControllers()) l << QString::fromStdString(c);
            return l.isEmpty() ? QObject::tr("none registered") : l.join(QStringLiteral(", "));
          }()));
}

MainWindow::~MainWindow() {
  qApp->removeEventFilter(this);
  for (RunSlot* l : lanes_) l->stop();
  // RunSlot destructors quit and wait for their threads.
}

bool MainWindow::eventFilter(QObject* watched, QEvent* event) {
  // A focused child may claim a key before the shortcuts see it (a text field takes Ctrl+E
  // as "end of line" in X11's key bindings). The window's own shortcuts win, wherever the
  // focus is in the window (a floating dock included), except Undo and Redo: in a text
  // field they undo the typing.
  if (event->type() != QEvent::ShortcutOverride || !watched->isWidgetType()) return false;
  QWidget* top = static_cast<QWidget*>(watched)->window();
  while (top != this && top->windowType() == Qt::Tool && top->parentWidget()) top = top->parentWidget()->window();
  if (top != this) return false;
  const auto* key = static_cast<QKeyEvent*>(event);
  const QKeySequence pressed(QKeyCombination(key->modifiers() & ~Qt::KeypadModifier, Qt::Key(key->key())));
  for (QAction* a : findChildren<QAction*>()) {
    const Qt::ShortcutContext context = a->shortcutContext();
    if (a == undo_ || a == redo_ || !a->isEnabled() ||
        (context != Qt::WindowShortcut && context != Qt::ApplicationShortcut))
      continue;
    if (a->shortcuts().contains(pressed)) return true;  // left unclaimed: the shortcut map takes it
  }
  return false;
}

void MainWindow::buildActions() {
  auto make = [this](const QString& icon, const QString& text, const QKeySequence& key, const QString& tip) {
    auto* a = new QAction(theme::icon(icon), text, this);
    if (!key.isEmpty()) a->setShortcut(key);
    a->setToolTip(tip.isEmpty() ? text : tip);
    a->setStatusTip(tip);
    return a;
  };
  new_ = make(QStringLiteral("square"), tr("&New from the paper's scenario"), QKeySequence::New,
              tr("Start from the paper's reference scenario"));
  open_ = make(QStringLiteral("open"), tr("&Open\u2026"), QKeySequence::Open, tr("Open a scenario file"));
  save_ = make(QStringLiteral("save"), tr("&Save"), QKeySequence::Save, tr("Save the scenario"));
  save_as_ = make(QStringLiteral("save-as"), tr("Save &as\u2026"), QKeySequence::SaveAs,
                  tr("Save the scenario under a new name"));
  export_plots_ = make(QStringLiteral("export"), tr("Export &plots\u2026"), QKeySequence(tr("Ctrl+E")),
                       tr("Export the four plots as PNG or PDF"));
  export_report_ = make(QStringLiteral("report"), tr("Export &report\u2026"), QKeySequence(tr("Ctrl+Shift+E")),
                        tr("Write an HTML and PDF report of the runs"));
  quit_ = make(QString(), tr("&Quit"), QKeySequence::Quit, QString());
  undo_ = doc_->undoStack()->createUndoAction(this, tr("&Undo"));
  undo_->setIcon(theme::icon(QStringLiteral("undo")));
  undo_->setShortcut(QKeySequence::Undo);
  redo_ = doc_->undoStack()->createRedoAction(this, tr("&Redo"));
  redo_->setIcon(theme::icon(QStringLiteral("redo")));
  redo_->setShortcut(QKeySequence::Redo);
  add_link_ = make(QString(), tr("Add a &link"), QKeySequence(), tr("Add a link at the tip of the arm (a copy of the last)"));
  add_link_->setObjectName(QStringLiteral("addLinkAction"));
  remove_link_ = make(QString(), tr("Remove the last lin&k"), QKeySequence(), tr("Remove the link at the tip of the arm"));
  remove_link_->setObjectName(QStringLiteral("removeLinkAction"));
  auto changeLinks = [this](bool add) {
    QString error;
    try {
      const Scenario s = add ? withLinkAdded(doc_->scenario()) : withLastLinkRemoved(doc_->scenario());
      if (doc_->apply(s, add ? tr("Add a link") : tr("Remove the last link"), &error)) return;
    } catch (const std::exception& e) {
      error = QString::fromStdString(e.what());
    }
    statusBar()->showMessage(error, 8000);
    log(error, true);
  };
  connect(add_link_, &QAction::triggered, this, [changeLinks] { changeLinks(true); });
  connect(remove_link_, &QAction::triggered, this, [changeLinks] { changeLinks(false); });
  run_ = make(QStringLiteral("run"), tr("&Run"), QKeySequence(tr("F5")), tr("Run the scenario (F5)"));
  pause_ = make(QStringLiteral("pause"), tr("&Pause"), QKeySequence(tr("F6")), tr("Pause or resume the run (F6)"));
  pause_->setCheckable(true);
  stop_ = make(QStringLiteral("stop"), tr("&Stop"), QKeySequence(tr("Shift+F5")), tr("Stop the run (Shift+F5)"));
  reset_ = make(QStringLiteral("reset"), tr("R&eset"), QKeySequence(tr("Ctrl+R")),
                tr("Stop and clear the plots; show the initial state"));
  compare_ = make(QStringLiteral("compare"), tr("&Compare"), QKeySequence(tr("F7")),
                  tr("Run the scenario's controller and the chosen one side by side, overlaid (F7)"));
  live_ = make(QStringLiteral("live"), tr("&Live tuning"), QKeySequence(tr("Ctrl+L")),
               tr("Re-run automatically after every parameter or trajectory edit"));
  live_->setCheckable(true);
  for (QAction* a : {run_, pause_, stop_, reset_, compare_})
    a->setObjectName(a->text().remove(QLatin1Char('&')).toLower());
  live_->setObjectName(QStringLiteral("liveTuning"));

  connect(new_, &QAction::triggered, this, &MainWindow::newScenario);
  connect(open_, &QAction::triggered, this, &MainWindow::open);
  connect(save_, &QAction::triggered, this, &MainWindow::save);
  connect(save_as_, &QAction::triggered, this, &MainWindow::saveAs);
  connect(export_plots_, &QAction::triggered, this, &MainWindow::exportPlots);
  connect(export_report_, &QAction::triggered, this, &MainWindow::exportReport);
  connect(quit_, &QAction::triggered, this, &QWidget::close);
  connect(run_, &QAction::triggered, this, &MainWindow::run);
  connect(pause_, &QAction::triggered, this, &MainWindow::togglePause);
  connect(stop_, &QAction::triggered, this, &MainWindow::stop);
  connect(reset_, &QAction::triggered, this, &MainWindow::reset);
  connect(compare_, &QAction::triggered, this, &MainWindow::compare);
  connect(live_, &QAction::toggled, this, [this](bool on) {
    settings_->setValue(QStringLiteral("options/liveTuning"), on);
    log(on ? tr("Live tuning on: edits re-run the scenario") : tr("Live tuning off"));
  });
}

void MainWindow::buildDocks() {
  editor_ = new ParameterEditor(doc_, ParameterEditor::Sections::Model, this);
  editor_->setObjectName(QStringLiteral("parameterEditor"));
  auto* params = new QDockWidget(tr("Parameters"), this);
  params->setObjectName(QStringLiteral("parametersDock"));
  params->setWidget(editor_);
  params->setFeatures(QDockWidget::DockWidgetMovable | QDockWidget::DockWidgetFloatable |
                      QDockWidget::DockWidgetClosable);
  addDockWidget(Qt::LeftDockWidgetArea, params);
  connect(editor_, &ParameterEditor::refused, this, [this](const QString&, const QString& msg) {
    statusBar()->showMessage(msg, 8000);
    log(msg, true);
  });

  metrics_ = new MetricsTable(this);
  connectRunManagement();
  auto* runs = new QDockWidget(tr("Run metrics"), this);
  runs->setObjectName(QStringLiteral("metricsDock"));
  runs->setWidget(metrics_);
  addDockWidget(Qt::BottomDockWidgetArea, runs);

  log_ = new QPlainTextEdit(this);
  log_->setObjectName(QStringLiteral("log"));
  log_->setReadOnly(true);
  log_->setMaximumBlockCount(2000);
  QFont mono(QStringLiteral("DejaVu Sans Mono"));
  mono.setPointSizeF(8.5);
  log_->setFont(mono);
  auto* logd = new QDockWidget(tr("Log"), this);
  logd->setObjectName(QStringLiteral("logDock"));
  logd->setWidget(log_);
  addDockWidget(Qt::BottomDockWidgetArea, logd);
  tabifyDockWidget(runs, logd);

  study_ = new StudyPanel(this);
  study_->setObjectName(QStringLiteral("studyPanel"));
  study_->setScenario(doc_->scenario());
  auto* studyd = new QDockWidget(tr("Study"), this);
  studyd->setObjectName(QStringLiteral("studyDock"));
  studyd->setWidget(study_);
  addDockWidget(Qt::BottomDockWidgetArea, studyd);
  tabifyDockWidget(logd, studyd);

  events_ = new EventsPanel(this);
  events_->setObjectName(QStringLiteral("eventsPanel"));
  events_dock_ = new QDockWidget(tr("Events"), this);
  events_dock_->setObjectName(QStringLiteral("eventsDock"));
  events_dock_->setWidget(events_);
  addDockWidget(Qt::BottomDockWidgetArea, events_dock_);
  tabifyDockWidget(studyd, events_dock_);
  connect(events_, &EventsPanel::countChanged, this, [this](int instants) {
    events_dock_->setWindowTitle(instants > 0 || events_->rowCount() > 0 ? tr("Events (%1)").arg(events_->rowCount())
                                                                         : tr("Events"));
  });
  connect(study_, &StudyPanel::openRequested, this, [this](const Scenario& s, const QString& what) {
    // The chosen point becomes the scenario (an undoable edit) and runs in the live view.
    QString error;
    if (!doc_->apply(s, what, &error)) {
      log(error, true);
      return;
    }
    log(what);
    run();
  });
  connect(study_, &StudyPanel::finished, this, [this] { log(tr("Study finished")); });
  runs->raise();
  resizeDocks({params}, {360}, Qt::Horizontal);
  resizeDocks({runs}, {150}, Qt::Vertical);
}

void MainWindow::buildMenus() {
  QMenu* file = menuBar()->addMenu(tr("&File"));
  file->addAction(new_);
  file->addAction(open_);
  recent_menu_ = file->addMenu(tr("Open &recent"));
  file->addSeparator();
  file->addAction(save_);
  file->addAction(save_as_);
  file->addSeparator();
  file->addAction(export_plots_);
  file->addAction(export_report_);
  file->addSeparator();
  file->addAction(quit_);
  rebuildRecentMenu();

  QMenu* edit = menuBar()->addMenu(tr("&Edit"));
  edit->addAction(undo_);
  edit->addAction(redo_);
  edit->addSeparator();
  edit->addAction(add_link_);
  edit->addAction(remove_link_);

  QMenu* runm = menuBar()->addMenu(tr("&Run"));
  runm->addAction(run_);
  runm->addAction(pause_);
  runm->addAction(stop_);
  runm->addAction(reset_);
  runm->addSeparator();
  runm->addAction(compare_);
  runm->addAction(live_);

  QMenu* view = menuBar()->addMenu(tr("&View"));
  auto* show_live = view->addAction(tr("&Live view"));
  show_live->setShortcut(QKeySequence(tr("Ctrl+1")));
  connect(show_live, &QAction::triggered, this, &MainWindow::showLive);
  auto* show_designer = view->addAction(tr("Trajectory &designer"));
  show_designer->setShortcut(QKeySequence(tr("Ctrl+2")));
  connect(show_designer, &QAction::triggered, this, &MainWindow::showDesigner);
  auto* show_signals = view->addAction(tr("&Signals"));
  show_signals->setShortcut(QKeySequence(tr("Ctrl+3")));
  connect(show_signals, &QAction::triggered, this, &MainWindow::showSignals);
  view->addSeparator();
  for (QDockWidget* d : findChildren<QDockWidget*>()) view->addAction(d->toggleViewAction());
  auto* fit = view->addAction(theme::icon(QStringLiteral("fit")), tr("&Fit path plot"));
  connect(fit, &QAction::triggered, plots_, &PlotPanel::fitPath);

  QMenu* help = menuBar()->addMenu(tr("&Help"));
  auto* guide = help->addAction(tr("&User guide"));
  guide->setShortcut(QKeySequence(tr("F1")));
  connect(guide, &QAction::triggered, this, &MainWindow::showUserGuide);
  help->addAction(tr("&About spacearm"), this, [this] {
    QMessageBox::about(this, tr("About spacearm"),
                       tr("<h3>spacearm %1</h3><p>Control design for a manipulator on a free-floating satellite: "
                          "NMPC and MSAC tracking an end-effector reference, after Rybus, Seweryn and Sasiadek, "
                          "<i>Application of predictive control for manipulator mounted on a satellite</i>, "
                          "Archives of Control Sciences 28(1), 2018.</p>")
                           .arg(QStringLiteral(SPACEARM_VERSION)));
  });
}

void MainWindow::showUserGuide() {
  // One window, kept: reopening it returns to where the reader was.
  if (!guide_) {
    guide_ = new QDialog(this);
    guide_->setObjectName(QStringLiteral("userGuide"));
    guide_->setWindowTitle(tr("spacearm user guide"));
    auto* text = new QTextBrowser(guide_);
    QFile file(QStringLiteral(":/docs/user-guide.md"));
    file.open(QIODevice::ReadOnly);
    text->setMarkdown(QString::fromUtf8(file.readAll()));
    auto* layout = new QVBoxLayout(guide_);
    layout->setContentsMargins(0, 0, 0, 0);
    layout->addWidget(text);
    guide_->resize(780, 760);
  }
  guide_->show();
  guide_->raise();
}

void MainWindow::buildToolBar() {
  QToolBar* tb = addToolBar(tr("Main"));
  tb->setObjectName(QStringLiteral("mainToolBar"));
  tb->setIconSize(QSize(22, 22));
  tb->setToolButtonStyle(Qt::ToolButtonTextBesideIcon);
  tb->setMovable(false);
  tb->addAction(open_);
  tb->addAction(save_);
  tb->addSeparator();
  tb->addAction(run_);
  tb->addAction(pause_);
  tb->addAction(stop_);
  tb->addAction(reset_);
  tb->addSeparator();
  tb->addAction(compare_);
  auto* vs = new QLabel(tr(" against "), this);
  vs->setStyleSheet(QStringLiteral("color: #8a94a6;"));
  tb->addWidget(vs);
  compare_with_ = new QComboBox(this);
  compare_with_->setObjectName(QStringLiteral("compareWith"));
  compare_with_->setToolTip(tr("The controller the Compare action runs against the scenario's"));
  compare_with_->addItem(tr("NMPC"), QStringLiteral("nmpc"));
  compare_with_->addItem(tr("MSAC J_Dyn\u207b\u00b9"), QStringLiteral("msac:dynamic_inverse"));
  compare_with_->addItem(tr("MSAC J_Dyn\u1d40"), QStringLiteral("msac:dynamic_transpose"));
  compare_with_->addItem(tr("MSAC J_M\u207b\u00b9"), QStringLiteral("msac:geometric_inverse"));
  compare_with_->addItem(tr("MSAC J_M\u1d40"), QStringLiteral("msac:geometric_transpose"));
  compare_with_->setCurrentIndex(1);
  tb->addWidget(compare_with_);
  tb->addSeparator();
  tb->addAction(live_);
  auto* sp = new QLabel(tr("  Speed "), this);
  sp->setStyleSheet(QStringLiteral("color: #8a94a6;"));
  tb->addWidget(sp);
  speed_ = new QComboBox(this);
  speed_->setObjectName(QStringLiteral("speed"));
  speed_->setToolTip(tr("Simulated time per wall time; \u201cmax\u201d runs as fast as the controller allows"));
  speed_->addItem(tr("max"), 0.0);
  for (double f : {0.5, 1.0, 2.0, 5.0}) speed_->addItem(tr("%1\u00d7").arg(f), f);
  tb->addWidget(speed_);
  connect(speed_, QOverload<int>::of(&QComboBox::currentIndexChanged), this, [this](int) {
    const double f = speed_->currentData().toDouble();
    for (RunSlot* l : lanes_) l->setPace(f);
    settings_->setValue(QStringLiteral("options/pace"), f);
  });
  tb->addSeparator();
  tb->addAction(export_plots_);
  tb->addAction(export_report_);
  auto* spacer = new QWidget(this);
  spacer->setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Preferred);
  tb->addWidget(spacer);
  tb->addAction(undo_);
  tb->addAction(redo_);
  for (QAction* a : {open_, save_, undo_, redo_, reset_, export_plots_, export_report_})
    if (auto* b = qobject_cast<QToolButton*>(tb->widgetForAction(a))) b->setToolButtonStyle(Qt::ToolButtonIconOnly);
}

void MainWindow::buildStatusBar() {
  state_label_ = new QLabel(tr("Ready"), this);
  state_label_->setMinimumWidth(170);
  time_label_ = new QLabel(this);
  time_label_->setMinimumWidth(150);
  solver_label_ = new QLabel(this);
  solver_label_->setObjectName(QStringLiteral("solverLabel"));
  solver_label_->setToolTip(tr("NMPC's solver method and the budget that bounds each call"));
  solver_label_->setStyleSheet(QStringLiteral("color: #8a94a6;"));
  ctrl_label_ = new QLabel(this);
  ctrl_label_->setObjectName(QStringLiteral("controllerStatus"));
  ctrl_label_->setMinimumWidth(150);
  stall_label_ = new QLabel(this);
  stall_label_->setToolTip(tr("Longest the window went without processing events during the run"));
  progress_ = new QProgressBar(this);
  progress_->setObjectName(QStringLiteral("runProgress"));
  progress_->setRange(0, 1000);
  progress_->setMaximumWidth(240);
  progress_->setMaximumHeight(16);
  progress_->setTextVisible(true);
  progress_->setFormat(QStringLiteral("%p%"));
  statusBar()->addPermanentWidget(state_label_);
  statusBar()->addPermanentWidget(time_label_);
  statusBar()->addPermanentWidget(solver_label_);
  statusBar()->addPermanentWidget(ctrl_label_);
  statusBar()->addPermanentWidget(stall_label_);
  statusBar()->addPermanentWidget(progress_);
}

void MainWindow::restoreSettings() {
  const QByteArray geometry = settings_->value(QStringLiteral("window/geometry")).toByteArray();
  if (geometry.isEmpty() || !restoreGeometry(geometry)) {
    // 1500 × 920 where the screen has room, else most of the screen.
    QSize size(1500, 920);
    if (const QScreen* screen = QGuiApplication::primaryScreen()) {
      const QSize room = screen->availableGeometry().size() * 0.94;
      size = size.boundedTo(room).expandedTo(minimumSizeHint());
    }
    resize(size);
  }
  restoreState(settings_->value(QStringLiteral("window/state")).toByteArray());
  live_->setChecked(settings_->value(QStringLiteral("options/liveTuning"), false).toBool());
  const double pace = settings_->value(QStringLiteral("options/pace"), 0.0).toDouble();
  const int pi = speed_->findData(pace);
  speed_->setCurrentIndex(pi >= 0 ? pi : 0);
  const int ci = compare_with_->findData(settings_->value(QStringLiteral("options/compareWith")).toString());
  if (ci >= 0) compare_with_->setCurrentIndex(ci);
  connect(compare_with_, QOverload<int>::of(&QComboBox::currentIndexChanged), this,
          [this](int) { settings_->setValue(QStringLiteral("options/compareWith"), compare_with_->currentData()); });
}

void MainWindow::saveSettings() {
  settings_->setValue(QStringLiteral("window/geometry"), saveGeometry());
  settings_->setValue(QStringLiteral("window/state"), saveState());
  settings_->sync();
}

void MainWindow::updateActions() {
  const bool active = isRunning();
  const bool paused = lanes_[0]->state() == RunSlot::State::Paused || lanes_[1]->state() == RunSlot::State::Paused;
  pause_->setEnabled(active);
  pause_->setChecked(paused);
  pause_->setText(paused ? tr("Resume") : tr("Pause"));
  stop_->setEnabled(active);
  run_->setText(active ? tr("Restart") : tr("Run"));
}

void MainWindow::updateTitle() {
  setWindowTitle(tr("%1[*] \u2014 spacearm").arg(doc_->displayName()));
  setWindowModified(doc_->isModified());
}

void MainWindow::updateStatus() {
  const RunSlot* a = lanes_[0];
  const RunSlot* b = lanes_[1];
  QString state;
  auto name = [](RunSlot::State s) {
    switch (s) {
      case RunSlot::State::Running:
        return tr("running");
      case RunSlot::State::Paused:
        return tr("paused");
      case RunSlot::State::Stopping:
        return tr("stopping");
      case RunSlot::State::Idle:
        break;
    }
    return tr("idle");
  };
  if (!isRunning()) {
    state = tr("Ready");
  } else if (b->isActive()) {
    state = tr("%1 %2 \u00b7 %3 %4").arg(a->label(), name(a->state()), b->label(), name(b->state()));
  } else {
    state = tr("%1 %2").arg(a->label(), name(a->state()));
  }
  state_label_->setText(state);
  // Time, controller figures and progress are those of the run on screen, if any.
  const bool shown = onScreen(0);
  const double duration = a->scenario().simulation.duration;
  if (shown && (a->isActive() || a->doneSteps() > 0))
    time_label_->setText(tr("t = %1 / %2 s").arg(last_t_[0], 0, 'f', 2).arg(duration, 0, 'f', 1));
  else
    time_label_->clear();
  // The solver of the run on screen while it runs, else the one the next run will use.
  const QString solver = solverSummary(a->isActive() ? a->scenario() : doc_->scenario());
  solver_label_->setText(solver);
  solver_label_->setVisible(!solver.isEmpty());
  if (shown && a->doneSteps() > 0) {
    QString c = tr("ctrl %1 ms").arg(last_ctrl_ms_, 0, 'g', 3);
    if (last_prep_ms_ > 0 || last_feedback_ms_ > 0)
      c += tr(" (prep %1 + feedback %2)").arg(last_prep_ms_, 0, 'g', 3).arg(last_feedback_ms_, 0, 'g', 3);
    if (last_iterations_ > 0) c += tr(" \u00b7 %1 it").arg(last_iterations_);
    c += tr(" \u00b7 %1").arg(last_status_);
    if (not_ok_ > 0) c += tr(" (%1 not ok: see Events)").arg(not_ok_);
    ctrl_label_->setText(c);
    // A style sheet set again re-polishes the label, unchanged or not: only on a change.
    const QString style = not_ok_ > 0 ? QStringLiteral("color: #ffb84d;") : QString();
    if (ctrl_label_->styleSheet() != style) ctrl_label_->setStyleSheet(style);
  } else {
    ctrl_label_->clear();
  }
  double progress = shown ? a->progress() : 0.0;
  if (onScreen(1) && (b->isActive() || (last_was_compare_ && b->doneSteps() > 0)))
    progress = std::min(progress, b->progress());
  // QProgressBar repaints at once when its text changes; with updates held off, the change
  // is painted with the rest of the window instead of stalling this call.
  if (progress_->value() != int(progress * 1000)) {
    progress_->setUpdatesEnabled(false);
    progress_->setValue(int(progress * 1000));
    progress_->setUpdatesEnabled(true);
  }
  if (isRunning()) stall_label_->setText(tr("UI stall max %1 ms").arg(probe_->worstStallMs(), 0, 'f', 1));
}

void MainWindow::showBanner(const QString& text) {
  banner_->setText(text);
  banner_->show();
}

void MainWindow::log(const QString& text, bool error) {
  const QString stamp = QDateTime::currentDateTime().toString(QStringLiteral("HH:mm:ss"));
  const QString colour = error ? QStringLiteral("#ff8a8a") : QStringLiteral("#c9d1dc");
  log_->appendHtml(QStringLiteral("<span style='color:#6b7585'>%1</span> <span style='color:%2'>%3</span>")
                       .arg(stamp, colour, text.toHtmlEscaped()));
}

// --- exports ------------------------------------------------------------------------------

}  // namespace spacearm::ui
