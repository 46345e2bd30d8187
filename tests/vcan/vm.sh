# vm.sh - the harness's virtual machine, sourced by run.sh (bash).
#
# vm_prepare: fetch (once) and unpack Debian's stock kernel into $CACHE, and
#             build the initramfs in $VCAN_DIR.  Returns 1 with VM_ERROR set.
# vm_boot:    boot it under qemu-system-x86_64 -accel tcg; the serial console
#             goes to stdout.  Bounded by $VM_TIMEOUT seconds.
#
# Cache layout ($CACHE, kept across runs; `make clean` removes it with build/):
#   linux-image-*.deb    the one package fetched with apt-get download
#   kernel/              its dpkg -x, written to kernel.tmp then renamed
VM_ERROR=""
VM_ROOT="$VCAN_DIR/initramfs"
VM_INITRD="$VCAN_DIR/initramfs.cpio.gz"
# Modules the bus needs; their dependencies are added from their modinfo.
VM_MODULES="can can-raw can-dev vcan"

vm_fail() {
    VM_ERROR="$*"
    return 1
}

# The kernel package linux-image-amd64 depends on (linux-image-6.1.0-NN-amd64).
vm_kernel_package() {
    apt-cache depends linux-image-amd64 2> /dev/null |
        sed -n 's/^ *|\{0,1\}Depends: \(linux-image-[0-9][^ ]*-amd64\)$/\1/p' | head -n 1
}

vm_fetch_kernel() {
    KDIR="$CACHE/kernel"
    if ls "$KDIR"/boot/vmlinuz-* > /dev/null 2>&1; then
        return 0
    fi
    command -v apt-get > /dev/null || vm_fail "no kernel in $CACHE and no apt-get to fetch one" || return 1
    command -v dpkg > /dev/null || vm_fail "no dpkg to unpack the kernel package" || return 1
    mkdir -p "$CACHE" || vm_fail "cannot create $CACHE" || return 1
    # Absolute: the download below runs in a subshell that cds into it.
    CACHE=$(cd "$CACHE" && pwd) || vm_fail "cannot enter $CACHE" || return 1
    KDIR="$CACHE/kernel"
    local pkg deb
    pkg=$(vm_kernel_package)
    if [ -z "$pkg" ]; then
        echo "INFO: apt-cache does not know linux-image-amd64; running apt-get update" >&2
        apt-get update -qq > /dev/null 2>&1
        pkg=$(vm_kernel_package)
    fi
    [ -n "$pkg" ] || vm_fail "cannot resolve linux-image-amd64's kernel package with apt-cache depends" || return 1
    deb=$(ls "$CACHE"/"$pkg"_*.deb 2> /dev/null | head -n 1)
    if [ -z "$deb" ]; then
        echo "INFO: fetching $pkg once into $CACHE (apt-get download)" >&2
        if ! (cd "$CACHE" && apt-get download "$pkg" > "$CACHE/download.log" 2>&1); then
            # The mirror may have moved on since the package lists were read.
            apt-get update -qq > /dev/null 2>&1
            pkg=$(vm_kernel_package)
            (cd "$CACHE" && apt-get download "$pkg" > "$CACHE/download.log" 2>&1) ||
                vm_fail "apt-get download $pkg failed: $(tail -n 2 "$CACHE/download.log" | tr '\n' ' ')" || return 1
        fi
        deb=$(ls "$CACHE"/"$pkg"_*.deb 2> /dev/null | head -n 1)
        [ -n "$deb" ] || vm_fail "apt-get download $pkg left no .deb in $CACHE" || return 1
    fi
    rm -rf "$KDIR.tmp"
    dpkg -x "$deb" "$KDIR.tmp" || vm_fail "dpkg -x $deb failed" || return 1
    ls "$KDIR.tmp"/boot/vmlinuz-* > /dev/null 2>&1 || vm_fail "$deb holds no boot/vmlinuz-*" || return 1
    mv "$KDIR.tmp" "$KDIR" || vm_fail "cannot rename $KDIR.tmp" || return 1
    rm -f "$deb" # unpacked; the package itself is not needed again
}

