# A project of its own that uses an installed spacearm:
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=<install prefix>
cmake_minimum_required(VERSION 3.22)
project(spacearm_examples LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(spacearm 0.1 REQUIRED)
add_executable(embed_nmpc embed_nmpc.cpp)
target_link_libraries(embed_nmpc PRIVATE spacearm::core)
add_executable(custom_controller custom_controller.cpp)
target_link_libraries(custom_controller PRIVATE spacearm::core)
