#include <QElapsedTimer>
#include <QPainter>
#include <QPainterPath>
#include <QResizeEvent>
#include <algorithm>
#include <cmath>
#include <spacearm/ui/run_slot.hpp>
#include <spacearm/ui/scene_view.hpp>
#include <spacearm/ui/theme.hpp>

#ifdef SPACEARM_HAVE_RENDER
#include <spacearm/render/scene.hpp>
#endif

namespace spacearm::ui {

namespace {

QPointF pt(const Vector2d& v) { return QPointF(v.x(), v.y()); }

QColor pal(std::uint32_t rgba) { return theme::fromRgba(rgba); }

// The renderer's palette (render::Palette), repeated so the QPainter drawing matches it
// when the renderer is not built.
struct Colours {
  QColor background = pal(0x10141CFF), satellite = pal(0xB8BEC8FF), panel = pal(0x2F5FA8FF), link = pal(0xF2A33AFF),
         joint = pal(0xFFFFFFFF), end_effector = pal(0xFF4D4DFF), trace = pal(0x4DD2FFFF),
         trace_overlay = pal(0xFF66CCFF), reference = pal(0x7CFC8AFF), predicted = pal(0xFFF06AFF),
         obstacle = pal(0xC0392BFF), reach = pal(0x2A3340FF);
};

const Colours& colours() {
  static const Colours c;
  return c;
}

}  // namespace

SatelliteShape satelliteShape(const SystemParams& sys) {
  SatelliteShape s;
  const double r = sys.satellite.mount.norm();
  s.half = std::clamp(r > 0 ? r * 0.85 : 0.3, 0.1, 2.0);
  s.panel_length = 2.0 * s.half;
  s.panel_width = 0.7 * s.half;
  return s;
}

void paintSystem(QPainter& p, const QTransform& to_px, const SystemParams& sys, const VectorXd& q, double alpha) {
  if (q.size() != sys.dofs()) return;
  const Kinematics k = kinematics(sys, q);
  const Colours& c = colours();
  const double px_per_m = std::hypot(to_px.m11(), to_px.m12());
  p.save();
  p.setOpacity(alpha);
  p.setRenderHint(QPainter::Antialiasing);

  // Satellite: body and two solar panels along its y axis, in the body frame.
  const SatelliteShape shape = satelliteShape(sys);
  QTransform body;
  body.translate(k.base.x(), k.base.y());
  body.rotateRadians(k.base_angle);
  const QTransform t = body * to_px;
  p.setTransform(t, false);
  QPen thin(QColor(0, 0, 0, 160), 1.2 / px_per_m);
  p.setPen(thin);
  p.setBrush(c.panel);
  const double h = shape.half, pl = shape.panel_length, pw = shape.panel_width;
  p.drawRect(QRectF(-pw / 2, h + 0.04, pw, pl));
  p.drawRect(QRectF(-pw / 2, -h - 0.04 - pl, pw, pl));
  p.setPen(QPen(c.panel.lighter(150), 0.8 / px_per_m));
  for (int i = 1; i < 4; ++i) {
    const double y = h + 0.04 + pl * i / 4.0;
    p.drawLine(QPointF(-pw / 2, y), QPointF(pw / 2, y));
    p.drawLine(QPointF(-pw / 2, -y), QPointF(pw / 2, -y));
  }
  p.setPen(QPen(c.satellite.darker(160), 1.5 / px_per_m));
  p.drawLine(QPointF(0, h), QPointF(0, h + 0.04));
  p.drawLine(QPointF(0, -h), QPointF(0, -h - 0.04));
  p.setBrush(c.satellite);
  p.drawRect(QRectF(-h, -h, 2 * h, 2 * h));
  p.setPen(QPen(c.satellite.darker(140), 1.0 / px_per_m));
  p.setBrush(Qt::NoBrush);
  p.drawRect(QRectF(-h * 0.7, -h * 0.7, 1.4 * h, 1.4 * h));
  p.resetTransform();

  // Arm: links as thick rounded bars, joints as white discs, the end effector red.
  std::vector<QPointF> pts;
  for (const auto& j : k.joints) pts.push_back(to_px.map(pt(j)));
  pts.push_back(to_px.map(pt(k.ee)));
  const double link_w = std::clamp(0.05 * px_per_m, 3.0, 11.0);
  p.setPen(QPen(c.link.darker(150), link_w + 2, Qt::SolidLine, Qt::RoundCap, Qt::RoundJoin));
  for (size_t i = 0; i + 1 < pts.size(); ++i) p.drawLine(pts[i], pts[i + 1]);
  p.setPen(QPen(c.link, link_w, Qt::SolidLine, Qt::RoundCap, Qt::RoundJoin));
  for (size_t i = 0; i + 1 < pts.size(); ++i) p.drawLine(pts[i], pts[i + 1]);
  const double jr = std::max(link_w * 0.55, 3.0);
  p.setPen(QPen(QColor(0x20, 0x24, 0x2c), 1.2));
  p.setBrush(c.joint);
  for (size_t i = 0; i + 1 < pts.size(); ++i) p.drawEllipse(pts[i], jr, jr);
  p.setBrush(c.end_effector);
  p.drawEllipse(pts.back(), jr * 1.1, jr * 1.1);
  p.restore();
}

#ifdef SPACEARM_HAVE_RENDER
/// Lives on the render thread and owns the OSMesa context (one per thread).
class SceneRenderWorker : public QObject {
  Q_OBJECT
 public:
  void render(const render::SceneContent& content, const render::View& view, int w, int h, qreal dpr) {
    QElapsedTimer clock;
    clock.start();
    try {
      if (!renderer_ || renderer_->width() != w || renderer_->height() != h)
        renderer_ = std::make_unique<render::OffscreenRenderer>(w, h);
      const render::Image img = renderer_->render(content, view);
      QImage q(img.rgba.data(), img.width, img.height, img.width * 4, QImage::Format_RGBA8888);
      QImage frame = q.copy();
      frame.setDevicePixelRatio(dpr);
      Q_EMIT frameReady(frame, clock.nsecsElapsed() / 1e6);
    } catch (const std::exception& e) {
      renderer_.reset();
      Q_EMIT failed(QString::fromStdString(e.what()));
    }
  }
 Q_SIGNALS:
  void frameReady(const QImage& frame, double ms);
  void failed(const QString& why);

