/* paramfile.c - parameter files through libinih, --set, default location. */
#include "paramfile.h"

#include <ctype.h>
#include <ini.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "parse.h"
#include "textfile.h"

#ifndef SPARKY_DYN_DATADIR
#define SPARKY_DYN_DATADIR "/usr/local/share/sparky-dyn"
#endif

const char *const cli_param_keys[CLI_PARAM_COUNT] = {"m1",  "m2",   "M",    "r1",    "r2",
                                                     "l2",  "mu3",  "g",    "e_x",   "e_y",
                                                     "l_L", "mu_w", "mu_L", "T_max", "eq6_inertia"};

const char *const cli_body_keys[CLI_BODY_KEY_COUNT] = {"J_w", "I2", "restitution"};

/* Index of a body key, or -1. */
static int body_index(const char *key) {
  for (int i = 0; i < CLI_BODY_KEY_COUNT; ++i)
    if (strcmp(key, cli_body_keys[i]) == 0)
      return i;
  return -1;
}

#define ALL_KEYS                                                                                   \
  "m1 m2 M r1 r2 l2 mu3 g e_x e_y l_L mu_w mu_L T_max eq6_inertia; J_w I2 restitution"

const char *cli_param_unit(const char *key) {
  static const char *const units[CLI_PARAM_COUNT] = {"kg", "kg", "kg", "m", "m", "m",   "", "m/s^2",
                                                     "m",  "m",  "m",  "",  "",  "N*m", ""};
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    if (strcmp(key, cli_param_keys[i]) == 0) {
      return units[i];
    }
  }
  return NULL;
}

sparky_real *cli_param_field(sparky_params *p, const char *key) {
  /* The array is const already; cppcheck asks for const elements, which the
   * non-const result (the caller writes through it) rules out. */
  /* cppcheck-suppress constVariable */
  sparky_real *const fields[CLI_PARAM_COUNT] = {
      &p->m1_kg, &p->m2_kg, &p->M_kg,  &p->r1_m, &p->r2_m, &p->l2_m,     &p->mu3,        &p->g_mps2,
      &p->e_x_m, &p->e_y_m, &p->l_L_m, &p->mu_w, &p->mu_L, &p->T_max_Nm, &p->eq6_inertia};
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    if (strcmp(key, cli_param_keys[i]) == 0) {
      return fields[i];
    }
  }
  return NULL;
}

/* State shared by the line reader and the inih handler.  libinih (as built
 * by Debian) does not pass line numbers to the handler, so the reader counts
 * the lines it hands over: when the handler runs, `line` is the line being
 * parsed (multi-line values are switched off). */
typedef struct load_ctx {
  char *next; /* the rest of the file's text (read whole, NUL-free) */
  const char *path;
  sparky_params *p;
  int line;
  int seen_line[CLI_PARAM_COUNT];
  double body[CLI_BODY_KEY_COUNT]; /* the body keys' values */
  int body_line[CLI_BODY_KEY_COUNT];
  int nkeys;       /* keys given so far */
  char base[4096]; /* the 'base = ...' directive's value, "" if none */
  int base_line;
  int failed;
  char *err;
  size_t errlen;
} load_ctx;

/* The key at the start of a raw line, for messages ("?" if none). */
static void raw_key(const char *line, char *key, size_t len) {
  while (*line == ' ' || *line == '\t')
    ++line;
  size_t n = strcspn(line, " \t=:;#");
  if (n == 0) {
    snprintf(key, len, "?");
    return;
  }
  snprintf(key, len, "%.*s", (int)n, line);
}

/* Lines are read whole here, checked against the documented format and
 * handed to inih without their comment: inih as packaged also accepts ':' as
 * the delimiter and ';' comments, and has a fixed line buffer (num). */
