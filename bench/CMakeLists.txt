# tubedem benchmarks: every bench/*.c is one program named after its file,
# linked against the shared library (in-tree only). They print CSV. A file
# whose first 5 lines say "bench-link: static" links the static library and
# sees the internal headers under src/ (benchmarks of internal kernels).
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
  file(STRINGS "${_src}" _head LIMIT_COUNT 5)
  if(_head MATCHES "bench-link: static")
    target_link_libraries(bench_${_stem} PRIVATE tubedem::tubedem_static ${TUBEDEM_LIBM})
    target_include_directories(bench_${_stem} PRIVATE "${TUBEDEM_SOURCE_DIR}/src")
    if(TUBEDEM_OPENMP_USED)
      target_link_libraries(bench_${_stem} PRIVATE OpenMP::OpenMP_C)
    endif()
  else()
    target_link_libraries(bench_${_stem} PRIVATE tubedem::tubedem ${TUBEDEM_LIBM})
  endif()
  tubedem_target_warnings(bench_${_stem})
endforeach()
