#!/usr/bin/env python3
"""gen_seeds.py - write the hand-made seeds of the fuzz targets' corpora.

The layouts are documented at the top of each fuzz_*.c.  Run from the
repository root: python3 tests/fuzz/gen_seeds.py.  Seeds found by the fuzzer
itself (`make fuzz-merge`) sit beside these in tests/fuzz/corpus/<target>/.
"""
import os
import struct

NOMINAL = 2      # take_real kind: the nominal value
SPECIAL = 5      # take_real kind: a value from the special table (next byte)
RAW = 0          # take_real kind: raw bits


def real_bytes(spec, fmt):
    kind = spec[0]
    if kind == RAW:
        return bytes([RAW]) + struct.pack(fmt, spec[1])
    if kind == SPECIAL:
        return bytes([SPECIAL, spec[1]])
    return bytes([kind])


def lib_case(fmt, fields=None, flip=0, theta=(NOMINAL,), phi=(NOMINAL,), torque=(NOMINAL,),
             a=(NOMINAL,), direction=2, mode=0, x=(NOMINAL,)):
    fields = fields or [(NOMINAL,)] * 15
    out = bytearray()
    for f in fields:
        out += real_bytes(f, fmt)
    out.append(flip)
    for v in (theta, phi, torque, a):
        out += real_bytes(v, fmt)
    out.append(direction)
    out.append(mode)
    out += real_bytes(x, fmt)
    return bytes(out)


def write(target, name, data):
    d = os.path.join('tests', 'fuzz', 'corpus', target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, 'seed-' + name), 'wb') as f:
        f.write(data)


def lib_seeds(target, fmt):
    write(target, 'empty', b'')
    for m in range(3):
        for dname, d in (('backward', 0), ('rest', 1), ('forward', 2)):
            write(target, f'nominal-{dname}-mode{m}',
                  lib_case(fmt, direction=d, mode=m))
    write(target, 'nominal-eq6-plus', lib_case(fmt, flip=1))
    write(target, 'theta-singular', lib_case(fmt, theta=(RAW, 0.0)))
    write(target, 'theta-nan', lib_case(fmt, theta=(RAW, float('nan'))))
    write(target, 'torque-huge', lib_case(fmt, torque=(RAW, 1e7)))
    write(target, 'torque-over-limit', lib_case(fmt, torque=(RAW, 45.0)))
    write(target, 'mode-out-of-range', lib_case(fmt, mode=0x80) + struct.pack('<i', 7))
    write(target, 'dir-out-of-range', lib_case(fmt, direction=0x80) + struct.pack('<i', -5))
    bad = [(NOMINAL,)] * 15
    bad[0] = (RAW, -1.0)
    write(target, 'mass-negative', lib_case(fmt, fields=bad))
    bad = [(NOMINAL,)] * 15
    bad[10] = (RAW, 0.3)
    write(target, 'contact-off-face', lib_case(fmt, fields=bad))
    bad = [(NOMINAL,)] * 15
    bad[13] = (RAW, float('inf'))
    write(target, 'tmax-inf', lib_case(fmt, fields=bad))
    write(target, 'trig-edge', lib_case(fmt, x=(RAW, 4096.0)))


