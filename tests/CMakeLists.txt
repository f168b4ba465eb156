find_package(GTest REQUIRED)
include(GoogleTest)
set(SPACEARM_SOURCE_DIR ${PROJECT_SOURCE_DIR})

file(GLOB SPACEARM_CORE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp)
add_executable(spacearm_core_tests ${SPACEARM_CORE_TESTS})
target_link_libraries(spacearm_core_tests PRIVATE spacearm::core spacearm::planner GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(spacearm_core_tests PRIVATE SPACEARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# White-box tests of the planner library reach its internal headers.
target_include_directories(spacearm_core_tests PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
gtest_discover_tests(spacearm_core_tests DISCOVERY_TIMEOUT 60)
set(SPACEARM_TEST_PRECOMPILED <gtest/gtest.h> <nlohmann/json.hpp> <Eigen/Dense> <Eigen/Geometry> <algorithm> <cmath>
  <filesystem> <fstream> <map> <random> <sstream> <string> <vector>)
target_precompile_headers(spacearm_core_tests PRIVATE ${SPACEARM_TEST_PRECOMPILED})

file(GLOB SPACEARM_CLI_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(spacearm_cli_tests ${SPACEARM_CLI_TESTS})
target_link_libraries(spacearm_cli_tests PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(spacearm_cli_tests PRIVATE SPACEARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SPACEARM_CLI="$<TARGET_FILE:spacearm-cli>")
add_dependencies(spacearm_cli_tests spacearm-cli)
if(TARGET spacearm::render)
  target_compile_definitions(spacearm_cli_tests PRIVATE SPACEARM_HAVE_RENDER=1)
endif()
gtest_discover_tests(spacearm_cli_tests DISCOVERY_TIMEOUT 60)
target_precompile_headers(spacearm_cli_tests PRIVATE <gtest/gtest.h> <nlohmann/json.hpp> <cmath> <filesystem> <fstream>
  <map> <sstream> <string> <vector>)

if(TARGET spacearm::render AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render/CMakeLists.txt)
  add_subdirectory(render)
endif()
if(TARGET spacearm::ui AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/ui/CMakeLists.txt)
  add_subdirectory(ui)
endif()

# The installed package and the examples/ project built against it (with the project's
# own compiler and flags: not in the sanitizer build).
if(NOT SPACEARM_BUILD_FUZZ)
  add_test(NAME EmbeddedPackage.ExampleBuildsAgainstTheInstalledCoreAndRuns
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/embed_package.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}
            ${CMAKE_CURRENT_BINARY_DIR}/embed_package)
endif()

# A study on a one-node Slurm cluster started by the test (needs root for slurmd; skipped
# otherwise). Not in the sanitizer build: it runs the CLI's studies, tested there already.
if(NOT SPACEARM_BUILD_FUZZ AND TARGET spacearm-cli)
  add_test(NAME SlurmStudy.ArrayOfShardsAndMergeEqualTheUnshardedStudy
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm_study.sh ${PROJECT_SOURCE_DIR} $<TARGET_FILE:spacearm-cli>
            ${CMAKE_CURRENT_BINARY_DIR}/slurm_study)
  set_tests_properties(SlurmStudy.ArrayOfShardsAndMergeEqualTheUnshardedStudy PROPERTIES SKIP_RETURN_CODE 77
                       TIMEOUT 600)
endif()
