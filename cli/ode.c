/* ode.c - CVODE wrapper for SUNDIALS 6.x and 7.x (ode.h). */
#include "ode.h"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sundials/sundials_config.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_types.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#if SUNDIALS_VERSION_MAJOR < 6
#error "SUNDIALS 6 or newer is required (SUNContext)"
#endif

/* sunrealtype exists since 6.0 (realtype was removed in 7.0). */
typedef sunrealtype ode_real;

struct ode {
  SUNContext ctx;
  void *mem;
  N_Vector y;
  SUNNonlinearSolver nls;
  size_t n, nroots;
  ode_rhs_fn rhs;
  ode_root_fn roots;
  void *user;
  char msg[1024];
  char cvmsg[768]; /* last message from CVODE's error handler */
};

static const char *flag_text(int flag) {
  switch (flag) {
  case CV_TOO_MUCH_WORK: return "too much work (too many steps before the next output time)";
  case CV_TOO_MUCH_ACC: return "the tolerances are too tight for the arithmetic";
  case CV_ERR_FAILURE: return "repeated error test failures (a discontinuity?)";
  case CV_CONV_FAILURE: return "repeated convergence failures of the nonlinear iteration";
  case CV_RHSFUNC_FAIL: return "the right-hand side failed (the model became invalid)";
  case CV_FIRST_RHSFUNC_ERR: return "the right-hand side failed at the first call";
  case CV_REPTD_RHSFUNC_ERR: return "repeated recoverable right-hand side failures";
  case CV_UNREC_RHSFUNC_ERR: return "unrecoverable right-hand side failure";
  case CV_RTFUNC_FAIL: return "a root function failed";
  case CV_NLS_FAIL: return "the nonlinear solver failed";
  case CV_MEM_FAIL: return "out of memory";
  case CV_MEM_NULL: return "no integrator memory";
  case CV_ILL_INPUT: return "illegal input";
  case CV_TOO_CLOSE: return "the output time is too close to the start";
  default: return "failure";
  }
}

static void set_failure(ode *o, const char *what, int flag) {
  snprintf(o->msg, sizeof o->msg, "CVODE %s: %s (flag %d)%s%s", what, flag_text(flag), flag,
           o->cvmsg[0] != '\0' ? ": " : "", o->cvmsg);
}

#if SUNDIALS_VERSION_MAJOR >= 7
static void err_handler(int line, const char *func, const char *file, const char *msg,
                        SUNErrCode code, void *user, SUNContext ctx) {
  (void)line;
  (void)file;
  (void)code;
  (void)ctx;
  ode *o = user;
  snprintf(o->cvmsg, sizeof o->cvmsg, "%s: %s", func != NULL ? func : "?", msg != NULL ? msg : "");
}
#else
static void err_handler(int code, const char *module, const char *func, char *msg, void *user) {
  (void)code;
  (void)module;
  ode *o = user;
  snprintf(o->cvmsg, sizeof o->cvmsg, "%s: %s", func != NULL ? func : "?", msg != NULL ? msg : "");
}
#endif

static int rhs_tramp(ode_real t, N_Vector y, N_Vector ydot, void *user) {
  ode *o = user;
  return o->rhs((double)t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot), o->user);
}

static int root_tramp(ode_real t, N_Vector y, ode_real *g, void *user) {
  ode *o = user;
  return o->roots((double)t, N_VGetArrayPointer(y), g, o->user);
}

void ode_free(ode *o) {
  if (o == NULL) {
    return;
  }
  if (o->mem != NULL) {
    CVodeFree(&o->mem);
  }
  if (o->nls != NULL) {
    SUNNonlinSolFree(o->nls);
  }
  if (o->y != NULL) {
    N_VDestroy(o->y);
  }
  if (o->ctx != NULL) {
    SUNContext_Free(&o->ctx);
  }
  free(o);
}

#define CHECK(call, what)                                                                          \
  do {                                                                                             \
    int flag_ = (call);                                                                            \
    if (flag_ < 0) {                                                                               \
      set_failure(o, what, flag_);                                                                 \
      snprintf(err, errlen, "%s", o->msg);                                                         \
      ode_free(o);                                                                                 \
      return NULL;                                                                                 \
    }                                                                                              \
  } while (0)

