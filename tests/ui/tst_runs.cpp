// Runs on the worker thread: the plots receive data and the run finishes; a stop in the
// middle returns promptly and a new run starts clean; repeated start/stop leaks no threads;
// Reset clears the run's status; a failure's banner goes when the scenario changes; after a run the
// time cursor reads out every time plot and shows the arm at its instant; a run is named
// for what it changed.

#include <qcustomplot.h>

#include <QElapsedTimer>
#include <QLabel>
#include <QProgressBar>
#include <QRandomGenerator>
#include <QStatusBar>
#include <QUndoStack>
#include <spacearm/ui/metrics_table.hpp>
#include <spacearm/ui/parameter_editor.hpp>
#include <spacearm/ui/plot_panel.hpp>
#include <spacearm/ui/run_slot.hpp>
#include <spacearm/ui/scene_view.hpp>
#include <spacearm/ui/signal_panel.hpp>
#include <spacearm/ui/simulation_worker.hpp>
#include <spacearm/ui/trajectory_designer.hpp>
#include <spacearm/ui/types.hpp>

#include <QDockWidget>
#include <QTableWidget>
#include <QTreeWidget>
#include <spacearm/ui/events_panel.hpp>
#include "ui_test_support.hpp"

using namespace spacearm;
using namespace spacearm::ui;

