// The trajectory designer: adding and dragging a waypoint changes the reference; undo
// restores it; obstacles are placed, moved and deleted; presets apply; grid labels are
// rounded to the grid step; the studio paints the same scene as the renderer.
#include <qcustomplot.h>

#include <QUndoStack>
#include <QWheelEvent>
#include <spacearm/dynamics.hpp>
#include <spacearm/reach.hpp>
#include <spacearm/render/drawing.hpp>
#include <spacearm/ui/scene_view.hpp>
#include <spacearm/ui/theme.hpp>
#include <spacearm/ui/designer_canvas.hpp>
#include <spacearm/ui/parameter_editor.hpp>
#include <spacearm/ui/trajectory_designer.hpp>
#include <spacearm/ui/design_plane.hpp>
#include <spacearm/spatial_simulation.hpp>

#include "ui_test_support.hpp"

using namespace spacearm;
using namespace spacearm::ui;

namespace {

QPoint px(const DesignerCanvas* c, const Vector2d& p) { return c->toScreen(p).toPoint(); }

void drag(DesignerCanvas* c, const Vector2d& from, const Vector2d& to) {
  const QPoint a = px(c, from), b = px(c, to);
  QTest::mousePress(c, Qt::LeftButton, Qt::NoModifier, a);
  for (int k = 1; k <= 8; ++k) {
    const QPoint p = a + (b - a) * k / 8;
    QMouseEvent move(QEvent::MouseMove, QPointF(p), c->mapToGlobal(QPointF(p)), Qt::NoButton, Qt::LeftButton,
                     Qt::NoModifier);
    QApplication::sendEvent(c, &move);
  }
  QTest::mouseRelease(c, Qt::LeftButton, Qt::NoModifier, b);
}

}  // namespace

class TestDesigner : public QObject {
  Q_OBJECT
 private Q_SLOTS:
  void addDragUndoWaypoint() {
    test::Fixture f(true);
    QVERIFY(f.w().openFile(test::paperPath()));
    f.w().showDesigner();
    DesignerCanvas* canvas = f.w().designer()->canvas();
    QTRY_VERIFY(canvas->isVisible());
    canvas->fitReference();
    QUndoStack* undo = f.doc().undoStack();
    const Scenario original = f.doc().scenario();
    QCOMPARE(original.reference.type, std::string("square"));
    QVERIFY(canvas->reach().has_value());
    QVERIFY(!canvas->violation().has_value());

    // Add: a click in waypoint mode turns the square into a polyline and appends a point.
    const Vector2d start = endEffector(original.system, original.initial.q);
    const Vector2d p = start + Vector2d(-0.05, -0.25);
    canvas->setMode(DesignerCanvas::Mode::AddWaypoint);
    QTest::mouseClick(canvas, Qt::LeftButton, Qt::NoModifier, px(canvas, p));
    const Scenario added = f.doc().scenario();
    QCOMPARE(added.reference.type, std::string("polyline"));
    QCOMPARE(int(added.reference.waypoints.size()), 5);  // the square's four corners, then the new point
    QVERIFY((added.reference.waypoints.back() - p).norm() < 0.01);
    // The square's timing survives the conversion: the same motion up to the last corner.
    auto ref_square = makeReference(original);
    auto ref_added = makeReference(added);
    for (double t : {2.5, 7.5, 12.5, 17.5}) QVERIFY((ref_square->at(t).p - ref_added->at(t).p).norm() < 1e-9);
    QVERIFY(ref_added->duration() > ref_square->duration());
    QCOMPARE(f.doc().scenario().simulation.duration, ref_added->duration());  // the run covers it

    // Drag the new waypoint.
    canvas->setMode(DesignerCanvas::Mode::Select);
    const int steps_before = undo->index();
    const Vector2d q = p + Vector2d(0.04, 0.03);
    drag(canvas, added.reference.waypoints.back(), q);
    QCOMPARE(undo->index(), steps_before + 1);  // one drag, one undo step
    const Scenario dragged = f.doc().scenario();
    QVERIFY((dragged.reference.waypoints.back() - q).norm() < 0.01);
    auto ref_dragged = makeReference(dragged);
    const double t_end = ref_dragged->duration() - dragged.reference.hold;
    QVERIFY((ref_dragged->at(t_end).p - ref_added->at(ref_added->duration()).p).norm() > 0.02);

    // Undo restores the reference step by step.
    undo->undo();
    QCOMPARE(QString::fromStdString(scenarioToJson(f.doc().scenario())), QString::fromStdString(scenarioToJson(added)));
    undo->undo();
    QCOMPARE(QString::fromStdString(scenarioToJson(f.doc().scenario())),
             QString::fromStdString(scenarioToJson(original)));
    QCOMPARE(canvas->scenario().reference.type, std::string("square"));
    QVERIFY(!f.doc().isModified());
    undo->redo();
    undo->redo();
    QVERIFY((f.doc().scenario().reference.waypoints.back() - q).norm() < 0.01);
  }

