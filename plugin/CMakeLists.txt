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

# Instruction set (cmake/AleArch.cmake): PUBLIC, so every target and consumer is compiled for the
# same ISA (Eigen's kernels are templates instantiated in every translation unit that uses them;
# with -march=native in some and not in others the linker kept one weak copy of e.g.
# triangular_solve_matrix (AVX-512 packing) while an inlined caller compiled for SSE sized its
# blocking buffers: a stack-buffer overflow inside SparseLU (ASan) and a segfault of `spinup`).
# The installed package records the resolved ISA (`native` -> this machine's CPU name).
if(ALE_ARCH_FLAGS)
  target_compile_options(ale_plugin PUBLIC $<BUILD_INTERFACE:${ALE_ARCH_FLAGS}>
                                           $<INSTALL_INTERFACE:${ALE_ARCH_EXPORT_FLAGS}>)
endif()
# Eigen's static and heap alignment depend on the SIMD level (AVX-512: 64, AVX: 32, SSE: 16
# bytes); pinned for every consumer so that fixed-size Eigen members have one layout and memory
# allocated on one side is released with the matching free on the other.
target_compile_definitions(ale_plugin PUBLIC
  EIGEN_MAX_ALIGN_BYTES=${ALE_EIGEN_ALIGN}
  EIGEN_MAX_STATIC_ALIGN_BYTES=${ALE_EIGEN_ALIGN})

# Load-time CPU check (src/cpu_check.cpp): compiled for the x86-64 baseline (the last -march on
# the command line wins), and kept in every static link of the library.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/cpu_check.cpp PROPERTIES
  COMPILE_OPTIONS "-march=x86-64;-mtune=generic"
  COMPILE_DEFINITIONS "ALE_REQUIRED_CPU_FEATURES=\"${ALE_CPU_FEATURES_CSV}\";ALE_ARCH_NAME=\"${ALE_ARCH}\";ALE_ARCH_LEVEL_NAME=\"${ALE_ARCH_LEVEL}\"")
target_link_options(ale_plugin INTERFACE "LINKER:--undefined=ale_ancf_cpu_check")
