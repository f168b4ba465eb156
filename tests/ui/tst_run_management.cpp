// The runs as an engineer manages them: any recorded signal plotted against time (the
// picker lists exactly the columns of timeseries.csv), its layouts kept in the settings;
// runs renamed, hidden and pinned as a baseline that stays on the plots, with what a run
// changed from it; stale results marked after an edit; figures to three significant digits.

#include <qcustomplot.h>

#include <QHeaderView>
#include <QLabel>
#include <QTableWidget>
#include <QTreeWidget>
#include <QUndoStack>
#include <spacearm/parameters.hpp>
#include <spacearm/ui/metrics_table.hpp>
#include <spacearm/ui/plot_panel.hpp>
#include <spacearm/ui/scene_view.hpp>
#include <spacearm/ui/signal_panel.hpp>
#include <sstream>

#include <spacearm/ui/theme.hpp>

#include "ui_test_support.hpp"

using namespace spacearm;
using namespace spacearm::ui;

namespace {

/// The column names of the run's timeseries.csv (its header line).
QStringList timeseriesColumns(const SimulationResult& run) {
  std::istringstream csv(timeseriesCsv(run));
  std::string header;
  std::getline(csv, header);
  return QString::fromStdString(header).split(QLatin1Char(','));
}

void runAndWait(test::Fixture& f) {
  QSignalSpy finished(&f.w(), &MainWindow::runsFinished);
  f.w().run();
  QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 60000);
}

}  // namespace

class TestRunManagement : public QObject {
  Q_OBJECT
 private Q_SLOTS:
  void theSignalPickerListsEveryRecordedColumnAndPlotsThePickedOnes() {
    test::Fixture f(true);
    f.doc().reset(test::shortScenario("msac", 2.0));
    runAndWait(f);
    const RunResult& run = f.w().lastResult(0);
    QVERIFY(run.simulation);
    SignalPanel* sp = f.w().signalPanel();
    // Every column the file holds is a signal, and nothing else is.
    QStringList columns = timeseriesColumns(*run.simulation);
    QCOMPARE(columns.takeFirst(), QStringLiteral("t"));
    QCOMPARE(sp->availableSignals(), columns);
    QVERIFY(columns.contains(QStringLiteral("kp_norm")));  // MSAC's adaptive gain
    // Two signals of two units: two strips, one graph each, every sample on it.
    sp->setPickedSignals({QStringLiteral("q1"), QStringLiteral("kp_norm")});
    f.w().showSignals();
    QCOMPARE(sp->graphCount(0), 2);
    QCOMPARE(sp->plot()->axisRectCount(), 2);
    const std::vector<Sample>& samples = run.simulation->samples();
    QCPGraph* gain = nullptr;
    for (int i = 0; i < sp->plot()->graphCount(); ++i)
      if (sp->plot()->graph(i)->name().contains(QStringLiteral("kp_norm"))) gain = sp->plot()->graph(i);
    QVERIFY(gain);
    QCOMPARE(gain->dataCount(), int(samples.size()));
    const size_t k = samples.size() / 2;
    QCOMPARE((gain->data()->constBegin() + int(k))->value, samples[k].extras.at(0));
    // The tree ticks what is picked; unticking there removes the graph.
    QTreeWidgetItem* q1 = nullptr;
    for (QTreeWidgetItemIterator it(sp->picker()); *it; ++it)
      if ((*it)->data(0, Qt::UserRole).toString() == QLatin1String("q1")) q1 = *it;
    QVERIFY(q1);
    QCOMPARE(q1->checkState(0), Qt::Checked);
    q1->setCheckState(0, Qt::Unchecked);
    QCOMPARE(sp->pickedSignals(), QStringList{QStringLiteral("kp_norm")});
    QCOMPARE(sp->graphCount(0), 1);
    // One time cursor: set on the live plots, the signals read out the sample's value there.
    f.w().plots()->setCursorTime(samples[k].t);
    Q_EMIT f.w().plots()->cursorMoved(samples[k].t);
    QVERIFY2(sp->cursorReadout().contains(QString::number(samples[k].extras.at(0), 'g', 4)), qPrintable(sp->cursorReadout()));
    // One time span: zooming the torque plot zooms the signals' strips too, announced once
    // by the plot that was zoomed and not echoed back by the ones that followed.
    QSignalSpy plots_span(f.w().plots(), &PlotPanel::timeRangeChanged);
    QSignalSpy signals_span(sp, &SignalPanel::timeRangeChanged);
    f.w().plots()->torquePlot()->xAxis->setRange(0.5, 1.25);
    QCOMPARE(sp->plot()->axisRect(0)->axis(QCPAxis::atBottom)->range().lower, 0.5);
    QCOMPARE(sp->plot()->axisRect(0)->axis(QCPAxis::atBottom)->range().upper, 1.25);
    QCOMPARE(f.w().plots()->errorPlot()->xAxis->range().upper, 1.25);
    QCOMPARE(plots_span.count(), 1);
    QCOMPARE(signals_span.count(), 0);
    // And the other way: a signal strip zoomed moves the live plots, once.
    sp->plot()->axisRect(0)->axis(QCPAxis::atBottom)->setRange(0.25, 1.0);
    QCOMPARE(f.w().plots()->timingPlot()->xAxis->range().lower, 0.25);
    QCOMPARE(signals_span.count(), 1);
    QCOMPARE(plots_span.count(), 1);
  }

