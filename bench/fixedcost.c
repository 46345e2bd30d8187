/*
 * fixedcost.c - one call of a HOT library function per input case, each
 * followed by a callgrind statistics dump, so that bench/fixedcost.sh can
 * read the instructions each call executed (the header promises the same
 * count for every input, NaN, singular and invalid ones included).
 *
 * Usage (under callgrind, see fixedcost.sh):
 *   valgrind --tool=callgrind --collect-atstart=no --toggle-collect=SYMBOL \
 *     bench_fixedcost[_f32] FUNCTION
 * FUNCTION: forward model_forward linearize inverse torque_range envelope push_pull params_check
 * sincos (model_forward: the sparky_model is made before the measured call)
 * Without valgrind it just runs the calls and checks the flags are as expected,
 * which is what the smoke test does.  Compiled once per precision.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <valgrind/callgrind.h>

#include "sparky/sparky.h"

struct fc_case {
  const char *name;
  sparky_input in;
  int dir, mode;
  int params;      /* 0 default, 1 invalid mass, 2 NaN parameter, 3 jamming friction */
  uint32_t expect; /* flags sparky_forward must raise (at least) */
};

static sparky_params params_of(int which) {
  sparky_params p = {(sparky_real)1.5,  (sparky_real)20.0, (sparky_real)15.0, (sparky_real)0.1,
                     (sparky_real)0.35, (sparky_real)0.6,  (sparky_real)0.4,  (sparky_real)9.81,
                     (sparky_real)0.4,  (sparky_real)0.4,  (sparky_real)0.1,  (sparky_real)0.9,
                     (sparky_real)0.5,  (sparky_real)30.0, (sparky_real)-1.0};
  if (which == 1)
    p.m1_kg = (sparky_real)-1.0;
  if (which == 2)
    p.r2_m = (sparky_real)NAN;
  if (which == 3)
    p.mu3 = (sparky_real)100.0;
  return p;
}

#define R(x) ((sparky_real)(x))
static const struct fc_case cases[] = {
    {"normal-forward", {R(1.2), R(0.05), R(10.0)}, 1, 0, 0, 0u},
    {"normal-backward", {R(1.2), R(0.05), R(-10.0)}, -1, 0, 0, 0u},
    {"at-rest", {R(1.2), R(0.05), R(0.5)}, 0, 0, 0, 0u},
    {"lift-push", {R(1.0), R(-0.05), R(15.0)}, 1, 1, 0, 0u},
    {"lift-pull", {R(1.0), R(0.1), R(-15.0)}, -1, 2, 0, 0u},
    {"violations", {R(0.3), R(0.8), R(29.0)}, 1, 0, 0, 0u},
    {"theta-NaN", {R(NAN), R(0.05), R(10.0)}, 1, 0, 0, SPARKY_FLAG_INPUT},
    {"torque-inf", {R(1.2), R(0.05), R(INFINITY)}, 1, 0, 0, SPARKY_FLAG_INPUT},
    {"phi-huge", {R(1.2), R(1e9), R(10.0)}, 1, 0, 0, SPARKY_FLAG_INPUT},
    {"theta-0-singular", {R(0.0), R(0.05), R(10.0)}, 1, 0, 0, SPARKY_FLAG_GEOMETRY},
    {"theta-pi-singular", {R(3.14159265358979), R(0.0), R(10.0)}, 1, 0, 0, SPARKY_FLAG_GEOMETRY},
    {"subnormal", {R(1e-40), R(1e-40), R(1e-40)}, 1, 0, 0, SPARKY_FLAG_GEOMETRY},
    {"bad-enums", {R(1.2), R(0.05), R(10.0)}, 7, 9, 0, SPARKY_FLAG_INPUT},
    {"params-mass", {R(1.2), R(0.05), R(10.0)}, 1, 0, 1, SPARKY_FLAG_PARAMS},
    {"params-NaN", {R(1.2), R(0.05), R(10.0)}, 1, 0, 2, SPARKY_FLAG_PARAMS},
    {"ill-posed", {R(1.2), R(0.05), R(-10.0)}, -1, 0, 3, SPARKY_FLAG_ILL_POSED},
};
#define NCASES (sizeof cases / sizeof cases[0])

