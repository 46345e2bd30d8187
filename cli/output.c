/* output.c - table, CSV and JSON writers (see output.h). */
#include "output.h"

#include <math.h>
#include <string.h>

#include "fmt_shortest.h"

#define TABLE_WIDTH 13

static void csv_text(FILE *f, const char *s);

void out_format_double(char *buf, size_t len, double v) {
  char tmp[FMT_SHORTEST_BUF];
  size_t n = fmt_shortest(tmp, v);
  if (len == 0)
    return;
  if (n >= len)
    n = len - 1; /* never for len >= FMT_SHORTEST_BUF */
  memcpy(buf, tmp, n);
  buf[n] = '\0';
}

/* CSV row assembled in memory and written with one call.  (sweep's CSV and
 * npy grids have their own buffered writer, sweep_writer.h.)  A short fwrite sets the stream's error flag, which
 * out_end checks once per output (ferror), so the counts are not kept. */
static void csv_row(FILE *f, const out_col *cols, size_t ncols, const out_cell *cells) {
  char line[4096];
  size_t used = 0;
  for (size_t i = 0; i < ncols; ++i) {
    if (used + 40 >= sizeof line) {
      (void)fwrite(line, 1, used, f);
      used = 0;
    }
    if (i > 0)
      line[used++] = ',';
    if (!cols[i].is_text) {
      if (cells[i].text == NULL)
        used += fmt_shortest(line + used, cells[i].num);
      continue;
    }
    const char *t = cells[i].text != NULL ? cells[i].text : "";
    size_t tl = strlen(t);
    if (strpbrk(t, ",\"\n\r") == NULL && used + tl + 1 < sizeof line) {
      /* line is a byte buffer written with fwrite, never a C string. */
      memcpy(line + used, t, tl); /* NOLINT(bugprone-not-null-terminated-result) */
      used += tl;
      continue;
    }
    (void)fwrite(line, 1, used, f);
    used = 0;
    csv_text(f, t);
  }
  line[used++] = '\n';
  (void)fwrite(line, 1, used, f);
}

static size_t col_width(const out_col *c) {
  size_t w = strlen(c->name);
  size_t u = strlen(c->unit) + 2;
  if (u > w)
    w = u;
  if (w < TABLE_WIDTH)
    w = TABLE_WIDTH;
  return w;
}

static void csv_text(FILE *f, const char *s) {
  if (strpbrk(s, ",\"\n\r") == NULL) {
    fputs(s, f);
    return;
  }
  fputc('"', f);
  for (const char *p = s; *p != '\0'; ++p) {
    if (*p == '"')
      fputc('"', f);
    fputc(*p, f);
  }
  fputc('"', f);
}

static void json_text(FILE *f, const char *s) {
  fputc('"', f);
  for (const unsigned char *p = (const unsigned char *)s; *p != '\0'; ++p) {
    if (*p == '"' || *p == '\\') {
      fputc('\\', f);
      fputc(*p, f);
    } else if (*p < 0x20) {
      fprintf(f, "\\u%04x", (unsigned)*p);
    } else {
      fputc(*p, f);
    }
  }
  fputc('"', f);
}

void out_begin(out_writer *w, FILE *f, cli_format fmt, const out_col *cols, size_t ncols,
               int vertical) {
  w->f = f;
  w->fmt = fmt == CLI_FMT_AUTO ? CLI_FMT_CSV : fmt;
  w->cols = cols;
  w->ncols = ncols;
  w->nrows = 0;
  w->vertical = vertical;
  switch (w->fmt) {
  case CLI_FMT_CSV:
    for (size_t i = 0; i < ncols; ++i) {
      if (i > 0)
        fputc(',', f);
      fputs(cols[i].name, f);
    }
    fputc('\n', f);
    break;
  case CLI_FMT_NPY: /* not an out_writer format (output.h): out_row refuses it */ break;
  case CLI_FMT_JSON:
    fputs("{\"units\": {", f);
    for (size_t i = 0; i < ncols; ++i) {
      fputs(i > 0 ? ", " : "", f);
      json_text(f, cols[i].name);
      fputs(": ", f);
      json_text(f, cols[i].unit);
    }
    fputs("},\n \"rows\": [", f);
    break;
  case CLI_FMT_TABLE:
  case CLI_FMT_AUTO:
    if (vertical) {
      fprintf(f, "%-20s %-24s %s\n", "quantity", "value", "unit");
      break;
    }
    for (size_t i = 0; i < ncols; ++i) {
      fprintf(f, "%s%*s", i > 0 ? " " : "", (int)col_width(&cols[i]), cols[i].name);
    }
    fputc('\n', f);
    for (size_t i = 0; i < ncols; ++i) {
      char u[64];
      snprintf(u, sizeof u, "[%s]", cols[i].unit[0] != '\0' ? cols[i].unit : "-");
      fprintf(f, "%s%*s", i > 0 ? " " : "", (int)col_width(&cols[i]), u);
    }
    fputc('\n', f);
    break;
  }
}

