#include <QApplication>
#include <QClipboard>
#include <QDateTime>
#include <QHBoxLayout>
#include <QDialog>
#include <QDialogButtonBox>
#include <QHeaderView>
#include <QInputDialog>
#include <QMenu>
#include <QTableWidget>
#include <QTimer>
#include <QToolButton>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <limits>
#include <spacearm/parameters.hpp>
#include <spacearm/ui/metrics_table.hpp>
#include <spacearm/ui/theme.hpp>

namespace spacearm::ui {

namespace {

struct Column {
  QString head, tip;
  int better = -1;  ///< -1: lower is better, +1: higher is better, 0: neither
};

std::vector<Column> columns(int joints) {
  std::vector<Column> c{{QObject::tr("RMS err\n[mm]"), QObject::tr("RMS end-effector error")},
                        {QObject::tr("max err\n[mm]"), QObject::tr("Largest end-effector error")}};
  for (int j = 0; j < joints; ++j)
    c.push_back(
        {QObject::tr("max |u%1|\n[N\u00b7m]").arg(j + 1), QObject::tr("Largest |torque| of joint %1").arg(j + 1)});
  c.push_back({QObject::tr("effort\n[N\u00b2m\u00b2s]"), QObject::tr("Control effort \u222b u\u1d40u dt")});
  c.push_back({QObject::tr("max du/dt\n[N\u00b7m/s]"), QObject::tr("Largest torque rate")});
  c.push_back({QObject::tr("base drift\n[mm]"), QObject::tr("Satellite position drift at the end")});
  c.push_back({QObject::tr("att. drift\n[mrad]"), QObject::tr("Satellite attitude change at the end")});
  // The drifts of conserved quantities measure the integrator, not the tuning: uncoloured.
  c.push_back({QObject::tr("\u0394p\n[N\u00b7s]"), QObject::tr("Linear momentum drift (zero in exact arithmetic)"), 0});
  c.push_back({QObject::tr("\u0394L\n[N\u00b7m\u00b7s]"),
               QObject::tr("Angular momentum drift (zero in exact arithmetic)"), 0});
  c.push_back({QObject::tr("CoM drift\n[mm]"), QObject::tr("Drift of the system's centre of mass"), 0});
  // The times are left uncoloured against a baseline: they move with the machine's load
  // by more than any fixed threshold (their tool tips still give both values).
  c.push_back({QObject::tr("ctrl med\n[ms]"), QObject::tr("Controller time per call, median"), 0});
  c.push_back({QObject::tr("ctrl p95\n[ms]"), QObject::tr("Controller time per call, 95th percentile"), 0});
  c.push_back({QObject::tr("ctrl max\n[ms]"), QObject::tr("Controller time per call, worst"), 0});
  c.push_back({QObject::tr("wall\n[s]"), QObject::tr("Wall time of the run"), 0});
  c.push_back({QObject::tr("RTF"), QObject::tr("Real-time factor: simulated time per wall time"), 0});
  c.push_back({QObject::tr("steps"), QObject::tr("Control periods simulated"), 0});
  c.push_back({QObject::tr("fails"), QObject::tr("Control instants whose solver status was not Ok")});
  return c;
}

/// Three significant digits in every column ("12.3", "0.0456", "2.50e-04"); from 1000 on,
/// the whole number ("12346").
QString num(double v) {
  if (!std::isfinite(v)) return QStringLiteral("\u2013");
  const double a = std::abs(v);
  if (a == 0) return QStringLiteral("0");
  if (a < 1e-3 || a >= 1e5) return QString::number(v, 'e', 2);
  const int decimals = std::max(0, 2 - int(std::floor(std::log10(a) + 1e-12)));
  // Rounding may carry into a new digit (99.96 → "100.0"): one decimal fewer then.
  QString text = QString::number(v, 'f', decimals);
  if (decimals > 0 && std::abs(text.toDouble()) >= std::pow(10.0, 3 - decimals)) text = QString::number(v, 'f', decimals - 1);
  return text;
}

const double kNA = std::numeric_limits<double>::quiet_NaN();

/// The figures of a run in the columns' order (NaN where a figure has no value).
std::vector<double> figures(const Metrics& m, int joints) {
  std::vector<double> v{m.rms_error_m * 1000.0, m.max_error_m * 1000.0};
  for (int j = 0; j < joints; ++j) v.push_back(j < m.max_abs_torque_Nm.size() ? m.max_abs_torque_Nm(j) : kNA);
  v.insert(v.end(), {m.effort, m.max_torque_rate, m.base_drift_position.norm() * 1000.0, m.base_drift_attitude * 1000.0,
                     m.linear_momentum_drift, m.angular_momentum_drift, m.com_drift_m * 1000.0, m.ctrl_median_ms,
                     m.ctrl_p95_ms, m.ctrl_max_ms, m.wall_time_s, m.real_time_factor, double(m.steps),
                     double(m.failures)});
  return v;
}


}  // namespace

MetricsTable::MetricsTable(QWidget* parent) : QWidget(parent) {
  table_ = new QTableWidget(this);
  table_->setObjectName(QStringLiteral("metricsTable"));
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  table_->setAlternatingRowColors(true);
  table_->verticalHeader()->setDefaultSectionSize(22);
  table_->verticalHeader()->setSectionResizeMode(QHeaderView::Fixed);
  table_->horizontalHeader()->setDefaultAlignment(Qt::AlignCenter);
  table_->horizontalHeader()->setMinimumSectionSize(54);
  setHeaders();
  table_->horizontalHeader()->setSectionResizeMode(QHeaderView::Stretch);
  table_->setContextMenuPolicy(Qt::CustomContextMenu);
  connect(table_, &QWidget::customContextMenuRequested, this, [this](const QPoint& at) {
    const int row = table_->rowAt(at.y());
    if (row >= 0) showMenu(row, table_->viewport()->mapToGlobal(at));
  });
  QHeaderView* rows = table_->verticalHeader();
  rows->setContextMenuPolicy(Qt::CustomContextMenu);
  connect(rows, &QWidget::customContextMenuRequested, this, [this, rows](const QPoint& at) {
    const int row = rows->logicalIndexAt(at);
    if (row >= 0) showMenu(row, rows->mapToGlobal(at));
  });
  connect(rows, &QHeaderView::sectionDoubleClicked, this, &MetricsTable::askToRename);

  auto* copy = new QToolButton(this);
  copy->setText(tr("Copy CSV"));
  copy->setToolTip(tr("Copy the table to the clipboard as CSV"));
  copy->setAutoRaise(true);
  connect(copy, &QToolButton::clicked, this, [this] { QApplication::clipboard()->setText(toCsv()); });
  auto* clearb = new QToolButton(this);
  clearb->setIcon(theme::icon(QStringLiteral("delete")));
  clearb->setText(tr("Clear"));
  clearb->setToolButtonStyle(Qt::ToolButtonTextBesideIcon);
  clearb->setAutoRaise(true);
  connect(clearb, &QToolButton::clicked, this, &MetricsTable::clear);
  auto* side = new QVBoxLayout;
  side->setContentsMargins(2, 0, 2, 0);
  side->addWidget(copy);
  side->addWidget(clearb);
  side->addStretch(1);
  auto* h = new QHBoxLayout(this);
  h->setContentsMargins(0, 0, 0, 0);
  h->setSpacing(0);
  h->addWidget(table_, 1);
  h->addLayout(side);
}

int MetricsTable::insertRow(Record record, int at) {
  table_->insertRow(at);
  for (auto& l : live_)
    if (l.active && l.row >= at) ++l.row;
  const int id = next_id_++;
  records_[id] = std::move(record);
  auto* head = new QTableWidgetItem;
  head->setData(Qt::UserRole, id);
  table_->setVerticalHeaderItem(at, head);
  updateHeader(at);
  while (table_->rowCount() > kMaxRuns) {
    // The oldest row goes, unless it is live or the baseline: then the next oldest.
    int last = table_->rowCount() - 1;
    while (last >= 0 && (recordAt(last)->live || idOf(last) == baseline_id_)) --last;
    if (last < 0) break;
    removeRecordRow(last);
  }
  return rowOf(id);
}

void MetricsTable::removeRecordRow(int row) {
  auto it = records_.find(idOf(row));
  if (it != records_.end()) {
    if (live_[0].active || live_[1].active) removed_.push_back(std::move(it->second));
    records_.erase(it);
  }
  table_->removeRow(row);
}

void MetricsTable::releaseRemovedWhenIdle() {
  if (removed_.empty() || live_[0].active || live_[1].active) return;
  // A pass of its own, after the one that shows the runs' end.
  QTimer::singleShot(0, this, [this] {
    if (!live_[0].active && !live_[1].active) removed_.clear();
  });
}

int MetricsTable::idOf(int row) const {
  const QTableWidgetItem* head = table_->verticalHeaderItem(row);
  return head ? head->data(Qt::UserRole).toInt() : 0;
}

int MetricsTable::rowOf(int id) const {
  for (int r = 0; r < table_->rowCount(); ++r)
    if (idOf(r) == id) return r;
  return -1;
}

MetricsTable::Record* MetricsTable::recordAt(int row) {
  auto it = records_.find(idOf(row));
  return it == records_.end() ? nullptr : &it->second;
}

const MetricsTable::Record* MetricsTable::recordAt(int row) const {
  auto it = records_.find(idOf(row));
  return it == records_.end() ? nullptr : &it->second;
}

void MetricsTable::updateHeader(int row) {
  const Record* r = recordAt(row);
  QTableWidgetItem* head = table_->verticalHeaderItem(row);
  if (!r || !head) return;
  QString text = r->name;
  if (!r->note.isEmpty()) text += tr(" (%1)").arg(r->note);
  if (idOf(row) == baseline_id_) text += tr(" \u00b7 baseline");
  if (r->hidden) text += tr(" \u00b7 hidden");
  if (r->live) text += QStringLiteral(" \u25b6");
  head->setText(text);
  head->setForeground(r->hidden ? theme::dimText() : r->colour);
  QFont f = head->font();
  f.setBold(true);
  f.setItalic(r->live);
  f.setUnderline(idOf(row) == baseline_id_);
  head->setFont(f);
  head->setToolTip(r->tooltip);
}

QString MetricsTable::runName(int row) const {
  const Record* r = recordAt(row);
  return r ? r->name : QString();
}

void MetricsTable::askToRename(int row) {
  bool ok = false;
  const QString name =
      QInputDialog::getText(this, tr("Rename run"), tr("Name:"), QLineEdit::Normal, runName(row), &ok).trimmed();
  if (ok && !name.isEmpty()) renameRun(row, name);
}

void MetricsTable::renameRun(int row, const QString& name) {
  Record* r = recordAt(row);
  if (!r || name.isEmpty() || name == r->name) return;
  r->name = name;
  updateHeader(row);
  if (r->lane >= 0) Q_EMIT laneRenamed(r->lane, name);
  if (idOf(row) == baseline_id_) Q_EMIT laneRenamed(-1, name);
}

bool MetricsTable::setRunHidden(int row, bool hidden) {
  Record* r = recordAt(row);
  const bool baseline = idOf(row) == baseline_id_;
  if (!r || (r->lane < 0 && !baseline)) return false;
  r->hidden = hidden;
  updateHeader(row);
  if (r->lane >= 0) Q_EMIT laneHidden(r->lane, hidden);
  if (baseline) Q_EMIT laneHidden(-1, hidden);
  return true;
}

bool MetricsTable::runHidden(int row) const {
  const Record* r = recordAt(row);
  return r && r->hidden;
}

bool MetricsTable::pinBaseline(int row) {
  Record* r = recordAt(row);
  if (!r || !r->finished || !r->result) return false;
  const int old = rowOf(baseline_id_);
  baseline_id_ = idOf(row);
  if (old >= 0) updateHeader(old);
  updateHeader(row);
  updateComparisons();
  Q_EMIT baselineChanged(r->result, r->name);
  return true;
}

void MetricsTable::unpinBaseline() {
  const int old = rowOf(baseline_id_);
  baseline_id_ = 0;
  if (old >= 0) {
    if (Record* r = recordAt(old); r && r->lane < 0) r->hidden = false;
    updateHeader(old);
  }
  updateComparisons();
  Q_EMIT baselineChanged(nullptr, QString());
}

int MetricsTable::baselineRow() const { return baseline_id_ ? rowOf(baseline_id_) : -1; }

void MetricsTable::leavePlots(int lane) {
  for (auto& [id, r] : records_) {
    if (r.lane < 0 || (lane >= 0 && r.lane != lane)) continue;
    r.lane = -1;
    if (id != baseline_id_) r.hidden = false;
    updateHeader(rowOf(id));
  }
}

std::vector<MetricsTable::Difference> MetricsTable::differencesFromBaseline(int row) const {
  std::vector<Difference> out;
  const Record* r = recordAt(row);
  const Record* b = baseline_id_ ? recordAt(rowOf(baseline_id_)) : nullptr;
  if (!r || !b || r == b) return out;
  if (r->has_scenario && b->has_scenario) {
    for (const ParameterChange& c : parameterChanges(b->scenario, r->scenario)) {
      const QString unit = c.unit.empty() ? QString() : QStringLiteral(" ") + QString::fromStdString(c.unit);
      out.push_back({QString::fromStdString(c.label), QString::fromStdString(c.from) + unit,
                     QString::fromStdString(c.to) + unit});
    }
  }
  if (!r->finished) return out;
  const auto cols = columns(joints_);
  const std::vector<double> fb = figures(b->m, joints_), fr = figures(r->m, joints_);
  for (size_t c = 0; c < cols.size() && c < fb.size(); ++c) {
    QString run = num(fr[c]);
    if (std::isfinite(fb[c]) && std::isfinite(fr[c]) && fb[c] != 0)
      run += QStringLiteral(" (%1%2 %)").arg(fr[c] >= fb[c] ? QStringLiteral("+") : QString()).arg(num(100.0 * (fr[c] - fb[c]) / std::abs(fb[c])));
    out.push_back({QString(cols[c].head).replace(QLatin1Char('\n'), QLatin1Char(' ')), num(fb[c]), run});
  }
  return out;
}

void MetricsTable::showDifferences(int row) {
  const Record* b = recordAt(rowOf(baseline_id_));
  if (!b) return;
  const std::vector<Difference> diffs = differencesFromBaseline(row);
  QDialog dialog(this);
  dialog.setWindowTitle(tr("%1 against the baseline").arg(runName(row)));
  auto* table = new QTableWidget(int(diffs.size()), 3, &dialog);
  table->setObjectName(QStringLiteral("differencesTable"));
  table->setHorizontalHeaderLabels({tr("Parameter or metric"), tr("Baseline: %1").arg(b->name), runName(row)});
  table->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table->verticalHeader()->hide();
  for (int i = 0; i < int(diffs.size()); ++i) {
    table->setItem(i, 0, new QTableWidgetItem(diffs[i].what));
    table->setItem(i, 1, new QTableWidgetItem(diffs[i].baseline));
    table->setItem(i, 2, new QTableWidgetItem(diffs[i].run));
  }
  table->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Close, &dialog);
  connect(buttons, &QDialogButtonBox::rejected, &dialog, &QDialog::reject);
  auto* v = new QVBoxLayout(&dialog);
  v->addWidget(table);
  v->addWidget(buttons);
  dialog.resize(620, 520);
  dialog.exec();
}

