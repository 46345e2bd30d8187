/*
 * gains_lqr.h - the linear algebra of `sparky-dyn gains` (docs/model.md
 * 11.2-11.4): zero-order-hold discretisation, the stabilisability test,
 * the discrete Riccati iteration, the closed-loop eigenvalues and the
 * margins of a single-input plant with GAINS_N states.
 *
 * C interface; the implementation (gains_lqr.cc) is the CLI's one module
 * that uses Eigen (Debian's libeigen3-dev: dense matrices, the
 * eigenvalue and singular value decompositions, and the matrix exponential
 * of unsupported/Eigen/MatrixFunctions).  No function here prints; every
 * failure is a status with a message.
 */
#ifndef SPARKY_CLI_GAINS_LQR_H
#define SPARKY_CLI_GAINS_LQR_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Number of states: wheel position, wheel velocity, pitch, pitch rate. */
#define GAINS_N 4

/** Most Riccati iterations before giving up (docs/model.md 11.3). */
#define GAINS_MAX_ITER 1000000L
/** The iteration's stop: max-norm change of P at most this times ||P||. */
#define GAINS_STEP_TOL 1e-13
/** Largest accepted Riccati residual, relative to ||P|| (max norm). */
#define GAINS_RESIDUAL_TOL 1e-9
/** Upper end of the gain-margin search. */
#define GAINS_GAIN_CAP 100.0

/** Outcome of gains_design_lqr. */
typedef enum gains_status {
  GAINS_OK = 0,
  GAINS_BAD_INPUT,        /**< a non-finite matrix entry, a rate <= 0, a weight < 0 or R <= 0 */
  GAINS_NOT_STABILISABLE, /**< an eigenvalue of A on or outside the unit circle fails Hautus */
  GAINS_NO_CONVERGENCE,   /**< the iteration did not meet GAINS_STEP_TOL within max_iter */
  GAINS_RESIDUAL,         /**< converged, but the residual exceeds GAINS_RESIDUAL_TOL */
  GAINS_UNSTABLE          /**< an eigenvalue of A - B K is not inside the unit circle */
} gains_status;

/** The design's inputs: the continuous plant x' = Ac x + Bc u (SI units of
 *  the states and of the torque), the sample rate, the weights of
 *  sum x'Qx + R u^2 with Q = diag(q). */
typedef struct gains_design {
  double Ac[GAINS_N][GAINS_N];
  double Bc[GAINS_N];
  double rate_Hz; /**< sample rate of the zero-order hold, > 0 */
  double q[GAINS_N];
  double r;
  long max_iter; /**< iteration cap, 1 .. GAINS_MAX_ITER */
} gains_design;

/** What gains_design_lqr found.  Filled as far as the design got: A, B and
 *  the open-loop eigenvalues always (after valid inputs), P and K from the
 *  iteration, the rest when it converged. */
typedef struct gains_result {
  double A[GAINS_N][GAINS_N], B[GAINS_N]; /**< the discrete plant */
  double open_re[GAINS_N], open_im[GAINS_N];
  double P[GAINS_N][GAINS_N];
  double K[GAINS_N]; /**< u = -K x */
  long iterations;
  double step;                           /**< the last iteration's relative change of P */
  double residual;                       /**< Riccati residual over ||P|| (max norms) */
  double cl_re[GAINS_N], cl_im[GAINS_N]; /**< eigenvalues of A - B K */
  double cl_abs_max;                     /**< their largest modulus */
  double gain_lo, gain_hi;               /**< margins: A - k B K stable for k in (gain_lo, gain_hi);
                                gain_hi = GAINS_GAIN_CAP when stable up to the cap */
  double phase_margin_deg; /**< smallest over the crossovers; 180 when there is none */
  double crossover_radps;  /**< the crossover of the phase margin (0 when none) */
  double delay_margin_s;   /**< smallest phase margin / crossover frequency (inf: none) */
  int unreachable;         /**< GAINS_NOT_STABILISABLE: the index of the eigenvalue in open_* */
} gains_result;

/** Zero-order hold: [A B; 0 0] = exp([Ac Bc; 0 0] dt_s).  Returns 0, or -1
 *  for a non-finite input or result. */
int gains_discretise(const double Ac[GAINS_N][GAINS_N], const double Bc[GAINS_N], double dt_s,
                     double A[GAINS_N][GAINS_N], double B[GAINS_N]);

/** The whole design of docs/model.md 11.2-11.4 into *r.  Returns a status;
 *  on any but GAINS_OK a one-line reason in err. */
gains_status gains_design_lqr(const gains_design *d, gains_result *r, char *err, size_t errlen);

/** Largest eigenvalue modulus of A - k B K (for the margins and tests). */
double gains_spectral_radius(const double A[GAINS_N][GAINS_N], const double B[GAINS_N],
                             const double K[GAINS_N], double k);

#ifdef __cplusplus
}
#endif

#endif
