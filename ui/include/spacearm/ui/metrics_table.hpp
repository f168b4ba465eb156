#pragma once
/// The metrics of finished runs side by side: one column per run (newest first, the
/// compared pair together), one row per figure of SPEC §8.
#include <QColor>
#include <QString>
#include <QWidget>
#include <spacearm/simulation.hpp>

class QTableWidget;

namespace spacearm::ui {

class MetricsTable : public QWidget {
  Q_OBJECT
 public:
  static constexpr int kMaxRuns = 8;

  explicit MetricsTable(QWidget* parent = nullptr);

  /// Adds a finished (or stopped) run; the oldest column goes beyond kMaxRuns.
  void addRun(const QString& label, const Metrics& m, const QColor& colour, const QString& note = {});
  void clear();
  int runCount() const;
  QTableWidget* table() const { return table_; }
  /// The table as CSV text (rows = figures, columns = runs).
  QString toCsv() const;

 private:
  QTableWidget* table_ = nullptr;
};

}  // namespace spacearm::ui
