# Off-screen scene renderer (OSMesa, OpenGL 3.3 core) and the report writer (HTML + PDF).
# Documents and images are drawn with Qt's QPainter back ends (QtGui and QtSvg, no widgets)
# on the offscreen platform: the CLI links this without a display.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(Qt6 REQUIRED COMPONENTS Gui Svg)

file(GLOB SPACEARM_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(spacearm_render ${SPACEARM_RENDER_SOURCES})
add_library(spacearm::render ALIAS spacearm_render)
target_include_directories(spacearm_render
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/../include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(spacearm_render PUBLIC spacearm::core PRIVATE PkgConfig::OSMESA Qt6::Gui Qt6::Svg)
set_target_properties(spacearm_render PROPERTIES POSITION_INDEPENDENT_CODE ON)
