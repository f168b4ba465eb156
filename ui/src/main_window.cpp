#include <QAction>
#include <QActionGroup>
#include <QApplication>
#include <QCloseEvent>
#include <QComboBox>
#include <QDateTime>
#include <QDesktopServices>
#include <QDir>
#include <QDockWidget>
#include <QFileDialog>
#include <QFileInfo>
#include <QFutureWatcher>
#include <QHBoxLayout>
#include <QKeyEvent>
#include <QLabel>
#include <QMenuBar>
#include <QPlainTextEdit>
#include <QProgressBar>
#include <QSettings>
#include <QSplitter>
#include <QStandardPaths>
#include <QStatusBar>
#include <QGuiApplication>
#include <QScreen>
#include <QTabWidget>
#include <QToolBar>
#include <QToolButton>
#include <QUndoStack>
#include <QUrl>
#include <QVBoxLayout>
#include <QtConcurrent/QtConcurrentRun>
#include <spacearm/ui/designer_canvas.hpp>
#include <spacearm/ui/main_window.hpp>
#include <spacearm/ui/events_panel.hpp>
#include <spacearm/ui/metrics_table.hpp>
#include <spacearm/ui/study_panel.hpp>
#include <spacearm/ui/parameter_editor.hpp>
#include <spacearm/ui/plot_panel.hpp>
#include <spacearm/ui/scenario_document.hpp>
#include <spacearm/ui/scene_view.hpp>
#include <spacearm/ui/theme.hpp>
#include <spacearm/ui/trajectory_designer.hpp>

#include <spacearm/planner.hpp>
#include <spacearm/render/report.hpp>

#include <algorithm>

// The icons resource lives in a static library: make sure its registration is linked in.
static void initUiResources() { Q_INIT_RESOURCE(icons); }

