# Target instruction set of the build (ALE_ARCH) and what it requires of a CPU.
#
#   ALE_ARCH = native      (default) this machine's ISA, tuned for it: the fastest local build;
#            = x86-64-v3   AVX2 + FMA, the portable baseline of this project's machines;
#            = x86-64-v4   AVX-512 (F, BW, CD, DQ, VL);
#            = x86-64-v2 | x86-64 | any other -march= value the compiler accepts;
#            = none        no -march flag (the compiler's default, SSE2 on x86-64).
#
# Every target of the build, and every consumer of the installed package, is compiled for the
# same ISA: Eigen's kernels are templates instantiated in each translation unit, and with mixed
# flags the linker keeps one weak copy sized for one ISA while an inlined caller compiled for
# another sized its buffers (seen as a stack-buffer overflow in SparseLU and a segfault). The
# flag is therefore a PUBLIC compile option of ale_plugin, and Eigen's alignment is pinned
# (EIGEN_MAX_ALIGN_BYTES) so that the layout of fixed-size Eigen members agrees everywhere.
#
# Results of this module:
#   ALE_ARCH_FLAGS         compile options of the build (e.g. -march=native)
#   ALE_ARCH_EXPORT_FLAGS  compile options recorded in the installed package: `native` is
#                          resolved to the CPU it means here (GCC: e.g. -march=znver3), so that a
#                          consumer on another machine compiles for the library's ISA, not its own
#   ALE_ARCH_RESOLVED      that CPU name (or ALE_ARCH)
#   ALE_ARCH_LEVEL         x86-64 psABI level the flags reach (x86-64-v4 / -v3 / -v2 / x86-64)
#   ALE_CPU_FEATURES       CPU features the compiler may use under the flags, as names of
#                          __builtin_cpu_supports (checked at load time and by the package)
#   ALE_EIGEN_ALIGN        16, 32 or 64 (bytes)
include_guard(GLOBAL)
include(CheckCXXCompilerFlag)
include(CheckCXXSourceCompiles)

set(ALE_ARCH "native" CACHE STRING
    "Target instruction set: native (default), x86-64-v3 (AVX2+FMA), x86-64-v4 (AVX-512), x86-64-v2, none, or any -march= value")
set_property(CACHE ALE_ARCH PROPERTY STRINGS native x86-64-v3 x86-64-v4 x86-64-v2 x86-64 none)
# The option of earlier releases: ALE_NATIVE=OFF meant "no -march flag".
if(DEFINED ALE_NATIVE AND NOT ALE_NATIVE AND ALE_ARCH STREQUAL "native")
  message(DEPRECATION "ALE_NATIVE=OFF is replaced by ALE_ARCH=none (used now)")
  set(ALE_ARCH "none" CACHE STRING "" FORCE)
endif()

if(ALE_ARCH STREQUAL "none" OR ALE_ARCH STREQUAL "")
  set(ALE_ARCH_FLAGS "")
else()
  set(ALE_ARCH_FLAGS "-march=${ALE_ARCH}")
  string(MAKE_C_IDENTIFIER "ALE_ARCH_OK_${ALE_ARCH}" _ale_arch_ok)
  check_cxx_compiler_flag("${ALE_ARCH_FLAGS}" ${_ale_arch_ok})
  if(NOT ${_ale_arch_ok})
    message(FATAL_ERROR "ALE_ARCH=${ALE_ARCH}: the compiler ${CMAKE_CXX_COMPILER} rejects -march=${ALE_ARCH}. "
                        "Use one it knows (native, x86-64-v3, x86-64-v4, x86-64-v2) or ALE_ARCH=none.")
  endif()
endif()

