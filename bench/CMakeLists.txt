# tubedem benchmarks: every bench/*.c is one program named after its file,
# linked against the shared library (in-tree only). They print CSV.
file(GLOB _tubedem_benches CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.c")
list(SORT _tubedem_benches)
foreach(_src IN LISTS _tubedem_benches)
  get_filename_component(_stem "${_src}" NAME_WE)
  # Target bench_<stem> (no clash with tests or examples), program <stem>.
  add_executable(bench_${_stem} "${_src}")
  set_target_properties(bench_${_stem} PROPERTIES
    OUTPUT_NAME "${_stem}"
    C_STANDARD 11
    C_STANDARD_REQUIRED ON
    C_EXTENSIONS OFF)
  target_link_libraries(bench_${_stem} PRIVATE tubedem::tubedem ${TUBEDEM_LIBM})
  tubedem_target_warnings(bench_${_stem})
endforeach()