 private:
  std::unique_ptr<render::OffscreenRenderer> renderer_;
};
#endif

SceneView::SceneView(QWidget* parent) : QWidget(parent) {
  setAttribute(Qt::WA_OpaquePaintEvent);
  setMinimumSize(260, 200);
  render_timer_.setSingleShot(true);
  render_timer_.setInterval(30);  // at most ~33 frames per second, whatever the batch rate
  connect(&render_timer_, &QTimer::timeout, this, &SceneView::renderNow);
#ifdef SPACEARM_HAVE_RENDER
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
      worker, [] { lowerCurrentThreadPriority(); }, Qt::QueuedConnection);
#endif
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

void SceneView::onRenderFailed(const QString&) {
  render_busy_ = false;
  renderer_failed_ = true;  // no OSMesa context: draw with QPainter from now on
  renderNow();
}

bool SceneView::usesRenderer() const {
#ifdef SPACEARM_HAVE_RENDER
  return !renderer_failed_;
#else
  return false;
#endif
}

void SceneView::setScene(const Scenario& s, const std::vector<Vector2d>& reference_path) {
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
  const SatelliteShape shape = satelliteShape(s.system);
  if (q_.size() >= 3) {
    const double r = shape.half + shape.panel_length + 0.05;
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
  auto& tr = trace_[std::clamp(lane, 0, 1)];
  tr.insert(tr.end(), points.begin(), points.end());
  scheduleRender();
}

void SceneView::clearTraces() {
  trace_[0].clear();
  trace_[1].clear();
  predicted_.clear();
  scheduleRender();
}

void SceneView::setLaneLabels(const QString& lane0, const QString& lane1) {
  labels_[0] = lane0;
  labels_[1] = lane1;
  update();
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

void SceneView::renderNow() {
  const qreal dpr = devicePixelRatioF();
  const QSize px(std::max(1, int(width() * dpr)), std::max(1, int(height() * dpr)));
#ifdef SPACEARM_HAVE_RENDER
  if (!renderer_failed_ && q_.size() == system_.dofs()) {
    if (render_busy_) {
      render_pending_ = true;  // drawn when the frame in progress arrives
      return;
    }
    render::SceneContent c;
    c.system = system_;
    c.q = q_;
    c.trace = trace_[0];
    c.trace_overlay = trace_[1];
    c.reference = reference_;
    c.predicted = predicted_;
    c.obstacles = obstacles_;
    c.reach = reach_;
    render::View v;
    v.centre = view_centre_;
    v.width_m = view_width_;
    render_busy_ = true;
    auto* worker = static_cast<SceneRenderWorker*>(render_worker_);
    const int w = px.width(), h = px.height();
    QMetaObject::invokeMethod(
        worker, [worker, c, v, w, h, dpr] { worker->render(c, v, w, h, dpr); }, Qt::QueuedConnection);
    return;
  }
#endif
  QElapsedTimer clock;
  clock.start();
  QImage img(px, QImage::Format_ARGB32_Premultiplied);
  img.setDevicePixelRatio(dpr);
  QPainter p(&img);
  paintFallback(p, size());
  p.end();
  frame_ = img;
  render_ms_ = clock.nsecsElapsed() / 1e6;
  update();
}

void SceneView::paintFallback(QPainter& p, const QSize& size) {
  const Colours& c = colours();
  p.fillRect(QRect(QPoint(0, 0), size), c.background);
  p.setRenderHint(QPainter::Antialiasing);
  const QTransform to_px = worldToPixels(size);
  const double s = size.width() / view_width_;
  if (reach_) {
    QPainterPath ring;
    const QPointF centre = to_px.map(pt(reach_->centre));
    ring.addEllipse(centre, reach_->r_max * s, reach_->r_max * s);
    if (reach_->r_min > 0) ring.addEllipse(centre, reach_->r_min * s, reach_->r_min * s);
    ring.setFillRule(Qt::OddEvenFill);
    p.setPen(Qt::NoPen);
    p.setBrush(c.reach);
    p.drawPath(ring);
  }
  for (const auto& o : obstacles_) {
    p.setPen(QPen(c.obstacle.lighter(130), 1.5));
    QColor fill = c.obstacle;
    fill.setAlpha(120);
    p.setBrush(fill);
    p.drawEllipse(to_px.map(pt(o.centre)), o.radius * s, o.radius * s);
  }
  auto polyline = [&](const std::vector<Vector2d>& pts, const QPen& pen) {
    if (pts.size() < 2) return;
    QPolygonF poly;
    for (const auto& v : pts) poly << to_px.map(pt(v));
    p.setPen(pen);
    p.setBrush(Qt::NoBrush);
    p.drawPolyline(poly);
  };
  polyline(reference_, QPen(c.reference, 1.5, Qt::DashLine));
  polyline(trace_[1], QPen(c.trace_overlay, 2.0));
  polyline(trace_[0], QPen(c.trace, 2.0));
  polyline(predicted_, QPen(c.predicted, 2.0));
  paintSystem(p, to_px, system_, q_);
}

void SceneView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  if (frame_.isNull()) {
    p.fillRect(rect(), colours().background);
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
    if (labels_[lane].isEmpty()) continue;
    p.setPen(QPen(lane == 0 ? colours().trace : colours().trace_overlay, 3));
    p.drawLine(12, y + 7, 30, y + 7);
    p.setPen(theme::text());
    p.drawText(QRect(36, y, 260, 16), Qt::AlignLeft | Qt::AlignVCenter, labels_[lane]);
    y += 18;
  }
  p.setPen(QPen(colours().reference, 1.5, Qt::DashLine));
  p.drawLine(12, y + 7, 30, y + 7);
  p.setPen(theme::text());
  p.drawText(QRect(36, y, 260, 16), Qt::AlignLeft | Qt::AlignVCenter, tr("reference"));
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
  const Colours& col = colours();
  auto polyline = [&](const std::vector<Vector2d>& pts, const QPen& pen) {
    if (pts.size() < 2) return;
    QPolygonF poly;
    poly.reserve(int(pts.size()));
    for (const auto& v : pts) poly << to_px.map(QPointF(v.x(), v.y()));
    p.setPen(pen);
    p.drawPolyline(poly);
  };
  for (const auto& o : obstacles_) {
    QColor fill = col.obstacle;
    fill.setAlpha(90);
    p.setPen(QPen(col.obstacle.lighter(130), 1.2));
    p.setBrush(fill);
    p.drawEllipse(to_px.map(QPointF(o.centre.x(), o.centre.y())), o.radius * s, o.radius * s);
  }
  p.setBrush(Qt::NoBrush);
  polyline(reference_, QPen(col.reference, 1.4, Qt::DashLine));
  polyline(trace_[1], QPen(col.trace_overlay, 3.4));  // underneath, wider: both show where they coincide
  polyline(trace_[0], QPen(col.trace, 1.6));
  polyline(predicted_, QPen(col.predicted, 2.0));
  if (q_.size() == system_.dofs()) {
    try {
      const Vector2d ee = endEffector(system_, q_);
      const QPointF e = to_px.map(QPointF(ee.x(), ee.y()));
      p.setPen(QPen(Qt::white, 1.2));
      p.setBrush(col.end_effector);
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

void SceneView::resizeEvent(QResizeEvent* event) {
  QWidget::resizeEvent(event);
  refit();
  scheduleRender();
}

}  // namespace spacearm::ui

#ifdef SPACEARM_HAVE_RENDER
#include "scene_view.moc"
#endif
