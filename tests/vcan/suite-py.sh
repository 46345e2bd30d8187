# suite-py.sh - sourced by suite-fw.sh while sparky-fw (node $NODE) is up:
# the Python package's client (sparky.can.Node over python-can's socketcan
# interface, tests/vcan/py_node.py) against the firmware.  SPARKY_PY is the
# interpreter of a venv that has the package, python-can and cantools
# (build/venv; in the VM, a copy of it at /opt/sparky/venv, see vm.sh).
test_python_node() {
    name=py-sparky-can-node
    t0=$(uptime_cs)
    out=$($RT_APART "$SPARKY_PY" "$(dirname "$0")/py_node.py" "$IFACE" "$NODE" 2>&1)
    rc=$?
    case "$rc:$out" in
    0:ok:*) pass "$name (${out#ok: }; $(elapsed "$t0"))" ;;
    *) fail "$name (rc=$rc: $(echo "$out" | tail -n 5 | tr '\n' ';' | head -c 600))" ;;
    esac
}

test_python_node
