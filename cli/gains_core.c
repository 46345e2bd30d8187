/* gains_core.c - the plant of `sparky-dyn gains` and its gains file
 * (gains_core.h, docs/model.md 11.1). */
#include "gains_core.h"

#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fmt_shortest.h"
#include "parse.h"
#include "sparky/ctrl.h"
#include "textfile.h"

const char *const gains_file_keys[GAINS_FILE_KEYS] = {"rate_Hz", "K_x", "K_v", "K_phi",
                                                      "K_phi_dot"};

/* The flags that make an evaluation meaningless. */
#define GAINS_BAD_FLAGS                                                                            \
  (SPARKY_FLAG_INPUT | SPARKY_FLAG_PARAMS | SPARKY_FLAG_ILL_POSED | SPARKY_FLAG_NUMERIC)

/* z' of the robot alone at z = (x, v, phi, phi') and torque T; the box
 * rests flat 10 m ahead of the hand's reach (its position does not enter
 * the separated mode's robot rows).  Returns the evaluation's flags. */
static uint32_t robot_rate(const sparky_full_model *m, const double z[GAINS_N], double T_Nm,
                           double dz[GAINS_N]) {
  const sparky_params *p = &m->base.p;
  sparky_full_state s;
  memset(&s, 0, sizeof s);
  s.x_m = (sparky_real)z[0];
  s.v_mps = (sparky_real)z[1];
  s.phi_rad = (sparky_real)z[2];
  s.phi_dot_radps = (sparky_real)z[3];
  s.psi_rad = s.x_m / p->r1_m;
  s.psi_dot_radps = s.v_mps / p->r1_m;
  s.xb_m = s.x_m + p->l2_m + p->e_x_m + (sparky_real)10.0;
  s.yb_m = p->e_y_m / 2;
  const sparky_full_mode mode = {0, SPARKY_HAND_SEPARATED, SPARKY_SUPPORT_FLAT, 0};
  const sparky_full_input in = {(sparky_real)T_Nm, (sparky_real)0.0};
  sparky_full_result r;
  const uint32_t flags = sparky_full_evaluate(m, &s, &mode, &in, &r);
  dz[0] = z[1];
  dz[1] = (double)r.x_dd_mps2;
  dz[2] = z[3];
  dz[3] = (double)r.phi_dd_radps2;
  return flags;
}

int gains_linearise_numeric(const sparky_full_model *m, double Ac[GAINS_N][GAINS_N],
                            double Bc[GAINS_N], char *err, size_t errlen) {
  /* Steps: 1e-6 of each state's scale (1 m, 1 m/s, 1 rad, 1 rad/s) and of
   * the weight's moment m2 g r2 for the torque, where the central
   * difference's truncation (h^2) and rounding (eps / h) are both far
   * below the design's needs. */
  const sparky_params *p = &m->base.p;
  const double hT = 1e-6 * fmax(1.0, (double)(p->m2_kg * p->g_mps2 * p->r2_m));
  uint32_t flags = 0u;
  for (int j = 0; j <= GAINS_N; ++j) {
    const double h = j < GAINS_N ? 1e-6 : hT;
    double zp[GAINS_N] = {0.0, 0.0, 0.0, 0.0}, zm[GAINS_N] = {0.0, 0.0, 0.0, 0.0};
    double Tp = 0.0, Tm = 0.0, fp[GAINS_N], fm[GAINS_N];
    if (j < GAINS_N) {
      zp[j] = h;
      zm[j] = -h;
    } else {
      Tp = h;
      Tm = -h;
    }
    flags |= robot_rate(m, zp, Tp, fp) | robot_rate(m, zm, Tm, fm);
    for (int i = 0; i < GAINS_N; ++i) {
      const double d = (fp[i] - fm[i]) / (2.0 * h);
      if (j < GAINS_N)
        Ac[i][j] = d;
      else
        Bc[i] = d;
    }
  }
  if ((flags & GAINS_BAD_FLAGS) != 0u) {
    snprintf(err, errlen,
             "the full model cannot be evaluated at balance (flags 0x%x: invalid parameters, "
             "or a singular robot)",
             (unsigned)flags);
    return -1;
  }
  return 0;
}

