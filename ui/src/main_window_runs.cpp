// The studio's runs: one or two lanes (a run, or a comparison), their samples on screen,
// their results, stop, pause and reset.
#include <QAction>
#include <QComboBox>
#include <QLabel>
#include <QProgressBar>
#include <QStatusBar>
#include <QTabWidget>
#include <QTimer>
#include <spacearm/ui/main_window.hpp>
#include <spacearm/ui/designer_canvas.hpp>
#include <spacearm/ui/events_panel.hpp>
#include <spacearm/ui/metrics_table.hpp>
#include <spacearm/ui/parameter_editor.hpp>
#include <spacearm/ui/plot_panel.hpp>
#include <spacearm/ui/signal_panel.hpp>
#include <spacearm/ui/scenario_document.hpp>
#include <spacearm/parameters.hpp>
#include <spacearm/study.hpp>
#include <spacearm/ui/scene_view.hpp>
#include <spacearm/ui/study_panel.hpp>
#include <spacearm/ui/theme.hpp>
#include <spacearm/ui/trajectory_designer.hpp>

#include <algorithm>

namespace spacearm::ui {

namespace {
/// The reference's path, made here to show before the run; a spatial one's in its plane's
/// coordinates and in the world frame.
ReferencePaths quickReferencePaths(const Scenario& s) {
  if (s.reference.type == "planned") return {};  // the worker's planner result arrives with prepared()
  try {
    if (s.spatial) {
      const auto ref = makeSpatialReference(s);
      return {ref->planePath(), ref->path()};
    }
    return {makeReference(s)->path(), {}};
  } catch (const std::exception&) {
    return {};
  }
}
}  // namespace

namespace {

/// A run's name: its controller and what it changed from the opened scenario
/// ("NMPC RTI · horizon 2 s, intervals 40"); its tool tip: every change, one per line
/// ("Horizon T: 1 → 2 s").
RunTitle runTitle(const Scenario& baseline, const Scenario& s) {
  const std::vector<ParameterChange> changes = parameterChanges(baseline, s);
  const std::string summary = changesSummary(changes);
  RunTitle title;
  title.name = summary.empty() ? controllerLabel(s) : controllerLabel(s) + QStringLiteral(" \u00b7 ") + QString::fromStdString(summary);
  QStringList lines;
  for (const ParameterChange& c : changes)
    lines << QStringLiteral("%1: %2 \u2192 %3%4")
                 .arg(QString::fromStdString(c.label), QString::fromStdString(c.from), QString::fromStdString(c.to),
                      c.unit.empty() ? QString() : QStringLiteral(" ") + QString::fromStdString(c.unit));
  title.tooltip = lines.isEmpty() ? QObject::tr("As opened") : QObject::tr("Changed from the opened scenario:\n") + lines.join(QLatin1Char('\n'));
  return title;
}

}  // namespace

void MainWindow::showInstant(double t) {
  // While a run is on, the scene follows it; the cursor only reads the plots.
  const RunResult& r = last_results_[0];
  if (isRunning()) return;
  auto at = [t](const auto& samples) {
    auto it = std::upper_bound(samples.begin(), samples.end(), t, [](double x, const auto& s) { return x < s.t; });
    return it != samples.begin() ? std::prev(it) : it;
  };
  if (r.spatial_samples && !r.spatial_samples->empty()) {
    const auto it = at(*r.spatial_samples);
    scene_->setConfiguration(it->x.q, it->t);
    scene_->setSpatialPredicted(it->predicted_ee);
    return;
  }
  if (!r.simulation || r.simulation->samples().empty()) return;
  const auto it = at(r.simulation->samples());
  scene_->setConfiguration(it->x.q, it->t);
  scene_->setPredicted(it->predicted_ee);
}

void MainWindow::showScene(const Scenario& s, const ReferencePaths& paths, bool with_plots) {
  if (s.spatial)
    scene_->setSpatialScene(s, paths.world);
  else
    scene_->setScene(s, paths.plane);
  if (with_plots) plots_->setScenario(s, paths.plane);
}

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
void MainWindow::showSignals() { tabs_->setCurrentWidget(signals_); }

void MainWindow::connectRunManagement() {
  auto plotLane = [](int lane) { return lane < 0 ? PlotPanel::kBaselineLane : lane; };
  connect(metrics_, &MetricsTable::laneRenamed, this, [this, plotLane](int lane, const QString& name) {
    const QString label = lane < 0 ? tr("%1 (baseline)").arg(name) : name;
    plots_->setLaneLabel(plotLane(lane), label);
    signals_->setLaneLabel(plotLane(lane), label);
    if (lane >= 0) scene_->setLaneLabels(plots_->laneLabel(0), plots_->laneLabel(1));
  });
  connect(metrics_, &MetricsTable::laneHidden, this, [this, plotLane](int lane, bool hidden) {
    plots_->setLaneVisible(plotLane(lane), !hidden);
    signals_->setLaneVisible(plotLane(lane), !hidden);
    if (lane >= 0) scene_->setTraceVisible(lane, !hidden);
  });
  connect(metrics_, &MetricsTable::baselineChanged, this,
          [this](std::shared_ptr<const SimulationResult> run, const QString& name) {
            const int lane = PlotPanel::kBaselineLane;
            if (!run) {
              plots_->clearLane(lane);
              signals_->clearLane(lane);
              log(tr("Baseline unpinned"));
              return;
            }
            const QString label = tr("%1 (baseline)").arg(name);
            const int joints = run->scenario().system.joints();
            plots_->beginRun(lane, label, joints);
            plots_->appendSamples(lane, run->samples());
            signals_->beginRun(lane, label, joints, run->extraNames());
            signals_->appendSamples(lane, run->samples());
            log(tr("Baseline: %1").arg(name));
          });
}

void MainWindow::updateStale() {
  // What the plots show against what is being edited: the whole scenario, so an undo back
  // to what ran clears the note again.
  const int lane = plots_->hasRun(0) && onScreen(0) ? 0 : -1;
  const Scenario& now = doc_->scenario();
  if (lane < 0 || isRunning() || scenarioToJson(lanes_[lane]->scenario()) == scenarioToJson(now)) {
    stale_->hide();
    return;
  }
  const std::string changes = changesSummary(parameterChanges(lanes_[lane]->scenario(), now), 4);
  stale_->setText(tr("The results shown are of the scenario before your edits%1. Run (F5) to see the edited one.")
                      .arg(changes.empty() ? QString() : tr(" (now: %1)").arg(QString::fromStdString(changes))));
  stale_->show();
}

void MainWindow::run() { startLanes(false); }
void MainWindow::compare() { startLanes(true); }

Scenario MainWindow::compareScenario(const Scenario& base) const {
  QString key = compare_with_->currentData().toString();
  auto keyOf = [](const Scenario& s) {
    return s.controller.type == "msac" ? QStringLiteral("msac:") + QString::fromStdString(s.controller.msac.jacobian)
                                       : QString::fromStdString(s.controller.type);
  };
  if (key == keyOf(base))
    key = base.controller.type == "nmpc" ? QStringLiteral("msac:dynamic_inverse") : QStringLiteral("nmpc");
  // As the command line's compare: an NMPC brought in on a redundant arm gets its light torque weight.
  Scenario other = withController(base, parseControllerList(key.toStdString()).front());
  other.name = base.name;
  return other;
}

void MainWindow::prepareLane(int lane, const Scenario& s, const RunTitle& title) {
  const QString& label = title.name;
  plots_->beginRun(lane, label, s.joints());
  if (lane == 0) {
    not_ok_ = 0;
    last_iterations_ = 0;
    last_prep_ms_ = last_feedback_ms_ = 0;
  }
  metrics_->beginRun(lane, label, theme::run(lane), s.simulation.control_period, title.tooltip, &s);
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
  stale_->hide();
  const Scenario s = doc_->scenario();
  plots_->clearAll();
  signals_->clearRuns();
  plots_->setStreaming(true);
  signals_->setStreaming(true);
  signals_->setDuration(s.simulation.duration);
  scene_->clearTraces();
  events_->clear();
  showScene(s, quickReferencePaths(s));
  probe_->restart();
  const RunTitle title0 = runTitle(doc_->baseline(), s);
  if (compare) {
    const Scenario other = compareScenario(s);
    RunTitle title1 = runTitle(doc_->baseline(), other);
    if (title1.name == title0.name) title1.name += tr(" (2)");
    scene_->setLaneLabels(title0.name, title1.name);
    prepareLane(0, s, title0);
    prepareLane(1, other, title1);
    log(tr("Compare: %1 against %2").arg(title0.name, title1.name));
  } else {
    lanes_[1]->stop();
    scene_->setLaneLabels(title0.name, QString());
    prepareLane(0, s, title0);
    log(tr("Run: %1, %2 s").arg(title0.name).arg(s.simulation.duration));
  }
  pause_->setChecked(false);
  if (tabs_->currentWidget() != signals_) showLive();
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
  signals_->clearRuns();
  metrics_->leavePlots();
  scene_->clearTraces();
  scene_->setLaneLabels(QString(), QString());
  banner_->hide();
  stale_->hide();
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
  showScene(s, quickReferencePaths(s),
            !lanes_[0]->isActive() && !lanes_[1]->isActive() && !plots_->hasRun(0) && !plots_->hasRun(1));
}

void MainWindow::onPrepared(int lane, const RunInfo& info) {
  if (lane == 0 && onScreen(0)) {
    // The simulation's own reference (e.g. the planner's) replaces the quick preview.
    showScene(lanes_[0]->scenario(), {info.reference_path, info.reference_world});
  }
  if (onScreen(lane)) {
    const Scenario& s = lanes_[lane]->scenario();
    signals_->beginRun(lane, lanes_[lane]->label(), s.joints(), info.extra_names, s.spatial.has_value());
  }
  for (const auto& w : info.warnings) log(tr("%1: %2").arg(lanes_[lane]->label(), QString::fromStdString(w)), true);
}

void MainWindow::onSamples(int lane, const SampleBatch& batch) {
  if (batch.samples.empty() || !onScreen(lane)) return;
  plots_->appendSamples(lane, batch.samples);
  if (batch.spatial.empty())
    signals_->appendSamples(lane, batch.samples);
  else
    signals_->appendSamples(lane, batch.spatial);
  metrics_->addSamples(lane, batch.samples);
  events_->addSamples(lane, batch.samples);
  if (!batch.spatial.empty()) {
    std::vector<Vector3d> ee;
    ee.reserve(batch.spatial.size());
    for (const SpatialSample& s : batch.spatial) ee.push_back(s.ee);
    scene_->appendSpatialTrace(lane, ee);
  } else {
    std::vector<Vector2d> ee;
    ee.reserve(batch.samples.size());
    for (const Sample& s : batch.samples) ee.push_back(s.ee);
    scene_->appendTrace(lane, ee);
  }
  const Sample& last = batch.samples.back();
  last_t_[lane] = last.t;
  if (lane == 0) {
    scene_->setConfiguration(last.x.q, last.t);
    if (batch.spatial.empty())
      scene_->setPredicted(last.predicted_ee);
    else
      scene_->setSpatialPredicted(batch.spatial.back().predicted_ee);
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
                                                           : QString(),
                        r.simulation);
  else
    metrics_->dropRun(lane);
  last_results_[lane] = r;
  if (!isRunning()) {
    plots_->setStreaming(false);
    signals_->setStreaming(false);
    updateStale();  // edits made while it ran
    probe_->stop();
    if (onScreen(lane)) stall_label_->setText(tr("UI stall max %1 ms").arg(probe_->worstStallMs(), 0, 'f', 1));
    log(tr("Worst event-loop stall during the run: %1 ms").arg(probe_->worstStallMs(), 0, 'f', 1));
    Q_EMIT runsFinished();
  }
  updateActions();
  updateStatus();
}

}  // namespace spacearm::ui
