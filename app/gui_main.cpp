// spacearm: the desktop studio. `spacearm [SCENARIO] [--run | --compare] [--designer]`
#include <QApplication>
#include <QDockWidget>
#include <QCommandLineParser>
#include <QFile>
#include <QSettings>
#include <QTimer>
#include <cstdio>
#include <memory>
#include <spacearm/ui/designer_canvas.hpp>
#include <spacearm/ui/main_window.hpp>
#include <spacearm/ui/scene_view.hpp>
#include <spacearm/ui/metrics_table.hpp>
#include <spacearm/ui/signal_panel.hpp>
#include <spacearm/ui/plot_panel.hpp>
#include <spacearm/ui/parameter_editor.hpp>
#include <spacearm/ui/run_slot.hpp>
#include <spacearm/ui/scenario_document.hpp>
#include <spacearm/ui/study_panel.hpp>
#include <spacearm/ui/theme.hpp>
#include <spacearm/ui/trajectory_designer.hpp>

namespace {

// Writes `path` (empty content) once the window has shown the state asked for, so a script
// can take a screenshot of the real window at a known moment.
void signalReady(const QString& path, int delay_ms) {
  if (path.isEmpty()) return;
  QTimer::singleShot(delay_ms, [path] {
    QFile f(path);
    if (f.open(QIODevice::WriteOnly)) f.write("ready\n");
  });
}

}  // namespace

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  QApplication::setOrganizationName(QStringLiteral("spacearm"));
  QApplication::setApplicationName(QStringLiteral("spacearm"));
  QApplication::setApplicationVersion(QStringLiteral("0.1.0"));
  QApplication::setWindowIcon(QIcon(QStringLiteral(":/icons/spacearm.png")));
  spacearm::ui::theme::apply(app);

  QCommandLineParser cli;
  cli.setApplicationDescription(
      QStringLiteral("Control design studio for a manipulator on a free-floating satellite."));
  cli.addHelpOption();
  cli.addVersionOption();
  cli.addPositionalArgument(QStringLiteral("scenario"), QStringLiteral("Scenario file (default: the paper's square)."),
                            QStringLiteral("[SCENARIO]"));
  QCommandLineOption run_opt(QStringLiteral("run"), QStringLiteral("Start the run at once."));
  QCommandLineOption compare_opt(QStringLiteral("compare"),
                                 QStringLiteral("Run the scenario's controller against another one (see --against)."));
  QCommandLineOption against_opt(QStringLiteral("against"),
                                 QStringLiteral("Controller to compare with: nmpc or msac:<jacobian>."),
                                 QStringLiteral("KEY"));
  QCommandLineOption set_opt(QStringLiteral("set"),
                             QStringLiteral("Override a scenario value, key.path=value (repeatable)."),
                             QStringLiteral("KEY=VALUE"));
  QCommandLineOption designer_opt(QStringLiteral("designer"), QStringLiteral("Open on the trajectory designer."));
  QCommandLineOption speed_opt(QStringLiteral("speed"),
                               QStringLiteral("Simulated time per wall time (0 = as fast as possible)."),
                               QStringLiteral("FACTOR"));
  QCommandLineOption settings_opt(QStringLiteral("settings"), QStringLiteral("Keep settings in this INI file."),
                                  QStringLiteral("FILE"));
  // For scripted screenshots: pause when the run reaches a time, and write a file once the
  // window shows the state asked for.
  QCommandLineOption pause_at_opt(QStringLiteral("pause-at"), QStringLiteral("Pause the run at this time [s]."),
                                  QStringLiteral("SECONDS"));
  QCommandLineOption ready_opt(QStringLiteral("ready-file"),
                               QStringLiteral("Write FILE once the requested state is on screen."),
                               QStringLiteral("FILE"));
  QCommandLineOption size_opt(QStringLiteral("window-size"), QStringLiteral("Window size WxH."), QStringLiteral("WxH"));
  QCommandLineOption zoom_opt(
      QStringLiteral("zoom-reference"),
      QStringLiteral("Designer: zoom onto the reference; a 3-D scene: frame the path after the runs."));
  QCommandLineOption show_param_opt(QStringLiteral("show-parameter"),
                                    QStringLiteral("Scroll the parameter editor to this key path."),
                                    QStringLiteral("KEY"));
  QCommandLineOption study_opt(QStringLiteral("study-grid"),
                               QStringLiteral("Run a study over two keys at once: KEY=V1,V2,...;KEY=V1,V2,..."),
                               QStringLiteral("GRID"));
  QCommandLineOption cursor_opt(QStringLiteral("cursor-at"), QStringLiteral("Put the time cursor here after the runs [s]."),
                                QStringLiteral("SECONDS"));
  QCommandLineOption signals_opt(QStringLiteral("signals"),
                                 QStringLiteral("Open on the Signals tab with these columns picked (comma-separated)."),
                                 QStringLiteral("COLUMNS"));
  QCommandLineOption baseline_opt(
      QStringLiteral("baseline-then"),
      QStringLiteral("Run, pin that run as the baseline, apply these KEY=VALUE edits (';'-separated), run again."),
      QStringLiteral("EDITS"));
  baseline_opt.setFlags(QCommandLineOption::HiddenFromHelp);
  cursor_opt.setFlags(QCommandLineOption::HiddenFromHelp);
  signals_opt.setFlags(QCommandLineOption::HiddenFromHelp);
  study_opt.setFlags(QCommandLineOption::HiddenFromHelp);
  zoom_opt.setFlags(QCommandLineOption::HiddenFromHelp);
  show_param_opt.setFlags(QCommandLineOption::HiddenFromHelp);
  pause_at_opt.setFlags(QCommandLineOption::HiddenFromHelp);
  ready_opt.setFlags(QCommandLineOption::HiddenFromHelp);
  size_opt.setFlags(QCommandLineOption::HiddenFromHelp);
  cli.addOptions({run_opt, compare_opt, against_opt, set_opt, designer_opt, speed_opt, settings_opt, pause_at_opt,
                  ready_opt, size_opt, zoom_opt, show_param_opt, study_opt, cursor_opt, signals_opt, baseline_opt});
  cli.process(app);

  std::unique_ptr<QSettings> settings;
  if (cli.isSet(settings_opt)) settings = std::make_unique<QSettings>(cli.value(settings_opt), QSettings::IniFormat);
  spacearm::ui::MainWindow window(settings.get());

  std::vector<std::string> overrides;
  for (const QString& s : cli.values(set_opt)) overrides.push_back(s.toStdString());
  const QStringList args = cli.positionalArguments();
  QString scenario = args.value(0);
  if (scenario.isEmpty() && !overrides.empty()) {
    QString paper;
    spacearm::ui::defaultScenario(&paper);
    scenario = paper;
  }
  if (!scenario.isEmpty()) {
    QString error;
    if (!window.openOnStartup(scenario, &error, overrides))
      std::fprintf(stderr, "spacearm: %s\n", error.toLocal8Bit().constData());
  }
  if (cli.isSet(against_opt)) window.setCompareWith(cli.value(against_opt));
  if (cli.isSet(speed_opt)) window.setPace(cli.value(speed_opt).toDouble());
  if (cli.isSet(size_opt)) {
    const QStringList wh = cli.value(size_opt).split(QLatin1Char('x'));
    if (wh.size() == 2) window.resize(wh[0].toInt(), wh[1].toInt());
  }
  window.show();
  if (cli.isSet(signals_opt)) {
    window.signalPanel()->setPickedSignals(cli.value(signals_opt).split(QLatin1Char(',')));
    window.showSignals();
  }
  if (cli.isSet(show_param_opt)) {
    // Once the docks have their size, so the field lands where it can be seen.
    const QString key = cli.value(show_param_opt);
    QTimer::singleShot(200, &window, [&window, key] {
      if (!window.editor()->showField(key))
        std::fprintf(stderr, "spacearm: --show-parameter: no field %s\n", key.toLocal8Bit().constData());
    });
  }

  const QString ready = cli.value(ready_opt);
  if (cli.isSet(pause_at_opt)) {
    const double t = cli.value(pause_at_opt).toDouble();
    for (int i = 0; i < 2; ++i) window.lane(i)->setPauseAt(t);
    QObject::connect(&window, &spacearm::ui::MainWindow::runPaused, &window, [ready] { signalReady(ready, 1200); });
  }
  if (cli.isSet(study_opt)) {
    spacearm::ui::StudyPanel* panel = window.study();
    const QStringList axes = cli.value(study_opt).split(QLatin1Char(';'));
    for (int a = 0; a < 2 && a < axes.size(); ++a) {
      const int eq = int(axes[a].indexOf(QLatin1Char('=')));
      panel->setAxis(a, axes[a].left(eq), axes[a].mid(eq + 1));
    }
    if (auto* dock = window.findChild<QDockWidget*>(QStringLiteral("studyDock"))) {
      dock->raise();
      window.resizeDocks({dock}, {340}, Qt::Vertical);  // room for the heat map
    }
    QObject::connect(panel, &spacearm::ui::StudyPanel::finished, &window, [ready] { signalReady(ready, 800); });
    QTimer::singleShot(300, &window, [panel] {
      QString error;
      if (!panel->start(&error)) std::fprintf(stderr, "spacearm: --study-grid: %s\n", error.toLocal8Bit().constData());
    });
  }
  if (cli.isSet(designer_opt)) {
    window.showDesigner();
    if (cli.isSet(zoom_opt)) {
      QTimer::singleShot(600, &window, [&window] { window.designer()->canvas()->fitReference(); });
      QObject::connect(window.designer(), &spacearm::ui::TrajectoryDesigner::planReady, &window,
                       [&window] { window.designer()->canvas()->fitReference(); });
    }
    if (!cli.isSet(run_opt) && !cli.isSet(compare_opt)) {
      if (window.document()->scenario().reference.type == "planned")
        QObject::connect(window.designer(), &spacearm::ui::TrajectoryDesigner::planReady, &window,
                         [ready] { signalReady(ready, 1000); });
      else
        signalReady(ready, 2500);
    }
  }
  if (cli.isSet(run_opt) || cli.isSet(compare_opt)) {
    if (cli.isSet(zoom_opt) && !cli.isSet(designer_opt))
      QObject::connect(&window, &spacearm::ui::MainWindow::runsFinished, &window,
                       [&window] { window.scene()->framePath(); });
    if (cli.isSet(cursor_opt)) {
      const double t = cli.value(cursor_opt).toDouble();
      QObject::connect(&window, &spacearm::ui::MainWindow::runsFinished, &window, [&window, t] {
        window.plots()->setCursorTime(t);
        Q_EMIT window.plots()->cursorMoved(t);
      });
    }
    if (cli.isSet(baseline_opt)) {
      // The first run becomes the baseline; the edited scenario runs against it.
      std::vector<std::string> edits;
      for (const QString& e : cli.value(baseline_opt).split(QLatin1Char(';'), Qt::SkipEmptyParts))
        edits.push_back(e.toStdString());
      auto pinned = std::make_shared<bool>(false);
      QObject::connect(&window, &spacearm::ui::MainWindow::runsFinished, &window, [&window, edits, pinned, ready] {
        if (*pinned) {
          signalReady(ready, 1200);
          return;
        }
        *pinned = true;
        window.metrics()->pinBaseline(0);
        const spacearm::Scenario& now = window.document()->scenario();
        try {
          window.document()->apply(spacearm::parseScenario(spacearm::scenarioToJson(now), now.base_dir, edits),
                                   QStringLiteral("--baseline-then"));
        } catch (const std::exception& e) {
          std::fprintf(stderr, "spacearm: --baseline-then: %s\n", e.what());
        }
        QTimer::singleShot(300, &window, [&window] { window.run(); });
      });
    } else if (!cli.isSet(pause_at_opt)) {
      QObject::connect(&window, &spacearm::ui::MainWindow::runsFinished, &window,
                       [ready] { signalReady(ready, 1200); });
    }
    const bool compare = cli.isSet(compare_opt);
    QTimer::singleShot(300, &window, [&window, compare] { compare ? window.compare() : window.run(); });
  } else if (!cli.isSet(designer_opt)) {
    signalReady(ready, 2000);
  }
  return app.exec();
}
