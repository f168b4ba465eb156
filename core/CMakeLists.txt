add_library(spacearm_core
  src/dynamics.cpp
  src/reference.cpp
  src/reach.cpp
  src/scenario.cpp
  src/parameters.cpp
  src/controller.cpp
  src/simulation.cpp
  src/builtin_controllers.cpp
  src/derivatives.cpp
  src/ocp.cpp
  src/ocp_ipopt.cpp
  src/reduced_model.cpp
  src/box_qp.cpp
  src/ocp_sqp.cpp
  src/nmpc.cpp
  src/msac.cpp
  src/study.cpp
  src/planner.cpp
  src/planner_transcription.cpp
  src/planner_ipopt.cpp
)
add_library(spacearm::core ALIAS spacearm_core)
target_include_directories(spacearm_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(spacearm_core PUBLIC Eigen3::Eigen Threads::Threads PRIVATE nlohmann_json::nlohmann_json PkgConfig::IPOPT)
set_target_properties(spacearm_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(SPACEARM_BUILD_RENDER AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render/CMakeLists.txt)
  add_subdirectory(render)
endif()
