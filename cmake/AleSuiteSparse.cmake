# Debian 12 ships SuiteSparse 5.x without CMake package files, so locate the
# pieces by hand and wrap them in the INTERFACE imported target ale::suitesparse.
#   headers : /usr/include/suitesparse/{cholmod,umfpack,klu,...}.h
#   libs    : libcholmod libumfpack libklu libbtf libamd libcamd libcolamd
#             libccolamd libsuitesparseconfig (shared objects preferred)
if(TARGET ale::suitesparse)
  return()
endif()

find_path(SUITESPARSE_INCLUDE_DIR
  NAMES cholmod.h umfpack.h klu.h SuiteSparse_config.h
  PATH_SUFFIXES suitesparse
  DOC "Directory containing cholmod.h / umfpack.h / klu.h")

foreach(_hdr cholmod.h umfpack.h klu.h)
  if(SUITESPARSE_INCLUDE_DIR AND NOT EXISTS "${SUITESPARSE_INCLUDE_DIR}/${_hdr}")
    message(FATAL_ERROR "SuiteSparse header ${_hdr} not found in ${SUITESPARSE_INCLUDE_DIR}")
  endif()
endforeach()

# Order matters for static linking: dependents first.
set(_ale_ss_components CHOLMOD UMFPACK KLU BTF CCOLAMD CAMD COLAMD AMD SUITESPARSECONFIG)
set(_ale_ss_libname_CHOLMOD cholmod)
set(_ale_ss_libname_UMFPACK umfpack)
set(_ale_ss_libname_KLU klu)
set(_ale_ss_libname_BTF btf)
set(_ale_ss_libname_CCOLAMD ccolamd)
set(_ale_ss_libname_CAMD camd)
set(_ale_ss_libname_COLAMD colamd)
set(_ale_ss_libname_AMD amd)
set(_ale_ss_libname_SUITESPARSECONFIG suitesparseconfig)

set(_ale_ss_libs "")
set(_ale_ss_missing "")
foreach(_c IN LISTS _ale_ss_components)
  find_library(SUITESPARSE_${_c}_LIBRARY NAMES ${_ale_ss_libname_${_c}})
  if(SUITESPARSE_${_c}_LIBRARY)
    list(APPEND _ale_ss_libs ${SUITESPARSE_${_c}_LIBRARY})
  else()
    list(APPEND _ale_ss_missing ${_c})
  endif()
endforeach()

if(NOT SUITESPARSE_INCLUDE_DIR OR _ale_ss_missing)
  message(FATAL_ERROR
    "SuiteSparse not found (include dir: '${SUITESPARSE_INCLUDE_DIR}', "
    "missing libraries: '${_ale_ss_missing}'). On Debian: apt-get install libsuitesparse-dev")
endif()

# CHOLMOD/UMFPACK need BLAS/LAPACK; the shared objects carry them as DT_NEEDED,
# static archives would not.
find_package(LAPACK QUIET)

add_library(ale::suitesparse INTERFACE IMPORTED GLOBAL)
set_target_properties(ale::suitesparse PROPERTIES
  INTERFACE_INCLUDE_DIRECTORIES "${SUITESPARSE_INCLUDE_DIR}"
  INTERFACE_LINK_LIBRARIES "${_ale_ss_libs}")
if(LAPACK_FOUND)
  set_property(TARGET ale::suitesparse APPEND PROPERTY
    INTERFACE_LINK_LIBRARIES ${LAPACK_LIBRARIES})
endif()

file(STRINGS "${SUITESPARSE_INCLUDE_DIR}/SuiteSparse_config.h" _ale_ss_ver
     REGEX "#define SUITESPARSE_(MAIN|SUB)_VERSION[ \t]+[0-9]+")
string(REGEX REPLACE ".*MAIN_VERSION[ \t]+([0-9]+).*" "\\1" _ss_major "${_ale_ss_ver}")
string(REGEX REPLACE ".*SUB_VERSION[ \t]+([0-9]+).*"  "\\1" _ss_minor "${_ale_ss_ver}")
set(SUITESPARSE_VERSION "${_ss_major}.${_ss_minor}")
message(STATUS "ale_ancf: SuiteSparse ${SUITESPARSE_VERSION} (${SUITESPARSE_INCLUDE_DIR})")
mark_as_advanced(SUITESPARSE_INCLUDE_DIR)
