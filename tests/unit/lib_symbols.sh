#!/usr/bin/env bash
# lib_symbols.sh HEADER LIBDIR - the two precisions of libsparky can be
# linked into one program, and each exports exactly the API of sparky.h.
#
# The float build renames every public function sparky_f32_* (the #define
# list in sparky.h) and every internal one sp_f32_*, so that a program may
# link both archives (the firmware tests and the fuzzers do) without a
# clash.  Checked here, from the built files:
#   - each archive defines global symbols of its own precision only
#     (double: sparky_* / sp_*, never *_f32_*; float: sparky_f32_* / sp_f32_*);
#   - each shared library exports exactly the functions sparky.h declares
#     (the names of its #define list, renamed for float), no internal sp_*;
#   - the two archives define no symbol in common.
# Prints one line per check and "N passed, N failed".
set -u
hdr=$1 dir=$2
pass=0 fail=0
ok() { echo "ok: $*"; pass=$((pass + 1)); }
ko() { echo "FAIL: $*"; fail=$((fail + 1)); }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Global symbols an archive or a shared object defines (T, D, B, R...);
# without those AddressSanitizer adds beside each global in the sanitized
# build (__odr_asan.NAME, __asan_*), which are not the library's.
defined() {
  nm "$@" --defined-only 2>/dev/null | awk 'NF == 3 && $2 ~ /^[A-Z]$/ { print $3 }' |
    grep -vE '^(__odr_asan[._]|__asan_|___asan_)' | sort -u
}

# The public API is the #define lists of every header beside HEADER
# (sparky.h and full.h).
api_f32=$(sed -nE 's/^#define sparky_[a-z0-9_]+ (sparky_f32_[a-z0-9_]+)$/\1/p' "$(dirname "$hdr")"/*.h | sort -u)
api_d=$(echo "$api_f32" | sed 's/^sparky_f32_/sparky_/')
n_api=$(echo "$api_f32" | grep -c .)
[ "$n_api" -ge 10 ] && ok "the public headers name $n_api functions" || ko "sparky.h: only $n_api names in its #define list"

defined -g "$dir/libsparky.a" > "$tmp/d.a"
defined -g "$dir/libsparky_f32.a" > "$tmp/f.a"
bad=$(grep -vE '^(sparky|sp)_' "$tmp/d.a"; grep -E '_f32_' "$tmp/d.a")
[ -s "$tmp/d.a" ] && [ -z "$bad" ] && ok "libsparky.a: $(wc -l < "$tmp/d.a") global symbols, all sparky_* or sp_*, none *_f32_*" \
  || ko "libsparky.a: symbols outside its precision's names: $(echo "$bad" | head -n 5 | tr '\n' ' ')"
bad=$(grep -vE '^(sparky_f32|sp_f32)_' "$tmp/f.a")
[ -s "$tmp/f.a" ] && [ -z "$bad" ] && ok "libsparky_f32.a: $(wc -l < "$tmp/f.a") global symbols, all sparky_f32_* or sp_f32_*" \
  || ko "libsparky_f32.a: symbols outside sparky_f32_* / sp_f32_*: $(echo "$bad" | head -n 5 | tr '\n' ' ')"
common=$(comm -12 "$tmp/d.a" "$tmp/f.a")
[ -z "$common" ] && ok "the two archives define no symbol in common: both link into one program" \
  || ko "defined by both archives: $(echo "$common" | head -n 5 | tr '\n' ' ')"

for lib in libsparky libsparky_f32; do
  so=$(ls "$dir/$lib".so.[0-9]* 2>/dev/null | head -n 1)
  if [ -z "$so" ]; then
    ko "$lib.so.N: not built"
    continue
  fi
  want=$api_d
  [ "$lib" = libsparky_f32 ] && want=$api_f32
  defined -D "$so" > "$tmp/so"
  extra=$(echo "$want" | comm -13 - "$tmp/so")
  missing=$(echo "$want" | comm -23 - "$tmp/so")
  if [ -z "$extra" ] && [ -z "$missing" ]; then
    ok "$(basename "$so") exports exactly the $n_api functions of the public headers"
  else
    ko "$(basename "$so"): exported beyond sparky.h: $(echo "$extra" | head -n 5 | tr '\n' ' ');" \
       "declared but not exported: $(echo "$missing" | head -n 5 | tr '\n' ' ')"
  fi
done

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