  void aSpatialReferencesStandInIsItsPathInItsPlane_data() {
    QTest::addColumn<QString>("file");
    QTest::addColumn<QString>("type");
    QTest::newRow("square") << QStringLiteral("spatial_square.json") << QString();
    QTest::newRow("square, clockwise in a tilted plane")
        << QStringLiteral("spatial_square.json") << QStringLiteral("tilted");
    QTest::newRow("circle") << QStringLiteral("spatial_square.json") << QStringLiteral("circle");
  }
  void aSpatialReferencesStandInIsItsPathInItsPlane() {
    // The planar stand-in, laid back into the plane, is the spatial reference's motion; and
    // what the designer puts back of an unedited stand-in is the scenario it came from.
    QFETCH(QString, file);
    QFETCH(QString, type);
    std::vector<std::string> sets;
    if (type == QLatin1String("tilted"))
      sets = {"reference.first_axis=[0.6, 0, 0.8]", "reference.second_axis=[0, -1, 0]"};
    const QString path = QFileInfo(test::paperPath()).dir().filePath(file);
    Scenario s = loadScenario(path.toStdString(), sets);
    if (type == QLatin1String("circle")) {
      s.reference.type = "circle";
      s.reference.radius = 0.1;
      s.reference.second_axis = Vector3d(0, 0, -1);  // clockwise as seen from +y
    }
    QVERIFY(designsInPlane(s));
    const DesignPlane plane = designPlaneOf(s);
    QVERIFY(std::abs(plane.e1.norm() - 1) < 1e-12 && std::abs(plane.e1.dot(plane.e2)) < 1e-12);
    const Scenario stand_in = planarStandIn(s, plane);
    QVERIFY(!stand_in.spatial);
    const auto spatial = makeSpatialReference(s);
    const auto planar = makeReference(stand_in);
    QCOMPARE(planar->duration(), spatial->duration());
    for (double t = 0; t <= spatial->duration(); t += 0.37) {
      const Vector3d world = plane.world(planar->at(t).p);
      QVERIFY2((world - spatial->at(t).p).norm() < 1e-9,
               qPrintable(QStringLiteral("t = %1: %2 m apart").arg(t).arg((world - spatial->at(t).p).norm())));
    }
    const Scenario back = fromPlanarStandIn(s, stand_in, plane);
    const auto again = makeSpatialReference(back);
    for (double t = 0; t <= spatial->duration(); t += 0.37) QVERIFY((again->at(t).p - spatial->at(t).p).norm() < 1e-9);
  }

  void aSpatialPolylinesStandInIsItsProjectionAndComesBackWhole() {
    // spatial_polyline.json's points do not lie in one plane: the stand-in holds their
    // projections onto the best-fit plane; put back unedited, every point is where it was.
    const Scenario s = loadScenario(
        QFileInfo(test::paperPath()).dir().filePath(QStringLiteral("spatial_polyline.json")).toStdString());
    const DesignPlane plane = designPlaneOf(s);
    const Vector3d normal = plane.e1.cross(plane.e2);
    const Scenario stand_in = planarStandIn(s, plane);
    const auto& w = s.reference.spatial_waypoints;
    QCOMPARE(stand_in.reference.waypoints.size(), w.size());
    double off_plane = 0;
    for (size_t i = 0; i < w.size(); ++i) {
      const Vector3d projected = w[i] - (w[i] - plane.origin).dot(normal) * normal;
      QVERIFY((plane.world(stand_in.reference.waypoints[i]) - projected).norm() < 1e-12);
      off_plane = std::max(off_plane, std::abs((w[i] - plane.origin).dot(normal)));
    }
    QVERIFY(off_plane > 1e-3);  // the case is a real one
    QCOMPARE(scenarioToJson(fromPlanarStandIn(s, stand_in, plane)), scenarioToJson(s));
    // A waypoint moved goes on the plane; the others stay off it.
    Scenario moved = stand_in;
    moved.reference.waypoints[1] += Vector2d(0.01, 0);
    const Scenario back = fromPlanarStandIn(s, moved, plane);
    QVERIFY(std::abs((back.reference.spatial_waypoints[1] - plane.origin).dot(normal)) < 1e-12);
    QVERIFY(back.reference.spatial_waypoints[0] == w[0] && back.reference.spatial_waypoints[2] == w[2]);
  }

