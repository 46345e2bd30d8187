#!/bin/sh
# sil_bench_opts.sh SIL_BENCH - sil-bench's option handling (make
# check-sil-bench-opts): --help, every usage error exits 2 with a message,
# and the one measurement that needs no CAN (wakeup) runs.  Needs no bus.
SB=${1:?usage: sil_bench_opts.sh PATH/TO/sil-bench}
passed=0
failed=0
# expect RC DESCRIPTION ARGS...: sil-bench ARGS exits RC (2: with a message).
expect() {
    want=$1
    what=$2
    shift 2
    err=$("$SB" "$@" 2>&1 > /dev/null)
    rc=$?
    if [ "$rc" -eq "$want" ] && { [ "$want" -ne 2 ] || [ -n "$err" ]; }; then
        passed=$((passed + 1))
    else
        failed=$((failed + 1))
        echo "FAIL: sil-bench $*: $what: exit $rc (want $want), stderr '$err'"
    fi
}
expect 0 "help" --help
expect 0 "help after a command" wakeup --help
expect 2 "no command"
expect 2 "unknown command" frobnicate --iface vcan0
expect 2 "unknown option" wakeup --frob 1
expect 2 "stray argument" wakeup extra
expect 2 "period below 100 us" wakeup --period-us 99
expect 2 "period not a number" wakeup --period-us 1k
expect 2 "duration 0" wakeup --duration-ms 0
expect 2 "echo without --iface" echo --tx 7E0 --rx 7E1 --count 1
expect 2 "echo without --count" echo --iface vcan0 --tx 7E0 --rx 7E1
expect 2 "identifier beyond 11 bits" echo --iface vcan0 --tx 800 --rx 7E1 --count 1
expect 2 "identifier not hexadecimal" echo --iface vcan0 --tx 7G0 --rx 7E1 --count 1
expect 2 "command without --node" command --iface vcan0 --count 1
expect 2 "node 64" command --iface vcan0 --node 64 --count 1
expect 2 "timeout 0" command --iface vcan0 --node 1 --count 1 --timeout-ms 0
expect 2 "loop without --node" loop --iface vcan0 --duration-ms 10
expect 1 "echo on an interface that does not exist" echo --iface nosuchcan0 --tx 7E0 --rx 7E1 --count 1
out=$("$SB" wakeup --period-us 1000 --duration-ms 50 2>&1)
rc=$?
case "$out" in
"sil-bench wakeup: period_us=1000 "*late_n=*late_median_us=*) [ $rc -eq 0 ] && passed=$((passed + 1)) ;;
*) rc=99 ;;
esac
[ $rc -eq 0 ] || { failed=$((failed + 1)); echo "FAIL: sil-bench wakeup: exit $rc, '$out'"; }
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
