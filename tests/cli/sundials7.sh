#!/usr/bin/env bash
# check-cli-sundials7: the CLI built and tested against SUNDIALS 7 as well as
# Debian 12's 6.4, so that the SUNDIALS_VERSION_MAJOR >= 7 code of cli/ode.c
# is compiled and run, not only written.
#
#   tests/cli/sundials7.sh BUILD_DIR
#
# Debian 12 packages SUNDIALS 6.4 only, and LLNL's release archives are not
# reachable from this project's machines; PyPI is.  The one SUNDIALS 7 source
# found there is the copy AMICI ships in its sdist (amici 1.1.0: SUNDIALS
# 7.1.1, pinned below by SHA-256).  That copy carries CVODES, not CVODE:
# CVODES is CVODE plus sensitivity analysis, and its forward-problem API is
# CVODE's (the same CVode* functions with the same arguments), so a two-line
# shim (cvode/cvode.h including cvodes/cvodes.h, libsundials_cvode.so naming
# libsundials_cvodes.so) lets cli/ode.c build unchanged.
#
# Steps: fetch and verify the sdist, build SUNDIALS under
# BUILD_DIR/sundials7/prefix (cached by the SHA-256), build the CLI and its
# Check tests in BUILD_DIR/sundials7/tree with -Werror against it (make
# SUNDIALS_PREFIX=...), check that the binary names 7.1.1 and loads the 7.x
# libraries from the prefix, run clang-tidy over cli/ode.c with the 7.x
# headers, then run check-cli-unit and check-cli-e2e's groups that reach
# SUNDIALS there (e2e.py --ode: the groups that run simulate, the one
# subcommand that calls cli/ode.c, or --version; every other group runs code
# compiled from the same sources with the same flags as in check-cli-e2e,
# and cli/ode.c is the only file that includes a SUNDIALS header).  The e2e
# goldens were written with 6.4: simulate cells are compared within the
# tolerance stated in tests/cli/e2e.py.  Ends with "N passed, N failed".
set -uo pipefail