static char *reader(char *str, int num, void *stream) {
  load_ctx *c = stream;
  if (c->failed) {
    return NULL;
  }
  if (c->next == NULL || *c->next == '\0') {
    return NULL; /* end of the file */
  }
  /* The line is cut out of the file's text in place.  The text has no NUL
   * byte (cli_read_text_file refuses one, which would end a line early:
   * "M = 1<NUL>5" read as M = 1). */
  char *line = c->next;
  char *nl = strchr(line, '\n');
  if (nl != NULL) {
    *nl = '\0';
    c->next = nl + 1;
  } else {
    c->next = NULL;
  }
  ++c->line;
  line[strcspn(line, "\r\n")] = '\0';
  line[strcspn(line, "#")] = '\0'; /* '#' starts a comment anywhere */
  size_t len = strlen(line);
  while (len > 0 && (line[len - 1] == ' ' || line[len - 1] == '\t'))
    line[--len] = '\0';
  /* A section header is refused where it stands, with its own line number:
   * inih would otherwise take it silently when no key follows ("[sec]" at
   * the end, "[]").  The handler's section test is only a guard now, kept
   * in case this reader and inih ever disagree on what a header is. */
  const char *first = line;
  while (isspace((unsigned char)*first)) { /* as inih skips before its '[' test */
    ++first;
  }
  if (*first == '[') {
    c->failed = 1;
    snprintf(c->err, c->errlen, "%s:%d: sections ('%s') are not allowed", c->path, c->line, first);
    return NULL;
  }
  char key[64];
  raw_key(line, key, sizeof key);
  const char *bad = NULL;
  if (strchr(line, ';') != NULL) {
    bad = "';' is not a comment character (comments start with '#')";
  } else if (strchr(line, ':') != NULL) {
    bad = "expected 'key = value' (':' is not a delimiter)";
  } else if (len > CLI_PARAM_MAX_LINE || len + 2 > (size_t)num) {
    c->failed = 1;
    snprintf(c->err, c->errlen, "%s:%d: line too long (at most %d characters before a '#' comment)",
             c->path, c->line, CLI_PARAM_MAX_LINE);
    return NULL;
  }
  if (bad != NULL) {
    c->failed = 1;
    snprintf(c->err, c->errlen, "%s:%d: key '%s': %s", c->path, c->line, key, bad);
    return NULL;
  }
  memcpy(str, line, len);
  str[len] = '\n';
  str[len + 1] = '\0';
  return str;
}

/* 'base = default' or 'base = FILE': which set the file's keys override.
 * It must come first, so that the file reads as "this set, but ...". */
static int base_directive(load_ctx *c, const char *value) {
  if (c->base_line != 0) {
    snprintf(c->err, c->errlen, "%s:%d: 'base' given twice (first on line %d)", c->path, c->line,
             c->base_line);
    return 0;
  }
  if (c->nkeys > 0) {
    snprintf(c->err, c->errlen,
             "%s:%d: 'base' must come before the keys (they override the set it names)", c->path,
             c->line);
    return 0;
  }
  if (value[0] == '\0' || strlen(value) >= sizeof c->base) {
    snprintf(c->err, c->errlen, "%s:%d: 'base' needs 'default' or a parameter file's name", c->path,
             c->line);
    return 0;
  }
  snprintf(c->base, sizeof c->base, "%s", value);
  c->base_line = c->line;
  c->failed = 0;
  return 1;
}

static int handler(void *user, const char *section, const char *name, const char *value) {
  load_ctx *c = user;
  if (c->failed) {
    return 0;
  }
  c->failed = 1; /* cleared at the end on success */
  if (section != NULL && section[0] != '\0') {
    snprintf(c->err, c->errlen, "%s:%d: key '%s': sections ([%s]) are not allowed", c->path,
             c->line, name, section);
    return 0;
  }
  if (strcmp(name, "base") == 0) {
    return base_directive(c, value);
  }
  sparky_real *field = cli_param_field(c->p, name);
  const int body = body_index(name);
  if (field == NULL && body < 0) {
    snprintf(c->err, c->errlen, "%s:%d: unknown key '%s' (keys: " ALL_KEYS ")", c->path, c->line,
             name);
    return 0;
  }
  size_t idx = 0;
  while (field != NULL && strcmp(cli_param_keys[idx], name) != 0) {
    ++idx;
  }
  const int first = field != NULL ? c->seen_line[idx] : c->body_line[body];
  if (first != 0) {
    snprintf(c->err, c->errlen, "%s:%d: key '%s': duplicate (first given on line %d)", c->path,
             c->line, name, first);
    return 0;
  }
  double v = 0.0;
  cli_num_status st = cli_parse_double(value, &v);
  if (st != CLI_NUM_OK) {
    snprintf(c->err, c->errlen, "%s:%d: key '%s': value '%s' %s", c->path, c->line, name, value,
             cli_num_status_text(st));
    return 0;
  }
  c->nkeys++;
  c->failed = 0;
  if (field == NULL) {
    c->body_line[body] = c->line;
    c->body[body] = v;
    return 1;
  }
  c->seen_line[idx] = c->line;
  *field = (sparky_real)v;
  return 1;
}

