/* profile.c - input profiles (profile.h). */
#include "profile.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmt_shortest.h"
#include "parse.h"
#include "textfile.h"

enum { COL_T, COL_VALUE, COL_THETA, COL_PHI, NCOL };
/* The columns of each kind, and the header as messages show it. */
static const char *const col_names[2][NCOL] = {{"t", "torque", "theta", "phi"},
                                               {"t", "v", "theta", "phi"}};
static const char *const header_text[2] = {"t,torque,theta,phi", "t,v,theta,phi"};
/* Said when a header names the other kind's second column. */
static const char *const other_hint[2] = {
    "; t,v,theta,phi is a velocity profile, for --track-profile",
    "; t,torque,theta,phi is a torque profile, for --profile"};

void cli_profile_free(cli_profile *p) {
  free(p->t_s);
  free(p->torque_Nm);
  free(p->v_mps);
  free(p->theta_rad);
  free(p->phi_rad);
  memset(p, 0, sizeof *p);
}

static int grow(cli_profile *p, size_t cap) {
  double **value = p->kind == CLI_PROFILE_VELOCITY ? &p->v_mps : &p->torque_Nm;
  double **arr[NCOL] = {&p->t_s, value, &p->theta_rad, &p->phi_rad};
  for (int i = 0; i < NCOL; ++i) {
    double *q = realloc(*arr[i], cap * sizeof(double));
    if (q == NULL) {
      return -1;
    }
    *arr[i] = q;
  }
  return 0;
}

