# tubedem: discrete element simulation of bendable tubes (an embeddable C11 library).
#
#   cmake -S . -B build/release -DCMAKE_BUILD_TYPE=Release
#   cmake --build build/release -j2
#   (cd build/release && ctest --output-on-failure)
#   cmake --install build/release --prefix /some/prefix
#
# The whole CI sequence (release + sanitizer builds, ABI check, install and
# examples against the installed package) is `bash scripts/test.sh`.
cmake_minimum_required(VERSION 3.16)

# The version has one source: include/tubedem/version.h (zstd's discipline).
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/include/tubedem/version.h" _tubedem_version_lines
     REGEX "^#define[ \t]+TUBEDEM_VERSION_(MAJOR|MINOR|PATCH)[ \t]+[0-9]+")
foreach(_part MAJOR MINOR PATCH)
  set(_tubedem_v_${_part} "")
  foreach(_line IN LISTS _tubedem_version_lines)
    if(_line MATCHES "^#define[ \t]+TUBEDEM_VERSION_${_part}[ \t]+([0-9]+)")
      set(_tubedem_v_${_part} "${CMAKE_MATCH_1}")
    endif()
  endforeach()
  if(_tubedem_v_${_part} STREQUAL "")
    message(FATAL_ERROR "include/tubedem/version.h has no TUBEDEM_VERSION_${_part} line")
  endif()
endforeach()

project(tubedem
  VERSION "${_tubedem_v_MAJOR}.${_tubedem_v_MINOR}.${_tubedem_v_PATCH}"
  DESCRIPTION "Discrete element simulation of bendable tubes"
  LANGUAGES C)

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  set(TUBEDEM_IS_TOP_LEVEL ON)
else()
  set(TUBEDEM_IS_TOP_LEVEL OFF)
endif()

