/*
 * testutil.h - shared pieces of the Check unit tests of lib/.
 *
 * The same sources are compiled twice: against libsparky (double) and, with
 * -DSPARKY_SINGLE, against libsparky_f32 (float).  Everything here is written
 * in sparky_real for the library's side and in long double for the test's own
 * independent evaluation of the source's equations, so the test never reuses
 * the library's arithmetic to judge the library.
 *
 * Random cases come from a seeded splitmix64 generator: every run sees the
 * same cases (set SPARKY_TEST_SEED in the environment to explore others).
 */
#ifndef SPARKY_TESTUTIL_H
#define SPARKY_TESTUTIL_H

#include <check.h>
#include <stdint.h>

#include "sparky/sparky.h"

/* ---- precision-dependent tolerances ---- */
#if SPARKY_REAL_IS_FLOAT
/** Residuals and equation checks, relative to the force scale (unit.mk's tolerances). */
#define TOL_REL 1e-5L
#define PRECISION_NAME "float"
#else
#define TOL_REL 1e-12L
#define PRECISION_NAME "double"
#endif

typedef long double ld;

static inline sparky_real R(double x) { return (sparky_real)x; }
static inline ld L(sparky_real x) { return (ld)x; }
static inline double D(sparky_real x) { return (double)x; }
#include <math.h>
/** nextafter in the build's precision. */
static inline sparky_real next_toward(sparky_real x, sparky_real y) {
#if SPARKY_REAL_IS_FLOAT
  return nextafterf(x, y);
#else
  return nextafter(x, y);
#endif
}

/* ---- deterministic random numbers ---- */
typedef struct rng {
  uint64_t s;
} rng;

/** Seeded generator; the seed is SPARKY_TEST_SEED from the environment or a
 *  fixed default, mixed with a per-test salt so tests are independent. */
void rng_init(rng *r, uint64_t salt);
/** The base seed (SPARKY_TEST_SEED or the default). */
uint64_t test_seed(void);
uint64_t rng_next(rng *r);
/** Uniform in [lo, hi). */
double rng_uniform(rng *r, double lo, double hi);
/** Log-uniform in [lo, hi), lo > 0. */
double rng_log_uniform(rng *r, double lo, double hi);
/** Uniform integer in [0, n). */
unsigned rng_below(rng *r, unsigned n);

/* ---- sample sizes ---- */

/* The number of cases of a long random or grid sweep: n, or n divided by
 * TEST_SAMPLE_DIVISOR where unit.mk defines it (the build under
 * AddressSanitizer + UndefinedBehaviorSanitizer, SANITIZE=1).  The plain
 * pass judges the numbers over the full sample; the sanitized pass runs the
 * same tests, with the same generators and the same assertions, to find
 * memory errors and undefined behaviour on the paths they take, and the
 * sanitizers multiply the cost of every case.  Its smaller sample takes
 * every path through lib/ that the full one takes (`make
 * unit-sample-coverage` checks it).  Counts a sweep asserts scale with it:
 * SAMPLES(n) of the full sample's threshold. */
#ifndef TEST_SAMPLE_DIVISOR
#define TEST_SAMPLE_DIVISOR 1
#endif
#define SAMPLES(n) ((n) / TEST_SAMPLE_DIVISOR)

/* ---- random physical cases ---- */

/** A valid parameter set with plausible values (ranges in testutil.c):
 *  masses, lengths, friction and torque limit vary over wide but physical
 *  ranges; eq6_inertia is -1 or +1 at random. */
void random_params(rng *r, sparky_params *p);
/** Random inputs: theta in [0.05, pi - 0.05], phi in [-1.2, 1.2], torque in
 *  [-1.5 T_max, 1.5 T_max]. */
void random_input(rng *r, const sparky_params *p, sparky_input *in);
/** Random direction (-1, 0, +1) and mode. */
sparky_direction random_dir(rng *r);
sparky_mode random_mode(rng *r);

/** Valid but extreme: every positive parameter log-uniform over
 *  [SPARKY_VALUE_MIN, SPARKY_VALUE_MAX], friction over [1e-6, 1e6], angles over
 *  the whole trig domain, torque over [-1e6, 1e6]. */
void extreme_case(rng *r, sparky_params *p, sparky_input *in);

/** The default Sparky of data/sparky.params (hard-coded copy for tests). */
void default_params(sparky_params *p);

/* ---- the source's equations, evaluated independently in long double ---- */

/** Residuals of Eqs. 1-9 (Eq. 5 with F_y2 = 0, Eq. 9 about G with the floor
 *  reaction at x_p and +(e_y/2) F_Ox as docs/model.md chooses) and of the
 *  friction law, written from the source, in long double. */
typedef struct indep_residuals {
  ld eq[9];
  ld friction;
} indep_residuals;
void indep_residuals_eval(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                          sparky_mode mode, const sparky_state *st, indep_residuals *out);
/** Contact height above G of a mode: l_L for the side push, e_y/2 for the
 *  corner grasps. */
ld mode_height(const sparky_params *p, sparky_mode mode);

/** Force scale of a case: the largest of the weights, T/r1 and every force in
 *  the state.  Length scale: the largest of r1, r2, l2, e_x, e_y. */
ld force_scale(const sparky_params *p, const sparky_input *in, const sparky_state *st);
ld length_scale(const sparky_params *p);

/** Coefficient of a in the solved balance, normalised by the total mass:
 *  from the source's Eq. 13 (denominator, with the a on its right-hand side
 *  moved over), generalised to direction s and the eq6_inertia sign:
 *    c = [M + K + s mu3 (l2 cos(theta) K - e6 r2 cos(phi) m2) / (l2 sin(theta))] / (M + K),
 *  K = 2 m1 + m2.  Computed with libm in long double. */
ld indep_coefficient_of_a(const sparky_params *p, const sparky_input *in, int s);

/** Torque-dependent flag bits (the constraints that are affine in T). */
#define TORQUE_FLAGS                                                                               \
  (SPARKY_FLAG_FLOOR | SPARKY_FLAG_CONTACT | SPARKY_FLAG_CONTACT_DIR | SPARKY_FLAG_TIP_FRONT |     \
   SPARKY_FLAG_TIP_BACK | SPARKY_FLAG_SLIP | SPARKY_FLAG_TORQUE | SPARKY_FLAG_STICK)

/** 1 if every numeric field of the state is finite. */
int state_all_finite(const sparky_state *st);
int linear_all_finite(const sparky_linear *lin);
int is_finite_real(sparky_real x);

/* ---- suites ---- */
Suite *suite_params(void);
Suite *suite_trig(void);
Suite *suite_dynamics(void);
Suite *suite_robust(void);
Suite *suite_constraints(void);
Suite *suite_envelope(void);
Suite *suite_model(void);
Suite *suite_full(void);
Suite *suite_ctrl(void);
Suite *suite_push(void);

#endif