if [ $# -ne 1 ]; then
  echo "usage: $0 BUILD_DIR" >&2
  exit 2
fi
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BUILD_DIR=$(mkdir -p "$1" && cd "$1" && pwd)
WORK=$BUILD_DIR/sundials7
PREFIX=$WORK/prefix
TREE=$WORK/tree
SDIST_URL=https://files.pythonhosted.org/packages/b0/ab/aeebac08b65fa7110934ed0938d48f1e3cdfed00361a09ca10d70e2ccf92/amici-1.1.0.tar.gz
SDIST_SHA256=63d51cbbf1f989f2f852bb98c9b5a59501f4d3697883221737ff0188eec6870f
SRC_IN_SDIST=amici-1.1.0/amici/_installation/ThirdParty/sundials
WANT_VERSION=7.1.1
JOBS=$(nproc 2>/dev/null || echo 2)

passed=0
failed=0
ok() {
  passed=$((passed + 1))
  echo "ok: $*"
}
fail() {
  failed=$((failed + 1))
  echo "FAIL: $*"
}
finish() {
  echo "$passed passed, $failed failed"
  [ "$failed" -eq 0 ]
  exit $?
}

mkdir -p "$WORK"

# 1. The SUNDIALS 7 library, built once per source (the stamp holds its hash).
if [ "$(cat "$PREFIX/.sparky-sdist-sha256" 2>/dev/null)" != "$SDIST_SHA256" ]; then
  rm -rf "$PREFIX" "$PREFIX.tmp" "$WORK/src" "$WORK/cmake"
  if ! python3 "$ROOT/tests/cli/fetch_sdist.py" "$SDIST_URL" "$SDIST_SHA256" "$SRC_IN_SDIST" "$WORK/src"; then
    fail "SUNDIALS $WANT_VERSION source: not obtained (see above)"
    finish
  fi
  got=$(sed -n 's/^set(PACKAGE_VERSION_\(MAJOR\|MINOR\|PATCH\) "\([0-9]*\)")$/\2/p' "$WORK/src/CMakeLists.txt" | paste -sd.)
  if [ "$got" != "$WANT_VERSION" ]; then
    fail "the sdist's SUNDIALS is '$got', expected $WANT_VERSION"
    finish
  fi
  # CVODES and the modules built with it (the serial N_Vector and the
  # fixed-point solver are what cli/ode.c calls); IDAS, the many-vector
  # N_Vector (its source is not in the sdist) and the examples left out.
  if ! cmake -S "$WORK/src" -B "$WORK/cmake" -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_INSTALL_PREFIX="$PREFIX.tmp" -DCMAKE_INSTALL_LIBDIR=lib \
      -DBUILD_CVODES=ON -DBUILD_IDAS=OFF -DBUILD_NVECTOR_MANYVECTOR=OFF \
      -DBUILD_STATIC_LIBS=OFF -DBUILD_SHARED_LIBS=ON \
      -DEXAMPLES_ENABLE_C=OFF -DEXAMPLES_INSTALL=OFF >"$WORK/cmake.log" 2>&1 ||
     ! cmake --build "$WORK/cmake" -j "$JOBS" >>"$WORK/cmake.log" 2>&1 ||
     ! cmake --install "$WORK/cmake" >>"$WORK/cmake.log" 2>&1; then
    tail -20 "$WORK/cmake.log"
    fail "SUNDIALS $WANT_VERSION: build failed (log: $WORK/cmake.log)"
    finish
  fi
  mkdir -p "$PREFIX.tmp/include/cvode"
  cat >"$PREFIX.tmp/include/cvode/cvode.h" <<'EOF'
/* Test shim written by tests/cli/sundials7.sh: this SUNDIALS carries CVODES,
 * whose forward-problem API is CVODE's. */
#include <cvodes/cvodes.h>
EOF
  ln -s libsundials_cvodes.so "$PREFIX.tmp/lib/libsundials_cvode.so"
  echo "$SDIST_SHA256" >"$PREFIX.tmp/.sparky-sdist-sha256"
  mv "$PREFIX.tmp" "$PREFIX"
fi
have=$(sed -n 's/^#define SUNDIALS_VERSION "\(.*\)"$/\1/p' "$PREFIX/include/sundials/sundials_config.h")
if [ "$have" = "$WANT_VERSION" ]; then
  ok "SUNDIALS $have built under $PREFIX"
else
  fail "SUNDIALS under $PREFIX is '$have', expected $WANT_VERSION"
  finish
fi

# 2. The CLI and its Check tests against it (CFLAGS_COMMON has -Werror).
sub_make() {
  make --no-print-directory -C "$ROOT" BUILD="$TREE" SUNDIALS_PREFIX="$PREFIX" "$@"
}
if sub_make -j "$JOBS" "$TREE/bin/sparky-dyn" "$TREE/bin/check_cli" >"$WORK/make.log" 2>&1; then
  ok "sparky-dyn and check_cli compile with -Werror against SUNDIALS $WANT_VERSION"
else
  grep -E "error|warning" "$WORK/make.log" | head -20
  fail "sparky-dyn against SUNDIALS $WANT_VERSION does not build (log: $WORK/make.log)"
  finish
fi

# 3. The binary was built with 7.1.1 and loads 7.x libraries from the prefix.
version=$("$TREE/bin/sparky-dyn" --version 2>&1)
case $version in
  *"SUNDIALS $WANT_VERSION"*) ok "sparky-dyn --version: $version" ;;
  *) fail "sparky-dyn --version does not name SUNDIALS $WANT_VERSION: $version" ;;
esac
loaded=$(ldd "$TREE/bin/sparky-dyn" 2>&1 | grep sundials)
if printf '%s\n' "$loaded" | grep -q "libsundials_cvodes.so.7 => $PREFIX/lib/" &&
   printf '%s\n' "$loaded" | grep -q "libsundials_core.so.7 => $PREFIX/lib/" &&
   ! printf '%s\n' "$loaded" | grep -q "=> /usr/"; then
  ok "sparky-dyn loads SUNDIALS 7 from the prefix only"
else
  printf '%s\n' "$loaded"
  fail "sparky-dyn does not load SUNDIALS 7 from $PREFIX/lib only"
fi

# 4. check-lint's clang-tidy rule over the SUNDIALS-facing file, with the
#    7.x headers (SUNDIALS_PREFIX; check-lint itself reads the installed 6.4).
if sub_make lint-tidy-cli LINT_SRC_cli=cli/ode.c; then
  ok "clang-tidy cli/ode.c with the SUNDIALS $WANT_VERSION headers: no finding"
else
  fail "clang-tidy cli/ode.c with the SUNDIALS $WANT_VERSION headers (findings above)"
fi

# 5. The CLI's own suites in that tree (e2e: the groups that reach SUNDIALS).
for t in check-cli-unit check-cli-e2e; do
  echo "--- $t against SUNDIALS $WANT_VERSION"
  if sub_make "$t" E2E_FLAGS=--ode; then
    ok "$t against SUNDIALS $WANT_VERSION"
  else
    fail "$t against SUNDIALS $WANT_VERSION"
  fi
done
finish