# Used by tests/, examples/ and bench/ (correct also when tubedem is a
# subdirectory of a host project).
set(TUBEDEM_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
set(TUBEDEM_BINARY_DIR "${CMAKE_CURRENT_BINARY_DIR}")

option(TUBEDEM_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(TUBEDEM_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TUBEDEM_OPENMP "Use OpenMP inside the library when the compiler offers it" ON)
# What is built besides the library: each on at top level and off when
# tubedem is a subproject (add_subdirectory), so that a host project builds
# the library alone. Only the program needs NLopt and only the tests cmocka;
# gnuplot is run (when installed) by what draws plots, never by the build.
option(TUBEDEM_BUILD_CLI "Build the tubedem program (src/cli/; needs NLopt, skipped without it)"
       ${TUBEDEM_IS_TOP_LEVEL})
option(TUBEDEM_BUILD_TESTS "Build the cmocka tests (tests/; needs cmocka)" ${TUBEDEM_IS_TOP_LEVEL})
option(TUBEDEM_BUILD_EXAMPLES "Build the examples (examples/)" ${TUBEDEM_IS_TOP_LEVEL})
option(TUBEDEM_BUILD_BENCH "Build the benchmarks (bench/)" ${TUBEDEM_IS_TOP_LEVEL})
option(TUBEDEM_LTO "Link-time optimisation of the shared library in optimised builds" ON)
option(TUBEDEM_INSTALL_PYTHON "Install the Python package tubedem (python/; needs python3)" OFF)
option(TUBEDEM_FUZZ "Build the libFuzzer harnesses of fuzz/ (Clang; scripts/fuzz.sh)" OFF)

# Single-config generators: Release unless told otherwise.
get_property(_tubedem_multi_config GLOBAL PROPERTY GENERATOR_IS_MULTI_CONFIG)
if(TUBEDEM_IS_TOP_LEVEL AND NOT _tubedem_multi_config AND NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type (Debug, Release, RelWithDebInfo, MinSizeRel)" FORCE)
endif()

# Release carries DWARF (-g) so that abidw can read the ABI of the optimised
# library (scripts/abi-check.sh). Only replaces CMake's own default, never a
# value the user chose.
if(TUBEDEM_IS_TOP_LEVEL AND CMAKE_C_COMPILER_ID MATCHES "GNU|Clang"
   AND CMAKE_C_FLAGS_RELEASE STREQUAL "-O3 -DNDEBUG")
  set(CMAKE_C_FLAGS_RELEASE "-O2 -g -DNDEBUG" CACHE STRING
      "Flags used by the C compiler during Release builds (tubedem: -g for abidw)" FORCE)
endif()

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(TUBEDEM_IS_TOP_LEVEL)
  set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# Sanitizers apply to every target in this tree (library, tests, examples,
# bench, CLI), compile and link alike.
if(TUBEDEM_SANITIZE)
  set(_tubedem_san_flags -fsanitize=address,undefined -fno-omit-frame-pointer
                         -fno-sanitize-recover=all)
  add_compile_options(${_tubedem_san_flags})
  add_link_options(${_tubedem_san_flags})
endif()

# Fuzzing: coverage and sanitizers on every target, the harnesses linked
# with libFuzzer's main (fuzz/CMakeLists.txt).
if(TUBEDEM_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "tubedem: TUBEDEM_FUZZ needs Clang (libFuzzer): configure with CC=clang "
                        "(Debian: clang, libclang-rt-14-dev)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warning flags for tubedem's own targets (the library, and the in-tree tests,
# examples, bench and CLI call this too). Not exported: a user's project
# chooses its own warnings.
function(tubedem_target_warnings target)
  if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE
      -Wall -Wextra -Wpedantic -Wshadow -Wstrict-prototypes -Wmissing-prototypes)
    if(TUBEDEM_WERROR)
      target_compile_options(${target} PRIVATE -Werror)
    endif()
  elseif(MSVC)
    target_compile_options(${target} PRIVATE /W4)
    if(TUBEDEM_WERROR)
      target_compile_options(${target} PRIVATE /WX)
    endif()
  endif()
endfunction()

# ---------------------------------------------------------------------------
# The library
# ---------------------------------------------------------------------------
# Everything under src/ except src/cli/ (the command-line program).
file(GLOB_RECURSE _tubedem_all_sources CONFIGURE_DEPENDS
     "${CMAKE_CURRENT_SOURCE_DIR}/src/*.c")
set(TUBEDEM_LIB_SOURCES "")
foreach(_src IN LISTS _tubedem_all_sources)
  file(RELATIVE_PATH _rel "${CMAKE_CURRENT_SOURCE_DIR}/src" "${_src}")
  if(NOT _rel MATCHES "^cli/")
    list(APPEND TUBEDEM_LIB_SOURCES "${_src}")
  endif()
endforeach()
if(NOT TUBEDEM_LIB_SOURCES)
  message(FATAL_ERROR "tubedem: no library sources (src/**/*.c outside src/cli/)")
endif()

set(TUBEDEM_OPENMP_USED OFF)
if(TUBEDEM_OPENMP)
  find_package(OpenMP COMPONENTS C)
  if(OpenMP_C_FOUND)
    set(TUBEDEM_OPENMP_USED ON)
  endif()
endif()

if(UNIX)
  set(TUBEDEM_LIBM m)
else()
  set(TUBEDEM_LIBM "")
endif()

# SONAME: 0.MINOR while in 0.x, MAJOR from 1.0 on (see version.h).
if(PROJECT_VERSION_MAJOR EQUAL 0)
  set(TUBEDEM_SOVERSION "${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}")
else()
  set(TUBEDEM_SOVERSION "${PROJECT_VERSION_MAJOR}")
endif()

# The batched step kernels (src/simd/), written with GCC/Clang vector
# extensions: with those compilers on a 64-bit target, a 2-lane variant
# (SSE2 on x86-64), and on x86-64 an AVX2 and an AVX-512F one beside it,
# picked at run time by the CPU (src/simd/simd.c); elsewhere the scalar
# kernels only. Every variant must give the same bits, so nothing may fuse
# a * b + c into an FMA: -ffp-contract=off on the whole library (GCC's
# default in ISO C mode, not Clang's).
#
# The per-ISA units are src/simd/isa/*.c. Their tails (one batch for a
# count of items below the variant's lanes, simd/tail_lanes.inl) are
# generated here from the one template src/simd/isa/tail.c.in: variant,
# items, lanes, the variant below it, the ISA flag and its macro.
#
# In an optimised build the variants are compiled at -O3 (the rest of the
# library stays at -O2, and auto-vectorisation stays off everywhere): their
# loops over the three components of arrays of vectors are unrolled only
# there, and left as loops they keep those arrays on the stack (measured:
# twice the instructions per batch).
set(TUBEDEM_SIMD_VECTOR OFF)
set(TUBEDEM_BATCH_X86 OFF)
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang" AND CMAKE_SIZEOF_VOID_P EQUAL 8)
  set(TUBEDEM_SIMD_VECTOR ON)
  set(_tubedem_isa "${CMAKE_CURRENT_SOURCE_DIR}/src/simd/isa")
  set(_tubedem_avx2 "${_tubedem_isa}/avx2.c")
  set(_tubedem_avx512 "${_tubedem_isa}/avx512.c")
  foreach(_tail "avx2 3 4 w2 -mavx2 __AVX2__"
                "avx512 5 8 avx2 -mavx512f __AVX512F__"
                "avx512 6 8 avx2 -mavx512f __AVX512F__"
                "avx512 7 8 avx2 -mavx512f __AVX512F__")
    string(REPLACE " " ";" _tail "${_tail}")
    list(GET _tail 0 TD_TAIL_VARIANT)
    list(GET _tail 1 TD_TAIL_N)
    list(GET _tail 2 TD_TAIL_W)
    list(GET _tail 3 TD_TAIL_NARROWER)
    list(GET _tail 4 TD_TAIL_FLAG)
    list(GET _tail 5 TD_TAIL_ISA_MACRO)
    set(TD_TAIL_UNIT "${TD_TAIL_VARIANT}_t${TD_TAIL_N}")
    set(_unit "${CMAKE_CURRENT_BINARY_DIR}/src/simd/isa/${TD_TAIL_UNIT}.c")
    configure_file("${_tubedem_isa}/tail.c.in" "${_unit}" @ONLY)
    list(APPEND TUBEDEM_LIB_SOURCES "${_unit}")
    list(APPEND _tubedem_${TD_TAIL_VARIANT} "${_unit}")
  endforeach()
  set_property(SOURCE "${_tubedem_isa}/w2.c" ${_tubedem_avx2} ${_tubedem_avx512}
    APPEND PROPERTY COMPILE_OPTIONS
      "$<$<OR:$<CONFIG:Release>,$<CONFIG:RelWithDebInfo>>:-O3>")
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
    # the sources check __x86_64__ themselves (a multi-architecture or -m32
    # build compiles them to nothing)
    set(TUBEDEM_BATCH_X86 ON)
    set_property(SOURCE ${_tubedem_avx2} APPEND PROPERTY COMPILE_OPTIONS "-mavx2")
    set_property(SOURCE ${_tubedem_avx512} APPEND PROPERTY COMPILE_OPTIONS "-mavx512f")
  endif()
endif()

add_library(tubedem_shared SHARED ${TUBEDEM_LIB_SOURCES})
add_library(tubedem_static STATIC ${TUBEDEM_LIB_SOURCES})
add_library(tubedem::tubedem ALIAS tubedem_shared)
add_library(tubedem::tubedem_static ALIAS tubedem_static)

foreach(_t tubedem_shared tubedem_static)
  target_include_directories(${_t}
    PUBLIC
      "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>"
      "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>"
    PRIVATE
      "${CMAKE_CURRENT_SOURCE_DIR}/src")
  target_compile_definitions(${_t} PRIVATE TUBEDEM_BUILDING)
  if(TUBEDEM_SIMD_VECTOR)
    target_compile_definitions(${_t} PRIVATE TD_SIMD_VECTOR)
  endif()
  if(TUBEDEM_BATCH_X86)
    target_compile_definitions(${_t} PRIVATE TD_BATCH_X86)
  endif()
  set_target_properties(${_t} PROPERTIES
    OUTPUT_NAME tubedem
    C_STANDARD 11
    C_STANDARD_REQUIRED ON
    C_EXTENSIONS OFF
    C_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  tubedem_target_warnings(${_t})
  # The step calls the public kernels (host.h) in its hot loops; without this
  # every such call from inside the shared library goes through the PLT, in
  # case a program interposes the symbol, which no user of tubedem may do.
  # -fno-math-errno: tubedem never reads errno after a math function, and
  # with it GCC no longer follows each inline square root with a test and a
  # call to libm's sqrt, only to set errno for a negative argument. The
  # values are the same (the instruction is correctly rounded either way).
  if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${_t} PRIVATE -fno-semantic-interposition -ffp-contract=off -fno-math-errno)
  endif()
  # No auto-vectorisation in the library: the kernels write a body's or a
  # joint's fields one double at a time and read them back soon after, and
  # the vectoriser turns those reads into 16-byte loads that straddle two
  # 8-byte stores, which no x86 core forwards from the store buffer (a stall
  # of a dozen cycles each). Measured with bench/ on gcc 12: the bending
  # test's step 19% and the bulk pile's 15% faster without it. Results are
  # bit-identical either way (the vectoriser never reassociates without
  # -ffast-math).
  if(CMAKE_C_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${_t} PRIVATE -fno-tree-vectorize)
  elseif(CMAKE_C_COMPILER_ID MATCHES "Clang")
    target_compile_options(${_t} PRIVATE -fno-vectorize -fno-slp-vectorize)
  endif()
  if(TUBEDEM_OPENMP_USED)
    target_link_libraries(${_t} PRIVATE OpenMP::OpenMP_C)
  endif()
endforeach()

target_compile_definitions(tubedem_shared PUBLIC TUBEDEM_SHARED)
# Link-time optimisation, for the shared library only: the step crosses
# translation units at every stage (world -> tube kernels -> joint law ->
# section, world -> contact model -> law), and inlining across them made the
# bending test's step 5% faster on gcc 12 (bench/ab.sh), with the same bits
# (nothing reassociates: -ffp-contract=off is recorded per function and kept
# at link time). Not the static library: its archive would hold the
# compiler's intermediate code, which only the same compiler can link.
# Not under the sanitizers, nor in Debug.
if(TUBEDEM_LTO AND NOT TUBEDEM_SANITIZE)
  include(CheckIPOSupported)
  check_ipo_supported(RESULT _tubedem_ipo OUTPUT _tubedem_ipo_msg LANGUAGES C)
  if(_tubedem_ipo)
    set_target_properties(tubedem_shared PROPERTIES
      INTERPROCEDURAL_OPTIMIZATION_RELEASE ON
      INTERPROCEDURAL_OPTIMIZATION_RELWITHDEBINFO ON
      INTERPROCEDURAL_OPTIMIZATION_MINSIZEREL ON)
  else()
    message(STATUS "tubedem: no link-time optimisation (${_tubedem_ipo_msg})")
  endif()
endif()
set_target_properties(tubedem_shared PROPERTIES
  EXPORT_NAME tubedem
  VERSION "${PROJECT_VERSION}"
  SOVERSION "${TUBEDEM_SOVERSION}")
target_link_libraries(tubedem_shared PRIVATE ${TUBEDEM_LIBM})

# PIC so that a host can link the static library into its own shared object
# (a plug-in, a Python extension).
set_target_properties(tubedem_static PROPERTIES
  EXPORT_NAME tubedem_static
  POSITION_INDEPENDENT_CODE ON)
if(WIN32)
  # tubedem.lib is the shared library's import library there.
  set_target_properties(tubedem_static PROPERTIES OUTPUT_NAME tubedem_static)
endif()
target_link_libraries(tubedem_static PUBLIC ${TUBEDEM_LIBM})

# ---------------------------------------------------------------------------
# The command-line program (src/cli/*.c), if it exists and NLopt is there
# ---------------------------------------------------------------------------
set(_tubedem_cli_sources "")
if(TUBEDEM_BUILD_CLI AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/src/cli")
  file(GLOB _tubedem_cli_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/cli/*.c")
  # NLopt (Debian libnlopt-dev) for the calibration: the program links it,
  # the library never does. Without it the rest builds.
  find_package(PkgConfig QUIET)
  if(PkgConfig_FOUND)
    pkg_check_modules(NLOPT QUIET IMPORTED_TARGET nlopt)
  endif()
  if(_tubedem_cli_sources AND NOT NLOPT_FOUND)
    message(WARNING "tubedem: the program 'tubedem' is not built: it needs NLopt "
                    "(pkg-config module nlopt; Debian: libnlopt-dev), which was not found. "
                    "The library, examples, tests and benchmarks do not need it; "
                    "-DTUBEDEM_BUILD_CLI=OFF leaves the program out without this warning.")
    set(_tubedem_cli_sources "")
  endif()
endif()
if(_tubedem_cli_sources)
  add_executable(tubedem_cli ${_tubedem_cli_sources})
  set_target_properties(tubedem_cli PROPERTIES
    OUTPUT_NAME tubedem
    C_STANDARD 11
    C_STANDARD_REQUIRED ON
    C_EXTENSIONS OFF)
  target_link_libraries(tubedem_cli PRIVATE tubedem::tubedem ${TUBEDEM_LIBM})
  target_link_libraries(tubedem_cli PRIVATE PkgConfig::NLOPT)
  tubedem_target_warnings(tubedem_cli)
  # The installed program finds the installed library wherever the prefix is.
  file(RELATIVE_PATH _tubedem_bin_to_lib
       "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_FULL_LIBDIR}")
  if(APPLE)
    set_target_properties(tubedem_cli PROPERTIES INSTALL_RPATH "@loader_path/${_tubedem_bin_to_lib}")
  elseif(UNIX)
    set_target_properties(tubedem_cli PROPERTIES INSTALL_RPATH "$ORIGIN/${_tubedem_bin_to_lib}")
  endif()
  install(TARGETS tubedem_cli RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")

  # The man page tubedem(1), generated from the program's --help (help2man,
  # Debian's help2man; each subcommand's --help is a section of the page,
  # cmake/tubedem-man.cmake), installed into man1. Skipped without help2man.
  find_program(TUBEDEM_HELP2MAN help2man)
  if(TUBEDEM_HELP2MAN AND NOT CMAKE_CROSSCOMPILING)
    set(_tubedem_man "${CMAKE_CURRENT_BINARY_DIR}/tubedem.1")
    add_custom_command(
      OUTPUT "${_tubedem_man}"
      COMMAND "${CMAKE_COMMAND}" -DPROGRAM=$<TARGET_FILE:tubedem_cli>
              -DOUT=${CMAKE_CURRENT_BINARY_DIR}/tubedem.h2m
              -P "${CMAKE_CURRENT_SOURCE_DIR}/cmake/tubedem-man.cmake"
      COMMAND "${TUBEDEM_HELP2MAN}" --no-info --section=1 --source=tubedem
              "--name=discrete element simulation of bendable tubes"
              --include=${CMAKE_CURRENT_BINARY_DIR}/tubedem.h2m
              --output=${_tubedem_man} $<TARGET_FILE:tubedem_cli>
      DEPENDS tubedem_cli "${CMAKE_CURRENT_SOURCE_DIR}/cmake/tubedem-man.cmake"
      COMMENT "tubedem: the man page tubedem.1 from the program's --help"
      VERBATIM)
    add_custom_target(tubedem_man ALL DEPENDS "${_tubedem_man}")
    install(FILES "${_tubedem_man}" DESTINATION "${CMAKE_INSTALL_MANDIR}/man1")
  else()
    message(STATUS "tubedem: no man page (help2man not found; Debian: help2man)")
  endif()
endif()

# ---------------------------------------------------------------------------
# Install: headers, libraries, CMake package, pkg-config file
# ---------------------------------------------------------------------------
set(TUBEDEM_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/tubedem")

install(DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/include/tubedem"
        DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}"
        FILES_MATCHING PATTERN "*.h")

install(TARGETS tubedem_shared tubedem_static
  EXPORT tubedemTargets
  RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}"
  LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}"
  ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}")

install(EXPORT tubedemTargets
  NAMESPACE tubedem::
  FILE tubedemTargets.cmake
  DESTINATION "${TUBEDEM_CMAKE_DIR}")

configure_package_config_file(
  "${CMAKE_CURRENT_SOURCE_DIR}/cmake/tubedemConfig.cmake.in"
  "${CMAKE_CURRENT_BINARY_DIR}/tubedemConfig.cmake"
  INSTALL_DESTINATION "${TUBEDEM_CMAKE_DIR}")
write_basic_package_version_file(
  "${CMAKE_CURRENT_BINARY_DIR}/tubedemConfigVersion.cmake"
  VERSION "${PROJECT_VERSION}"
  COMPATIBILITY SameMinorVersion)
install(FILES
  "${CMAKE_CURRENT_BINARY_DIR}/tubedemConfig.cmake"
  "${CMAKE_CURRENT_BINARY_DIR}/tubedemConfigVersion.cmake"
  DESTINATION "${TUBEDEM_CMAKE_DIR}")

# tubedem.pc is relocatable: its prefix is found from the .pc file's own
# location, so `cmake --install --prefix DIR` gives a correct file in DIR.
if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}")
  set(TUBEDEM_PC_PREFIX "${CMAKE_INSTALL_PREFIX}")
  set(TUBEDEM_PC_LIBDIR "${CMAKE_INSTALL_LIBDIR}")
else()
  file(RELATIVE_PATH _tubedem_pc_up
       "${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "${CMAKE_INSTALL_PREFIX}")
  string(REGEX REPLACE "/$" "" _tubedem_pc_up "${_tubedem_pc_up}")
  set(TUBEDEM_PC_PREFIX "\${pcfiledir}/${_tubedem_pc_up}")
  set(TUBEDEM_PC_LIBDIR "\${prefix}/${CMAKE_INSTALL_LIBDIR}")
endif()
if(IS_ABSOLUTE "${CMAKE_INSTALL_INCLUDEDIR}")
  set(TUBEDEM_PC_INCLUDEDIR "${CMAKE_INSTALL_INCLUDEDIR}")
else()
  set(TUBEDEM_PC_INCLUDEDIR "\${prefix}/${CMAKE_INSTALL_INCLUDEDIR}")
endif()
# Static linking (pkg-config --static) also needs the OpenMP runtime.
set(TUBEDEM_PC_LIBS_PRIVATE "-lm")
if(TUBEDEM_OPENMP_USED AND CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  string(REPLACE ";" " " _tubedem_omp_flags "${OpenMP_C_FLAGS}")
  set(TUBEDEM_PC_LIBS_PRIVATE "${TUBEDEM_PC_LIBS_PRIVATE} ${_tubedem_omp_flags}")
endif()
configure_file("${CMAKE_CURRENT_SOURCE_DIR}/tubedem.pc.in"
               "${CMAKE_CURRENT_BINARY_DIR}/tubedem.pc" @ONLY)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/tubedem.pc"
        DESTINATION "${CMAKE_INSTALL_LIBDIR}/pkgconfig")

# ---------------------------------------------------------------------------
# Tests, examples, benchmarks
# ---------------------------------------------------------------------------
if(TUBEDEM_BUILD_TESTS AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/tests/CMakeLists.txt")
  find_package(PkgConfig QUIET)
  if(PkgConfig_FOUND)
    pkg_check_modules(CMOCKA QUIET IMPORTED_TARGET cmocka)
  endif()
  if(NOT CMOCKA_FOUND)
    message(FATAL_ERROR "tubedem: TUBEDEM_BUILD_TESTS is ON but cmocka was not found (pkg-config "
                        "module cmocka; Debian: libcmocka-dev). Install it, or configure with "
                        "-DTUBEDEM_BUILD_TESTS=OFF to build without the tests.")
  endif()
  enable_testing()
  add_subdirectory(tests)
endif()

if((TUBEDEM_FUZZ OR TUBEDEM_BUILD_TESTS) AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt")
  add_subdirectory(fuzz)
endif()

if(TUBEDEM_INSTALL_PYTHON)
  add_subdirectory(python)
endif()

if(TUBEDEM_BUILD_EXAMPLES AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/examples/CMakeLists.txt")
  add_subdirectory(examples)
endif()

if(TUBEDEM_BUILD_BENCH AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt")
  add_subdirectory(bench)
endif()

if(TUBEDEM_IS_TOP_LEVEL)
  message(STATUS "tubedem ${PROJECT_VERSION} (SONAME libtubedem.so.${TUBEDEM_SOVERSION}), "
                 "build type '${CMAKE_BUILD_TYPE}', OpenMP ${TUBEDEM_OPENMP_USED}, "
                 "sanitizers ${TUBEDEM_SANITIZE}, -Werror ${TUBEDEM_WERROR}")
  set(_tubedem_parts "library")
  if(TARGET tubedem_cli)
    list(APPEND _tubedem_parts "program")
  endif()
  foreach(_part TESTS EXAMPLES BENCH)
    if(TUBEDEM_BUILD_${_part})
      string(TOLOWER "${_part}" _lower)
      list(APPEND _tubedem_parts "${_lower}")
    endif()
  endforeach()
  string(REPLACE ";" ", " _tubedem_parts "${_tubedem_parts}")
  message(STATUS "tubedem: building ${_tubedem_parts}")
endif()
