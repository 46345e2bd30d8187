/* refvec_expected.h - the generated expected values (build/firmware/gen/refvec_expected.c). */
#ifndef REFVEC_EXPECTED_H
#define REFVEC_EXPECTED_H

#include "refvec.h"

/** data/sparky.params as read on the host. */
extern const sparky_params refvec_params;
/** Bits of every reference value, in refvec_run()'s order. */
extern const uint32_t refvec_expected[];
extern const unsigned refvec_expected_count;

#endif
