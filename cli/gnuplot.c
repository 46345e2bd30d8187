/* gnuplot.c - scripts, rendering and the shared output step (gnuplot.h). */
#include "gnuplot.h"

#include <errno.h>
#include <spawn.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "atomic.h"

extern char **environ;

void gp_quote(FILE *f, const char *s) {
  fputc('\'', f);
  for (const char *p = s; *p != '\0'; ++p) {
    if (*p == '\'') fputc('\'', f);
    fputc(*p, f);
  }
  fputc('\'', f);
}

int gp_run(const char *script, char *err, size_t errlen) {
  const char *prog = getenv("SPARKY_DYN_GNUPLOT");
  if (prog == NULL || prog[0] == '\0') {
    prog = "gnuplot";
  }
  char *argv[3] = {(char *)prog, (char *)script, NULL};
  pid_t pid;
  int rc = posix_spawnp(&pid, prog, NULL, NULL, argv, environ);
  if (rc != 0) {
    if (rc == ENOENT) {
      snprintf(err, errlen, "gnuplot not found ('%s' is not on PATH); install gnuplot (Debian: apt-get install gnuplot-nox) or drop --plot", prog);
    } else {
      snprintf(err, errlen, "cannot run %s: %s", prog, strerror(rc));
    }
    return -1;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      snprintf(err, errlen, "waiting for %s: %s", prog, strerror(errno));
      return -1;
    }
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127) {
    snprintf(err, errlen, "gnuplot not found ('%s' could not be run); install gnuplot (Debian: gnuplot-nox)", prog);
    return -1;
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    snprintf(err, errlen, "%s failed on %s (status %d)", prog, script, WIFEXITED(status) ? WEXITSTATUS(status) : -1);
    return -1;
  }
  return 0;
}

static int ends_with(const char *s, const char *suf) {
  size_t a = strlen(s), b = strlen(suf);
  return a >= b && strcmp(s + a - b, suf) == 0;
}

/* Header of every script: output file, terminal by kind's extension, CSV. */
static void script_header(FILE *f, const char *image, const char *kind) {
  fputs("# gnuplot script written by " CLI_PROG " (run: gnuplot THIS_FILE)\n", f);
  if (ends_with(kind, ".svg")) {
    fputs("set terminal svg size 1000,750 dynamic enhanced font 'sans,11'\n", f);
  } else {
    fputs("set terminal pngcairo size 1000,750 enhanced font 'sans,10'\n", f);
  }
  fputs("set output ", f);
  gp_quote(f, image);
  fputs("\nset datafile separator ','\nset key outside right top\nset grid\n", f);
}

static int write_script(const char *path, const char *image, const char *data, cli_plot_fn plot, void *ctx) {
  char err[8192];
  atomic_file af;
  if (atomic_open(&af, path, err, sizeof err) != 0) {
    cli_error("%s", err);
    return CLI_RUNTIME;
  }
  script_header(af.f, image, image);
  plot(af.f, data, ctx);
  fputs("unset output\n", af.f);
  if (atomic_commit(&af, err, sizeof err) != 0) {
    cli_error("%s", err);
    return CLI_RUNTIME;
  }
  return CLI_OK;
}

static int write_data(const char *path, cli_format fmt, cli_data_fn data, void *ctx) {
  char err[8192];
  atomic_file af;
  if (atomic_open(&af, path, err, sizeof err) != 0) {
    cli_error("%s", err);
    return CLI_RUNTIME;
  }
  if (data(af.f, fmt, ctx) != 0) {
    atomic_abort(&af);
    return CLI_RUNTIME;
  }
  if (atomic_commit(&af, err, sizeof err) != 0) {
    cli_error("%s", err);
    return CLI_RUNTIME;
  }
  return CLI_OK;
}

