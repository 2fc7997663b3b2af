cmake_minimum_required(VERSION 3.20)
project(ale_ancf VERSION 0.1.0 LANGUAGES C CXX)

# ---------------------------------------------------------------------------
# Global settings
# ---------------------------------------------------------------------------
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

get_property(_ale_multi_config GLOBAL PROPERTY GENERATOR_IS_MULTI_CONFIG)
if(NOT _ale_multi_config AND NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  set_property(CACHE CMAKE_BUILD_TYPE PROPERTY STRINGS Debug Release RelWithDebInfo MinSizeRel)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(ALE_BUILD_TESTS "Build the GoogleTest suite"                    ON)
option(ALE_BUILD_BENCH "Build the Google Benchmark executables"        ON)
option(ALE_BUILD_FUZZ  "Build the libFuzzer targets (clang) and their ctest label 'fuzz'" OFF)

set(ALE_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH
    "Shared peer directory (reference data lives in <dir>/reference)")

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(AleArch)   # ALE_ARCH: the target instruction set (default native), see cmake/AleArch.cmake

# ---------------------------------------------------------------------------
# NDEBUG policy.
# The Debian Simbody libraries were built WITHOUT NDEBUG; any translation unit
# that includes Simbody headers and is compiled with -DNDEBUG crashes inside
# System::realizeTopology() (CacheEntryInfo has debug-only members).
# So NDEBUG is stripped from all configuration flags project-wide, and targets
# that never see Simbody headers (ale_plugin, ale_render, benchmarks) opt back
# in with ale_enable_ndebug(<target>).  Anything else (engine bridge, tests,
# scenes/, apps/) is safe by default.
# ---------------------------------------------------------------------------
foreach(_cfg RELEASE RELWITHDEBINFO MINSIZEREL)
  foreach(_lang C CXX)
    string(REGEX REPLACE "(^| )[-/]DNDEBUG( |$)" " " CMAKE_${_lang}_FLAGS_${_cfg} "${CMAKE_${_lang}_FLAGS_${_cfg}}")
  endforeach()
endforeach()

function(ale_enable_ndebug target)
  target_compile_definitions(${target} PRIVATE $<$<NOT:$<CONFIG:Debug>>:NDEBUG>)
endfunction()

function(ale_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra
    # GCC 12 false positive in its own AVX/AVX-512 intrinsic headers with Eigen
    # (GCC PR 105593): floods the log under -march=native.
    $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
endfunction()

# ---------------------------------------------------------------------------
# Dependencies
# ---------------------------------------------------------------------------
find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
include(AleSuiteSparse)                      # -> ale::suitesparse
find_package(Simbody 3.7 REQUIRED CONFIG)   # -> SimTKcommon, SimTKmath, SimTKsimbody
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)   # -> PkgConfig::OSMESA
find_package(PNG REQUIRED)                  # -> PNG::PNG
if(ALE_BUILD_TESTS)
  find_package(GTest REQUIRED)              # -> GTest::gtest, GTest::gtest_main
endif()
if(ALE_BUILD_BENCH)
  find_package(benchmark REQUIRED)          # -> benchmark::benchmark
endif()

message(STATUS "ale_ancf: build type=${CMAKE_BUILD_TYPE} arch=${ALE_ARCH} "
               "tests=${ALE_BUILD_TESTS} bench=${ALE_BUILD_BENCH}")
message(STATUS "ale_ancf: Eigen ${Eigen3_VERSION}, Simbody ${Simbody_VERSION}, "
               "OSMesa ${OSMESA_VERSION}, PNG ${PNG_VERSION_STRING}")

# ---------------------------------------------------------------------------
# Parts
# ---------------------------------------------------------------------------
add_subdirectory(plugin)
add_subdirectory(engine_bridge)
add_subdirectory(render)

if(ALE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ALE_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/scenes/CMakeLists.txt)
  add_subdirectory(scenes)
endif()
if(ALE_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
add_subdirectory(tools)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/apps/CMakeLists.txt)
  add_subdirectory(apps)
endif()

# ---------------------------------------------------------------------------
# Install and CMake package: `cmake --install build --prefix P` gives P/lib/cmake/ale_ancf, so a
# user's project can do find_package(ale_ancf) and link ale::plugin (element, assembly,
# solvers) or ale::engine_bridge (the Simbody subsystem, couplings and stepper).
# ---------------------------------------------------------------------------
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set_target_properties(ale_plugin PROPERTIES EXPORT_NAME plugin)
set_target_properties(ale_engine_bridge PROPERTIES EXPORT_NAME engine_bridge)
target_include_directories(ale_plugin PUBLIC $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(ale_engine_bridge PUBLIC $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
install(TARGETS ale_plugin ale_engine_bridge EXPORT ale_ancfTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY plugin/include/ engine_bridge/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(ALE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/ale_ancf)
install(EXPORT ale_ancfTargets NAMESPACE ale:: DESTINATION ${ALE_CMAKE_DIR})
configure_package_config_file(cmake/ale_ancfConfig.cmake.in ${CMAKE_BINARY_DIR}/ale_ancfConfig.cmake
                              INSTALL_DESTINATION ${ALE_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/ale_ancfConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/ale_ancfConfig.cmake ${CMAKE_BINARY_DIR}/ale_ancfConfigVersion.cmake
              cmake/AleSuiteSparse.cmake cmake/AleAncfCheckIsa.cmake
        DESTINATION ${ALE_CMAKE_DIR})
