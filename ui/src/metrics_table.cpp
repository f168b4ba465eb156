#include <QApplication>
#include <QClipboard>
#include <QDateTime>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QTableWidget>
#include <QToolButton>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <spacearm/ui/metrics_table.hpp>
#include <spacearm/ui/theme.hpp>

namespace spacearm::ui {

namespace {

struct Column {
  QString head, tip;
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
  c.push_back({QObject::tr("\u0394p\n[N\u00b7s]"), QObject::tr("Linear momentum drift (zero in exact arithmetic)")});
  c.push_back(
      {QObject::tr("\u0394L\n[N\u00b7m\u00b7s]"), QObject::tr("Angular momentum drift (zero in exact arithmetic)")});
  c.push_back({QObject::tr("CoM drift\n[mm]"), QObject::tr("Drift of the system's centre of mass")});
  c.push_back({QObject::tr("ctrl med\n[ms]"), QObject::tr("Controller time per call, median")});
  c.push_back({QObject::tr("ctrl p95\n[ms]"), QObject::tr("Controller time per call, 95th percentile")});
  c.push_back({QObject::tr("ctrl max\n[ms]"), QObject::tr("Controller time per call, worst")});
  c.push_back({QObject::tr("wall\n[s]"), QObject::tr("Wall time of the run")});
  c.push_back({QObject::tr("RTF"), QObject::tr("Real-time factor: simulated time per wall time")});
  c.push_back({QObject::tr("steps"), QObject::tr("Control periods simulated")});
  c.push_back({QObject::tr("fails"), QObject::tr("Control instants whose solver status was not Ok")});
  return c;
}

QString num(double v, int prec = 3) {
  if (!std::isfinite(v)) return QStringLiteral("\u2013");
  const double a = std::abs(v);
  if (a != 0 && (a < 1e-3 || a >= 1e6)) return QString::number(v, 'e', 1);
  return QString::number(v, 'f', prec);
}

const double kNA = std::numeric_limits<double>::quiet_NaN();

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

int MetricsTable::insertRow(const QString& label, const QColor& colour, bool live, int at) {
  table_->insertRow(at);
  for (auto& l : live_)
    if (l.active && l.row >= at) ++l.row;
  auto* head = new QTableWidgetItem(label);
  head->setForeground(colour);
  QFont f = head->font();
  f.setBold(true);
  f.setItalic(live);
  head->setFont(f);
  table_->setVerticalHeaderItem(at, head);
  while (table_->rowCount() > kMaxRuns) {
    const int last = table_->rowCount() - 1;
    bool is_live = false;
    for (auto& l : live_) is_live |= l.active && l.row == last;
    if (is_live) break;
    table_->removeRow(last);
  }
  return at;
}

void MetricsTable::setHeaders() {
  const auto cols = columns(joints_);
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
  QStringList v{num(m.rms_error_m * 1000.0, 2), num(m.max_error_m * 1000.0, 2)};
  for (int j = 0; j < joints_; ++j) v << (j < m.max_abs_torque_Nm.size() ? num(m.max_abs_torque_Nm(j), 2) : QString());
  v << num(m.effort, 2) << num(m.max_torque_rate, 1) << num(m.base_drift_position.norm() * 1000.0, 1)
    << num(m.base_drift_attitude * 1000.0, 1) << num(m.linear_momentum_drift) << num(m.angular_momentum_drift)
    << num(m.com_drift_m * 1000.0, 3) << num(m.ctrl_median_ms) << num(m.ctrl_p95_ms) << num(m.ctrl_max_ms)
    << num(m.wall_time_s, 2) << num(m.real_time_factor, 1) << QString::number(m.steps) << QString::number(m.failures);
  if (live) {
    // What cannot be known before the end.
    for (int c = 2 + joints_ + 2; c < 2 + joints_ + 7; ++c) v[c] = QStringLiteral("\u2026");
    v[v.size() - 4] = v[v.size() - 3] = QStringLiteral("\u2026");
  }
  for (int c = 0; c < v.size() && c < table_->columnCount(); ++c) {
    auto* item = new QTableWidgetItem(v[c]);
    item->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
    if (live) item->setForeground(theme::dimText().lighter(125));
    table_->setItem(row, c, item);
  }
}

void MetricsTable::beginRun(int lane, const QString& label, const QColor& colour, double control_period,
                            const QString& tooltip) {
  dropRun(lane);
  Live& l = live_[lane];
  l = Live{};
  l.active = true;
  l.label = label;
  l.tooltip = tooltip;
  l.colour = colour;
  l.dt = control_period;
  l.m.steps = 0;
  // A compared pair reads in lane order: the run, then the one it is compared with.
  const Live& other = live_[1 - lane];
  const int at = (lane == 1 && other.active) ? other.row + 1 : 0;
  l.row = insertRow(tr("%1 \u25b6").arg(label), colour, true, at);
  if (auto* head = table_->verticalHeaderItem(l.row)) head->setToolTip(tooltip);
  fill(l.row, l.m, true);
}

void MetricsTable::addSamples(int lane, const std::vector<Sample>& samples) {
  Live& l = live_[lane];
  if (!l.active) return;
  for (const Sample& s : samples) {
    const double e = s.has_ee_ref ? (s.ee_ref - s.ee).norm() : 0.0;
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

void MetricsTable::finishRun(int lane, const Metrics& m, const QString& note) {
  Live& l = live_[lane];
  if (!l.active) {
    addRun(l.label, m, l.colour, note);
    return;
  }
  auto* head = new QTableWidgetItem(note.isEmpty() ? l.label : tr("%1 (%2)").arg(l.label, note));
  head->setForeground(l.colour);
  QFont f = head->font();
  f.setBold(true);
  head->setFont(f);
  head->setToolTip(l.tooltip);
  table_->setVerticalHeaderItem(l.row, head);
  fill(l.row, m, false);
  l.active = false;
}

void MetricsTable::dropRun(int lane) {
  Live& l = live_[lane];
  if (!l.active) return;
  table_->removeRow(l.row);
  for (auto& o : live_)
    if (o.active && o.row > l.row) --o.row;
  l.active = false;
}

void MetricsTable::addRun(const QString& label, const Metrics& m, const QColor& colour, const QString& note) {
  const int row = insertRow(note.isEmpty() ? label : tr("%1 (%2)").arg(label, note), colour, false, 0);
  fill(row, m, false);
}

void MetricsTable::clear() {
  table_->setRowCount(0);
  for (auto& l : live_) l.active = false;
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
