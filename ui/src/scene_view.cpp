#include <QElapsedTimer>
#include <QFontMetricsF>
#include <QMouseEvent>
#include <QPainter>
#include <QPainterPath>
#include <QResizeEvent>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>
#include <spacearm/ui/run_slot.hpp>
#include <spacearm/ui/scene_view.hpp>
#include <spacearm/ui/theme.hpp>

#include <spacearm/render/drawing.hpp>

namespace spacearm::ui {

namespace {

QColor pal(std::uint32_t rgba) { return theme::fromRgba(rgba); }

QPointF pt(const Vector2d& v) { return QPointF(v.x(), v.y()); }

QPolygonF polygon(const std::vector<Vector2d>& pts) {
  QPolygonF poly;
  poly.reserve(int(pts.size()));
  for (const auto& v : pts) poly << pt(v);
  return poly;
}

/// The view and pixel size that put the scene where `to_px` (metres to pixels, y up, no
/// rotation) puts it, in a canvas of `size`.
render::View viewOf(const QTransform& to_px, const QSize& size) {
  const double s = to_px.m11();
  render::View v;
  v.width_m = size.width() / s;
  v.centre = Vector2d((0.5 * size.width() - to_px.dx()) / s, (to_px.dy() - 0.5 * size.height()) / s);
  return v;
}

/// Appends an end effector's points to a trace: a point is kept once the end effector moved
/// a fraction of a millimetre from the last one kept, a pixel's fraction even in a close-up;
/// the newest point is always there, as a provisional last point that the next one
/// replaces. Fast controllers send thousands of samples, and the trace is drawn at every frame.
template <class Point>
void appendThinned(std::vector<Point>& trace, bool& provisional, const std::vector<Point>& points) {
  constexpr double kTraceResolution = 4e-4;  // [m]
  for (const Point& p : points) {
    if (provisional) trace.pop_back();
    provisional = !trace.empty() && (p - trace.back()).norm() < kTraceResolution;
    trace.push_back(p);
  }
}

QImage toQImage(const render::Image& img, qreal dpr) {
  QImage q(img.rgba.data(), img.width, img.height, img.width * 4, QImage::Format_RGBA8888);
  QImage frame = q.copy();
  frame.setDevicePixelRatio(dpr);
  return frame;
}

}  // namespace

void paintDrawing(QPainter& p, const render::Drawing& drawing) {
  p.save();
  p.setRenderHint(QPainter::Antialiasing);
  for (const render::Shape& s : drawing.shapes) {
    const QColor c = pal(s.colour);
    switch (s.kind) {
      case render::Shape::Kind::Triangle:
      case render::Shape::Kind::Convex:
        p.setPen(Qt::NoPen);
        p.setBrush(c);
        p.drawPolygon(polygon(s.points));
        break;
      case render::Shape::Kind::Segment:
      case render::Shape::Kind::Polyline:
      case render::Shape::Kind::Dashed: {
        const bool round = s.kind == render::Shape::Kind::Polyline && s.round;
        QPen pen(c, s.width, Qt::SolidLine, round ? Qt::RoundCap : Qt::FlatCap, round ? Qt::RoundJoin : Qt::BevelJoin);
        if (s.kind == render::Shape::Kind::Dashed && s.width > 0) pen.setDashPattern({s.dash / s.width, s.gap / s.width});
        p.setPen(pen);
        p.setBrush(Qt::NoBrush);
        p.drawPolyline(polygon(s.points));
        break;
      }
      case render::Shape::Kind::Disc:
        p.setPen(Qt::NoPen);
        p.setBrush(c);
        p.drawEllipse(pt(s.points[0]), s.radius, s.radius);
        break;
      case render::Shape::Kind::Ring: {
        QPainterPath ring;
        ring.addEllipse(pt(s.points[0]), s.radius, s.radius);
        ring.addEllipse(pt(s.points[0]), s.inner, s.inner);
        ring.setFillRule(Qt::OddEvenFill);
        p.setPen(Qt::NoPen);
        p.setBrush(c);
        p.drawPath(ring);
        break;
      }
    }
  }
  QFont f = p.font();
  f.setPointSizeF(8);
  p.setFont(f);
  const QFontMetricsF fm(f);
  for (const render::SceneLabel& l : drawing.labels) {
    const QString text = QString::fromStdString(l.text);
    p.setPen(pal(l.colour));
    p.drawText(QPointF(l.bottom_centre.x() - 0.5 * fm.horizontalAdvance(text), l.bottom_centre.y()), text);
  }
  p.restore();
}

void paintSystem(QPainter& p, const QTransform& to_px, const QSize& size, const SystemParams& sys, const VectorXd& q,
                 double alpha) {
  if (q.size() != sys.dofs() || size.isEmpty()) return;
  p.save();
  p.setOpacity(alpha);
  paintDrawing(p, render::systemDrawing(sys, q, viewOf(to_px, size), size.width(), size.height()));
  p.restore();
}

double satelliteRadius(const SystemParams& sys) {
  double r = 0;
  for (const auto& c : render::satelliteOutline(sys)) r = std::max(r, c.norm());
  return r;
}

/// Lives on the render thread and owns the OSMesa context (one per thread).
class SceneRenderWorker : public QObject {
  Q_OBJECT
 public:
  void render(const render::SceneContent& content, const render::View& view, int w, int h, qreal dpr) {
    renderWith(w, h, dpr, [&](render::OffscreenRenderer& r) { return r.render(content, view); });
  }
  void render(const render::SpatialSceneContent& content, const render::OrbitView& view, int w, int h, qreal dpr) {
    renderWith(w, h, dpr, [&](render::OffscreenRenderer& r) { return r.render(content, view, render::Decorations{}); });
  }
 Q_SIGNALS:
  void frameReady(const QImage& frame, double ms);
  void failed(const QString& why);

