# tubedem examples: every examples/*.c is one program named after its file.
#
# Built two ways, as a user's project would build them:
#   - in-tree, as part of the tubedem build (tubedem::tubedem already exists);
#   - standalone against an installed tubedem:
#       cmake -S examples -B build-ex -DCMAKE_PREFIX_PATH=<prefix>
#       cmake --build build-ex
# (examples/Makefile.pkgconfig builds the same programs with pkg-config.)
cmake_minimum_required(VERSION 3.16)
project(tubedem_examples LANGUAGES C)

if(NOT TARGET tubedem::tubedem)
  find_package(tubedem REQUIRED)
  get_property(_ex_multi_config GLOBAL PROPERTY GENERATOR_IS_MULTI_CONFIG)
  if(NOT _ex_multi_config AND NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
endif()

file(GLOB _tubedem_examples CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.c")
list(SORT _tubedem_examples)
foreach(_src IN LISTS _tubedem_examples)
  get_filename_component(_stem "${_src}" NAME_WE)
  # Target example_<stem> (no clash with tests or benchmarks), program <stem>.
  add_executable(example_${_stem} "${_src}")
  set_target_properties(example_${_stem} PROPERTIES
    OUTPUT_NAME "${_stem}"
    C_STANDARD 11
    C_STANDARD_REQUIRED ON
    C_EXTENSIONS OFF)
  target_link_libraries(example_${_stem} PRIVATE tubedem::tubedem)
  if(UNIX)
    target_link_libraries(example_${_stem} PRIVATE m)
  endif()
  if(COMMAND tubedem_target_warnings) # in-tree: tubedem's own warning flags
    tubedem_target_warnings(example_${_stem})
  endif()
endforeach()
