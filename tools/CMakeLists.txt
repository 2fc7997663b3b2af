# Small programs the main job's figures use. spinup_reference: the assumed-mode reference of the
# spin-up (tests/assumed_mode_beam.hpp, Eigen only: independent of the flexible model).
find_package(nlohmann_json 3 REQUIRED)
add_executable(spinup_reference spinup_reference.cpp)
target_include_directories(spinup_reference PRIVATE ${CMAKE_SOURCE_DIR}/tests)
target_link_libraries(spinup_reference PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json)
ale_warnings(spinup_reference)
# helix_reference: the helix (seed 4.1) as a geometrically exact Kirchhoff rod, by shooting.
add_executable(helix_reference helix_reference.cpp)
target_link_libraries(helix_reference PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json)
target_compile_options(helix_reference PRIVATE -O3)
ale_warnings(helix_reference)