  void spatialWaypointsArePlacedOnTheReferencesPlane() {
    test::Fixture f(true);
    const QString path = QFileInfo(test::paperPath()).dir().filePath(QStringLiteral("spatial_square.json"));
    QVERIFY(f.w().openFile(path));
    f.w().showDesigner();
    TrajectoryDesigner* designer = f.w().designer();
    DesignerCanvas* canvas = designer->canvas();
    QTRY_VERIFY(canvas->isVisible());
    QVERIFY(canvas->isEnabled());
    QVERIFY(designer->designPlane().has_value());
    const DesignPlane plane = *designer->designPlane();
    canvas->fitReference();
    const Scenario original = f.doc().scenario();
    const auto square = makeSpatialReference(original);
    // A click in waypoint mode turns the square into a polyline through its corners, on its
    // plane, and appends the point clicked, on the plane too.
    const Vector2d p = plane.inPlane(square->at(0).p) + Vector2d(0.05, -0.06);
    canvas->setMode(DesignerCanvas::Mode::AddWaypoint);
    QTest::mouseClick(canvas, Qt::LeftButton, Qt::NoModifier, px(canvas, p));
    const Scenario added = f.doc().scenario();
    QCOMPARE(added.reference.type, std::string("polyline"));
    QCOMPARE(int(added.reference.spatial_waypoints.size()), 5);  // the four corners, then the new point
    const Vector3d normal = plane.e1.cross(plane.e2);
    for (const Vector3d& w : added.reference.spatial_waypoints)
      QVERIFY(std::abs((w - plane.origin).dot(normal)) < 1e-12);
    QVERIFY((added.reference.spatial_waypoints.back() - plane.world(p)).norm() < 0.01);
    // The square's motion up to its last corner is kept.
    const auto polyline = makeSpatialReference(added);
    for (double t : {2.5, 7.5, 12.5, 17.5}) QVERIFY((polyline->at(t).p - square->at(t).p).norm() < 1e-9);
    // The plane stays while the polyline is edited: a drag moves the new point within it.
    canvas->setMode(DesignerCanvas::Mode::Select);
    QVERIFY(designer->designPlane() == plane);
    const Vector2d q = p + Vector2d(0.03, 0.02);
    drag(canvas, p, q);
    const Scenario dragged = f.doc().scenario();
    QVERIFY((dragged.reference.spatial_waypoints.back() - plane.world(q)).norm() < 0.01);
    QVERIFY(designer->designPlane() == plane);
    // Undo twice: the square again, in its own plane.
    f.doc().undoStack()->undo();
    f.doc().undoStack()->undo();
    QCOMPARE(scenarioToJson(f.doc().scenario()), scenarioToJson(original));
    QCOMPARE(canvas->scenario().reference.type, std::string("square"));
    // A spatial joint-space reference has no path in a plane: the canvas is off and says so.
    Scenario joint = original;
    joint.reference.type = "joint";
    joint.reference.target_joints = VectorXd::Zero(6);
    QVERIFY(f.doc().apply(joint, QStringLiteral("joint")));
    QVERIFY(!canvas->isEnabled());
    QVERIFY(!designer->designPlane());
  }

  void deleteWaypointWithTheKeyboard() {
    test::Fixture f(true);
    QVERIFY(f.w().openFile(test::paperPath()));
    f.w().showDesigner();
    DesignerCanvas* canvas = f.w().designer()->canvas();
    canvas->fitReference();
    Scenario s = f.doc().scenario();
    QVERIFY(DesignerCanvas::toPolyline(s));
    QVERIFY(f.doc().apply(s, QStringLiteral("to polyline")));
    const int n = int(f.doc().scenario().reference.waypoints.size());
    QCOMPARE(n, 4);
    const Vector2d w1 = f.doc().scenario().reference.waypoints[1];
    QTest::mouseClick(canvas, Qt::LeftButton, Qt::NoModifier, px(canvas, w1));
    QCOMPARE(canvas->selection().kind, DesignerCanvas::ItemKind::Waypoint);
    QCOMPARE(canvas->selection().index, 1);
    QTest::keyClick(canvas, Qt::Key_Delete);
    QCOMPARE(int(f.doc().scenario().reference.waypoints.size()), n - 1);
    f.doc().undoStack()->undo();
    QCOMPARE(int(f.doc().scenario().reference.waypoints.size()), n);
  }