/* One file's own keys into *own (seen_line[i]: the line of key i, 0 when
 * not given) and its base directive into c->base.  Returns 0, -1 (message
 * in err), or -2 when the file cannot be read (message in err, without
 * the file that named it). */
static int load_one(load_ctx *c, const char *path, sparky_params *own, char *err, size_t errlen) {
  /* Comments are removed by the reader; '#' only, in case. */
  static char inline_prefixes[] = "#";
  static char start_prefixes[] = "#";
  ini_inline_comment_prefixes = inline_prefixes;
  ini_start_comment_prefixes = start_prefixes;
  ini_allow_inline_comments = true;
  ini_allow_multiline = false;
  ini_allow_no_value = false;
  ini_stop_on_first_error = true;

  memset(c, 0, sizeof *c);
  c->path = path;
  c->p = own;
  c->err = err;
  c->errlen = errlen;
  /* Read whole first, within CLI_PARAM_MAX_BYTES: the name may be a device
   * or a pipe that never ends (/dev/zero grew the line buffer to gigabytes,
   * then was reported as "key 'm1' is missing"). */
  char *text = NULL;
  size_t len = 0;
  if (cli_read_text_file(path, CLI_PARAM_MAX_BYTES, "parameter file", &text, &len, err, errlen) !=
      0) {
    return -2;
  }
  c->next = text;
  int rc = ini_parse_stream(reader, c, handler, c);
  free(text);
  if (c->failed) {
    return -1; /* message already written */
  }
  if (rc > 0) {
    snprintf(err, errlen, "%s:%d: expected 'key = value'", path, rc);
    return -1;
  }
  if (rc < 0) {
    snprintf(err, errlen, "%s: cannot parse (libinih error %d)", path, rc);
    return -1;
  }
  return 0;
}

/* The file a base directive names: the default set, or a path relative
 * to the directory of the file that names it. */
static int base_path(const char *from, const char *base, char *out, size_t outlen, char *err,
                     size_t errlen) {
  if (strcmp(base, "default") == 0) {
    return cli_params_installed_path(out, outlen, err, errlen);
  }
  const char *slash = strrchr(from, '/');
  int n = base[0] == '/' || slash == NULL
              ? snprintf(out, outlen, "%s", base)
              : snprintf(out, outlen, "%.*s/%s", (int)(slash - from), from, base);
  if (n < 0 || (size_t)n >= outlen) {
    snprintf(err, errlen, "the name is too long");
    return -1;
  }
  return 0;
}

/* Index of the file in o->files that is the same file as path (stat), or
 * -1; the identity of path into *id. */
static int seen_file(const cli_param_origin *o, const char *path, struct stat *id) {
  if (stat(path, id) != 0) {
    return -1; /* reading it will say why */
  }
  for (size_t i = 0; i < o->nfiles; ++i) {
    if (o->dev[i] == id->st_dev && o->ino[i] == id->st_ino) {
      return (int)i;
    }
  }
  return -1;
}

/* Read the chain of files from path through its bases into o (names,
 * identities) with each file's own keys in own[i] (seen[i][k]: the line of
 * key k in file i, 0 when not given), the body keys of the first file that
 * gives each into *body.  0, or -1 with the message in err. */
