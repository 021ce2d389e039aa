#!/usr/bin/env bash
# tubedem's whole test sequence (what CI runs):
#
#   bash scripts/test.sh
#
#  1. scripts/deps.sh (installs missing Debian packages)
#     scripts/check-layers.py (no include points to a higher layer of src/)
#  2. build/release: Release (-O2 -g), -Werror; ctest, all labels
#  3. build/asan: Debug, ASan + UBSan, -Werror, no bench; ctest without the
#     "long" label (the long physics tests run in the optimised build only)
#  4. scripts/abi-check.sh build/release (exports + abidiff vs abi/)
#  5. install build/release into a temporary prefix; build examples/ against
#     it with find_package and with pkg-config; run the programs listed in
#     examples/smoke.txt from both builds
#     the Python package: as CMake installed it into the prefix (it finds
#     the prefix's library and program by itself), and `pip install` of
#     python/ into a virtual environment, offline
#  6. scripts/check-alone.sh: the library and examples built and installed
#     without NLopt, cmocka or pkg-config, and as a subproject
#  7. scripts/fuzz.sh: the libFuzzer harnesses of fuzz/ (Clang, ASan, UBSan),
#     FUZZ_SECONDS each; any finding fails
#
# Environment: JOBS (build jobs, default 2), CTEST_JOBS (tests run at once,
# default 1), ASAN_BUILD_TYPE (default Debug), FUZZ_SECONDS (per harness,
# default 60; 0 skips the fuzzing), KEEP_TMP=1 keeps the temporary prefix and
# example builds.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

JOBS="${JOBS:-2}"
CTEST_JOBS="${CTEST_JOBS:-1}"
ASAN_BUILD_TYPE="${ASAN_BUILD_TYPE:-Debug}"

tmp="$(mktemp -d "${TMPDIR:-/tmp}/tubedem-test.XXXXXX")"
stage="start"
on_exit() {
  local rc=$?
  if [ "${KEEP_TMP:-0}" = 1 ]; then
    echo "test.sh: kept $tmp"
  else
    rm -rf "$tmp"
  fi
  if [ "$rc" -ne 0 ]; then
    echo
    echo "test.sh: FAILED in stage '$stage' (exit status $rc)"
  fi
  exit "$rc"
}
trap on_exit EXIT

banner() {
  stage="$1"
  echo
  echo "==== $1 ===="
}

# "N% tests passed, M tests failed out of T" from a ctest log ("" if none).
ctest_summary() { grep -E '^[0-9]+% tests passed' "$1" | tail -n 1 || true; }
ctest_total() { ctest_summary "$1" | sed -nE 's/.* out of ([0-9]+).*/\1/p'; }

banner "dependencies"
bash scripts/deps.sh

banner "layer check (scripts/check-layers.py)"
python3 scripts/check-layers.py

banner "release build (build/release)"
cmake -S . -B build/release -DCMAKE_BUILD_TYPE=Release -DTUBEDEM_WERROR=ON \
  -DTUBEDEM_INSTALL_PYTHON=ON
cmake --build build/release -j "$JOBS"

banner "release tests (all labels)"
(cd build/release && ctest --output-on-failure --no-tests=error -j "$CTEST_JOBS") 2>&1 |
  tee "$tmp/ctest-release.log"

banner "sanitizer build (build/asan)"
cmake -S . -B build/asan -DCMAKE_BUILD_TYPE="$ASAN_BUILD_TYPE" -DTUBEDEM_SANITIZE=ON \
  -DTUBEDEM_WERROR=ON -DTUBEDEM_BUILD_BENCH=OFF
cmake --build build/asan -j "$JOBS"

banner "sanitizer tests (without label long)"
(cd build/asan &&
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --output-on-failure -LE '^long$' -j "$CTEST_JOBS") 2>&1 |
  tee "$tmp/ctest-asan.log"

banner "ABI check"
bash scripts/abi-check.sh build/release

banner "install into a temporary prefix"
prefix="$tmp/prefix"
cmake --install build/release --prefix "$prefix"
pcfile="$(find "$prefix" -name tubedem.pc -path '*/pkgconfig/*' | head -n 1)"
[ -n "$pcfile" ] || { echo "test.sh: tubedem.pc not installed" >&2; exit 1; }
pcdir="$(dirname "$pcfile")"
libdir="$(dirname "$pcdir")"
[ -f "$libdir/cmake/tubedem/tubedemConfig.cmake" ] ||
  { echo "test.sh: tubedemConfig.cmake not installed in $libdir/cmake/tubedem" >&2; exit 1; }

