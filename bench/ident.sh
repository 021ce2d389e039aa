#!/usr/bin/env bash
# The deterministic outputs of a build, to check that a change keeps the
# bits (a restructuring, a speed-up): the bending example's curves in its
# modes (the paper's settings, accelerated, the scalar and two-lane
# variants, PVC with unloading, all ten configurations, the centre pivot
# with VTK frames), the 100-tube pile's plate curve, VTK frames and
# checkpoints on 1 and 2 threads, the other examples, and bend_speed's and
# bulk_speed's non-timing fields with bulk_speed's checkpoint.
#
#   bash bench/ident.sh BUILD OUT        write BUILD's outputs into OUT (about 30 s)
#   bash bench/ident.sh --compare A B    compare two such folders byte for byte
#
# BUILD is a build folder with the examples and benchmarks (Release).
# --compare prints each file that differs and exits 1 if any does; the
# timing lines of the programs' output are left out of the comparison.
set -euo pipefail

if [ "${1:-}" = "--compare" ]; then
  [ $# -eq 3 ] || { echo "usage: $0 --compare A B" >&2; exit 2; }
  a="$2" b="$3" bad=0 n=0
  list() { (cd "$1" && find . -type f ! -name stderr.txt | LC_ALL=C sort); }
  if ! diff <(list "$a") <(list "$b") >/dev/null; then
    echo "ident.sh: the two folders hold different files:"
    diff <(list "$a") <(list "$b") || true
    bad=1
  fi
  while read -r f; do
    n=$((n + 1))
    [ -f "$b/$f" ] || continue
    cmp -s "$a/$f" "$b/$f" || { echo "differs: $f"; bad=1; }
  done < <(list "$a")
  echo "ident.sh: $n files compared: $([ "$bad" = 0 ] && echo "all identical" || echo "some differ")"
  exit "$bad"
fi

[ $# -eq 2 ] || { echo "usage: $0 BUILD OUT | $0 --compare A B" >&2; exit 2; }
build="$(cd "$1" && pwd)"
mkdir -p "$2"
out="$(cd "$2" && pwd)"
ex="$build/examples"
for p in "$ex/three_point_bend" "$ex/bulk_pile" "$build/bench/bend_speed" "$build/bench/bulk_speed"; do
  [ -x "$p" ] || { echo "ident.sh: $p not built" >&2; exit 1; }
done

failed=0
run() { # name, then the command, run in OUT/name
  local name="$1"
  shift
  rm -rf "${out:?}/$name"
  mkdir -p "$out/$name"
  if ! (cd "$out/$name" && "$@" >stdout.txt 2>stderr.txt); then
    echo "ident.sh: $name failed (see $out/$name/stderr.txt)" >&2
    failed=1
  fi
}
run tpb_paper "$ex/three_point_bend" --quiet
run tpb_accel "$ex/three_point_bend" --inertia-scale 1000 --rate 10 --quiet
run tpb_accel_scalar env TUBEDEM_ISA=scalar "$ex/three_point_bend" --inertia-scale 1000 --rate 10 --quiet
run tpb_accel_w2 env TUBEDEM_ISA=w2 "$ex/three_point_bend" --inertia-scale 1000 --rate 10 --quiet
run tpb_pvc "$ex/three_point_bend" --config PVC300-12.3 --inertia-scale 1000 --rate 10 --travel 15 --unload 5 --quiet
run tpb_all "$ex/three_point_bend" --all --inertia-scale 1000 --rate 10 --quiet
run tpb_centre "$ex/three_point_bend" --config 5 --pivot centre --inertia-scale 100 --rate 5 --travel 12 --vtk 50 --quiet
run bulk_pile "$ex/bulk_pile" --n 100 --settle-max 0.004 --plate-speed 4 --vtk-every 1000 --checkpoint-every 2000 --quiet
run bulk_pile_t2 "$ex/bulk_pile" --n 100 --threads 2 --settle-max 0.004 --plate-speed 4 --vtk-every 1000 --quiet
run host_stepping "$ex/host_stepping" --steps 5000
run moment_angle "$ex/moment_angle"
run custom_joint_law "$ex/custom_joint_law"
run vtk_frame "$ex/vtk_frame"
run bend_speed "$build/bench/bend_speed" --runs 1 --travel 0.2
run bulk_speed env OMP_WAIT_POLICY=PASSIVE "$build/bench/bulk_speed" --n 200 --threads 1,2 --runs 1 \
  --steps 200 --settle-max 0.12 --state "$out/bulk_speed/pile200.tdck"
# what depends on the machine's speed is left out: the header lines, the
# timings, and the wall-time lines of bulk_pile
for f in bend_speed bulk_speed; do
  grep -v -E '^#|^(settle_wall|paper_settings_us_per_step|paper_settings_30mm_estimate|accelerated_curve_time|ms_per_step_threads_[0-9]+|sim_s_per_wall_s_threads_[0-9]+|speedup_multi_vs_1),' \
    "$out/$f/stdout.txt" >"$out/$f/fields.txt" || true
  rm -f "$out/$f/stdout.txt"
done
for f in bulk_pile bulk_pile_t2; do
  grep -v 'wall' "$out/$f/stdout.txt" >"$out/$f/fields.txt" || true
  rm -f "$out/$f/stdout.txt"
done
exit "$failed"
