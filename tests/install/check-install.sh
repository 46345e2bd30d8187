#!/usr/bin/env bash
# check-install.sh MAKE CC CXX [FLAGS] - `make install` into a temporary PREFIX, then
# use the installed tree as its users would: programs built against the
# library through pkg-config (sparky and sparky_f32; shared and static; C and
# C++), the default Sparky's header, the CLI finding its parameters from
# another directory, its man page, sparky-fw and the DBC.  FLAGS go to every
# compile and link of the user programs (the sanitizers of SANITIZE=1, whose
# libraries need them).  Prints one line per check and "N passed, N failed".
set -u
MAKE_CMD=$1 CC=$2 CXX=$3 FLAGS=${4:-}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
pass=0 fail=0
ok() { echo "ok: $*"; pass=$((pass + 1)); }
ko() { echo "FAIL: $*"; fail=$((fail + 1)); }

prefix="$tmp/usr"
if $MAKE_CMD --no-print-directory -s install PREFIX="$prefix" > "$tmp/install.log" 2>&1; then
  ok "make install PREFIX=$prefix"
else
  ko "make install: $(tail -n 5 "$tmp/install.log")"
  echo "$pass passed, $fail failed"
  exit 1
fi

for f in include/sparky/sparky.h include/sparky/sparky_params_default.h lib/libsparky.a lib/libsparky_f32.a \
  lib/libsparky.so.1 lib/libsparky_f32.so.1 lib/libsparky.so lib/libsparky_f32.so lib/pkgconfig/sparky.pc \
  lib/pkgconfig/sparky_f32.pc bin/sparky-dyn bin/sparky-fw share/man/man1/sparky-dyn.1 \
  share/sparky-dyn/sparky.params share/sparky/sparky.dbc share/bash-completion/completions/sparky-dyn; do
  if [ -e "$prefix/$f" ]; then ok "installed: $f"; else ko "not installed: $f"; fi
done
# Nothing of the build tree may leak into what is installed.
if grep -rl --binary-files=text "$PWD/lib/include\|$PWD/build" "$prefix/lib/pkgconfig" > /dev/null 2>&1; then
  ko "a .pc file points into the build tree: $(cat "$prefix"/lib/pkgconfig/*.pc)"
else
  ok "the .pc files point at PREFIX"
fi

# A user's program: the default Sparky, checked, and one forward evaluation.
cat > "$tmp/user.c" <<'CEOF'
#include <sparky/sparky.h>
#include <sparky/sparky_params_default.h>
#include <stdio.h>
int main(void) {
  const sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  if (sparky_params_validate(&p) != SPARKY_OK) {
    return 1;
  }
  sparky_input in = {1.0, 0.1, 10.0};
  sparky_state s;
  uint32_t flags = sparky_forward(&p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &s);
  printf("%s a=%.6g flags=%u\n", SPARKY_VERSION_STRING, (double)s.a_mps2, (unsigned)flags);
  return 0;
}
CEOF
cat > "$tmp/user.cc" <<'CEOF'
#include <sparky/sparky.h>
#include <cstdio>
int main() {
  sparky_params p{};
  std::printf("%s %s\n", sparky_error_name(sparky_params_validate(&p)), sparky_mode_name(SPARKY_MODE_PUSH));
  return 0;
}
CEOF
export PKG_CONFIG_PATH="$prefix/lib/pkgconfig"
want_d=$("$prefix/bin/sparky-dyn" eval --params data/sparky.params --theta 1 --phi 0.1 --torque 10 2>/dev/null |
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "a") c = i } NR == 2 && c { print $c }')
for pc in sparky sparky_f32; do
  for link in shared static; do
    # static: the archive itself (the linker would take the .so for -l)
    if [ $link = shared ]; then
      flags=$(pkg-config --cflags --libs "$pc" 2>&1)
    else
      flags="$(pkg-config --cflags "$pc" 2>&1) $prefix/lib/lib$pc.a"
    fi
    exe="$tmp/user-$pc-$link"
    # shellcheck disable=SC2086 # the flags are words
    if $CC -std=c11 -Wall -Wextra -Wpedantic -Werror $FLAGS -o "$exe" "$tmp/user.c" $flags -lm 2> "$tmp/cc.err"; then
      out=$(LD_LIBRARY_PATH="$prefix/lib" "$exe" 2>&1)
      rc=$?
      libs=$(LD_LIBRARY_PATH="$prefix/lib" ldd "$exe" 2>/dev/null | grep -c "lib$pc\.so.*$prefix")
      if [ $rc -ne 0 ]; then
        ko "$pc $link: the program fails (rc=$rc: $out)"
      elif { [ $link = shared ] && [ "$libs" -ne 1 ]; } || { [ $link = static ] && [ "$libs" -ne 0 ]; }; then
        ko "$pc $link: $libs link(s) to the installed lib$pc.so ($(LD_LIBRARY_PATH="$prefix/lib" ldd "$exe" 2>&1 | grep sparky))"
      elif ! echo "$out" | grep -Eq '^[0-9]+\.[0-9]+\.[0-9]+ a=[-0-9.e]+ flags=[0-9]+$'; then
        ko "$pc $link: unexpected output: $out"
      else
        ok "$pc $link: built with pkg-config ($flags), runs: $out"
      fi
    else
      ko "$pc $link: does not compile with pkg-config ($flags): $(head -c 400 "$tmp/cc.err")"
    fi
  done
