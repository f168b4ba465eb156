// The window never freezes: the worst event-loop stall (a 5 ms timer probe) during an NMPC
// run of the paper scenario, and during MSAC runs, on the live view and on the Signals tab,
// stays under a loose bound. The figure is printed for the record. And the mechanisms that
// keep it low: the plots replot one event-loop pass apart, and the simulations run at the
// lowest priority there is.
#include <QElapsedTimer>
#include <qcustomplot.h>
#include <spacearm/ui/plot_panel.hpp>
#include <spacearm/ui/run_slot.hpp>
#include <spacearm/ui/scene_view.hpp>
#include <spacearm/ui/signal_panel.hpp>

#include <thread>

#include "ui_test_support.hpp"

#ifdef __linux__
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

using namespace spacearm;
using namespace spacearm::ui;

namespace {
constexpr double kLooseBoundMs = 500.0;

/// Lets a freshly shown window finish its first frames: the figure is about runs, not start-up.
void settle(test::Fixture& f) {
  QTRY_VERIFY_WITH_TIMEOUT(!f.w().scene()->frame().isNull(), 10000);
  QTest::qWait(500);
}

double measure(test::Fixture& f, bool compare, int timeout_ms) {
  QSignalSpy finished(&f.w(), &MainWindow::runsFinished);
  QElapsedTimer clock;
  clock.start();
  compare ? f.w().compare() : f.w().run();
  if (!finished.wait(timeout_ms)) return -1;
  const double stall = f.w().probe()->worstStallMs();
  qInfo("%s: %d steps in %.2f s wall, worst event-loop stall %.1f ms", qPrintable(f.w().lane(0)->label()),
        f.w().lane(0)->totalSteps(), clock.elapsed() / 1000.0, stall);
  return stall;
}
/// The worst stall over five compare runs, one after the other; -1 if one did not finish.
double worstOfFiveCompares(test::Fixture& f) {
  double worst = 0;
  for (int run = 0; run < 5; ++run) {
    const double stall = measure(f, true, 240000);
    if (stall < 0) return -1;
    worst = std::max(worst, stall);
  }
  return worst;
}
}  // namespace

class TestResponsiveness : public QObject {
  Q_OBJECT
 private Q_SLOTS:
  void msacCompareStaysResponsive() {
    test::Fixture f(true);
    f.doc().reset(test::shortScenario("msac", 22.0));
    f.w().setCompareWith(QStringLiteral("msac:geometric_transpose"));
    const double stall = measure(f, true, 120000);
    QVERIFY(stall >= 0);
    QVERIFY2(stall < kLooseBoundMs, qPrintable(QString::number(stall)));
  }

  void nmpcAgainstMsacCompareStaysResponsive() {
    // The paper's scenario, NMPC against MSAC J_Dyn⁻¹ at speed "max", five times: the worst
    // stall of each and of all is printed for the record.
    if (!test::hasController("nmpc")) QSKIP("the NMPC controller is not available in this build");
    test::Fixture f(true);
    QVERIFY(f.w().openFile(test::paperPath()));
    f.w().setCompareWith(QStringLiteral("msac:dynamic_inverse"));
    settle(f);
    const double worst = worstOfFiveCompares(f);
    QVERIFY2(worst >= 0, "every compare run finished");
    std::printf("NMPC against MSAC, 5 compare runs: worst event-loop stall %.1f ms\n", worst);
    QVERIFY2(worst < kLooseBoundMs, qPrintable(QString::number(worst)));
  }

  void compareOnTheSignalsTabStaysResponsive() {
    // The same compare with the Signals tab in front and five signals picked from both runs.
    if (!test::hasController("nmpc")) QSKIP("the NMPC controller is not available in this build");
    test::Fixture f(true);
    QVERIFY(f.w().openFile(test::paperPath()));
    f.w().setCompareWith(QStringLiteral("msac:dynamic_inverse"));
    f.w().signalPanel()->setPickedSignals({QStringLiteral("q1"), QStringLiteral("q2"), QStringLiteral("u1"),
                                           QStringLiteral("u2"), QStringLiteral("kp_norm")});
    f.w().showSignals();
    settle(f);
    const double worst = worstOfFiveCompares(f);
    QVERIFY2(worst >= 0, "every compare run finished");
    QCOMPARE(f.w().signalPanel()->graphCount(1), 5);
    std::printf("NMPC against MSAC on the Signals tab, 5 compare runs: worst event-loop stall %.1f ms\n", worst);
    QVERIFY2(worst < kLooseBoundMs, qPrintable(QString::number(worst)));
  }

  void theFourPlotsReplotOnePassOfTheEventLoopApart_data() {
    QTest::addColumn<bool>("cursor");
    QTest::newRow("a new time span, then the run's smooth last replot") << false;
    // Clearing the cursor is the first thing a run does.
    QTest::newRow("the time cursor moved") << true;
  }

  void theFourPlotsReplotOnePassOfTheEventLoopApart() {
    // Each replot takes milliseconds with long runs on screen: the four back to back in one
    // pass of the event loop would hold every timer and input event until all are done.
    QFETCH(bool, cursor);
    PlotPanel panel;
    panel.resize(1000, 700);
    panel.show();
    QVERIFY(QTest::qWaitForWindowExposed(&panel));
    QTest::qWait(100);
    int replots = 0;
    for (QCustomPlot* p : panel.findChildren<QCustomPlot*>())
      connect(p, &QCustomPlot::afterReplot, &panel, [&replots] { ++replots; });
    if (cursor) {
      panel.setCursorTime(1.0);  // a line and a read-out on all four
    } else {
      panel.setTimeRange(0, 5);   // a new span for the three time plots
      panel.setStreaming(false);  // and the smooth last replot of all four
    }
    for (int pass = 0; pass < 3; ++pass) QCoreApplication::sendPostedEvents();
    QVERIFY2(replots <= 1, qPrintable(QString::number(replots)));
    QTRY_COMPARE(replots, 4);
  }

  void theSimulationThreadsRunAtTheLowestPriority() {
#ifdef __linux__
    // SCHED_IDLE: a woken simulation thread does not take the core from the window's
    // thread (at nice 19 it may, for a whole tick); where refused, nice 19.
    int policy = -1, nice = 0;
    std::thread([&] {
      makeCurrentThreadIdle();
      policy = ::sched_getscheduler(0);
      nice = ::getpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)));
    }).join();
    QVERIFY2(policy == SCHED_IDLE || nice == 19, qPrintable(QStringLiteral("policy %1, nice %2").arg(policy).arg(nice)));
#else
    QSKIP("thread scheduling policies are set on Linux only");
#endif
  }

  void nmpcPaperRunStaysResponsive() {
    if (!test::hasController("nmpc")) QSKIP("the NMPC controller is not available in this build");
    test::Fixture f(true);
    QVERIFY(f.w().openFile(test::paperPath()));
    QCOMPARE(f.doc().scenario().controller.type, std::string("nmpc"));
    const double stall = measure(f, false, 540000);
    QVERIFY2(stall >= 0, "the NMPC run finished");
    QCOMPARE(f.w().plots()->pointCount(0), f.w().lane(0)->totalSteps());
    std::printf("NMPC paper run: worst event-loop stall %.1f ms\n", stall);
    QVERIFY2(stall < kLooseBoundMs, qPrintable(QString::number(stall)));
  }
};

QTEST_MAIN(TestResponsiveness)
#include "tst_responsiveness.moc"