  void obstaclesArePlacedMovedAndResized() {
    test::Fixture f(true);
    QVERIFY(f.w().openFile(test::paperPath()));
    f.w().showDesigner();
    DesignerCanvas* canvas = f.w().designer()->canvas();
    canvas->fitReference();
    const Vector2d c(1.25, 0.45);
    canvas->setMode(DesignerCanvas::Mode::AddObstacle);
    QTest::mouseClick(canvas, Qt::LeftButton, Qt::NoModifier, px(canvas, c));
    QCOMPARE(int(f.doc().scenario().reference.planner.obstacles.size()), 1);
    const Obstacle o = f.doc().scenario().reference.planner.obstacles[0];
    QVERIFY((o.centre - c).norm() < 0.01);
    canvas->setMode(DesignerCanvas::Mode::Select);
    drag(canvas, o.centre, o.centre + Vector2d(0.05, 0));
    QVERIFY((f.doc().scenario().reference.planner.obstacles[0].centre - (c + Vector2d(0.05, 0))).norm() < 0.01);
    // Drag the rim outward: the radius grows.
    const Obstacle moved = f.doc().scenario().reference.planner.obstacles[0];
    drag(canvas, moved.centre + Vector2d(moved.radius, 0), moved.centre + Vector2d(moved.radius + 0.04, 0));
    QVERIFY(f.doc().scenario().reference.planner.obstacles[0].radius > moved.radius + 0.03);
    canvas->deleteSelection();
    QCOMPARE(int(f.doc().scenario().reference.planner.obstacles.size()), 0);
  }

  void gridLabelsAreRoundedToTheStep() {
    // Steps as the canvas picks them (1, 2 or 5 times a power of ten), views starting
    // anywhere: every label is a multiple of the step as written, and zero reads 0.
    int zeros = 0, checked = 0;
    for (double step : {0.001, 0.002, 0.005, 0.01, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 20.0}) {
      for (int k = 0; k < 40; ++k) {
        const double lo = -step * (0.37 * k + 0.13), hi = lo + 13.7 * step;
        const auto ticks = DesignerCanvas::gridTicks(lo, hi, step);
        QVERIFY(!ticks.empty());
        QVERIFY(ticks.front().value <= lo + step && ticks.back().value >= hi - step);
        for (const auto& t : ticks) {
          bool ok = false;
          const double shown = t.label.toDouble(&ok);
          QVERIFY2(ok, qPrintable(t.label));
          QVERIFY2(!t.label.contains(QLatin1Char('e')), qPrintable(t.label));
          const double multiple = std::round(t.value / step) * step;
          QVERIFY2(std::abs(shown - multiple) < 1e-9 * step,
                   qPrintable(QStringLiteral("%1 for %2, step %3").arg(t.label).arg(t.value).arg(step)));
          if (std::abs(t.value) < 1e-6 * step) {
            QCOMPARE(t.label, QStringLiteral("0"));
            ++zeros;
          }
          ++checked;
        }
      }
    }
    QVERIFY(zeros > 100);
    qInfo("%d labels checked, %d at zero", checked, zeros);
  }