done
# The installed double library computes what the CLI prints (6 digits).
got_d=$(LD_LIBRARY_PATH="$prefix/lib" "$tmp/user-sparky-shared" 2>/dev/null | sed -n 's/.* a=\([^ ]*\) .*/\1/p')
if [ -n "$want_d" ] && [ -n "$got_d" ] && awk -v a="$want_d" -v b="$got_d" 'BEGIN { d = a - b; exit !(d < 1e-5 && d > -1e-5) }'; then
  ok "the installed library's a = $got_d is sparky-dyn eval's $want_d"
else
  ko "the installed library's a = '$got_d', sparky-dyn eval's '$want_d'"
fi
got_f=$(LD_LIBRARY_PATH="$prefix/lib" "$tmp/user-sparky_f32-shared" 2>/dev/null | sed -n 's/.* a=\([^ ]*\) .*/\1/p')
if [ -n "$got_f" ] && awk -v a="$want_d" -v b="$got_f" 'BEGIN { d = a - b; exit !(d < 1e-4 && d > -1e-4) }'; then
  ok "sparky_f32 (float): a = $got_f, within 1e-4 of the double $want_d"
else
  ko "sparky_f32 (float): a = '$got_f', double '$want_d'"
fi
# shellcheck disable=SC2086
if $CXX -std=c++11 -Wall -Wextra -Werror $FLAGS -o "$tmp/user-cxx" "$tmp/user.cc" $(pkg-config --cflags --libs sparky) \
  2> "$tmp/cxx.err" && out=$(LD_LIBRARY_PATH="$prefix/lib" "$tmp/user-cxx") &&
  [ "$out" = "$(LD_LIBRARY_PATH="$prefix/lib" "$tmp/user-cxx")" ] && [ -n "$out" ]; then
  ok "a C++11 program includes sparky.h and links (extern \"C\"): $out"
else
  ko "C++ use of sparky.h: $(head -c 400 "$tmp/cxx.err")"
fi

# The installed CLI, run from elsewhere, takes its own parameter file.
mkdir -p "$tmp/elsewhere"
out=$(cd "$tmp/elsewhere" && env -u SPARKY_DYN_PARAMS "$prefix/bin/sparky-dyn" eval --verbose 2>&1 > /dev/null)
if echo "$out" | grep -q "parameters from $prefix/share/sparky-dyn/sparky.params"; then
  ok "installed sparky-dyn finds $prefix/share/sparky-dyn/sparky.params"
else
  ko "installed sparky-dyn: $out"
fi
if man -l "$prefix/share/man/man1/sparky-dyn.1" 2>/dev/null | grep -q "sparky-dyn"; then
  ok "the installed man page renders"
elif ! command -v man > /dev/null; then
  ko "man is not installed (apt-get install man-db)"
else
  ko "the installed man page does not render"
fi
# The installed completion is the installed program's own, and bash loads it:
# sparky-dyn's subcommands complete, and simulate's --on-violation values.
comp="$prefix/share/bash-completion/completions/sparky-dyn"
got=$(bash --norc -c 'source "$1" && COMP_WORDS=(sparky-dyn s) COMP_CWORD=1 && _sparky_dyn &&
  a="${COMPREPLY[*]}" && COMP_WORDS=(sparky-dyn simulate --on-violation "") COMP_CWORD=3 && _sparky_dyn &&
  echo "$a / ${COMPREPLY[*]}"' bash "$comp" 2>&1)
if [ "$got" = "simulate sweep / continue stop fail" ] && "$prefix/bin/sparky-dyn" completion bash | cmp -s - "$comp"; then
  ok "the installed bash completion loads and completes: $got"
else
  ko "installed bash completion: '$got' (or not the installed sparky-dyn's completion bash)"
fi
v=$("$prefix/bin/sparky-fw" --version 2>&1)
if echo "$v" | grep -Eq '^sparky-fw [0-9]+\.[0-9]+\.[0-9]+ \(protocol'; then ok "installed sparky-fw: $v"; else ko "installed sparky-fw --version: $v"; fi
if cmp -s "$prefix/share/sparky/sparky.dbc" data/sparky.dbc; then ok "the installed DBC is data/sparky.dbc"; else ko "installed DBC differs"; fi
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
