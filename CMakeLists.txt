cmake_minimum_required(VERSION 3.22)
project(spacearm VERSION 0.1.0 DESCRIPTION "Control design for a manipulator on a free-floating satellite" LANGUAGES CXX)

option(SPACEARM_BUILD_GUI "Build the Qt6 desktop studio (ui/, app/spacearm)" ON)
option(SPACEARM_BUILD_RENDER "Build the OSMesa snapshot renderer and the report writer" ON)
option(SPACEARM_BUILD_BENCH "Build the Google Benchmark executable spacearm_bench" ON)
# The libFuzzer targets of tests/fuzz, with everything built for fuzzing under
# AddressSanitizer and UndefinedBehaviorSanitizer (clang only; scripts/fuzz.sh sets it up).
option(SPACEARM_BUILD_FUZZ "Build the fuzz targets instead of the applications and tests" OFF)
# ThreadSanitizer over everything built (scripts/tsan.sh sets it up; clang).
option(SPACEARM_SANITIZE_THREAD "Build with ThreadSanitizer" OFF)
include(CTest)  # BUILD_TESTING

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Sources compiled a few to a translation unit: the Eigen, automatic-differentiation and test
# templates they share are then instantiated once per batch instead of once per file, which
# takes about a quarter off the compile time. Off for a file-by-file build (e.g. for tooling).
option(SPACEARM_UNITY_BUILD "Compile the sources in batches (unity build)" ON)
set(CMAKE_UNITY_BUILD ${SPACEARM_UNITY_BUILD})
set(CMAKE_UNITY_BUILD_BATCH_SIZE 4)
if(SPACEARM_UNITY_BUILD AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # In a batch each source is an included file, so GCC takes a class that holds a type of
  # the source's anonymous namespace for a header's and warns of it: a false alarm there.
  add_compile_options(-Wno-subobject-linkage)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
# No version file ships with the package: find it without a version.
find_package(urdfdom REQUIRED)

# The sanitizers' reports need line tables only (-gline-tables-only, which overrides the
# build type's -g): full debug information made a quarter of these builds' compile time.
if(SPACEARM_SANITIZE_THREAD)
  add_compile_options(-fsanitize=thread -gline-tables-only -O1)
  add_link_options(-fsanitize=thread)
endif()

if(SPACEARM_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SPACEARM_BUILD_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -gline-tables-only -O1)
  add_link_options(-fsanitize=address,undefined)
  add_subdirectory(core)
  add_subdirectory(tests/fuzz)
  # The same sanitizers over the core's and the command line's test suites.
  if(BUILD_TESTING)
    add_subdirectory(app)
    add_subdirectory(tests)
  endif()
  return()
endif()
if(SPACEARM_BUILD_GUI AND NOT SPACEARM_BUILD_RENDER)
  message(FATAL_ERROR "The studio (SPACEARM_BUILD_GUI) draws through the renderer: keep SPACEARM_BUILD_RENDER on")
endif()
add_subdirectory(core)
if(SPACEARM_BUILD_GUI AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/ui/CMakeLists.txt)
  add_subdirectory(ui)
endif()
add_subdirectory(app)
if(SPACEARM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