# Which features do the flags enable? (macro the compiler defines -> __builtin_cpu_supports name)
set(_ale_feature_macros
    __SSE3__ sse3  __SSSE3__ ssse3  __SSE4_1__ sse4.1  __SSE4_2__ sse4.2  __POPCNT__ popcnt
    __AVX__ avx  __AVX2__ avx2  __FMA__ fma  __BMI__ bmi  __BMI2__ bmi2
    __AVX512F__ avx512f  __AVX512CD__ avx512cd  __AVX512BW__ avx512bw  __AVX512DQ__ avx512dq
    __AVX512VL__ avx512vl)
set(ALE_CPU_FEATURES "")
set(CMAKE_REQUIRED_FLAGS "${ALE_ARCH_FLAGS}")
set(CMAKE_REQUIRED_QUIET ON)
list(LENGTH _ale_feature_macros _n)
math(EXPR _last "${_n} - 1")
foreach(_i RANGE 0 ${_last} 2)
  math(EXPR _j "${_i} + 1")
  list(GET _ale_feature_macros ${_i} _macro)
  list(GET _ale_feature_macros ${_j} _feature)
  string(MAKE_C_IDENTIFIER "ALE_HAS_${ALE_ARCH}_${_macro}" _var)
  check_cxx_source_compiles("#ifndef ${_macro}\n#error no\n#endif\nint main() { return 0; }" ${_var})
  if(${_var})
    list(APPEND ALE_CPU_FEATURES ${_feature})
  endif()
endforeach()
unset(CMAKE_REQUIRED_FLAGS)
unset(CMAKE_REQUIRED_QUIET)

if("avx512f" IN_LIST ALE_CPU_FEATURES AND "avx512bw" IN_LIST ALE_CPU_FEATURES AND "avx512dq" IN_LIST ALE_CPU_FEATURES
   AND "avx512vl" IN_LIST ALE_CPU_FEATURES)
  set(ALE_ARCH_LEVEL x86-64-v4)
elseif("avx2" IN_LIST ALE_CPU_FEATURES AND "fma" IN_LIST ALE_CPU_FEATURES)
  set(ALE_ARCH_LEVEL x86-64-v3)
elseif("sse4.2" IN_LIST ALE_CPU_FEATURES)
  set(ALE_ARCH_LEVEL x86-64-v2)
else()
  set(ALE_ARCH_LEVEL x86-64)
endif()
if("avx512f" IN_LIST ALE_CPU_FEATURES)
  set(ALE_EIGEN_ALIGN 64)
elseif("avx" IN_LIST ALE_CPU_FEATURES)
  set(ALE_EIGEN_ALIGN 32)
else()
  set(ALE_EIGEN_ALIGN 16)
endif()

# `native` means this machine's CPU: record the CPU name for the package (GCC prints it), else
# fall back to the psABI level the native flags reach.
set(ALE_ARCH_RESOLVED "${ALE_ARCH}")
set(ALE_ARCH_EXPORT_FLAGS "${ALE_ARCH_FLAGS}")
if(ALE_ARCH STREQUAL "native")
  set(_cpu "")
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -march=native -Q --help=target
                    OUTPUT_VARIABLE _out ERROR_QUIET RESULT_VARIABLE _rc)
    if(_rc EQUAL 0 AND _out MATCHES "\n[ \t]*-march=[ \t]*([A-Za-z0-9_.-]+)")
      set(_cpu "${CMAKE_MATCH_1}")
    endif()
  endif()
  if(_cpu STREQUAL "" OR _cpu STREQUAL "native")
    set(_cpu "${ALE_ARCH_LEVEL}")
  endif()
  set(ALE_ARCH_RESOLVED "${_cpu}")
  set(ALE_ARCH_EXPORT_FLAGS "-march=${_cpu}")
endif()

string(REPLACE ";" "," ALE_CPU_FEATURES_CSV "${ALE_CPU_FEATURES}")
message(STATUS "ale_ancf: ALE_ARCH=${ALE_ARCH} (${ALE_ARCH_RESOLVED}, ${ALE_ARCH_LEVEL}; "
               "CPU features required: ${ALE_CPU_FEATURES_CSV}); Eigen alignment ${ALE_EIGEN_ALIGN} bytes")
