/*
 * fuzz_common.h - shared pieces of the libFuzzer targets (tests/fuzz/).
 *
 * A target defines LLVMFuzzerTestOneInput() and checks its invariants with
 * FUZZ_REQUIRE: a violated invariant prints what failed and aborts, which
 * libFuzzer records as a crash (and the standalone regression driver,
 * fuzz_main.c, as a failed input).  The reader hands out the fuzz bytes;
 * once they run out it hands out zeros, so every input decodes to a whole
 * case and short inputs stay meaningful.
 */
#ifndef SPARKY_FUZZ_COMMON_H
#define SPARKY_FUZZ_COMMON_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/** Abort with a message when an invariant fails (never compiled out). */
#define FUZZ_REQUIRE(cond, ...)                                                                    \
  do {                                                                                             \
    if (!(cond)) {                                                                                 \
      fprintf(stderr, "%s:%d: invariant failed: %s\n  ", __FILE__, __LINE__, #cond);               \
      fprintf(stderr, __VA_ARGS__);                                                                \
      fputc('\n', stderr);                                                                         \
      abort();                                                                                     \
    }                                                                                              \
  } while (0)

/** Cursor over the fuzz input. */
typedef struct fuzz_reader {
  const uint8_t *p;
  size_t n;
} fuzz_reader;

static inline fuzz_reader fuzz_reader_init(const uint8_t *data, size_t size) {
  fuzz_reader r;
  r.p = data;
  r.n = size;
  return r;
}

/** Copy len bytes into dst; bytes past the end of the input read as 0. */
static inline void fuzz_take(fuzz_reader *r, void *dst, size_t len) {
  size_t k = len < r->n ? len : r->n;
  memset(dst, 0, len);
  if (k > 0) {
    memcpy(dst, r->p, k);
    r->p += k;
    r->n -= k;
  }
}

static inline uint8_t fuzz_u8(fuzz_reader *r) {
  uint8_t b;
  fuzz_take(r, &b, 1);
  return b;
}

static inline uint16_t fuzz_u16(fuzz_reader *r) {
  uint8_t b[2];
  fuzz_take(r, b, 2);
  return (uint16_t)(b[0] | (b[1] << 8));
}

static inline uint32_t fuzz_u32(fuzz_reader *r) {
  uint8_t b[4];
  fuzz_take(r, b, 4);
  return (uint32_t)b[0] | ((uint32_t)b[1] << 8) | ((uint32_t)b[2] << 16) | ((uint32_t)b[3] << 24);
}

#endif
