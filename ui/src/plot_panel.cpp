#include <qcustomplot.h>

#include <QMouseEvent>
#include <QTimer>

#include <QFileInfo>
#include <QGridLayout>
#include <QPageSize>
#include <QPdfWriter>
#include <algorithm>
#include <cmath>
#include <spacearm/ui/plot_panel.hpp>
#include <spacearm/ui/theme.hpp>

namespace spacearm::ui {

namespace {
constexpr double kPathResolution = 4e-4;  // [m]
const Qt::PenStyle kJointStyles[] = {Qt::SolidLine, Qt::DashLine, Qt::DotLine, Qt::DashDotLine};
}  // namespace

PlotPanel::PlotPanel(QWidget* parent) : QWidget(parent) {
  xy_ = makePlot(tr("End-effector path"), tr("x [m]"), tr("y [m]"));
  torque_ = makePlot(tr("Joint torques"), tr("t [s]"), tr("u [N\u00b7m]"));
  error_ = makePlot(tr("End-effector error"), tr("t [s]"), tr("|r_ref \u2212 r_ee| [mm]"));
  timing_ = makePlot(tr("Controller time per call"), tr("t [s]"), tr("[ms]"));
  xy_->setObjectName(QStringLiteral("pathPlot"));
  torque_->setObjectName(QStringLiteral("torquePlot"));
  error_->setObjectName(QStringLiteral("errorPlot"));
  timing_->setObjectName(QStringLiteral("timingPlot"));

  timing_->yAxis->setScaleType(QCPAxis::stLogarithmic);
  QSharedPointer<QCPAxisTickerLog> log(new QCPAxisTickerLog);
  log->setLogBase(10);
  log->setSubTickCount(8);
  timing_->yAxis->setTicker(log);
  timing_->yAxis->setNumberFormat(QStringLiteral("gb"));
  timing_->yAxis->setNumberPrecision(3);
  timing_->yAxis->setRange(0.001, 100);

  reference_ = new QCPCurve(xy_->xAxis, xy_->yAxis);
  reference_->setName(tr("Reference"));
  reference_->setPen(QPen(theme::reference(), 1.6, Qt::DashLine));

  // Legends below the axes, in a row, so they never hide data.
  for (QCustomPlot* p : {xy_, torque_, error_, timing_}) {
    p->axisRect()->insetLayout()->take(p->legend);
    p->plotLayout()->addElement(2, 0, p->legend);
    p->plotLayout()->setRowStretchFactor(2, 0.001);
    p->legend->setFillOrder(QCPLayoutGrid::foColumnsFirst);
    p->legend->setWrap(3);
    p->legend->setBorderPen(Qt::NoPen);
    p->legend->setBrush(Qt::NoBrush);
    p->legend->setMargins(QMargins(4, 0, 4, 2));
    p->legend->setVisible(true);
  }
  torque_->legend->setWrap(4);
  updateLegends();
  for (QCustomPlot* p : {xy_, torque_, error_, timing_}) p->installEventFilter(this);
  limit_note_ = new QCPItemText(torque_);
  limit_note_->position->setType(QCPItemPosition::ptAxisRectRatio);
  limit_note_->position->setCoords(0.98, 0.03);
  limit_note_->setPositionAlignment(Qt::AlignTop | Qt::AlignRight);
  limit_note_->setColor(theme::limit());
  limit_note_->setClipToAxisRect(false);
  {
    QFont f = torque_->font();
    f.setPointSizeF(8);
    limit_note_->setFont(f);
  }
  limit_note_->setVisible(false);
  makeCursor();
  // Zooming or panning one time axis moves the others with it.
  for (QCustomPlot* a : timePlots())
    connect(a->xAxis, qOverload<const QCPRange&>(&QCPAxis::rangeChanged), this, [this](const QCPRange& r) {
      if (moving_time_axes_) return;
      setTimeRange(r.lower, r.upper);
      Q_EMIT timeRangeChanged(r.lower, r.upper);
    });
  // Double-click frames the path again after zooming or dragging.
  connect(xy_, &QCustomPlot::mouseDoubleClick, this, [this] { fitPath(); });

  auto* grid = new QGridLayout(this);
  grid->setContentsMargins(0, 0, 0, 0);
  grid->setSpacing(2);
  grid->addWidget(xy_, 0, 0);
  grid->addWidget(torque_, 0, 1);
  grid->addWidget(error_, 1, 0);
  grid->addWidget(timing_, 1, 1);
  setMinimumSize(480, 360);
  stream_timer_.setSingleShot(true);
  stream_timer_.setInterval(80);
  next_replot_timer_.setSingleShot(true);
  next_replot_timer_.setTimerType(Qt::PreciseTimer);
  next_replot_timer_.setInterval(1);
  connect(&next_replot_timer_, &QTimer::timeout, this, &PlotPanel::replotNext);
  connect(&stream_timer_, &QTimer::timeout, this, [this] {
    if (replot_scheduled_) return;
    replot_scheduled_ = true;
    replotNext();
  });
}

QCustomPlot* PlotPanel::makePlot(const QString& title, const QString& xlabel, const QString& ylabel) {
  auto* plot = new QCustomPlot(this);
  theme::stylePlot(plot);
  plot->setMinimumSize(220, 160);
  plot->xAxis->setLabel(xlabel);
  plot->yAxis->setLabel(ylabel);
  QFont lf = plot->font();
  lf.setPointSizeF(8.5);
  plot->xAxis->setLabelFont(lf);
  plot->yAxis->setLabelFont(lf);
  plot->plotLayout()->insertRow(0);
  QFont tf = plot->font();
  tf.setPointSizeF(9.5);
  tf.setBold(true);
  auto* t = new QCPTextElement(plot, title, tf);
  t->setTextColor(theme::text());
  t->setMargins(QMargins(0, 4, 0, 0));
  plot->plotLayout()->addElement(0, 0, t);
  plot->setInteractions(QCP::iRangeDrag | QCP::iRangeZoom);
  plot->xAxis->setRange(0, duration_);
  return plot;
}

void PlotPanel::setScenario(const Scenario& s, const std::vector<Vector2d>& reference_path) {
  duration_ = s.simulation.duration;
  reference_->data()->clear();
  for (size_t i = 0; i < reference_path.size(); ++i)
    reference_->addData(double(i), reference_path[i].x(), reference_path[i].y());

  for (auto* line : limit_lines_) torque_->removeItem(line);
  limit_lines_.clear();
  torque_limit_ = 0;
  const VectorXd& lim = s.spatial ? s.spatial->torque_limit : s.system.torque_limit;
  // A spatial run's path is drawn in its reference's plane, along the plane's two axes.
  xy_->xAxis->setLabel(s.spatial ? tr("along e\u2081 [m]") : tr("x [m]"));
  xy_->yAxis->setLabel(s.spatial ? tr("along e\u2082 [m]") : tr("y [m]"));
  std::vector<double> levels;
  for (int i = 0; i < lim.size(); ++i)
    if (std::isfinite(lim(i)) && lim(i) > 0 && std::find(levels.begin(), levels.end(), lim(i)) == levels.end())
      levels.push_back(lim(i));
  for (double l : levels) {
    torque_limit_ = std::max(torque_limit_, l);
    for (double sign : {1.0, -1.0}) {
      auto* line = new QCPItemStraightLine(torque_);
      line->point1->setCoords(0, sign * l);
      line->point2->setCoords(1, sign * l);
      line->setPen(QPen(theme::limit(), 1.2, Qt::DashLine));
      limit_lines_.push_back(line);
    }
  }
  if (torque_limit_ <= 0) torque_limit_ = 1.0;
  for (QCustomPlot* p : {torque_, error_, timing_}) p->xAxis->setRange(0, duration_);
  fitPath();
  updateValueRanges();
  replotAll();
}

void PlotPanel::clearLane(int lane) {
  Lane& l = lanes_.at(lane);
  auto drop = [](QCustomPlot* plot, QCPAbstractPlottable* p) {
    if (p) plot->removePlottable(p);
  };
  drop(xy_, l.path);
  drop(xy_, l.predicted);
  drop(xy_, l.marker);
  drop(xy_, l.ref_marker);
  drop(xy_, cursor_marks_[lane]);
  cursor_marks_[lane] = nullptr;
  drop(error_, l.error);
  drop(timing_, l.timing);
  drop(timing_, l.prep);
  drop(timing_, l.feedback);
  for (auto* g : l.torques) drop(torque_, g);
  l = Lane{};
  updateLegends();
  updateValueRanges();
  replotAll();
}

void PlotPanel::clearAll() {
  for (int i = 0; i < kLanes; ++i)
    if (i != kBaselineLane) clearLane(i);
  setCursorTime(-1);
}

std::vector<QCPAbstractPlottable*> PlotPanel::Lane::named() const {
  std::vector<QCPAbstractPlottable*> all{path, predicted, error, timing, prep, feedback};
  all.insert(all.end(), torques.begin(), torques.end());
  all.erase(std::remove(all.begin(), all.end(), nullptr), all.end());
  return all;
}

void PlotPanel::setLaneLabel(int lane, const QString& label) {
  Lane& l = lanes_.at(lane);
  if (!l.path || l.label == label) return;
  // Each series' name begins with the lane's ("<label> u1", "<label> preparation").
  for (QCPAbstractPlottable* p : l.named())
    if (p->name().startsWith(l.label)) p->setName(label + p->name().mid(l.label.size()));
  l.label = label;
  for (QCustomPlot* p : {xy_, torque_, error_, timing_}) fitLegend(p);
  updateCursor();
  replotAll();
}

void PlotPanel::setLaneVisible(int lane, bool visible) {
  Lane& l = lanes_.at(lane);
  l.visible = visible;
  if (!l.path) return;
  std::vector<QCPAbstractPlottable*> all = l.named();
  for (QCPAbstractPlottable* p : {static_cast<QCPAbstractPlottable*>(l.marker), static_cast<QCPAbstractPlottable*>(l.ref_marker)})
    if (p) all.push_back(p);
  for (QCPAbstractPlottable* p : all) {
    p->setVisible(visible);
    const bool listed = p != l.marker && p != l.ref_marker && (p != l.predicted || !l.predicted->data()->isEmpty());
    if (visible && listed) p->addToLegend();
    else p->removeFromLegend();
  }
  if (cursor_marks_[lane]) cursor_marks_[lane]->setVisible(visible && cursor_t_ >= 0);
  updateLegends();
  updateValueRanges();
  updateCursor();
  replotAll();
}

void PlotPanel::setStreaming(bool on) {
  // While samples stream in, the series are drawn without antialiasing and with Qt's fast
  // polylines: a replot then takes a fraction of the time, and the window stays responsive.
  // The last replot of a run draws them smooth again.
  streaming_ = on;
  if (!on) stream_timer_.stop();
  for (QCustomPlot* p : {xy_, torque_, error_, timing_}) theme::setStreamingLook(p, on);
  if (!on) replotAll();
}

bool PlotPanel::laneVisible(int lane) const { return lanes_.at(lane).visible; }

void PlotPanel::setTimeRange(double lo, double hi) {
  // Paced as every other replot: a new span often comes as a run starts streaming.
  QCustomPlot* const plots[4] = {xy_, torque_, error_, timing_};
  unsigned changed = 0;
  moving_time_axes_ = true;
  for (int i = 1; i < 4; ++i)
    if (plots[i]->xAxis->range() != QCPRange(lo, hi)) {
      changed |= 1u << i;
      plots[i]->xAxis->setRange(lo, hi);
    }
  moving_time_axes_ = false;
  if (changed) replotAll(changed);
}

void PlotPanel::beginRun(int lane, const QString& label, int joints) {
  clearLane(lane);
  Lane& l = lanes_.at(lane);
  l.label = label;
  const bool baseline = lane == kBaselineLane;
  const QColor c = baseline ? theme::baseline() : theme::run(lane);
  // The compared run goes underneath, wider: where the two paths coincide both stay visible.
  // The baseline is thin and dotted, under both.
  const double width = lane == 0 ? 1.7 : baseline ? 1.6 : 3.4;
  const Qt::PenStyle style = baseline ? Qt::DotLine : Qt::SolidLine;
  l.path = new QCPCurve(xy_->xAxis, xy_->yAxis);
  l.path->setName(label);
  l.path->setPen(QPen(c, width, style));
  l.predicted = new QCPCurve(xy_->xAxis, xy_->yAxis);
  l.predicted->setName(tr("%1 predicted (horizon)").arg(label));
  l.predicted->setPen(QPen(lane == 0 ? theme::predicted() : theme::predicted().darker(135), 1.6));
  l.predicted->setScatterStyle(QCPScatterStyle(QCPScatterStyle::ssDisc, 3.5));
  l.predicted->removeFromLegend();  // added to the legend when it first has points
  l.marker = xy_->addGraph();
  l.marker->setLineStyle(QCPGraph::lsNone);
  l.marker->setScatterStyle(QCPScatterStyle(QCPScatterStyle::ssCircle, QPen(Qt::white, 1.5), QBrush(c), 9));
  l.marker->removeFromLegend();
  l.ref_marker = xy_->addGraph();
  l.ref_marker->setLineStyle(QCPGraph::lsNone);
  l.ref_marker->setScatterStyle(
      QCPScatterStyle(QCPScatterStyle::ssCrossCircle, QPen(theme::reference(), 1.4), Qt::NoBrush, 10));
  l.ref_marker->removeFromLegend();

  l.error = error_->addGraph();
  l.error->setName(label);
  l.error->setPen(QPen(c, lane == 0 ? 1.5 : baseline ? 1.5 : 2.6, style));
  l.timing = timing_->addGraph();
  l.timing->setName(label);
  l.timing->setPen(QPen(c, 1.2));
  l.timing->setLineStyle(QCPGraph::lsNone);
  l.timing->setScatterStyle(QCPScatterStyle(QCPScatterStyle::ssDisc, c, 3));
  l.timing->setScatterSkip(2);  // thousands of calls overlap: a disc every few pixels reads the same
  for (int j = 0; j < joints; ++j) {
    QCPGraph* g = torque_->addGraph();
    g->setName(tr("%1 u%2").arg(label).arg(j + 1));
    QColor cj = j == 0 ? c : (j == 1 ? c.lighter(125) : c.darker(120));
    g->setPen(QPen(cj, lane == 0 ? 1.5 : baseline ? 1.3 : 2.4, baseline ? Qt::DotLine : kJointStyles[j % 4]));
    l.torques.push_back(g);
  }
  if (lane > 0) {
    for (QCustomPlot* p : {xy_, torque_, error_, timing_})
      if (!p->layer(QStringLiteral("under")))
        p->addLayer(QStringLiteral("under"), p->layer(QStringLiteral("main")), QCustomPlot::limBelow);
    for (QCPAbstractPlottable* pl : std::initializer_list<QCPAbstractPlottable*>{l.path, l.error, l.timing})
      pl->setLayer(QStringLiteral("under"));
    for (auto* g : l.torques) g->setLayer(QStringLiteral("under"));
  }
  updateLegends();
  replotAll();
}

void PlotPanel::appendSamples(int lane, const std::vector<Sample>& samples) {
  Lane& l = lanes_.at(lane);
  if (!l.path || samples.empty()) return;
  const int n = int(samples.size());
  QVector<double> t(n), e(n), ms(n), idx, x, y;
  QVector<double> phase_t, prep_ms, feedback_ms;  // only the calls that report their phases
  idx.reserve(n);
  x.reserve(n);
  y.reserve(n);
  for (int i = 0; i < n; ++i) {
    const Sample& s = samples[i];
    t[i] = s.t;
    // The path keeps a point only once it moved a fraction of a millimetre: a curve cannot
    // be thinned by the plot itself, and fast controllers send thousands of samples.
    if (l.received == 0 || (s.ee - l.last_kept).norm() >= kPathResolution || i == n - 1) {
      idx.push_back(double(l.received));
      x.push_back(s.ee.x());
      y.push_back(s.ee.y());
      l.last_kept = s.ee;
    }
    ++l.received;
    e[i] = s.has_ee_ref ? eeError(s) * 1000.0 : 0.0;
    ms[i] = std::max(s.ctrl_ms, 1e-3);
    l.max_error_mm = std::max(l.max_error_mm, e[i]);
    l.max_ms = std::max(l.max_ms, ms[i]);
    for (int j = 0; j < s.u.size(); ++j) l.max_u = std::max(l.max_u, std::abs(s.u(j)));
    l.min_ms = std::min(l.min_ms, ms[i]);
    if (s.prep_ms > 0 || s.feedback_ms > 0) {
      phase_t.push_back(s.t);
      prep_ms.push_back(std::max(s.prep_ms, 1e-3));
      feedback_ms.push_back(std::max(s.feedback_ms, 1e-3));
      l.min_ms = std::min({l.min_ms, prep_ms.back(), feedback_ms.back()});
    }
  }
  // The baseline keeps its total time per call only: its phases would bury the live run's.
  if (!phase_t.isEmpty() && lane != kBaselineLane) {
    addPhaseGraphs(lane);
    l.prep->addData(phase_t, prep_ms, true);
    l.feedback->addData(phase_t, feedback_ms, true);
  }
  l.path->addData(idx, x, y, true);
  l.error->addData(t, e, true);
  l.timing->addData(t, ms, true);
  for (size_t j = 0; j < l.torques.size(); ++j) {
    QVector<double> u(n);
    for (int i = 0; i < n; ++i) u[i] = j < size_t(samples[i].u.size()) ? samples[i].u(j) : 0.0;
    l.torques[j]->addData(t, u, true);
  }
  const Sample& last = samples.back();
  // The baseline is a finished run: no current point, no horizon.
  const bool live = lane != kBaselineLane;
  if (live) l.marker->setData(QVector<double>{last.ee.x()}, QVector<double>{last.ee.y()});
  if (last.has_ee_ref && lane == 0)
    l.ref_marker->setData(QVector<double>{last.ee_ref.x()}, QVector<double>{last.ee_ref.y()});
  l.predicted->data()->clear();
  if (live && !last.predicted_ee.empty()) {
    for (size_t k = 0; k < last.predicted_ee.size(); ++k)
      l.predicted->addData(double(k), last.predicted_ee[k].x(), last.predicted_ee[k].y());
    if (!xy_->legend->hasItemWithPlottable(l.predicted)) {
      l.predicted->addToLegend();
      fitLegend(xy_);  // a new, long entry: the columns that fit may change
    }
  }
  // Keep the current point in view if the run wanders off the reference.
  const double m = 0.05;
  if (std::abs(last.ee.x() - xy_cx_) > xy_w_ / 2 - m || std::abs(last.ee.y() - xy_cy_) > xy_h_ / 2 - m) {
    const double x0 = std::min(xy_cx_ - xy_w_ / 2, last.ee.x() - m), x1 = std::max(xy_cx_ + xy_w_ / 2, last.ee.x() + m);
    const double y0 = std::min(xy_cy_ - xy_h_ / 2, last.ee.y() - m), y1 = std::max(xy_cy_ + xy_h_ / 2, last.ee.y() + m);
    xy_cx_ = (x0 + x1) / 2;
    xy_cy_ = (y0 + y1) / 2;
    xy_w_ = x1 - x0;
    xy_h_ = y1 - y0;
    applyEqualAspect();
  }
  updateValueRanges();
  replotAll();
}

void PlotPanel::addPhaseGraphs(int lane) {
  Lane& l = lanes_.at(lane);
  if (l.prep) return;
  // The two phases of a real-time iteration, under the total: preparation (before the state
  // is measured) and feedback (the delay the controller adds once it is).
  const double size = lane == 0 ? 4.5 : 5.5;
  const QColor prep = lane == 0 ? theme::warning() : theme::warning().darker(135);
  const QColor feedback = lane == 0 ? theme::reference() : theme::reference().darker(135);
  l.prep = timing_->addGraph();
  l.prep->setName(tr("%1 preparation").arg(l.label));
  l.prep->setPen(QPen(prep, 1.0));
  l.prep->setLineStyle(QCPGraph::lsNone);
  l.prep->setScatterStyle(QCPScatterStyle(QCPScatterStyle::ssTriangle, prep, size));
  l.prep->setScatterSkip(2);
  l.feedback = timing_->addGraph();
  l.feedback->setName(tr("%1 feedback").arg(l.label));
  l.feedback->setPen(QPen(feedback, 1.0));
  l.feedback->setLineStyle(QCPGraph::lsNone);
  l.feedback->setScatterStyle(QCPScatterStyle(QCPScatterStyle::ssCross, feedback, size));
  l.feedback->setScatterSkip(2);
  l.timing->setName(tr("%1 total").arg(l.label));
  if (lane > 0) {
    l.prep->setLayer(QStringLiteral("under"));
    l.feedback->setLayer(QStringLiteral("under"));
  }
  // Re-adding the total to its layer draws it last, over its parts.
  l.timing->setLayer(l.timing->layer());
  updateLegends();
}

void PlotPanel::fitPath() {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  auto take = [&](QCPCurve* c) {
    if (!c) return;
    for (auto it = c->data()->constBegin(); it != c->data()->constEnd(); ++it) {
      x0 = std::min(x0, it->key);
      x1 = std::max(x1, it->key);
      y0 = std::min(y0, it->value);
      y1 = std::max(y1, it->value);
    }
  };
  take(reference_);
  for (auto& l : lanes_) take(l.path);
  if (x0 > x1) {
    x0 = 0;
    x1 = 1;
    y0 = 0;
    y1 = 1;
  }
  const double span = std::max({x1 - x0, y1 - y0, 0.05});
  const double margin = 0.18 * span;
  xy_cx_ = (x0 + x1) / 2;
  xy_cy_ = (y0 + y1) / 2;
  xy_w_ = (x1 - x0) + 2 * margin;
  xy_h_ = (y1 - y0) + 2 * margin;
  applyEqualAspect();
  replotAll(1u);  // the path plot
}

void PlotPanel::applyEqualAspect() {
  const QRect r = xy_->axisRect()->rect();
  const double pw = std::max(r.width(), 10), ph = std::max(r.height(), 10);
  const double scale = std::max(xy_w_ / pw, xy_h_ / ph);  // metres per pixel, the same on both axes
  xy_->xAxis->setRange(xy_cx_ - scale * pw / 2, xy_cx_ + scale * pw / 2);
  xy_->yAxis->setRange(xy_cy_ - scale * ph / 2, xy_cy_ + scale * ph / 2);
}

void PlotPanel::withEqualAspectAt(int width, int height, const std::function<void()>& render) {
  // The path plot's ranges for an axis rect laid out at the export's size (the widget's
  // would stretch the square), then back to the widget's.
  const QRect viewport = xy_->viewport();
  xy_->setViewport(QRect(0, 0, width, height));
  xy_->plotLayout()->update(QCPLayoutElement::upLayout);
  applyEqualAspect();
  render();
  xy_->setViewport(viewport);
  xy_->plotLayout()->update(QCPLayoutElement::upLayout);
  applyEqualAspect();
  xy_->replot(QCustomPlot::rpQueuedReplot);
}

void PlotPanel::makeCursor() {
  const auto plots = timePlots();
  for (size_t i = 0; i < plots.size(); ++i) {
    auto* line = new QCPItemStraightLine(plots[i]);
    line->setPen(QPen(theme::text(), 1.0, Qt::DashDotLine));
    line->setSelectable(false);
    line->setVisible(false);
    auto* text = new QCPItemText(plots[i]);
    text->position->setType(QCPItemPosition::ptAxisRectRatio);
    text->position->setCoords(0.02, 0.03);
    text->setPositionAlignment(Qt::AlignTop | Qt::AlignLeft);
    text->setTextAlignment(Qt::AlignLeft);
    text->setColor(theme::text());
    text->setBrush(QBrush(QColor(0, 0, 0, 150)));
    text->setPadding(QMargins(4, 2, 4, 2));
    QFont f = plots[i]->font();
    f.setPointSizeF(8);
    text->setFont(f);
    text->setSelectable(false);
    text->setVisible(false);
    cursor_lines_[i] = line;
    cursor_texts_[i] = text;
  }
}

void PlotPanel::setCursorTime(double t) {
  cursor_t_ = t;
  updateCursor();
}

QString PlotPanel::cursorReadout(const QCustomPlot* plot) const {
  const auto plots = timePlots();
  for (size_t i = 0; i < plots.size(); ++i)
    if (plots[i] == plot && cursor_texts_[i]->visible()) return cursor_texts_[i]->text();
  return {};
}

void PlotPanel::updateCursor() {
  const bool on = cursor_t_ >= 0;
  const double t = cursor_t_;
  // The last value at or before t of each named series.
  auto valueAt = [t](const QCPGraph* g, double* v) {
    auto it = g->data()->findEnd(t, false);
    if (it == g->data()->constBegin()) return false;
    *v = (--it)->value;
    return true;
  };
  const auto plots = timePlots();
  for (size_t i = 0; i < plots.size(); ++i) {
    QStringList lines{tr("t = %1 s").arg(t, 0, 'f', 3)};
    for (int k = 0; on && k < plots[i]->graphCount(); ++k) {
      const QCPGraph* g = plots[i]->graph(k);
      double v = 0;
      if (g->visible() && !g->name().isEmpty() && valueAt(g, &v)) lines << QStringLiteral("%1  %2").arg(g->name()).arg(v, 0, 'g', 4);
    }
    cursor_lines_[i]->point1->setCoords(t, 0);
    cursor_lines_[i]->point2->setCoords(t, 1);
    cursor_lines_[i]->setVisible(on);
    cursor_texts_[i]->setText(lines.join(QLatin1Char('\n')));
    cursor_texts_[i]->setVisible(on);
  }
  for (int lane = 0; lane < kLanes; ++lane) {
    QCPGraph*& mark = cursor_marks_[lane];
    const QCPCurve* path = lanes_[lane].path;
    if (mark && (!on || !path)) mark->setVisible(false);
    if (!on || !path || path->data()->isEmpty()) continue;
    if (!mark) {
      mark = xy_->addGraph();
      mark->setLineStyle(QCPGraph::lsNone);
      mark->removeFromLegend();
      mark->setSelectable(QCP::stNone);
    }
    mark->setScatterStyle(QCPScatterStyle(QCPScatterStyle::ssCrossCircle, path->pen().color(), 11));
    auto it = path->data()->findEnd(t, false);
    if (it != path->data()->constBegin()) --it;
    mark->setData(QVector<double>{it->key}, QVector<double>{it->value});
    mark->setVisible(true);
  }
  replotAll();
}

bool PlotPanel::cursorMouseEvent(QCustomPlot* plot, QEvent* event) {
  auto* me = static_cast<QMouseEvent*>(event);
  const QPoint at = me->position().toPoint();
  const auto timeAt = [plot](const QPoint& p) { return std::clamp(plot->xAxis->pixelToCoord(p.x()), 0.0, 1e9); };
  switch (event->type()) {
    case QEvent::MouseButtonPress:
      if (me->button() != Qt::LeftButton) return false;
      press_at_ = at;
      // A press on the line drags the cursor instead of the axes.
      dragging_cursor_ = cursor_t_ >= 0 && std::abs(plot->xAxis->coordToPixel(cursor_t_) - at.x()) <= 5;
      if (dragging_cursor_) plot->setInteraction(QCP::iRangeDrag, false);
      return false;
    case QEvent::MouseMove:
      if (!dragging_cursor_ || !(me->buttons() & Qt::LeftButton)) return false;
      setCursorTime(timeAt(at));
      Q_EMIT cursorMoved(cursor_t_);
      return true;
    case QEvent::MouseButtonRelease: {
      if (me->button() != Qt::LeftButton) return false;
      const bool was_drag = dragging_cursor_;
      dragging_cursor_ = false;
      plot->setInteraction(QCP::iRangeDrag, true);
      // A click (not a pan) inside the axes puts the cursor there.
      if (!was_drag && (at - press_at_).manhattanLength() <= 3 && plot->axisRect()->rect().contains(at)) {
        setCursorTime(timeAt(at));
        Q_EMIT cursorMoved(cursor_t_);
      }
      return false;
    }
    default: return false;
  }
}

void PlotPanel::showEvent(QShowEvent* event) {
  QWidget::showEvent(event);
  if (replot_pending_) replotAll();
}

bool PlotPanel::eventFilter(QObject* watched, QEvent* event) {
  if (auto* plot = qobject_cast<QCustomPlot*>(watched); plot && plot != xy_ &&
      (event->type() == QEvent::MouseButtonPress || event->type() == QEvent::MouseMove ||
       event->type() == QEvent::MouseButtonRelease))
    if (cursorMouseEvent(plot, event)) return true;
  if (event->type() == QEvent::Resize)
    if (auto* plot = qobject_cast<QCustomPlot*>(watched)) fitLegend(plot);
  if (watched == xy_ && event->type() == QEvent::Resize) {
    // The axis rect takes its new size at the next layout pass; frame after it.
    QMetaObject::invokeMethod(
        this,
        [this] {
          xy_->plotLayout()->update(QCPLayoutElement::upLayout);
          applyEqualAspect();
          xy_->replot(QCustomPlot::rpQueuedReplot);
        },
        Qt::QueuedConnection);
  }
  return QWidget::eventFilter(watched, event);
}

void PlotPanel::updateValueRanges() {
  double emax = 1.0, tmax = 0.0, tmin = 1e9;
  bool any = false;
  for (auto& l : lanes_) {
    if (!l.path) continue;
    emax = std::max(emax, l.max_error_mm);
    if (l.max_ms > 0) {
      tmax = std::max(tmax, l.max_ms);
      tmin = std::min(tmin, l.min_ms);
      any = true;
    }
  }
  error_->yAxis->setRange(0, emax * 1.12);
  // Torques: the limit lines in view when the torques come near them, else a range that
  // shows the torques themselves (gentle NMPC torques would be flat lines otherwise).
  double umax = 0;
  for (auto& l : lanes_)
    if (l.path) umax = std::max(umax, l.max_u);
  const bool limits_in_view = umax <= 0 || umax > 0.4 * torque_limit_;
  const double urange = limits_in_view ? 1.15 * torque_limit_ : std::max(1.25 * umax, 1e-3);
  torque_->yAxis->setRange(-urange, urange);
  limit_note_->setText(tr("limit ±%1 N·m off scale").arg(torque_limit_));
  limit_note_->setVisible(!limits_in_view);
  if (any) {
    const double lo = std::pow(10.0, std::floor(std::log10(std::max(tmin, 1e-3))));
    const double hi = std::pow(10.0, std::ceil(std::log10(std::max(tmax * 1.05, lo * 10))));
    timing_->yAxis->setRange(lo, hi);
  }
}

void PlotPanel::fitLegend(QCustomPlot* plot) {
  // As many columns as the plot's width holds, so no name is cut.
  QCPLegend* legend = plot->legend;
  const int n = legend->itemCount();
  if (n == 0) return;
  int widest = 1;
  for (int i = 0; i < legend->elementCount(); ++i)
    if (QCPLayoutElement* el = legend->elementAt(i)) widest = std::max(widest, el->minimumOuterSizeHint().width());
  const int cols = std::clamp((plot->width() - 16) / (widest + legend->columnSpacing()), 1, n);
  if (legend->wrap() != cols) {
    legend->setWrap(cols);
    legend->setFillOrder(QCPLayoutGrid::foColumnsFirst, true);
  }
}

void PlotPanel::updateLegends() {
  // A legend row only where it names something: the path plot always (reference), the
  // torques when a run exists, error and timing when two runs are overlaid.
  const int runs = seriesCount();
  auto show = [](QCustomPlot* p, bool on) {
    if (p->legend->visible() == on) return;
    p->legend->setVisible(on);
    // An invisible legend still takes its row's height: remove it from the layout.
    if (on) {
      p->plotLayout()->addElement(2, 0, p->legend);
      p->plotLayout()->setRowStretchFactor(2, 0.001);
    } else {
      p->plotLayout()->take(p->legend);
      p->plotLayout()->simplify();
    }
  };
  show(torque_, runs > 0);
  show(error_, runs > 1);
  const bool phases = std::any_of(lanes_.begin(), lanes_.end(), [](const Lane& l) { return l.prep != nullptr; });
  show(timing_, runs > 1 || phases);
  for (QCustomPlot* p : {xy_, torque_, error_, timing_}) fitLegend(p);
}

void PlotPanel::replotAll(unsigned which) {
  // One plot per pass of the event loop: the four together take tens of milliseconds with
  // two long runs on screen, and the window must not stall that long. Hidden (another tab
  // in front), they wait for the next show.
  replot_pending_ |= which;
  if (!isVisible()) return;
  // While samples stream in, batches of both runs arrive every few tens of milliseconds:
  // the plots follow at about ten frames a second, leaving the event loop time between.
  if (streaming_) {
    if (!stream_timer_.isActive() && !replot_scheduled_) stream_timer_.start();
    return;
  }
  if (!replot_scheduled_) {
    replot_scheduled_ = true;
    next_replot_timer_.start();
  }
}

void PlotPanel::replotNext() {
  QCustomPlot* const plots[4] = {xy_, torque_, error_, timing_};
  for (int i = 0; i < 4; ++i) {
    if (!(replot_pending_ & (1u << i))) continue;
    replot_pending_ &= ~(1u << i);
    plots[i]->replot(QCustomPlot::rpRefreshHint);
    break;
  }
  if (replot_pending_)
    next_replot_timer_.start();
  else
    replot_scheduled_ = false;
}

int PlotPanel::pointCount(int lane) const { return lanes_.at(lane).received; }

int PlotPanel::phasePointCount(int lane) const {
  const Lane& l = lanes_.at(lane);
  return l.prep ? l.prep->dataCount() : 0;
}

bool PlotPanel::hasRun(int lane) const { return lanes_.at(lane).path != nullptr; }

int PlotPanel::seriesCount() const {
  return int(std::count_if(lanes_.begin(), lanes_.end(), [](const Lane& l) { return l.path != nullptr; }));
}

QString PlotPanel::laneLabel(int lane) const { return lanes_.at(lane).label; }

bool PlotPanel::exportPng(const QString& path, QString* error, int width, int height) {
  QImage sheet(width, height, QImage::Format_ARGB32);
  sheet.fill(theme::window());
  QPainter p(&sheet);
  const int w = width / 2, h = height / 2;
  const QCustomPlot* plots[4] = {xy_, torque_, error_, timing_};
  for (int i = 0; i < 4; ++i) {
    auto* plot = const_cast<QCustomPlot*>(plots[i]);
    if (plot == xy_) {
      withEqualAspectAt(w - 4, h - 4, [&] { p.drawPixmap(2, 2, xy_->toPixmap(w - 4, h - 4)); });
    } else {
      p.drawPixmap((i % 2) * w + 2, (i / 2) * h + 2, plot->toPixmap(w - 4, h - 4));
    }
  }
  p.end();
  const QString tmp = path + QStringLiteral(".part");
  if (!sheet.save(tmp, "PNG")) {
    if (error) *error = tr("Cannot write %1").arg(path);
    QFile::remove(tmp);
    return false;
  }
  QFile::remove(path);
  if (!QFile::rename(tmp, path)) {
    if (error) *error = tr("Cannot write %1").arg(path);
    return false;
  }
  return true;
}

bool PlotPanel::exportPdf(const QString& path, QString* error) {
  const QString tmp = path + QStringLiteral(".part");
  {
    QPdfWriter writer(tmp);
    writer.setPageSize(QPageSize(QPageSize::A4));
    writer.setPageOrientation(QPageLayout::Landscape);
    writer.setResolution(96);
    writer.setCreator(QStringLiteral("spacearm"));
    writer.setTitle(tr("spacearm plots"));
    QCPPainter painter(&writer);
    if (!painter.isActive()) {
      if (error) *error = tr("Cannot write %1").arg(path);
      return false;
    }
    painter.setMode(QCPPainter::pmVectorized);
    painter.setMode(QCPPainter::pmNoCaching);
    const QRect page = writer.pageLayout().paintRectPixels(writer.resolution());
    const int w = page.width() / 2, h = page.height() / 2;
    QCustomPlot* plots[4] = {xy_, torque_, error_, timing_};
    for (int i = 0; i < 4; ++i) {
      painter.save();
      painter.translate((i % 2) * w, (i / 2) * h);
      if (plots[i] == xy_) withEqualAspectAt(w - 6, h - 6, [&] { xy_->toPainter(&painter, w - 6, h - 6); });
      else plots[i]->toPainter(&painter, w - 6, h - 6);
      painter.restore();
    }
    painter.end();
  }
  QFile::remove(path);
  if (!QFile::rename(tmp, path)) {
    if (error) *error = tr("Cannot write %1").arg(path);
    return false;
  }
  return true;
}

}  // namespace spacearm::ui
