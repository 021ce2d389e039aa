# The fuzz harnesses (fuzz_*.c), two ways:
#   - TUBEDEM_FUZZ=ON (Clang): libFuzzer programs fuzz_<name>, the whole
#     tree built with -fsanitize=fuzzer-no-link,address,undefined;
#     scripts/fuzz.sh runs each for a bounded time;
#   - otherwise, with the tests: fuzz_replay_<name>, the same harness with
#     fuzz/replay.c's main, and a ctest test of that name that replays the
#     committed corpus and regression inputs through it.
file(GLOB _tubedem_fuzzers CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.c")
list(SORT _tubedem_fuzzers)
foreach(_src IN LISTS _tubedem_fuzzers)
  get_filename_component(_stem "${_src}" NAME_WE)
  string(REGEX REPLACE "^fuzz_" "" _name "${_stem}")
  if(TUBEDEM_FUZZ)
    add_executable(${_stem} "${_src}")
    target_link_options(${_stem} PRIVATE -fsanitize=fuzzer)
  else()
    set(_stem "fuzz_replay_${_name}")
    add_executable(${_stem} "${_src}" "${CMAKE_CURRENT_SOURCE_DIR}/replay.c")
  endif()
  set_target_properties(${_stem} PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  target_compile_definitions(${_stem} PRIVATE _POSIX_C_SOURCE=200809L)
  target_link_libraries(${_stem} PRIVATE tubedem::tubedem_static ${TUBEDEM_LIBM})
  # the checkpoint harness re-seals mutated files with the library's own
  # checksum (src/core/fnv1a.h, no longer public)
  target_include_directories(${_stem} PRIVATE "${PROJECT_SOURCE_DIR}/src")
  if(TUBEDEM_OPENMP_USED)
    target_link_libraries(${_stem} PRIVATE OpenMP::OpenMP_C)
  endif()
  tubedem_target_warnings(${_stem})
  if(NOT TUBEDEM_FUZZ AND TUBEDEM_BUILD_TESTS)
    add_test(NAME ${_stem}
             COMMAND ${_stem} "${CMAKE_CURRENT_SOURCE_DIR}/corpus/${_name}"
                     "${CMAKE_CURRENT_SOURCE_DIR}/regressions/${_name}"
             WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
    set_tests_properties(${_stem} PROPERTIES LABELS "unit;fuzz" TIMEOUT 300
                         ENVIRONMENT "TUBEDEM_FUZZ_DIR=${CMAKE_CURRENT_BINARY_DIR}")
  endif()
endforeach()
