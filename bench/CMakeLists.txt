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
