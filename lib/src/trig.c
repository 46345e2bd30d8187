/*
 * trig.c - fixed-cost sin and cos (the kernel is in trig.h).
 */
#include "trig.h"

void sparky_sincos(sparky_real x, sparky_real *s, sparky_real *c) { sp_sincos(x, s, c); }

sparky_real sparky_sin(sparky_real x) {
  sparky_real s, c;
  sparky_sincos(x, &s, &c);
  return s;
}

sparky_real sparky_cos(sparky_real x) {
  sparky_real s, c;
  sparky_sincos(x, &s, &c);
  return c;
}

sparky_real sparky_precision(void) {
#if SPARKY_REAL_IS_FLOAT
  return SP_R(1e-6);
#else
  return SP_R(2e-15);
#endif
}