/* Keeps results alive. */
static volatile sparky_real g_sink;

static int run(const char *fn, const struct fc_case *c, uint32_t *flags) {
  sparky_params p = params_of(c->params);
  sparky_direction d = (sparky_direction)c->dir;
  sparky_mode m = (sparky_mode)c->mode;
  if (strcmp(fn, "forward") == 0) {
    sparky_state st;
    *flags = sparky_forward(&p, &c->in, d, m, &st);
    g_sink = st.a_mps2;
  } else if (strcmp(fn, "model_forward") == 0) {
    sparky_model model;
    sparky_state st;
    sparky_model_init(&model, &p);
    *flags = sparky_model_forward(&model, &c->in, d, m, &st);
    g_sink = st.a_mps2;
  } else if (strcmp(fn, "linearize") == 0) {
    sparky_linear lin;
    *flags = sparky_linearize(&p, &c->in, d, m, &lin);
    g_sink = lin.a.c1;
  } else if (strcmp(fn, "inverse") == 0) {
    sparky_real T;
    *flags = sparky_inverse(&p, &c->in, d, R(0.5), &T);
    g_sink = T;
  } else if (strcmp(fn, "torque_range") == 0) {
    sparky_torque_interval r;
    *flags = sparky_torque_range(&p, &c->in, d, m, &r);
    g_sink = r.hi_Nm;
  } else if (strcmp(fn, "envelope") == 0) {
    sparky_envelope_result e;
    *flags = sparky_envelope(&p, &c->in, d, m, &e);
    g_sink = e.a_mps2;
  } else if (strcmp(fn, "push_pull") == 0) {
    sparky_strategy_comparison cmp;
    *flags = sparky_push_pull(&p, &c->in, &cmp);
    g_sink = cmp.gain_mps2[0];
  } else if (strcmp(fn, "sincos") == 0) {
    sparky_real sn, cs;
    sparky_sincos(c->in.theta_rad, &sn, &cs);
    g_sink = sn + cs;
    *flags = 0u;
  } else if (strcmp(fn, "params_check") == 0) {
    *flags = sparky_params_check(&p);
  } else {
    return -1;
  }
  return 0;
}

int main(int argc, char **argv) {
  size_t i;
  int bad = 0;
  if (argc != 2) {
    fprintf(stderr,
            "usage: %s "
            "forward|model_forward|linearize|inverse|torque_range|envelope|push_pull|params_check|"
            "sincos\n",
            argv[0]);
    return 2;
  }
  for (i = 0; i < NCASES; i++) {
    uint32_t flags = 0;
    if (run(argv[1], &cases[i], &flags) != 0) {
      fprintf(stderr, "%s: unknown function '%s'\n", argv[0], argv[1]);
      return 2;
    }
    CALLGRIND_DUMP_STATS_AT(cases[i].name);
    /* The flags check only applies to forward (other functions report other sets). */
    int is_forward = strcmp(argv[1], "forward") == 0 || strcmp(argv[1], "model_forward") == 0;
    if (is_forward && (flags & cases[i].expect) != cases[i].expect) {
      fprintf(stderr, "%s: case %s: flags 0x%x lack 0x%x\n", argv[0], cases[i].name,
              (unsigned)flags, (unsigned)cases[i].expect);
      bad++;
    }
    if (is_forward && cases[i].expect == 0u && (flags & SPARKY_FLAGS_INVALID) != 0u) {
      fprintf(stderr, "%s: case %s: valid input flagged invalid (0x%x)\n", argv[0], cases[i].name,
              (unsigned)flags);
      bad++;
    }
    printf("%s %s flags=0x%04x\n", argv[1], cases[i].name, (unsigned)flags);
  }
  return bad == 0 ? 0 : 1;
}
