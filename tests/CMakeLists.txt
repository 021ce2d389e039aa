# tubedem tests, registered with ctest.
#
# Every tests/test_*.c is one cmocka executable and one ctest test of the same
# name, linked against the SHARED library (public API only). Its labels are
# "unit" unless one of the file's first 5 lines carries a marker such as
#
#   /* ctest-labels: long physics */
#
# A file may also say /* ctest-link: static */ in its first 5 lines to link the
# static library instead and see the internal headers under src/ (for tests of
# internal functions, which the shared library does not export).
#
# Every tests/test_*.py, and any other tests/*.py with a marker
#   # ctest-labels: long physics
# in its first 5 lines, is a ctest test named py_<stem>, run with Debian's
# python3 (where python3-vtk9 lives); it needs the examples built.
#
# Each test runs in this directory's build folder with TUBEDEM_SOURCE_DIR
# (the source tree) and TUBEDEM_BUILD_DIR (the top build folder) set, and times
# out after 900 s. Choose by label: ctest -L unit, ctest -LE '^long$'.

# cmocka is found by the top-level CMakeLists.txt (PkgConfig::CMOCKA), which
# says what to do when it is missing.

set(TUBEDEM_TEST_TIMEOUT 900 CACHE STRING "Per-test ctest timeout in seconds")

set(_tubedem_test_env
  "TUBEDEM_SOURCE_DIR=${TUBEDEM_SOURCE_DIR}"
  "TUBEDEM_BUILD_DIR=${TUBEDEM_BINARY_DIR}")

# _tubedem_read_marker(<file> <key> <out-var>): the words after "<key>:" in
# the first 5 lines of <file> ("" when absent). Words are separated by spaces
# or commas; a C comment's closing "*/" is dropped.
function(_tubedem_read_marker file key out)
  set(_words "")
  file(STRINGS "${file}" _head LIMIT_COUNT 5)
  foreach(_line IN LISTS _head)
    if(_line MATCHES "${key}:(.*)$")
      set(_rest "${CMAKE_MATCH_1}")
      string(REPLACE "*/" "" _rest "${_rest}")
      string(STRIP "${_rest}" _rest)
      string(REGEX REPLACE "[ \t,]+" ";" _words "${_rest}")
      break()
    endif()
  endforeach()
  set(${out} "${_words}" PARENT_SCOPE)
endfunction()

# tubedem_add_test(<name> [SOURCES src...] [LABELS label...] [STATIC])
#   One cmocka executable <name> (sources default to <name>.c) and a ctest
#   test of the same name; labels default to "unit". STATIC links the static
#   library and adds src/ to the include path.
function(tubedem_add_test name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "STATIC" "" "SOURCES;LABELS")
  if(NOT arg_SOURCES)
    set(arg_SOURCES "${name}.c")
  endif()
  if(NOT arg_LABELS)
    set(arg_LABELS unit)
  endif()
  add_executable(${name} ${arg_SOURCES})
  set_target_properties(${name} PROPERTIES
    C_STANDARD 11
    C_STANDARD_REQUIRED ON
    C_EXTENSIONS OFF)
  if(arg_STATIC)
    target_link_libraries(${name} PRIVATE tubedem::tubedem_static)
    target_include_directories(${name} PRIVATE "${TUBEDEM_SOURCE_DIR}/src")
  else()
    target_link_libraries(${name} PRIVATE tubedem::tubedem)
  endif()
  target_link_libraries(${name} PRIVATE PkgConfig::CMOCKA ${TUBEDEM_LIBM})
  if(COMMAND tubedem_target_warnings)
    tubedem_target_warnings(${name})
  endif()
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
  set_tests_properties(${name} PROPERTIES
    LABELS "${arg_LABELS}"
    TIMEOUT "${TUBEDEM_TEST_TIMEOUT}"
    ENVIRONMENT "${_tubedem_test_env}")
endfunction()

