#!/usr/bin/env bash
# Regenerate the committed ABI baseline abi/libtubedem.abi from a built
# library, the same way scripts/abi-check.sh reads it. Refuses when the
# library exports non-tubedem_ symbols.
#
#   bash scripts/abi-update.sh BUILD_DIR       e.g. build/release
#
# Then commit abi/ and note the ABI change in CHANGELOG.md.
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

offenders="$(tubedem_abi_exports "$lib")"
if [ -n "$offenders" ]; then
  echo "abi-update: $lib exports symbols without the tubedem_ prefix; fix these first:" >&2
  printf '%s\n' "$offenders" | sed 's/^/  /' >&2
  exit 1
fi

mkdir -p "$(dirname "$TUBEDEM_ABI_BASELINE")"
tmp="$(mktemp)"
trap 'rm -f "$tmp"' EXIT
tubedem_abi_dump "$lib" "$tmp"
if [ -f "$TUBEDEM_ABI_BASELINE" ] && cmp -s "$tmp" "$TUBEDEM_ABI_BASELINE"; then
  echo "abi-update: abi/libtubedem.abi unchanged"
  exit 0
fi
cp "$tmp" "$TUBEDEM_ABI_BASELINE"
chmod 644 "$TUBEDEM_ABI_BASELINE"
echo "abi-update: wrote abi/libtubedem.abi from $(basename "$lib"); commit abi/ and say so in CHANGELOG.md"