  void signalLayoutsAreKeptInTheUsersSettings() {
    test::Fixture f;
    SignalPanel* sp = f.w().signalPanel();
    sp->setPickedSignals({QStringLiteral("px"), QStringLiteral("py"), QStringLiteral("Lz")});
    sp->saveLayout(QStringLiteral("Momentum"));
    sp->setPickedSignals({QStringLiteral("u1")});
    // A new window on the same settings: the set in use, and the saved layout.
    MainWindow again(f.settings.get());
    QCOMPARE(again.signalPanel()->pickedSignals(), QStringList{QStringLiteral("u1")});
    QCOMPARE(again.signalPanel()->layoutNames(), QStringList{QStringLiteral("Momentum")});
    again.signalPanel()->applyLayout(QStringLiteral("Momentum"));
    QCOMPARE(again.signalPanel()->pickedSignals(),
             (QStringList{QStringLiteral("px"), QStringLiteral("py"), QStringLiteral("Lz")}));
  }

  void aRunIsRenamedHiddenAndPinnedAsTheBaselineThatStaysOnThePlots() {
    test::Fixture f(true);
    const Scenario opened = test::shortScenario("msac", 1.5);
    f.doc().reset(opened);
    runAndWait(f);
    MetricsTable* table = f.w().metrics();
    PlotPanel* plots = f.w().plots();
    const int steps = int(f.w().lastResult(0).simulation->samples().size());
    const Metrics first = f.w().lastResult(0).metrics;

    // Rename: the legends and the scene's label follow.
    table->renameRun(0, QStringLiteral("stock gains"));
    QCOMPARE(table->runName(0), QStringLiteral("stock gains"));
    QCOMPARE(plots->laneLabel(0), QStringLiteral("stock gains"));
    QVERIFY(plots->torquePlot()->graph(0)->name().startsWith(QStringLiteral("stock gains")));

    // Pin it: it is drawn in the baseline lane with every sample, and stays after a new run.
    QVERIFY(table->pinBaseline(0));
    QCOMPARE(table->baselineRow(), 0);
    QVERIFY(plots->hasRun(PlotPanel::kBaselineLane));
    QCOMPARE(plots->pointCount(PlotPanel::kBaselineLane), steps);
    Scenario edited = opened;
    edited.controller.msac.gains.kd0 = 55;
    QVERIFY(f.doc().apply(edited, QStringLiteral("test edit")));
    runAndWait(f);
    QVERIFY(plots->hasRun(PlotPanel::kBaselineLane));
    QCOMPARE(plots->pointCount(PlotPanel::kBaselineLane), steps);
    QCOMPARE(table->baselineRow(), 1);  // the new run is on top
    QVERIFY(plots->laneLabel(PlotPanel::kBaselineLane).startsWith(QStringLiteral("stock gains")));

    // What the new run changed from the baseline: the parameter, then the metrics.
    const auto diffs = table->differencesFromBaseline(0);
    QVERIFY(!diffs.empty());
    QCOMPARE(diffs.front().what, QStringLiteral("K_d0"));
    QCOMPARE(diffs.front().baseline, QStringLiteral("40"));
    QCOMPARE(diffs.front().run, QStringLiteral("55"));
    // Each figure coloured by whether it is better than the baseline's: the rms error.
    const double rel = (f.w().lastResult(0).metrics.rms_error_m - first.rms_error_m) / first.rms_error_m;
    const QColor colour = table->table()->item(0, 0)->foreground().color();
    QCOMPARE(colour, std::abs(rel) < 0.01 ? theme::text() : rel < 0 ? theme::better() : theme::worse());
    QVERIFY2(table->table()->item(0, 0)->toolTip().contains(QStringLiteral("Baseline")),
             qPrintable(table->table()->item(0, 0)->toolTip()));

    // Hide the new run: every series of its lane goes, and its trace in the scene.
    QVERIFY(table->setRunHidden(0, true));
    QVERIFY(!plots->laneVisible(0));
    for (int i = 0; i < plots->torquePlot()->graphCount(); ++i) {
      const QCPGraph* g = plots->torquePlot()->graph(i);
      if (g->name().startsWith(plots->laneLabel(0))) QVERIFY(!g->visible());
    }
    QVERIFY(table->table()->verticalHeaderItem(0)->text().contains(QStringLiteral("hidden")));
    QVERIFY(f.w().scene()->trace(0).empty());
    QVERIFY(table->setRunHidden(0, false));
    QVERIFY(plots->laneVisible(0));
    QVERIFY(!f.w().scene()->trace(0).empty());
    // The baseline can be hidden too, and unpinned.
    QVERIFY(table->setRunHidden(1, true));
    QVERIFY(!plots->laneVisible(PlotPanel::kBaselineLane));
    table->unpinBaseline();
    QVERIFY(!plots->hasRun(PlotPanel::kBaselineLane));
    QCOMPARE(table->baselineRow(), -1);
    QVERIFY(table->differencesFromBaseline(0).empty());
  }