 private:
  /// A frame of w × h pixels from `draw` on this thread's renderer (made anew for a new size).
  template <class Draw>
  void renderWith(int w, int h, qreal dpr, Draw draw) {
    QElapsedTimer clock;
    clock.start();
    try {
      if (!renderer_ || renderer_->width() != w || renderer_->height() != h)
        renderer_ = std::make_unique<render::OffscreenRenderer>(w, h);
      Q_EMIT frameReady(toQImage(draw(*renderer_), dpr), clock.nsecsElapsed() / 1e6);
    } catch (const std::exception& e) {
      renderer_.reset();
      Q_EMIT failed(QString::fromStdString(e.what()));
    }
  }
  std::unique_ptr<render::OffscreenRenderer> renderer_;
};

SceneView::SceneView(QWidget* parent) : QWidget(parent) {
  setAttribute(Qt::WA_OpaquePaintEvent);
  setMinimumSize(260, 200);
  render_timer_.setSingleShot(true);
  render_timer_.setInterval(30);  // at most ~33 frames per second, whatever the batch rate
  connect(&render_timer_, &QTimer::timeout, this, &SceneView::renderNow);
  // Mesa's llvmpipe rasterizes on the render thread itself, before its first context: its
  // own helper threads (one per core) competed with the window's thread for the cores while
  // runs stream in, and held it off for up to 20 ms; a scene frame takes as long without them.
  if (!qEnvironmentVariableIsSet("LP_NUM_THREADS")) qputenv("LP_NUM_THREADS", "0");
  render_thread_ = new QThread(this);
  render_thread_->setObjectName(QStringLiteral("spacearm-render"));
  auto* worker = new SceneRenderWorker;
  worker->moveToThread(render_thread_);
  connect(render_thread_, &QThread::finished, worker, &QObject::deleteLater);
  connect(worker, &SceneRenderWorker::frameReady, this, &SceneView::onFrame, Qt::QueuedConnection);
  connect(worker, &SceneRenderWorker::failed, this, &SceneView::onRenderFailed, Qt::QueuedConnection);
  render_worker_ = worker;
  render_thread_->start();
  QMetaObject::invokeMethod(
      worker, [] { lowerCurrentThreadPriority(5); }, Qt::QueuedConnection);
}

SceneView::~SceneView() {
  if (render_thread_) {
    render_thread_->quit();
    render_thread_->wait();
  }
}

void SceneView::onFrame(const QImage& image, double ms) {
  render_busy_ = false;
  frame_ = image;
  render_ms_ = ms;
  update();
  if (render_pending_) {
    render_pending_ = false;
    renderNow();
  }
}

void SceneView::onRenderFailed(const QString& why) {
  render_busy_ = false;
  render_error_ = why;
  renderer_failed_ = true;  // no OSMesa context: draw with QPainter from now on
  renderNow();
}

bool SceneView::usesRenderer() const {
  return !renderer_failed_;
}

void SceneView::setScene(const Scenario& s, const std::vector<Vector2d>& reference_path) {
  spatial_.reset();
  trace3_[0].clear();
  trace3_[1].clear();
  system_ = s.system;
  q_ = s.initial.q;
  t_ = 0;
  reference_ = reference_path;
  obstacles_ = s.reference.planner.obstacles;
  inset_corner_ = -1;
  predicted_.clear();
  try {
    reach_ = computeReach(s.system, s.initial.q);
  } catch (const std::exception&) {
    reach_.reset();
  }
  // Frame: the reachable annulus, the satellite and the reference, with a margin.
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  auto grow = [&](double x, double y) {
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  };
  if (reach_) {
    grow(reach_->centre.x() - reach_->r_max, reach_->centre.y() - reach_->r_max);
    grow(reach_->centre.x() + reach_->r_max, reach_->centre.y() + reach_->r_max);
  }
  if (q_.size() >= 3) {
    const double r = satelliteRadius(s.system) + 0.05;
    grow(q_(0) - r, q_(1) - r);
    grow(q_(0) + r, q_(1) + r);
  }
  for (const auto& p : reference_) grow(p.x(), p.y());
  if (x0 > x1) {
    x0 = -1;
    x1 = 2;
    y0 = -1;
    y1 = 1;
  }
  view_centre_ = Vector2d((x0 + x1) / 2, (y0 + y1) / 2);
  fit_w_ = x1 - x0;
  fit_h_ = y1 - y0;
  refit();
  scheduleRender();
}

void SceneView::setSpatialScene(const Scenario& s, const std::vector<Vector3d>& reference_path) {
  // The camera stays where the user put it while the arm keeps its joints (a run, an edit).
  const bool keep_camera = spatial_ && s.spatial && spatial_->joints() == s.spatial->joints();
  spatial_ = s.spatial;
  system_ = SystemParams{};
  q_ = s.initial.q;
  t_ = 0;
  reference_.clear();
  predicted_.clear();
  reach_.reset();
  obstacles_.clear();
  reference3_ = reference_path;
  predicted3_.clear();
  spheres_ = s.reference.planner.spatial_obstacles;
  if (keep_camera)
    scheduleRender();
  else
    frameWhole();
}

void SceneView::setSpatialPredicted(std::vector<Vector3d> predicted) {
  predicted3_ = std::move(predicted);
  scheduleRender();
}

void SceneView::setOrbitView(const render::OrbitView& view) {
  orbit_ = view;
  orbit_.elevation_deg = std::clamp(orbit_.elevation_deg, -89.0, 89.0);
  orbit_.distance_m = std::clamp(orbit_.distance_m, 0.02, 500.0);
  scheduleRender();
}

void SceneView::frameWhole() {
  if (!spatial_ || q_.size() != spatial_->configurations()) return;
  framed_on_path_ = false;
  close_link_radius_ = 0;
  render::OrbitView v = orbit_;
  try {
    v = render::fitOrbitView(spatialContent(), orbit_, std::max(width(), 1), std::max(height(), 1));
  } catch (const std::exception&) {
  }
  setOrbitView(v);
}

void SceneView::framePath() {
  if (!spatial_) return;
  std::vector<Vector3d> pts = reference3_;
  for (const auto& tr : trace3_) pts.insert(pts.end(), tr.begin(), tr.end());
  if (pts.empty()) return;
  framed_on_path_ = true;
  Vector3d lo = pts[0], hi = pts[0];
  for (const Vector3d& p : pts) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  render::OrbitView v = orbit_;
  v.target = (lo + hi) / 2;
  // The path's bounding sphere at 0.4 of the narrower field of view's half-angle.
  const double radius = std::max(0.5 * (hi - lo).norm(), 0.01);
  const double half_v = 0.5 * v.field_of_view_deg * M_PI / 180.0;
  const double aspect = double(std::max(width(), 1)) / std::max(height(), 1);
  const double half = std::min(half_v, std::atan(std::tan(half_v) * aspect));
  v.distance_m = radius / std::sin(0.8 * half);
  // Thin geometry and no satellite, as in the snapshots' close-up, so that nothing hides the path.
  close_link_radius_ = 0.006 * v.distance_m;
  setOrbitView(v);
}

void SceneView::setConfiguration(const VectorXd& q, double t) {
  q_ = q;
  t_ = t;
  scheduleRender();
}

void SceneView::setPredicted(std::vector<Vector2d> predicted) {
  predicted_ = std::move(predicted);
  scheduleRender();
}

void SceneView::appendTrace(int lane, const std::vector<Vector2d>& points) {
  lane = std::clamp(lane, 0, 1);
  appendThinned(trace_[lane], trace_provisional_[lane], points);
  scheduleRender();
}

void SceneView::appendSpatialTrace(int lane, const std::vector<Vector3d>& points) {
  lane = std::clamp(lane, 0, 1);
  appendThinned(trace3_[lane], trace3_provisional_[lane], points);
  scheduleRender();
}

void SceneView::clearTraces() {
  for (int lane = 0; lane < 2; ++lane) {
    trace_[lane].clear();
    trace3_[lane].clear();
    trace_provisional_[lane] = trace3_provisional_[lane] = false;
  }
  predicted3_.clear();
  trace_visible_[0] = trace_visible_[1] = true;
  predicted_.clear();
  scheduleRender();
}

void SceneView::setLaneLabels(const QString& lane0, const QString& lane1) {
  labels_[0] = lane0;
  labels_[1] = lane1;
  update();
}

void SceneView::setTraceVisible(int lane, bool visible) {
  trace_visible_[std::clamp(lane, 0, 1)] = visible;
  scheduleRender();
  update();
}

const std::vector<Vector2d>& SceneView::shownTrace(int lane) const {
  static const std::vector<Vector2d> none;
  return trace_visible_[lane] ? trace_[lane] : none;
}

void SceneView::scheduleRender() {
  if (!render_timer_.isActive()) render_timer_.start();
}

QTransform SceneView::worldToPixels(const QSize& size) const {
  const double s = size.width() / view_width_;
  QTransform t;
  t.translate(size.width() / 2.0, size.height() / 2.0);
  t.scale(s, -s);
  t.translate(-view_centre_.x(), -view_centre_.y());
  return t;
}

render::SceneContent SceneView::content() const {
  render::SceneContent c;
  c.system = system_;
  c.q = q_;
  c.trace = shownTrace(0);
  c.trace_overlay = shownTrace(1);
  c.reference = reference_;
  c.predicted = predicted_;
  c.obstacles = obstacles_;
  c.reach = reach_;
  return c;
}

render::SpatialSceneContent SceneView::spatialContent() const {
  render::SpatialSceneContent c;
  c.system = *spatial_;
  c.q = q_;
  if (trace_visible_[0]) c.trace = trace3_[0];
  if (trace_visible_[1]) c.trace_overlay = trace3_[1];
  c.reference = reference3_;
  c.predicted = predicted3_;
  c.obstacles = spheres_;
  if (framed_on_path_) {
    c.link_radius_m = close_link_radius_;
    c.satellite = false;
  }
  return c;
}

render::View SceneView::view() const {
  render::View v;
  v.centre = view_centre_;
  v.width_m = view_width_;
  return v;
}

void SceneView::renderNow() {
  const qreal dpr = devicePixelRatioF();
  const QSize px(std::max(1, int(width() * dpr)), std::max(1, int(height() * dpr)));
  if (spatial_) {
    // In 3-D only through the renderer: without it, the view says why.
    if (renderer_failed_ || q_.size() != spatial_->configurations()) {
      frame_ = QImage();
      update();
      return;
    }
    if (render_busy_) {
      render_pending_ = true;
      return;
    }
    render_busy_ = true;
    auto* worker = static_cast<SceneRenderWorker*>(render_worker_);
    const int w = px.width(), h = px.height();
    QMetaObject::invokeMethod(
        worker, [worker, c = spatialContent(), v = orbit_, w, h, dpr] { worker->render(c, v, w, h, dpr); },
        Qt::QueuedConnection);
    return;
  }
  if (q_.size() != system_.dofs()) {
    frame_ = QImage();  // nothing to show but the background
    update();
    return;
  }
  if (!renderer_failed_) {
    if (render_busy_) {
      render_pending_ = true;  // drawn when the frame in progress arrives
      return;
    }
    render_busy_ = true;
    auto* worker = static_cast<SceneRenderWorker*>(render_worker_);
    const int w = px.width(), h = px.height();
    QMetaObject::invokeMethod(
        worker, [worker, c = content(), v = view(), w, h, dpr] { worker->render(c, v, w, h, dpr); }, Qt::QueuedConnection);
    return;
  }
  // Without an OpenGL context: the same drawing, painted with QPainter.
  QElapsedTimer clock;
  clock.start();
  QImage img(px, QImage::Format_ARGB32_Premultiplied);
  img.setDevicePixelRatio(dpr);
  img.fill(pal(render::Palette::background));
  QPainter p(&img);
  try {
    paintDrawing(p, render::sceneDrawing(content(), view(), width(), height()));
  } catch (const std::exception&) {
  }
  p.end();
  frame_ = img;
  render_ms_ = clock.nsecsElapsed() / 1e6;
  update();
}

void SceneView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  if (frame_.isNull()) {
    p.fillRect(rect(), pal(render::Palette::background));
  } else {
    p.drawImage(rect(), frame_);
  }
  // Overlays: time, lanes, scale bar.
  p.setRenderHint(QPainter::Antialiasing);
  QFont f = font();
  f.setPointSizeF(9);
  p.setFont(f);
  p.setPen(theme::text());
  p.drawText(QRect(10, 8, 300, 18), Qt::AlignLeft | Qt::AlignVCenter, tr("t = %1 s").arg(t_, 0, 'f', 2));
  int y = 30;
  for (int lane = 0; lane < 2; ++lane) {
    if (labels_[lane].isEmpty() || !trace_visible_[lane]) continue;
    p.setPen(QPen(lane == 0 ? pal(render::Palette::trace) : pal(render::Palette::trace_overlay), 3));
    p.drawLine(12, y + 7, 30, y + 7);
    p.setPen(theme::text());
    p.drawText(QRect(36, y, 260, 16), Qt::AlignLeft | Qt::AlignVCenter, labels_[lane]);
    y += 18;
  }
  p.setPen(QPen(pal(render::Palette::reference), 1.5, Qt::DashLine));
  p.drawLine(12, y + 7, 30, y + 7);
  p.setPen(theme::text());
  p.drawText(QRect(36, y, 260, 16), Qt::AlignLeft | Qt::AlignVCenter, tr("reference"));
  if (spatial_) {
    p.setPen(theme::dimText());
    if (renderer_failed_)
      p.drawText(rect().adjusted(20, 0, -20, 0), Qt::AlignCenter | Qt::TextWordWrap,
                 tr("The 3-D scene needs the off-screen renderer, which could not start: %1").arg(render_error_));
    else
      // Elided where the view is narrow, so that it never runs past the edge.
      p.drawText(QRect(10, height() - 24, width() - 20, 16), Qt::AlignLeft | Qt::AlignVCenter,
                 p.fontMetrics().elidedText(
                     tr("drag: turn \u00b7 right drag: move \u00b7 wheel: zoom \u00b7 double click: %1")
                         .arg(framed_on_path_ ? tr("whole system") : tr("close-up of the path")),
                     Qt::ElideRight, width() - 20));
    return;
  }
  paintInset(p);
  if (usesRenderer()) return;  // the renderer draws its own scale bar
  // Scale bar: a round length near a fifth of the width.
  const double m_per_px = view_width_ / std::max(width(), 1);
  const double target = m_per_px * width() / 5.0;
  const double mag = std::pow(10.0, std::floor(std::log10(target)));
  double len = mag;
  for (double k : {1.0, 2.0, 5.0})
    if (k * mag <= target) len = k * mag;
  const int bar = int(len / m_per_px);
  const int bx = width() - bar - 16, by = height() - 16;
  p.setPen(QPen(theme::text(), 1.5));
  p.drawLine(bx, by, bx + bar, by);
  p.drawLine(bx, by - 4, bx, by + 1);
  p.drawLine(bx + bar, by - 4, bx + bar, by + 1);
  p.drawText(QRect(bx, by - 20, bar, 16), Qt::AlignCenter, len >= 1 ? tr("%1 m").arg(len) : tr("%1 cm").arg(len * 100));
}