/* Render: temporary script and image, gnuplot, then rename the image. */
static int render(const char *image, const char *data, cli_plot_fn plot, void *ctx) {
  char err[8192];
  atomic_file img, gp;
  if (atomic_open(&img, image, err, sizeof err) != 0) {
    cli_error("%s", err);
    return CLI_RUNTIME;
  }
  fclose(img.f); /* gnuplot writes the temporary image itself */
  img.f = NULL;
  char script[4200];
  snprintf(script, sizeof script, "%s.gp", image);
  if (atomic_open(&gp, script, err, sizeof err) != 0) {
    cli_error("%s", err);
    atomic_abort(&img);
    return CLI_RUNTIME;
  }
  script_header(gp.f, img.tmp, image);
  plot(gp.f, data, ctx);
  fputs("unset output\n", gp.f);
  int bad = fflush(gp.f) != 0 || ferror(gp.f);
  fclose(gp.f);
  gp.f = NULL;
  if (bad) {
    cli_error("%s: write error", gp.tmp);
    atomic_abort(&gp);
    atomic_abort(&img);
    return CLI_RUNTIME;
  }
  int rc = gp_run(gp.tmp, err, sizeof err);
  atomic_abort(&gp); /* removes the temporary script */
  if (rc != 0) {
    cli_error("--plot %s: %s", image, err);
    atomic_abort(&img);
    return CLI_RUNTIME;
  }
  struct stat st;
  if (stat(img.tmp, &st) != 0 || st.st_size == 0) {
    cli_error("--plot %s: gnuplot wrote no image", image);
    atomic_abort(&img);
    return CLI_RUNTIME;
  }
  if (rename(img.tmp, image) != 0) {
    cli_error("--plot %s: cannot rename into place: %s", image, strerror(errno));
    atomic_abort(&img);
    return CLI_RUNTIME;
  }
  atomic_release(&img); /* renamed: forget the temporary name */
  return CLI_OK;
}

int cli_emit(const cli_common *c, cli_data_fn data, void *data_ctx, cli_plot_fn plot, void *plot_ctx) {
  FILE *dest = stdout;
  cli_format fmt = c->format;
  int rc = CLI_OK;
  if (c->output != NULL) {
    if (fmt == CLI_FMT_AUTO) {
      fmt = CLI_FMT_CSV;
    }
    rc = write_data(c->output, fmt, data, data_ctx);
  } else {
    fmt = cli_resolve_format(fmt, dest);
    if (data(dest, fmt, data_ctx) != 0) {
      return CLI_RUNTIME;
    }
    if (fflush(dest) != 0 || ferror(dest)) {
      cli_error("write error on standard output");
      return CLI_RUNTIME;
    }
  }
  if (rc != CLI_OK || plot == NULL || (c->gnuplot == NULL && c->plot == NULL)) {
    return rc;
  }
  /* The CSV file the plot reads. */
  char data_path[4200];
  int temp_data = 0;
  if (c->output != NULL && fmt == CLI_FMT_CSV) {
    snprintf(data_path, sizeof data_path, "%s", c->output);
  } else if (c->gnuplot != NULL) {
    snprintf(data_path, sizeof data_path, "%s", c->gnuplot);
    size_t len = strlen(data_path);
    if (len > 3 && strcmp(data_path + len - 3, ".gp") == 0) {
      data_path[len - 3] = '\0';
    }
    strncat(data_path, ".csv", sizeof data_path - strlen(data_path) - 1);
  } else {
    snprintf(data_path, sizeof data_path, "%s.data.csv", c->plot);
    temp_data = 1;
  }
  if (!(c->output != NULL && fmt == CLI_FMT_CSV)) {
    rc = write_data(data_path, CLI_FMT_CSV, data, data_ctx);
    if (rc != CLI_OK) {
      return rc;
    }
  }
  if (c->gnuplot != NULL) {
    char image[4200];
    if (c->plot != NULL) {
      snprintf(image, sizeof image, "%s", c->plot);
    } else {
      snprintf(image, sizeof image, "%s", c->gnuplot);
      size_t len = strlen(image);
      if (len > 3 && strcmp(image + len - 3, ".gp") == 0) {
        image[len - 3] = '\0';
      }
      strncat(image, ".png", sizeof image - strlen(image) - 1);
    }
    rc = write_script(c->gnuplot, image, data_path, plot, plot_ctx);
  }
  if (rc == CLI_OK && c->plot != NULL) {
    rc = render(c->plot, data_path, plot, plot_ctx);
  }
  if (temp_data) {
    unlink(data_path);
  }
  return rc;
}
