# QtTest for the desktop studio, run headless on Qt's offscreen platform.
find_package(Qt6 6.4 REQUIRED COMPONENTS Test Widgets)
set(CMAKE_AUTOMOC ON)

set(SPACEARM_UI_TESTS
  tst_parameter_editor
  tst_runs
  tst_designer
  tst_overlay_files
  tst_responsiveness
  tst_live_tuning
  tst_study
  tst_run_management
)
foreach(name ${SPACEARM_UI_TESTS})
  add_executable(${name} ${name}.cpp ui_test_support.hpp)
  target_link_libraries(${name} PRIVATE spacearm::ui Qt6::Test)
  target_compile_definitions(${name} PRIVATE SPACEARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # One precompiled header for all of them (same flags): QtTest, the widgets, QCustomPlot.
  if(name STREQUAL tst_parameter_editor)
    target_precompile_headers(${name} PRIVATE <QtTest> <QtWidgets> <qcustomplot.h> <Eigen/Core> <memory> <string> <vector>)
  else()
    target_precompile_headers(${name} REUSE_FROM tst_parameter_editor)
  endif()
  add_test(NAME ui.${name} COMMAND ${name})
  set_tests_properties(ui.${name} PROPERTIES
    ENVIRONMENT "QT_QPA_PLATFORM=offscreen;SPACEARM_NO_OPEN=1"
    TIMEOUT 600
    LABELS ui)
endforeach()
# Builds every UI test: cmake --build . --target spacearm_ui_tests
add_custom_target(spacearm_ui_tests DEPENDS ${SPACEARM_UI_TESTS})
