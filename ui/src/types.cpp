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

QString controllerLabel(const Scenario& s) {
  const auto& c = s.controller;
  // The method is named when it is not the default, so that runs of two methods differ.
  if (c.type == "nmpc")
    return c.nmpc.solver.method == "ipopt" ? QStringLiteral("NMPC")
                                      : QStringLiteral("NMPC %1").arg(solverMethodLabel(c.nmpc.solver.method));
  if (c.type == "msac") {
    if (c.msac.jacobian == "geometric_transpose") return QStringLiteral("MSAC J_M\u1d40");
    if (c.msac.jacobian == "geometric_inverse") return QStringLiteral("MSAC J_M\u207b\u00b9");
    if (c.msac.jacobian == "dynamic_transpose") return QStringLiteral("MSAC J_Dyn\u1d40");
    return QStringLiteral("MSAC J_Dyn\u207b\u00b9");
  }
  if (c.type == "open_loop") return QStringLiteral("Open loop");
  if (c.type == "none") return QStringLiteral("No control");
  return QString::fromStdString(c.type);
}

QString solverMethodLabel(const std::string& method) {
  if (method == "rti") return QStringLiteral("RTI");
  if (method == "sqp") return QStringLiteral("SQP");
  if (method == "ipopt") return QStringLiteral("Ipopt");
  return QString::fromStdString(method);
}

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