void MetricsTable::showMenu(int row, const QPoint& global) {
  const Record* r = recordAt(row);
  if (!r) return;
  const bool baseline = idOf(row) == baseline_id_;
  QMenu menu(this);
  menu.addAction(tr("Rename\u2026"), this, [this, row] { askToRename(row); });
  QAction* hide = menu.addAction(r->hidden ? tr("Show on the plots") : tr("Hide on the plots"), this,
                                 [this, row, h = r->hidden] { setRunHidden(row, !h); });
  hide->setEnabled(r->lane >= 0 || baseline);
  if (baseline) {
    menu.addAction(tr("Unpin the baseline"), this, &MetricsTable::unpinBaseline);
  } else {
    QAction* pin = menu.addAction(tr("Pin as the baseline"), this, [this, row] { pinBaseline(row); });
    pin->setEnabled(r->finished && r->result);
    QAction* diff = menu.addAction(tr("Differences from the baseline\u2026"), this, [this, row] { showDifferences(row); });
    diff->setEnabled(baseline_id_ != 0);
  }
  menu.exec(global);
}

void MetricsTable::fitColumns() {
  // The columns share the width while every figure fits; when they would be cut short
  // ("3.6…"), each takes what it needs and the table scrolls sideways instead. The widths
  // are set here, not left to the header's ResizeToContents: that measures every row of a
  // column again on each cell's change, and a live row changes twenty cells at a time.
  // Each text is measured once, when its cell is filled: this runs at every live update.
  QHeaderView* h = table_->horizontalHeader();
  const int columns = table_->columnCount();
  if (int(header_widths_.size()) != columns) {
    header_widths_.resize(columns);
    for (int c = 0; c < columns; ++c) header_widths_[c] = h->sectionSizeHint(c);
  }
  std::vector<int> widest = header_widths_;
  for (const auto& [id, r] : records_)
    for (int c = 0; c < columns && c < int(r.widths.size()); ++c) widest[c] = std::max(widest[c], r.widths[c]);
  int need = 0;
  for (int w : widest) need += w;
  const bool fits = need <= table_->viewport()->width();
  for (int c = 0; c < columns; ++c) {
    const auto mode = fits ? QHeaderView::Stretch : QHeaderView::Interactive;
    if (h->sectionResizeMode(c) != mode) h->setSectionResizeMode(c, mode);
    if (!fits && h->sectionSize(c) != widest[c]) h->resizeSection(c, widest[c]);
  }
}

