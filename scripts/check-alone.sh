#!/usr/bin/env bash
# The library builds and installs with only a C compiler and CMake:
#
#  1. configured at top level with pkg-config hidden (so neither NLopt nor
#     cmocka can be found) and the tests off: the program is skipped with a
#     warning that names NLopt, the library and the examples build, and the
#     install holds the libraries, headers, pkg-config file and CMake
#     package but no program;
#  2. pulled into a host project with add_subdirectory: nothing but the
#     library is configured (the program, tests, examples and benchmarks
#     are off), and a host program links tubedem::tubedem and runs.
#
#   bash scripts/check-alone.sh [TMPDIR]
#
# Run by scripts/test.sh. Environment: JOBS (default 2).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
JOBS="${JOBS:-2}"
work="$(mktemp -d "${1:-${TMPDIR:-/tmp}}/tubedem-alone.XXXXXX")"
trap 'rm -rf "$work"' EXIT
fail() { echo "check-alone: $*" >&2; exit 1; }

# 1. top level, nothing but a compiler and CMake
cmake -S "$root" -B "$work/build" -DCMAKE_BUILD_TYPE=Debug -DTUBEDEM_WERROR=ON \
  -DTUBEDEM_BUILD_TESTS=OFF -DTUBEDEM_BUILD_BENCH=OFF -DTUBEDEM_LTO=OFF \
  -DCMAKE_DISABLE_FIND_PACKAGE_PkgConfig=ON >"$work/configure.log" 2>&1 ||
  { cat "$work/configure.log"; fail "configure without pkg-config failed"; }
grep -q "the program 'tubedem' is not built: it needs NLopt" "$work/configure.log" ||
  { cat "$work/configure.log"; fail "no warning saying the program needs NLopt"; }
grep -q "tubedem: building library, examples" "$work/configure.log" ||
  fail "expected to build the library and the examples only"
cmake --build "$work/build" -j "$JOBS" >"$work/build.log" 2>&1 ||
  { tail -n 40 "$work/build.log"; fail "the build without NLopt and cmocka failed"; }
[ -x "$work/build/examples/three_point_bend" ] || fail "the examples were not built"
[ ! -e "$work/build/tubedem" ] || fail "the program was built without NLopt"
cmake --install "$work/build" --prefix "$work/prefix" >/dev/null
for f in include/tubedem/tubedem.h include/tubedem/file.h; do
  [ -f "$work/prefix/$f" ] || fail "not installed: $f"
done
ls "$work"/prefix/lib*/libtubedem.so.* >/dev/null 2>&1 || fail "libtubedem.so not installed"
ls "$work"/prefix/lib*/libtubedem.a >/dev/null 2>&1 || fail "libtubedem.a not installed"
ls "$work"/prefix/lib*/pkgconfig/tubedem.pc >/dev/null 2>&1 || fail "tubedem.pc not installed"
ls "$work"/prefix/lib*/cmake/tubedem/tubedemConfig.cmake >/dev/null 2>&1 ||
  fail "tubedemConfig.cmake not installed"
[ ! -e "$work/prefix/bin/tubedem" ] || fail "a program was installed"
echo "check-alone: library and examples built and installed without NLopt, cmocka, pkg-config"

# 2. a subproject
mkdir -p "$work/host"
cat >"$work/host/CMakeLists.txt" <<EOF
cmake_minimum_required(VERSION 3.16)
project(host LANGUAGES C)
add_subdirectory("$root" tubedem)
add_executable(host host.c)
target_link_libraries(host PRIVATE tubedem::tubedem)
foreach(t tubedem_cli example_three_point_bend bench_bend_speed test_world)
  if(TARGET \${t})
    message(FATAL_ERROR "target \${t} exists in a subproject build")
  endif()
endforeach()
EOF
cat >"$work/host/host.c" <<'EOF'
#include <stdio.h>
#include <string.h>
#include <tubedem/tubedem.h>
int main(void)
{
  return strcmp(tubedem_version(), TUBEDEM_VERSION_STRING) != 0;
}
EOF
cmake -S "$work/host" -B "$work/host-build" -DCMAKE_BUILD_TYPE=Debug -DTUBEDEM_LTO=OFF \
  >"$work/host-configure.log" 2>&1 ||
  { cat "$work/host-configure.log"; fail "configuring a host project with add_subdirectory failed"; }
grep -q "not built: it needs NLopt" "$work/host-configure.log" &&
  fail "a subproject looked for NLopt (TUBEDEM_BUILD_CLI should be off there)"
cmake --build "$work/host-build" -j "$JOBS" --target host >"$work/host-build.log" 2>&1 ||
  { tail -n 40 "$work/host-build.log"; fail "the host project did not build"; }
"$work/host-build/host" || fail "the host program failed"
echo "check-alone: a host project with add_subdirectory builds the library only and links it"
