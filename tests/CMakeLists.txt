# One GoogleTest executable per tests/test_*.cpp (output: ${CMAKE_BINARY_DIR}/bin).
#   test_bridge_*.cpp  -> also linked to ale_engine_bridge (Simbody), label "bridge"
#   test_render_*.cpp  -> also linked to ale_render (OSMesa/PNG),     label "render"
#   test_scene_*.cpp   -> also linked to ale_scenes, ALE_SCENE_BIN = path of ale_scene
#   test_stress_*.cpp  -> every test labelled "stress"
#   otherwise                                                          label "unit"
# Individual tests whose full name contains "Stress"/"stress" are labelled
# "stress" too.  scripts/test.sh runs `ctest -LE stress`; run them with
# `ctest --test-dir build -L stress`.
# Test sources are compiled WITHOUT NDEBUG (asserts on; Simbody-safe).
include(GoogleTest)

get_filename_component(_ale_shared "${ALE_SHARED_DIR}" ABSOLUTE BASE_DIR "${CMAKE_SOURCE_DIR}")
set(ALE_REFERENCE_DIR "${_ale_shared}/reference")
if(NOT IS_DIRECTORY "${ALE_REFERENCE_DIR}")
  message(WARNING "ALE_REFERENCE_DIR=${ALE_REFERENCE_DIR} does not exist; "
                  "reference-data tests will not find their files (set -DALE_SHARED_DIR=...)")
endif()
message(STATUS "ale_ancf tests: ALE_REFERENCE_DIR=${ALE_REFERENCE_DIR}")

set(ALE_TEST_TIMEOUT 900 CACHE STRING "ctest timeout (s) per non-stress test")

# Build time: the test sources are most of the build (GoogleTest, Eigen's decompositions and
# fixed-size products instantiated in each). They share one precompiled header of what most of
# them include (GCC falls back to the plain header where the flags differ), and are compiled at
# ALE_TEST_OPTIMIZATION (default -O1: template instantiation dominates, and what the tests time
# runs in the libraries, which keep their own -O3).
set(ALE_TEST_OPTIMIZATION "-O1" CACHE STRING "Optimisation flag of the test sources (the libraries keep theirs)")
set(ALE_TEST_PCH_HEADERS <cmath> <algorithm> <functional> <map> <memory> <random> <sstream> <fstream>
    <filesystem> <string> <vector> <gtest/gtest.h> <Eigen/Dense> <nlohmann/json.hpp> <ale/model.hpp>)
add_library(ale_test_pch OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/pch_anchor.cpp)
target_link_libraries(ale_test_pch PRIVATE GTest::gtest ale_plugin)
target_compile_options(ale_test_pch PRIVATE ${ALE_TEST_OPTIMIZATION})
target_precompile_headers(ale_test_pch PRIVATE ${ALE_TEST_PCH_HEADERS})
find_package(nlohmann_json 3 QUIET)
if(nlohmann_json_FOUND)
  target_link_libraries(ale_test_pch PRIVATE nlohmann_json::nlohmann_json)
endif()

file(GLOB ALE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(_src IN LISTS ALE_TEST_SOURCES)
  get_filename_component(_name "${_src}" NAME_WE)
  add_executable(${_name} "${_src}")
  target_link_libraries(${_name} PRIVATE GTest::gtest_main ale_plugin)
  target_compile_options(${_name} PRIVATE ${ALE_TEST_OPTIMIZATION})
  target_precompile_headers(${_name} REUSE_FROM ale_test_pch)
  target_compile_definitions(${_name} PRIVATE
    ALE_REFERENCE_DIR="${ALE_REFERENCE_DIR}"
    ALE_SHARED_DIR="${_ale_shared}"
    ALE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  ale_warnings(${_name})

  set(_label unit)
  if(_name MATCHES "^test_bridge_")
    target_link_libraries(${_name} PRIVATE ale_engine_bridge)
    set(_label bridge)
  elseif(_name MATCHES "^test_render_")
    target_link_libraries(${_name} PRIVATE ale_render)
    set(_label render)
  elseif(_name MATCHES "^test_scene_")
    target_link_libraries(${_name} PRIVATE ale_scenes)
    target_compile_definitions(${_name} PRIVATE ALE_SCENE_BIN="$<TARGET_FILE:ale_scene>")
    add_dependencies(${_name} ale_scene)
  endif()

  if(_name MATCHES "^test_stress_")
    gtest_discover_tests(${_name}
      DISCOVERY_TIMEOUT 60
      PROPERTIES LABELS stress)
  else()
    gtest_discover_tests(${_name}
      DISCOVERY_TIMEOUT 60
      TEST_FILTER "-*Stress*:*stress*"
      PROPERTIES LABELS ${_label} TIMEOUT ${ALE_TEST_TIMEOUT})
    gtest_discover_tests(${_name}
      DISCOVERY_TIMEOUT 60
      TEST_FILTER "*Stress*:*stress*"
      PROPERTIES LABELS stress)
  endif()
endforeach()

# The installed CMake package works for a user's own project: install into a scratch prefix,
# build examples/spinning_beam and examples/deploying_boom against it out of tree and run them
# (label "install").
add_test(NAME Install.OutOfTreeExample
         COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/test_install.sh ${CMAKE_BINARY_DIR})
set_tests_properties(Install.OutOfTreeExample PROPERTIES LABELS install TIMEOUT ${ALE_TEST_TIMEOUT})

# Load-time ISA check: a probe linked with plugin/src/cpu_check.cpp alone, built for the x86-64
# baseline and told that it needs AVX-512F and VP2INTERSECT (tests/cpu_check_test.sh).
add_executable(cpu_check_probe cpu_check_probe.cpp ${CMAKE_SOURCE_DIR}/plugin/src/cpu_check.cpp)
target_include_directories(cpu_check_probe PRIVATE ${CMAKE_SOURCE_DIR}/plugin/include)
target_compile_options(cpu_check_probe PRIVATE -march=x86-64 -mtune=generic)
target_compile_definitions(cpu_check_probe PRIVATE
  ALE_REQUIRED_CPU_FEATURES="avx2,fma,avx512f,avx512vp2intersect"
  ALE_ARCH_NAME="x86-64-v4-test" ALE_ARCH_LEVEL_NAME="x86-64-v4")
add_test(NAME CpuCheck.LoadTimeRefusalOfAMissingIsa
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cpu_check_test.sh $<TARGET_FILE:cpu_check_probe>)
set_tests_properties(CpuCheck.LoadTimeRefusalOfAMissingIsa PROPERTIES LABELS unit SKIP_RETURN_CODE 77 TIMEOUT 60)

# The Slurm executor of `ale_scene sweep` against a real one-node cluster (label "slurm").
add_subdirectory(slurm)

# The main job writes its figures, each with the run's own numbers in its data file
# (tests/main_job/: run_main.sh in its quick mode, about a minute; label "render").
add_test(NAME MainJob.WritesFiguresHoldingTheRunsNumbers
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/main_job/main_job_figures_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(MainJob.WritesFiguresHoldingTheRunsNumbers PROPERTIES LABELS render SKIP_RETURN_CODE 77
                     TIMEOUT ${ALE_TEST_TIMEOUT})