namespace spacearm::ui {

namespace {
constexpr int kMaxRecent = 8;
// Edits are committed one value at a time (Enter), so a short pause is enough to merge a
// burst of them into one run.
constexpr int kLiveTuningDelayMs = 150;

std::vector<Vector2d> quickReferencePath(const Scenario& s) {
  if (s.reference.type == "planned") return {};  // the worker's planner result arrives with prepared()
  try {
    return makeReference(s)->path();
  } catch (const std::exception&) {
    return {};
  }
}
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
  tabs_->addTab(live, theme::icon(QStringLiteral("run")), tr("Live"));
  tabs_->addTab(designer_, theme::icon(QStringLiteral("waypoint")), tr("Trajectory designer"));
  banner_ = new QLabel(this);
  banner_->setObjectName(QStringLiteral("problemBanner"));
  banner_->setWordWrap(true);
  banner_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  banner_->setStyleSheet(
      QStringLiteral("QLabel { background: #3a1d20; color: #ffc9c9; border-bottom: 1px solid #7a2e33;"
                     " padding: 6px 10px; }"));
  banner_->hide();
  auto* central = new QWidget(this);
  auto* cv = new QVBoxLayout(central);
  cv->setContentsMargins(0, 0, 0, 0);
  cv->setSpacing(0);
  cv->addWidget(banner_);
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
    updateTitle();
    updateStatus();  // the solver method and budget shown follow the edit
    if (!isRunning()) showSceneAtRest();
    if (study_) study_->setScenario(doc_->scenario());
  });
  connect(doc_, &ScenarioDocument::modifiedChanged, this, [this] { updateTitle(); });
  // A planned reference, once the designer has it, is shown in the live view before the run.
  connect(designer_, &TrajectoryDesigner::planReady, this, [this](bool ok) {
    if (!ok || isRunning() || plots_->seriesCount() > 0 || !designer_->canvas()->reference()) return;
    const auto path = designer_->canvas()->reference()->path();
    scene_->setScene(doc_->scenario(), path);
    plots_->setScenario(doc_->scenario(), path);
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
  view->addSeparator();
  for (QDockWidget* d : findChildren<QDockWidget*>()) view->addAction(d->toggleViewAction());
  auto* fit = view->addAction(theme::icon(QStringLiteral("fit")), tr("&Fit path plot"));
  connect(fit, &QAction::triggered, plots_, &PlotPanel::fitPath);

  QMenu* help = menuBar()->addMenu(tr("&Help"));
  help->addAction(tr("&About spacearm"), this, [this] {
    QMessageBox::about(this, tr("About spacearm"),
                       tr("<h3>spacearm %1</h3><p>Control design for a manipulator on a free-floating satellite: "
                          "NMPC and MSAC tracking an end-effector reference, after Rybus, Seweryn and Sasiadek, "
                          "<i>Application of predictive control for manipulator mounted on a satellite</i>, "
                          "Archives of Control Sciences 28(1), 2018.</p>")
                           .arg(QStringLiteral(SPACEARM_VERSION)));
  });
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

void MainWindow::closeEvent(QCloseEvent* event) {
  if (!maybeSave()) {
    event->ignore();
    return;
  }
  for (RunSlot* l : lanes_) l->stop();
  saveSettings();
  event->accept();
}

// --- files --------------------------------------------------------------------------------

bool MainWindow::maybeSave() {
  if (!doc_->isModified()) return true;
  QMessageBox::StandardButton answer;
  if (prompt_) {
    answer = prompt_();
  } else {
    answer =
        QMessageBox::warning(this, tr("Unsaved changes"),
                             tr("The scenario \u201c%1\u201d has unsaved changes. Save them?").arg(doc_->displayName()),
                             QMessageBox::Save | QMessageBox::Discard | QMessageBox::Cancel, QMessageBox::Save);
  }
  if (answer == QMessageBox::Save) return save();
  return answer == QMessageBox::Discard;
}

void MainWindow::newScenario() {
  if (!maybeSave()) return;
  reset();
  QString path;
  Scenario s = defaultScenario(&path);
  if (!path.isEmpty()) s.base_dir = QFileInfo(path).absolutePath().toStdString();
  doc_->reset(s);
  log(tr("New scenario from the paper's"));
}

void MainWindow::open() {
  if (!maybeSave()) return;
  const QString dir = settings_->value(QStringLiteral("files/lastDir"), QDir::homePath()).toString();
  const QString path =
      QFileDialog::getOpenFileName(this, tr("Open scenario"), dir, tr("Scenarios (*.json);;All files (*)"));
  if (path.isEmpty()) return;
  QString error;
  if (!openFile(path, &error)) QMessageBox::warning(this, tr("Cannot open the scenario"), error);
}

bool MainWindow::openFile(const QString& path, QString* error, const std::vector<std::string>& overrides) {
  QString why;
  for (RunSlot* l : lanes_) l->stop();
  if (!doc_->open(path, &why, overrides)) {
    log(tr("Cannot open %1: %2").arg(path, why), true);
    if (error) *error = why;
    return false;
  }
  settings_->setValue(QStringLiteral("files/lastDir"), QFileInfo(path).absolutePath());
  addRecent(doc_->filePath());
  plots_->clearAll();
  scene_->clearTraces();
  banner_->hide();
  log(tr("Opened %1").arg(doc_->filePath()));
  return true;
}

bool MainWindow::openOnStartup(const QString& path, QString* error, const std::vector<std::string>& overrides) {
  QString why;
  if (openFile(path, &why, overrides)) return true;
  if (error) *error = why;
  showBanner(tr("Cannot open %1: %2. The studio shows %3 instead.")
                 .arg(QDir::toNativeSeparators(path), why, QString::fromStdString(doc_->scenario().name)));
  return false;
}

bool MainWindow::save() {
  if (doc_->filePath().isEmpty()) return saveAs();
  QString error;
  if (!saveFile(doc_->filePath(), &error)) {
    QMessageBox::warning(this, tr("Cannot save the scenario"), error);
    return false;
  }
  return true;
}

QString MainWindow::saveAsSuggestion() const {
  QString dir = settings_->value(QStringLiteral("files/lastDir"), QDir::homePath()).toString();
  const QString name = doc_->scenario().name.empty() ? QStringLiteral("untitled")
                                                     : QString::fromStdString(doc_->scenario().name);
  QString file = name + QStringLiteral(".json");
  const QString current = doc_->filePath();
  // A shipped scenario, or a new one made from it, is saved to the user's documents: one
  // Enter must not overwrite (or add to) the scenarios that come with the product.
  if (current.isEmpty() || isShippedScenario(current) || isShippedScenario(QDir(dir).filePath(file))) {
    if (!current.isEmpty()) file = QFileInfo(current).fileName();
    dir = QStandardPaths::writableLocation(QStandardPaths::DocumentsLocation);
    if (dir.isEmpty()) dir = QDir::homePath();
  }
  return QDir(dir).filePath(file);
}

bool MainWindow::saveAs() {
  QString path =
      QFileDialog::getSaveFileName(this, tr("Save scenario as"), saveAsSuggestion(), tr("Scenarios (*.json)"));
  if (path.isEmpty()) return false;
  if (QFileInfo(path).suffix().isEmpty()) path += QStringLiteral(".json");
  QString error;
  if (!saveFile(path, &error)) {
    QMessageBox::warning(this, tr("Cannot save the scenario"), error);
    return false;
  }
  return true;
}

bool MainWindow::saveFile(const QString& path, QString* error) {
  QString why;
  if (!doc_->save(path, &why)) {
    log(tr("Cannot save %1: %2").arg(path, why), true);
    if (error) *error = why;
    return false;
  }
  settings_->setValue(QStringLiteral("files/lastDir"), QFileInfo(path).absolutePath());
  addRecent(doc_->filePath());
  statusBar()->showMessage(tr("Saved %1").arg(doc_->filePath()), 4000);
  log(tr("Saved %1").arg(doc_->filePath()));
  return true;
}

QStringList MainWindow::recentFiles() const { return settings_->value(QStringLiteral("files/recent")).toStringList(); }

void MainWindow::addRecent(const QString& path) {
  QStringList list = recentFiles();
  list.removeAll(path);
  list.prepend(path);
  while (list.size() > kMaxRecent) list.removeLast();
  settings_->setValue(QStringLiteral("files/recent"), list);
  rebuildRecentMenu();
}

void MainWindow::rebuildRecentMenu() {
  recent_menu_->clear();
  const QStringList list = recentFiles();
  for (int i = 0; i < list.size(); ++i) {
    const QString path = list[i];
    QAction* a = recent_menu_->addAction(QStringLiteral("&%1  %2").arg(i + 1).arg(QFileInfo(path).fileName()));
    a->setToolTip(path);
    a->setStatusTip(path);
    connect(a, &QAction::triggered, this, [this, path] {
      if (!maybeSave()) return;
      QString error;
      if (!openFile(path, &error)) QMessageBox::warning(this, tr("Cannot open the scenario"), error);
    });
  }
  if (list.isEmpty()) recent_menu_->addAction(tr("(none)"))->setEnabled(false);
  recent_menu_->addSeparator();
  recent_menu_->addAction(tr("Clear the list"), this, [this] {
    settings_->remove(QStringLiteral("files/recent"));
    rebuildRecentMenu();
  });
}

// --- runs ---------------------------------------------------------------------------------

bool MainWindow::isRunning() const { return lanes_[0]->isActive() || lanes_[1]->isActive(); }

void MainWindow::setCompareWith(const QString& key) {
  const int i = compare_with_->findData(key);
  if (i >= 0) compare_with_->setCurrentIndex(i);
}

void MainWindow::setLiveTuning(bool on) { live_->setChecked(on); }
bool MainWindow::liveTuning() const { return live_->isChecked(); }

void MainWindow::setPace(double pace) {
  const int i = speed_->findData(pace);
  if (i >= 0) {
    speed_->setCurrentIndex(i);
  } else {
    for (RunSlot* l : lanes_) l->setPace(pace);
  }
}

void MainWindow::showDesigner() { tabs_->setCurrentWidget(designer_); }
void MainWindow::showLive() { tabs_->setCurrentIndex(0); }

void MainWindow::run() { startLanes(false); }
void MainWindow::compare() { startLanes(true); }

Scenario MainWindow::compareScenario(const Scenario& base) const {
  Scenario other = base;
  QString key = compare_with_->currentData().toString();
  auto keyOf = [](const Scenario& s) {
    return s.controller.type == "msac" ? QStringLiteral("msac:") + QString::fromStdString(s.controller.msac.jacobian)
                                       : QString::fromStdString(s.controller.type);
  };
  if (key == keyOf(base))
    key = base.controller.type == "nmpc" ? QStringLiteral("msac:dynamic_inverse") : QStringLiteral("nmpc");
  if (key.startsWith(QLatin1String("msac:"))) {
    other.controller.type = "msac";
    other.controller.msac.jacobian = key.mid(5).toStdString();
  } else {
    other.controller.type = key.toStdString();
  }
  return other;
}

void MainWindow::prepareLane(int lane, const Scenario& s, const QString& label) {
  plots_->beginRun(lane, label, s.system.joints());
  if (lane == 0) {
    not_ok_ = 0;
    last_iterations_ = 0;
    last_prep_ms_ = last_feedback_ms_ = 0;
  }
  metrics_->beginRun(lane, label, theme::run(lane), s.simulation.control_period);
  events_->beginRun(lane, label);
  last_t_[lane] = 0;
  run_revision_[lane] = doc_revision_;
  lanes_[lane]->setPace(speed_->currentData().toDouble());
  lanes_[lane]->start(s, label);
}

void MainWindow::startLanes(bool compare) {
  live_timer_.stop();
  last_was_compare_ = compare;
  banner_->hide();
  const Scenario s = doc_->scenario();
  plots_->clearAll();
  scene_->clearTraces();
  events_->clear();
  const auto path = quickReferencePath(s);
  plots_->setScenario(s, path);
  scene_->setScene(s, path);
  probe_->restart();
  QString label0 = controllerLabel(s);
  if (compare) {
    const Scenario other = compareScenario(s);
    QString label1 = controllerLabel(other);
    if (label1 == label0) label1 += tr(" (2)");
    scene_->setLaneLabels(label0, label1);
    prepareLane(0, s, label0);
    prepareLane(1, other, label1);
    log(tr("Compare: %1 against %2").arg(label0, label1));
  } else {
    lanes_[1]->stop();
    scene_->setLaneLabels(label0, QString());
    prepareLane(0, s, label0);
    log(tr("Run: %1, %2 s").arg(label0).arg(s.simulation.duration));
  }
  pause_->setChecked(false);
  showLive();
  updateActions();
  updateStatus();
}

void MainWindow::stop() {
  for (RunSlot* l : lanes_) l->stop();
  updateActions();
}

void MainWindow::togglePause() {
  const bool pause = lanes_[0]->state() != RunSlot::State::Paused && lanes_[1]->state() != RunSlot::State::Paused;
  for (RunSlot* l : lanes_) l->setPaused(pause);
  pause_->setChecked(pause && isRunning());
  updateActions();
}

void MainWindow::reset() {
  live_timer_.stop();
  for (RunSlot* l : lanes_) l->stop();
  plots_->clearAll();
  scene_->clearTraces();
  scene_->setLaneLabels(QString(), QString());
  banner_->hide();
  // The runs leave the screen: their last batches and their end change nothing shown.
  for (int i = 0; i < 2; ++i) cleared_run_[i] = lanes_[i]->currentId();
  showSceneAtRest();
  progress_->setValue(0);
  stall_label_->clear();
  updateActions();
  updateStatus();
}

bool MainWindow::onScreen(int lane) const { return lanes_[lane]->currentId() != cleared_run_[lane]; }

void MainWindow::showSceneAtRest() {
  const Scenario& s = doc_->scenario();
  const auto path = quickReferencePath(s);
  scene_->setScene(s, path);
  if (!lanes_[0]->isActive() && !lanes_[1]->isActive() && plots_->seriesCount() == 0) plots_->setScenario(s, path);
}

void MainWindow::onPrepared(int lane, const RunInfo& info) {
  if (lane == 0 && onScreen(0)) {
    // The simulation's own reference (e.g. the planner's) replaces the quick preview.
    plots_->setScenario(lanes_[0]->scenario(), info.reference_path);
    scene_->setScene(lanes_[0]->scenario(), info.reference_path);
  }
  for (const auto& w : info.warnings) log(tr("%1: %2").arg(lanes_[lane]->label(), QString::fromStdString(w)), true);
}

void MainWindow::onSamples(int lane, const SampleBatch& batch) {
  if (batch.samples.empty() || !onScreen(lane)) return;
  plots_->appendSamples(lane, batch.samples);
  metrics_->addSamples(lane, batch.samples);
  events_->addSamples(lane, batch.samples);
  std::vector<Vector2d> ee;
  ee.reserve(batch.samples.size());
  for (const Sample& s : batch.samples) ee.push_back(s.ee);
  scene_->appendTrace(lane, ee);
  const Sample& last = batch.samples.back();
  last_t_[lane] = last.t;
  if (lane == 0) {
    scene_->setConfiguration(last.x.q, last.t);
    scene_->setPredicted(last.predicted_ee);
    last_ctrl_ms_ = last.ctrl_ms;
    last_prep_ms_ = last.prep_ms;
    last_feedback_ms_ = last.feedback_ms;
    last_iterations_ = last.iterations;
    last_status_ = QString::fromStdString(toString(last.status));
    for (const Sample& smp : batch.samples)
      if (smp.status != ControlStatus::Ok) ++not_ok_;
  }
}

void MainWindow::onFinished(int lane, const RunResult& r) {
  RunSlot* l = lanes_[lane];
  const QString label = l->label();
  switch (r.outcome) {
    case RunOutcome::Completed:
      if (r.has_metrics && !r.metrics.fault.empty()) {
        // Stopped on a numerical fault: what was computed stays on screen, and the fault is
        // said where it is seen.
        const QString fault = QString::fromStdString(r.metrics.fault);
        log(tr("%1 stopped on a numerical fault: %2").arg(label, fault), true);
        if (onScreen(lane)) {
          events_->addFault(lane, fault);
          if (run_revision_[lane] == doc_revision_) showBanner(tr("%1 stopped: %2").arg(label, fault));
        }
        break;
      }
      log(tr("%1 finished in %2 s wall time").arg(label).arg(r.wall_s, 0, 'f', 2));
      break;
    case RunOutcome::Cancelled:
      log(tr("%1 stopped at t = %2 s").arg(label).arg(last_t_[lane], 0, 'f', 2));
      break;
    case RunOutcome::Failed:
      log(tr("%1 failed: %2").arg(label, r.message), true);
      if (onScreen(lane)) events_->addFault(lane, r.message);
      // Not once the scenario has been edited since, nor after a reset.
      if (onScreen(lane) && run_revision_[lane] == doc_revision_)
        showBanner(tr("%1 could not run: %2").arg(label, r.message));
      break;
  }
  if (r.has_metrics && r.metrics.steps > 0)
    metrics_->finishRun(lane, r.metrics,
                        r.outcome == RunOutcome::Cancelled ? tr("stopped")
                        : !r.metrics.fault.empty()         ? tr("fault")
                                                           : QString());
  else
    metrics_->dropRun(lane);
  last_results_[lane] = r;
  if (!isRunning()) {
    probe_->stop();
    if (onScreen(lane)) stall_label_->setText(tr("UI stall max %1 ms").arg(probe_->worstStallMs(), 0, 'f', 1));
    log(tr("Worst event-loop stall during the run: %1 ms").arg(probe_->worstStallMs(), 0, 'f', 1));
    Q_EMIT runsFinished();
  }
  updateActions();
  updateStatus();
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
    ctrl_label_->setStyleSheet(not_ok_ > 0 ? QStringLiteral("color: #ffb84d;") : QString());
  } else {
    ctrl_label_->clear();
  }
  double progress = shown ? a->progress() : 0.0;
  if (onScreen(1) && (b->isActive() || (last_was_compare_ && b->doneSteps() > 0)))
    progress = std::min(progress, b->progress());
  progress_->setValue(int(progress * 1000));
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

void MainWindow::exportPlots() {
  const QString dir = settings_->value(QStringLiteral("files/exportDir"), QDir::homePath()).toString();
  QString filter;
  QString path = QFileDialog::getSaveFileName(this, tr("Export plots"), QDir(dir).filePath(QStringLiteral("plots.png")),
                                              tr("PNG image (*.png);;PDF document (*.pdf)"), &filter);
  if (path.isEmpty()) return;
  if (QFileInfo(path).suffix().isEmpty())
    path += filter.contains(QLatin1String("pdf")) ? QStringLiteral(".pdf") : QStringLiteral(".png");
  settings_->setValue(QStringLiteral("files/exportDir"), QFileInfo(path).absolutePath());
  QString error;
  const bool pdf = QFileInfo(path).suffix().compare(QLatin1String("pdf"), Qt::CaseInsensitive) == 0;
  const bool ok = pdf ? plots_->exportPdf(path, &error) : plots_->exportPng(path, &error);
  if (!ok) {
    QMessageBox::warning(this, tr("Cannot export the plots"), error);
    return;
  }
  log(tr("Plots written to %1").arg(path));
  statusBar()->showMessage(tr("Plots written to %1").arg(path), 5000);
}

void MainWindow::exportReport() {
  const QString start = settings_->value(QStringLiteral("files/reportDir"), QDir::homePath()).toString();
  const QString dir = QFileDialog::getExistingDirectory(this, tr("Folder for the report"), start);
  if (dir.isEmpty()) return;
  settings_->setValue(QStringLiteral("files/reportDir"), dir);
  connect(
      this, &MainWindow::reportWritten, this,
      [this](const QString& html, const QString& error) {
        if (!error.isEmpty()) {
          QMessageBox::warning(this, tr("Cannot write the report"), error);
        } else if (!qEnvironmentVariableIsSet("SPACEARM_NO_OPEN")) {
          QDesktopServices::openUrl(QUrl::fromLocalFile(html));
        }
      },
      Qt::SingleShotConnection);
  writeReportTo(dir);
}

bool MainWindow::writeReportTo(const QString& dir) {
  if (report_busy_) return false;
  // The latest runs if they are of the current scenario, else a fresh run of it.
  const Scenario s = doc_->scenario();
  const std::string now = scenarioToJson(s);
  std::vector<std::pair<std::string, std::shared_ptr<const Simulation>>> runs;
  const RunResult& first = last_results_[0];
  if (first.simulation && !lanes_[0]->isActive() && scenarioToJson(first.simulation->scenario()) == now) {
    runs.emplace_back(lanes_[0]->label().toStdString(), first.simulation);
    const RunResult& second = last_results_[1];
    if (last_was_compare_ && second.simulation && !lanes_[1]->isActive())
      runs.emplace_back(lanes_[1]->label().toStdString(), second.simulation);
  }
  const std::string label = controllerLabel(s).toStdString();
  report_busy_ = true;
  export_report_->setEnabled(false);
  statusBar()->showMessage(tr("Writing the report\u2026"));
  log(runs.empty() ? tr("Report: running the scenario, then writing to %1").arg(dir)
                   : tr("Report: writing %1 run(s) to %2").arg(runs.size()).arg(dir));
  auto* watcher = new QFutureWatcher<QString>(this);
  connect(watcher, &QFutureWatcher<QString>::finished, this, [this, watcher, dir] {
    const QString error = watcher->result();
    watcher->deleteLater();
    report_busy_ = false;
    export_report_->setEnabled(true);
    const QString html = QDir(dir).filePath(QStringLiteral("report.html"));
    if (!error.isEmpty()) {
      log(tr("Report failed: %1").arg(error), true);
      statusBar()->showMessage(tr("Report failed: %1").arg(error), 8000);
    } else {
      log(tr("Report written: %1").arg(html));
      statusBar()->showMessage(tr("Report written: %1").arg(html), 8000);
    }
    Q_EMIT reportWritten(html, error);
  });
  // Off the GUI thread: the report renders snapshots and may have to simulate.
  watcher->setFuture(QtConcurrent::run([s, runs, label, dir]() -> QString {
    try {
      std::vector<std::shared_ptr<const Simulation>> keep;
      std::vector<render::ReportRun> rr;
      if (runs.empty()) {
        auto sim = std::make_shared<Simulation>(s);
        sim->run();
        keep.push_back(sim);
        rr.push_back({label, sim.get()});
      } else {
        for (const auto& [name, sim] : runs) {
          keep.push_back(sim);
          rr.push_back({name, sim.get()});
        }
      }
      render::writeReport(dir.toStdString(), s, rr);
      return {};
    } catch (const std::exception& e) {
      return QString::fromStdString(e.what());
    }
  }));
  return true;
}

}  // namespace spacearm::ui
