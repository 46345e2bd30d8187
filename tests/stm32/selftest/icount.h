/* icount.h - instruction counts per call of the library's hot path on the
 * emulated Cortex-M4F (see icount.c). */
#ifndef ICOUNT_H
#define ICOUNT_H

#include "refvec.h"

/** Measure and print "icount FUNCTION CASE N" lines and one summary line per
 *  function ("icount-summary FUNCTION N same|VARIES min max cases"); returns
 *  0 if every function executed the same count for every input, 1 if not,
 *  2 if the counter is not usable (not run under -icount). */
int icount_run(const sparky_params *p);

/** After icount_run's calibration: instructions executed by fn(ctx) (the
 *  body of fn beyond an empty function of the same shape). */
uint32_t icount_instructions(void (*fn)(void *ctx), void *ctx);

#endif
