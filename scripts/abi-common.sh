# shellcheck shell=bash
# Shared by abi-check.sh and abi-update.sh (sourced, not run).
#
# tubedem_abi_find_lib BUILD_DIR   prints the path of the real shared library file
# tubedem_abi_exports LIB          prints "TYPE NAME" of each exported symbol that
#                                  is not tubedem_* (nothing when clean)
# tubedem_abi_dump LIB OUT         writes the library's ABI (public headers only) to OUT

TUBEDEM_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC2034 # used by the scripts that source this file
TUBEDEM_ABI_BASELINE="$TUBEDEM_ROOT/abi/libtubedem.abi"

tubedem_abi_find_lib() {
  local dir="$1" lib=""
  if [ -e "$dir/libtubedem.so" ]; then
    lib="$(readlink -f "$dir/libtubedem.so")"
  else
    # Elsewhere under the build folder (a custom LIBRARY_OUTPUT_DIRECTORY);
    # the newest if a version bump left an old one behind.
    lib="$(find "$dir" -maxdepth 4 -type f -name 'libtubedem.so.*' -printf '%T@ %p\n' 2>/dev/null |
           sort -rn | head -n 1 | cut -d' ' -f2-)"
  fi
  if [ -z "$lib" ] || [ ! -f "$lib" ]; then
    echo "abi: no libtubedem.so.* under $dir (build it first)" >&2
    return 1
  fi
  printf '%s\n' "$lib"
}

tubedem_abi_exports() {
  # Defined dynamic symbols; skip the linker's own (_init, _fini, _edata,
  # _end, __bss_start, ...) and absolute symbols (version nodes).
  nm -D --defined-only "$1" | awk '
    NF >= 3 { type = $2; name = $3 }
    NF == 2 { type = $1; name = $2 }
    {
      sub(/@.*/, "", name)
      if (type == "A") next
      if (name ~ /^(_init|_fini|_edata|_end|__bss_start|__bss_start__|__bss_end__|_bss_end__|__end__|__data_start|data_start|_etext|__etext|etext|_IO_stdin_used|__dso_handle|__TMC_END__)$/) next
      if (name ~ /^tubedem_/) next
      print type, name
    }'
}

tubedem_abi_dump() {
  local lib="$1" out="$2"
  # Only types reachable from include/tubedem count; no paths of this machine
  # (corpus path, compilation dir, source locations) go into the file.
  abidw --headers-dir "$TUBEDEM_ROOT/include/tubedem" \
        --drop-private-types \
        --no-corpus-path \
        --no-comp-dir-path \
        --no-show-locs \
        --type-id-style hash \
        --out-file "$out" \
        "$lib"
  # Translation units are named by absolute source paths: keep them relative
  # to the repository so the baseline does not depend on the checkout folder.
  perl -pi -e 'BEGIN { $r = shift } s{(path=\x27)\Q$r\E/}{$1}g' "$TUBEDEM_ROOT" "$out"
}

tubedem_abi_need_tools() {
  local t
  for t in nm abidw abidiff; do
    if ! command -v "$t" >/dev/null 2>&1; then
      echo "abi: $t not found (bash scripts/deps.sh installs abigail-tools and binutils)" >&2
      return 1
    fi
  done
}