static void trim(char **s) {
  while (**s == ' ' || **s == '\t')
    ++*s;
  char *e = *s + strlen(*s);
  while (e > *s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r' || e[-1] == '\n'))
    --e;
  *e = '\0';
}

/* A knot's theta and phi in their ranges, and theta where the model is
 * regular (parse.h): an angle in degrees by mistake would otherwise run as
 * radians.  Between knots the angles are interpolated, so the knots
 * suffice (sin is concave on (0, pi): no dip below the knots' values). */
static int check_knot_angles(const char *name, int line, const double v[NCOL], char *err,
                             size_t errlen) {
  char why[256], b[FMT_SHORTEST_BUF];
  const char *col = NULL;
  double x = 0.0;
  if (cli_angle_check(CLI_ANGLE_THETA, v[COL_THETA], why, sizeof why) != 0 ||
      cli_theta_usable(v[COL_THETA], why, sizeof why) != 0) {
    col = "theta";
    x = v[COL_THETA];
  } else if (cli_angle_check(CLI_ANGLE_PHI, v[COL_PHI], why, sizeof why) != 0) {
    col = "phi";
    x = v[COL_PHI];
  }
  if (col == NULL) {
    return 0;
  }
  snprintf(err, errlen, "%s:%d: column '%s': %s: %s", name, line, col, fmt_num(b, x), why);
  return -1;
}

/* A profile being read: where, what kind, the header's column order, and
 * where a message goes. */
typedef struct reader {
  const char *name;
  cli_profile_kind kind;
  cli_profile *p;
  int order[NCOL]; /* order[field index] = column id */
  size_t cap;      /* knots the arrays hold */
  int line;
  char *err;
  size_t errlen;
} reader;

/* Cut row at every comma (empty fields are kept, and then rejected) into
 * fields[0..NCOL]; returns how many fields there are, also past NCOL + 1. */
static int split_fields(char *row, char *fields[NCOL + 1]) {
  int nf = 0;
  for (char *f = row;;) {
    if (nf <= NCOL)
      fields[nf] = f;
    ++nf;
    char *comma = strchr(f, ',');
    if (comma == NULL)
      break;
    *comma = '\0';
    f = comma + 1;
  }
  return nf;
}

/* The header: each of the kind's columns once, in any order. */
static int read_header(reader *r, char **fields, int nf) {
  const char *const *names = col_names[r->kind];
  const char *hdr = header_text[r->kind];
  if (nf != NCOL) {
    snprintf(r->err, r->errlen, "%s:%d: header must name exactly the columns %s", r->name, r->line,
             hdr);
    return -1;
  }
  int seen[NCOL] = {0};
  for (int i = 0; i < NCOL; ++i) {
    trim(&fields[i]);
    int id = -1;
    for (int k = 0; k < NCOL; ++k) {
      if (strcmp(fields[i], names[k]) == 0)
        id = k;
    }
    if (id < 0 || seen[id]) {
      int other = id < 0 && strcmp(fields[i], col_names[1 - r->kind][COL_VALUE]) == 0;
      snprintf(r->err, r->errlen, "%s:%d: column '%s': %s (header must be %s%s)", r->name, r->line,
               fields[i], id < 0 ? "unknown column" : "duplicate column", hdr,
               other ? other_hint[r->kind] : "");
      return -1;
    }
    seen[id] = 1;
    r->order[i] = id;
  }
  return 0;
}

/* The fields of a data row as numbers, v[column id]. */
static int read_values(reader *r, char **fields, double v[NCOL]) {
  for (int i = 0; i < NCOL; ++i) {
    double x = 0.0;
    cli_num_status st = cli_parse_double(fields[i], &x);
    if (st != CLI_NUM_OK) {
      trim(&fields[i]);
      snprintf(r->err, r->errlen, "%s:%d: column '%s': value '%s' %s", r->name, r->line,
               col_names[r->kind][r->order[i]], fields[i], cli_num_status_text(st));
      return -1;
    }
    v[r->order[i]] = x;
  }
  return 0;
}

/* A data row: a knot after the previous one, appended to the profile. */
static int read_knot(reader *r, char **fields, int nf) {
  cli_profile *p = r->p;
  if (nf != NCOL) {
    snprintf(r->err, r->errlen, "%s:%d: expected %d fields (%s), found %d", r->name, r->line, NCOL,
             header_text[r->kind], nf);
    return -1;
  }
  if (p->n == r->cap) {
    size_t ncap = r->cap == 0 ? 64 : 2 * r->cap;
    if (p->n >= CLI_PROFILE_MAX || grow(p, ncap) != 0) {
      snprintf(r->err, r->errlen, "%s:%d: too many knots or out of memory", r->name, r->line);
      return -1;
    }
    r->cap = ncap;
  }
  double v[NCOL];
  if (read_values(r, fields, v) != 0 ||
      check_knot_angles(r->name, r->line, v, r->err, r->errlen) != 0)
    return -1;
  if (p->n > 0 && !(v[COL_T] > p->t_s[p->n - 1])) {
    char b0[FMT_SHORTEST_BUF], b1[FMT_SHORTEST_BUF];
    snprintf(r->err, r->errlen,
             "%s:%d: column 't': %s is not after the previous time %s (t must increase)", r->name,
             r->line, fmt_num(b0, v[COL_T]), fmt_num(b1, p->t_s[p->n - 1]));
    return -1;
  }
  p->t_s[p->n] = v[COL_T];
  (r->kind == CLI_PROFILE_VELOCITY ? p->v_mps : p->torque_Nm)[p->n] = v[COL_VALUE];
  p->theta_rad[p->n] = v[COL_THETA];
  p->phi_rad[p->n] = v[COL_PHI];
  p->n++;
  return 0;
}

/* Every line of buf: blank lines and '#' comments skipped, the header, then
 * the knots. */
static int read_lines(reader *r, char *buf) {
  int have_header = 0;
  char *cur = buf;
  /* A UTF-8 byte order mark (spreadsheets' "CSV UTF-8"), as in parameter
   * files: invisible, it made the header's 't' an "unknown column 't'". */
  if (strncmp(cur, "\xEF\xBB\xBF", 3) == 0) {
    cur += 3;
  }
  while (cur != NULL) {
    char *nl = strchr(cur, '\n');
    if (nl != NULL)
      *nl = '\0';
    char *row = cur;
    cur = nl != NULL ? nl + 1 : NULL;
    ++r->line;
    trim(&row);
    if (row[0] == '\0' || row[0] == '#') {
      continue;
    }
    char *fields[NCOL + 1];
    int nf = split_fields(row, fields);
    if ((have_header ? read_knot(r, fields, nf) : read_header(r, fields, nf)) != 0) {
      return -1;
    }
    have_header = 1;
  }
  if (!have_header) {
    snprintf(r->err, r->errlen, "%s:%d: empty profile (expected a header %s)", r->name, r->line,
             header_text[r->kind]);
    return -1;
  }
  if (r->p->n == 0) {
    snprintf(r->err, r->errlen, "%s:%d: no data rows after the header", r->name, r->line);
    return -1;
  }
  return 0;
}

/* Parses buf in place (it is cut into lines and fields): the file's own
 * buffer, so that a large profile is not held twice. */
static int parse_in_place(const char *name, char *buf, cli_profile_kind kind, cli_profile *p,
                          char *err, size_t errlen) {
  memset(p, 0, sizeof *p);
  p->kind = kind;
  reader r = {.name = name, .kind = kind, .p = p, .errlen = errlen};
  r.err = err;
  int rc = read_lines(&r, buf);
  if (rc != 0) {
    cli_profile_free(p);
  }
  return rc;
}

int cli_profile_parse_kind(const char *name, const char *text, cli_profile_kind kind,
                           cli_profile *p, char *err, size_t errlen) {
  memset(p, 0, sizeof *p);
  char *buf = strdup(text);
  if (buf == NULL) {
    snprintf(err, errlen, "%s: out of memory", name);
    return -1;
  }
  int rc = parse_in_place(name, buf, kind, p, err, errlen);
  free(buf);
  return rc;
}

int cli_profile_parse(const char *name, const char *text, cli_profile *p, char *err,
                      size_t errlen) {
  return cli_profile_parse_kind(name, text, CLI_PROFILE_TORQUE, p, err, errlen);
}

int cli_profile_load(const char *path, cli_profile *p, char *err, size_t errlen) {
  return cli_profile_load_kind(path, CLI_PROFILE_TORQUE, p, err, errlen);
}

int cli_profile_load_kind(const char *path, cli_profile_kind kind, cli_profile *p, char *err,
                          size_t errlen) {
  memset(p, 0, sizeof *p);
  /* Within CLI_PROFILE_MAX_BYTES, NUL bytes refused with their line, as the
   * file is read: the name may be a device or a pipe that never ends
   * (/dev/zero filled the memory). */
  char *text = NULL;
  size_t len = 0;
  if (cli_read_text_file(path, CLI_PROFILE_MAX_BYTES, "profile", &text, &len, err, errlen) != 0) {
    return -1;
  }
  int rc = parse_in_place(path, text, kind, p, err, errlen);
  free(text);
  return rc;
}

size_t cli_profile_next_knot(const cli_profile *p, double t) {
  size_t lo = 0, hi = p->n; /* first index with t_s > t */
  while (lo < hi) {
    size_t mid = lo + (hi - lo) / 2;
    if (p->t_s[mid] > t) {
      hi = mid;
    } else {
      lo = mid + 1;
    }
  }
  return lo;
}

/* Column a at time t, with the knot index k = cli_profile_next_knot(p, t). */
static double value_at(const cli_profile *p, const double *a, size_t k, double t) {
  if (k == 0 || k == p->n)
    return a[k == 0 ? 0 : p->n - 1];
  double t0 = p->t_s[k - 1], t1 = p->t_s[k];
  /* Never outside the two knots' values: a profile holding T_max must not
   * ask for T_max + 1 ulp between knots. */
  return cli_lerp(a[k - 1], a[k], (t - t0) / (t1 - t0));
}

void cli_profile_at(const cli_profile *p, double t, sparky_input *in) {
  size_t k = cli_profile_next_knot(p, t);
  in->torque_Nm = p->kind == CLI_PROFILE_TORQUE ? value_at(p, p->torque_Nm, k, t) : 0.0;
  in->theta_rad = value_at(p, p->theta_rad, k, t);
  in->phi_rad = value_at(p, p->phi_rad, k, t);
}

void cli_profile_ref_at(const cli_profile *p, double t, double *v_mps, double *a_mps2) {
  size_t k = cli_profile_next_knot(p, t);
  *v_mps = value_at(p, p->v_mps, k, t);
  *a_mps2 =
      k == 0 || k == p->n ? 0.0 : (p->v_mps[k] - p->v_mps[k - 1]) / (p->t_s[k] - p->t_s[k - 1]);
}
