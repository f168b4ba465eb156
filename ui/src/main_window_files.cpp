// The studio's files: new, open, save, recent files, and the exports of plots and reports.
#include <QAction>
#include <QCloseEvent>
#include <QDesktopServices>
#include <QDir>
#include <QFileDialog>
#include <QFileInfo>
#include <QFutureWatcher>
#include <QLabel>
#include <QMenu>
#include <QMessageBox>
#include <QSettings>
#include <QStandardPaths>
#include <QStatusBar>
#include <QUndoStack>
#include <QUrl>
#include <QtConcurrent/QtConcurrentRun>
#include <spacearm/ui/main_window.hpp>
#include <spacearm/ui/designer_canvas.hpp>
#include <spacearm/ui/events_panel.hpp>
#include <spacearm/ui/metrics_table.hpp>
#include <spacearm/ui/parameter_editor.hpp>
#include <spacearm/ui/plot_panel.hpp>
#include <spacearm/ui/scenario_document.hpp>
#include <spacearm/ui/scene_view.hpp>
#include <spacearm/ui/study_panel.hpp>
#include <spacearm/ui/theme.hpp>
#include <spacearm/ui/trajectory_designer.hpp>

#include <spacearm/render/report.hpp>

namespace spacearm::ui {

namespace {
constexpr int kMaxRecent = 8;
}  // namespace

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
  std::vector<std::pair<std::string, std::shared_ptr<const SimulationResult>>> runs;
  // A spatial run keeps its samples, not its simulation: the report runs the scenarios
  // again (a run is the same to the bit each time), the compared one with it.
  std::vector<std::pair<std::string, Scenario>> spatial_runs;
  const std::string label = controllerLabel(s).toStdString();
  if (s.spatial) {
    const bool ran_this =
        !lanes_[0]->isActive() && last_results_[0].spatial_samples && scenarioToJson(lanes_[0]->scenario()) == now;
    spatial_runs.emplace_back(ran_this ? lanes_[0]->label().toStdString() : label, s);
    if (ran_this && last_was_compare_ && last_results_[1].spatial_samples && !lanes_[1]->isActive())
      spatial_runs.emplace_back(lanes_[1]->label().toStdString(), lanes_[1]->scenario());
  }
  const RunResult& first = last_results_[0];
  if (first.simulation && !lanes_[0]->isActive() && scenarioToJson(first.simulation->scenario()) == now) {
    runs.emplace_back(lanes_[0]->label().toStdString(), first.simulation);
    const RunResult& second = last_results_[1];
    if (last_was_compare_ && second.simulation && !lanes_[1]->isActive())
      runs.emplace_back(lanes_[1]->label().toStdString(), second.simulation);
  }
  report_busy_ = true;
  export_report_->setEnabled(false);
  statusBar()->showMessage(tr("Writing the report\u2026"));
  log(runs.empty() ? tr("Report: running %1 scenario(s), then writing to %2")
                         .arg(std::max<size_t>(1, spatial_runs.size()))
                         .arg(dir)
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
  watcher->setFuture(QtConcurrent::run([s, runs, spatial_runs, label, dir]() -> QString {
    try {
      std::vector<std::shared_ptr<const SimulationResult>> keep;
      std::vector<std::unique_ptr<SpatialSimulation>> spatial;
      std::vector<render::ReportRun> rr;
      if (!spatial_runs.empty()) {
        for (const auto& [name, scenario] : spatial_runs) {
          spatial.push_back(std::make_unique<SpatialSimulation>(scenario));
          spatial.back()->run();
          rr.push_back({name, nullptr, spatial.back().get()});
        }
      } else if (runs.empty()) {
        Simulation sim(s);
        sim.run();
        keep.push_back(std::make_shared<const SimulationResult>(sim.result()));
        rr.push_back({label, keep.back().get()});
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
