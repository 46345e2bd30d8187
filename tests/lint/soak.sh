#!/bin/bash
# soak.sh - `make soak SOAK_SECONDS=600`: the firmware on a vcan bus under a
# 1 kHz command stream and background traffic (tests/lint/soak-suite.sh).
#
# Where it runs:
#   - on this machine when its kernel has vcan (root, `ip link add dev vcan0
#     type vcan` works or vcan0 exists);
#   - else in the vcan harness's VM (tests/vcan/run.sh), once that harness
#     offers a hook to run another in-VM script with a duration: it is used
#     when run.sh mentions SPARKY_VCAN_SOAK (the interface asked of the
#     harness: SPARKY_VCAN_SOAK=SCRIPT runs SCRIPT instead of suite.sh in the
#     VM with SOAK_SECONDS passed through, and SPARKY_VCAN_TIMEOUT covers it);
#   - else in a VM built with the harness's own functions (tests/vcan/vm.sh)
#     and an /init of ours (tests/lint/soak-vm.sh).
#   soak.sh SOAK_SECONDS BIN VCAN_BIN
set -u
secs=$1 bin=$2 tools=$3
here=$(cd "$(dirname "$0")" && pwd)
fw="$bin/sparky-fw"
[ -x "$fw" ] || { echo "soak: $fw is not built"; echo "0 passed, 1 failed"; exit 1; }
[ -x "$tools/fw-client" ] || { echo "soak: $tools/fw-client is not built (tests/vcan)"; echo "0 passed, 1 failed"; exit 1; }

if [ "$(id -u)" = 0 ] && { ip -details link show vcan0 2>/dev/null | grep -q vcan ||
     { ip link add dev vcan0 type vcan 2>/dev/null && created=1; }; }; then
  ip link set up vcan0
  echo "soak: on this machine's vcan0 for $secs s"
  IFACE=vcan0 TOOLS="$tools" SPARKY_FW="$fw" SOAK_SECONDS="$secs" WORK="$(mktemp -d)" \
    sh "$here/soak-suite.sh"
  rc=$?
  [ "${created:-0}" = 1 ] && ip link del vcan0
  exit $rc
fi

if grep -q SPARKY_VCAN_SOAK "$here/../vcan/run.sh" 2>/dev/null; then
  echo "soak: in the vcan harness's VM for $secs s"
  SPARKY_VCAN_SOAK="$here/soak-suite.sh" SOAK_SECONDS="$secs" \
    SPARKY_VCAN_TIMEOUT=$((secs + 300)) SPARKY_VCAN_MODE=vm \
    BUILD="${BUILD:-build}" TOOLS="$tools" SPARKY_FW="$fw" "$here/../vcan/run.sh"
  exit $?
fi

# The harness's VM, with our own /init (tests/lint/soak-vm.sh).
echo "soak: this kernel has no vcan: in a VM (tests/vcan/vm.sh) for $secs s"
exec "$here/soak-vm.sh" "$secs" "${BUILD:-build}" "$fw" "$tools"
