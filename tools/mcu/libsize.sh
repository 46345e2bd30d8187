#!/bin/bash
# libsize.sh MAP LIB_OBJ_DIR [OBJECT] - the library's code and read-only
# data as linked into an image: the .text* and .rodata* input sections that
# come from LIB_OBJ_DIR's objects (with OBJECT, e.g. full.o, from that one
# only), summed from the linker's map file MAP.
# Prints "CODE_BYTES RODATA_BYTES"; exit status 1 when MAP cannot be read.
set -u
[ $# -eq 2 ] || [ $# -eq 3 ] || { echo "usage: libsize.sh MAP LIB_OBJ_DIR [OBJECT]" >&2; exit 2; }
[ -r "$1" ] || { echo "libsize.sh: cannot read $1" >&2; exit 1; }
awk -v dir="${2%/}/${3:-}" '
  function hex(h,   i, c, v) { sub(/^0x/, "", h); v = 0; h = tolower(h); for (i = 1; i <= length(h); i++) { c = index("0123456789abcdef", substr(h, i, 1)); if (c == 0) break; v = v * 16 + c - 1 }; return v }
  /^Linker script and memory map/ { live = 1; next }
  !live { next }
  /^ \.(text|rodata)[^ ]*$/ { sec = $1; getline; if (index($0, dir) && $2 ~ /^0x/) add(sec, $2); next }
  /^ \.(text|rodata)[^ ]* +0x/ { if (index($0, dir)) add($1, $3) }
  function add(s, h) { v = hex(h); if (s ~ /^\.text/) t += v; else r += v }
  END { printf "%d %d\n", t, r }' "$1"
