#!/usr/bin/env bash
# Fuzz the library's readers with libFuzzer (fuzz/fuzz_*.c): build them with
# Clang, ASan and UBSan in build/fuzz, replay the regression inputs, then run
# each harness for FUZZ_SECONDS from its committed corpus (fuzz/corpus/NAME,
# copied: the committed one is not changed) with its dictionary. Fails on any
# finding: the input is kept in build/fuzz/findings/ and named in the output;
# add it to fuzz/regressions/NAME/ once the bug is fixed.
#
#   bash scripts/fuzz.sh [NAME...]        (default: every harness)
#
# Environment: FUZZ_SECONDS (per harness, default 60), JOBS (default 2),
# CC (default clang).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
FUZZ_SECONDS="${FUZZ_SECONDS:-60}"
JOBS="${JOBS:-2}"
build="build/fuzz"

command -v "${CC:-clang}" >/dev/null ||
  { echo "fuzz.sh: ${CC:-clang} not found (Debian: clang, libclang-rt-14-dev)" >&2; exit 1; }
CC="${CC:-clang}" cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTUBEDEM_FUZZ=ON \
  -DTUBEDEM_BUILD_TESTS=OFF -DTUBEDEM_BUILD_EXAMPLES=OFF -DTUBEDEM_BUILD_BENCH=OFF \
  -DTUBEDEM_BUILD_CLI=OFF -DTUBEDEM_LTO=OFF -DTUBEDEM_OPENMP=OFF -DTUBEDEM_WERROR=ON >/dev/null
cmake --build "$build" -j "$JOBS" >/dev/null

if [ "$#" -gt 0 ]; then
  names=("$@")
else
  names=()
  for f in fuzz/fuzz_*.c; do
    n="$(basename "$f" .c)"
    names+=("${n#fuzz_}")
  done
fi

work="$(mktemp -d "${TMPDIR:-/tmp}/tubedem-fuzz.XXXXXX")"
trap 'rm -rf "$work"' EXIT
# the writers sync every file: on a tmpfs that costs nothing
scratch="$work"
[ -d /dev/shm ] && [ -w /dev/shm ] && scratch="$(mktemp -d /dev/shm/tubedem-fuzz.XXXXXX)"
trap 'rm -rf "$work" "$scratch"' EXIT
export TUBEDEM_FUZZ_DIR="$scratch"
mkdir -p "$build/findings"

failed=0
for n in "${names[@]}"; do
  exe="$build/fuzz/fuzz_$n"
  [ -x "$exe" ] || { echo "fuzz.sh: no harness $exe" >&2; exit 1; }
  corpus="$work/corpus-$n"
  mkdir -p "$corpus"
  cp -r "fuzz/corpus/$n/." "$corpus/" 2>/dev/null || true
  if [ "$n" = checkpoint ]; then
    # a fresh seed from the harness's own world, in the state format of now
    TUBEDEM_FUZZ_SEED_OUT="$corpus/fresh.tdck" "$exe" >/dev/null 2>&1
    printf '\001' | cat - "$corpus/fresh.tdck" >"$corpus/fresh-raw.tdck"
    printf '\000' | cat - "$corpus/fresh.tdck" >"$corpus/fresh-fixed.tdck"
    rm -f "$corpus/fresh.tdck"
  fi
  regressions=(fuzz/regressions/"$n"/*)
  if [ -e "${regressions[0]}" ]; then
    echo "-- fuzz_$n: ${#regressions[@]} regression inputs"
    "$exe" "${regressions[@]}" >"$work/$n-regressions.log" 2>&1 ||
      { tail -n 30 "$work/$n-regressions.log"; echo "fuzz.sh: fuzz_$n fails on a regression input" >&2; failed=1; continue; }
  fi
  echo "-- fuzz_$n: ${FUZZ_SECONDS} s from $(find "$corpus" -type f | wc -l) seeds"
  if ! "$exe" -max_total_time="$FUZZ_SECONDS" -timeout=10 -rss_limit_mb=2048 \
      -dict="fuzz/$n.dict" -print_final_stats=1 -artifact_prefix="$build/findings/$n-" \
      "$corpus" >"$work/$n.log" 2>&1; then
    tail -n 40 "$work/$n.log"
    echo "fuzz.sh: fuzz_$n failed (a finding is kept in $build/findings/)" >&2
    failed=1
    continue
  fi
  grep -E '^stat::number_of_executed_units|^stat::peak_rss_mb' "$work/$n.log" | tr '\n' ' '
  echo "corpus $(find "$corpus" -type f | wc -l) inputs"
done
[ "$failed" -eq 0 ] || exit 1
echo "fuzz.sh: ${#names[@]} harnesses, ${FUZZ_SECONDS} s each, no finding"
