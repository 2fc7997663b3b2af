# ale_render: headless OSMesa rendering + PNG output.
# Link OSMesa ALONE: libOSMesa exports the gl* entry points itself.  Never add
# OpenGL::GL / libGL here -- with -lGL first every GL call silently does nothing.
# No NDEBUG here on purpose: render code may read Simbody decorative geometry.
# render/ draws neutral snapshots and knows neither the physics nor the engine: it links no
# ale_plugin. Text comes from stb_easy_font.h (Debian libstb-dev, header only).
find_path(ALE_STB_INCLUDE_DIR stb/stb_easy_font.h)
if(NOT ALE_STB_INCLUDE_DIR)
  message(FATAL_ERROR "stb/stb_easy_font.h not found: install Debian's libstb-dev (scripts/setup.sh)")
endif()
file(GLOB ALE_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(ale_render STATIC ${ALE_RENDER_SOURCES})
add_library(ale::render ALIAS ale_render)
target_include_directories(ale_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(ale_render PRIVATE ${ALE_STB_INCLUDE_DIR})
target_link_libraries(ale_render PUBLIC PkgConfig::OSMESA PNG::PNG)
target_compile_definitions(ale_render PRIVATE GL_GLEXT_PROTOTYPES)
set_target_properties(ale_render PROPERTIES POSITION_INDEPENDENT_CODE ON)
ale_warnings(ale_render)