banner "examples against the installed package: find_package"
cmake -S examples -B "$tmp/ex-cmake" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release
found_dir="$(sed -n 's/^tubedem_DIR:PATH=//p' "$tmp/ex-cmake/CMakeCache.txt")"
case "$found_dir" in
  "$prefix"/*) ;;
  *) echo "test.sh: find_package found tubedem in '$found_dir', not in $prefix" >&2; exit 1 ;;
esac
cmake --build "$tmp/ex-cmake" -j "$JOBS"

banner "examples against the installed package: pkg-config"
PKG_CONFIG_PATH="$pcdir" make --no-print-directory -f examples/Makefile.pkgconfig \
  OUT="$tmp/ex-pc" -j "$JOBS"

banner "example smoke runs (examples/smoke.txt)"
smoke_ok=0
if [ -f examples/smoke.txt ]; then
  lineno=0
  while IFS= read -r line || [ -n "$line" ]; do
    lineno=$((lineno + 1))
    line="${line%$'\r'}"
    case "$line" in '' | '#'*) continue ;; esac
    read -r -a argv <<<"$line"
    [ "${#argv[@]}" -gt 0 ] || continue
    for i in "${!argv[@]}"; do
      argv[i]="${argv[i]//\$\{TUBEDEM_SOURCE_DIR\}/$root}"
    done
    prog="${argv[0]}"
    for kind in ex-cmake ex-pc; do
      exe="$tmp/$kind/$prog"
      if [ ! -x "$exe" ]; then
        echo "test.sh: examples/smoke.txt:$lineno: $prog was not built in $kind" >&2
        exit 1
      fi
      run_dir="$tmp/run-$kind-$lineno"
      mkdir -p "$run_dir"
      echo "-- [$kind] ${argv[*]}"
      if ! (cd "$run_dir" &&
            LD_LIBRARY_PATH="$libdir${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" \
            TUBEDEM_SOURCE_DIR="$root" \
            timeout 900 "$exe" "${argv[@]:1}" </dev/null); then
        echo "test.sh: examples/smoke.txt:$lineno: '${argv[*]}' ($kind build) failed" >&2
        exit 1
      fi
      smoke_ok=$((smoke_ok + 1))
    done
  done <examples/smoke.txt
else
  echo "(no examples/smoke.txt: nothing to run)"
fi

banner "the Python package as CMake installed it"
sitedir="$(sed -n 's/^TUBEDEM_PYTHON_SITEDIR:[A-Z]*=//p' build/release/CMakeCache.txt)"
case "$sitedir" in /*) ;; *) sitedir="$prefix/$sitedir" ;; esac
py=/usr/bin/python3
[ -x "$py" ] || py="$(command -v python3)"
# no TUBEDEM_LIBRARY, no LD_LIBRARY_PATH: the package finds the prefix's library and program
(cd "$tmp" && env -u TUBEDEM_LIBRARY -u TUBEDEM_PROGRAM -u LD_LIBRARY_PATH \
  PYTHONPATH="$sitedir" PYTHONDONTWRITEBYTECODE=1 "$py" - "$prefix" <<'PY'
import os, sys, tubedem
prefix = os.path.realpath(sys.argv[1])
for what, path in (("library", tubedem.LIBRARY_PATH), ("program", tubedem.program_path()),
                   ("package", tubedem.__file__)):
    assert os.path.realpath(path).startswith(prefix + os.sep), "%s %s not in %s" % (what, path, prefix)
r = tubedem.bend(table2=0, max_travel=2e-3, accelerated=True)
assert 50 < r.result["peak_force"] < 70, r
print("installed package: %s, %s; 2 mm bend %.2f N" % (tubedem.LIBRARY_PATH, tubedem.program_path(),
                                                       r.result["peak_force"]))
PY
)
(cd "$tmp" && env -u TUBEDEM_LIBRARY LD_LIBRARY_PATH= PYTHONPATH="$sitedir" MPLBACKEND=Agg \
  PYTHONDONTWRITEBYTECODE=1 "$py" "$root/python/examples/bend_plot.py" --travel 3 -o "$tmp/bend.png")
[ -s "$tmp/bend.png" ] || { echo "test.sh: bend_plot.py wrote no PNG" >&2; exit 1; }

banner "the Python package by pip (offline, in a virtual environment)"
mkdir -p "$tmp/pysrc"
cp -r python include "$tmp/pysrc/"
"$py" -m venv --system-site-packages "$tmp/venv"
"$tmp/venv/bin/pip" install -q --no-build-isolation --no-index "$tmp/pysrc/python"
(cd "$tmp" && TUBEDEM_LIBRARY="$libdir" PYTHONDONTWRITEBYTECODE=1 "$tmp/venv/bin/python" -c '
import tubedem, tubedem._ffi as f
assert f.CDEF_SOURCE.endswith("_cdef.h"), f.CDEF_SOURCE
print("pip package:", tubedem.__file__, tubedem.__version__, tubedem.LIBRARY_PATH)')

banner "library alone (no NLopt, no cmocka) and as a subproject"
JOBS="$JOBS" bash scripts/check-alone.sh "$tmp"

FUZZ_SECONDS="${FUZZ_SECONDS:-60}"
fuzz_line="skipped (FUZZ_SECONDS=0)"
if [ "$FUZZ_SECONDS" != 0 ]; then
  banner "fuzzing (${FUZZ_SECONDS} s a harness)"
  FUZZ_SECONDS="$FUZZ_SECONDS" JOBS="$JOBS" TMPDIR="$tmp" bash scripts/fuzz.sh
  fuzz_line="$(ls fuzz/fuzz_*.c | wc -l) harnesses, ${FUZZ_SECONDS} s each, no finding"
fi

stage="summary"
rel_total="$(ctest_total "$tmp/ctest-release.log")"
asan_total="$(ctest_total "$tmp/ctest-asan.log")"
passed=$(( ${rel_total:-0} + ${asan_total:-0} + smoke_ok ))
echo
echo "==== summary ===="
echo "release ctest: $(ctest_summary "$tmp/ctest-release.log")"
echo "asan ctest:    $(ctest_summary "$tmp/ctest-asan.log")"
echo "layer check:   OK"
echo "ABI check:     OK"
echo "examples:      built with find_package and pkg-config; $smoke_ok smoke runs OK"
echo "alone:         library without NLopt/cmocka, and as a subproject: OK"
echo "fuzzing:       $fuzz_line"
echo "test.sh: $passed passed, 0 failed"