  void anEditAfterARunMarksTheResultsStaleUntilTheNextRun() {
    test::Fixture f(true);
    const Scenario opened = test::shortScenario("msac", 1.0);
    f.doc().reset(opened);
    QLabel* stale = f.w().staleNote();
    QVERIFY(stale->isHidden());
    runAndWait(f);
    QVERIFY(stale->isHidden());
    Scenario edited = opened;
    edited.controller.msac.gains.kd0 = 55;
    QVERIFY(f.doc().apply(edited, QStringLiteral("test edit")));
    QVERIFY(stale->isVisible());
    QVERIFY2(stale->text().contains(QStringLiteral("kd0 55")), qPrintable(stale->text()));
    // Undone back to what ran, the results are current again.
    f.doc().undoStack()->undo();
    QVERIFY(stale->isHidden());
    f.doc().undoStack()->redo();
    QVERIFY(stale->isVisible());
    runAndWait(f);
    QVERIFY(stale->isHidden());
    // An edit made while a run is on marks its results once it ends.
    QSignalSpy finished(&f.w(), &MainWindow::runsFinished);
    f.w().run();
    QVERIFY(f.doc().apply(opened, QStringLiteral("during the run")));
    QVERIFY(stale->isHidden());
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 60000);
    QVERIFY(stale->isVisible());
    runAndWait(f);
    // Reset takes the runs off the screen: nothing is stale then.
    QVERIFY(f.doc().apply(edited, QStringLiteral("again")));
    QVERIFY(stale->isVisible());
    f.w().reset();
    QVERIFY(stale->isHidden());
  }

  void noLegendEntryIsCutAt1280x800() {
    if (!test::hasController("nmpc")) QSKIP("the NMPC controller is not available in this build");
    test::Fixture f(true);
    f.w().resize(1280, 800);
    Scenario s = test::shortScenario("nmpc", 1.0);
    f.doc().reset(s);
    f.w().setCompareWith(QStringLiteral("msac:dynamic_inverse"));
    QSignalSpy finished(&f.w(), &MainWindow::runsFinished);
    f.w().compare();
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 60000);
    // The path plot's legend gains "… predicted (horizon)" with the first NMPC samples.
    for (QCustomPlot* plot : {f.w().plots()->pathPlot(), f.w().plots()->torquePlot()}) {
      plot->replot();
      QCPLegend* legend = plot->legend;
      QVERIFY(legend->itemCount() >= 3);
      for (int i = 0; i < legend->itemCount(); ++i) {
        const QCPAbstractLegendItem* item = legend->item(i);
        QVERIFY2(item->outerRect().width() >= item->minimumOuterSizeHint().width() &&
                     item->outerRect().right() <= plot->width(),
                 qPrintable(QStringLiteral("%1: item %2 is %3 px wide, needs %4, ends at %5 of %6")
                                .arg(plot->objectName())
                                .arg(i)
                                .arg(item->outerRect().width())
                                .arg(item->minimumOuterSizeHint().width())
                                .arg(item->outerRect().right())
                                .arg(plot->width())));
      }
    }
  }

  void theSceneKeepsItsTraceThinnedAndItsNewestPoint() {
    SceneView scene;
    std::vector<Vector2d> along;  // 15 mm in steps of 0.15 mm, in three batches
    for (int i = 0; i <= 100; ++i) along.emplace_back(1.0 + 1.5e-4 * i, 0.2);
    scene.appendTrace(0, {along.begin(), along.begin() + 33});
    scene.appendTrace(0, {along.begin() + 33, along.begin() + 70});
    scene.appendTrace(0, {along.begin() + 70, along.end()});
    const std::vector<Vector2d>& trace = scene.trace(0);
    QCOMPARE(trace.front(), along.front());
    QCOMPARE(trace.back(), along.back());
    for (size_t i = 1; i + 1 < trace.size(); ++i) QVERIFY((trace[i] - trace[i - 1]).norm() >= 4e-4 - 1e-12);
    QCOMPARE(int(trace.size()), 35);  // every third point kept (0.45 mm apart), and the newest
  }

  void noFigureIsCutShortInANarrowTable() {
    MetricsTable table;
    Metrics m;
    m.rms_error_m = 0.0436;
    m.max_abs_torque_Nm = Eigen::Vector2d(22.4, 9.13);
    m.linear_momentum_drift = 4.06e-10;
    m.angular_momentum_drift = 3.64e-13;
    m.com_drift_m = 4.12e-12;
    m.effort = 11242.5;
    table.addRun(QStringLiteral("MSAC J_Dyn\u207b\u00b9"), m, Qt::white);
    table.addRun(QStringLiteral("NMPC RTI"), m, Qt::white);
    QTableWidget* t = table.table();
    const QFontMetrics fm(t->font());
    for (const int width : {900, 2600}) {
      table.resize(width, 300);
      table.show();
      QVERIFY(QTest::qWaitForWindowExposed(&table));
      QCoreApplication::processEvents();
      for (int c = 0; c < t->columnCount(); ++c)
        for (int r = 0; r < t->rowCount(); ++r)
          QVERIFY2(fm.horizontalAdvance(t->item(r, c)->text()) < t->columnWidth(c),
                   qPrintable(QStringLiteral("width %1: \"%2\" in %3 px").arg(width).arg(t->item(r, c)->text()).arg(t->columnWidth(c))));
    }
    // Wide enough, the columns share the whole width.
    QCOMPARE(t->horizontalHeader()->sectionResizeMode(0), QHeaderView::Stretch);
    // In a larger font every text is measured again: narrow, nothing is cut either.
    QFont larger = table.font();
    larger.setPointSizeF(larger.pointSizeF() * 1.6);
    table.setFont(larger);
    table.resize(900, 300);
    QCoreApplication::processEvents();
    const QFontMetrics fm_larger(t->font());
    for (int c = 0; c < t->columnCount(); ++c)
      for (int r = 0; r < t->rowCount(); ++r)
        QVERIFY2(fm_larger.horizontalAdvance(t->item(r, c)->text()) < t->columnWidth(c),
                 qPrintable(QStringLiteral("\"%1\" in %2 px").arg(t->item(r, c)->text()).arg(t->columnWidth(c))));
  }

  void aRunPushedOutOfTheTableIsFreedAfterTheRunsNotAsTheNextStarts() {
    // Freeing a long run's samples takes milliseconds: not in the pass that starts a run.
    MetricsTable table;
    Metrics m;
    m.steps = 440;
    std::weak_ptr<const SimulationResult> oldest;
    for (int i = 0; i < MetricsTable::kMaxRuns; ++i) {
      auto result = std::make_shared<const SimulationResult>();
      if (i == 0) oldest = result;
      table.beginRun(0, QStringLiteral("run %1").arg(i), Qt::white, 0.05);
      table.finishRun(0, m, QString(), std::move(result));
    }
    QCoreApplication::processEvents();
    QCOMPARE(table.table()->rowCount(), MetricsTable::kMaxRuns);
    QVERIFY(!oldest.expired());
    table.beginRun(0, QStringLiteral("the next"), Qt::white, 0.05);
    QCOMPARE(table.table()->rowCount(), MetricsTable::kMaxRuns);  // the oldest row went
    QCoreApplication::processEvents();
    QVERIFY2(!oldest.expired(), "kept while a run is live");
    table.finishRun(0, m);
    QVERIFY2(!oldest.expired(), "not in the pass that shows the run's end either");
    QTRY_VERIFY(oldest.expired());
  }

  void everyFigureHasThreeSignificantDigits() {
    MetricsTable table;
    Metrics m;
    m.rms_error_m = 0.0123456;      // 12.3456 mm
    m.max_error_m = 0.00098765;     // 0.98765 mm
    m.max_abs_torque_Nm = Eigen::Vector2d(4.04567, 123.456);
    m.effort = 12345.6;             // whole numbers from 1000 on are given in full
    m.max_torque_rate = 99.96;      // rounds up into a new digit
    m.base_drift_attitude = 2.5e-7;  // 2.5e-4 mrad
    m.steps = 440;
    table.addRun(QStringLiteral("r"), m, Qt::white);
    QTableWidget* t = table.table();
    QCOMPARE(t->item(0, 0)->text(), QStringLiteral("12.3"));
    QCOMPARE(t->item(0, 1)->text(), QStringLiteral("0.988"));
    QCOMPARE(t->item(0, 2)->text(), QStringLiteral("4.05"));
    QCOMPARE(t->item(0, 3)->text(), QStringLiteral("123"));
    QCOMPARE(t->item(0, 4)->text(), QStringLiteral("12346"));
    QCOMPARE(t->item(0, 5)->text(), QStringLiteral("100"));
    QCOMPARE(t->item(0, 7)->text(), QStringLiteral("2.50e-04"));
    QCOMPARE(t->item(0, t->columnCount() - 2)->text(), QStringLiteral("440"));
  }
};

QTEST_MAIN(TestRunManagement)
#include "tst_run_management.moc"