void MetricsTable::changeEvent(QEvent* event) {
  QWidget::changeEvent(event);
  if (event->type() != QEvent::FontChange) return;
  // Every width measured in the old font, again in the new one.
  header_widths_.clear();
  const QFontMetrics fm(table_->font());
  for (int row = 0; row < table_->rowCount(); ++row)
    if (Record* r = recordAt(row))
      for (int c = 0; c < int(r->widths.size()); ++c)
        if (const QTableWidgetItem* item = table_->item(row, c)) r->widths[c] = fm.horizontalAdvance(item->text()) + 12;
  fitColumns();
}

void MetricsTable::resizeEvent(QResizeEvent* event) {
  QWidget::resizeEvent(event);
  fitColumns();
}

void MetricsTable::updateComparisons() {
  const Record* b = baseline_id_ ? recordAt(rowOf(baseline_id_)) : nullptr;
  const auto cols = columns(joints_);
  const std::vector<double> fb = b ? figures(b->m, joints_) : std::vector<double>{};
  for (int row = 0; row < table_->rowCount(); ++row) {
    const Record* r = recordAt(row);
    if (!r || r->live) continue;
    const std::vector<double> fr = figures(r->m, joints_);
    for (int c = 0; c < table_->columnCount() && c < int(fr.size()); ++c) {
      QTableWidgetItem* item = table_->item(row, c);
      if (!item) continue;
      item->setForeground(theme::text());
      item->setToolTip(QString());
      if (!b || r == b || c >= int(fb.size()) || !std::isfinite(fb[c]) || !std::isfinite(fr[c])) continue;
      const double rel = fb[c] != 0 ? (fr[c] - fb[c]) / std::abs(fb[c]) : (fr[c] == 0 ? 0.0 : 1.0);
      item->setToolTip(tr("Baseline %1, here %2 (%3%4 %)")
                           .arg(num(fb[c]), num(fr[c]), rel >= 0 ? QStringLiteral("+") : QString(), num(100 * rel)));
      // Differences under 1 % are left uncoloured: too small to mean a better tuning.
      if (cols[c].better == 0 || std::abs(rel) < 0.01) continue;
      item->setForeground(rel * cols[c].better > 0 ? theme::better() : theme::worse());
    }
  }
  fitColumns();
}

