# Installed with the ale_ancf package: checks that the consumer's compiler can compile for the
# instruction set the package was built for, and that this machine's CPU can run it.
#
#   ale_ancf_check_isa(ARCH_FLAGS <flags> LEVEL <x86-64-vN> FEATURES <f1;f2;...> [RESULT_VAR <var>])
#
# Without RESULT_VAR a failed check is a FATAL_ERROR naming the missing features and the fix;
# with it, <var> is set to the message (empty when everything is fine) and configuration goes on.
# Set ALE_ANCF_SKIP_CPU_CHECK=ON (cache or variable) to skip the CPU part, e.g. when building on
# one machine for others (cross-compiling skips it too); the compiler part always runs.
include_guard(GLOBAL)

function(ale_ancf_check_isa)
  cmake_parse_arguments(ARG "" "LEVEL;RESULT_VAR" "ARCH_FLAGS;FEATURES" ${ARGN})
  set(_msg "")
  get_property(_langs GLOBAL PROPERTY ENABLED_LANGUAGES)
  if(ARG_ARCH_FLAGS AND "CXX" IN_LIST _langs)
    include(CheckCXXCompilerFlag)
    string(MAKE_C_IDENTIFIER "ALE_ANCF_COMPILER_TAKES_${ARG_ARCH_FLAGS}" _ok)
    check_cxx_compiler_flag("${ARG_ARCH_FLAGS}" ${_ok})
    if(NOT ${_ok})
      string(CONCAT _msg "ale_ancf was built for ${ARG_LEVEL} (${ARG_ARCH_FLAGS}), which the C++ compiler ${CMAKE_CXX_COMPILER} "
               "(${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}) cannot target. Use a newer compiler, or "
               "rebuild ale_ancf with -DALE_ARCH=<a level this compiler knows, e.g. x86-64-v3>.")
    endif()
  endif()
  if(_msg STREQUAL "" AND ARG_FEATURES AND NOT CMAKE_CROSSCOMPILING AND NOT ALE_ANCF_SKIP_CPU_CHECK
     AND "CXX" IN_LIST _langs)
    # A program compiled WITHOUT the package's flags asks the CPU for each feature.
    set(_dir "${CMAKE_BINARY_DIR}${CMAKE_FILES_DIRECTORY}/ale_ancf_cpu_check")
    file(MAKE_DIRECTORY "${_dir}")
    set(_src "#include <cstdio>\nint main() {\n  __builtin_cpu_init();\n")
    foreach(_f IN LISTS ARG_FEATURES)
      string(APPEND _src "  if (!__builtin_cpu_supports(\"${_f}\")) std::printf(\"${_f} \");\n")
    endforeach()
    string(APPEND _src "  return 0;\n}\n")
    file(WRITE "${_dir}/cpu_check.cpp" "${_src}")
    try_run(_run _compiled "${_dir}/build" "${_dir}/cpu_check.cpp" RUN_OUTPUT_VARIABLE _out)
    if(_compiled AND _run EQUAL 0)
      string(STRIP "${_out}" _out)
      if(NOT _out STREQUAL "")
        string(REPLACE " " ", " _out "${_out}")
        cmake_host_system_information(RESULT _cpu QUERY PROCESSOR_DESCRIPTION)
        string(REPLACE ";" ", " _all "${ARG_FEATURES}")
        string(CONCAT _msg "ale_ancf was built for ${ARG_LEVEL} (${ARG_ARCH_FLAGS}: ${_all}), but this machine's CPU "
                 "(${_cpu}) lacks ${_out}: its programs would stop at start-up. Rebuild ale_ancf here (the default "
                 "-DALE_ARCH=native) or for a level this CPU has (e.g. -DALE_ARCH=x86-64-v3: AVX2 + FMA). To build "
                 "for other machines anyway, set ALE_ANCF_SKIP_CPU_CHECK=ON.")
      endif()
    endif()
  endif()
  if(ARG_RESULT_VAR)
    set(${ARG_RESULT_VAR} "${_msg}" PARENT_SCOPE)
  elseif(NOT _msg STREQUAL "")
    message(FATAL_ERROR "${_msg}")
  endif()
endfunction()
