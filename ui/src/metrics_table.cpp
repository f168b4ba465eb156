#include <QApplication>
#include <QClipboard>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QTableWidget>
#include <QToolButton>
#include <QVBoxLayout>
#include <spacearm/ui/metrics_table.hpp>
#include <spacearm/ui/theme.hpp>

namespace spacearm::ui {

namespace {

struct Row {
  QString name;
  QString unit;
};

QStringList rowNames(int joints) {
  QStringList r{QObject::tr("RMS e.e. error [mm]"), QObject::tr("Max e.e. error [mm]")};
  for (int j = 0; j < joints; ++j) r << QObject::tr("Max |u%1| [N\u00b7m]").arg(j + 1);
  r << QObject::tr("Effort \u222buu dt [N\u00b2m\u00b2s]") << QObject::tr("Max torque rate [N\u00b7m/s]")
    << QObject::tr("Base drift [mm]") << QObject::tr("Base attitude drift [mrad]")
    << QObject::tr("Lin. momentum drift [N\u00b7s]") << QObject::tr("Ang. momentum drift [N\u00b7m\u00b7s]")
    << QObject::tr("CoM drift [mm]") << QObject::tr("Ctrl time median [ms]") << QObject::tr("Ctrl time p95 [ms]")
    << QObject::tr("Ctrl time max [ms]") << QObject::tr("Wall time [s]") << QObject::tr("Real-time factor")
    << QObject::tr("Steps") << QObject::tr("Solver failures") << QObject::tr("Completed");
  return r;
}

QString num(double v, int prec = 3) {
  if (!std::isfinite(v)) return QStringLiteral("\u2013");
  const double a = std::abs(v);
  if (a != 0 && (a < 1e-3 || a >= 1e6)) return QString::number(v, 'e', 2);
  return QString::number(v, 'f', prec);
}

}  // namespace

MetricsTable::MetricsTable(QWidget* parent) : QWidget(parent) {
  table_ = new QTableWidget(this);
  table_->setObjectName(QStringLiteral("metricsTable"));
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->setAlternatingRowColors(true);
  table_->verticalHeader()->setDefaultSectionSize(20);
  table_->horizontalHeader()->setDefaultSectionSize(130);
  table_->horizontalHeader()->setStretchLastSection(false);
  table_->setVerticalHeaderLabels(rowNames(2));
  table_->setRowCount(rowNames(2).size());
  table_->setVerticalHeaderLabels(rowNames(2));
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
  auto* bar = new QHBoxLayout;
  bar->setContentsMargins(2, 0, 2, 0);
  bar->addStretch(1);
  bar->addWidget(copy);
  bar->addWidget(clearb);
  auto* v = new QVBoxLayout(this);
  v->setContentsMargins(0, 0, 0, 0);
  v->setSpacing(0);
  v->addLayout(bar);
  v->addWidget(table_);
}

void MetricsTable::addRun(const QString& label, const Metrics& m, const QColor& colour, const QString& note) {
  const int joints = int(m.max_abs_torque_Nm.size());
  const QStringList rows = rowNames(std::max(joints, 0));
  if (table_->rowCount() != rows.size()) {
    table_->setRowCount(rows.size());
    table_->setVerticalHeaderLabels(rows);
  }
  table_->insertColumn(0);
  auto* head = new QTableWidgetItem(note.isEmpty() ? label : label + QStringLiteral(" (") + note + QStringLiteral(")"));
  head->setForeground(colour);
  QFont f = head->font();
  f.setBold(true);
  head->setFont(f);
  table_->setHorizontalHeaderItem(0, head);
  QStringList values{num(m.rms_error_m * 1000.0, 2), num(m.max_error_m * 1000.0, 2)};
  for (int j = 0; j < joints; ++j) values << num(m.max_abs_torque_Nm(j), 2);
  values << num(m.effort, 1) << num(m.max_torque_rate, 1) << num(m.base_drift_position.norm() * 1000.0, 2)
         << num(m.base_drift_attitude * 1000.0, 2) << num(m.linear_momentum_drift) << num(m.angular_momentum_drift)
         << num(m.com_drift_m * 1000.0, 3) << num(m.ctrl_median_ms) << num(m.ctrl_p95_ms) << num(m.ctrl_max_ms)
         << num(m.wall_time_s, 2) << num(m.real_time_factor, 1) << QString::number(m.steps)
         << QString::number(m.failures) << (m.completed ? tr("yes") : tr("no"));
  for (int r = 0; r < values.size() && r < table_->rowCount(); ++r) {
    auto* item = new QTableWidgetItem(values[r]);
    item->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
    table_->setItem(r, 0, item);
  }
  while (table_->columnCount() > kMaxRuns) table_->removeColumn(table_->columnCount() - 1);
}

void MetricsTable::clear() { table_->setColumnCount(0); }

int MetricsTable::runCount() const { return table_->columnCount(); }

QString MetricsTable::toCsv() const {
  QStringList lines;
  QStringList head{QStringLiteral("metric")};
  for (int c = 0; c < table_->columnCount(); ++c) head << table_->horizontalHeaderItem(c)->text();
  lines << head.join(QLatin1Char(','));
  for (int r = 0; r < table_->rowCount(); ++r) {
    QStringList row{table_->verticalHeaderItem(r) ? table_->verticalHeaderItem(r)->text() : QString()};
    for (int c = 0; c < table_->columnCount(); ++c)
      row << (table_->item(r, c) ? table_->item(r, c)->text() : QString());
    for (auto& cell : row)
      if (cell.contains(QLatin1Char(','))) cell = QLatin1Char('"') + cell + QLatin1Char('"');
    lines << row.join(QLatin1Char(','));
  }
  return lines.join(QLatin1Char('\n')) + QLatin1Char('\n');
}

}  // namespace spacearm::ui