void MetricsTable::setHeaders() {
  const auto cols = columns(joints_);
  header_widths_.clear();
  table_->setColumnCount(int(cols.size()));
  for (int c = 0; c < int(cols.size()); ++c) {
    auto* h = new QTableWidgetItem(cols[c].head);
    h->setToolTip(cols[c].tip);
    table_->setHorizontalHeaderItem(c, h);
  }
}

void MetricsTable::fill(int row, const Metrics& m, bool live) {
  const int joints = std::max<int>(joints_, int(m.max_abs_torque_Nm.size()));
  if (joints != joints_) {
    joints_ = joints;
    setHeaders();
  }
  const std::vector<double> f = figures(m, joints_);
  QStringList v;
  for (size_t c = 0; c < f.size(); ++c) v << (c + 2 >= f.size() ? QString::number(qint64(f[c])) : num(f[c]));
  for (int j = int(m.max_abs_torque_Nm.size()); j < joints_; ++j) v[2 + j] = QString();
  if (live) {
    // What cannot be known before the end.
    for (int c = 2 + joints_ + 2; c < 2 + joints_ + 7; ++c) v[c] = QStringLiteral("\u2026");
    v[v.size() - 4] = v[v.size() - 3] = QStringLiteral("\u2026");
  }
  Record* record = recordAt(row);
  const QFontMetrics fm(table_->font());
  if (record) record->widths.assign(v.size(), 0);
  for (int c = 0; c < v.size() && c < table_->columnCount(); ++c) {
    if (record) record->widths[c] = fm.horizontalAdvance(v[c]) + 12;
    auto* item = new QTableWidgetItem(v[c]);
    item->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
    if (live) item->setForeground(theme::dimText().lighter(125));
    table_->setItem(row, c, item);
  }
  fitColumns();
}

