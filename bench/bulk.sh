#!/usr/bin/env bash
# The bulk scene's speed figures (docs/bulk.md), with the machine named:
#
#   bash bench/bulk.sh [--build DIR] [--states DIR] [--runs R] [--no-10k]
#
#  1. the settled 1000-tube pile: ms per step on 1 and 2 threads (median of
#     R runs of 500 steps from the same settled state), the speedup, and
#     simulated seconds per wall second at the stable dt on 2 threads;
#  2. scaling of the settled piles (the issue's scene at both sizes): N = 1000
#     and N = 10000 settled, timed run after run in one process (bulk_speed
#     --vs) so that a slow spell of the machine hits both sizes alike; per
#     thread count the median of the runs' ratios and the ratio of the
#     fastest runs (the two sizes in the machine's quiet spells);
#  3. scaling: N = 1000 and N = 10000 after the same 0.05 s of deposition
#     (lower layers landed, upper ones falling: the same stage of the same
#     scene at both sizes), timed run after run as in 2, ms per step on 1
#     and 2 threads, and the ratio;
#     also ten 1000-tube worlds stepped in turn (bulk_speed --cold 10: each
#     step's data comes from memory, as all of a 10000-tube world's does),
#     and the 10000-tube step over ten of those, the ratio the step's
#     arrangement can still change (docs/bulk.md).
# Settled and deposited states are kept as checkpoints in --states (default
# build/bench-states), so a second invocation only times. Settling 1000
# tubes takes about 10^5 steps (2 minutes here), settling 10000 tubes about
# 8 10^4 steps of 10^4 tubes (11 minutes on 2 threads here), depositing them
# 1.2 10^4: expect half an hour the first time.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$root/build/release" states="" runs=5 big=1
while [ $# -gt 0 ]; do
  case "$1" in
    --build) build="$2"; shift ;;
    --states) states="$2"; shift ;;
    --runs) runs="$2"; shift ;;
    --no-10k) big=0 ;;
    *) echo "usage: $0 [--build DIR] [--states DIR] [--runs R] [--no-10k]" >&2; exit 2 ;;
  esac
  shift
done
states="${states:-$root/build/bench-states}"
mkdir -p "$states"
bench="$build/bench/bulk_speed"
[ -x "$bench" ] || { echo "bulk.sh: $bench not built (cmake --build $build)" >&2; exit 1; }

val() { sed -n "s/^$1,\([^,]*\),.*/\1/p" <<<"$2" | head -n 1; }

echo "# machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //'), $(free -g | awk '/Mem:/ { print $2 }') GiB, load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "# command: $bench ..., tubedem $(git -C "$root" describe --always --dirty 2>/dev/null || echo '?')"

echo "== settled 1000-tube pile"
s1="$("$bench" --n 1000 --threads 1,2 --runs "$runs" --steps 500 --state "$states/settled1000.tdck")"
echo "$s1"
ms1="$(val ms_per_step_threads_1 "$s1")" ms2="$(val ms_per_step_threads_2 "$s1")"
sps2="$(val sim_s_per_wall_s_threads_2 "$s1")"

# the settled piles, both sizes in one process, run after run (the 1000-tube
# state is the one settled above; the 10000-tube pile is settled the first
# time only, and bulk_speed saves its state in --states)
sr1="" sr2="" sm1="" sm2=""
if [ "$big" = 1 ]; then
  echo "== scaling of the settled piles, $runs runs of each size in turn"
  sv="$("$bench" --n 1000 --threads 1,2 --runs "$runs" --steps 500 --state "$states/settled1000.tdck" \
        --vs 10000 --vs-steps 200 --vs-state "$states/settled10000.tdck")"
  echo "$sv"
  sr1="$(val vs_ratio_threads_1 "$sv")" sr2="$(val vs_ratio_threads_2 "$sv")"
  sm1="$(val vs_ratio_of_fastest_threads_1 "$sv")" sm2="$(val vs_ratio_of_fastest_threads_2 "$sv")"
fi

echo "== scaling, after 0.05 s of deposition"
big_args=()
[ "$big" = 1 ] && big_args=(--cold 10 --vs 10000 --vs-steps 100 --vs-state "$states/deposit10000.tdck")
d1="$("$bench" --n 1000 --threads 1,2 --runs "$runs" --steps 500 --deposit 0.05 --state "$states/deposit1000.tdck" ${big_args[@]+"${big_args[@]}"})"
echo "$d1"
r1="" r2="" c1="" c2="" w1="" w2=""
if [ "$big" = 1 ]; then
  r1="$(val vs_ratio_threads_1 "$d1")" r2="$(val vs_ratio_threads_2 "$d1")"
  c1="$(awk -v a="$(val vs_ms_per_step_threads_1 "$d1")" -v b="$(val ms_per_step_cold_10_worlds_threads_1 "$d1")" 'BEGIN { printf "%.2f", a / b }')"
  c2="$(awk -v a="$(val vs_ms_per_step_threads_2 "$d1")" -v b="$(val ms_per_step_cold_10_worlds_threads_2 "$d1")" 'BEGIN { printf "%.2f", a / b }')"
  w1="$(val cold_over_warm_threads_1 "$d1")" w2="$(val cold_over_warm_threads_2 "$d1")"
fi

echo "== summary (targets of issue 5 in brackets)"
echo "settled_1000_ms_per_step_1_thread,$ms1,ms [<= 1.1]"
echo "settled_1000_ms_per_step_2_threads,$ms2,ms [a real gain]"
echo "settled_1000_speedup_2_threads,$(awk -v a="$ms1" -v b="$ms2" 'BEGIN { printf "%.2f", a / b }'),"
echo "settled_1000_sim_s_per_wall_s_2_threads,$sps2,s/s [>= 2.2e-3]"
if [ -n "$sr1" ]; then
  echo "settled_ratio_10000_over_1000_1_thread,$sr1, [<= 11] (median of the runs' ratios)"
  echo "settled_ratio_10000_over_1000_2_threads,$sr2, [<= 11] (median of the runs' ratios)"
  echo "settled_ratio_of_fastest_1_thread,$sm1, (fastest 10000 run over fastest 1000 run)"
  echo "settled_ratio_of_fastest_2_threads,$sm2,"
fi
if [ -n "$r1" ]; then
  echo "ratio_10000_over_1000_1_thread,$r1, [<= 11] (after 0.05 s of deposition; median of the runs' ratios)"
  echo "ratio_10000_over_1000_2_threads,$r2, [<= 11] (after 0.05 s of deposition)"
  echo "cold_1000_over_warm_1000_1_thread,$w1, [10 times this: the 10000/1000 ratio of a step arranged as ten 1000-tube worlds]"
  echo "cold_1000_over_warm_1000_2_threads,$w2,"
  echo "ratio_10000_over_cold_1000_1_thread,$c1, [10 would be no loss from the step's arrangement]"
  echo "ratio_10000_over_cold_1000_2_threads,$c2,"
fi
exit 0
