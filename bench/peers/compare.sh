#!/usr/bin/env bash
# tubedem against Yade on the same bulk scene, side by side, in one
# invocation: the same tubes (bench/peers/yade_bulk.py repeats tubedem's
# generator), the same deposition (--settle-steps steps from the placed
# layers), then the time per step of --steps steps, median of --blocks, on
# one thread each; prints both and the ratio.
#
#   bash bench/peers/compare.sh [--install] [--n N] [--settle-steps K] [--steps S]
#                               [--blocks B] [--build DIR]
#
# --install installs Debian's yade package (apt-get, as root or through
# sudo) when it is missing. Without it, or when the install fails (no
# archive, no root), the script says so, prints the tubedem figure alone and
# exits 0: the comparison is optional, the figure is not.
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
install=0 n=1000 settle=2000 steps=200 blocks=5 build="$root/build/release"
while [ $# -gt 0 ]; do
  case "$1" in
    --install) install=1 ;;
    --n) n="$2"; shift ;;
    --settle-steps) settle="$2"; shift ;;
    --steps) steps="$2"; shift ;;
    --blocks) blocks="$2"; shift ;;
    --build) build="$2"; shift ;;
    *) echo "usage: $0 [--install] [--n N] [--settle-steps K] [--steps S] [--blocks B] [--build DIR]" >&2; exit 2 ;;
  esac
  shift
done
bench="$build/bench/bulk_speed"
[ -x "$bench" ] || { echo "compare.sh: $bench not built (cmake --build $build)" >&2; exit 1; }

yade_bin=""
for c in yade yade-2023.02a yadedaily; do
  if command -v "$c" >/dev/null 2>&1; then yade_bin="$c"; break; fi
done
if [ -z "$yade_bin" ] && [ "$install" = 1 ]; then
  echo "compare.sh: installing yade (Debian package; this can take minutes)" >&2
  as_root=()
  [ "$(id -u)" -eq 0 ] || as_root=(sudo)
  if "${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends yade >/tmp/compare-yade-install.log 2>&1 ||
     { "${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -q >>/tmp/compare-yade-install.log 2>&1 &&
       "${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends yade >>/tmp/compare-yade-install.log 2>&1; }; then
    command -v yade >/dev/null 2>&1 && yade_bin=yade
  else
    echo "compare.sh: installing yade failed (see /tmp/compare-yade-install.log)" >&2
  fi
fi

echo "# compare.sh: N = $n, $settle deposition steps, median of $blocks x $steps steps, one thread each"
echo "# machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //'), load $(cut -d' ' -f1 /proc/loadavg)"
# tubedem: settle steps as simulated time at its own dt is not the same
# count of steps; both codes get the same simulated deposition time instead
td_out="$("$bench" --n "$n" --threads 1 --runs "$blocks" --steps "$steps" \
          --deposit "$(awk -v k="$settle" 'BEGIN { printf "%.6g", k * 5e-6 }')" 2>/dev/null)" ||
  { echo "compare.sh: tubedem run failed" >&2; exit 1; }
echo "$td_out" | grep -E '^(dt|ms_per_step_threads_1|contacts|pairs),'
td_ms="$(echo "$td_out" | sed -n 's/^ms_per_step_threads_1,\([^,]*\),.*/\1/p')"
td_dt="$(echo "$td_out" | sed -n 's/^dt,\([^,]*\),.*/\1/p')"

if [ -z "$yade_bin" ]; then
  echo "# yade is not installed (run with --install): no comparison"
  exit 0
fi
y_out="$(BULK_N="$n" BULK_SETTLE_STEPS="$settle" BULK_STEPS="$steps" BULK_BLOCKS="$blocks" \
         OMP_NUM_THREADS=1 "$yade_bin" -n -j 1 -x "$root/bench/peers/yade_bulk.py" 2>/tmp/compare-yade.log)"
echo "$y_out" | grep -E '^yade_'
y_ms="$(echo "$y_out" | sed -n 's/^yade_ms_per_step,\([^,]*\),.*/\1/p')"
y_dt="$(echo "$y_out" | sed -n 's/^yade_dt,\([^,]*\),.*/\1/p')"
if [ -z "$y_ms" ]; then
  echo "# yade run failed (see /tmp/compare-yade.log)"
  exit 0
fi
awk -v t="$td_ms" -v y="$y_ms" -v td="$td_dt" -v yd="$y_dt" 'BEGIN {
  printf "ratio_yade_over_tubedem_ms_per_step,%.3f,\n", y / t
  printf "ratio_tubedem_over_yade_sim_s_per_wall_s,%.3f,(dt %g vs %g)\n", (td / t) / (yd / y), td, yd }'
