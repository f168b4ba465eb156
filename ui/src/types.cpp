#include <QLocale>
#include <QObject>
#include <spacearm/ui/types.hpp>

namespace spacearm::ui {

void registerMetaTypes() {
  static const bool once = [] {
    qRegisterMetaType<spacearm::ui::RunInfo>("spacearm::ui::RunInfo");
    qRegisterMetaType<spacearm::ui::SampleBatch>("spacearm::ui::SampleBatch");
    qRegisterMetaType<spacearm::ui::RunResult>("spacearm::ui::RunResult");
    return true;
  }();
  (void)once;
}

QString controllerLabel(const Scenario& s) { return QString::fromStdString(controllerDisplayName(s.controller)); }

QString solverMethodLabel(const std::string& method) { return QString::fromStdString(solverMethodName(method)); }

QString solverBudgetLabel(const NmpcSolverSpec& solver) {
  if (solver.budget == "wall_clock")
    return QObject::tr("wall clock %1 ms").arg(QLocale::c().toString(solver.max_time_ms, 'g', 4));
  return QObject::tr("budget: iterations (max %1)").arg(solver.max_iterations);
}

QString solverSummary(const Scenario& s) {
  if (s.controller.type != "nmpc") return {};
  return QObject::tr("%1 \u00b7 %2").arg(solverMethodLabel(s.controller.nmpc.solver.method),
                                          solverBudgetLabel(s.controller.nmpc.solver));
}

}  // namespace spacearm::ui
