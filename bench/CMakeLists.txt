find_package(benchmark REQUIRED)
file(GLOB SPACEARM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(spacearm_bench ${SPACEARM_BENCH_SOURCES})
target_link_libraries(spacearm_bench PRIVATE spacearm::core benchmark::benchmark_main)
