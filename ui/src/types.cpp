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
  if (c.type == "nmpc") return QStringLiteral("NMPC");
  if (c.type == "msac") {
    if (c.jacobian == "geometric_transpose") return QStringLiteral("MSAC J_M\u1d40");
    if (c.jacobian == "geometric_inverse") return QStringLiteral("MSAC J_M\u207b\u00b9");
    if (c.jacobian == "dynamic_transpose") return QStringLiteral("MSAC J_Dyn\u1d40");
    return QStringLiteral("MSAC J_Dyn\u207b\u00b9");
  }
  if (c.type == "open_loop") return QStringLiteral("Open loop");
  if (c.type == "none") return QStringLiteral("No control");
  return QString::fromStdString(c.type);
}

}  // namespace spacearm::ui
