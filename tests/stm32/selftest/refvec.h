/*
 * refvec.h - the library's reference vectors: a fixed list of inputs run
 * through the hot-path functions of the single-precision build, every output
 * handed to a callback as raw bits.
 *
 * The same refvec.c runs on the host (gen_expected.c, linked with
 * libsparky_f32.a, writes the expected bits as C) and on the emulated
 * Cortex-M4F (selftest.c compares against them).  Both evaluate IEEE-754
 * single precision with round-to-nearest, no fused multiply-add
 * (-ffp-contract=off), no flush-to-zero (Cortex-M4 FPSCR reset value), so the
 * expected difference is 0 ulps; the self-test allows REFVEC_ULP_TOLERANCE.
 */
#ifndef REFVEC_H
#define REFVEC_H

#ifndef SPARKY_SINGLE
#define SPARKY_SINGLE 1
#endif
#include <stdint.h>

#include "sparky/sparky.h"

/** Allowed distance in units in the last place between host and MCU
 *  results (flag words and integers must match exactly). */
#define REFVEC_ULP_TOLERANCE 0u

/** Called once per output value, in a fixed order.  group: "sincos",
 *  "forward", ...; index: the case number in the group; field: the output's
 *  name; is_float: 1 if bits is a float's bit pattern, 0 for flags/integers. */
typedef void (*refvec_emit_fn)(void *ctx, const char *group, unsigned index, const char *field,
                               uint32_t bits, int is_float);

/** Run every case with parameters p (data/sparky.params); returns the number
 *  of values emitted. */
unsigned refvec_run(const sparky_params *p, refvec_emit_fn emit, void *ctx);

#endif
