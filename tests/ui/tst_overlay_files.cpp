// Two runs overlaid (NMPC against MSAC when NMPC is available, else two MSAC variants) show
// two series; save then open gives the same scenario; Save As keeps off the shipped scenarios;
// recent files and the unsaved-changes prompt; plots export to PNG and PDF; the window's
// shortcuts work wherever the focus is, and the user guide lists them.
#include <qcustomplot.h>

#include <QAction>
#include <QDialog>
#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QImage>
#include <QLabel>
#include <QLineEdit>
#include <QTreeWidget>
#include <QHeaderView>
#include <QProcess>
#include <QStandardPaths>
#include <QStatusBar>
#include <QTextBrowser>
#include <QUndoStack>
#include <spacearm/ui/designer_canvas.hpp>
#include <spacearm/ui/metrics_table.hpp>
#include <spacearm/ui/parameter_editor.hpp>
#include <spacearm/ui/plot_panel.hpp>
#include <spacearm/ui/scene_view.hpp>
#include <spacearm/ui/theme.hpp>
#include <spacearm/ui/trajectory_designer.hpp>

#include "ui_test_support.hpp"

using namespace spacearm;
using namespace spacearm::ui;

namespace {

/// A field that claims every key for itself (what a text field does with its editing keys).
class GreedyField : public QLineEdit {
 public:
  int claimed = 0;

 protected:
  bool event(QEvent* e) override {
    if (e->type() == QEvent::ShortcutOverride) {
      ++claimed;
      e->accept();
      return true;
    }
    return QLineEdit::event(e);
  }
};

/// Writes the studio's report into dir and waits for it; the error, empty when written.
QString writeReport(test::Fixture& f, const QString& dir) {
  QSignalSpy written(&f.w(), &MainWindow::reportWritten);
  f.w().writeReportTo(dir);
  if (!written.wait(240000)) return QStringLiteral("the report was not written within 240 s");
  return written.at(0).at(1).toString();
}

}  // namespace

class TestOverlayFiles : public QObject {
  Q_OBJECT
 private Q_SLOTS:
  void overlayShowsTwoSeries() {
    test::Fixture f(true);
    const bool nmpc = test::hasController("nmpc");
    Scenario s = test::shortScenario(nmpc ? "nmpc" : "msac", nmpc ? 3.0 : 6.0);
    f.doc().reset(s);
    f.w().setCompareWith(nmpc ? QStringLiteral("msac:dynamic_inverse") : QStringLiteral("msac:geometric_transpose"));
    QSignalSpy finished(&f.w(), &MainWindow::runsFinished);
    f.w().compare();
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 240000);
    PlotPanel* p = f.w().plots();
    QCOMPARE(p->seriesCount(), 2);
    QVERIFY(p->pointCount(0) > 0);
    QVERIFY(p->pointCount(1) > 0);
    QCOMPARE(p->pointCount(0), f.w().lane(0)->totalSteps());
    QCOMPARE(p->pointCount(1), f.w().lane(1)->totalSteps());
    QVERIFY(p->laneLabel(0) != p->laneLabel(1));
    qInfo("overlay: %s against %s", qPrintable(p->laneLabel(0)), qPrintable(p->laneLabel(1)));
    // Both runs are named in the path plot's legend, in different colours.
    QCustomPlot* xy = p->pathPlot();
    QStringList names;
    QList<QColor> colours;
    for (int i = 0; i < xy->legend->itemCount(); ++i)
      if (auto* item = qobject_cast<QCPPlottableLegendItem*>(xy->legend->item(i))) {
        names << item->plottable()->name();
        colours << item->plottable()->pen().color();
      }
    QVERIFY2(names.contains(p->laneLabel(0)), qPrintable(names.join(QLatin1Char('|'))));
    QVERIFY2(names.contains(p->laneLabel(1)), qPrintable(names.join(QLatin1Char('|'))));
    QVERIFY(colours[names.indexOf(p->laneLabel(0))] != colours[names.indexOf(p->laneLabel(1))]);
    QCOMPARE(f.w().metrics()->runCount(), 2);
    QVERIFY(f.w().metrics()->toCsv().contains(p->laneLabel(1)));

