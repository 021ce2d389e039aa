#!/bin/bash
# fit_speed.sh: wall time of `tubedem fit` and `tubedem diagnose` on a
# four-test file (two spans, two rates, loading and unloading, about 1300
# samples in all) made by `tubedem generate` with a fixed seed, or on the
# measurement file FILE names (e.g. tests/data/real/maize-1267.csv).
#
#   [FILE=data.csv] bench/fit_speed.sh [BUILD_DIR] [RUNS] [DIAGNOSE_RUNS]
#                                  (defaults: build/release, 3, RUNS)
#
# Prints CSV "name,value,unit": the median over the runs of each, with the
# machine's name and core count first. Uses both cores (TUBEDEM_JOBS unset:
# one worker process per online CPU).
set -euo pipefail
BUILD=${1:-build/release}
RUNS=${2:-3}
DRUNS=${3:-$RUNS}
T="$BUILD/tubedem"
[ -x "$T" ] || { echo "fit_speed: no $T (build first)" >&2; exit 2; }
D=$(mktemp -d)
trap 'rm -rf "$D"' EXIT
if [ -n "${FILE:-}" ]; then
  [ -r "$FILE" ] || { echo "fit_speed: FILE=$FILE: not a readable file" >&2; exit 2; }
  cp "$FILE" "$D/four.csv"
else
  "$T" generate --cause seating --seed 7 --quiet -o "$D/four.csv"
fi
n=$(grep -vc '^#' "$D/four.csv")
echo "# fit_speed ${FILE:-generated seating seed 7}, tubedem $("$T" --version | cut -d' ' -f2), host $(hostname), $(nproc) cores, $((n - 1)) samples, median of $RUNS runs"
echo "name,value,unit"
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
fit=(); diag=()
for i in $(seq "$RUNS"); do
  s=$(date +%s.%N); "$T" fit "$D/four.csv" --quiet -o "$D/f.model" > /dev/null; e=$(date +%s.%N)
  fit+=("$(echo "$e - $s" | bc)")
done
for i in $(seq "$DRUNS"); do
  s=$(date +%s.%N); "$T" diagnose "$D/four.csv" --quiet -o "$D/d.model" > /dev/null; e=$(date +%s.%N)
  diag+=("$(echo "$e - $s" | bc)")
done
echo "fit_wall,$(printf '%s\n' "${fit[@]}" | median),s"
[ "$DRUNS" -gt 0 ] && echo "diagnose_wall,$(printf '%s\n' "${diag[@]}" | median),s"
echo "load_average,$(cut -d' ' -f1 /proc/loadavg),"