class TestRuns : public QObject {
  Q_OBJECT
 private Q_SLOTS:
  void shortRunFillsThePlotsAndFinishes() {
    test::Fixture f(true);
    f.doc().reset(test::shortScenario("msac", 2.0));
    QSignalSpy finished(&f.w(), &MainWindow::runsFinished);
    f.w().run();
    QVERIFY(f.w().isRunning());
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 60000);
    QVERIFY(!f.w().isRunning());
    RunSlot* lane = f.w().lane(0);
    QVERIFY(lane->totalSteps() > 0);
    QCOMPARE(lane->doneSteps(), lane->totalSteps());
    QCOMPARE(f.w().plots()->pointCount(0), lane->totalSteps());
    QCOMPARE(f.w().plots()->seriesCount(), 1);
    QVERIFY(f.w().plots()->torquePlot()->graphCount() >= 2);
    QVERIFY(f.w().plots()->torquePlot()->graph(0)->dataCount() == lane->totalSteps());
    QCOMPARE(f.w().metrics()->runCount(), 1);
    // The scene view shows the run's last frame (drawn by the shared renderer when built).
    QTRY_VERIFY_WITH_TIMEOUT(!f.w().scene()->frame().isNull(), 10000);
    qInfo("scene view: %s, last frame %.1f ms", f.w().scene()->usesRenderer() ? "OSMesa renderer" : "QPainter",
          f.w().scene()->lastRenderMs());
  }

  void aSpatialScenarioRunsIn3DAndPlotsItsPathInTheReferencesPlane() {
    test::Fixture f(true);
    const QString path = QFileInfo(test::paperPath()).dir().filePath(QStringLiteral("spatial_square_msac.json"));
    QString error;
    QVERIFY2(f.w().openFile(path, &error, {"simulation.duration=2"}), qPrintable(error));
    const Scenario s = f.doc().scenario();
    QVERIFY(s.spatial);
    QVERIFY(f.w().scene()->isSpatial());
    QSignalSpy finished(&f.w(), &MainWindow::runsFinished);
    f.w().run();
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 60000);

    // The same run as the command line makes it: the studio's is the same to the bit.
    SpatialSimulation sim(s);
    sim.run();
    const RunResult& r = f.w().lastResult(0);
    QCOMPARE(r.outcome, RunOutcome::Completed);
    QVERIFY(r.spatial_samples && !r.simulation);
    QCOMPARE(r.spatial_samples->size(), sim.samples().size());
    QCOMPARE(r.metrics.rms_error_m, sim.metrics().rms_error_m);
    const SpatialSample& last = sim.samples().back();
    QVERIFY(r.spatial_samples->back().x.q == last.x.q);

    // The scene: the arm at the last instant, its tip's path in the world frame, in 3-D.
    QVERIFY(f.w().scene()->configuration() == last.x.q);
    QVERIFY(!f.w().scene()->spatialTrace(0).empty());
    QVERIFY((f.w().scene()->spatialTrace(0).back() - last.ee).norm() == 0);
    QTRY_VERIFY_WITH_TIMEOUT(!f.w().scene()->frame().isNull(), 10000);

    // The path plot holds the reference's plane coordinates; the error plot the distance in 3-D.
    const auto reference = makeSpatialReference(s);
    const Vector3d in_plane = reference->planeCoordinates(last.ee);
    const QCPCurve* trace = nullptr;
    for (int i = 0; i < f.w().plots()->pathPlot()->plottableCount(); ++i)
      if (auto* c = qobject_cast<QCPCurve*>(f.w().plots()->pathPlot()->plottable(i));
          c && c->name() == f.w().plots()->laneLabel(0))
        trace = c;
    QVERIFY(trace && trace->dataCount() > 1);
    const auto tip = trace->data()->at(trace->dataCount() - 1);
    QCOMPARE(tip->key, in_plane.x());
    QCOMPARE(tip->value, in_plane.y());
    const QCPGraph* error_graph = f.w().plots()->errorPlot()->graph(0);
    const double last_error_mm = (error_graph->data()->end() - 1)->value;
    QVERIFY(std::abs(last_error_mm - 1000.0 * (last.ee - last.ee_ref).norm()) <= 1e-9);
    QVERIFY(std::abs(in_plane.z() - reference->planeCoordinates(last.ee_ref).z()) > 0);  // a 3-D error indeed

    // The signals are a spatial run's columns of timeseries.csv.
    const QStringList signalNames = f.w().signalPanel()->availableSignals();
    for (const char* name : {"qw", "z", "wz", "z_ee", "z_ref", "Lx", "u6"})
      QVERIFY2(signalNames.contains(QLatin1String(name)), name);
    QVERIFY(!signalNames.contains(QStringLiteral("th_s")));

    // The camera: a drag turns it, the wheel brings it closer, a double click frames the path.
    SceneView* scene = f.w().scene();
    const render::OrbitView before = scene->orbitView();
    QTest::mousePress(scene, Qt::LeftButton, Qt::NoModifier, QPoint(100, 100));
    QTest::mouseMove(scene, QPoint(150, 90));
    QTest::mouseRelease(scene, Qt::LeftButton, Qt::NoModifier, QPoint(150, 90));
    QCOMPARE(scene->orbitView().azimuth_deg, before.azimuth_deg - 20.0);
    QCOMPARE(scene->orbitView().elevation_deg, before.elevation_deg - 4.0);
    QWheelEvent wheel(QPointF(120, 120), scene->mapToGlobal(QPointF(120, 120)), QPoint(), QPoint(0, 120), Qt::NoButton,
                      Qt::NoModifier, Qt::NoScrollPhase, false);
    QApplication::sendEvent(scene, &wheel);
    QCOMPARE(scene->orbitView().distance_m, before.distance_m * 0.85);
    QTest::mouseDClick(scene, Qt::LeftButton, Qt::NoModifier, QPoint(120, 120));
    // The square (0.2 m) fills the view from well under a metre; the whole system from metres.
    QVERIFY2(scene->orbitView().distance_m < 1.0, qPrintable(QString::number(scene->orbitView().distance_m)));
    Vector3d middle = Vector3d::Zero();
    for (const Vector3d& p : reference->path()) middle += p / double(reference->path().size());
    QVERIFY((scene->orbitView().target - middle).norm() < 0.1);
    QTest::mouseDClick(scene, Qt::LeftButton, Qt::NoModifier, QPoint(120, 120));
    QVERIFY(scene->orbitView().distance_m > 2.0);

    // Opening a planar scenario again draws it in the plane.
    QVERIFY(f.w().openFile(test::paperPath()));
    QVERIFY(!f.w().scene()->isSpatial());
  }

  void theTimeCursorShowsASpatialNmpcsArmAndPredictionAtItsInstant() {
    test::Fixture f(true);
    const QString path = QFileInfo(test::paperPath()).dir().filePath(QStringLiteral("spatial_square.json"));
    QString error;
    QVERIFY2(f.w().openFile(path, &error, {"simulation.duration=1"}), qPrintable(error));
    QSignalSpy finished(&f.w(), &MainWindow::runsFinished);
    f.w().run();
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 60000);
    const auto& samples = *f.w().lastResult(0).spatial_samples;
    // At the end, the last sample's prediction: a point per interval boundary.
    QCOMPARE(f.w().scene()->spatialPredicted(), samples.back().predicted_ee);
    QCOMPARE(int(samples.back().predicted_ee.size()), f.doc().scenario().controller.nmpc.intervals + 1);
    PlotPanel* p = f.w().plots();
    p->setCursorTime(0.42);
    Q_EMIT p->cursorMoved(0.42);
    const SpatialSample* expected = nullptr;
    for (const SpatialSample& x : samples)
      if (x.t <= 0.42) expected = &x;
    QVERIFY(expected && expected != &samples.back());
    QCOMPARE(f.w().scene()->time(), expected->t);
    QVERIFY(f.w().scene()->configuration() == expected->x.q);
    QCOMPARE(f.w().scene()->spatialPredicted(), expected->predicted_ee);
  }

  void aRunIsNamedForWhatItChangedFromTheOpenedScenario() {
    test::Fixture f(true);
    const Scenario opened = test::shortScenario("msac", 1.0);
    f.doc().reset(opened);
    Scenario edited = opened;
    edited.controller.msac.gains.kd0 = 55;
    edited.simulation.control_period = 0.01;
    QVERIFY(f.doc().apply(edited, QStringLiteral("test edit")));
    QSignalSpy finished(&f.w(), &MainWindow::runsFinished);
    f.w().run();
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 60000);
    const QString name = f.w().plots()->laneLabel(0);
    QVERIFY2(name.startsWith(controllerLabel(edited)), qPrintable(name));
    QVERIFY2(name.contains(QStringLiteral("gains.kd0 55")), qPrintable(name));
    QVERIFY2(name.contains(QStringLiteral("control_period 0.01 s")), qPrintable(name));
    // The metrics row says each change, from and to, on its name.
    QTableWidget* table = f.w().metrics()->table();
    QTableWidgetItem* head = table->verticalHeaderItem(0);
    QVERIFY(head);
    QVERIFY2(head->text().startsWith(name), qPrintable(head->text()));
    QVERIFY2(head->toolTip().contains(QStringLiteral("K_d0: 40 \u2192 55")), qPrintable(head->toolTip()));
    // Saved, the scenario is the new baseline: the next run has the controller's name alone.
    f.doc().reset(edited);
    f.w().run();
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 2, 60000);
    QCOMPARE(f.w().plots()->laneLabel(0), controllerLabel(edited));
  }

  void theTimeCursorShowsTheArmAtItsInstantOnEveryPlot() {
    test::Fixture f(true);
    f.doc().reset(test::shortScenario("msac", 3.0));
    QSignalSpy finished(&f.w(), &MainWindow::runsFinished);
    f.w().run();
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 60000);
    PlotPanel* p = f.w().plots();
    QCustomPlot* torque = p->torquePlot();
    QCustomPlot* error = p->errorPlot();
    torque->replot();
    QCOMPARE(p->cursorTime(), -1.0);
    // A click on the torque plot at t = 1.5 s puts the cursor there.
    const QRect rect = torque->axisRect()->rect();
    const QPoint at(qRound(torque->xAxis->coordToPixel(1.5)), rect.center().y());
    QSignalSpy moved(p, &PlotPanel::cursorMoved);
    QTest::mouseClick(torque, Qt::LeftButton, {}, at);
    QCOMPARE(moved.count(), 1);
    const double t = p->cursorTime();
    const double pixel = torque->xAxis->pixelToCoord(at.x() + 1) - torque->xAxis->pixelToCoord(at.x());
    QVERIFY2(std::abs(t - 1.5) <= std::abs(pixel), qPrintable(QString::number(t)));
    // The scene shows the arm of the last sample at or before t, as the run recorded it.
    const RunResult& run = f.w().lastResult(0);
    QVERIFY(run.simulation);
    const Sample* expected = nullptr;
    for (const Sample& x : run.simulation->samples())
      if (x.t <= t) expected = &x;
    QVERIFY(expected);
    QCOMPARE(f.w().scene()->time(), expected->t);
    QVERIFY((f.w().scene()->configuration() - expected->x.q).norm() == 0.0);
    // Every time plot reads out its series at t: the first torque is the sample's own.
    const QString readout = p->cursorReadout(torque);
    QVERIFY2(readout.contains(QStringLiteral("t = %1 s").arg(t, 0, 'f', 3)), qPrintable(readout));
    QVERIFY2(readout.contains(QString::number(expected->u[0], 'g', 4)), qPrintable(readout));
    QVERIFY(!p->cursorReadout(error).isEmpty());
    QVERIFY(!p->cursorReadout(p->timingPlot()).isEmpty());
    // Dragging the line moves the cursor, not the axes.
    const QCPRange before = torque->xAxis->range();
    QTest::mousePress(torque, Qt::LeftButton, {}, at);
    QMouseEvent move(QEvent::MouseMove, QPointF(at + QPoint(40, 0)), torque->mapToGlobal(QPointF(at + QPoint(40, 0))),
                     Qt::NoButton, Qt::LeftButton, Qt::NoModifier);
    QApplication::sendEvent(torque, &move);
    QTest::mouseRelease(torque, Qt::LeftButton, {}, at + QPoint(40, 0));
    QVERIFY(p->cursorTime() > t);
    QCOMPARE(torque->xAxis->range().lower, before.lower);
    QVERIFY(f.w().scene()->time() > expected->t);
    // The time axes zoom together.
    torque->xAxis->setRange(0.5, 2.0);
    QCOMPARE(error->xAxis->range().lower, 0.5);
    QCOMPARE(p->timingPlot()->xAxis->range().upper, 2.0);
  }

  void solverBudgetOverrunsAreListedInTheEventsPanel() {
    // Ipopt held to one iteration and asked for more than it can reach in one: every control
    // instant after the first (whose cold start has a budget of its own) ends on the
    // iteration limit. The Events panel lists them as one stretch, with its times and count,
    // and the dock says so.
    test::Fixture f(true);
    Scenario s = test::shortScenario("nmpc", 1.0);
    s.controller.nmpc.solver.method = "ipopt";
    s.controller.nmpc.solver.max_iterations = 1;
    s.controller.nmpc.solver.tolerance = 1e-14;
    f.doc().reset(s);
    QSignalSpy finished(&f.w(), &MainWindow::runsFinished);
    f.w().run();
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 60000);
    const int steps = f.w().lane(0)->totalSteps();
    QVERIFY(steps > 10);
    EventsPanel* events = f.w().events();
    QCOMPARE(events->instantCount(), steps - 1);
    QCOMPARE(events->rowCount(), 1);
    const QTreeWidgetItem* row = events->tree()->topLevelItem(0);
    QCOMPARE(row->text(4), QString::fromStdString(toString(ControlStatus::IterationLimit)));
    QCOMPARE(row->text(3).toInt(), steps - 1);
    QVERIFY(std::abs(row->text(1).toDouble() - s.simulation.control_period) < 1e-9);
    QVERIFY(std::abs(row->text(2).toDouble() - (steps - 1) * s.simulation.control_period) < 1e-9);
    QCOMPARE(qobject_cast<QDockWidget*>(events->parentWidget())->windowTitle(), QStringLiteral("Events (1)"));
    // A clean run afterwards: the panel starts over and stays empty.
    s.controller.nmpc.solver.max_iterations = 50;
    s.controller.nmpc.solver.tolerance = 1e-8;
    f.doc().reset(s);
    f.w().run();
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 2, 60000);
    QCOMPARE(events->instantCount(), 0);
    QCOMPARE(events->rowCount(), 0);
    QCOMPARE(qobject_cast<QDockWidget*>(events->parentWidget())->windowTitle(), QStringLiteral("Events"));
  }

  void batchesAreBoundedInRate() {
    // The worker alone: at most one batch per ~40 ms, every sample delivered once, in order.
    SimulationWorker worker;
    std::vector<double> times;
    int batches = 0;
    QElapsedTimer clock;
    std::vector<qint64> at;
    connect(&worker, &SimulationWorker::batchReady, this, [&](int, const SampleBatch& b) {
      ++batches;
      at.push_back(clock.elapsed());
      for (const auto& s : b.samples) times.push_back(s.t);
    });
    RunResult result;
    connect(&worker, &SimulationWorker::finished, this, [&](int, const RunResult& r) { result = r; });
    auto control = std::make_shared<RunControl>();
    control->pace = 8.0;  // 2 s of simulated time in about 0.25 s
    clock.start();
    worker.run(1, test::shortScenario("msac", 2.0), control);  // direct call: same thread
    QCOMPARE(result.outcome, RunOutcome::Completed);
    QVERIFY(batches >= 3);
    qint64 min_gap = 1 << 30;
    for (size_t i = 1; i + 1 < at.size(); ++i)
      min_gap = std::min(min_gap, at[i] - at[i - 1]);  // the last may follow at once
    QVERIFY2(min_gap >= SimulationWorker::kBatchIntervalMs - 5, qPrintable(QString::number(min_gap)));
    QVERIFY(std::is_sorted(times.begin(), times.end()));
    QCOMPARE(int(times.size()), result.metrics.steps);
  }

  void stopInTheMiddleThenRunAgain() {
    test::Fixture f(true);
    f.doc().reset(test::shortScenario("msac", 22.0));
    f.w().setPace(1.0);  // real time: the run would take 22 s
    QSignalSpy finished(&f.w(), &MainWindow::runsFinished);
    f.w().run();
    QTRY_VERIFY_WITH_TIMEOUT(f.w().plots()->pointCount(0) > 10, 20000);
    QElapsedTimer clock;
    clock.start();
    f.w().stop();
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 5000);
    const qint64 stop_ms = clock.elapsed();
    qInfo("stop returned after %lld ms", stop_ms);
    // Within one control period (50 ms) plus event delivery.
    QVERIFY2(stop_ms < 250, qPrintable(QString::number(stop_ms)));
    const int partial = f.w().plots()->pointCount(0);
    QVERIFY(partial < f.w().lane(0)->totalSteps());
    QTest::qWait(200);
    QCOMPARE(f.w().plots()->pointCount(0), partial);  // nothing arrives after the stop

    // A new run starts clean: its own samples only, all of them.
    f.w().setPace(0.0);
    f.doc().reset(test::shortScenario("msac", 3.0));
    f.w().run();
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 2, 60000);
    QCOMPARE(f.w().plots()->pointCount(0), f.w().lane(0)->totalSteps());
    QCOMPARE(f.w().lane(0)->doneSteps(), f.w().lane(0)->totalSteps());
  }

  void pauseHoldsTheRun() {
    test::Fixture f(true);
    f.doc().reset(test::shortScenario("msac", 22.0));
    f.w().setPace(2.0);
    f.w().run();
    QTRY_VERIFY_WITH_TIMEOUT(f.w().plots()->pointCount(0) > 5, 20000);
    f.w().togglePause();
    QTRY_COMPARE_WITH_TIMEOUT(f.w().lane(0)->state(), RunSlot::State::Paused, 2000);
    QTest::qWait(150);  // a batch in flight may still land
    const int held = f.w().plots()->pointCount(0);
    QTest::qWait(400);
    QCOMPARE(f.w().plots()->pointCount(0), held);
    f.w().togglePause();
    QTRY_VERIFY_WITH_TIMEOUT(f.w().plots()->pointCount(0) > held, 5000);
    f.w().stop();
    QTRY_VERIFY_WITH_TIMEOUT(!f.w().isRunning(), 5000);
  }

  void pauseAtATime() {
    test::Fixture f(true);
    f.doc().reset(test::shortScenario("msac", 6.0));
    f.w().lane(0)->setPauseAt(2.0);
    QSignalSpy paused(&f.w(), &MainWindow::runPaused);
    f.w().run();
    QTRY_COMPARE_WITH_TIMEOUT(paused.count(), 1, 30000);
    QTest::qWait(100);
    const int n = f.w().plots()->pointCount(0);
    QVERIFY(n > 0 && n < f.w().lane(0)->totalSteps());
    f.w().stop();
    QTRY_VERIFY_WITH_TIMEOUT(!f.w().isRunning(), 5000);
  }

  void repeatedStartStopLeaksNoThreads() {
    test::Fixture f(true);
    f.doc().reset(test::shortScenario("msac", 22.0));
    f.w().setPace(4.0);
    // Warm up: the first run creates whatever the process keeps (render context, pools).
    f.w().run();
    QTest::qWait(100);
    f.w().stop();
    QTRY_VERIFY_WITH_TIMEOUT(!f.w().isRunning(), 5000);
    QTest::qWait(300);
    const int before = test::threadCount();
    auto* rng = QRandomGenerator::global();
    for (int i = 0; i < 50; ++i) {
      f.w().run();
      QTest::qWait(int(rng->bounded(25)));
      if (i % 3 == 0) f.w().run();  // restart while running
      f.w().stop();
    }
    QTRY_VERIFY_WITH_TIMEOUT(!f.w().isRunning(), 10000);
    QTest::qWait(300);
    const int after = test::threadCount();
    qInfo("threads before %d, after 50 start/stop cycles %d", before, after);
    QCOMPARE(after, before);
    // And the lane still works.
    QSignalSpy finished(&f.w(), &MainWindow::runsFinished);
    f.w().setPace(0.0);
    f.doc().reset(test::shortScenario("msac", 1.0));
    f.w().run();
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 30000);
    QCOMPARE(f.w().plots()->pointCount(0), f.w().lane(0)->totalSteps());
  }

  void badScenarioFailsWithAMessage() {
    test::Fixture f(true);
    Scenario s = test::shortScenario("msac", 2.0);
    // A square drawn outward (+x first) leaves the reachable annulus after 14 mm.
    s.reference.heading_deg = 0.0;
    f.doc().reset(s);
    QSignalSpy finished(&f.w(), &MainWindow::runsFinished);
    f.w().run();
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 30000);
    auto* banner = f.w().findChild<QLabel*>(QStringLiteral("problemBanner"));
    QVERIFY(banner);
    QVERIFY(banner->isVisible());
    QVERIFY2(!banner->text().isEmpty(), "the failure is explained");
    QCOMPARE(f.w().plots()->pointCount(0), 0);
  }

  void aNumericalFaultIsShownAndTheStudioStaysUsable() {
    // A plant whose mass matrix is singular from the start: the run stops at once, the
    // banner and the Events panel say why, and the next run of a sound scenario works.
    test::Fixture f(true);
    Scenario s = test::shortScenario("msac", 2.0);
    SystemParams plant = s.system;
    plant.links[0].inertia = 1e-300;
    plant.links[0].com = 0;
    plant.links[1].mass = 1e-300;
    plant.links[1].inertia = 1e-300;
    s.plant = plant;
    f.doc().reset(s);
    QSignalSpy finished(&f.w(), &MainWindow::runsFinished);
    f.w().run();
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 30000);
    auto* banner = f.w().findChild<QLabel*>(QStringLiteral("problemBanner"));
    QVERIFY(banner);
    QVERIFY(banner->isVisible());
    QVERIFY2(banner->text().contains(QStringLiteral("mass matrix is singular")), qPrintable(banner->text()));
    // The last row is the fault (the instants before it may be listed too, as not finite).
    EventsPanel* events = f.w().events();
    QVERIFY(events->rowCount() >= 1);
    const QTreeWidgetItem* last = events->tree()->topLevelItem(events->rowCount() - 1);
    QCOMPARE(last->text(4), QStringLiteral("stopped"));
    QVERIFY2(last->text(5).contains(QStringLiteral("mass matrix is singular")), qPrintable(last->text(5)));
    // Usable: the sound scenario runs to its end.
    f.doc().reset(test::shortScenario("msac", 1.0));
    f.w().run();
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 2, 30000);
    QCOMPARE(f.w().lane(0)->doneSteps(), f.w().lane(0)->totalSteps());
    QVERIFY(!banner->isVisible());
    QCOMPARE(events->rowCount(), 0);
  }

  void resetClearsTheRunStatus() {
    test::Fixture f(true);
    f.doc().reset(test::shortScenario("msac", 22.0));
    f.w().setPace(2.0);
    auto* progress = f.w().findChild<QProgressBar*>(QStringLiteral("runProgress"));
    QVERIFY(progress);
    auto runText = [&f] {
      QStringList texts;
      for (QLabel* l : f.w().statusBar()->findChildren<QLabel*>())
        if (l->text().contains(QStringLiteral("t = "))) texts << l->text();
      return texts.join(QLatin1Char('|'));
    };
    f.w().run();
    QTRY_VERIFY_WITH_TIMEOUT(f.w().plots()->pointCount(0) > 20 && progress->value() > 0, 20000);
    QTRY_VERIFY_WITH_TIMEOUT(!runText().isEmpty(), 2000);
    f.w().reset();
    QTRY_VERIFY_WITH_TIMEOUT(!f.w().isRunning(), 5000);
    QTest::qWait(300);  // the stopped run's last batch and the status timer
    QVERIFY2(runText().isEmpty(), qPrintable(runText()));
    QCOMPARE(progress->value(), 0);
    QCOMPARE(f.w().plots()->pointCount(0), 0);
    auto* ctrl = f.w().findChild<QLabel*>(QStringLiteral("controllerStatus"));
    QVERIFY(ctrl && ctrl->text().isEmpty());
    // The next run shows its own time and progress again.
    QSignalSpy finished(&f.w(), &MainWindow::runsFinished);
    f.w().setPace(0.0);
    f.doc().reset(test::shortScenario("msac", 1.0));
    f.w().run();
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 30000);
    QVERIFY2(runText().contains(QStringLiteral("t = 1.00")), qPrintable(runText()));
    QCOMPARE(progress->value(), 1000);
  }

  void failureBannerGoesWhenTheScenarioChanges() {
    test::Fixture f(true);
    f.doc().reset(test::shortScenario("msac", 2.0));
    auto* banner = f.w().findChild<QLabel*>(QStringLiteral("problemBanner"));
    QVERIFY(banner);
    ParameterEditor* reference = f.w().designer()->referenceEditor();
    QSignalSpy finished(&f.w(), &MainWindow::runsFinished);
    // Outward (+x first): the run is refused, the banner says why.
    QVERIFY(reference->commit(QStringLiteral("reference.heading_deg"), QStringLiteral("0")));
    f.w().run();
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 30000);
    QVERIFY(banner->isVisible());
    QVERIFY2(banner->text().contains(QStringLiteral("reachable")), qPrintable(banner->text()));
    // Undone back to the valid scenario: the banner was about the other one.
    f.doc().undoStack()->undo();
    QCOMPARE(f.doc().scenario().reference.heading_deg, test::shortScenario("msac", 2.0).reference.heading_deg);
    QVERIFY(!banner->isVisible());
    // A redo and a new failure, then an edit of another value.
    f.doc().undoStack()->redo();
    f.w().run();
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 2, 30000);
    QVERIFY(banner->isVisible());
    QVERIFY(f.w().editor()->commit(QStringLiteral("simulation.duration"), QStringLiteral("3")));
    QVERIFY(!banner->isVisible());
    // A failure that arrives after the scenario was edited is about an old scenario.
    QVERIFY(f.w().editor()->commit(QStringLiteral("simulation.duration"), QStringLiteral("2")));
    f.w().run();
    QVERIFY(f.w().editor()->commit(QStringLiteral("simulation.duration"), QStringLiteral("2.5")));
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 3, 30000);
    QVERIFY(!banner->isVisible());
  }

  void closingWhileRunningJoinsTheThreads() {
    const int before = test::threadCount();
    {
      test::Fixture f(true);
      f.doc().reset(test::shortScenario("msac", 22.0));
      f.w().setPace(1.0);
      f.w().compare();
      QTRY_VERIFY_WITH_TIMEOUT(f.w().plots()->pointCount(0) > 3, 20000);
    }  // the window goes while both lanes run
    QTest::qWait(300);
    QVERIFY(test::threadCount() <= before + 1);
  }
};

QTEST_MAIN(TestRuns)
#include "tst_runs.moc"
