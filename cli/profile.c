/* profile.c - input profiles (profile.h). */
#include "profile.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmt_shortest.h"
#include "parse.h"
#include "textfile.h"

enum { COL_T, COL_TORQUE, COL_THETA, COL_PHI, NCOL };
static const char *const col_names[NCOL] = {"t", "torque", "theta", "phi"};

void cli_profile_free(cli_profile *p) {
  free(p->t_s);
  free(p->torque_Nm);
  free(p->theta_rad);
  free(p->phi_rad);
  memset(p, 0, sizeof *p);
}

static int grow(cli_profile *p, size_t cap) {
  double **arr[NCOL] = {&p->t_s, &p->torque_Nm, &p->theta_rad, &p->phi_rad};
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
  while (**s == ' ' || **s == '\t') ++*s;
  char *e = *s + strlen(*s);
  while (e > *s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r' || e[-1] == '\n')) --e;
  *e = '\0';
}

/* Parses buf in place (it is cut into lines and fields): the file's own
 * buffer, so that a large profile is not held twice. */
static int parse_in_place(const char *name, char *buf, cli_profile *p, char *err, size_t errlen) {
  memset(p, 0, sizeof *p);
  int order[NCOL]; /* order[field index] = column id */
  int have_header = 0;
  size_t cap = 0;
  int line = 0;
  int rc = 0;
  char *cur = buf;
  /* A UTF-8 byte order mark (spreadsheets' "CSV UTF-8"), as in parameter
   * files: invisible, it made the header's 't' an "unknown column 't'". */
  if (strncmp(cur, "\xEF\xBB\xBF", 3) == 0) {
    cur += 3;
  }
  while (cur != NULL && rc == 0) {
    char *nl = strchr(cur, '\n');
    if (nl != NULL) *nl = '\0';
    char *row = cur;
    cur = nl != NULL ? nl + 1 : NULL;
    ++line;
    trim(&row);
    if (row[0] == '\0' || row[0] == '#') {
      continue;
    }
    char *fields[NCOL + 1];
    int nf = 0;
    /* Split on every comma (empty fields are kept, and then rejected). */
    for (char *f = row;;) {
      if (nf <= NCOL) fields[nf] = f;
      ++nf;
      char *comma = strchr(f, ',');
      if (comma == NULL) break;
      *comma = '\0';
      f = comma + 1;
    }
    if (!have_header) {
      if (nf != NCOL) {
        snprintf(err, errlen, "%s:%d: header must name exactly the columns t,torque,theta,phi", name, line);
        rc = -1;
        break;
      }
      int seen[NCOL] = {0};
      for (int i = 0; i < NCOL; ++i) {
        trim(&fields[i]);
        int id = -1;
        for (int k = 0; k < NCOL; ++k) {
          if (strcmp(fields[i], col_names[k]) == 0) id = k;
        }
        if (id < 0 || seen[id]) {
          snprintf(err, errlen, "%s:%d: column '%s': %s (header must be t,torque,theta,phi)", name, line,
                   fields[i], id < 0 ? "unknown column" : "duplicate column");
          rc = -1;
          break;
        }
        seen[id] = 1;
        order[i] = id;
      }
      have_header = 1;
      continue;
    }
    if (nf != NCOL) {
      snprintf(err, errlen, "%s:%d: expected %d fields (t,torque,theta,phi), found %d", name, line, NCOL,
               nf);
      rc = -1;
      break;
    }
    if (p->n == cap) {
      size_t ncap = cap == 0 ? 64 : 2 * cap;
      if (p->n >= CLI_PROFILE_MAX || grow(p, ncap) != 0) {
        snprintf(err, errlen, "%s:%d: too many knots or out of memory", name, line);
        rc = -1;
        break;
      }
      cap = ncap;
    }
    double v[NCOL];
    for (int i = 0; i < NCOL; ++i) {
      double x = 0.0;
      cli_num_status st = cli_parse_double(fields[i], &x);
      if (st != CLI_NUM_OK) {
        trim(&fields[i]);
        snprintf(err, errlen, "%s:%d: column '%s': value '%s' %s", name, line, col_names[order[i]], fields[i],
                 cli_num_status_text(st));
        rc = -1;
        break;
      }
      v[order[i]] = x;
    }
    if (rc != 0) break;
    if (p->n > 0 && !(v[COL_T] > p->t_s[p->n - 1])) {
      char b0[FMT_SHORTEST_BUF], b1[FMT_SHORTEST_BUF];
      snprintf(err, errlen, "%s:%d: column 't': %s is not after the previous time %s (t must increase)",
               name, line, fmt_num(b0, v[COL_T]), fmt_num(b1, p->t_s[p->n - 1]));
      rc = -1;
      break;
    }
    p->t_s[p->n] = v[COL_T];
    p->torque_Nm[p->n] = v[COL_TORQUE];
    p->theta_rad[p->n] = v[COL_THETA];
    p->phi_rad[p->n] = v[COL_PHI];
    p->n++;
  }
  if (rc == 0 && !have_header) {
    snprintf(err, errlen, "%s:%d: empty profile (expected a header t,torque,theta,phi)", name, line);
    rc = -1;
  }
  if (rc == 0 && p->n == 0) {
    snprintf(err, errlen, "%s:%d: no data rows after the header", name, line);
    rc = -1;
  }
  if (rc != 0) {
    cli_profile_free(p);
  }
  return rc;
}

int cli_profile_parse(const char *name, const char *text, cli_profile *p, char *err,
                      size_t errlen) {
  memset(p, 0, sizeof *p);
  char *buf = strdup(text);
  if (buf == NULL) {
    snprintf(err, errlen, "%s: out of memory", name);
    return -1;
  }
  int rc = parse_in_place(name, buf, p, err, errlen);
  free(buf);
  return rc;
}

int cli_profile_load(const char *path, cli_profile *p, char *err, size_t errlen) {
  memset(p, 0, sizeof *p);
  /* Within CLI_PROFILE_MAX_BYTES, NUL bytes refused with their line, as the
   * file is read: the name may be a device or a pipe that never ends
   * (/dev/zero filled the memory). */
  char *text = NULL;
  size_t len = 0;
  if (cli_read_text_file(path, CLI_PROFILE_MAX_BYTES, "profile", &text, &len, err, errlen) != 0) {
    return -1;
  }
  int rc = parse_in_place(path, text, p, err, errlen);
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

void cli_profile_at(const cli_profile *p, double t, sparky_input *in) {
  size_t k = cli_profile_next_knot(p, t);
  if (k == 0 || k == p->n) {
    size_t i = k == 0 ? 0 : p->n - 1;
    in->torque_Nm = p->torque_Nm[i];
    in->theta_rad = p->theta_rad[i];
    in->phi_rad = p->phi_rad[i];
    return;
  }
  double t0 = p->t_s[k - 1], t1 = p->t_s[k];
  double f = (t - t0) / (t1 - t0);
  /* Never outside the two knots' values: a profile holding T_max must not
   * ask for T_max + 1 ulp between knots. */
  in->torque_Nm = cli_lerp(p->torque_Nm[k - 1], p->torque_Nm[k], f);
  in->theta_rad = cli_lerp(p->theta_rad[k - 1], p->theta_rad[k], f);
  in->phi_rad = cli_lerp(p->phi_rad[k - 1], p->phi_rad[k], f);
}