void MetricsTable::beginRun(int lane, const QString& label, const QColor& colour, double control_period,
                            const QString& tooltip, const Scenario* scenario) {
  dropRun(lane);
  leavePlots(lane);  // the lane's previous run
  Live& l = live_[lane];
  l = Live{};
  l.active = true;
  l.dt = control_period;
  l.m.steps = 0;
  Record record;
  record.name = label;
  record.tooltip = tooltip;
  record.colour = colour;
  record.live = true;
  record.lane = lane;
  if (scenario) {
    record.scenario = *scenario;
    record.has_scenario = true;
  }
  // A compared pair reads in lane order: the run, then the one it is compared with.
  const Live& other = live_[1 - lane];
  const int at = (lane == 1 && other.active) ? other.row + 1 : 0;
  l.row = insertRow(std::move(record), at);
  fill(l.row, l.m, true);
}

void MetricsTable::addSamples(int lane, const std::vector<Sample>& samples) {
  Live& l = live_[lane];
  if (!l.active) return;
  for (const Sample& s : samples) {
    const double e = s.has_ee_ref ? eeError(s) : 0.0;
    l.sum_e2 += e * e;
    ++l.m.steps;
    l.m.max_error_m = std::max(l.m.max_error_m, e);
    if (l.m.max_abs_torque_Nm.size() != s.u.size()) l.m.max_abs_torque_Nm = VectorXd::Zero(s.u.size());
    l.m.max_abs_torque_Nm = l.m.max_abs_torque_Nm.cwiseMax(s.u.cwiseAbs());
    const double dt = l.last_t >= 0 ? s.t - l.last_t : l.dt;
    l.m.effort += s.u.squaredNorm() * (dt > 0 ? dt : l.dt);
    if (l.last_u.size() == s.u.size() && dt > 0)
      l.m.max_torque_rate = std::max(l.m.max_torque_rate, (s.u - l.last_u).cwiseAbs().maxCoeff() / dt);
    l.last_u = s.u;
    l.last_t = s.t;
    l.ctrl_ms.push_back(s.ctrl_ms);
    if (s.status != ControlStatus::Ok) ++l.m.failures;
  }
  l.m.rms_error_m = l.m.steps ? std::sqrt(l.sum_e2 / l.m.steps) : 0.0;
  const qint64 now = QDateTime::currentMSecsSinceEpoch();
  if (now - l.shown_ms < 250) return;
  l.shown_ms = now;
  if (!l.ctrl_ms.empty()) {
    std::vector<double> c = l.ctrl_ms;
    std::sort(c.begin(), c.end());
    l.m.ctrl_median_ms = c[c.size() / 2];
    l.m.ctrl_p95_ms = c[std::min(c.size() - 1, size_t(0.95 * c.size()))];
    l.m.ctrl_max_ms = c.back();
  }
  fill(l.row, l.m, true);
}

