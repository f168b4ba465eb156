#pragma once
/// The runs' events, where they can be seen: every stretch of control instants whose solve
/// did not end cleanly (iteration or time budget spent, solver failure, a non-finite
/// result) with its run, its times, how many instants and the solver's word, and a run
/// that stopped on a fault, with its time and cause. The status bar only counts them.
#include <QString>
#include <QWidget>
#include <spacearm/simulation.hpp>
#include <vector>

class QTreeWidget;
class QTreeWidgetItem;

namespace spacearm::ui {

class EventsPanel : public QWidget {
  Q_OBJECT
 public:
  explicit EventsPanel(QWidget* parent = nullptr);

  /// A new run in `lane`: its earlier events stay, under their own run's name.
  void beginRun(int lane, const QString& label);
  /// The lane's samples, in time order: consecutive instants of the same status make one row.
  void addSamples(int lane, const std::vector<Sample>& samples);
  /// A run that ended on a fault (`message` names its time and cause).
  void addFault(int lane, const QString& message);
  void clear();

  /// Rows shown, and control instants they hold.
  int rowCount() const;
  int instantCount() const;
  QTreeWidget* tree() const { return tree_; }

 Q_SIGNALS:
  /// The number of instants listed changed (for the dock's title).
  void countChanged(int instants);

 private:
  struct Open {
    QTreeWidgetItem* item = nullptr;
    ControlStatus status = ControlStatus::Ok;
    double first = 0, last = 0;
    int count = 0;
  };
  QTreeWidget* tree_ = nullptr;
  QString labels_[2];
  Open open_[2];
  int instants_ = 0;
};

}  // namespace spacearm::ui
