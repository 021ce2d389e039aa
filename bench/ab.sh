#!/usr/bin/env bash
# Two builds side by side, interleaved, so that a slow spell of the machine
# hits both alike: bend_speed's per-step cost at the paper's settings and
# bulk_speed's settled 1000-tube pile on 1 and 2 threads, R rounds, then the
# median of each and the median of the per-round ratios (B over A).
#
#   bash bench/ab.sh [--cpu C] BUILD_A STATE_A BUILD_B STATE_B [ROUNDS]
#
# STATE_X: a settled-pile checkpoint that build X can load (bulk_speed
# --state; builds whose bulk scenes differ cannot share one).
# --cpu C: the one-thread figures (bending test, pile on 1 thread) run
# pinned to cpu C (taskset), the pile on 2 threads on all cpus. On the
# project's 2-core VM one core ran up to 30% slower than the other at times;
# pinned, the per-round ratios scatter by a few per cent instead of tens.
set -euo pipefail
pin=()
if [ "${1:-}" = "--cpu" ]; then
  [ $# -ge 2 ] || { echo "usage: $0 [--cpu C] BUILD_A STATE_A BUILD_B STATE_B [ROUNDS]" >&2; exit 2; }
  command -v taskset >/dev/null || { echo "ab.sh: --cpu needs taskset (util-linux)" >&2; exit 2; }
  pin=(taskset -c "$2")
  shift 2
fi
[ $# -ge 4 ] || { echo "usage: $0 [--cpu C] BUILD_A STATE_A BUILD_B STATE_B [ROUNDS]" >&2; exit 2; }
a="$1" sa="$2" b="$3" sb="$4" rounds="${5:-5}"
val() { sed -n "s/^$1,\([^,]*\),.*/\1/p" <<<"$2" | head -n 1; }
med() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : 0.5 * (v[NR / 2] + v[NR / 2 + 1]) }'; }
echo "# machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //'), load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "# A = $a, B = $b, $rounds rounds${pin:+, one-thread figures pinned: ${pin[*]}}"
declare -a ba bb p1a p1b p2a p2b
for r in $(seq "$rounds"); do
  x="$("${pin[@]}" "$a/bench/bend_speed" --runs 1 --travel 0.5)"; ba+=("$(val paper_settings_us_per_step "$x")")
  x="$("${pin[@]}" "$b/bench/bend_speed" --runs 1 --travel 0.5)"; bb+=("$(val paper_settings_us_per_step "$x")")
  x="$("${pin[@]}" "$a/bench/bulk_speed" --n 1000 --threads 1 --runs 3 --steps 300 --state "$sa" 2>/dev/null)"
  p1a+=("$(val ms_per_step_threads_1 "$x")")
  x="$("${pin[@]}" "$b/bench/bulk_speed" --n 1000 --threads 1 --runs 3 --steps 300 --state "$sb" 2>/dev/null)"
  p1b+=("$(val ms_per_step_threads_1 "$x")")
  x="$("$a/bench/bulk_speed" --n 1000 --threads 2 --runs 3 --steps 300 --state "$sa" 2>/dev/null)"
  p2a+=("$(val ms_per_step_threads_2 "$x")")
  x="$("$b/bench/bulk_speed" --n 1000 --threads 2 --runs 3 --steps 300 --state "$sb" 2>/dev/null)"
  p2b+=("$(val ms_per_step_threads_2 "$x")")
  echo "round $r: bend ${ba[-1]} / ${bb[-1]} us; pile 1 thread ${p1a[-1]} / ${p1b[-1]} ms; 2 threads ${p2a[-1]} / ${p2b[-1]} ms"
done
report() { # name unit A[] B[]
  local name="$1" unit="$2"; shift 2
  local n=$(( $# / 2 ))
  local A=("${@:1:$n}") B=("${@:$((n + 1))}") ratios=()
  for i in $(seq 0 $((n - 1))); do ratios+=("$(awk -v x="${B[$i]}" -v y="${A[$i]}" 'BEGIN { printf "%.4f", x / y }')"); done
  echo "$name,A $(printf '%s\n' "${A[@]}" | med) $unit,B $(printf '%s\n' "${B[@]}" | med) $unit,B/A $(printf '%s\n' "${ratios[@]}" | med)"
}
report bend_paper_settings us "${ba[@]}" "${bb[@]}"
report pile_1_thread ms "${p1a[@]}" "${p1b[@]}"
report pile_2_threads ms "${p2a[@]}" "${p2b[@]}"
