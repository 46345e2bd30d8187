#!/bin/bash
# soak-vm.sh - run tests/lint/soak-suite.sh in a qemu VM with vcan, reusing
# the vcan harness's VM functions (tests/vcan/vm.sh: kernel cache, modules,
# initramfs, qemu) with an /init of our own that runs the soak instead of
# the harness's suite.
#
#   soak-vm.sh SOAK_SECONDS BUILD SPARKY_FW VCAN_TOOLS
#
# The kernel cache is the harness's ($BUILD/vcan/cache, fetched once with
# apt-get download by vm.sh); the initramfs is built in $BUILD/soak.  The
# result is the soak's own summary line, never qemu's exit status.
set -u
secs=$1 build=$2 fw=$3 tools=$4
lint=$(cd "$(dirname "$0")" && pwd)
vcan="$lint/../vcan"
[ -f "$vcan/vm.sh" ] || { echo "soak: tests/vcan/vm.sh is missing"; echo "0 passed, 1 failed"; exit 1; }

VCAN_DIR=$(mkdir -p "$build/soak" && cd "$build/soak" && pwd)
CACHE=${SPARKY_VCAN_CACHE:-$(mkdir -p "$build/vcan/cache" && cd "$build/vcan/cache" && pwd)}
# vm.sh copies $HERE/suite*.sh and $HERE/vm-init.sh: point HERE at a folder of
# our own holding the soak (as suite.sh) and our /init.
HERE="$VCAN_DIR/harness"
rm -rf "$HERE" && mkdir -p "$HERE"
cp "$lint/soak-suite.sh" "$HERE/suite.sh"
cat > "$HERE/vm-init.sh" << EOF
#!/bin/busybox sh
/bin/busybox --install -s /bin
export PATH=/bin:/sbin:/usr/bin:/usr/sbin:/opt/sparky/bin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
mount -t tmpfs tmp /tmp
echo 1 > /proc/sys/kernel/printk
ok=1
for m in \$(cat /modules.order); do insmod "/lib/modules/\$m" || ok=0; done
ip link set lo up
ip link add dev vcan0 type vcan && ip link set up vcan0 || ok=0
if [ \$ok = 1 ]; then
    IFACE=vcan0 TOOLS=/opt/sparky/bin SPARKY_FW=/opt/sparky/bin/sparky-fw SOAK_SECONDS=$secs \\
        WORK=/tmp/soak sh /opt/sparky/tests/suite.sh 2>&1 | sed 's/^\([0-9]* passed, [0-9]* failed\)\$/@@SOAK \1/'
else
    echo "FAIL: soak-vm-setup (modules or vcan0)"
    echo "@@SOAK 0 passed, 1 failed"
fi
sync
poweroff -f
EOF
TOOLS=$tools
SPARKY_FW=$fw
SPARKY_DYN=""
DBC=""
VM_TIMEOUT=$((secs + 240))
# shellcheck source=../vcan/vm.sh
. "$vcan/vm.sh"
if ! vm_prepare; then
  echo "soak: cannot prepare the VM: $VM_ERROR"
  echo "0 passed, 1 failed"
  exit 1
fi
echo "soak: booting the VM for a $secs s soak (timeout $VM_TIMEOUT s)"
log="$VCAN_DIR/console.log"
vm_boot | sed -u -e 's/\x1b\[[0-9;?]*[A-Za-z]//g' -e 's/\x1b[()][A-Za-z0-9]//g' | tr -d '\000-\010\013-\037\177' |
  tee "$log" | grep --line-buffered -E '^(PASS|FAIL|INFO):'
summary=$(grep -m 1 '^@@SOAK ' "$log" | sed 's/^@@SOAK //')
if [ -z "$summary" ]; then
  echo "FAIL: soak-completed (no summary from the VM; console in $log)"
  echo "0 passed, 1 failed"
  exit 1
fi
echo "$summary"
case "$summary" in *", 0 failed") exit 0 ;; *) exit 1 ;; esac
