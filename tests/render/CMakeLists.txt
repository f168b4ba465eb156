file(GLOB SPACEARM_RENDER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(spacearm_render_tests ${SPACEARM_RENDER_TESTS})
target_link_libraries(spacearm_render_tests PRIVATE spacearm::render spacearm::core GTest::gtest_main)
# The plot's tick rule is tested directly, from the library's own headers.
target_include_directories(spacearm_render_tests PRIVATE ${SPACEARM_SOURCE_DIR}/core/render/src)
target_compile_definitions(spacearm_render_tests PRIVATE
  SPACEARM_SOURCE_DIR="${SPACEARM_SOURCE_DIR}"
  SPACEARM_RENDER_TEST_OUTPUT="${CMAKE_CURRENT_BINARY_DIR}/output")
gtest_discover_tests(spacearm_render_tests DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "DISPLAY=")
