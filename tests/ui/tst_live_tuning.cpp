// Live tuning: an edit re-runs the scenario by itself (after the debounce). With the
// real-time iteration the whole 22 s paper scenario re-runs in a short while; the wall time
// from the edit to the end of the run is printed for the record (never asserted: it
// depends on the machine). The controller-time plot shows the two phases of RTI.
#include <qcustomplot.h>

#include <QElapsedTimer>
#include <QLabel>
#include <spacearm/ui/parameter_editor.hpp>
#include <spacearm/ui/plot_panel.hpp>

#include "ui_test_support.hpp"

using namespace spacearm;
using namespace spacearm::ui;

namespace {

struct LiveRun {
  double edit_to_end_s = -1;   ///< from the committed edit to the end of the run
  double start_to_end_s = -1;  ///< the run itself, from its start
};

/// Commits an edit with live tuning on and waits for the re-run it triggers.
LiveRun editAndWait(test::Fixture& f, const QString& key, const QString& value, int timeout_ms) {
  QSignalSpy finished(&f.w(), &MainWindow::runsFinished);
  QElapsedTimer clock;
  qint64 started_ms = -1;
  auto conn = QObject::connect(f.w().lane(0), &RunSlot::stateChanged, &f.w(), [&](RunSlot::State st) {
    if (st == RunSlot::State::Running && started_ms < 0) started_ms = clock.elapsed();
  });
  clock.start();
  LiveRun r;
  if (!f.w().editor()->commit(key, value)) return r;
  if (finished.wait(timeout_ms)) {
    r.edit_to_end_s = clock.elapsed() / 1000.0;
    if (started_ms >= 0) r.start_to_end_s = (clock.elapsed() - started_ms) / 1000.0;
  }
  QObject::disconnect(conn);
  return r;
}

QStringList legendNames(QCustomPlot* plot) {
  QStringList names;
  for (int i = 0; i < plot->legend->itemCount(); ++i)
    if (auto* item = qobject_cast<QCPPlottableLegendItem*>(plot->legend->item(i))) names << item->plottable()->name();
  return names;
}

}  // namespace

class TestLiveTuning : public QObject {
  Q_OBJECT
 private Q_SLOTS:
  void rtiReRunsThePaperScenarioAfterAnEdit() {
    if (!test::hasController("nmpc")) QSKIP("the NMPC controller is not available in this build");
    test::Fixture f(true);
    QVERIFY(f.w().openFile(test::paperPath()));
    f.w().setPace(0.0);  // as fast as the controller allows
    f.w().setLiveTuning(true);

    // The shipped scenario already runs the real-time iteration: choose another method
    // first (live tuning off), then choosing RTI is itself an edit that re-runs the scenario
    // with no Run pressed.
    f.w().setLiveTuning(false);
    QVERIFY(f.w().editor()->commit(QStringLiteral("controller.solver.method"), QStringLiteral("sqp")));
    f.w().setLiveTuning(true);
    const LiveRun first = editAndWait(f, QStringLiteral("controller.solver.method"), QStringLiteral("rti"), 300000);
    QVERIFY2(first.edit_to_end_s > 0, "the edit started a run that finished");
    RunSlot* lane = f.w().lane(0);
    QCOMPARE(lane->scenario().controller.nmpc.solver.method, std::string("rti"));
    QCOMPARE(lane->scenario().simulation.duration, 22.0);
    QCOMPARE(lane->doneSteps(), lane->totalSteps());
    QCOMPARE(f.w().plots()->pointCount(0), lane->totalSteps());

    // A second edit (a weight) re-runs again, with RTI.
    const LiveRun second =
        editAndWait(f, QStringLiteral("controller.weights.ee_position.x"), QStringLiteral("12"), 300000);
    QVERIFY2(second.edit_to_end_s > 0, "the second edit started a run that finished");
    QCOMPARE(lane->scenario().controller.nmpc.weights.ee_position.x(), 12.0);
    QCOMPARE(lane->doneSteps(), lane->totalSteps());
    qInfo("live re-run, RTI, paper scenario (22 s, %d control instants): edit to end %.2f s (run %.2f s); "
          "second edit %.2f s (run %.2f s)",
          lane->totalSteps(), first.edit_to_end_s, first.start_to_end_s, second.edit_to_end_s,
          second.start_to_end_s);

    // The controller-time plot: the total and RTI's two phases, named in its legend.
    PlotPanel* p = f.w().plots();
    QVERIFY(p->phasePointCount(0) > lane->totalSteps() / 2);
    QVERIFY(p->timingPlot()->legend->visible());
    const QStringList names = legendNames(p->timingPlot());
    QVERIFY2(names.contains(p->laneLabel(0) + QStringLiteral(" total")), qPrintable(names.join(QLatin1Char('|'))));
    QVERIFY2(names.contains(p->laneLabel(0) + QStringLiteral(" preparation")),
             qPrintable(names.join(QLatin1Char('|'))));
    QVERIFY2(names.contains(p->laneLabel(0) + QStringLiteral(" feedback")), qPrintable(names.join(QLatin1Char('|'))));
    // The status bar names the method and the budget of the run.
    auto* solver = f.w().findChild<QLabel*>(QStringLiteral("solverLabel"));
    QVERIFY(solver && solver->text().contains(QStringLiteral("RTI")));
    QVERIFY(solver->text().contains(QStringLiteral("budget: iterations")));

    // For comparison: the same re-run with Ipopt (no phases reported, no phase curves).
    const LiveRun ipopt = editAndWait(f, QStringLiteral("controller.solver.method"), QStringLiteral("ipopt"), 540000);
    QVERIFY2(ipopt.edit_to_end_s > 0, "the Ipopt re-run finished");
    qInfo("live re-run, Ipopt, paper scenario: edit to end %.2f s (run %.2f s)", ipopt.edit_to_end_s,
          ipopt.start_to_end_s);
    QCOMPARE(p->phasePointCount(0), 0);
    QVERIFY(!legendNames(p->timingPlot()).contains(p->laneLabel(0) + QStringLiteral(" preparation")));
  }

  void liveTuningOffDoesNotReRun() {
    test::Fixture f(true);
    f.doc().reset(test::shortScenario("msac", 1.0));
    f.w().setLiveTuning(false);
    QVERIFY(f.w().editor()->commit(QStringLiteral("controller.gains.kp0"), QStringLiteral("300")));
    QTest::qWait(1000);  // longer than the debounce
    QVERIFY(!f.w().isRunning());
    QCOMPARE(f.w().plots()->seriesCount(), 0);
  }
};

QTEST_MAIN(TestLiveTuning)
#include "tst_live_tuning.moc"
