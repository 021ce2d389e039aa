#!/usr/bin/env bash
# Install what tubedem's build, tests and tools need (Debian/Ubuntu), only
# what is missing. Idempotent; prints nothing when everything is there.
#
#   bash scripts/deps.sh
set -euo pipefail

packages=(
  build-essential
  cmake
  pkg-config
  libcmocka-dev
  abigail-tools
  gnuplot-nox
  python3
  python3-vtk9
  python3-cffi
  python3-numpy
  python3-pytest
  python3-matplotlib
  python3-setuptools
  python3-pip
  python3-venv
  python3-scipy
  libnlopt-dev
  help2man
  locales
  clang
  libclang-rt-14-dev
)

if ! command -v dpkg-query >/dev/null 2>&1; then
  echo "deps.sh: not a Debian system; install by hand: ${packages[*]}" >&2
  exit 0
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done
[ "${#missing[@]}" -eq 0 ] && exit 0

if [ "$(id -u)" -eq 0 ]; then
  as_root=()
elif command -v sudo >/dev/null 2>&1; then
  as_root=(sudo)
else
  echo "deps.sh: missing packages (${missing[*]}) and neither root nor sudo" >&2
  exit 1
fi

echo "deps.sh: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -qq
"${as_root[@]}" env DEBIAN_FRONTEND=noninteractive \
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
