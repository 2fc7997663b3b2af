# ale_scenes: the scene library (parameters, recorder, every scene and MakeAllScenes()).
# Every scenes/*.cpp except ale_scene_main.cpp goes in.  No NDEBUG here: scenes may use the
# engine bridge (Simbody headers).
find_package(nlohmann_json 3 REQUIRED)

file(GLOB ALE_SCENES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER ALE_SCENES_SOURCES EXCLUDE REGEX "/ale_scene_main\\.cpp$")

add_library(ale_scenes STATIC ${ALE_SCENES_SOURCES})
# Random samples of `ale_scene sweep` must not depend on the processor: no FMA contraction there.
set_source_files_properties(sweep_study.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
add_library(ale::scenes ALIAS ale_scenes)
target_include_directories(ale_scenes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ale_scenes
  PUBLIC ale_plugin ale_engine_bridge ale_render nlohmann_json::nlohmann_json)
ale_warnings(ale_scenes)

add_executable(ale_scene ale_scene_main.cpp)
target_link_libraries(ale_scene PRIVATE ale_scenes)
ale_warnings(ale_scene)
# The scene runner is installed with the libraries: `P/bin/ale_scene` runs scenes and studies
# (`ale_scene sweep`) from an installed package.
install(TARGETS ale_scene RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