def fw_seeds(target):
    """Event sequences for fuzz_fw.c (layout at the top of that file)."""
    hdr = bytes([0x00, 0x00, 0x00]) + bytes(4)       # node 1, 1000 Hz, zero-torque timeout
    ramp_hdr = bytes([0x00, 0x00, 0x01]) + bytes(4)  # ... controlled-stop timeout
    # Command: torque mode, push, forward; setpoint u16 (0.01 N*m); theta 1.5, phi 0.1
    def cmd(torque_cNm):
        return bytes([3, 0x11, 0x01]) + struct.pack('<h', torque_cNm) + bytes([150, 50])
    ticks = lambda n: bytes([0] * n)
    write(target, 'empty', b'')
    write(target, 'boot', hdr + ticks(3))
    write(target, 'active-watchdog-estop-clear',
          hdr + ticks(1) + cmd(1000) + ticks(5) + bytes([2, 0xFF, 0xFF]) + ticks(1) +
          bytes([7]) + ticks(1) + bytes([6]) + ticks(1) + bytes([19]) + ticks(2))
    write(target, 'estop-broadcast-while-active', hdr + ticks(1) + cmd(1500) + ticks(2) + bytes([18]) + ticks(2))
    write(target, 'ramp', ramp_hdr + ticks(1) + cmd(2500) + ticks(3) + bytes([2, 0x40, 0x06]) + ticks(40))
    write(target, 'accel-mode', hdr + ticks(1) + bytes([3, 0x12, 0x01, 0xF4, 0x01, 150, 50]) + ticks(4))
    write(target, 'seq-back', hdr + ticks(1) + cmd(500) + ticks(1) +
          bytes([3, 0x51, 0x00, 0x00]) + ticks(2))       # explicit seq 0 after 1: jumps back
    write(target, 'flood-other-node', hdr + ticks(1) + cmd(500) +
          bytes([11, 200, 0x45, 0x00]) + bytes(8) + ticks(3))
    write(target, 'flood-own-commands', hdr + ticks(1) + cmd(500) +
          bytes([11, 120, 0x23, 0x00]) + bytes(8) + bytes([6]) + ticks(3))
    write(target, 'raw-bad-frames', hdr + ticks(1) +
          bytes([5, 0x23, 0x00, 0x14]) + bytes(8) +          # dlc 4
          bytes([5, 0x1f, 0x00, 0x00]) + bytes(8) +          # unknown command id
          bytes([5, 0x23, 0x00, 0x60 | 0x20]) + bytes(8) + bytes([1, 0]) +  # 29-bit id
          ticks(2))
    write(target, 'param-set-get', hdr + ticks(1) +
          bytes([8, 13, 0xA0, 0xF4, 0x01]) +                  # T_max = 5
          bytes([8, 0, 0, 0x00, 0x00, 0xc0, 0x7f]) +          # m1 = NaN (raw bits)
          bytes([9 + 12 + 4]) + bytes([13]) + bytes([9, 0]) + ticks(3))
    write(target, 'bus-off-and-tx-fail', hdr + ticks(1) + cmd(800) + ticks(1) +
          bytes([10, 0x03]) + ticks(2) + bytes([10, 0x01]) + ticks(1) + bytes([7]) + ticks(2))


def cli_seeds():
    """Texts for fuzz_cli.c: cli_params (first byte: 0 file, 1 --set, 2 number,
    3 --vary) and cli_profile (the CSV itself)."""
    with open(os.path.join('data', 'sparky.params'), 'rb') as f:
        params = f.read()
    write('cli_params', 'file-default', b'\x00' + params)
    write('cli_params', 'file-duplicate', b'\x00' + params + b'm1 = 2\n')
    write('cli_params', 'file-unknown-key', b'\x00' + params + b'm9 = 2\n')
    write('cli_params', 'file-section', b'\x00[robot]\n' + params)
    write('cli_params', 'file-nan', b'\x00' + params.replace(b'm1 = 1.5', b'm1 = nan'))
    write('cli_params', 'file-missing', b'\x00m1 = 1.5\n')
    write('cli_params', 'file-text-value', b'\x00' + params.replace(b'M = 15.0', b'M = heavy'))
    write('cli_params', 'file-long-line', b'\x00m1 = ' + b'1' * 300 + b'\n')
    write('cli_params', 'file-crlf', b'\x00' + params.replace(b'\n', b'\r\n'))
    # Overlays: 'base = default' (the shipped set) or a file, then only keys.
    write('cli_params', 'base-default', b'\x00# small override\nbase = default\nM = 20\n')
    write('cli_params', 'base-default-only', b'\x00base = default\n')
    write('cli_params', 'base-after-key', b'\x00M = 20\nbase = default\n')
    write('cli_params', 'base-twice', b'\x00base = default\nbase = default\n')
    write('cli_params', 'base-empty', b'\x00base =\nM = 20\n')
    write('cli_params', 'base-missing-file', b'\x00base = no-such.params\nM = 20\n')
    write('cli_params', 'base-nan', b'\x00base = default\nM = nan\n')
    write('cli_params', 'base-duplicate-key', b'\x00base = default\nM = 20\nM = 21\n')
    write('cli_params', 'base-unknown-key', b'\x00base = default\nm9 = 1\n')
    for name, text in (('set-ok', b'\x01m1=2.5'), ('set-nan', b'\x01T_max=nan'),
                       ('set-unknown', b'\x01x=1'), ('set-no-eq', b'\x01m1'),
                       ('set-hex', b'\x01g=0x1.3p3'), ('num-ok', b'\x02 1.5 '),
                       ('num-overflow', b'\x021e400'), ('num-trailing', b'\x021.5x'),
                       ('num-inf', b'\x02-inf'), ('num-empty', b'\x02  '),
                       ('vary-ok', b'\x03theta=0.2:1.4:60'), ('vary-one', b'\x03torque=3:3:1'),
                       ('vary-zero', b'\x03a=1:2:0'),
                       ('vary-fields', b'\x03a=1:2')):
        write('cli_params', name, text)
    hdr = b't,torque,theta,phi\n'
    write('cli_profile', 'ok', hdr + b'0,10,0.9,0.1\n1,12,0.9,0.1\n2.5,5,1.2,0\n')
    write('cli_profile', 'comments-order', b'# profile\n\nphi, theta ,t,torque\n0.1,0.9,0,10\r\n')
    write('cli_profile', 'not-increasing', hdr + b'0,1,1,0\n0,1,1,0\n')
    write('cli_profile', 'bad-number', hdr + b'0,x,1,0\n')
    write('cli_profile', 'missing-field', hdr + b'0,1,1\n')
    write('cli_profile', 'extra-field', hdr + b'0,1,1,0,5\n')
    write('cli_profile', 'no-rows', hdr)
    write('cli_profile', 'bad-header', b't,torque,theta\n')
    write('cli_profile', 'dup-column', b't,t,theta,phi\n')
    write('cli_profile', 'empty', b'')
    vhdr = b't,v,theta,phi\n'  # velocity profiles (--track-profile): the same parser, the other kind
    write('cli_profile', 'velocity-ok', vhdr + b'0,0,1.2,0.3\n1,0.4,1.2,0.3\n3,0.4,1.35,0.4\n4,0,1.35,0.4\n')
    write('cli_profile', 'velocity-tiny-step', vhdr + b'0,0,1,0\n5e-324,1e6,1,0\n')
    write('cli_profile', 'velocity-one-knot', b'v,phi,theta,t\n0.3,0,1,2\n')
    # Angles: theta in (0, pi) with sin(theta) >= 1e-3, phi in (-pi/2, pi/2).
    # Refused: degrees by mistake, an end of the range, a singular theta.
    write('cli_profile', 'theta-degrees', hdr + b'0,1,1,0\n1,1,70,0\n')
    write('cli_profile', 'phi-degrees', hdr + b'0,1,1,-20\n')
    write('cli_profile', 'theta-zero', hdr + b'0,1,0,0\n')
    write('cli_profile', 'theta-singular', vhdr + b'0,0,1,0\n1,0,3.1415,0\n')
    write('cli_profile', 'phi-half-pi', hdr + b'0,1,1,1.5708\n')
    # Accepted near the ends, and multi-knot profiles in range (fuzzer-found
    # seeds of this shape had theta 9 or 0, which is now refused at once).
    write('cli_profile', 'angles-near-ends', hdr + b'0,0,0.0010000002,-1.5707\n1,1,3.1405926,1.5707\n')
    write('cli_profile', 'knots-in-range', hdr + b'0,0,1,1\n1,1,0.5,1\n2,1,2,0.5\n8,0,3,0\n')
    write('cli_profile', 'order-tabs-in-range', b'phi,theta,t,torque\n0,1,0,\t\t\t\t0\n')