ode *ode_create(const ode_problem *pb, double t0, const double *y0, double rtol, double atol,
                char *err, size_t errlen) {
  const size_t n = pb->n, nroots = pb->nroots;
  if (n == 0 || n > ODE_MAX_N || nroots > ODE_MAX_ROOTS) {
    snprintf(err, errlen, "ode: bad dimensions");
    return NULL;
  }
  ode *o = calloc(1, sizeof *o);
  if (o == NULL) {
    snprintf(err, errlen, "ode: out of memory");
    return NULL;
  }
  o->n = n;
  o->nroots = nroots;
  o->rhs = pb->rhs;
  o->roots = pb->roots;
  o->user = pb->user;
#if SUNDIALS_VERSION_MAJOR >= 7
  if (SUNContext_Create(SUN_COMM_NULL, &o->ctx) != 0) {
#else
  if (SUNContext_Create(NULL, &o->ctx) != 0) {
#endif
    snprintf(err, errlen, "SUNContext_Create failed");
    ode_free(o);
    return NULL;
  }
#if SUNDIALS_VERSION_MAJOR >= 7
  /* Replace the default handler (which prints) by one that keeps the text. */
  if (SUNContext_ClearErrHandlers(o->ctx) != 0 ||
      SUNContext_PushErrHandler(o->ctx, err_handler, o) != 0) {
    snprintf(err, errlen, "SUNContext error handler setup failed");
    ode_free(o);
    return NULL;
  }
#endif
  o->y = N_VNew_Serial((sunindextype)n, o->ctx);
  if (o->y == NULL) {
    snprintf(err, errlen, "N_VNew_Serial failed");
    ode_free(o);
    return NULL;
  }
  ode_real *yd = N_VGetArrayPointer(o->y);
  for (size_t i = 0; i < n; ++i) {
    yd[i] = (ode_real)y0[i];
  }
  o->mem = CVodeCreate(CV_ADAMS, o->ctx);
  if (o->mem == NULL) {
    snprintf(err, errlen, "CVodeCreate failed");
    ode_free(o);
    return NULL;
  }
#if SUNDIALS_VERSION_MAJOR < 7
  CHECK(CVodeSetErrHandlerFn(o->mem, err_handler, o), "CVodeSetErrHandlerFn");
#endif
  CHECK(CVodeInit(o->mem, rhs_tramp, (ode_real)t0, o->y), "CVodeInit");
  CHECK(CVodeSetUserData(o->mem, o), "CVodeSetUserData");
  CHECK(CVodeSStolerances(o->mem, (ode_real)rtol, (ode_real)atol), "CVodeSStolerances");
  o->nls = SUNNonlinSol_FixedPoint(o->y, 0, o->ctx);
  if (o->nls == NULL) {
    snprintf(err, errlen, "SUNNonlinSol_FixedPoint failed");
    ode_free(o);
    return NULL;
  }
  CHECK(CVodeSetNonlinearSolver(o->mem, o->nls), "CVodeSetNonlinearSolver");
  CHECK(CVodeSetMaxNumSteps(o->mem, 200000), "CVodeSetMaxNumSteps");
  if (nroots > 0) {
    CHECK(CVodeRootInit(o->mem, (int)nroots, root_tramp), "CVodeRootInit");
    CHECK(CVodeSetNoInactiveRootWarn(o->mem), "CVodeSetNoInactiveRootWarn");
  }
  return o;
}

int ode_reinit(ode *o, double t0, const double *y0) {
  ode_real *yd = N_VGetArrayPointer(o->y);
  for (size_t i = 0; i < o->n; ++i) {
    yd[i] = (ode_real)y0[i];
  }
  o->cvmsg[0] = '\0';
  int flag = CVodeReInit(o->mem, (ode_real)t0, o->y);
  if (flag < 0) {
    set_failure(o, "CVodeReInit", flag);
    return -1;
  }
  return 0;
}

int ode_set_stop(ode *o, double tstop) {
  int flag = CVodeSetStopTime(o->mem, (ode_real)tstop);
  if (flag < 0) {
    set_failure(o, "CVodeSetStopTime", flag);
    return -1;
  }
  return 0;
}

int ode_advance(ode *o, double tout, double *t, double *y, int *roots) {
  ode_real tret = 0;
  o->cvmsg[0] = '\0';
  int flag = CVode(o->mem, (ode_real)tout, o->y, &tret, CV_NORMAL);
  if (flag < 0) {
    char buf[64];
    if (CVodeGetCurrentTime(o->mem, &tret) < 0) {
      tret = 0;
    }
    snprintf(buf, sizeof buf, "at t = %.9g s", (double)tret);
    set_failure(o, buf, flag);
    return -1;
  }
  *t = (double)tret;
  const ode_real *yd = N_VGetArrayPointer(o->y);
  for (size_t i = 0; i < o->n; ++i) {
    y[i] = (double)yd[i];
  }
  if (flag == CV_ROOT_RETURN) {
    int info[ODE_MAX_ROOTS];
    int f2 = CVodeGetRootInfo(o->mem, info);
    if (f2 < 0) {
      set_failure(o, "CVodeGetRootInfo", f2);
      return -1;
    }
    for (size_t i = 0; i < o->nroots; ++i) {
      roots[i] = info[i];
    }
    return ODE_ROOT;
  }
  if (flag == CV_TSTOP_RETURN) {
    return ODE_TSTOP;
  }
  return ODE_REACHED;
}

const char *ode_message(const ode *o) { return o->msg; }

long ode_steps(const ode *o) {
  long n = 0;
  if (CVodeGetNumSteps(o->mem, &n) < 0) {
    return -1;
  }
  return n;
}

const char *ode_version(void) { return "SUNDIALS " SUNDIALS_VERSION; }
