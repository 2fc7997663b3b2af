# One Google Benchmark executable per bench/bench_*.cpp (not registered with ctest).
# Bench sources get NDEBUG in optimised builds; they must not include Simbody.
# Use BENCHMARK_MAIN() in the source.
file(GLOB ALE_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(_src IN LISTS ALE_BENCH_SOURCES)
  get_filename_component(_name "${_src}" NAME_WE)
  add_executable(${_name} "${_src}")
  target_link_libraries(${_name} PRIVATE benchmark::benchmark ale_plugin)
  target_compile_options(${_name} PRIVATE -fno-math-errno)
  ale_enable_ndebug(${_name})
  ale_warnings(${_name})
endforeach()

# Every bench program is compiled for the build's ISA (ALE_ARCH) through ale_plugin's PUBLIC
# flags: bench_peak measures that ISA's FMA peak (its AVX-512 part reports "built without
# AVX-512F" in an AVX2 build), and bench_element's replica of the tangent stages is compiled like
# the plugin.

# bench_render runs the deploy scene in-process and renders its state (render + PNG frames/s).
# ale_scenes is defined later (scenes/ is added after bench/); the name resolves at generate time.
if(TARGET bench_render)
  target_link_libraries(bench_render PRIVATE ale_scenes)
endif()

# The locking study (docs/locking.md): element stiffness eigenvalues and the static cantilever
# against beam theory, with and without ElementOptions::locking.
add_executable(locking_study locking_study.cpp)
target_link_libraries(locking_study PRIVATE ale_plugin)
ale_enable_ndebug(locking_study)
ale_warnings(locking_study)