def regress_seeds():
    """Regression inputs of lib issues found by fuzzing (tests/fuzz/regress/)."""
    d = os.path.join('tests', 'fuzz', 'regress', 'lib')
    os.makedirs(d, exist_ok=True)
    f = [(NOMINAL,)] * 15
    f[5] = (RAW, 1e-22)   # l2: the contact lever vanishes against the other lengths
    with open(os.path.join(d, 'l2-tiny-residual'), 'wb') as out:
        out.write(lib_case('<d', fields=f, direction=2, mode=2))
    d = os.path.join('tests', 'fuzz', 'regress', 'cli_params')
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, 'vary-overflow'), 'wb') as out:
        out.write(b'\x03a=-1e308:1e308:5')
    d = os.path.join('tests', 'fuzz', 'regress', 'cli_profile')
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, 'interp-overflow'), 'wb') as out:
        out.write(b't,torque,theta,phi\n0,-1e308,1,0\n1,1e308,1,0\n')
    # Firmware: ParamSet lowers T_max during the controlled stop (fixed in
    # firmware core 449d770; the ramp must stay within the T_max in force).
    for t in ('fw', 'fw_f32'):
        d = os.path.join('tests', 'fuzz', 'regress', t)
        os.makedirs(d, exist_ok=True)
        with open(os.path.join(d, 'ramp-after-tmax-lowered'), 'wb') as out:
            out.write(bytes([0x00, 0x00, 0x01]) + bytes(4) + bytes([0]) +
                      bytes([3, 0x11, 0x01, 0xC4, 0x09, 150, 50]) + bytes(3) +
                      bytes([2, 0x40, 0x06, 8, 13, 0xA0, 0xF4, 0x01]) + bytes(5))


if __name__ == '__main__':
    regress_seeds()
    lib_seeds('lib', '<d')
    lib_seeds('lib_f32', '<f')
    fw_seeds('fw')
    fw_seeds('fw_f32')
    cli_seeds()