void MetricsTable::finishRun(int lane, const Metrics& m, const QString& note,
                             std::shared_ptr<const SimulationResult> result) {
  Live& l = live_[lane];
  if (!l.active) return;
  Record* r = recordAt(l.row);
  r->live = false;
  r->finished = true;
  r->note = note;
  r->m = m;
  r->result = std::move(result);
  updateHeader(l.row);
  fill(l.row, m, false);
  l.active = false;
  updateComparisons();
  releaseRemovedWhenIdle();
}

void MetricsTable::dropRun(int lane) {
  Live& l = live_[lane];
  if (!l.active) return;
  removeRecordRow(l.row);
  for (auto& o : live_)
    if (o.active && o.row > l.row) --o.row;
  l.active = false;
  releaseRemovedWhenIdle();
}

void MetricsTable::addRun(const QString& label, const Metrics& m, const QColor& colour, const QString& note) {
  Record record;
  record.name = label;
  record.note = note;
  record.colour = colour;
  record.finished = true;
  record.m = m;
  const int row = insertRow(std::move(record), 0);
  fill(row, m, false);
  updateComparisons();
}

void MetricsTable::clear() {
  table_->setRowCount(0);
  for (auto& l : live_) l.active = false;
  records_.clear();
  removed_.clear();
  if (baseline_id_) {
    baseline_id_ = 0;
    Q_EMIT baselineChanged(nullptr, QString());
  }
}