void SceneView::paintInset(QPainter& p) {
  // A close-up of the reference and the traces: the path is small beside the satellite.
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  auto grow = [&](const Vector2d& v) {
    x0 = std::min(x0, v.x());
    x1 = std::max(x1, v.x());
    y0 = std::min(y0, v.y());
    y1 = std::max(y1, v.y());
  };
  for (const auto& v : reference_) grow(v);
  if (reference_.empty())
    for (const auto& tr : trace_)
      for (const auto& v : tr) grow(v);
  if (x0 > x1) return;
  const double span = std::max({x1 - x0, y1 - y0, 0.02});
  if (span > 0.3 * view_width_) return;  // large enough in the main view
  const int side = int(std::min(width() * 0.40, height() * 0.48));
  if (side < 90) return;
  // The corner (bar the legend's) farthest from the arm's tip and the satellite.
  const QTransform main = worldToPixels(size());
  std::vector<QPointF> avoid;
  if (q_.size() == system_.dofs()) {
    try {
      const Kinematics k = kinematics(system_, q_);
      avoid.push_back(main.map(QPointF(k.ee.x(), k.ee.y())));
      avoid.push_back(main.map(QPointF(k.base.x(), k.base.y())));
      for (const auto& j : k.joints) avoid.push_back(main.map(QPointF(j.x(), j.y())));
    } catch (const std::exception&) {
    }
  }
  const QRect corners[3] = {QRect(width() - side - 10, height() - side - 34, side, side),
                            QRect(10, height() - side - 34, side, side), QRect(width() - side - 10, 10, side, side)};
  // Chosen once per scene (the initial configuration), so it does not jump during a run.
  if (inset_corner_ < 0 || inset_size_ != size()) {
    inset_size_ = size();
    inset_corner_ = 0;
    double best = -1;
    for (int i = 0; i < 3; ++i) {
      const QRect& r = corners[i];
      double d = 1e300;
      for (const QPointF& a : avoid) {
        const double dx = std::max({r.left() - a.x(), 0.0, a.x() - r.right()});
        const double dy = std::max({r.top() - a.y(), 0.0, a.y() - r.bottom()});
        d = std::min(d, std::hypot(dx, dy));
      }
      if (d > best + 1) {
        best = d;
        inset_corner_ = i;
      }
    }
  }
  const QRect box = corners[inset_corner_];
  const double s = (side - 16) / (span * 1.3);  // px per metre
  const Vector2d c((x0 + x1) / 2, (y0 + y1) / 2);
  QTransform to_px;
  to_px.translate(box.center().x(), box.center().y());
  to_px.scale(s, -s);
  to_px.translate(-c.x(), -c.y());

  // Where the close-up sits in the main view.
  const double half = span * 1.3 / 2;
  const QRectF area(main.map(QPointF(c.x() - half, c.y() + half)), main.map(QPointF(c.x() + half, c.y() - half)));
  p.setPen(QPen(QColor(0xd8, 0xdd, 0xe6, 140), 1, Qt::DashLine));
  p.setBrush(Qt::NoBrush);
  p.drawRect(area.normalized());

  p.save();
  p.setPen(QPen(QColor(0x3a, 0x44, 0x54), 1));
  p.setBrush(QColor(0x0b, 0x0e, 0x14, 235));
  p.drawRoundedRect(QRectF(box).adjusted(-0.5, -0.5, 0.5, 0.5), 4, 4);
  p.setClipRect(box.adjusted(1, 1, -1, -1));
  auto polyline = [&](const std::vector<Vector2d>& pts, const QPen& pen) {
    if (pts.size() < 2) return;
    QPolygonF poly;
    poly.reserve(int(pts.size()));
    for (const auto& v : pts) poly << to_px.map(QPointF(v.x(), v.y()));
    p.setPen(pen);
    p.drawPolyline(poly);
  };
  for (const auto& o : obstacles_) {
    QColor fill = pal(render::Palette::obstacle);
    fill.setAlpha(90);
    p.setPen(QPen(pal(render::Palette::obstacle).lighter(130), 1.2));
    p.setBrush(fill);
    p.drawEllipse(to_px.map(QPointF(o.centre.x(), o.centre.y())), o.radius * s, o.radius * s);
  }
  p.setBrush(Qt::NoBrush);
  polyline(reference_, QPen(pal(render::Palette::reference), 1.4, Qt::DashLine));
  polyline(shownTrace(1), QPen(pal(render::Palette::trace_overlay), 3.4));  // underneath, wider: both show where they coincide
  polyline(shownTrace(0), QPen(pal(render::Palette::trace), 1.6));
  polyline(predicted_, QPen(pal(render::Palette::predicted), 2.0));
  if (q_.size() == system_.dofs()) {
    try {
      const Vector2d ee = endEffector(system_, q_);
      const QPointF e = to_px.map(QPointF(ee.x(), ee.y()));
      p.setPen(QPen(Qt::white, 1.2));
      p.setBrush(pal(render::Palette::end_effector));
      p.drawEllipse(e, 4.5, 4.5);
    } catch (const std::exception&) {
    }
  }
  p.setClipping(false);
  // Its own scale bar and title.
  const double target = (side * 0.3) / s;
  const double mag = std::pow(10.0, std::floor(std::log10(target)));
  double len = mag;
  for (double k : {1.0, 2.0, 5.0})
    if (k * mag <= target) len = k * mag;
  const int bar = int(len * s);
  const int bx = box.right() - bar - 10, by = box.bottom() - 10;
  p.setPen(QPen(theme::text(), 1.3));
  p.drawLine(bx, by, bx + bar, by);
  p.drawLine(bx, by - 3, bx, by + 1);
  p.drawLine(bx + bar, by - 3, bx + bar, by + 1);
  QFont f = font();
  f.setPointSizeF(8);
  p.setFont(f);
  p.drawText(QRect(bx - 20, by - 17, bar + 40, 14), Qt::AlignCenter,
             len >= 0.01 ? tr("%1 cm").arg(len * 100) : tr("%1 mm").arg(len * 1000));
  p.setPen(theme::dimText());
  p.drawText(QRect(box.left() + 8, box.top() + 4, side - 16, 14), Qt::AlignLeft | Qt::AlignVCenter,
             tr("end effector, close-up ×%1").arg(int(std::round(s / (width() / view_width_)))));
  p.restore();
}

