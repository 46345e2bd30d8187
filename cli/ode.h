/*
 * ode.h - a small wrapper around SUNDIALS CVODE (Adams method with
 * fixed-point iteration: the problem is small and not stiff) with root
 * finding.  It hides the differences between SUNDIALS 6.x and 7.x
 * (SUNContext_Create's communicator argument, the error handler API,
 * realtype/sunrealtype) and turns every failure into a message.
 */
#ifndef SPARKY_CLI_ODE_H
#define SPARKY_CLI_ODE_H

#include <stddef.h>

/** Right-hand side: ydot = f(t, y).  Return 0, > 0 for a recoverable
 *  failure (CVODE retries with a smaller step), < 0 to stop. */
typedef int (*ode_rhs_fn)(double t, const double *y, double *ydot, void *user);
/** Root functions g[0..nroots-1](t, y). Return 0 or < 0 to stop. */
typedef int (*ode_root_fn)(double t, const double *y, double *g, void *user);

typedef struct ode ode;

/** Largest state dimension and number of root functions. */
#define ODE_MAX_N 16
#define ODE_MAX_ROOTS 16

/** Outcomes of ode_advance (>= 0) */
enum { ODE_REACHED = 0, ODE_ROOT = 1, ODE_TSTOP = 2 };

/** The system to integrate: y' = rhs(t, y), dimension n (1..ODE_MAX_N),
 *  with nroots (0..ODE_MAX_ROOTS) root functions (roots may be NULL when
 *  nroots is 0); user is passed to both. */
typedef struct ode_problem {
  size_t n;
  size_t nroots;
  ode_rhs_fn rhs;
  ode_root_fn roots;
  void *user;
} ode_problem;

/** Create an integrator of *pb (copied) at (t0, y0) with relative and
 *  absolute tolerances rtol, atol.  Returns NULL with a message in err. */
ode *ode_create(const ode_problem *pb, double t0, const double *y0, double rtol, double atol,
                char *err, size_t errlen);

/** Restart at (t0, y0) (after a discontinuity).  0 or -1 (message). */
int ode_reinit(ode *o, double t0, const double *y0);

/** Do not step past tstop.  0 or -1. */
int ode_set_stop(ode *o, double tstop);

/** Integrate towards tout: returns ODE_REACHED (t = tout), ODE_ROOT (a root
 *  at t; roots[i] = +1 g_i rising, -1 falling, 0 none), ODE_TSTOP (t = the
 *  stop time), or -1 with a message (ode_message). */
int ode_advance(ode *o, double tout, double *t, double *y, int *roots);

/** Message of the last failure (CVODE's own text included when known). */
const char *ode_message(const ode *o);

/** Number of internal steps taken so far. */
long ode_steps(const ode *o);

void ode_free(ode *o);

/** "SUNDIALS x.y.z" */
const char *ode_version(void);

#endif