void gains_linearise_analytic(const sparky_full_model *m, double Ac[GAINS_N][GAINS_N],
                              double Bc[GAINS_N]) {
  sparky_ctrl_plant pl;
  (void)sparky_ctrl_plant_linear(m, &pl); /* m is valid: the caller's sparky_full_model_init */
  for (int i = 0; i < GAINS_N; ++i) {
    for (int j = 0; j < GAINS_N; ++j)
      Ac[i][j] = (double)pl.A[i][j];
    Bc[i] = (double)pl.B[i];
  }
}

static void write_matrix_comment(FILE *f, const char *name, const double a[GAINS_N][GAINS_N]) {
  for (int i = 0; i < GAINS_N; ++i)
    fprintf(f, "#   %s[%d] = %.9g %.9g %.9g %.9g\n", name, i, a[i][0], a[i][1], a[i][2], a[i][3]);
}

static void write_eigs(FILE *f, const char *what, const double re[GAINS_N],
                       const double im[GAINS_N]) {
  fprintf(f, "# %s:", what);
  for (int i = 0; i < GAINS_N; ++i)
    fprintf(f, " %.9g%+.3gi (|z| %.9g)%s", re[i], im[i], hypot(re[i], im[i]),
            i + 1 < GAINS_N ? "," : "\n");
}

static void write_design(FILE *f, const gains_provenance *pv, const gains_design *d) {
  fputs("# sparky-dyn gains: LQR state feedback about balance (docs/model.md section 11).\n"
        "# u = -(K_x (x - x_ref) + K_v (v - v_ref) + K_phi (phi - phi_ref) + K_phi_dot phi')"
        " + u_ff\n"
        "# states: x wheel position (m), v (m/s), phi torso pitch (rad), phi' (rad/s); u torque"
        " (N m)\n",
        f);
  fprintf(f, "# parameters: %s\n", pv->params);
  fprintf(f, "# weights: Q = diag(%.9g, %.9g, %.9g, %.9g), R = %.9g\n", d->q[0], d->q[1], d->q[2],
          d->q[3], d->r);
  fprintf(f,
          "# plant: full model, hand separated, wheels rolling, about phi = 0, T = 0;\n"
          "#   central differences of sparky_full_evaluate (closed form differs by %.3g "
          "relative)\n",
          pv->numeric_vs_analytic);
  write_matrix_comment(f, "Ac", d->Ac);
  fprintf(f, "#   Bc = %.9g %.9g %.9g %.9g\n", d->Bc[0], d->Bc[1], d->Bc[2], d->Bc[3]);
  fprintf(f, "# discretisation: zero-order hold at %.9g Hz (matrix exponential)\n", d->rate_Hz);
}

static void write_result(FILE *f, const gains_result *r) {
  fprintf(f, "# Riccati iteration: %ld iterations, last relative step %.3g, residual %.3g\n",
          r->iterations, r->step, r->residual);
  write_eigs(f, "open-loop eigenvalues", r->open_re, r->open_im);
  write_eigs(f, "closed-loop eigenvalues", r->cl_re, r->cl_im);
  fprintf(f, "# largest closed-loop |z|: %.9g\n", r->cl_abs_max);
  fprintf(f, "# gain margin: stable for a torque gain in (%.6g, %.6g)%s\n", r->gain_lo, r->gain_hi,
          r->gain_hi >= GAINS_GAIN_CAP ? " (upper end: the search's cap)" : "");
  if (r->crossover_radps > 0.0)
    fprintf(f, "# phase margin: %.6g deg at %.6g rad/s; delay margin %.6g s\n", r->phase_margin_deg,
            r->crossover_radps, r->delay_margin_s);
  else
    fputs("# phase margin: no gain crossover up to the Nyquist frequency\n", f);
}