static int read_chain(const char *path, cli_param_origin *o, sparky_params own[CLI_PARAM_MAX_FILES],
                      int seen[CLI_PARAM_MAX_FILES][CLI_PARAM_COUNT], cli_body_set *body, char *err,
                      size_t errlen) {
  load_ctx c;
  char asked[sizeof c.base]; /* the value of the directive that named file i */
  asked[0] = '\0';
  int asked_line = 0;
  snprintf(o->files[0], sizeof o->files[0], "%s", path);
  for (size_t i = 0;; ++i) {
    struct stat id;
    memset(&id, 0, sizeof id);
    (void)seen_file(o, o->files[i], &id);
    o->dev[i] = id.st_dev;
    o->ino[i] = id.st_ino;
    o->nfiles = i + 1;
    char why[8192];
    memset(&own[i], 0, sizeof own[i]);
    int rc = load_one(&c, o->files[i], &own[i], why, sizeof why);
    if (rc == -2 && i > 0) {
      /* a file that cannot be read is named with the line that asked for it */
      snprintf(err, errlen, "%s:%d: base = %s: %s", o->files[i - 1], asked_line, asked, why);
      return -1;
    }
    if (rc != 0) {
      snprintf(err, errlen, "%s", why);
      return -1;
    }
    memcpy(seen[i], c.seen_line, sizeof c.seen_line);
    for (int k = 0; k < CLI_BODY_KEY_COUNT; ++k) {
      if (c.body_line[k] != 0 && !body->given[k]) { /* the file over its bases wins */
        body->given[k] = 1;
        body->value[k] = c.body[k];
        body->file[k] = (int)i;
        body->line[k] = c.body_line[k];
      }
    }
    if (c.base_line == 0) {
      return 0;
    }
    const char *from = o->files[i];
    char next[sizeof o->files[0]];
    if (base_path(from, c.base, next, sizeof next, why, sizeof why) != 0) {
      snprintf(err, errlen, "%s:%d: base = %s: %s", from, c.base_line, c.base, why);
      return -1;
    }
    int again = seen_file(o, next, &id);
    if (again >= 0) {
      snprintf(err, errlen, "%s:%d: base = %s: %s is in the chain already: the bases form a cycle",
               from, c.base_line, c.base, o->files[again]);
      return -1;
    }
    if (i + 1 >= CLI_PARAM_MAX_FILES) {
      snprintf(err, errlen, "%s:%d: base = %s: too deep (at most %d files in a chain of bases)",
               from, c.base_line, c.base, CLI_PARAM_MAX_FILES);
      return -1;
    }
    snprintf(o->files[i + 1], sizeof o->files[0], "%s", next);
    snprintf(asked, sizeof asked, "%s", c.base);
    asked_line = c.base_line;
  }
}

/* Load path and its bases into *p: the last file of the chain gives every
 * key, each file above it overrides its own. */
static int load_chain(const char *path, sparky_params *p, cli_param_origin *o, cli_body_set *body,
                      char *err, size_t errlen) {
  sparky_params own[CLI_PARAM_MAX_FILES];
  int seen[CLI_PARAM_MAX_FILES][CLI_PARAM_COUNT];
  memset(body, 0, sizeof *body);
  if (read_chain(path, o, own, seen, body, err, errlen) != 0) {
    return -1;
  }
  const size_t last = o->nfiles - 1;
  for (size_t k = 0; k < CLI_PARAM_COUNT; ++k) {
    if (seen[last][k] == 0) {
      snprintf(err, errlen,
               "%s: key '%s' is missing (every key must be given, or a first line 'base = "
               "default' overlays the default set)",
               o->files[last], cli_param_keys[k]);
      return -1;
    }
  }
  for (size_t i = o->nfiles; i-- > 0;) {
    for (size_t k = 0; k < CLI_PARAM_COUNT; ++k) {
      if (seen[i][k] == 0) {
        continue;
      }
      *cli_param_field(p, cli_param_keys[k]) = *cli_param_field(&own[i], cli_param_keys[k]);
      o->file_of[k] = (int)i;
      o->line_of[k] = seen[i][k];
    }
  }
  return 0;
}

int cli_params_load_origin(const char *path, sparky_params *p, cli_param_origin *o, char *err,
                           size_t errlen) {
  memset(o, 0, sizeof *o);
  cli_body_set body;
  return load_chain(path, p, o, &body, err, errlen);
}

int cli_params_load_body(const char *path, cli_body_set *b, char *err, size_t errlen) {
  cli_param_origin *o = malloc(sizeof *o);
  if (o == NULL) {
    snprintf(err, errlen, "%s: out of memory", path);
    return -1;
  }
  memset(o, 0, sizeof *o);
  sparky_params p;
  memset(&p, 0, sizeof p);
  const int rc = load_chain(path, &p, o, b, err, errlen);
  for (int k = 0; rc == 0 && k < CLI_BODY_KEY_COUNT; ++k)
    if (b->given[k])
      snprintf(b->where[k], sizeof b->where[k], "%s:%d", o->files[b->file[k]], b->line[k]);
  free(o);
  return rc;
}

int cli_params_load(const char *path, sparky_params *p, char *err, size_t errlen) {
  int lines[CLI_PARAM_COUNT];
  return cli_params_load_lines(path, p, lines, err, errlen);
}