void SceneView::refit() {
  const double aspect = double(std::max(width(), 1)) / std::max(height(), 1);
  view_width_ = std::max({fit_w_, fit_h_ * aspect, 1e-3}) * 1.08;
}

void SceneView::mousePressEvent(QMouseEvent* event) {
  if (!spatial_) return QWidget::mousePressEvent(event);
  drag_from_ = event->position().toPoint();
  drag_button_ = event->button();
}

void SceneView::mouseMoveEvent(QMouseEvent* event) {
  if (!spatial_ || drag_button_ == Qt::NoButton) return QWidget::mouseMoveEvent(event);
  const QPoint to = event->position().toPoint(), d = to - drag_from_;
  drag_from_ = to;
  render::OrbitView v = orbit_;
  if (drag_button_ == Qt::LeftButton) {
    v.azimuth_deg -= 0.4 * d.x();
    v.elevation_deg += 0.4 * d.y();
  } else {
    // The target moves with the pointer: across the image plane, by the metres a pixel
    // spans at the target's distance.
    const double az = v.azimuth_deg * M_PI / 180.0, el = v.elevation_deg * M_PI / 180.0;
    const Vector3d right(-std::sin(az), std::cos(az), 0);
    const Vector3d up(-std::sin(el) * std::cos(az), -std::sin(el) * std::sin(az), std::cos(el));
    const double m_per_px =
        2 * v.distance_m * std::tan(0.5 * v.field_of_view_deg * M_PI / 180.0) / std::max(height(), 1);
    v.target += m_per_px * (-d.x() * right + d.y() * up);
  }
  setOrbitView(v);
}

void SceneView::mouseReleaseEvent(QMouseEvent* event) {
  drag_button_ = Qt::NoButton;
  QWidget::mouseReleaseEvent(event);
}

void SceneView::mouseDoubleClickEvent(QMouseEvent* event) {
  if (!spatial_) return QWidget::mouseDoubleClickEvent(event);
  if (framed_on_path_)
    frameWhole();
  else
    framePath();
  update();
}

void SceneView::wheelEvent(QWheelEvent* event) {
  if (!spatial_) return QWidget::wheelEvent(event);
  render::OrbitView v = orbit_;
  v.distance_m *= std::pow(0.85, event->angleDelta().y() / 120.0);  // one notch: 15 % closer
  setOrbitView(v);
  event->accept();
}

void SceneView::resizeEvent(QResizeEvent* event) {
  QWidget::resizeEvent(event);
  refit();
  scheduleRender();
}

}  // namespace spacearm::ui

#include "scene_view.moc"
