/* sweep_core.c - grid evaluation (sweep_core.h). */
#include "sweep_core.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "paramfile.h"

/* Where an axis writes its value: an input or a parameter field. */
static sparky_real *target(sparky_params *p, sparky_input *in, const char *name) {
  if (strcmp(name, "theta") == 0) return &in->theta_rad;
  if (strcmp(name, "phi") == 0) return &in->phi_rad;
  if (strcmp(name, "torque") == 0) return &in->torque_Nm;
  return cli_param_field(p, name);
}

int sweep_check(const sweep_spec *s, char *err, size_t errlen) {
  if (s->naxes < 1 || s->naxes > 2) {
    snprintf(err, errlen, "give one or two --vary axes");
    return -1;
  }
  if (s->naxes == 2 && strcmp(s->axis[0].name, s->axis[1].name) == 0) {
    snprintf(err, errlen, "--vary %s given twice", s->axis[0].name);
    return -1;
  }
  sparky_params p = s->p;
  sparky_input in = s->in;
  for (size_t a = 0; a < s->naxes; ++a) {
    if (strcmp(s->axis[a].name, "eq6_inertia") == 0) {
      snprintf(err, errlen, "--vary eq6_inertia: it is a switch (-1 or +1), not a range; use --set");
      return -1;
    }
    if (target(&p, &in, s->axis[a].name) == NULL) {
      snprintf(err, errlen, "--vary: unknown name '%s' (theta, phi, torque or a parameter key: m1 m2 M r1 r2 l2 mu3 g e_x e_y l_L mu_w mu_L T_max)",
               s->axis[a].name);
      return -1;
    }
  }
  double total = sweep_points(s);
  if (total > SWEEP_MAX_POINTS) {
    snprintf(err, errlen, "--vary: the grid has %.0f points, more than 1e8", total);
    return -1;
  }
  /* Inputs in the documented domain: outside it the library flags INPUT and
   * the numbers mean nothing. */
  static const char *const inputs[3] = {"theta", "phi", "torque"};
  const double fixed[3] = {(double)s->in.theta_rad, (double)s->in.phi_rad, (double)s->in.torque_Nm};
  for (int k = 0; k < 3; ++k) {
    double lim = k < 2 ? SPARKY_TRIG_MAX_RAD : SPARKY_VALUE_MAX;
    const char *unit = k < 2 ? " rad (SPARKY_TRIG_MAX_RAD)" : " N*m (SPARKY_VALUE_MAX)";
    int varied = 0;
    for (size_t a = 0; a < s->naxes; ++a) {
      if (strcmp(s->axis[a].name, inputs[k]) != 0) continue;
      varied = 1;
      if (fabs(s->axis[a].start) > lim || fabs(s->axis[a].stop) > lim) {
        snprintf(err, errlen, "--vary %s=%.17g:%.17g: |%s| must be at most %g%s", inputs[k], s->axis[a].start,
                 s->axis[a].stop, inputs[k], lim, unit);
        return -1;
      }
    }
    if (!varied && fabs(fixed[k]) > lim) {
      snprintf(err, errlen, "--%s %.17g: |%s| must be at most %g%s", inputs[k], fixed[k], inputs[k], lim, unit);
      return -1;
    }
  }
  for (int corner = 0; corner < (1 << s->naxes); ++corner) {
    p = s->p;
    for (size_t a = 0; a < s->naxes; ++a) {
      sparky_real *f = target(&p, &in, s->axis[a].name);
      double v = (corner >> a) & 1 ? s->axis[a].stop : s->axis[a].start;
      *f = (sparky_real)v;
    }
    sparky_error e = sparky_params_validate(&p);
    if (e != SPARKY_OK) {
      char where[256];
      int used = 0;
      for (size_t a = 0; a < s->naxes && used >= 0 && (size_t)used < sizeof where; ++a) {
        used += snprintf(where + used, sizeof where - (size_t)used, "%s%s=%.17g", a > 0 ? " " : "", s->axis[a].name,
                         (corner >> a) & 1 ? s->axis[a].stop : s->axis[a].start);
      }
      snprintf(err, errlen, "--vary: the grid reaches invalid parameters at %s: %s", where, sparky_error_name(e));
      return -1;
    }
  }
  return 0;
}

double sweep_points(const sweep_spec *s) {
  double n = (double)s->axis[0].n;
  if (s->naxes > 1) n *= (double)s->axis[1].n;
  return n;
}

int sweep_run(const sweep_spec *s, sweep_fn fn, void *ctx) {
  sparky_params p = s->p;
  sparky_input in = s->in;
  sparky_real *f0 = target(&p, &in, s->axis[0].name);
  sparky_real *f1 = s->naxes > 1 ? target(&p, &in, s->axis[1].name) : NULL;
  long n1 = s->naxes > 1 ? s->axis[1].n : 1;
  double vals[2] = {0.0, 0.0};
  sparky_state st;
  for (long i = 0; i < s->axis[0].n; ++i) {
    vals[0] = cli_range_value(&s->axis[0], i);
    *f0 = (sparky_real)vals[0];
    for (long j = 0; j < n1; ++j) {
      if (f1 != NULL) {
        vals[1] = cli_range_value(&s->axis[1], j);
        *f1 = (sparky_real)vals[1];
      }
      (void)sparky_forward(&p, &in, s->dir, s->mode, &st); /* the flags are in st.flags, for fn */
      int rc = fn(vals, &st, ctx);
      if (rc != 0) return rc;
    }
  }
  return 0;
}
