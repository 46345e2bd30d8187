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


def regress_seeds():
    """Regression inputs of lib issues found by fuzzing (tests/fuzz/regress/)."""
    d = os.path.join('tests', 'fuzz', 'regress', 'lib')
    os.makedirs(d, exist_ok=True)
    f = [(NOMINAL,)] * 15
    f[5] = (RAW, 1e-22)   # l2: the contact lever vanishes against the other lengths
    with open(os.path.join(d, 'l2-tiny-residual'), 'wb') as out:
        out.write(lib_case('<d', fields=f, direction=2, mode=2))


if __name__ == '__main__':
    regress_seeds()
    lib_seeds('lib', '<d')
    lib_seeds('lib_f32', '<f')
