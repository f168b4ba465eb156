#include <QHeaderView>
#include <QTreeWidget>
#include <QVBoxLayout>
#include <spacearm/ui/events_panel.hpp>
#include <spacearm/ui/theme.hpp>

namespace spacearm::ui {

namespace {

enum EventColumn { kRun, kFrom, kTo, kInstants, kStatus, kDetail };

QString seconds(double t) { return QString::number(t, 'f', 3); }

}  // namespace

EventsPanel::EventsPanel(QWidget* parent) : QWidget(parent) {
  tree_ = new QTreeWidget(this);
  tree_->setObjectName(QStringLiteral("eventsTree"));
  tree_->setRootIsDecorated(false);
  tree_->setUniformRowHeights(true);
  tree_->setHeaderLabels({tr("Run"), tr("from t [s]"), tr("to t [s]"), tr("instants"), tr("status"), tr("detail")});
  tree_->header()->setStretchLastSection(true);
  tree_->setToolTip(tr("Control instants whose solve did not end cleanly, and faults that stopped a run"));
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addWidget(tree_);
}

void EventsPanel::beginRun(int lane, const QString& label) {
  labels_[lane] = label;
  open_[lane] = Open{};
}

void EventsPanel::addSamples(int lane, const std::vector<Sample>& samples) {
  Open& o = open_[lane];
  const int before = instants_;
  for (const Sample& s : samples) {
    if (s.status == ControlStatus::Ok) {
      o = Open{};  // the stretch ends
      continue;
    }
    if (!o.item || o.status != s.status) {
      o = Open{};
      o.item = new QTreeWidgetItem(tree_);
      o.status = s.status;
      o.first = s.t;
      o.item->setText(kRun, labels_[lane]);
      o.item->setText(kFrom, seconds(s.t));
      o.item->setText(kStatus, QString::fromStdString(toString(s.status)));
      o.item->setText(kDetail, QString::fromStdString(s.message));
      o.item->setToolTip(kDetail, QString::fromStdString(s.message));
      o.item->setForeground(kStatus, s.status == ControlStatus::IterationLimit || s.status == ControlStatus::TimeLimit
                                         ? theme::warning()
                                         : theme::error());
      for (int c : {kFrom, kTo, kInstants}) o.item->setTextAlignment(c, Qt::AlignRight | Qt::AlignVCenter);
    }
    o.last = s.t;
    ++o.count;
    ++instants_;
    o.item->setText(kTo, seconds(o.last));
    o.item->setText(kInstants, QString::number(o.count));
  }
  if (instants_ != before) Q_EMIT countChanged(instants_);
}

void EventsPanel::addFault(int lane, const QString& message) {
  auto* item = new QTreeWidgetItem(tree_);
  item->setText(kRun, labels_[lane]);
  item->setText(kStatus, tr("stopped"));
  item->setText(kDetail, message);
  item->setToolTip(kDetail, message);
  item->setForeground(kStatus, theme::error());
  open_[lane] = Open{};
  Q_EMIT countChanged(instants_);
}

void EventsPanel::clear() {
  tree_->clear();
  open_[0] = open_[1] = Open{};
  instants_ = 0;
  Q_EMIT countChanged(0);
}

int EventsPanel::rowCount() const { return tree_->topLevelItemCount(); }
int EventsPanel::instantCount() const { return instants_; }

}  // namespace spacearm::ui