int gains_write_file(FILE *f, const gains_provenance *pv, const gains_design *d,
                     const gains_result *r) {
  static const char *const unit[GAINS_FILE_KEYS] = {"Hz, controller sample rate", "N m / m",
                                                    "N m / (m/s)", "N m / rad", "N m / (rad/s)"};
  write_design(f, pv, d);
  write_result(f, r);
  const double v[GAINS_FILE_KEYS] = {d->rate_Hz, r->K[0], r->K[1], r->K[2], r->K[3]};
  for (int k = 0; k < GAINS_FILE_KEYS; ++k) {
    char b[FMT_SHORTEST_BUF];
    fprintf(f, "%s = %s  # %s\n", gains_file_keys[k], fmt_num(b, v[k]), unit[k]);
  }
  return ferror(f) ? -1 : 0;
}

/* One line (its comment and the line end cut off) into g; seen[k] counts
 * the keys.  0, or -1 with the reason in err. */
static int read_line(char *line, const char *path, int lineno, gains_file *g,
                     int seen[GAINS_FILE_KEYS], char *err, size_t errlen) {
  line[strcspn(line, "#\r")] = '\0';
  char *s = line;
  while (isspace((unsigned char)*s))
    ++s;
  if (*s == '\0')
    return 0;
  char *eq = strchr(s, '=');
  if (eq == NULL) {
    snprintf(err, errlen, "%s:%d: expected 'key = value'", path, lineno);
    return -1;
  }
  char *end = eq;
  while (end > s && isspace((unsigned char)end[-1]))
    --end;
  *end = '\0';
  int k = 0;
  while (k < GAINS_FILE_KEYS && strcmp(s, gains_file_keys[k]) != 0)
    ++k;
  if (k == GAINS_FILE_KEYS || seen[k]++ != 0) {
    snprintf(err, errlen, "%s:%d: %s key '%s'", path, lineno,
             k == GAINS_FILE_KEYS ? "unknown" : "duplicate", s);
    return -1;
  }
  char *val = eq + 1;
  while (isspace((unsigned char)*val))
    ++val;
  char *vend = val + strlen(val);
  while (vend > val && isspace((unsigned char)vend[-1]))
    *--vend = '\0';
  double x = 0.0;
  cli_num_status st = cli_parse_double(val, &x);
  if (st != CLI_NUM_OK || (k == 0 && !(x > 0.0))) {
    snprintf(err, errlen, "%s:%d: key '%s': '%s' %s", path, lineno, s, val,
             st != CLI_NUM_OK ? cli_num_status_text(st) : "is not a rate above 0 Hz");
    return -1;
  }
  if (k == 0)
    g->rate_Hz = x;
  else
    g->K[k - 1] = x;
  return 0;
}

int gains_read_file(const char *path, gains_file *g, char *err, size_t errlen) {
  char *text = NULL;
  size_t len = 0;
  if (cli_read_text_file(path, (size_t)1 << 20, "gains file", &text, &len, err, errlen) != 0)
    return -1;
  int seen[GAINS_FILE_KEYS] = {0, 0, 0, 0, 0};
  int lineno = 0, rc = 0;
  memset(g, 0, sizeof *g);
  for (char *line = text; rc == 0 && line != NULL;) {
    char *nl = strchr(line, '\n');
    if (nl != NULL)
      *nl = '\0';
    rc = read_line(line, path, ++lineno, g, seen, err, errlen);
    line = nl != NULL ? nl + 1 : NULL;
  }
  free(text);
  for (int k = 0; rc == 0 && k < GAINS_FILE_KEYS; ++k) {
    if (!seen[k]) {
      snprintf(err, errlen, "%s: key '%s' is missing", path, gains_file_keys[k]);
      rc = -1;
    }
  }
  return rc;
}
