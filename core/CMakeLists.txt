include(GNUInstallDirs)
add_library(spacearm_core
  src/dynamics.cpp
  src/spatial.cpp
  src/urdf.cpp
  src/reference.cpp
  src/reach.cpp
  src/scenario.cpp
  src/declared_json.cpp
  src/reference_registry.cpp
  src/parameters.cpp
  src/csv.cpp
  src/files.cpp
  src/controller.cpp
  src/simulation.cpp
  src/recorded_signals.cpp
  src/control_loop.cpp
  src/spatial_reference.cpp
  src/spatial_simulation.cpp
  src/builtin_controllers.cpp
  src/nmpc_type.cpp
  src/msac_type.cpp
  src/pd_controller.cpp
  src/derivatives.cpp
  src/ocp.cpp
  src/ocp_ipopt.cpp
  src/reduced_model.cpp
  src/box_qp.cpp
  src/ocp_sqp.cpp
  src/nmpc.cpp
  src/spatial_nmpc.cpp
  src/msac.cpp
  src/study.cpp
  src/tune.cpp
  src/findings.cpp
)
add_library(spacearm::core ALIAS spacearm_core)
target_include_directories(spacearm_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(spacearm_core PUBLIC Eigen3::Eigen Threads::Threads PRIVATE nlohmann_json::nlohmann_json PkgConfig::IPOPT urdfdom::urdfdom_model)
set_target_properties(spacearm_core PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME core)
# Eigen and the standard library parsed once per library, not once per source.
set(SPACEARM_CORE_PRECOMPILED <Eigen/Core> <Eigen/Cholesky> <Eigen/Geometry> <algorithm> <cmath> <functional>
  <map> <memory> <sstream> <string> <vector>)
target_precompile_headers(spacearm_core PRIVATE ${SPACEARM_CORE_PRECOMPILED})

# The optimal planner: its own library, which serves "planned" references once
# registerPlanner() is called.
add_library(spacearm_planner
  src/planner.cpp
  src/planner_transcription.cpp
  src/planner_ipopt.cpp
  src/planner_spatial.cpp
)
add_library(spacearm::planner ALIAS spacearm_planner)
target_link_libraries(spacearm_planner PUBLIC spacearm_core PRIVATE nlohmann_json::nlohmann_json PkgConfig::IPOPT)
set_target_properties(spacearm_planner PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME planner)
target_precompile_headers(spacearm_planner PRIVATE ${SPACEARM_CORE_PRECOMPILED})

# The core as a CMake package: find_package(spacearm) gives spacearm::core and spacearm::planner.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS spacearm_core spacearm_planner EXPORT spacearmTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/spacearm DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} PATTERN render EXCLUDE)
install(EXPORT spacearmTargets NAMESPACE spacearm:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/spacearm)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/spacearmConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/spacearmConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/spacearm)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/spacearmConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/spacearmConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/spacearmConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/spacearm)

if(SPACEARM_BUILD_RENDER AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render/CMakeLists.txt)
  add_subdirectory(render)
endif()
