#!/usr/bin/env bash
# tubedem's demonstration:
#
#   bash scripts/demo.sh [ARGS...]
#
# Installs missing packages, builds build/release (Release), then runs the
# three-point bend example (or, while that does not exist yet, moment_angle)
# in out/, passing ARGS through.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
JOBS="${JOBS:-2}"

bash scripts/deps.sh
cmake -S . -B build/release -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/release -j "$JOBS"

prog=""
for name in three_point_bend moment_angle; do
  if [ -x "build/release/examples/$name" ]; then
    prog="$root/build/release/examples/$name"
    break
  fi
done
if [ -z "$prog" ]; then
  echo "demo.sh: neither examples/three_point_bend nor examples/moment_angle was built" >&2
  exit 1
fi

mkdir -p out
cd out
echo "demo.sh: running $(basename "$prog") $* in out/"
exec "$prog" "$@"