int cli_params_load_lines(const char *path, sparky_params *p, int lines[CLI_PARAM_COUNT], char *err,
                          size_t errlen) {
  cli_param_origin *o = malloc(sizeof *o);
  if (o == NULL) {
    snprintf(err, errlen, "%s: out of memory", path);
    return -1;
  }
  int rc = cli_params_load_origin(path, p, o, err, errlen);
  if (rc == 0) {
    memcpy(lines, o->line_of, sizeof o->line_of);
  }
  free(o);
  return rc;
}

/* An assignment's key into key; -1 (message) when it has none. */
static int set_key(const char *assignment, char *key, size_t len, char *err, size_t errlen) {
  const char *eq = strchr(assignment, '=');
  const size_t klen = eq != NULL ? (size_t)(eq - assignment) : 0;
  if (eq == NULL || klen == 0 || klen >= len) {
    snprintf(err, errlen, "--set '%s': expected KEY=VALUE", assignment);
    return -1;
  }
  memcpy(key, assignment, klen);
  key[klen] = '\0';
  return 0;
}

int cli_params_set_body(cli_body_set *b, const char *assignment, char *err, size_t errlen) {
  char key[64];
  if (set_key(assignment, key, sizeof key, err, errlen) != 0)
    return -1;
  const int k = body_index(key);
  if (k < 0)
    return 0;
  double v = 0.0;
  const cli_num_status st = cli_parse_double(assignment + strlen(key) + 1, &v);
  if (st != CLI_NUM_OK) {
    snprintf(err, errlen, "--set: key '%s': value '%s' %s", key, assignment + strlen(key) + 1,
             cli_num_status_text(st));
    return -1;
  }
  b->given[k] = 1;
  b->value[k] = v;
  snprintf(b->where[k], sizeof b->where[k], "--set %.4000s", assignment);
  return 1;
}

int cli_params_set(sparky_params *p, const char *assignment, char *err, size_t errlen) {
  cli_body_set unused;
  memset(&unused, 0, sizeof unused);
  const int body = cli_params_set_body(&unused, assignment, err, errlen);
  if (body != 0)
    return body < 0 ? -1 : 0; /* a body key: checked here, applied by its user */
  const char *eq = strchr(assignment, '=');
  if (eq == NULL) {
    snprintf(err, errlen, "--set '%s': expected KEY=VALUE", assignment);
    return -1;
  }
  char key[64];
  size_t klen = (size_t)(eq - assignment);
  if (klen == 0 || klen >= sizeof key) {
    snprintf(err, errlen, "--set '%s': expected KEY=VALUE", assignment);
    return -1;
  }
  memcpy(key, assignment, klen);
  key[klen] = '\0';
  sparky_real *field = cli_param_field(p, key);
  if (field == NULL) {
    snprintf(err, errlen, "--set: unknown key '%s' (keys: " ALL_KEYS ")", key);
    return -1;
  }
  double v = 0.0;
  cli_num_status st = cli_parse_double(eq + 1, &v);
  if (st != CLI_NUM_OK) {
    snprintf(err, errlen, "--set: key '%s': value '%s' %s", key, eq + 1, cli_num_status_text(st));
    return -1;
  }
  *field = (sparky_real)v;
  return 0;
}

static int readable(const char *path) { return access(path, R_OK) == 0; }

/* Is the running executable in the build tree's bin directory? */
static int in_build_tree(const char *exe_dir) {
#ifdef SPARKY_DYN_BUILDBIN
  char *a = realpath(exe_dir, NULL);
  char *b = realpath(SPARKY_DYN_BUILDBIN, NULL);
  int same = a != NULL && b != NULL && strcmp(a, b) == 0;
  free(a);
  free(b);
  return same;
#else
  (void)exe_dir;
  return 0;
#endif
}

static int take(const char *cand, char *out, size_t outlen) {
  if (!readable(cand)) {
    return 0;
  }
  char *real = realpath(cand, NULL);
  int ok = real != NULL && (size_t)snprintf(out, outlen, "%s", real) < outlen;
  free(real);
  return ok;
}

int cli_params_default_path(char *out, size_t outlen, char *err, size_t errlen) {
  const char *env = getenv("SPARKY_DYN_PARAMS");
  if (env != NULL && env[0] != '\0') {
    if ((size_t)snprintf(out, outlen, "%s", env) >= outlen) {
      snprintf(err, errlen, "SPARKY_DYN_PARAMS is too long");
      return -1;
    }
    return 0;
  }
  return cli_params_installed_path(out, outlen, err, errlen);
}