int out_row(out_writer *w, const out_cell *cells) {
  for (size_t i = 0; i < w->ncols; ++i) {
    if (!w->cols[i].is_text && cells[i].text == NULL && !isfinite(cells[i].num)) {
      return -1;
    }
  }
  FILE *f = w->f;
  char buf[64];
  switch (w->fmt) {
  case CLI_FMT_CSV: csv_row(f, w->cols, w->ncols, cells); break;
  case CLI_FMT_NPY: return -1; /* sweep writes npy itself (sweep_writer.h) */
  case CLI_FMT_JSON:
    fputs(w->nrows > 0 ? ",\n  {" : "\n  {", f);
    for (size_t i = 0; i < w->ncols; ++i) {
      fputs(i > 0 ? ", " : "", f);
      json_text(f, w->cols[i].name);
      fputs(": ", f);
      if (w->cols[i].is_text) {
        json_text(f, cells[i].text != NULL ? cells[i].text : "");
      } else if (cells[i].text != NULL) {
        fputs("null", f);
      } else {
        out_format_double(buf, sizeof buf, cells[i].num);
        fputs(buf, f);
      }
    }
    fputc('}', f);
    break;
  case CLI_FMT_TABLE:
  case CLI_FMT_AUTO:
    if (w->vertical) {
      if (w->nrows > 0)
        fputc('\n', f);
      for (size_t i = 0; i < w->ncols; ++i) {
        if (w->cols[i].is_text || cells[i].text != NULL) {
          fprintf(f, "%-20s %-24s %s\n", w->cols[i].name,
                  cells[i].text != NULL ? cells[i].text : "", w->cols[i].unit);
        } else {
          fprintf(f, "%-20s %-24.10g %s\n", w->cols[i].name, cells[i].num, w->cols[i].unit);
        }
      }
      break;
    }
    for (size_t i = 0; i < w->ncols; ++i) {
      int wd = (int)col_width(&w->cols[i]);
      if (w->cols[i].is_text || cells[i].text != NULL) {
        fprintf(f, "%s%*s", i > 0 ? " " : "", wd, cells[i].text != NULL ? cells[i].text : "");
      } else {
        fprintf(f, "%s%*.6g", i > 0 ? " " : "", wd, cells[i].num);
      }
    }
    fputc('\n', f);
    break;
  }
  w->nrows++;
  return 0;
}

int out_end(out_writer *w) {
  if (w->fmt == CLI_FMT_JSON) {
    fputs("\n ]}\n", w->f);
  }
  if (fflush(w->f) != 0) {
    return -1;
  }
  return ferror(w->f) ? -1 : 0;
}

/* ------------------------------------------------------------------ npy */

size_t out_npy_size(out_npy_type t) {
  switch (t) {
  case OUT_NPY_F8: return 8;
  case OUT_NPY_U4: return 4;
  case OUT_NPY_U1: return 1;
  }
  return 0;
}

/* numpy's type string in this host's byte order (the records are written
 * from memory as they are). */
static const char *npy_descr(out_npy_type t) {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
  static const char *const d[3] = {">f8", ">u4", "|u1"};
#else
  static const char *const d[3] = {"<f8", "<u4", "|u1"};
#endif
  return d[t];
}

static int npy_name_ok(const char *s) {
  if (s == NULL || s[0] == '\0')
    return 0;
  for (const char *p = s; *p != '\0'; ++p) {
    char c = *p;
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_'))
      return 0;
  }
  return 1;
}

/* n rounded up to a multiple of 64 (numpy aligns the data to 64 bytes). */
static size_t round_up_64(size_t n) { return (n + 63u) / 64u * 64u; }

size_t out_npy_header(char *buf, size_t len, const out_npy_field *fields, size_t nfields,
                      unsigned long long n, char *err, size_t errlen) {
  const size_t PRE = 10, MAX_TOTAL = 65535 + 10; /* magic, version, length; v1.0's limit */
  if (len < 64u) {                               /* the shortest header is 64 bytes */
    snprintf(err, errlen, "npy: buffer too small for the header");
    return 0;
  }
  /* The dict is written straight into place; cap: the buffer and v1.0. */
  size_t cap = len > MAX_TOTAL ? MAX_TOTAL : len;
  char *dict = buf + PRE;
  size_t room = cap - PRE - 1; /* the final '\n' */
  size_t used = 0;
  for (size_t i = 0; i <= nfields + 1; ++i) {
    int w;
    if (i == 0) {
      w = snprintf(dict, room, "{'descr': [");
    } else if (i <= nfields) {
      const out_npy_field *f = &fields[i - 1];
      if (!npy_name_ok(f->name)) {
        snprintf(err, errlen, "npy: field name '%s' is not letters, digits and '_'",
                 f->name != NULL ? f->name : "(null)");
        return 0;
      }
      w = snprintf(dict + used, room - used, "%s('%s', '%s')", i > 1 ? ", " : "", f->name,
                   npy_descr(f->type));
    } else {
      w = snprintf(dict + used, room - used, "], 'fortran_order': False, 'shape': (%llu,), }", n);
    }
    if (w < 0 || (size_t)w >= room - used) {
      snprintf(err, errlen, "npy: the header does not fit in %zu bytes", cap);
      return 0;
    }
    used += (size_t)w;
  }
  /* magic (6) + version (2) + length (2) + dict + spaces + '\n', to 64 */
  size_t total = round_up_64(PRE + used + 1);
  if (total > cap) {
    snprintf(err, errlen, "npy: the header does not fit in %zu bytes", cap);
    return 0;
  }
  size_t hlen = total - PRE;
  static const unsigned char magic[8] = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0}; /* format 1.0 */
  memcpy(buf, magic, sizeof magic);
  buf[8] = (char)(hlen & 0xffu);
  buf[9] = (char)(hlen >> 8);
  memset(dict + used, ' ', total - PRE - used - 1);
  buf[total - 1] = '\n';
  return total;
}
