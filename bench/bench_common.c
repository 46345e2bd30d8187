/* bench_common.c - parameter loading, inputs, clock and medians for bench/. */
#define _POSIX_C_SOURCE 200809L
#include "bench_common.h"

#include <ini.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

struct key_slot {
  const char *key;
  size_t offset;
};

#define SLOT(k, f)                                                                                 \
  { k, offsetof(bench_params, f) }
static const struct key_slot slots[] = {
    SLOT("m1", m1),     SLOT("m2", m2),       SLOT("M", M),
    SLOT("r1", r1),     SLOT("r2", r2),       SLOT("l2", l2),
    SLOT("mu3", mu3),   SLOT("g", g),         SLOT("e_x", e_x),
    SLOT("e_y", e_y),   SLOT("l_L", l_L),     SLOT("mu_w", mu_w),
    SLOT("mu_L", mu_L), SLOT("T_max", T_max), SLOT("eq6_inertia", eq6_inertia)};
#define NSLOTS (sizeof slots / sizeof slots[0])

struct load_ctx {
  bench_params *p;
  unsigned seen[NSLOTS];
  int bad;
};

/* inih handler: one key = value line.  inih leaves a trailing "# ..." comment
 * in the value (its inline comment prefix is ';'), so the number must be
 * followed by nothing or by a '#' comment. */
static int on_line(void *user, const char *section, const char *name, const char *value) {
  struct load_ctx *c = user;
  size_t i;
  if (section[0] != '\0') {
    fprintf(stderr, "bench: unexpected section [%s]\n", section);
    c->bad = 1;
    return 0;
  }
  for (i = 0; i < NSLOTS; i++) {
    if (strcmp(name, slots[i].key) == 0) {
      char *end = NULL;
      double v = strtod(value, &end);
      while (end != NULL && (*end == ' ' || *end == '\t'))
        end++;
      if (end == value || end == NULL || (*end != '\0' && *end != '#') || !isfinite(v)) {
        fprintf(stderr, "bench: key %s: not a number: '%s'\n", name, value);
        c->bad = 1;
        return 0;
      }
      *(double *)(void *)((char *)c->p + slots[i].offset) = v;
      c->seen[i]++;
      return 1;
    }
  }
  fprintf(stderr, "bench: unknown key '%s'\n", name);
  c->bad = 1;
  return 0;
}

int bench_load_params(const char *path, bench_params *p) {
  struct load_ctx c;
  size_t i;
  memset(&c, 0, sizeof c);
  memset(p, 0, sizeof *p);
  c.p = p;
  int rc = ini_parse(path, on_line, &c);
  if (rc < 0) {
    fprintf(stderr, "bench: cannot read %s\n", path);
    return -1;
  }
  if (rc > 0 || c.bad) {
    fprintf(stderr, "bench: %s: error on line %d\n", path, rc);
    return -1;
  }
  for (i = 0; i < NSLOTS; i++) {
    if (c.seen[i] != 1u) {
      fprintf(stderr, "bench: %s: key %s appears %u times (must be once)\n", path, slots[i].key,
              c.seen[i]);
      return -1;
    }
  }
  return 0;
}

/* splitmix64: a fixed, portable sequence. */
static uint64_t next_u64(uint64_t *s) {
  uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

static double uniform(uint64_t *s, double lo, double hi) {
  return lo + (hi - lo) * ((double)(next_u64(s) >> 11) * 0x1.0p-53);
}

void bench_make_inputs(bench_input *in, size_t n, uint64_t seed) {
  uint64_t s = seed;
  size_t i;
  for (i = 0; i < n; i++) {
    in[i].theta_rad = uniform(&s, 1.1, 1.4);
    in[i].phi_rad = uniform(&s, -0.1, 0.2);
    in[i].torque_Nm = uniform(&s, -20.0, 20.0);
    in[i].dir = (i % 8u == 6u) ? -1 : (i % 8u == 7u) ? 0 : 1;
    in[i].mode = 0;
  }
}

double bench_now_ns(void) {
  struct timespec ts;
  /* Thread CPU time: the machine is shared and oversubscribed, and wall time
   * would count the periods this thread waits for a core. */
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) {
    perror("clock_gettime");
    exit(2);
  }
  return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

double bench_median(double *v, size_t n) {
  qsort(v, n, sizeof *v, cmp_double);
  return (n % 2u) ? v[n / 2u] : 0.5 * (v[n / 2u - 1u] + v[n / 2u]);
}
