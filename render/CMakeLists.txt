# ale_render: headless OSMesa rendering + PNG output.
# Link OSMesa ALONE: libOSMesa exports the gl* entry points itself.  Never add
# OpenGL::GL / libGL here -- with -lGL first every GL call silently does nothing.
# No NDEBUG here on purpose: render code may read Simbody decorative geometry.
file(GLOB ALE_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(ale_render STATIC ${ALE_RENDER_SOURCES})
add_library(ale::render ALIAS ale_render)
target_include_directories(ale_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ale_render PUBLIC ale_plugin PkgConfig::OSMESA PNG::PNG)
target_compile_definitions(ale_render PRIVATE GL_GLEXT_PROTOTYPES)
set_target_properties(ale_render PROPERTIES POSITION_INDEPENDENT_CODE ON)
ale_warnings(ale_render)