# vm_module_file NAME: the module's file under the kernel's tree.
vm_module_file() {
    local n1=$1 n2
    n2=$(echo "$1" | tr '_-' '-_')
    find "$KMODDIR/kernel" \( -name "$n1.ko" -o -name "$n1.ko.*" -o -name "$n2.ko" -o -name "$n2.ko.*" \) | head -n 1
}

# vm_add_module NAME: copy NAME (decompressed) and, first, its dependencies
# into the initramfs; append to modules.order in load order.
vm_add_module() {
    local name=$1 src dst dep
    grep -qx "$name.ko" "$VM_ROOT/modules.order" 2> /dev/null && return 0
    src=$(vm_module_file "$name")
    [ -n "$src" ] || vm_fail "module $name is not in $KMODDIR" || return 1
    dst="$VM_ROOT/lib/modules/$name.ko"
    case "$src" in
    *.ko) cp "$src" "$dst" ;;
    *.ko.xz) xz -dc "$src" > "$dst" ;;
    *.ko.zst) zstd -qdc "$src" > "$dst" ;;
    *.ko.gz) gzip -dc "$src" > "$dst" ;;
    *) false ;;
    esac || vm_fail "cannot copy or decompress $src" || return 1
    # modinfo's depends= from the module's .modinfo strings (no kmod needed).
    for dep in $(tr '\0' '\n' < "$dst" | sed -n 's/^depends=//p' | head -n 1 | tr ',' ' '); do
        vm_add_module "$dep" || return 1
    done
    echo "$name.ko" >> "$VM_ROOT/modules.order"
}

# vm_add_program SRC [DEST]: copy an executable and the shared libraries ldd
# lists, each to the same path inside the initramfs.
vm_add_program() {
    local src=$1 dst=${2:-$1}
    [ -f "$src" ] || vm_fail "program $src not found" || return 1
    mkdir -p "$VM_ROOT$(dirname "$dst")"
    cp -L "$src" "$VM_ROOT$dst" || vm_fail "cannot copy $src" || return 1
    vm_add_libs "$src"
}

# vm_add_libs FILE: the shared libraries ldd lists for FILE (a program or a
# shared object), each to the same path inside the initramfs.
vm_add_libs() {
    local lib
    for lib in $(ldd "$1" 2> /dev/null | sed -n -e 's/.*=> \(\/[^ ]*\) .*/\1/p' -e 's/^[[:space:]]*\(\/[^ ]*\) .*/\1/p'); do
        [ -e "$VM_ROOT$lib" ] && continue
        mkdir -p "$VM_ROOT$(dirname "$lib")"
        cp -L "$lib" "$VM_ROOT$lib" || vm_fail "cannot copy $lib for $1" || return 1
    done
}

# What the Python client's test (suite-py.sh) imports from the venv's
# site-packages: the package and its runtime requirements, python-can and
# cantools with theirs.
VM_PY_PACKAGES="sparky numpy numpy.libs can cantools bitstruct textparser argparse_addons.py
crccheck wrapt packaging typing_extensions.py"

# The venv's place in the VM: not at its host path, which may lie under
# /tmp (a fresh clone's build), where the VM's /init mounts a tmpfs.
VM_PY_VENV=/opt/sparky/venv

