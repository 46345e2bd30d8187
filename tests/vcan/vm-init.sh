#!/bin/busybox sh
# /init of the harness's virtual machine: mount the basics, load the CAN
# modules, bring vcan0 up, run the suite, power off.  Every line it prints
# goes to the serial console, which run.sh reads.
/bin/busybox --install -s /bin
export PATH=/bin:/sbin:/usr/bin:/usr/sbin:/opt/sparky/bin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
mount -t tmpfs tmp /tmp
echo 1 > /proc/sys/kernel/printk
setup_ok=1
setup_fail=0
for m in $(cat /modules.order); do
    insmod "/lib/modules/$m" || { echo "FAIL: vm-setup (insmod $m)"; setup_ok=0; setup_fail=$((setup_fail + 1)); }
done
ip link set lo up
if ! ip link add dev vcan0 type vcan || ! ip link set up vcan0; then
    echo "FAIL: vm-setup (cannot create vcan0)"
    setup_ok=0
    setup_fail=$((setup_fail + 1))
fi
# The kernel's softirq threads (where the network receive work goes once it
# is more than the sending task's own exit can do, which in an emulator is
# soon; then every frame on that CPU waits for them) run SCHED_FIFO 60, above
# every task, as the receive work does on a host whose CAN frames come by
# interrupt.  At their default SCHED_OTHER the SCHED_FIFO controller and
# clients kept them off the CPU and frames waited for longer than the
# watchdog; at SCHED_FIFO 30 (below the controller and its clients) a 1 kHz
# stream still saw a watchdog fault with Commands at most 20 ms apart.
SOFTIRQ_PRIO=60
softirq_rt=""
for d in /proc/[0-9]*; do
    case "$(cat "$d/comm" 2> /dev/null)" in
    ksoftirqd/*) chrt -f -p "$SOFTIRQ_PRIO" "${d#/proc/}" > /dev/null 2>&1 && softirq_rt="$softirq_rt $(cat "$d/comm")" ;;
    esac
done
echo "INFO: vm: SCHED_FIFO $SOFTIRQ_PRIO for${softirq_rt:- no softirq thread (chrt failed)}"
if [ "$setup_ok" = 1 ]; then
    . /opt/sparky/tests/env
    export SPARKY_FW SPARKY_DYN DBC_FILE SPARKY_PY
    IFACE=vcan0 TOOLS=/opt/sparky/bin WORK=/tmp/vcan-suite sh /opt/sparky/tests/suite.sh
    echo "@@EXIT $?"
else
    echo "@@DONE passed=0 failed=$setup_fail"
fi
sync
poweroff -f