    // Export the four plots.
    const QString png = f.dir.filePath(QStringLiteral("plots.png"));
    const QString pdf = f.dir.filePath(QStringLiteral("plots.pdf"));
    QString error;
    QVERIFY2(p->exportPng(png, &error), qPrintable(error));
    QVERIFY2(p->exportPdf(pdf, &error), qPrintable(error));
    QImage img(png);
    QCOMPARE(img.size(), QSize(1800, 1200));
    QFile pf(pdf);
    QVERIFY(pf.open(QIODevice::ReadOnly));
    QVERIFY(pf.read(5) == "%PDF-");
    QVERIFY(QFileInfo(pdf).size() > 5000);

    // The report of both runs, written off the GUI thread.
    const QString rdir = f.dir.filePath(QStringLiteral("report"));
    const QString rerror = writeReport(f, rdir);
    if (rerror.contains(QStringLiteral("no report writer"))) QSKIP("this build has no report writer");
    QVERIFY2(rerror.isEmpty(), qPrintable(rerror));
    QVERIFY(QFileInfo(QDir(rdir).filePath(QStringLiteral("report.html"))).size() > 1000);
    QVERIFY(QFileInfo(QDir(rdir).filePath(QStringLiteral("report.pdf"))).size() > 1000);
    QFile html(QDir(rdir).filePath(QStringLiteral("report.html")));
    QVERIFY(html.open(QIODevice::ReadOnly));
    const QByteArray text = html.readAll();
    QVERIFY(text.contains(p->laneLabel(1).toUtf8()));
    // The PDF keeps every character of the runs' names ("MSAC J_Dyn⁻¹", not "J_Dyn?").
    QProcess pdftotext;
    pdftotext.start(QStringLiteral("pdftotext"), {QStringLiteral("-enc"), QStringLiteral("UTF-8"),
                                                 QDir(rdir).filePath(QStringLiteral("report.pdf")), QStringLiteral("-")});
    QVERIFY2(pdftotext.waitForFinished(60000), "pdftotext did not finish");
    const QString pdfText = QString::fromUtf8(pdftotext.readAllStandardOutput());
    QVERIFY2(pdfText.contains(p->laneLabel(1)), qPrintable(p->laneLabel(1)));
    QVERIFY2(!p->laneLabel(1).contains(QLatin1Char('?')) && p->laneLabel(1).contains(QStringLiteral("MSAC")),
             qPrintable(p->laneLabel(1)));
  }

  void aSpatialComparisonsReportHasBothRunsIn3D() {
    test::Fixture f(true);
    const QString path = QFileInfo(test::paperPath()).dir().filePath(QStringLiteral("spatial_square_msac.json"));
    QString error;
    QVERIFY2(f.w().openFile(path, &error, {"simulation.duration=1"}), qPrintable(error));
    f.w().setCompareWith(QStringLiteral("nmpc"));
    QSignalSpy finished(&f.w(), &MainWindow::runsFinished);
    f.w().compare();
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 60000);
    const QString names[2] = {f.w().plots()->laneLabel(0), f.w().plots()->laneLabel(1)};
    QVERIFY(f.w().lastResult(1).spatial_samples);
    const QString rdir = f.dir.filePath(QStringLiteral("spatial_report"));
    const QString rerror = writeReport(f, rdir);
    if (rerror.contains(QStringLiteral("no report writer"))) QSKIP("this build has no report writer");
    QVERIFY2(rerror.isEmpty(), qPrintable(rerror));
    QFile html(QDir(rdir).filePath(QStringLiteral("report.html")));
    QVERIFY(html.open(QIODevice::ReadOnly));
    const QString text = QString::fromUtf8(html.readAll());
    for (const QString& name : names) QVERIFY2(text.contains(name.toHtmlEscaped()), qPrintable(name));
    // The spatial report's own: the six inertia entries of the satellite, the path in the plane.
    QVERIFY(text.contains(QStringLiteral("Ixy")));
    QVERIFY(text.contains(QStringLiteral("e\u2081")));
  }

  void exportedPathPlotKeepsTheSquareSquare() {
    // The sheet's quadrant has another aspect than the widget: the reference square must
    // still come out square (its dashed outline's bounding box, in the reference colour).
    test::Fixture f(true);
    f.w().resize(1500, 700);  // a wide, low path plot on screen
    QVERIFY(QTest::qWaitForWindowExposed(&f.w()));
    // (Without the legend, whose reference entry has the same colour.)
    f.w().plots()->pathPlot()->legend->setVisible(false);
    const QString path = f.dir.filePath(QStringLiteral("plots.png"));
    QString error;
    QVERIFY2(f.w().plots()->exportPng(path, &error, 1800, 1000), qPrintable(error));
    const QImage sheet(path);
    QVERIFY(!sheet.isNull());
    const QColor ref = theme::reference();
    int x0 = 10000, x1 = -1, y0 = 10000, y1 = -1;
    for (int y = 0; y < sheet.height() / 2; ++y)
      for (int x = 0; x < sheet.width() / 2; ++x) {
        const QColor c = sheet.pixelColor(x, y);
        if (std::abs(c.red() - ref.red()) + std::abs(c.green() - ref.green()) + std::abs(c.blue() - ref.blue()) < 40) {
          x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
        }
      }
    QVERIFY2(x1 > x0 + 50 && y1 > y0 + 50, "the reference square is drawn");
    const int w = x1 - x0, h = y1 - y0;
    QVERIFY2(std::abs(w - h) <= 3, qPrintable(QStringLiteral("%1 x %2 px").arg(w).arg(h)));
  }

  void saveThenOpenGivesTheSameScenario() {
    test::Fixture f(true);
    QVERIFY(f.w().openFile(test::paperPath()));
    ParameterEditor* e = f.w().editor();
    QVERIFY(e->commit(QStringLiteral("controller.horizon"), QStringLiteral("1.5")));
    QVERIFY(e->commit(QStringLiteral("controller.weights.ee_position.y"), QStringLiteral("25")));
    QVERIFY(e->commit(QStringLiteral("system.links.1.mass"), QStringLiteral("1.75")));
    QVERIFY(f.doc().isModified());
    const QString path = f.dir.filePath(QStringLiteral("tuned.json"));
    QString error;
    QVERIFY2(f.w().saveFile(path, &error), qPrintable(error));
    QVERIFY(!f.doc().isModified());
    QVERIFY(!f.w().isWindowModified());
    QVERIFY(!QFileInfo::exists(path + QStringLiteral(".tmp")));
    const std::string saved = scenarioToJson(f.doc().scenario());

    f.w().newScenario();
    QCOMPARE(f.doc().scenario().controller.nmpc.horizon, 1.0);
    QVERIFY(f.w().openFile(path, &error));
    QCOMPARE(f.doc().filePath(), QFileInfo(path).absoluteFilePath());
    QCOMPARE(QString::fromStdString(scenarioToJson(f.doc().scenario())), QString::fromStdString(saved));
    QCOMPARE(f.doc().scenario().controller.nmpc.horizon, 1.5);
    QCOMPARE(f.doc().scenario().system.links[1].mass, 1.75);
    QVERIFY(!f.doc().isModified());
    QCOMPARE(f.w().recentFiles().value(0), QFileInfo(path).absoluteFilePath());
    // Recent files persist in the settings.
    f.settings->sync();
    QSettings again(f.settings->fileName(), QSettings::IniFormat);
    QCOMPARE(again.value(QStringLiteral("files/recent")).toStringList().value(0), QFileInfo(path).absoluteFilePath());
  }

  void theUserGuideOpensOnF1AndListsEveryShortcut() {
    test::Fixture f(true);
    QAction* guide = nullptr;
    for (QAction* a : f.w().findChildren<QAction*>())
      if (a->shortcut() == QKeySequence(Qt::Key_F1)) guide = a;
    QVERIFY(guide);
    guide->trigger();
    auto* dialog = f.w().findChild<QDialog*>(QStringLiteral("userGuide"));
    QVERIFY(dialog && dialog->isVisible());
    auto* browser = dialog->findChild<QTextBrowser*>();
    QVERIFY(browser);
    const QString text = browser->toPlainText();
    for (const char* part : {"The workflow", "Keyboard shortcuts", "What the metrics mean", "RMS err", "time cursor"})
      QVERIFY2(text.contains(QLatin1String(part)), part);
    // Every shortcut of the window's actions is in the guide.
    QStringList missing;
    for (QAction* a : f.w().findChildren<QAction*>())
      for (const QKeySequence& k : a->shortcuts())
        if (!text.contains(k.toString(QKeySequence::PortableText))) missing << k.toString(QKeySequence::PortableText);
    QVERIFY2(missing.isEmpty(), qPrintable(QStringLiteral("not in the guide: ") + missing.join(QStringLiteral(", "))));
  }

  void windowShortcutsWorkWhateverHasFocus() {
    test::Fixture f(true);
    QApplication::setActiveWindow(&f.w());
    QVERIFY(QTest::qWaitForWindowActive(&f.w()));
    auto action = [&f](const QKeySequence& key) -> QAction* {
      for (QAction* a : f.w().findChildren<QAction*>())
        if (a->shortcut() == key) return a;
      return nullptr;
    };
    QAction* export_plots = action(QKeySequence(QStringLiteral("Ctrl+E")));
    QAction* reset = action(QKeySequence(QStringLiteral("Ctrl+R")));
    QVERIFY(export_plots && reset);
    // The export would open a file dialog: count the triggers instead.
    QObject::disconnect(export_plots, &QAction::triggered, &f.w(), nullptr);
    QSignalSpy exported(export_plots, &QAction::triggered);
    QSignalSpy reset_done(reset, &QAction::triggered);
    auto ctrl = [](Qt::Key key) { QTest::keyClick(QApplication::focusWidget(), key, Qt::ControlModifier); };

    // From a parameter field to the scene view with a click: the keyboard follows the click.
    auto* horizon = qobject_cast<QLineEdit*>(f.w().editor()->field(QStringLiteral("controller.horizon")));
    QVERIFY(horizon);
    horizon->setFocus(Qt::MouseFocusReason);
    QVERIFY(horizon->hasFocus());
    QTest::mouseClick(f.w().scene(), Qt::LeftButton, Qt::NoModifier, f.w().scene()->rect().center());
    QVERIFY(f.w().scene()->hasFocus());
    ctrl(Qt::Key_E);
    QCOMPARE(exported.count(), 1);

    // A child that claims keys for itself, as a text field does with its editing keys (Ctrl+E
    // is "end of line" in X11's key bindings), leaves the window's shortcuts to the window.
    auto* greedy = new GreedyField;
    f.w().statusBar()->addWidget(greedy);
    greedy->setFocus(Qt::MouseFocusReason);
    QVERIFY(greedy->hasFocus());
    ctrl(Qt::Key_E);
    QCOMPARE(exported.count(), 2);
    ctrl(Qt::Key_R);
    QCOMPARE(reset_done.count(), 1);
    QTest::keyClick(greedy, Qt::Key_A, Qt::ControlModifier);  // no action's key: the field's own
    QVERIFY(greedy->claimed > 0);

    // And from the other views.
    int n = int(exported.count());
    QWidget* plot = f.w().plots()->pathPlot();
    for (QWidget* w : {plot, f.w().findChild<QWidget*>(QStringLiteral("log")), static_cast<QWidget*>(horizon)}) {
      QVERIFY(w);
      w->setFocus(Qt::MouseFocusReason);
      QVERIFY(w->hasFocus());
      ctrl(Qt::Key_E);
      QVERIFY2(exported.count() == ++n, w->metaObject()->className());
    }
    f.w().showDesigner();
    DesignerCanvas* canvas = f.w().designer()->canvas();
    QTRY_VERIFY(canvas->isVisible());
    canvas->setFocus(Qt::MouseFocusReason);
    QVERIFY(canvas->hasFocus());
    ctrl(Qt::Key_E);
    QCOMPARE(int(exported.count()), n + 1);
  }

  void aSaveThatFailsKeepsThePreviousFile() {
    // A file-size limit makes the write fail past 512 bytes, as a full disk would (EFBIG):
    // the saved file keeps its previous contents, no temporary is left, the edit stays
    // unsaved and the error names the file.
    test::Fixture f(true);
    QVERIFY(f.w().openFile(test::paperPath()));
    const QString path = f.dir.filePath(QStringLiteral("kept.json"));
    QString error;
    QVERIFY2(f.w().saveFile(path, &error), qPrintable(error));
    QFile before(path);
    QVERIFY(before.open(QIODevice::ReadOnly));
    const QByteArray previous = before.readAll();
    before.close();
    QVERIFY(previous.size() > 512);
    QVERIFY(f.w().editor()->commit(QStringLiteral("controller.horizon"), QStringLiteral("2")));
    {
      const test::FileSizeLimit limit(512);
      QVERIFY(!f.w().saveFile(path, &error));
    }
    QVERIFY2(error.contains(QStringLiteral("kept.json")), qPrintable(error));
    QVERIFY(f.doc().isModified());
    QFile after(path);
    QVERIFY(after.open(QIODevice::ReadOnly));
    QCOMPARE(after.readAll(), previous);
    QCOMPARE(QDir(f.dir.path()).entryList(QDir::Files | QDir::Hidden).filter(QStringLiteral("kept.json")).size(), 1);
    // Room again: the same save goes through.
    QVERIFY2(f.w().saveFile(path, &error), qPrintable(error));
    QVERIFY(!f.doc().isModified());
  }

  void saveAsProposesTheDocumentsFolderForShippedScenarios() {
    test::Fixture f;
    const QString documents = QStandardPaths::writableLocation(QStandardPaths::DocumentsLocation);
    const QString shipped = QFileInfo(test::paperPath()).absolutePath();
    auto inFolder = [](const QString& path, const QString& dir) {
      return QFileInfo(QFileInfo(path).absolutePath()) == QFileInfo(dir);
    };
    // A shipped scenario: its file name, in the user's documents.
    QVERIFY(f.w().openFile(test::paperPath()));
    QString proposed = f.w().saveAsSuggestion();
    QVERIFY2(inFolder(proposed, documents), qPrintable(proposed));
    QCOMPARE(QFileInfo(proposed).fileName(), QStringLiteral("paper_square.json"));
    QVERIFY2(!inFolder(proposed, shipped), qPrintable(proposed));
    QVERIFY(f.w().openFile(QDir(shipped).filePath(QStringLiteral("plan_around_panel.json"))));
    proposed = f.w().saveAsSuggestion();
    QVERIFY2(inFolder(proposed, documents), qPrintable(proposed));
    QCOMPARE(QFileInfo(proposed).fileName(), QStringLiteral("plan_around_panel.json"));
    // A new scenario (no file yet), even right after a shipped one was opened.
    f.w().newScenario();
    QVERIFY(f.doc().filePath().isEmpty());
    proposed = f.w().saveAsSuggestion();
    QVERIFY2(inFolder(proposed, documents), qPrintable(proposed));
    QCOMPARE(QFileInfo(proposed).fileName(), QStringLiteral("paper_square.json"));
    // The user's own file stays where the user keeps it.
    const QString own = f.dir.filePath(QStringLiteral("mine.json"));
    QVERIFY(f.w().saveFile(own));
    proposed = f.w().saveAsSuggestion();
    QVERIFY2(inFolder(proposed, f.dir.path()), qPrintable(proposed));
  }

  void aBadFileAtStartUpIsExplainedInTheWindow() {
    // `spacearm broken.json` from a file manager: the window opens on the scenario it has
    // and its banner names the file and the problem.
    test::Fixture f;
    const QString bad = f.dir.filePath(QStringLiteral("broken.json"));
    QFile file(bad);
    QVERIFY(file.open(QIODevice::WriteOnly));
    file.write(R"({"schema": "spacearm.scenario/1", "system": {"satellite": {"mass": -1}}})");
    file.close();
    const std::string before = scenarioToJson(f.doc().scenario());
    QString error;
    QVERIFY(!f.w().openOnStartup(bad, &error));
    auto* banner = f.w().findChild<QLabel*>(QStringLiteral("problemBanner"));
    QVERIFY(banner);
    QVERIFY(!banner->isHidden());
    QVERIFY2(banner->text().contains(QStringLiteral("broken.json")), qPrintable(banner->text()));
    QVERIFY2(banner->text().contains(QStringLiteral("system.satellite.mass")), qPrintable(banner->text()));
    QCOMPARE(scenarioToJson(f.doc().scenario()), before);
  }

  void openingABadFileKeepsTheScenario() {
    test::Fixture f;
    QVERIFY(f.w().openFile(test::paperPath()));
    const QString bad = f.dir.filePath(QStringLiteral("bad.json"));
    QFile file(bad);
    QVERIFY(file.open(QIODevice::WriteOnly));
    file.write(R"({"schema": "spacearm.scenario/1", "system": {"satellite": {"mass": -1}}})");
    file.close();
    QString error;
    QVERIFY(!f.w().openFile(bad, &error));
    QVERIFY(!error.isEmpty());
    QCOMPARE(f.doc().filePath(), QFileInfo(test::paperPath()).absoluteFilePath());
    QCOMPARE(f.doc().scenario().system.satellite.mass, 12.9);
  }

  void aSpatialScenarioOpensWithItsOwnFieldsAndItsDesignPlane() {
    // A spatial file opens whole: its 3-D system's fields in the editor, the scene in 3-D,
    // the designer on the reference's plane.
    test::Fixture f;
    QVERIFY(f.w().openFile(test::paperPath()));
    const QString spatial = QFileInfo(test::paperPath()).dir().filePath(QStringLiteral("spatial_arm.json"));
    QString error;
    QVERIFY2(f.w().openFile(spatial, &error), qPrintable(error));
    QCOMPARE(f.doc().filePath(), QFileInfo(spatial).absoluteFilePath());
    QVERIFY(f.doc().scenario().spatial);
    QCOMPARE(f.doc().scenario().joints(), 6);
    const QStringList keys = f.w().editor()->keys();
    for (const char* key :
         {"system.satellite.inertia.5", "system.ee.2", "system.links.5.joint_axis.2", "initial_state.base.2"})
      QVERIFY2(keys.contains(QLatin1String(key)), key);
    QVERIFY(!keys.contains(QStringLiteral("system.satellite.mount.x")));  // a planar system's
    QVERIFY(f.w().scene()->isSpatial());
    QVERIFY(f.w().designer()->designPlane().has_value());
    // An edit goes through the reader's checks: a mass of zero is refused by name.
    QVERIFY(!f.w().editor()->commit(QStringLiteral("system.satellite.mass"), QStringLiteral("0")));
    QVERIFY(f.w().editor()->commit(QStringLiteral("system.satellite.mass"), QStringLiteral("450")));
    QCOMPARE(f.doc().scenario().spatial->satellite.mass, 450.0);
    // A link added at the tip brings its fields; undo takes it away again.
    f.w().findChild<QAction*>(QStringLiteral("addLinkAction"))->trigger();
    QCOMPARE(f.doc().scenario().joints(), 7);
    QVERIFY(f.w().editor()->keys().contains(QStringLiteral("system.links.6.joint_axis.2")));
    f.doc().undoStack()->undo();
    QCOMPARE(f.doc().scenario().joints(), 6);
    QVERIFY(!f.w().editor()->keys().contains(QStringLiteral("system.links.6.joint_axis.2")));
    QVERIFY(f.w().openFile(test::paperPath()));
    QVERIFY(!f.w().designer()->designPlane().has_value());
    QVERIFY(!f.w().scene()->isSpatial());
  }

  void unsavedChangesPrompt() {
    test::Fixture f;
    QVERIFY(f.w().openFile(test::paperPath()));
    QVERIFY(f.w().maybeSave());  // nothing to save
    QVERIFY(f.w().editor()->commit(QStringLiteral("controller.horizon"), QStringLiteral("3")));
    int asked = 0;
    f.w().setUnsavedPrompt([&] {
      ++asked;
      return QMessageBox::Cancel;
    });
    QVERIFY(!f.w().maybeSave());
    f.w().newScenario();  // cancelled: the edit stays
    QCOMPARE(f.doc().scenario().controller.nmpc.horizon, 3.0);
    QCOMPARE(asked, 2);
    f.w().setUnsavedPrompt([] { return QMessageBox::Discard; });
    QVERIFY(f.w().maybeSave());
  }

  void theParameterEditorKeepsItsColumnsAt1280x800() {
    // On a 1280×800 screen the parameter dock keeps its three columns (name, value, unit)
    // whole, and gets them back when the window grows again.
    test::Fixture f(false);
    QWidget& w = f.w();
    for (const QSize size : {QSize(1280, 800), QSize(1600, 1000), QSize(1280, 800)}) {
      w.resize(size);
      w.show();
      QVERIFY(QTest::qWaitForWindowExposed(&w));
      QTest::qWait(50);
      QVERIFY2(w.width() <= size.width(), qPrintable(QStringLiteral("the window is %1 px wide").arg(w.width())));
      auto* tree = f.w().editor()->findChild<QTreeWidget*>();
      QVERIFY(tree);
      const int used = tree->header()->sectionPosition(2) + tree->header()->sectionSize(2);
      qInfo("%dx%d: parameter tree viewport %d px, its columns end at %d px", size.width(), size.height(),
            tree->viewport()->width(), used);
      QVERIFY2(used <= tree->viewport()->width() + 1,
               qPrintable(QStringLiteral("the Unit column ends at %1 px in a viewport of %2 px")
                              .arg(used)
                              .arg(tree->viewport()->width())));
      QVERIFY(tree->header()->sectionSize(1) >= 60);  // values stay readable
      QVERIFY(tree->header()->sectionSize(2) >= 30);
    }
  }

  void settingsKeepGeometryAndDocks() {
    QTemporaryDir dir;
    const QString ini = dir.filePath(QStringLiteral("s.ini"));
    {
      QSettings s(ini, QSettings::IniFormat);
      MainWindow w(&s);
      w.resize(1234, 777);
      w.show();
      QVERIFY(QTest::qWaitForWindowExposed(&w));
      w.setLiveTuning(true);
      w.close();
    }
    QSettings s(ini, QSettings::IniFormat);
    QVERIFY(!s.value(QStringLiteral("window/geometry")).toByteArray().isEmpty());
    QVERIFY(!s.value(QStringLiteral("window/state")).toByteArray().isEmpty());
    MainWindow w(&s);
    QCOMPARE(w.size(), QSize(1234, 777));
    QVERIFY(w.liveTuning());
  }

  void liveTuningReRunsAfterAnEdit() {
    test::Fixture f(true);
    f.doc().reset(test::shortScenario("msac", 1.0));
    f.w().setLiveTuning(true);
    QSignalSpy finished(&f.w(), &MainWindow::runsFinished);
    QVERIFY(f.w().editor()->commit(QStringLiteral("controller.gains.kp0"), QStringLiteral("500")));
    QVERIFY(f.w().editor()->commit(QStringLiteral("controller.gains.kd0"), QStringLiteral("45")));
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 30000);  // one run for both edits (debounced)
    QTest::qWait(900);
    QCOMPARE(finished.count(), 1);
    QCOMPARE(f.w().lane(0)->scenario().controller.msac.gains.kd0, 45.0);
    f.w().setLiveTuning(false);
    QVERIFY(f.w().editor()->commit(QStringLiteral("controller.gains.kp0"), QStringLiteral("450")));
    QTest::qWait(900);
    QCOMPARE(finished.count(), 1);
  }
};

QTEST_MAIN(TestOverlayFiles)
#include "tst_overlay_files.moc"
