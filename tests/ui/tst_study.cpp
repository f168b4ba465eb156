// The study panel: a grid over two MSAC gains runs in the background and its heat map
// holds each point's metric as the CLI's sweep computes it; a click on a cell opens that
// point in the live view; a Monte Carlo study's histogram counts every run; a stop ends a
// study early with the rest marked cancelled.
#include <qcustomplot.h>

#include <spacearm/study.hpp>
#include <spacearm/ui/study_panel.hpp>

#include "ui_test_support.hpp"

using namespace spacearm;
using namespace spacearm::ui;

class TestStudy : public QObject {
  Q_OBJECT
 private Q_SLOTS:
  void gridHeatMapHoldsEachPointsMetricAndACellOpensIt() {
    test::Fixture f(true);
    Scenario s = test::shortScenario("msac", 1.0);
    f.doc().reset(s);
    StudyPanel* panel = f.w().study();
    panel->setJobs(2);
    panel->setMode(StudyPanel::Mode::Grid);
    panel->setAxis(0, QStringLiteral("controller.gains.kp0"), QStringLiteral("200,400,800"));
    panel->setAxis(1, QStringLiteral("controller.gains.kd0"), QStringLiteral("20,40"));
    panel->setMetric(QStringLiteral("rms_error_mm"));
    QSignalSpy finished(panel, &StudyPanel::finished);
    QString error;
    QVERIFY2(panel->start(&error), qPrintable(error));
    QVERIFY(panel->isRunning());
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 120000);
    QCOMPARE(int(panel->rows().size()), 6);
    // Each cell is the metric of that point run on its own (the same core run).
    const double kp[] = {200, 400, 800}, kd[] = {20, 40};
    for (int iy = 0; iy < 2; ++iy)
      for (int ix = 0; ix < 3; ++ix) {
        Scenario p = s;
        p.controller.msac.gains.kp0 = kp[ix];
        p.controller.msac.gains.kd0 = kd[iy];
        Simulation sim(p);
        sim.run();
        const double expected = sim.metrics().rms_error_m * 1e3;
        QCOMPARE(panel->cellValue(ix, iy), expected);
      }
    // The heat map's cells are those values.
    auto* map = qobject_cast<QCPColorMap*>(panel->plot()->plottable(0));
    QVERIFY(map);
    QCOMPARE(map->data()->keySize(), 3);
    QCOMPARE(map->data()->valueSize(), 2);
    QCOMPARE(map->data()->cell(2, 1), panel->cellValue(2, 1));
    // A click on a cell opens that point: the scenario takes its gains and runs.
    QSignalSpy opened(panel, &StudyPanel::openRequested);
    QVERIFY(panel->openCell(2, 1));
    QCOMPARE(opened.count(), 1);
    QCOMPARE(f.doc().scenario().controller.msac.gains.kp0, 800.0);
    QCOMPARE(f.doc().scenario().controller.msac.gains.kd0, 40.0);
    QVERIFY(f.w().isRunning());
    f.w().stop();
    QVERIFY(!panel->openCell(3, 0));  // outside the grid
  }

  void badAxesAreRefusedWithAMessage() {
    test::Fixture f(true);
    f.doc().reset(test::shortScenario("msac", 1.0));
    StudyPanel* panel = f.w().study();
    panel->setMode(StudyPanel::Mode::Grid);
    panel->setAxis(0, QStringLiteral("controller.gains.kp0"), QString());
    panel->setAxis(1, QStringLiteral("controller.gains.kd0"), QStringLiteral("20"));
    QString error;
    QVERIFY(!panel->start(&error));
    QVERIFY2(error.contains(QStringLiteral("controller.gains.kp0")), qPrintable(error));
    panel->setAxis(0, QStringLiteral("controller.gains.kd0"), QStringLiteral("10"));
    QVERIFY(!panel->start(&error));
    QVERIFY2(error.contains(QStringLiteral("different")), qPrintable(error));
    // No uncertainty section: no Monte Carlo.
    panel->setMode(StudyPanel::Mode::MonteCarlo);
    QVERIFY(!panel->start(&error));
    QVERIFY2(error.contains(QStringLiteral("uncertainty")), qPrintable(error));
    QVERIFY(!panel->isRunning());
  }

  void monteCarloHistogramCountsEveryRunAndABarOpensOne() {
    test::Fixture f(true);
    Scenario s = loadScenario(SPACEARM_SOURCE_DIR "/resources/scenarios/paper_square_montecarlo.json");
    s.controller.type = "msac";
    s.simulation.duration = 0.5;
    f.doc().reset(s);
    StudyPanel* panel = f.w().study();
    panel->setJobs(2);
    panel->setMode(StudyPanel::Mode::MonteCarlo);
    panel->setMonteCarlo(12, 3);
    panel->setMetric(QStringLiteral("rms_error_mm"));
    QSignalSpy finished(panel, &StudyPanel::finished);
    QVERIFY(panel->start());
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 120000);
    int total = 0, bin = -1;
    for (int b = 0; b < int(panel->binCounts().size()); ++b) {
      total += panel->binCounts()[b];
      if (panel->binCounts()[b] > 0 && bin < 0) bin = b;
    }
    QCOMPARE(total, 12);
    QSignalSpy opened(panel, &StudyPanel::openRequested);
    QVERIFY(panel->openBin(bin));
    QCOMPARE(opened.count(), 1);
    f.w().stop();
    // The opened run is one of the CLI's draws (seed 3): its plant's satellite mass is.
    QVERIFY(f.doc().scenario().plant.has_value());
    const double mass = f.doc().scenario().plant->satellite.mass;
    bool drawn = false;
    for (int r = 0; r < 12; ++r) {
      Scenario run = parseScenario(scenarioToJson(s), s.base_dir, monteCarloDraw(s, 3, r).overrides);
      drawn = drawn || (run.plant && run.plant->satellite.mass == mass);
    }
    QVERIFY(drawn);
  }

  void stopEndsTheStudyWithTheRestCancelled() {
    test::Fixture f(true);
    f.doc().reset(test::shortScenario("msac", 3.0));
    StudyPanel* panel = f.w().study();
    panel->setJobs(1);
    panel->setMode(StudyPanel::Mode::Grid);
    panel->setAxis(0, QStringLiteral("controller.gains.kp0"), QStringLiteral("100,200,300,400,500,600,700,800"));
    panel->setAxis(1, QStringLiteral("controller.gains.kd0"), QStringLiteral("10,20,30,40,50,60,70,80"));
    QSignalSpy finished(panel, &StudyPanel::finished);
    QSignalSpy progressed(panel, &StudyPanel::progressed);
    QVERIFY(panel->start());
    QTRY_VERIFY_WITH_TIMEOUT(progressed.count() >= 1, 60000);
    panel->stop();
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 60000);
    int cancelled = 0, ok = 0;
    for (const StudyRow& r : panel->rows()) {
      cancelled += r.status == "cancelled";
      ok += r.status == "ok";
    }
    QVERIFY(ok >= 1);
    QVERIFY(cancelled > 0);
    QCOMPARE(ok + cancelled, 64);
  }
};

QTEST_MAIN(TestStudy)
#include "tst_study.moc"
