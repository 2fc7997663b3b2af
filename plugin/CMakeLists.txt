# ale_plugin: the numerical core (ALE-ANCF elements, solvers).
# Must never include Simbody or GL headers; NDEBUG and -march=native are allowed.
file(GLOB ALE_PLUGIN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(NOT ALE_PLUGIN_SOURCES)
  message(FATAL_ERROR "plugin/src/*.cpp is empty (plugin/src/version.cpp should always exist)")
endif()

add_library(ale_plugin STATIC ${ALE_PLUGIN_SOURCES})
add_library(ale::plugin ALIAS ale_plugin)
target_include_directories(ale_plugin PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(ale_plugin PUBLIC Eigen3::Eigen ale::suitesparse)
target_compile_features(ale_plugin PUBLIC cxx_std_17)
set_target_properties(ale_plugin PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(ale_plugin PRIVATE
  -fno-math-errno
  $<$<CONFIG:Release>:-O3>)
target_compile_definitions(ale_plugin PRIVATE ALE_VERSION_STRING="${PROJECT_VERSION}"
  # Eigen's matrix-product blocking buffers go to the heap above this size (default 128 KB);
  # the element tangents at 5-7 Gauss points need up to ~1 MB. On the stack they keep the
  # element kernels free of heap allocation (tested by ElementKernels.DoNotAllocateOnTheHeap).
  EIGEN_STACK_ALLOCATION_LIMIT=2097152)
ale_enable_ndebug(ale_plugin)
ale_warnings(ale_plugin)

# Parallel element loop of Model::Evaluate (Model::SetThreads, scene parameter `threads`).
# Plain flags rather than the imported target, so that the exported package needs no
# find_dependency(OpenMP). Without OpenMP the loop runs serially.
find_package(OpenMP COMPONENTS CXX)
if(OpenMP_CXX_FOUND)
  target_compile_options(ale_plugin PRIVATE ${OpenMP_CXX_FLAGS})
  # Eigen would otherwise run its own matrix products multi-threaded under -fopenmp (inside
  # the element kernels and the block LU); the threads belong to the element loop only.
  target_compile_definitions(ale_plugin PRIVATE EIGEN_DONT_PARALLELIZE)
  target_link_options(ale_plugin PUBLIC ${OpenMP_CXX_FLAGS})
endif()

if(ALE_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native ALE_HAVE_MARCH_NATIVE)
  if(ALE_HAVE_MARCH_NATIVE)
    # PUBLIC: every consumer is compiled for the same instruction set. Eigen's kernels are
    # templates instantiated in every translation unit that uses them; with -march=native in
    # some and not in others the linker keeps one weak copy of e.g. triangular_solve_matrix
    # (AVX-512 packing, 24-row panels) while an inlined caller compiled for SSE sized its
    # blocking buffers: measured as a stack-buffer overflow inside SparseLU (ASan) and a
    # segfault of `spinup`. One ISA for the whole build removes the mix.
    target_compile_options(ale_plugin PUBLIC -march=native)

    # Eigen ABI guard (kept for consumers that still mix flags).  Historically -march=native was applied to this library only, but
    # Eigen's static and heap alignment depend on the SIMD level (AVX-512: 64,
    # AVX: 32, SSE: 16 bytes).  Mixing them changes the layout of fixed-size
    # Eigen members and makes a VectorXd allocated here (hand-made aligned
    # malloc) be released with plain free() in a non-native TU -> heap
    # corruption.  Pin both alignments to the native value for every consumer.
    include(CheckCXXSourceCompiles)
    set(CMAKE_REQUIRED_FLAGS "-march=native")
    check_cxx_source_compiles("#ifndef __AVX512F__\n#error no\n#endif\nint main(){return 0;}" ALE_NATIVE_AVX512F)
    check_cxx_source_compiles("#ifndef __AVX__\n#error no\n#endif\nint main(){return 0;}" ALE_NATIVE_AVX)
    unset(CMAKE_REQUIRED_FLAGS)
    if(ALE_NATIVE_AVX512F)
      set(ALE_EIGEN_ALIGN 64)
    elseif(ALE_NATIVE_AVX)
      set(ALE_EIGEN_ALIGN 32)
    else()
      set(ALE_EIGEN_ALIGN 16)
    endif()
    target_compile_definitions(ale_plugin PUBLIC
      EIGEN_MAX_ALIGN_BYTES=${ALE_EIGEN_ALIGN}
      EIGEN_MAX_STATIC_ALIGN_BYTES=${ALE_EIGEN_ALIGN})
    message(STATUS "ale_plugin: -march=native, Eigen alignment pinned to ${ALE_EIGEN_ALIGN} bytes for all consumers")
  else()
    message(WARNING "ALE_NATIVE=ON but the compiler rejects -march=native; ignored")
  endif()
endif()
