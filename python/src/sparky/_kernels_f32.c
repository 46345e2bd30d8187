/* _kernels_f32.c - _kernels.c over libsparky_f32 (float, as the microcontroller computes). */
#define SPARKY_SINGLE 1
#include "_kernels.c"
