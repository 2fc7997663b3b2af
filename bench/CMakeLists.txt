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

# The FMA-peak microbenchmark needs the native instruction set (AVX-512 intrinsics). The element
# benchmark gets it too, so that its replica of the tangent stages is compiled like ale_plugin
# (built for SSE2 only, the replicated rank update runs 2.5x slower than the plugin's own).
if(ALE_NATIVE AND ALE_HAVE_MARCH_NATIVE)
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/bench_peak.cpp ${CMAKE_CURRENT_SOURCE_DIR}/bench_element.cpp
                              PROPERTIES COMPILE_OPTIONS "-march=native")
  # bench_linear_solvers instantiates Eigen's SparseLU and dense LU itself: built for SSE2 its
  # copies would replace ale_plugin's (same symbols) and time a slower build of the solvers.
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/bench_linear_solvers.cpp
                              PROPERTIES COMPILE_OPTIONS "-march=native")
endif()

# bench_render runs the deploy scene in-process and renders its state (render + PNG frames/s).
# ale_scenes is defined later (scenes/ is added after bench/); the name resolves at generate time.
if(TARGET bench_render)
  target_link_libraries(bench_render PRIVATE ale_scenes)
endif()