# vm_add_python: the venv of SPARKY_PY (its pyvenv.cfg and the interpreter,
# copied) at VM_PY_VENV with VM_PY_PACKAGES in its site-packages, and the
# base installation's standard library without its tests, GUI and build
# parts at its host path, with the shared libraries of every extension
# module.  The VM has no network: all of it is in the initramfs.
vm_add_python() {
    local venv stdlib site vsite p f
    venv=$(cd "$(dirname "$SPARKY_PY")/.." && pwd)
    [ -f "$venv/pyvenv.cfg" ] || vm_fail "$SPARKY_PY is not in a venv (no pyvenv.cfg)" || return 1
    stdlib=$("$SPARKY_PY" -c 'import sysconfig; print(sysconfig.get_path("stdlib"))') &&
        site=$("$SPARKY_PY" -c 'import sysconfig; print(sysconfig.get_path("purelib"))') ||
        vm_fail "$SPARKY_PY does not run" || return 1
    case "$stdlib" in /tmp/*) vm_fail "the standard library $stdlib is under /tmp, which the VM mounts over" || return 1 ;; esac
    case "$site" in "$venv"/*) vsite=$VM_PY_VENV/${site#"$venv"/} ;;
    *) vm_fail "$SPARKY_PY's site-packages $site is not inside its venv $venv" || return 1 ;; esac
    vm_add_program "$SPARKY_PY" "$VM_PY_VENV/bin/python3" || return 1
    cp "$venv/pyvenv.cfg" "$VM_ROOT$VM_PY_VENV/" || vm_fail "cannot copy $venv/pyvenv.cfg" || return 1
    mkdir -p "$VM_ROOT$stdlib" "$VM_ROOT$vsite" || vm_fail "cannot create $VM_ROOT$stdlib" || return 1
    (cd "$stdlib" && tar -cf - --exclude=./test --exclude=./idlelib --exclude=./tkinter \
        --exclude=./ensurepip --exclude=./lib2to3 --exclude=./turtledemo --exclude='./config-*' \
        --exclude=./site-packages .) | (cd "$VM_ROOT$stdlib" && tar -xf -) ||
        vm_fail "cannot copy the standard library $stdlib" || return 1
    for p in $VM_PY_PACKAGES; do
        [ -e "$site/$p" ] || vm_fail "$site/$p is missing (make python)" || return 1
        cp -a "$site/$p" "$VM_ROOT$vsite/" || vm_fail "cannot copy $site/$p" || return 1
    done
    for f in $(find "$stdlib/lib-dynload" -name '*.so') $(cd "$VM_ROOT$vsite" && find . -name '*.so*'); do
        case "$f" in ./*) f="$site/${f#./}" ;; esac
        vm_add_libs "$f" || return 1
    done
}

vm_prepare() {
    local tool
    for tool in qemu-system-x86_64 cpio gzip ldd; do
        command -v "$tool" > /dev/null || vm_fail "no vcan in this kernel and '$tool' is missing for the VM (make deps)" || return 1
    done
    BUSYBOX=$(command -v busybox)
    [ -n "$BUSYBOX" ] || vm_fail "no vcan in this kernel and busybox (busybox-static) is missing for the VM" || return 1
    ldd "$BUSYBOX" > /dev/null 2>&1 && vm_fail "$BUSYBOX is dynamically linked; the VM needs busybox-static" && return 1
    vm_fetch_kernel || return 1
    VMLINUZ=$(ls "$KDIR"/boot/vmlinuz-* | head -n 1)
    KVER=${VMLINUZ##*/vmlinuz-}
    KMODDIR="$KDIR/lib/modules/$KVER"
    [ -d "$KMODDIR/kernel" ] || vm_fail "no modules for $KVER in $KDIR" || return 1

    rm -rf "$VM_ROOT"
    mkdir -p "$VM_ROOT"/{bin,sbin,usr/bin,usr/sbin,lib/modules,proc,sys,dev,tmp,opt/sparky/bin,opt/sparky/tests} ||
        vm_fail "cannot create $VM_ROOT" || return 1
    : > "$VM_ROOT/modules.order"
    cp "$BUSYBOX" "$VM_ROOT/bin/busybox" || vm_fail "cannot copy busybox" || return 1
    local m
    for m in $VM_MODULES; do
        vm_add_module "$m" || return 1
    done
    for tool in candump cansend cangen; do
        local p
        p=$(command -v "$tool") || vm_fail "can-utils' $tool is missing (make deps)" || return 1
        vm_add_program "$p" "/usr/bin/$tool" || return 1
    done
    # util-linux's chrt and coreutils' nice (busybox has neither applet).
    for tool in chrt nice; do
        local p
        p=$(command -v "$tool") || vm_fail "$tool is missing (util-linux / coreutils)" || return 1
        vm_add_program "$p" "/usr/bin/$tool" || return 1
    done
    for tool in "$TOOLS"/*; do
        [ -x "$tool" ] && { vm_add_program "$tool" "/opt/sparky/bin/${tool##*/}" || return 1; }
    done
    if [ -n "$SPARKY_FW" ]; then
        vm_add_program "$SPARKY_FW" /opt/sparky/bin/sparky-fw || return 1
    fi
    if [ -n "$SPARKY_DYN" ]; then
        vm_add_program "$SPARKY_DYN" /opt/sparky/bin/sparky-dyn || return 1
        # The default parameter file where sparky-dyn looks beside its
        # binary (the closed-loop tests' gains and plant need it).
        mkdir -p "$VM_ROOT/opt/sparky/share/sparky-dyn" &&
            cp "${VM_PARAMS:-$HERE/../../data/sparky.params}" "$VM_ROOT/opt/sparky/share/sparky-dyn/sparky.params" ||
            vm_fail "cannot copy the default parameter file" || return 1
    fi
    if [ -n "${SPARKY_PY:-}" ]; then
        vm_add_python || return 1
    fi
    cp "$HERE"/suite*.sh "$HERE"/py_node.py "$VM_ROOT/opt/sparky/tests/" || vm_fail "cannot copy the suite" || return 1
    if [ -n "$DBC" ]; then
        cp "$DBC" "$VM_ROOT/opt/sparky/tests/sparky.dbc" || vm_fail "cannot copy $DBC" || return 1
    fi
    cp "$HERE/vm-init.sh" "$VM_ROOT/init" && chmod 755 "$VM_ROOT/init" || vm_fail "cannot install /init" || return 1
    {
        echo "SPARKY_FW=${SPARKY_FW:+/opt/sparky/bin/sparky-fw}"
        echo "SPARKY_DYN=${SPARKY_DYN:+/opt/sparky/bin/sparky-dyn}"
        echo "DBC_FILE=${DBC:+/opt/sparky/tests/sparky.dbc}"
        echo "SPARKY_PY=${SPARKY_PY:+$VM_PY_VENV/bin/python3}"
    } > "$VM_ROOT/opt/sparky/tests/env" || return 1
    (cd "$VM_ROOT" && find . -print0 | LC_ALL=C sort -z | cpio --null -o -H newc --quiet | gzip -1 > "$VM_INITRD.tmp") ||
        vm_fail "cannot build the initramfs" || return 1
    mv "$VM_INITRD.tmp" "$VM_INITRD" || vm_fail "cannot rename the initramfs" || return 1
    echo "INFO: kernel $KVER, modules $(tr '\n' ' ' < "$VM_ROOT/modules.order"), initramfs $(($(stat -c %s "$VM_INITRD") / 1024)) KiB" >&2
}

vm_boot() {
    # -accel tcg: KVM is present on such machines but hangs.  -no-reboot with
    # panic=-1: a kernel panic ends qemu instead of looping.  No network.
    # -cpu: TCG's default qemu64 lacks SSSE3, SSE4.1/4.2 and POPCNT, which
    # numpy's wheels require (x86-64-v2; without them the Python client's
    # test dies of SIGILL); the tools built here use none of them.
    timeout --kill-after=10 "$VM_TIMEOUT" qemu-system-x86_64 -accel tcg -m 1024 -smp 2 \
        -cpu qemu64,+ssse3,+sse4.1,+sse4.2,+popcnt \
        -display none -monitor none -serial stdio -no-reboot -net none \
        -kernel "$VMLINUZ" -initrd "$VM_INITRD" \
        -append "console=ttyS0 quiet loglevel=3 panic=-1 rdinit=/init" < /dev/null 2>&1
    local rc=$?
    [ $rc -eq 124 ] && echo "FAIL: vm-timeout (the VM ran longer than ${VM_TIMEOUT}s and was killed)"
    return 0
}
