#include <QContextMenuEvent>
#include <QFontMetricsF>
#include <QKeyEvent>
#include <QMenu>
#include <QMouseEvent>
#include <QPainter>
#include <QPainterPath>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>
#include <spacearm/dynamics.hpp>
#include <spacearm/ui/designer_canvas.hpp>
#include <spacearm/ui/scene_view.hpp>
#include <spacearm/ui/theme.hpp>

namespace spacearm::ui {

namespace {

constexpr double kHandlePx = 9.0;  // pick radius of a handle [px]

Vector2d startPoint(const Scenario& s) {
  if (s.reference.start) return *s.reference.start;
  try {
    return endEffector(s.system, s.initial.q);
  } catch (const std::exception&) {
    return Vector2d::Zero();
  }
}

double distToSegment(const QPointF& p, const QPointF& a, const QPointF& b) {
  const QPointF ab = b - a;
  const double len2 = QPointF::dotProduct(ab, ab);
  const double t = len2 > 0 ? std::clamp(QPointF::dotProduct(p - a, ab) / len2, 0.0, 1.0) : 0.0;
  const QPointF d = p - (a + t * ab);
  return std::hypot(d.x(), d.y());
}

}  // namespace

DesignerCanvas::DesignerCanvas(QWidget* parent) : QWidget(parent) {
  setMouseTracking(true);
  setFocusPolicy(Qt::StrongFocus);
  setMinimumSize(320, 240);
  setAttribute(Qt::WA_OpaquePaintEvent);
}

DesignerCanvas::~DesignerCanvas() = default;

void DesignerCanvas::setScenario(const Scenario& s) {
  committed_ = s;
  shown_ = s;
  dragging_ = false;
  moved_ = false;
  // Selection indices stay valid only while the lists keep their sizes.
  if (selected_.kind == ItemKind::Waypoint && selected_.index >= int(s.reference.waypoints.size())) selected_ = {};
  if ((selected_.kind == ItemKind::Obstacle || selected_.kind == ItemKind::ObstacleRim) &&
      selected_.index >= int(s.reference.planner.obstacles.size()))
    selected_ = {};
  if (s.reference.type != "planned") planned_.reset();
  rebuildReference(s);
  if (!user_view_) fitView();
  update();
  Q_EMIT referenceChanged();
}

void DesignerCanvas::setPlannedReference(std::shared_ptr<const Reference> ref) {
  planned_ = std::move(ref);
  rebuildReference(shown_);
  update();
  Q_EMIT referenceChanged();
}

void DesignerCanvas::setPlanning(bool busy) {
  planning_ = busy;
  update();
}

void DesignerCanvas::rebuildReference(const Scenario& s) {
  reference_error_.clear();
  violation_.reset();
  try {
    reach_ = computeReach(s.system, s.initial.q);
  } catch (const std::exception& e) {
    reach_.reset();
  }
  if (s.reference.type == "planned") {
    reference_ = planned_;  // computed off the GUI thread by the designer
  } else {
    try {
      reference_ = std::shared_ptr<const Reference>(makeReference(s));
    } catch (const std::exception& e) {
      reference_.reset();
      reference_error_ = QString::fromStdString(e.what());
    }
  }
  if (reference_ && reach_) {
    try {
      violation_ = firstReachViolation(*reach_, *reference_, 0.005);
    } catch (const std::exception&) {
    }
  }
}

bool DesignerCanvas::toPolyline(Scenario& s) {
  ReferenceSpec& r = s.reference;
  if (r.type == "polyline") return false;
  std::vector<Vector2d> pts;
  try {
    auto ref = makeReference(s);
    pts = ref->path();
  } catch (const std::exception&) {
  }
  const Vector2d start = startPoint(s);
  r.waypoints.clear();
  r.segment_durations.clear();
  if (r.type == "square") {
    // The corners, at the square's own speed and constant-speed sides: the same motion.
    for (size_t i = 1; i < pts.size(); ++i) r.waypoints.push_back(pts[i]);
    r.speed = r.side / r.side_duration;
    r.time_law = TimeLaw::Constant;
  } else if (r.type == "circle" && pts.size() > 4) {
    const int n = 12;
    for (int k = 1; k <= n; ++k) r.waypoints.push_back(pts[std::min(pts.size() - 1, k * pts.size() / n)]);
    r.speed = 2 * M_PI * r.radius / r.period;
    r.time_law = TimeLaw::Constant;
  } else if (pts.size() > 1) {
    r.waypoints.push_back(pts.back());
  }
  // Drop a leading copy of the start point.
  while (!r.waypoints.empty() && (r.waypoints.front() - start).norm() < 1e-9) r.waypoints.erase(r.waypoints.begin());
  r.type = "polyline";
  return true;
}

void DesignerCanvas::setMode(Mode m) {
  mode_ = m;
  setCursor(m == Mode::Select ? Qt::ArrowCursor : Qt::CrossCursor);
  update();
}

void DesignerCanvas::select(Hit h) {
  if (h.kind == ItemKind::ObstacleRim) h.kind = ItemKind::Obstacle;
  if (h.kind == selected_.kind && h.index == selected_.index) return;
  selected_ = h;
  update();
  Q_EMIT selectionChanged();
}

namespace {
/// An axis-aligned box in the inertial plane that grows around points and discs.
struct Bounds {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  void grow(const Vector2d& p, double r) {
    x0 = std::min(x0, p.x() - r);
    x1 = std::max(x1, p.x() + r);
    y0 = std::min(y0, p.y() - r);
    y1 = std::max(y1, p.y() + r);
  }
  bool empty() const { return x0 > x1; }
  Vector2d centre() const { return Vector2d((x0 + x1) / 2, (y0 + y1) / 2); }
  double width() const { return x1 - x0; }
  double height() const { return y1 - y0; }
};
}  // namespace

void DesignerCanvas::fitView() {
  Bounds b;
  auto grow = [&](const Vector2d& p, double r = 0) { b.grow(p, r); };
  if (reach_) grow(reach_->centre, reach_->r_max);
  if (shown_.initial.q.size() >= 3) {
    grow(shown_.initial.q.head<2>(), satelliteRadius(shown_.system) + 0.05);
  }
  if (reference_)
    for (const auto& p : reference_->path()) grow(p);
  for (const auto& o : shown_.reference.planner.obstacles) grow(o.centre, o.radius);
  if (b.empty()) b = Bounds{-1, 2, -1, 1};
  centre_ = b.centre();
  const double w = std::max(b.width(), 0.1) * 1.1, h = std::max(b.height(), 0.1) * 1.1;
  scale_ = std::min(std::max(width(), 50) / w, std::max(height(), 50) / h);
  user_view_ = false;
  update();
}

void DesignerCanvas::fitReference() {
  Bounds b;
  auto grow = [&](const Vector2d& p, double r = 0) { b.grow(p, r); };
  grow(startPoint(shown_));
  if (shown_.reference.type == "planned" && shown_.reference.planner.target_is_ee)
    grow(shown_.reference.planner.target_ee);
  if (reference_)
    for (const auto& p : reference_->path()) grow(p);
  for (const auto& w : shown_.reference.waypoints) grow(w);
  for (const auto& o : shown_.reference.planner.obstacles) grow(o.centre, o.radius);
  centre_ = b.centre();
  const double w = std::max(b.width(), 0.05) * 1.6, h = std::max(b.height(), 0.05) * 1.6;
  scale_ = std::min(std::max(width(), 50) / w, std::max(height(), 50) / h);
  user_view_ = true;
  update();
}

QPointF DesignerCanvas::toScreen(const Vector2d& p) const {
  return QPointF(width() / 2.0 + (p.x() - centre_.x()) * scale_, height() / 2.0 - (p.y() - centre_.y()) * scale_);
}

Vector2d DesignerCanvas::toWorld(const QPointF& p) const {
  return Vector2d(centre_.x() + (p.x() - width() / 2.0) / scale_, centre_.y() - (p.y() - height() / 2.0) / scale_);
}

DesignerCanvas::Hit DesignerCanvas::hitTest(const QPointF& pos) const {
  const ReferenceSpec& r = shown_.reference;
  auto near = [&](const Vector2d& p) {
    const QPointF d = toScreen(p) - pos;
    return std::hypot(d.x(), d.y()) <= kHandlePx;
  };
  if (r.type == "planned" && r.planner.target_is_ee && near(r.planner.target_ee)) return {ItemKind::Target, 0};
  if (r.type == "polyline")
    for (int i = int(r.waypoints.size()) - 1; i >= 0; --i)
      if (near(r.waypoints[i])) return {ItemKind::Waypoint, i};
  const auto& obs = r.planner.obstacles;
  for (int i = int(obs.size()) - 1; i >= 0; --i) {
    const QPointF c = toScreen(obs[i].centre);
    const double d = std::hypot(pos.x() - c.x(), pos.y() - c.y());
    const double rp = obs[i].radius * scale_;
    if (std::abs(d - rp) <= 5.0) return {ItemKind::ObstacleRim, i};
    if (d < rp) return {ItemKind::Obstacle, i};
  }
  return {};
}

void DesignerCanvas::addWaypointAt(const Vector2d& p) {
  Scenario s = committed_;
  const bool converted = toPolyline(s);
  s.reference.waypoints.push_back(p);
  s.reference.segment_durations.clear();
  selected_ = {ItemKind::Waypoint, int(s.reference.waypoints.size()) - 1};
  Q_EMIT editRequested(s, converted ? tr("Add waypoint (reference becomes a polyline)") : tr("Add waypoint"));
  Q_EMIT selectionChanged();
}

void DesignerCanvas::addObstacleAt(const Vector2d& p) {
  Scenario s = committed_;
  Obstacle o;
  o.centre = p;
  o.radius = 0.08;
  s.reference.planner.obstacles.push_back(o);
  selected_ = {ItemKind::Obstacle, int(s.reference.planner.obstacles.size()) - 1};
  Q_EMIT editRequested(s, tr("Add obstacle"));
  Q_EMIT selectionChanged();
}

void DesignerCanvas::deleteSelection() {
  Scenario s = committed_;
  if (selected_.kind == ItemKind::Waypoint && selected_.index < int(s.reference.waypoints.size())) {
    s.reference.waypoints.erase(s.reference.waypoints.begin() + selected_.index);
    s.reference.segment_durations.clear();
    const int i = selected_.index;
    selected_ = {};
    Q_EMIT editRequested(s, tr("Delete waypoint %1").arg(i + 1));
  } else if (selected_.kind == ItemKind::Obstacle && selected_.index < int(s.reference.planner.obstacles.size())) {
    s.reference.planner.obstacles.erase(s.reference.planner.obstacles.begin() + selected_.index);
    selected_ = {};
    Q_EMIT editRequested(s, tr("Delete obstacle"));
  } else {
    return;
  }
  Q_EMIT selectionChanged();
}

void DesignerCanvas::mousePressEvent(QMouseEvent* event) {
  setFocus(Qt::MouseFocusReason);
  const QPointF pos = event->position();
  press_pos_ = last_pos_ = pos;
  if (event->button() == Qt::MiddleButton) {
    panning_ = true;
    setCursor(Qt::ClosedHandCursor);
    return;
  }
  if (event->button() != Qt::LeftButton) return;
  const Hit h = hitTest(pos);
  if (h.kind != ItemKind::None) {
    select(h);
    dragging_ = true;
    moved_ = false;
    const Vector2d w = toWorld(pos);
    const ReferenceSpec& r = shown_.reference;
    if (h.kind == ItemKind::Waypoint) grab_offset_ = r.waypoints[h.index] - w;
    if (h.kind == ItemKind::Obstacle) grab_offset_ = r.planner.obstacles[h.index].centre - w;
    if (h.kind == ItemKind::Target) grab_offset_ = r.planner.target_ee - w;
    hover_ = h;  // remembers whether the rim was grabbed
    return;
  }
  if (mode_ == Mode::AddWaypoint) {
    addWaypointAt(toWorld(pos));
  } else if (mode_ == Mode::AddObstacle) {
    addObstacleAt(toWorld(pos));
  } else {
    select({});
    panning_ = true;
    setCursor(Qt::ClosedHandCursor);
  }
}

void DesignerCanvas::mouseMoveEvent(QMouseEvent* event) {
  const QPointF pos = event->position();
  const Vector2d w = toWorld(pos);
  Q_EMIT cursorMoved(w.x(), w.y());
  if (panning_) {
    const QPointF d = pos - last_pos_;
    centre_ -= Vector2d(d.x() / scale_, -d.y() / scale_);
    user_view_ = true;
    last_pos_ = pos;
    update();
    return;
  }
  if (dragging_) {
    ReferenceSpec& r = shown_.reference;
    if (selected_.kind == ItemKind::Waypoint) {
      r.waypoints[selected_.index] = w + grab_offset_;
      r.segment_durations.clear();
    } else if (selected_.kind == ItemKind::Obstacle) {
      Obstacle& o = r.planner.obstacles[selected_.index];
      if (hover_.kind == ItemKind::ObstacleRim)
        o.radius = std::max(0.01, (w - o.centre).norm());
      else
        o.centre = w + grab_offset_;
    } else if (selected_.kind == ItemKind::Target) {
      r.planner.target_ee = w + grab_offset_;
    }
    const QPointF d = pos - press_pos_;
    if (std::hypot(d.x(), d.y()) > 1.0) moved_ = true;
    if (selected_.kind == ItemKind::Waypoint) rebuildReference(shown_);
    update();
    Q_EMIT referenceChanged();
    return;
  }
  const Hit h = hitTest(pos);
  if (h.kind != hover_.kind || h.index != hover_.index) {
    hover_ = h;
    update();
  }
  if (h.kind == ItemKind::ObstacleRim)
    setCursor(Qt::SizeFDiagCursor);
  else if (h.kind != ItemKind::None)
    setCursor(Qt::OpenHandCursor);
  else
    setCursor(mode_ == Mode::Select ? Qt::ArrowCursor : Qt::CrossCursor);
}

void DesignerCanvas::mouseReleaseEvent(QMouseEvent* event) {
  if (panning_) {
    panning_ = false;
    setCursor(mode_ == Mode::Select ? Qt::ArrowCursor : Qt::CrossCursor);
    return;
  }
  if (!dragging_) return;
  dragging_ = false;
  if (!moved_) return;
  moved_ = false;
  QString what;
  switch (selected_.kind) {
    case ItemKind::Waypoint:
      what = tr("Move waypoint %1").arg(selected_.index + 1);
      break;
    case ItemKind::Obstacle:
      what = hover_.kind == ItemKind::ObstacleRim ? tr("Resize obstacle") : tr("Move obstacle");
      break;
    case ItemKind::Target:
      what = tr("Move planner target");
      break;
    default:
      return;
  }
  const Scenario s = shown_;
  Q_EMIT editRequested(s, what);
}

void DesignerCanvas::mouseDoubleClickEvent(QMouseEvent* event) {
  // Double-click on a segment of a polyline inserts a waypoint there.
  const ReferenceSpec& r = committed_.reference;
  if (event->button() != Qt::LeftButton || r.type != "polyline") return;
  const QPointF pos = event->position();
  if (hitTest(pos).kind != ItemKind::None) return;
  std::vector<Vector2d> pts{startPoint(committed_)};
  pts.insert(pts.end(), r.waypoints.begin(), r.waypoints.end());
  for (size_t i = 0; i + 1 < pts.size(); ++i) {
    if (distToSegment(pos, toScreen(pts[i]), toScreen(pts[i + 1])) <= 6.0) {
      Scenario s = committed_;
      s.reference.waypoints.insert(s.reference.waypoints.begin() + i, toWorld(pos));
      s.reference.segment_durations.clear();
      selected_ = {ItemKind::Waypoint, int(i)};
      Q_EMIT editRequested(s, tr("Insert waypoint"));
      Q_EMIT selectionChanged();
      return;
    }
  }
}

void DesignerCanvas::wheelEvent(QWheelEvent* event) {
  const QPointF pos = event->position();
  const Vector2d before = toWorld(pos);
  const double f = std::pow(1.0015, event->angleDelta().y());
  scale_ = std::clamp(scale_ * f, 5.0, 50000.0);
  const Vector2d after = toWorld(pos);
  centre_ += before - after;  // zoom about the cursor
  user_view_ = true;
  update();
}

void DesignerCanvas::keyPressEvent(QKeyEvent* event) {
  if (event->key() == Qt::Key_Delete || event->key() == Qt::Key_Backspace) {
    deleteSelection();
    return;
  }
  if (event->key() == Qt::Key_Escape && dragging_) {
    dragging_ = false;
    moved_ = false;
    shown_ = committed_;
    rebuildReference(shown_);
    update();
    return;
  }
  QWidget::keyPressEvent(event);
}

void DesignerCanvas::contextMenuEvent(QContextMenuEvent* event) {
  const QPointF pos = event->pos();
  const Vector2d w = toWorld(pos);
  const Hit h = hitTest(pos);
  QMenu menu(this);
  if (h.kind == ItemKind::Waypoint || h.kind == ItemKind::Obstacle || h.kind == ItemKind::ObstacleRim) {
    select(h);
    menu.addAction(theme::icon(QStringLiteral("delete")),
                   h.kind == ItemKind::Waypoint ? tr("Delete waypoint %1").arg(h.index + 1) : tr("Delete obstacle"),
                   this, [this] { deleteSelection(); });
    menu.addSeparator();
  }
  menu.addAction(theme::icon(QStringLiteral("waypoint")), tr("Add waypoint here"), this,
                 [this, w] { addWaypointAt(w); });
  menu.addAction(theme::icon(QStringLiteral("obstacle")), tr("Add obstacle here"), this,
                 [this, w] { addObstacleAt(w); });
  menu.addSeparator();
  menu.addAction(theme::icon(QStringLiteral("fit")), tr("Fit the workspace"), this, [this] { fitView(); });
  menu.addAction(tr("Zoom to the reference"), this, [this] { fitReference(); });
  menu.exec(event->globalPos());
}

void DesignerCanvas::resizeEvent(QResizeEvent*) {
  if (!user_view_) fitView();
}

std::vector<DesignerCanvas::GridTick> DesignerCanvas::gridTicks(double lo, double hi, double step) {
  std::vector<GridTick> ticks;
  if (!(step > 0) || !(hi >= lo)) return ticks;
  // Each line from its own index, not a running sum, and labelled with the multiple of the
  // step it stands for: the sum's rounding noise would read -2.776e-16 for 0.
  for (double i = std::floor(lo / step); i * step <= hi; ++i) {
    double x = i * step;
    if (x == 0) x = 0;  // no "-0"
    ticks.push_back({x, QString::number(x, 'g', 12)});
  }
  return ticks;
}

double DesignerCanvas::gridStep() const {
  const double target = 70.0 / scale_;
  const double mag = std::pow(10.0, std::floor(std::log10(target)));
  double step = mag;
  for (double k : {1.0, 2.0, 5.0, 10.0})
    if (k * mag <= target) step = k * mag;
  return step;
}

std::vector<DesignerCanvas::GridLabel> DesignerCanvas::gridLabels() const {
  QFont small = font();
  small.setPointSizeF(8);
  const QFontMetricsF fm(small);
  const double step = gridStep(), h = fm.height();
  const Vector2d lo = toWorld(QPointF(0, height())), hi = toWorld(QPointF(width(), 0));
  std::vector<GridLabel> labels;
  auto overlapsAny = [&](const QRectF& box) {
    for (const GridLabel& l : labels)
      if (l.box.intersects(box)) return true;
    return false;
  };
  // x values just above the bottom edge, right of their line; y values at the left edge,
  // above theirs. A label that would cover another, or stick out, is left out.
  const QRectF canvas(0, 0, width(), height());
  for (const GridTick& t : gridTicks(lo.x(), hi.x(), step)) {
    const QRectF box(toScreen(Vector2d(t.value, 0)).x() + 3, height() - 2 - h, fm.horizontalAdvance(t.label) + 1, h);
    if (canvas.contains(box) && !overlapsAny(box)) labels.push_back({t.label, box, true});
  }
  for (const GridTick& t : gridTicks(lo.y(), hi.y(), step)) {
    const QRectF box(3, toScreen(Vector2d(0, t.value)).y() - 1 - h, fm.horizontalAdvance(t.label) + 1, h);
    if (canvas.contains(box) && !overlapsAny(box)) labels.push_back({t.label, box, false});
  }
  return labels;
}

void DesignerCanvas::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(0x10, 0x14, 0x1c));
  p.setRenderHint(QPainter::Antialiasing);
  QFont small = font();
  small.setPointSizeF(8);
  QFont normal = font();
  normal.setPointSizeF(9);

  // Grid with a round step of about 70 px, labelled along the edges.
  const double step = gridStep();
  const Vector2d lo = toWorld(QPointF(0, height())), hi = toWorld(QPointF(width(), 0));
  for (const GridTick& t : gridTicks(lo.x(), hi.x(), step)) {
    const double sx = toScreen(Vector2d(t.value, 0)).x();
    const bool axis = std::abs(t.value) < step * 1e-6;
    p.setPen(QPen(axis ? QColor(0x3a, 0x44, 0x54) : QColor(0x1e, 0x25, 0x30), 1));
    p.drawLine(QPointF(sx, 0), QPointF(sx, height()));
  }
  for (const GridTick& t : gridTicks(lo.y(), hi.y(), step)) {
    const double sy = toScreen(Vector2d(0, t.value)).y();
    const bool axis = std::abs(t.value) < step * 1e-6;
    p.setPen(QPen(axis ? QColor(0x3a, 0x44, 0x54) : QColor(0x1e, 0x25, 0x30), 1));
    p.drawLine(QPointF(0, sy), QPointF(width(), sy));
  }
  p.setFont(small);
  p.setPen(theme::dimText());
  for (const GridLabel& l : gridLabels()) p.drawText(l.box, Qt::AlignLeft | Qt::AlignVCenter, l.text);

  // Reachable annulus about the system's centre of mass.
  if (reach_) {
    const QPointF c = toScreen(reach_->centre);
    QPainterPath ring;
    ring.addEllipse(c, reach_->r_max * scale_, reach_->r_max * scale_);
    if (reach_->r_min > 0) ring.addEllipse(c, reach_->r_min * scale_, reach_->r_min * scale_);
    ring.setFillRule(Qt::OddEvenFill);
    p.setPen(Qt::NoPen);
    p.setBrush(QColor(0x3d, 0x8b, 0xfd, 38));
    p.drawPath(ring);
    p.setBrush(Qt::NoBrush);
    p.setPen(QPen(QColor(0x3d, 0x8b, 0xfd, 170), 1.2, Qt::DashLine));
    p.drawEllipse(c, reach_->r_max * scale_, reach_->r_max * scale_);
    if (reach_->r_min > 0) p.drawEllipse(c, reach_->r_min * scale_, reach_->r_min * scale_);
    p.setPen(QPen(QColor(0x8f, 0xb8, 0xff), 1.5));
    p.drawLine(c + QPointF(-6, 0), c + QPointF(6, 0));
    p.drawLine(c + QPointF(0, -6), c + QPointF(0, 6));
    p.setFont(small);
    p.drawText(c + QPointF(8, -6), tr("CoM"));
    const QPointF label =
        toScreen(reach_->centre + Vector2d(reach_->r_max * std::cos(2.4), reach_->r_max * std::sin(2.4)));
    p.drawText(label + QPointF(-40, -6),
               tr("reach r \u2264 %1 m").arg(reach_->r_max, 0, 'f', 3) +
                   (reach_->r_min > 0 ? tr(", \u2265 %1 m").arg(reach_->r_min, 0, 'f', 3) : QString()));
  }

  // Obstacles (the planner's keep-out zones).
  const auto& obs = shown_.reference.planner.obstacles;
  for (int i = 0; i < int(obs.size()); ++i) {
    const QPointF c = toScreen(obs[i].centre);
    const double rp = obs[i].radius * scale_;
    const bool sel = selected_.kind == ItemKind::Obstacle && selected_.index == i;
    const bool hov = (hover_.kind == ItemKind::Obstacle || hover_.kind == ItemKind::ObstacleRim) && hover_.index == i;
    p.setBrush(QColor(0xc0, 0x39, 0x2b, sel ? 120 : 80));
    p.setPen(QPen(sel ? QColor(0xff, 0xd0, 0xc8) : QColor(0xe0, 0x5a, 0x4a), sel || hov ? 2.2 : 1.4));
    p.drawEllipse(c, rp, rp);
    if (shown_.reference.planner.obstacle_margin > 0) {
      const double mp = (obs[i].radius + shown_.reference.planner.obstacle_margin) * scale_;
      p.setBrush(Qt::NoBrush);
      p.setPen(QPen(QColor(0xe0, 0x5a, 0x4a, 140), 1, Qt::DotLine));
      p.drawEllipse(c, mp, mp);
    }
    if (sel) {
      p.setPen(QPen(Qt::white, 1));
      p.setBrush(QColor(0xe0, 0x5a, 0x4a));
      const QPointF handle = c + QPointF(rp * M_SQRT1_2, -rp * M_SQRT1_2);
      p.drawRect(QRectF(handle - QPointF(3.5, 3.5), QSizeF(7, 7)));
      p.setFont(small);
      p.setPen(theme::text());
      p.drawText(c + QPointF(rp + 6, 4), tr("r = %1 m").arg(obs[i].radius, 0, 'f', 3));
    }
  }

  // The system at its initial state.
  QTransform to_px;
  to_px.translate(width() / 2.0, height() / 2.0);
  to_px.scale(scale_, -scale_);
  to_px.translate(-centre_.x(), -centre_.y());
  if (shown_.initial.q.size() == shown_.system.dofs()) {
    try {
      paintSystem(p, to_px, size(), shown_.system, shown_.initial.q, 0.55);
    } catch (const std::exception&) {
    }
  }

  // The reference: its path, a tick per second (spacing shows the time law), key points.
  const Vector2d start = startPoint(shown_);
  if (reference_) {
    const std::vector<Vector2d> path = reference_->path();
    if (path.size() > 1) {
      QPolygonF poly;
      for (const auto& v : path) poly << toScreen(v);
      p.setBrush(Qt::NoBrush);
      p.setPen(QPen(QColor(0x7c, 0xfc, 0x8a, 70), 6, Qt::SolidLine, Qt::RoundCap, Qt::RoundJoin));
      p.drawPolyline(poly);
      p.setPen(QPen(theme::reference(), 1.8, Qt::SolidLine, Qt::RoundCap, Qt::RoundJoin));
      p.drawPolyline(poly);
    }
    const double T = reference_->duration();
    p.setPen(Qt::NoPen);
    p.setBrush(theme::reference().lighter(130));
    const double dt = T > 60 ? std::ceil(T / 60) : 1.0;
    for (double t = dt; t < T; t += dt) {
      const ReferencePoint rp = reference_->at(t);
      if (rp.has_ee) p.drawEllipse(toScreen(rp.p), 2.2, 2.2);
    }
  }
  p.setPen(QPen(Qt::white, 1.5));
  p.setBrush(QColor(0x10, 0x14, 0x1c));
  const QPointF sp = toScreen(start);
  p.drawEllipse(sp, 5, 5);
  p.setFont(small);
  p.setPen(theme::text());
  p.drawText(sp + QPointF(8, 14), tr("start"));

  // Waypoints: numbered handles.
  if (shown_.reference.type == "polyline") {
    const auto& wps = shown_.reference.waypoints;
    for (int i = 0; i < int(wps.size()); ++i) {
      const QPointF c = toScreen(wps[i]);
      const bool sel = selected_.kind == ItemKind::Waypoint && selected_.index == i;
      const bool hov = hover_.kind == ItemKind::Waypoint && hover_.index == i;
      p.setPen(QPen(sel ? Qt::white : QColor(0x10, 0x14, 0x1c), sel ? 2 : 1.5));
      p.setBrush(sel ? QColor(0xff, 0xf0, 0x6a) : (hov ? theme::reference().lighter(120) : theme::reference()));
      p.drawEllipse(c, 6.5, 6.5);
      p.setPen(theme::text());
      p.setFont(small);
      p.drawText(c + QPointF(8, -7), QString::number(i + 1));
    }
  }
  if (shown_.reference.type == "planned" && shown_.reference.planner.target_is_ee) {
    const QPointF c = toScreen(shown_.reference.planner.target_ee);
    const bool sel = selected_.kind == ItemKind::Target;
    p.setPen(QPen(sel ? QColor(0xff, 0xf0, 0x6a) : theme::reference(), 2));
    p.setBrush(Qt::NoBrush);
    p.drawEllipse(c, 8, 8);
    p.drawLine(c + QPointF(-12, 0), c + QPointF(12, 0));
    p.drawLine(c + QPointF(0, -12), c + QPointF(0, 12));
    p.setFont(small);
    p.drawText(c + QPointF(10, -10), tr("target"));
  }

  // Where the reference leaves the reachable set.
  if (violation_) {
    const QPointF c = toScreen(violation_->point);
    p.setPen(QPen(theme::error(), 2.5));
    p.drawLine(c + QPointF(-7, -7), c + QPointF(7, 7));
    p.drawLine(c + QPointF(-7, 7), c + QPointF(7, -7));
  }

  // Heads-up text.
  p.setFont(normal);
  QString hint;
  switch (mode_) {
    case Mode::Select:
      hint = tr("Drag waypoints and obstacles \u00b7 drag the rim to resize \u00b7 Del deletes \u00b7 wheel zooms");
      break;
    case Mode::AddWaypoint:
      hint = tr("Click to add a waypoint \u00b7 double-click a segment to insert one");
      break;
    case Mode::AddObstacle:
      hint = tr("Click to place an obstacle (a keep-out zone for the planner)");
      break;
  }
  p.setPen(theme::dimText());
  p.drawText(QRect(46, 6, width() - 56, 18), Qt::AlignLeft | Qt::AlignVCenter, hint);
  int y = 26;
  auto banner = [&](const QString& text, const QColor& colour) {
    const QRect r(46, y, width() - 56, 20);
    p.setPen(Qt::NoPen);
    p.setBrush(QColor(colour.red(), colour.green(), colour.blue(), 40));
    p.drawRoundedRect(QRectF(r).adjusted(-4, 0, 4, 0), 3, 3);
    p.setPen(colour);
    p.drawText(r, Qt::AlignLeft | Qt::AlignVCenter, text);
    y += 24;
  };
  if (!reference_error_.isEmpty()) banner(reference_error_, theme::error());
  if (violation_)
    banner(tr("The reference leaves the reachable set at t = %1 s, at (%2, %3) m: %4 m from the centre of mass")
               .arg(violation_->t, 0, 'f', 2)
               .arg(violation_->point.x(), 0, 'f', 3)
               .arg(violation_->point.y(), 0, 'f', 3)
               .arg(violation_->distance, 0, 'f', 3),
           theme::error());
  else if (reference_ && reach_)
    banner(tr("Reference inside the reachable set"), theme::reference());
  if (planning_) banner(tr("Planning the optimal trajectory\u2026"), theme::warning());
  if (!shown_.reference.planner.obstacles.empty() && shown_.reference.type != "planned")
    banner(tr("Keep-out zones: avoided by an \u201cOptimal plan\u201d reference; with this one, their clearance is "
              "measured after the run"),
           theme::reference());
}

}  // namespace spacearm::ui