int cli_params_installed_path(char *out, size_t outlen, char *err, size_t errlen) {
  char exe[4096];
  ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
  char tried[3 * 4200 + 256];
  tried[0] = '\0';
  int build_tree = 0;
  if (n > 0) {
    exe[n] = '\0';
    char *slash = strrchr(exe, '/');
    if (slash != NULL) {
      *slash = '\0';
      build_tree = in_build_tree(exe);
      const char *rel[2] = {"/../../data/sparky.params", "/../share/sparky-dyn/sparky.params"};
      for (int i = 0; i < 2; ++i) {
        char cand[4200];
        if ((size_t)snprintf(cand, sizeof cand, "%s%s", exe, rel[i]) < sizeof cand &&
            take(cand, out, outlen)) {
          return 0;
        }
        size_t used = strlen(tried);
        snprintf(tried + used, sizeof tried - used, "%s%s, ", exe, rel[i]);
      }
    }
  }
  const char *inst = SPARKY_DYN_DATADIR "/sparky.params";
  if (take(inst, out, outlen)) {
    return 0;
  }
  size_t used = strlen(tried);
  snprintf(tried + used, sizeof tried - used, "%s", inst);
#ifdef SPARKY_DYN_SRCDATA
  /* Only a binary still in the build tree's bin directory (a build
   * directory outside the source tree, BUILD=/elsewhere) may use the source
   * tree's file: a copy elsewhere must find its own. */
  if (build_tree) {
    const char *src = SPARKY_DYN_SRCDATA "/sparky.params";
    if (take(src, out, outlen)) {
      return 0;
    }
    used = strlen(tried);
    snprintf(tried + used, sizeof tried - used, ", %s", src);
  }
#else
  (void)build_tree;
#endif
  snprintf(
      err, errlen,
      "no default parameter file found (tried %s); give --params FILE or set SPARKY_DYN_PARAMS",
      tried);
  return -1;
}

/* Each key's own range (sparky.h: SPARKY_VALUE_MIN / SPARKY_VALUE_MAX), and
 * |l_L| <= e_y/2, eq6_inertia = +-1. */
int cli_param_key_check(const sparky_params *pc, size_t idx, char *reason, size_t len) {
  if (idx >= CLI_PARAM_COUNT) {
    snprintf(reason, len, "no such parameter");
    return -1;
  }
  sparky_params p = *pc;
  double v = (double)*cli_param_field(&p, cli_param_keys[idx]);
  const char *k = cli_param_keys[idx];
  if (!isfinite(v)) {
    snprintf(reason, len, "%.9g is not finite", v);
    return -1;
  }
  if (strcmp(k, "eq6_inertia") == 0) {
    if (v != -1.0 && v != 1.0) {
      snprintf(reason, len, "%.9g is neither -1 nor +1", v);
      return -1;
    }
    return 0;
  }
  if (fabs(v) > SPARKY_VALUE_MAX) {
    snprintf(reason, len, "%.9g exceeds 1e6 in magnitude (SPARKY_VALUE_MAX)", v);
    return -1;
  }
  int friction = strcmp(k, "mu3") == 0 || strcmp(k, "mu_w") == 0 || strcmp(k, "mu_L") == 0;
  if (friction) {
    if (v < 0.0) {
      snprintf(reason, len, "%.9g: a friction coefficient must not be negative", v);
      return -1;
    }
    return 0;
  }
  if (strcmp(k, "l_L") == 0) {
    double half = 0.5 * (double)p.e_y_m;
    if (isfinite(half) && half > 0.0 && fabs(v) > half) {
      snprintf(reason, len,
               "|l_L| = %.9g exceeds e_y/2 = %.9g (the contact point is off the object)", fabs(v),
               half);
      return -1;
    }
    return 0;
  }
  /* the rest must be positive: masses, lengths, g, T_max */
  if (v <= 0.0) {
    const char *what = idx <= 2                  ? "a mass"
                       : strcmp(k, "g") == 0     ? "g"
                       : strcmp(k, "T_max") == 0 ? "T_max"
                                                 : "a length";
    snprintf(reason, len, "%.9g: %s must be positive", v, what);
    return -1;
  }
  if (v < SPARKY_VALUE_MIN) {
    snprintf(reason, len, "%.9g is below 1e-3 (SPARKY_VALUE_MIN)", v);
    return -1;
  }
  return 0;
}
