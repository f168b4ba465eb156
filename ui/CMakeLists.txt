# The Qt6 Widgets front end: main window, parameter editor, trajectory designer,
# live plots (QCustomPlot), scene view and the worker thread that drives the core.
find_package(Qt6 6.4 REQUIRED COMPONENTS Widgets PrintSupport Concurrent)
find_package(QCustomPlotQt6 REQUIRED)

set(CMAKE_AUTOMOC ON)
set(CMAKE_AUTORCC ON)

set(SPACEARM_UI_HEADERS
  include/spacearm/ui/types.hpp
  include/spacearm/ui/simulation_worker.hpp
  include/spacearm/ui/run_slot.hpp
  include/spacearm/ui/scenario_document.hpp
  include/spacearm/ui/parameter_editor.hpp
  include/spacearm/ui/designer_canvas.hpp
  include/spacearm/ui/design_plane.hpp
  include/spacearm/ui/trajectory_designer.hpp
  include/spacearm/ui/plot_panel.hpp
  include/spacearm/ui/scene_view.hpp
  include/spacearm/ui/metrics_table.hpp
  include/spacearm/ui/signal_panel.hpp
  include/spacearm/ui/events_panel.hpp
  include/spacearm/ui/study_panel.hpp
  include/spacearm/ui/main_window.hpp
  include/spacearm/ui/theme.hpp
)
add_library(spacearm_ui
  ${SPACEARM_UI_HEADERS}
  src/types.cpp
  src/simulation_worker.cpp
  src/run_slot.cpp
  src/scenario_document.cpp
  src/parameter_editor.cpp
  src/designer_canvas.cpp
  src/design_plane.cpp
  src/trajectory_designer.cpp
  src/plot_panel.cpp
  src/scene_view.cpp
  src/metrics_table.cpp
  src/signal_panel.cpp
  src/events_panel.cpp
  src/study_panel.cpp
  src/main_window.cpp
  src/main_window_files.cpp
  src/main_window_runs.cpp
  src/theme.cpp
  icons.qrc
)
add_library(spacearm::ui ALIAS spacearm_ui)
target_include_directories(spacearm_ui PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(spacearm_ui PUBLIC
  Qt6::Widgets Qt6::PrintSupport Qt6::Concurrent
  QCustomPlotQt6::QCustomPlotQt6
  spacearm::core spacearm::planner)
target_compile_definitions(spacearm_ui PRIVATE
  SPACEARM_VERSION="${PROJECT_VERSION}"
  SPACEARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Qt's widgets and QCustomPlot make most of each source's compile time: parsed once.
target_precompile_headers(spacearm_ui PRIVATE <QtWidgets> <qcustomplot.h> <Eigen/Core> <functional> <map> <memory>
  <string> <vector>)
# Every view draws the scene through the renderer's drawing, and Export writes its reports.
target_link_libraries(spacearm_ui PUBLIC spacearm::render)