  void gridLabelsNeverOverlapAtAnyZoom() {
    // At the bottom-left corner the x row and the y column meet: no label may cover another.
    test::Fixture f(true);
    QVERIFY(f.w().openFile(test::paperPath()));
    f.w().showDesigner();
    DesignerCanvas* canvas = f.w().designer()->canvas();
    QTRY_VERIFY(canvas->isVisible());
    canvas->fitReference();
    const QRectF area(0, 0, canvas->width(), canvas->height());
    int views = 0;
    for (int notch : {0, 120, 120, 120, 240, 360, -1200, -480, -480}) {
      if (notch) {
        const QPointF at(canvas->width() * 0.3, canvas->height() * 0.7);
        QWheelEvent wheel(at, canvas->mapToGlobal(at), QPoint(), QPoint(0, notch), Qt::NoButton, Qt::NoModifier,
                          Qt::NoScrollPhase, false);
        QApplication::sendEvent(canvas, &wheel);
      }
      const auto labels = canvas->gridLabels();
      int xs = 0, ys = 0;
      for (std::size_t i = 0; i < labels.size(); ++i) {
        (labels[i].x_axis ? xs : ys)++;
        QVERIFY2(area.contains(labels[i].box), qPrintable(labels[i].text));
        for (std::size_t j = 0; j < i; ++j)
          QVERIFY2(!labels[i].box.intersects(labels[j].box),
                   qPrintable(QStringLiteral("%1 covers %2 at a grid step of %3 m")
                                  .arg(labels[i].text, labels[j].text)
                                  .arg(canvas->gridStep())));
      }
      QVERIFY2(xs >= 2 && ys >= 2, qPrintable(QStringLiteral("%1 x and %2 y labels").arg(xs).arg(ys)));
      ++views;
    }
    QCOMPARE(views, 9);
  }

  void presetsAndReachWarning() {
    test::Fixture f(true);
    f.w().showDesigner();
    TrajectoryDesigner* d = f.w().designer();
    d->applyPreset(QStringLiteral("circle"));
    QCOMPARE(f.doc().scenario().reference.type, std::string("circle"));
    QVERIFY(d->canvas()->reference());
    QCOMPARE(f.doc().scenario().simulation.duration, d->canvas()->reference()->duration());
    d->applyPreset(QStringLiteral("paper_square"));
    QCOMPARE(f.doc().scenario().reference.type, std::string("square"));
    QCOMPARE(f.doc().scenario().simulation.duration, 22.0);
    QVERIFY(!d->canvas()->violation());
    // Outward (+x first): out of reach soon after the start, and the designer says where.
    QVERIFY(d->referenceEditor()->commit(QStringLiteral("reference.heading_deg"), QStringLiteral("0")));
    QVERIFY(d->canvas()->violation().has_value());
    QVERIFY(d->canvas()->violation()->t < 1.0);
    // The time-law preview follows the reference.
    QVERIFY(d->timeLawPlot()->graph(0)->dataCount() > 100);
  }

  /// The studio paints the same drawing the off-screen renderer rasterises: the satellite,
  /// the arm, the annulus, an obstacle and the paths land on the same pixels in the same
  /// colours, edges aside.
  void qpainterAndTheRendererDrawTheSameScene() {
    const Scenario s = loadScenario(test::paperPath().toStdString());
    render::SceneContent c;
    c.system = s.system;
    c.q = s.initial.q;
    c.reach = computeReach(s.system, s.initial.q);
    c.obstacles = {Obstacle{Vector2d(1.3, -0.1), 0.08}};
    const Vector2d ee = endEffector(s.system, s.initial.q);
    c.reference = {ee, ee + Vector2d(0.2, 0), ee + Vector2d(0.2, -0.2), ee + Vector2d(0, -0.2), ee};
    c.trace = {ee, ee + Vector2d(0.1, 0.01), ee + Vector2d(0.2, -0.05)};
    const int w = 640, h = 480;
    const render::View view = render::fitView(c, w, h);
    render::OffscreenRenderer renderer(w, h);
    render::Decorations deco;
    deco.scale_bar = false;  // text aside: the typefaces' sizes differ
    const render::Image gl = renderer.render(c, view, deco);
    QImage painted(w, h, QImage::Format_RGBA8888);
    painted.fill(theme::fromRgba(render::Palette::background));
    {
      QPainter p(&painted);
      paintDrawing(p, render::sceneDrawing(c, view, w, h, render::SceneLayers{true, false}));
    }
    int differing = 0, onSatellite = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const std::uint32_t a = gl.pixel(x, y);
        const QColor b = painted.pixelColor(x, y);
        const int d = std::max({std::abs(int(a >> 24) - b.red()), std::abs(int((a >> 16) & 0xFF) - b.green()),
                                std::abs(int((a >> 8) & 0xFF) - b.blue())});
        differing += d > 48;
        onSatellite += a == render::Palette::satellite;
      }
    QVERIFY2(onSatellite > 500, "the satellite's face should fill part of the view");
    QVERIFY2(differing < w * h / 500, qPrintable(QString("%1 of %2 pixels differ").arg(differing).arg(w * h)));
  }
};

QTEST_MAIN(TestDesigner)
#include "tst_designer.moc"
