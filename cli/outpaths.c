/* outpaths.c - the output files of a command line (see outpaths.h). */
#include "outpaths.h"

#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "atomic.h"
#include "samefile.h"

/* The output files of c (option name and path), derived ones included. */
typedef struct out_name {
  const char *opt;
  char path[4200];
} out_name;

static size_t output_names(const cli_common *c, out_name *o) {
  size_t n = 0;
  if (c->output != NULL) {
    o[n].opt = "--output";
    snprintf(o[n++].path, sizeof o[0].path, "%s", c->output);
  }
  if (c->gnuplot != NULL) {
    o[n].opt = "--gnuplot";
    snprintf(o[n++].path, sizeof o[0].path, "%s", c->gnuplot);
  }
  if (c->plot != NULL) {
    o[n].opt = "--plot";
    snprintf(o[n++].path, sizeof o[0].path, "%s", c->plot);
  }
  int data_in_output = c->output != NULL && (c->format == CLI_FMT_AUTO || c->format == CLI_FMT_CSV);
  if (c->gnuplot != NULL) {
    char base[4200];
    snprintf(base, sizeof base, "%s", c->gnuplot);
    size_t len = strlen(base);
    if (len > 3 && strcmp(base + len - 3, ".gp") == 0)
      base[len - 3] = '\0';
    if (!data_in_output) {
      o[n].opt = "--gnuplot's data file";
      snprintf(o[n++].path, sizeof o[0].path, "%s.csv", base);
    }
    if (c->plot == NULL) {
      o[n].opt = "--gnuplot's image";
      snprintf(o[n++].path, sizeof o[0].path, "%s.png", base);
    }
  } else if (c->plot != NULL && !data_in_output) {
    o[n].opt = "--plot's data file";
    snprintf(o[n++].path, sizeof o[0].path, "%s.data.csv", c->plot);
  }
  return n;
}

int cli_check_input(const cli_common *c, const char *opt, const char *path) {
  out_name o[6];
  size_t n = output_names(c, o);
  for (size_t i = 0; i < n; ++i) {
    if (cli_same_file(path, o[i].path)) {
      cli_error("%s: %s %s is also %s: it would be overwritten", c->sub, opt, path, o[i].opt);
      return CLI_USAGE;
    }
  }
  return CLI_OK;
}

static int has_control_char(const char *s) {
  for (; *s != '\0'; ++s) {
    if ((unsigned char)*s < 0x20 || *s == 0x7f)
      return 1;
  }
  return 0;
}

/* A file named after --gnuplot's (its data, the image its script draws)
 * must not replace one that exists: the user did not name it.  The
 * message says how to name it. */
static int derived_exists(const cli_common *c, const out_name *o) {
  const int data = strcmp(o->opt, "--gnuplot's data file") == 0;
  if (!data && strcmp(o->opt, "--gnuplot's image") != 0)
    return CLI_OK;
  struct stat st;
  if (lstat(o->path, &st) != 0)
    return CLI_OK;
  cli_error("%s: --gnuplot %s would %s %s, which exists and was not named: %s", c->sub, c->gnuplot,
            data ? "write its data to" : "have gnuplot draw into", o->path,
            data ? "name it with -o (CSV) to replace it, or choose another --gnuplot name"
                 : "name it with --plot to replace it, or choose another --gnuplot name");
  return CLI_USAGE;
}

/* Output i of o[0..i]: it can be written, and is none of the outputs
 * before it. */
static int check_output(const cli_common *c, const out_name *o, size_t i) {
  char resolved[4096], err[8192];
  atomic_kind k = atomic_classify(o[i].path, resolved, sizeof resolved, err, sizeof err);
  if (k == ATOMIC_REFUSED) {
    cli_error("%s: %s %s", c->sub, o[i].opt, err);
    return CLI_USAGE;
  }
  if (k == ATOMIC_REPLACE && atomic_probe_create(o[i].path, resolved, err, sizeof err) != 0) {
    cli_error("%s: %s %s", c->sub, o[i].opt, err);
    return CLI_USAGE;
  }
  /* These names are written into a gnuplot script, where a quoted string
   * cannot hold a line break: the rest of the name would run as gnuplot
   * commands (system("...") included). */
  if ((c->plot != NULL || c->gnuplot != NULL) &&
      (has_control_char(o[i].path) || has_control_char(resolved))) {
    cli_error("%s: %s: the file name has a control character (a line break?); with --plot or "
              "--gnuplot it goes into a gnuplot script, which cannot quote it",
              c->sub, o[i].opt);
    return CLI_USAGE;
  }
  if (k == ATOMIC_DIRECT && strcmp(o[i].opt, "--output") != 0) {
    cli_error("%s: %s %s: must be a regular file (only --output may be a device or FIFO)", c->sub,
              o[i].opt, o[i].path);
    return CLI_USAGE;
  }
  for (size_t j = 0; j < i; ++j) {
    if (cli_same_file(o[i].path, o[j].path)) {
      cli_error("%s: %s %s and %s %s are the same file", c->sub, o[j].opt, o[j].path, o[i].opt,
                o[i].path);
      return CLI_USAGE;
    }
  }
  return derived_exists(c, &o[i]);
}

/* The names as given: not empty, --plot's extension one gnuplot draws. */
static int check_names(cli_common *c) {
  if (c->output != NULL && c->output[0] == '\0') {
    cli_error("%s: -o/--output: empty file name", c->sub);
    return CLI_USAGE;
  }
  if (c->output != NULL && strcmp(c->output, "-") == 0) {
    c->output = NULL; /* the Unix habit: "-" is standard output */
  }
  if (c->gnuplot != NULL && c->gnuplot[0] == '\0') {
    cli_error("%s: --gnuplot: empty file name", c->sub);
    return CLI_USAGE;
  }
  if (c->plot != NULL) {
    size_t len = strlen(c->plot);
    if (!(len > 4 &&
          (strcmp(c->plot + len - 4, ".png") == 0 || strcmp(c->plot + len - 4, ".svg") == 0))) {
      cli_error("%s: --plot: '%s' must end in .png or .svg", c->sub, c->plot);
      return CLI_USAGE;
    }
  }
  return CLI_OK;
}

int cli_outputs_check(cli_common *c) {
  if (check_names(c) != CLI_OK) {
    return CLI_USAGE;
  }
  out_name o[6];
  size_t n = output_names(c, o);
  for (size_t i = 0; i < n; ++i) {
    if (check_output(c, o, i) != CLI_OK) {
      return CLI_USAGE;
    }
  }
  return CLI_OK;
}
