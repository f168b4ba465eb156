#include <qcustomplot.h>

#include <QComboBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QInputDialog>
#include <QLabel>
#include <QMouseEvent>
#include <QSettings>
#include <QSplitter>
#include <QTimer>
#include <QToolButton>
#include <QTreeWidget>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <spacearm/ui/signal_panel.hpp>
#include <spacearm/ui/theme.hpp>

namespace spacearm::ui {

namespace {
const QString kPickedKey = QStringLiteral("signals/picked");
const QString kLayoutsKey = QStringLiteral("signals/layouts");
constexpr int kNameRole = Qt::UserRole;
const Qt::PenStyle kLaneStyles[SignalPanel::kLanes] = {Qt::SolidLine, Qt::DashLine, Qt::DotLine};
}  // namespace

SignalPanel::SignalPanel(QSettings* settings, QWidget* parent) : QWidget(parent), settings_(settings) {
  picker_ = new QTreeWidget(this);
  picker_->setObjectName(QStringLiteral("signalPicker"));
  picker_->setColumnCount(2);
  picker_->setHeaderLabels({tr("Signal"), tr("Unit")});
  picker_->header()->setSectionResizeMode(0, QHeaderView::Stretch);
  picker_->header()->setSectionResizeMode(1, QHeaderView::ResizeToContents);
  picker_->header()->setStretchLastSection(false);
  picker_->setRootIsDecorated(true);
  picker_->setMinimumWidth(230);
  connect(picker_, &QTreeWidget::itemChanged, this, [this](QTreeWidgetItem* item, int) {
    if (building_ || item->data(0, kNameRole).isNull()) return;
    QStringList picked;
    for (int g = 0; g < picker_->topLevelItemCount(); ++g)
      for (int i = 0; i < picker_->topLevelItem(g)->childCount(); ++i) {
        QTreeWidgetItem* it = picker_->topLevelItem(g)->child(i);
        if (it->checkState(0) == Qt::Checked) picked << it->data(0, kNameRole).toString();
      }
    // Columns no lane records now stay picked for the next run that has them.
    for (const QString& name : picked_)
      if (!picked.contains(name) && !availableSignals().contains(name)) picked << name;
    picked_ = picked;
    persistCurrent();
    rebuildPlot();
  });

  layouts_ = new QComboBox(this);
  layouts_->setObjectName(QStringLiteral("signalLayouts"));
  layouts_->setToolTip(tr("Saved sets of signals"));
  layouts_->setSizeAdjustPolicy(QComboBox::AdjustToContents);
  connect(layouts_, &QComboBox::activated, this, [this](int i) {
    if (i > 0) applyLayout(layouts_->itemText(i));
  });
  auto* save = new QToolButton(this);
  save->setText(tr("Save\u2026"));
  save->setToolTip(tr("Save the picked signals as a layout"));
  connect(save, &QToolButton::clicked, this, [this] {
    bool ok = false;
    const QString name = QInputDialog::getText(this, tr("Save signal layout"), tr("Name:"), QLineEdit::Normal,
                                               layouts_->currentIndex() > 0 ? layouts_->currentText() : QString(), &ok)
                             .trimmed();
    if (ok && !name.isEmpty()) saveLayout(name);
  });
  auto* remove = new QToolButton(this);
  remove->setIcon(theme::icon(QStringLiteral("delete")));
  remove->setToolTip(tr("Delete the selected layout"));
  connect(remove, &QToolButton::clicked, this, [this] {
    if (!settings_ || layouts_->currentIndex() <= 0) return;
    QVariantMap all = settings_->value(kLayoutsKey).toMap();
    all.remove(layouts_->currentText());
    settings_->setValue(kLayoutsKey, all);
    layouts_->removeItem(layouts_->currentIndex());
    layouts_->setCurrentIndex(0);
  });
  auto* top = new QHBoxLayout;
  top->setContentsMargins(4, 4, 4, 2);
  top->addWidget(new QLabel(tr("Layout:"), this));
  top->addWidget(layouts_, 1);
  top->addWidget(save);
  top->addWidget(remove);
  auto* left = new QWidget(this);
  auto* lv = new QVBoxLayout(left);
  lv->setContentsMargins(0, 0, 0, 0);
  lv->addLayout(top);
  lv->addWidget(picker_, 1);

  plot_ = new QCustomPlot(this);
  plot_->setObjectName(QStringLiteral("signalPlot"));
  theme::stylePlot(plot_);
  plot_->setInteractions(QCP::iRangeDrag | QCP::iRangeZoom);
  // The legend below the strips, in rows, so it never hides data.
  plot_->axisRect()->insetLayout()->take(plot_->legend);
  plot_->legend->setFillOrder(QCPLayoutGrid::foColumnsFirst);
  plot_->legend->setWrap(3);
  plot_->legend->setBorderPen(Qt::NoPen);
  plot_->legend->setBrush(Qt::NoBrush);
  connect(plot_, &QCustomPlot::mousePress, this, [this](QMouseEvent* e) { press_at_ = e->position().toPoint(); });
  connect(plot_, &QCustomPlot::mouseRelease, this, [this](QMouseEvent* e) {
    // A click (not a pan) on a strip puts the time cursor there.
    const QPoint at = e->position().toPoint();
    if (e->button() != Qt::LeftButton || (at - press_at_).manhattanLength() > 3) return;
    for (QCPAxisRect* r : strips_)
      if (r->rect().contains(at)) {
        setCursorTime(std::max(r->axis(QCPAxis::atBottom)->pixelToCoord(at.x()), 0.0));
        Q_EMIT cursorMoved(cursor_t_);
        return;
      }
  });
  readout_ = new QLabel(this);
  readout_->setObjectName(QStringLiteral("signalReadout"));
  readout_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  readout_->setWordWrap(true);
  lv->addWidget(readout_);

  auto* split = new QSplitter(Qt::Horizontal, this);
  split->addWidget(left);
  split->addWidget(plot_);
  split->setStretchFactor(0, 0);
  split->setStretchFactor(1, 1);
  split->setSizes({260, 900});
  auto* h = new QHBoxLayout(this);
  h->setContentsMargins(0, 0, 0, 0);
  h->addWidget(split);

  replot_timer_.setSingleShot(true);
  replot_timer_.setInterval(60);
  connect(&replot_timer_, &QTimer::timeout, this, &SignalPanel::replotNow);

  layouts_->addItem(tr("(layouts)"));
  if (settings_) {
    for (const QString& name : settings_->value(kLayoutsKey).toMap().keys()) layouts_->addItem(name);
    picked_ = settings_->value(kPickedKey, QStringList{QStringLiteral("q1"), QStringLiteral("q2")}).toStringList();
  } else {
    picked_ = {QStringLiteral("q1"), QStringLiteral("q2")};
  }
  rebuildPicker();
  rebuildPlot();
}

const RecordedSignal* SignalPanel::describe(const QString& name) const {
  const std::string n = name.toStdString();
  for (const Lane& l : lanes_)
    for (const RecordedSignal& s : l.columns)
      if (s.name == n) return &s;
  return nullptr;
}

QStringList SignalPanel::availableSignals() const {
  QStringList names;
  for (const Lane& l : lanes_)
    for (const RecordedSignal& s : l.columns)
      if (s.name != "t" && !names.contains(QString::fromStdString(s.name))) names << QString::fromStdString(s.name);
  return names;
}

QStringList SignalPanel::pickedSignals() const { return picked_; }

void SignalPanel::setPickedSignals(const QStringList& names) {
  picked_ = names;
  persistCurrent();
  rebuildPicker();
  rebuildPlot();
}

void SignalPanel::persistCurrent() {
  if (settings_) settings_->setValue(kPickedKey, picked_);
}

void SignalPanel::saveLayout(const QString& name) {
  if (settings_) {
    QVariantMap all = settings_->value(kLayoutsKey).toMap();
    all.insert(name, picked_);
    settings_->setValue(kLayoutsKey, all);
  }
  if (layouts_->findText(name) < 0) layouts_->addItem(name);
  layouts_->setCurrentIndex(layouts_->findText(name));
}

QStringList SignalPanel::layoutNames() const {
  QStringList names;
  for (int i = 1; i < layouts_->count(); ++i) names << layouts_->itemText(i);
  return names;
}

void SignalPanel::applyLayout(const QString& name) {
  if (!settings_) return;
  const QVariantMap all = settings_->value(kLayoutsKey).toMap();
  if (!all.contains(name)) return;
  layouts_->setCurrentIndex(layouts_->findText(name));
  setPickedSignals(all.value(name).toStringList());
}

void SignalPanel::rebuildPicker() {
  building_ = true;
  picker_->clear();
  // Every lane's columns, each once, grouped as recorded.
  std::vector<const RecordedSignal*> seen;
  for (const Lane& l : lanes_)
    for (const RecordedSignal& s : l.columns)
      if (s.name != "t" && std::none_of(seen.begin(), seen.end(), [&](const RecordedSignal* o) { return o->name == s.name; }))
        seen.push_back(&s);
  for (const RecordedSignal* s : seen) {
    const QString group = QString::fromStdString(s->group);
    QTreeWidgetItem* parent = nullptr;
    for (int g = 0; g < picker_->topLevelItemCount(); ++g)
      if (picker_->topLevelItem(g)->text(0) == group) parent = picker_->topLevelItem(g);
    if (!parent) {
      parent = new QTreeWidgetItem(picker_, {group});
      parent->setFlags(Qt::ItemIsEnabled);
      parent->setExpanded(true);
    }
    const QString name = QString::fromStdString(s->name);
    auto* item = new QTreeWidgetItem(parent, {QString::fromStdString(s->label), QString::fromStdString(s->unit)});
    item->setData(0, kNameRole, name);
    item->setToolTip(0, tr("Column %1 of timeseries.csv").arg(name));
    item->setFlags(Qt::ItemIsEnabled | Qt::ItemIsUserCheckable | Qt::ItemIsSelectable);
    item->setCheckState(0, picked_.contains(name) ? Qt::Checked : Qt::Unchecked);
  }
  if (seen.empty()) {
    auto* hint = new QTreeWidgetItem(picker_, {tr("Run the scenario to list its signals")});
    hint->setFlags(Qt::ItemIsEnabled);
  }
  building_ = false;
}

void SignalPanel::beginRun(int lane, const QString& label, int joints, const std::vector<std::string>& extra_names,
                           bool spatial) {
  const QStringList before = availableSignals();
  Lane& l = lanes_.at(lane);
  l = Lane{};
  l.active = true;
  l.label = label;
  if (spatial) {
    l.spatial_columns = recordedSpatialSignals(joints, extra_names);
    for (const RecordedSpatialSignal& c : l.spatial_columns)
      l.columns.push_back({c.name, c.label, c.unit, c.group, {}, {}});
  } else {
    l.columns = recordedSignals(joints, extra_names);
  }
  l.values.assign(l.columns.size(), {});
  if (availableSignals() != before) rebuildPicker();
  rebuildPlot();
}

void SignalPanel::clearLane(int lane) {
  if (!lanes_.at(lane).active) return;
  const QStringList before = availableSignals();
  lanes_.at(lane) = Lane{};
  if (availableSignals() != before) rebuildPicker();
  rebuildPlot();
}

void SignalPanel::clearRuns() {
  if (!lanes_[0].active && !lanes_[1].active) return;
  const QStringList before = availableSignals();
  lanes_[0] = Lane{};
  lanes_[1] = Lane{};
  if (availableSignals() != before) rebuildPicker();
  rebuildPlot();
}

void SignalPanel::setLaneLabel(int lane, const QString& label) {
  lanes_.at(lane).label = label;
  rebuildPlot();
}

void SignalPanel::setLaneVisible(int lane, bool visible) {
  lanes_.at(lane).visible = visible;
  for (const GraphRef& g : graphs_)
    if (g.lane == lane) {
      g.graph->setVisible(visible);
      if (visible) g.graph->addToLegend();
      else g.graph->removeFromLegend();
    }
  requestReplot();
}

void SignalPanel::setStreaming(bool on) {
  // As the live plots: plain and fast while samples stream in, smooth once the runs end.
  theme::setStreamingLook(plot_, on);
  if (!on) requestReplot();
}

void SignalPanel::setDuration(double seconds) {
  setTimeRange(0, seconds);
}

void SignalPanel::appendSamples(int lane, const std::vector<Sample>& samples) {
  append(lane, samples, lanes_.at(lane).columns);
}

void SignalPanel::appendSamples(int lane, const std::vector<SpatialSample>& samples) {
  append(lane, samples, lanes_.at(lane).spatial_columns);
}

template <class SampleT>
void SignalPanel::append(int lane, const std::vector<SampleT>& samples,
                         const std::vector<RecordedSignalOf<SampleT>>& columns) {
  Lane& l = lanes_.at(lane);
  // A lane whose run is of the other kind has no values for these samples.
  if (!l.active || samples.empty() || columns.empty() || columns.size() != l.columns.size() || !columns.front().value)
    return;
  const size_t first = l.t.size();
  for (const SampleT& s : samples) {
    l.t.push_back(s.t);
    for (size_t k = 0; k < columns.size(); ++k) l.values[k].push_back(columns[k].value(s));
  }
  const QVector<double> t(l.t.begin() + first, l.t.end());
  for (const GraphRef& g : graphs_)
    if (g.lane == lane) {
      const auto& v = l.values[g.signal];
      g.graph->addData(t, QVector<double>(v.begin() + first, v.end()), true);
    }
  requestReplot();
}

void SignalPanel::rebuildPlot() {
  plot_->clearGraphs();
  plot_->clearItems();
  graphs_.clear();
  cursor_lines_.clear();
  if (plot_->plotLayout()->hasElement(plot_->plotLayout()->rowCount() - 1, 0) &&
      plot_->plotLayout()->element(plot_->plotLayout()->rowCount() - 1, 0) == plot_->legend)
    plot_->plotLayout()->take(plot_->legend);
  plot_->plotLayout()->clear();
  strips_.clear();

  // One strip per unit, in the order the units are first picked.
  QStringList units;
  for (const QString& name : picked_)
    if (const RecordedSignal* s = describe(name); s && !units.contains(QString::fromStdString(s->unit)))
      units << QString::fromStdString(s->unit);
  auto* group = new QCPMarginGroup(plot_);
  const int strips = std::max<int>(1, units.size());
  for (int i = 0; i < strips; ++i) {
    auto* rect = new QCPAxisRect(plot_);
    theme::styleAxisRect(rect);
    rect->setMarginGroup(QCP::msLeft | QCP::msRight, group);
    // Time only: each strip's value axis always fits what is in view.
    rect->setRangeDrag(Qt::Horizontal);
    rect->setRangeZoom(Qt::Horizontal);
    QFont lf = plot_->font();
    lf.setPointSizeF(8.5);
    QCPAxis* x = rect->axis(QCPAxis::atBottom);
    QCPAxis* y = rect->axis(QCPAxis::atLeft);
    x->setLabelFont(lf);
    y->setLabelFont(lf);
    x->setRange(lo_, hi_);
    if (i == strips - 1) x->setLabel(tr("t [s]"));
    if (!units.isEmpty()) y->setLabel(units[i].isEmpty() ? tr("[\u2013]") : QStringLiteral("[%1]").arg(units[i]));
    plot_->plotLayout()->addElement(i, 0, rect);
    strips_.push_back(rect);
    // Zooming or panning one strip's time axis moves the others, and the live plots.
    connect(x, qOverload<const QCPRange&>(&QCPAxis::rangeChanged), this, [this, x](const QCPRange& r) {
      if (building_) return;
      lo_ = r.lower;
      hi_ = r.upper;
      building_ = true;  // the other strips follow without announcing it again
      for (QCPAxisRect* o : strips_)
        if (o->axis(QCPAxis::atBottom) != x && o->axis(QCPAxis::atBottom)->range() != r) o->axis(QCPAxis::atBottom)->setRange(r);
      building_ = false;
      Q_EMIT timeRangeChanged(r.lower, r.upper);
      requestReplot();
    });
    auto* line = new QCPItemStraightLine(plot_);
    line->setClipAxisRect(rect);
    line->point1->setAxes(x, y);
    line->point2->setAxes(x, y);
    line->setPen(QPen(theme::text(), 1.0, Qt::DashDotLine));
    line->setSelectable(false);
    cursor_lines_.push_back(line);
  }
  if (units.isEmpty()) {
    auto* hint = new QCPItemText(plot_);
    hint->setClipAxisRect(strips_[0]);
    hint->position->setAxisRect(strips_[0]);
    hint->position->setType(QCPItemPosition::ptAxisRectRatio);
    hint->position->setCoords(0.5, 0.5);
    hint->setColor(theme::dimText());
    hint->setText(tr("Pick signals on the left"));
  }
  int active = 0;
  for (const Lane& l : lanes_) active += l.active;
  for (int k = 0; k < picked_.size(); ++k) {
    const RecordedSignal* s = describe(picked_[k]);
    if (!s) continue;
    QCPAxisRect* rect = strips_[units.indexOf(QString::fromStdString(s->unit))];
    for (int lane = 0; lane < kLanes; ++lane) {
      const Lane& l = lanes_[lane];
      auto it = std::find_if(l.columns.begin(), l.columns.end(), [&](const RecordedSignal& r) { return r.name == s->name; });
      if (!l.active || it == l.columns.end()) continue;
      const int index = int(it - l.columns.begin());
      QCPGraph* g = plot_->addGraph(rect->axis(QCPAxis::atBottom), rect->axis(QCPAxis::atLeft));
      g->setName(active > 1 ? QStringLiteral("%1 \u2014 %2").arg(QString::fromStdString(s->label), l.label)
                            : QString::fromStdString(s->label));
      g->setPen(QPen(theme::run(k), lane == 0 ? 1.5 : 1.8, kLaneStyles[lane]));
      g->setData(QVector<double>(l.t.begin(), l.t.end()),
                 QVector<double>(l.values[index].begin(), l.values[index].end()), true);
      g->setVisible(l.visible);
      if (!l.visible) g->removeFromLegend();
      graphs_.push_back({lane, index, g});
    }
  }
  plot_->plotLayout()->addElement(strips, 0, plot_->legend);
  plot_->plotLayout()->setRowStretchFactor(strips, 0.001);
  plot_->legend->setVisible(!graphs_.empty());
  updateCursor();
  requestReplot();
}

void SignalPanel::requestReplot() {
  // Hidden, the plot waits: the tab's first show draws it whole.
  if (!isVisible()) {
    replot_pending_ = true;
    return;
  }
  // Samples arrive in batches from two runs: one replot for those of the next 60 ms.
  if (!replot_timer_.isActive()) replot_timer_.start();
}

void SignalPanel::replotNow() {
  replot_pending_ = false;
  for (QCPAxisRect* rect : strips_) {
    bool first = true;
    for (const GraphRef& g : graphs_)
      if (g.graph->valueAxis() == rect->axis(QCPAxis::atLeft) && g.graph->visible() && !g.graph->data()->isEmpty()) {
        bool found = false;
        const QCPRange r = g.graph->getValueRange(found, QCP::sdBoth, rect->axis(QCPAxis::atBottom)->range());
        if (!found) continue;
        const QCPRange now = rect->axis(QCPAxis::atLeft)->range();
        QCPRange want = first ? r : QCPRange(std::min(now.lower, r.lower), std::max(now.upper, r.upper));
        rect->axis(QCPAxis::atLeft)->setRange(want);
        first = false;
      }
    QCPAxis* y = rect->axis(QCPAxis::atLeft);
    if (!first) {
      const double pad = std::max(0.06 * y->range().size(), 1e-12 + 1e-9 * std::abs(y->range().center()));
      y->setRange(y->range().lower - pad, y->range().upper + pad);
    }
  }
  plot_->replot(QCustomPlot::rpQueuedReplot);
}

void SignalPanel::showEvent(QShowEvent* event) {
  QWidget::showEvent(event);
  if (replot_pending_) replotNow();
}

void SignalPanel::setTimeRange(double lo, double hi) {
  if (lo_ == lo && hi_ == hi) return;
  lo_ = lo;
  hi_ = hi;
  building_ = true;
  for (QCPAxisRect* r : strips_) r->axis(QCPAxis::atBottom)->setRange(lo, hi);
  building_ = false;
  requestReplot();
}

void SignalPanel::setCursorTime(double t) {
  cursor_t_ = t;
  updateCursor();
  if (isVisible()) replotNow();
  else replot_pending_ = true;
}

void SignalPanel::updateCursor() {
  readout_->setText(cursorReadout());
  for (QCPItemStraightLine* line : cursor_lines_) {
    line->point1->setCoords(cursor_t_, 0);
    line->point2->setCoords(cursor_t_, 1);
    line->setVisible(cursor_t_ >= 0);
  }
}

QString SignalPanel::cursorReadout() const {
  if (cursor_t_ < 0) return {};
  QStringList lines{tr("t = %1 s").arg(cursor_t_, 0, 'f', 3)};
  for (const GraphRef& g : graphs_) {
    if (!g.graph->visible()) continue;
    auto it = g.graph->data()->findEnd(cursor_t_, false);
    if (it == g.graph->data()->constBegin()) continue;
    --it;
    lines << QStringLiteral("%1  %2").arg(g.graph->name()).arg(it->value, 0, 'g', 4);
  }
  return lines.join(QLatin1Char('\n'));
}

int SignalPanel::graphCount(int lane) const {
  return int(std::count_if(graphs_.begin(), graphs_.end(), [lane](const GraphRef& g) { return g.lane == lane; }));
}

}  // namespace spacearm::ui
