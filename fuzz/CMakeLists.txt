# Fuzz targets (option ALE_BUILD_FUZZ, off by default): built with clang's libFuzzer
# (-fsanitize=fuzzer,address,undefined) by a custom command, independent of the project's
# compiler. ctest label "fuzz" (excluded from scripts/test.sh like "stress"):
#   cmake -S . -B build -DALE_BUILD_FUZZ=ON && cmake --build build --target fuzz_params
#   ctest --test-dir build -L fuzz            # FuzzParams: 60 s of fuzzing (ALE_FUZZ_SECONDS)
find_program(ALE_FUZZ_CXX NAMES clang++ clang++-16 clang++-15 clang++-14 PATHS /usr/bin)
if(NOT ALE_FUZZ_CXX)
  message(WARNING "ALE_BUILD_FUZZ=ON but no clang++ found: fuzz targets skipped")
  return()
endif()
set(ALE_FUZZ_SECONDS 60 CACHE STRING "bounded run time of each fuzz test (s)")

set(_fuzz_bin ${CMAKE_BINARY_DIR}/bin/fuzz_params)
get_target_property(_eigen_inc Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
add_custom_command(
  OUTPUT ${_fuzz_bin}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/bin
  COMMAND ${ALE_FUZZ_CXX} -std=c++17 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
          -I${CMAKE_SOURCE_DIR}/scenes -I${CMAKE_SOURCE_DIR}/render/include -I${CMAKE_SOURCE_DIR}/plugin/include
          -I${_eigen_inc}
          ${CMAKE_SOURCE_DIR}/scenes/params.cpp ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_params.cpp -o ${_fuzz_bin}
  DEPENDS ${CMAKE_SOURCE_DIR}/scenes/params.cpp ${CMAKE_SOURCE_DIR}/scenes/scene.hpp
          ${CMAKE_SOURCE_DIR}/scenes/run_output.hpp ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_params.cpp
  COMMENT "libFuzzer target fuzz_params (clang: ${ALE_FUZZ_CXX})"
  VERBATIM)
add_custom_target(fuzz_params ALL DEPENDS ${_fuzz_bin})

if(ALE_BUILD_TESTS)
  # A scratch copy of the seed corpus (libFuzzer adds what it finds to its first directory).
  set(_corpus ${CMAKE_BINARY_DIR}/fuzz_corpus_params)
  add_test(NAME FuzzParams
           COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1
                   ${_fuzz_bin} -max_total_time=${ALE_FUZZ_SECONDS} -max_len=512 -timeout=10
                   ${_corpus} ${CMAKE_CURRENT_SOURCE_DIR}/corpus_params)
  add_test(NAME FuzzParamsCorpusDir COMMAND ${CMAKE_COMMAND} -E make_directory ${_corpus})
  set_tests_properties(FuzzParamsCorpusDir PROPERTIES FIXTURES_SETUP fuzz_corpus LABELS fuzz)
  set_tests_properties(FuzzParams PROPERTIES FIXTURES_REQUIRED fuzz_corpus LABELS fuzz
                       TIMEOUT 600)
endif()