# C tests.
file(GLOB _tubedem_c_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.c")
list(SORT _tubedem_c_tests)
foreach(_src IN LISTS _tubedem_c_tests)
  get_filename_component(_stem "${_src}" NAME_WE)
  _tubedem_read_marker("${_src}" "ctest-labels" _labels)
  _tubedem_read_marker("${_src}" "ctest-link" _link)
  set(_static "")
  if("static" IN_LIST _link)
    set(_static STATIC)
  endif()
  if(_labels)
    tubedem_add_test(${_stem} SOURCES "${_src}" LABELS ${_labels} ${_static})
  else()
    tubedem_add_test(${_stem} SOURCES "${_src}" ${_static})
  endif()
endforeach()

# Python tests (they drive the example programs).
file(GLOB _tubedem_py_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.py")
list(SORT _tubedem_py_tests)
if(_tubedem_py_tests)
  # Debian's interpreter first: python3-vtk9 and friends are installed for it,
  # not for a python3 that another tool may put earlier on PATH.
  if(EXISTS /usr/bin/python3)
    set(_tubedem_py_default /usr/bin/python3)
  else()
    find_program(_tubedem_py_default NAMES python3 python)
  endif()
  set(TUBEDEM_PYTHON "${_tubedem_py_default}" CACHE FILEPATH "Python used for tests/*.py")
endif()
foreach(_src IN LISTS _tubedem_py_tests)
  get_filename_component(_stem "${_src}" NAME_WE)
  _tubedem_read_marker("${_src}" "ctest-labels" _labels)
  if(NOT _labels AND NOT _stem MATCHES "^test_")
    continue() # a helper module, not a test
  endif()
  if(NOT _labels)
    set(_labels unit)
  endif()
  if(NOT TUBEDEM_BUILD_EXAMPLES)
    message(STATUS "tubedem: skipping py_${_stem} (needs TUBEDEM_BUILD_EXAMPLES=ON)")
    continue()
  endif()
  # the tests of the program run BUILD/tubedem
  file(READ "${_src}" _body)
  if(_body MATCHES "os\\.path\\.join\\(BUILD, \"tubedem\"\\)" AND NOT TARGET tubedem_cli)
    message(STATUS "tubedem: skipping py_${_stem} (needs the program tubedem, not built)")
    continue()
  endif()
  add_test(NAME py_${_stem} COMMAND "${TUBEDEM_PYTHON}" "${_src}"
           WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
  set_tests_properties(py_${_stem} PROPERTIES
    LABELS "${_labels}"
    TIMEOUT "${TUBEDEM_TEST_TIMEOUT}"
    ENVIRONMENT "${_tubedem_test_env};PYTHONDONTWRITEBYTECODE=1")
endforeach()

# The Python package's tests (python/tests/test_*.py, pytest), one ctest test
# py_binding_<stem> each, run with the same python3 against this build's
# shared library (TUBEDEM_LIBRARY) and program (TUBEDEM_PROGRAM). They need
# python3-cffi, python3-numpy and python3-pytest (scripts/deps.sh), and are
# left out of sanitizer builds: an ASan library cannot be loaded into an
# interpreter that was not started with the ASan runtime.
file(GLOB _tubedem_binding_tests CONFIGURE_DEPENDS "${TUBEDEM_SOURCE_DIR}/python/tests/test_*.py")
list(SORT _tubedem_binding_tests)
if(_tubedem_binding_tests AND TUBEDEM_SANITIZE)
  message(STATUS "tubedem: skipping the Python package's tests (TUBEDEM_SANITIZE: the ASan "
                 "library cannot be loaded into python3)")
  set(_tubedem_binding_tests "")
endif()
if(_tubedem_binding_tests)
  if(NOT TUBEDEM_PYTHON)
    if(EXISTS /usr/bin/python3)
      set(TUBEDEM_PYTHON /usr/bin/python3 CACHE FILEPATH "Python used for the tests")
    else()
      find_program(TUBEDEM_PYTHON NAMES python3 python)
    endif()
  endif()
  execute_process(COMMAND "${TUBEDEM_PYTHON}" -c "import cffi, numpy, pytest"
                  RESULT_VARIABLE _tubedem_binding_rc OUTPUT_QUIET ERROR_QUIET)
  if(NOT _tubedem_binding_rc EQUAL 0)
    message(STATUS "tubedem: skipping the Python package's tests (${TUBEDEM_PYTHON} lacks cffi, "
                   "numpy or pytest; Debian: python3-cffi python3-numpy python3-pytest)")
    set(_tubedem_binding_tests "")
  endif()
endif()
foreach(_src IN LISTS _tubedem_binding_tests)
  get_filename_component(_stem "${_src}" NAME_WE)
  set(_env "${_tubedem_test_env}" "PYTHONDONTWRITEBYTECODE=1"
      "TUBEDEM_LIBRARY=$<TARGET_FILE:tubedem_shared>" "TUBEDEM_CC=${CMAKE_C_COMPILER}")
  if(TARGET tubedem_cli)
    list(APPEND _env "TUBEDEM_PROGRAM=$<TARGET_FILE:tubedem_cli>")
  else()
    file(READ "${_src}" _body)
    if(_body MATCHES "program_or_skip\\(\\)")
      message(STATUS "tubedem: skipping py_binding_${_stem} (needs the program tubedem, not built)")
      continue()
    endif()
  endif()
  add_test(NAME py_binding_${_stem}
           COMMAND "${TUBEDEM_PYTHON}" -m pytest -q -p no:cacheprovider "${_src}"
           WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
  set_tests_properties(py_binding_${_stem} PROPERTIES
    LABELS "unit;python"
    TIMEOUT "${TUBEDEM_TEST_TIMEOUT}"
    ENVIRONMENT "${_env}")
endforeach()

# The blind suite of `tubedem diagnose` (tests/diagnose_suite.py, cases in
# tests/truth/): the regression gate (--subset gate: cases of its CI subset,
# from every source, that the diagnosis answers correctly; each must stay
# correct; about 8 minutes), in
# the optimised build (label long; its own timeout). The whole suite, whose
# figures are in docs/diagnose.md, is run by hand:
# python3 tests/diagnose_suite.py.
if(TARGET tubedem_cli AND TUBEDEM_PYTHON)
  set(TUBEDEM_SUITE_TIMEOUT 3600 CACHE STRING "Timeout of the blind suite's CI subset, s")
  add_test(NAME py_diagnose_suite_ci
           COMMAND "${TUBEDEM_PYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/diagnose_suite.py"
                   "$<TARGET_FILE:tubedem_cli>" --subset gate
           WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
  set_tests_properties(py_diagnose_suite_ci PROPERTIES
    LABELS "long;physics"
    TIMEOUT "${TUBEDEM_SUITE_TIMEOUT}"
    ENVIRONMENT "${_tubedem_test_env};PYTHONDONTWRITEBYTECODE=1")
endif()