int MetricsTable::runCount() const {
  int live = 0;
  for (const auto& l : live_) live += l.active ? 1 : 0;
  return table_->rowCount() - live;
}

QString MetricsTable::toCsv() const {
  QStringList lines;
  QStringList head{QStringLiteral("run")};
  for (int c = 0; c < table_->columnCount(); ++c)
    head << table_->horizontalHeaderItem(c)->text().replace(QLatin1Char('\n'), QLatin1Char(' '));
  auto quote = [](QString cell) {
    if (cell.contains(QLatin1Char(',')) || cell.contains(QLatin1Char('"')))
      cell = QLatin1Char('"') + cell.replace(QLatin1Char('"'), QStringLiteral("\"\"")) + QLatin1Char('"');
    return cell;
  };
  for (auto& h : head) h = quote(h);
  lines << head.join(QLatin1Char(','));
  for (int r = 0; r < table_->rowCount(); ++r) {
    QStringList row{quote(table_->verticalHeaderItem(r) ? table_->verticalHeaderItem(r)->text() : QString())};
    for (int c = 0; c < table_->columnCount(); ++c)
      row << quote(table_->item(r, c) ? table_->item(r, c)->text() : QString());
    lines << row.join(QLatin1Char(','));
  }
  return lines.join(QLatin1Char('\n')) + QLatin1Char('\n');
}

}  // namespace spacearm::ui
