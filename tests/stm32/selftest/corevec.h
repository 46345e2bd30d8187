/*
 * corevec.h - the firmware core (firmware/core) run through a scripted
 * sequence of CAN frames with a fake hardware layer (a scripted clock at the
 * tick period, a frame queue, recorded output): every frame the core sends
 * and the torque of every tick are emitted as bits, like refvec.h.  Run on
 * the host (gen_expected.c, the core built for the host in single precision)
 * and on the emulated Cortex-M4F (selftest.c compares).
 */
#ifndef COREVEC_H
#define COREVEC_H

#include "refvec.h"

struct fw_core;

/** Called to run one tick (the default calls fw_core_tick); the icount
 *  mode substitutes a measuring one.  tick is the scenario's tick number. */
typedef void (*corevec_tick_fn)(void *ctx, struct fw_core *core, unsigned tick);

/** Ticks in the scenario (at 1 kHz). */
#define COREVEC_TICKS 400u

/** Run the scenario; returns the number of values emitted.  tick_fn may be
 *  NULL (plain fw_core_tick). */
unsigned corevec_run(refvec_emit_fn emit, void *ctx, corevec_tick_fn tick_fn, void *tick_ctx);

#endif
