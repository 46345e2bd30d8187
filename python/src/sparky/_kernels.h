/*
 * _kernels.h - the array loops of the extension (_kernels.c), declared for
 * both precisions: sk_d_* over libsparky (double), sk_f_* over
 * libsparky_f32 (float).  Arrays are contiguous; void * stands for
 * sparky_real of the precision named (this header must not include
 * sparky.h, which fixes one precision per translation unit).
 */
#ifndef SPARKY_PY_KERNELS_H
#define SPARKY_PY_KERNELS_H

#include <stddef.h>
#include <stdint.h>

/** Parameter values in sparky_params' field order (as doubles). */
#define KPARAM_COUNT 15
/** Values of a state given to the residuals: a, N_x, N_y, F_Wx, F_Wy, F_Lx,
 *  F_Ly, F_Ox, F_Oy, x_p, h_L. */
#define KSTATE_COUNT 11

/** One field of a result row: its name (the CLI's column), its kind ('f'
 *  sparky_real, 'u' uint32, 'i' int32, 'b' uint8 used as a bool) and its
 *  byte offset.  Tables end with a NULL name. */
typedef struct kfield {
  const char *name;
  char kind;
  size_t offset;
} kfield;

/** Row kinds: forward's state, torque_range's, envelope's, push_pull's,
 *  residuals', and inverse's (torque then a state row). */
enum { KIND_STATE = 0, KIND_RANGE, KIND_ENVELOPE, KIND_PUSH_PULL, KIND_RESIDUALS, KIND_INVERSE };

/** A strided loop (forward .. push_pull below): n points; data holds a
 *  pointer to each input (theta, phi, then torque or accel where the kind
 *  has a third) and last the first result row; stride the byte step of each
 *  between points (0: the same value for every point, as numpy broadcasts).
 *  Inputs are sparky_real of the precision, aligned; rows are the kind's.
 *  Returns the OR of the points' flags.  No Python calls: runs without the
 *  GIL.  dir and mode are ignored by push_pull (it compares the modes). */
typedef uint32_t (*kloop)(const void *model, char *const data[], const ptrdiff_t stride[], size_t n,
                          int dir, int mode);

#define SK_DECLARE(P)                                                                              \
  const kfield *sk_##P##_fields(int kind, size_t *itemsize);                                       \
  size_t sk_##P##_inverse_torque_offset(void);                                                     \
  size_t sk_##P##_inverse_state_offset(void);                                                      \
  size_t sk_##P##_inverse_itemsize(void);                                                          \
  size_t sk_##P##_model_size(void);                                                                \
  size_t sk_##P##_real_size(void);                                                                 \
  uint32_t sk_##P##_model_init(void *model, const double v[KPARAM_COUNT], int *first_error);       \
  const char *sk_##P##_error_name(int code);                                                       \
  const char *sk_##P##_flag_name(uint32_t bit);                                                    \
  const char *sk_##P##_mode_name(int mode);                                                        \
  uint32_t sk_##P##_forward(const void *model, char *const data[], const ptrdiff_t stride[],       \
                            size_t n, int dir, int mode);                                          \
  uint32_t sk_##P##_inverse(const void *model, char *const data[], const ptrdiff_t stride[],       \
                            size_t n, int dir, int mode);                                          \
  uint32_t sk_##P##_torque_range(const void *model, char *const data[], const ptrdiff_t stride[],  \
                                 size_t n, int dir, int mode);                                     \
  uint32_t sk_##P##_envelope(const void *model, char *const data[], const ptrdiff_t stride[],      \
                             size_t n, int dir, int mode);                                         \
  uint32_t sk_##P##_push_pull(const void *model, char *const data[], const ptrdiff_t stride[],     \
                              size_t n, int dir, int mode);                                        \
  void sk_##P##_residuals(const void *model, const void *theta, const void *phi,                   \
                          const void *torque, const void *state, size_t n, int dir, void *rows);

SK_DECLARE(d)
SK_DECLARE(f)

#ifdef SPARKY_SINGLE
#define KNAME(x) sk_f_##x
#else
#define KNAME(x) sk_d_##x
#endif

#endif
