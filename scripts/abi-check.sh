#!/usr/bin/env bash
# Check the ABI of a built libtubedem.so:
#   (a) it exports only tubedem_* symbols, and the static library beside it
#       defines no global symbol without the prefix;
#   (b) its ABI, as seen through include/tubedem, equals the committed
#       baseline abi/libtubedem.abi (abidw + abidiff, abigail-tools).
#
#   bash scripts/abi-check.sh BUILD_DIR        e.g. build/release
#
# BUILD_DIR must be a build with debug info (the Release build type of this
# project carries -g). Exit status 0 when both checks pass.
set -euo pipefail
# shellcheck source=scripts/abi-common.sh
. "$(dirname "${BASH_SOURCE[0]}")/abi-common.sh"

if [ "$#" -ne 1 ]; then
  echo "usage: $0 BUILD_DIR" >&2
  exit 2
fi
build_dir="$1"
tubedem_abi_need_tools
lib="$(tubedem_abi_find_lib "$build_dir")"
update_hint="if the change is intended, run scripts/abi-update.sh $build_dir, commit abi/ and say so in CHANGELOG.md"

# (a) exported symbols
offenders="$(tubedem_abi_exports "$lib")"
if [ -n "$offenders" ]; then
  echo "abi-check: $lib exports symbols without the tubedem_ prefix:" >&2
  printf '%s\n' "$offenders" | sed 's/^/  /' >&2
  echo "abi-check: give them internal linkage (static) or keep them hidden (no TUBEDEM_API)" >&2
  exit 1
fi
n_exports="$(nm -D --defined-only "$lib" | awk '{ n = $NF; sub(/@.*/, "", n) } n ~ /^tubedem_/' | wc -l)"
echo "abi-check: exports OK ($n_exports tubedem_* symbols in $(basename "$lib"))"

# (a') the static library: hidden visibility does not apply to it, so every
# global symbol it defines meets the symbols of the program it is linked
# into; they must carry the prefix too (internal ones: tubedem_i_).
static_lib="$(dirname "$lib")/libtubedem.a"
if [ -f "$static_lib" ]; then
  static_bad="$(nm -g --defined-only "$static_lib" 2>/dev/null |
    awk 'NF >= 3 && $2 ~ /^[A-Z]$/ && $3 !~ /^tubedem_/ { print $3 }' | sort -u)"
  if [ -n "$static_bad" ]; then
    echo "abi-check: $static_lib defines global symbols without the tubedem_ prefix:" >&2
    printf '%s\n' "$static_bad" | sed 's/^/  /' >&2
    exit 1
  fi
  echo "abi-check: static library symbols OK"
fi

# (b) ABI against the baseline
if [ ! -f "$TUBEDEM_ABI_BASELINE" ]; then
  echo "abi-check: no baseline abi/libtubedem.abi" >&2
  echo "abi-check: $update_hint" >&2
  exit 1
fi
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
tubedem_abi_dump "$lib" "$tmp/current.abi"

set +e
abidiff --no-show-locs "$TUBEDEM_ABI_BASELINE" "$tmp/current.abi" >"$tmp/report.txt" 2>&1
status=$?
set -e
if [ "$status" -ne 0 ]; then
  # abidiff's status bits: 1 error, 2 usage error, 4 ABI change, 8 incompatible change.
  what="ABI change"
  [ $((status & 8)) -ne 0 ] && what="INCOMPATIBLE ABI change"
  [ $((status & 3)) -ne 0 ] && what="abidiff error"
  echo "abi-check: $what against abi/libtubedem.abi (abidiff exit status $status):" >&2
  cat "$tmp/report.txt" >&2
  echo "abi-check: $update_hint" >&2
  exit 1
fi
echo "abi-check: ABI OK (matches abi/libtubedem.abi)"
