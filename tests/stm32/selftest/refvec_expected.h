/* refvec_expected.h - the generated expected values (build/firmware/gen/refvec_expected.c). */
#ifndef REFVEC_EXPECTED_H
#define REFVEC_EXPECTED_H

#include "refvec.h"

/** data/sparky.params as read on the host. */
extern const sparky_params refvec_params;
/** Bits of every reference value, in refvec_run()'s order. */
extern const uint32_t refvec_expected[];
extern const unsigned refvec_expected_count;
/** Bits of every value of the core's scripted run (corevec.h), host build. */
extern const uint32_t corevec_expected[];
extern const unsigned corevec_expected_count;

#endif
