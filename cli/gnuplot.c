/* gnuplot.c - scripts, rendering and the shared output step (gnuplot.h). */
#include "gnuplot.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <spawn.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "atomic.h"

/* environ: declared by <unistd.h> under _GNU_SOURCE (cli/cli.mk defines it). */

void gp_quote(FILE *f, const char *s) {
  fputc('\'', f);
  for (const char *p = s; *p != '\0'; ++p) {
    if (*p == '\'')
      fputc('\'', f);
    fputc(*p, f);
  }
  fputc('\'', f);
}

/* [lo, hi] in increasing order and of nonzero width (gnuplot refuses an
 * empty range). */
static void panel_range(FILE *f, const char *axis, double lo, double hi) {
  double a = lo < hi ? lo : hi, b = lo < hi ? hi : lo;
  if (!(b > a)) {
    double pad = a != 0.0 ? 0.5 * fabs(a) : 1.0;
    a -= pad;
    b += pad;
  }
  fprintf(f, "set %srange [%.17g:%.17g]\n", axis, a, b);
}

void gp_empty_panel(FILE *f, const char *message, double x_lo, double x_hi, int y_is_axis,
                    double y_lo, double y_hi) {
  panel_range(f, "x", x_lo, x_hi);
  if (y_is_axis) {
    panel_range(f, "y", y_lo, y_hi);
  } else {
    fputs("set yrange [-1:1]\nunset ytics\n", f);
  }
  fputs("set label 1 ", f);
  gp_quote(f, message);
  fputs(" at graph 0.5, graph 0.5 center front\nplot NaN notitle\nunset label 1\n"
        "set autoscale x\nset autoscale y\nset ytics\n",
        f);
}

/* The page, in screen coordinates: the title above, the x labels below,
 * each panel's y labels at its left and its colour bar or key at its right. */
#define PAGE_LEFT 0.08 /* the y tick labels and label of each panel */
#define PAGE_TOP 0.90
#define PAGE_BOTTOM 0.08
#define COLOURBAR_ROOM 0.10 /* a colour bar, its tick labels and label */
#define KEY_ROOM 0.22       /* a key of names such as "contact_dir + tip_front" */
#define PANEL_GAP 0.12      /* between panels one above another: x label and the next title */

void gp_panel_margins(FILE *f, int panel, int n, int across) {
  double l = PAGE_LEFT, r = 1.0 - KEY_ROOM, t = PAGE_TOP, b = PAGE_BOTTOM;
  if (n > 1 && across) {
    const double w = (1.0 - PAGE_LEFT - (n - 1) * (COLOURBAR_ROOM + PAGE_LEFT) - KEY_ROOM) / n;
    l = PAGE_LEFT + panel * (w + COLOURBAR_ROOM + PAGE_LEFT);
    r = l + w;
  } else if (n > 1) {
    const double h = (PAGE_TOP - PAGE_BOTTOM - (n - 1) * PANEL_GAP) / n;
    t = PAGE_TOP - panel * (h + PANEL_GAP);
    b = t - h;
  }
  fprintf(f,
          "set lmargin at screen %.4f\nset rmargin at screen %.4f\nset tmargin at screen %.4f\n"
          "set bmargin at screen %.4f\n",
          l, r, t, b);
}

/* One axis of a grid of n points from lo to hi drawn as an image: its
 * pixels reach half a step beyond the end points. */
double gp_map_pad(double lo, double hi, long n) {
  return n > 1 ? 0.5 * fabs(hi - lo) / (double)(n - 1) : 0.0;
}

static void map_range(FILE *f, const char *axis, double lo, double hi, long n) {
  const double half = gp_map_pad(lo, hi, n);
  panel_range(f, axis, (lo < hi ? lo : hi) - half, (lo < hi ? hi : lo) + half);
}

void gp_map_ranges(FILE *f, double x_lo, double x_hi, long nx, double y_lo, double y_hi, long ny) {
  map_range(f, "x", x_lo, x_hi, nx);
  map_range(f, "y", y_lo, y_hi, ny);
}

unsigned gp_reason_rgb(int k) {
  /* no green (feasible) and no grey (no solution) */
  static const unsigned rgb[GP_REASON_COLOURS] = {0xd62728u, 0x1f77b4u, 0xff7f0eu, 0x9467bdu,
                                                  0x8c564bu, 0xe377c2u, 0xbcbd22u, 0x17becfu,
                                                  0x393b79u, 0xffd92fu};
  return rgb[(k % GP_REASON_COLOURS + GP_REASON_COLOURS) % GP_REASON_COLOURS];
}

void gp_class_map(FILE *f, const char *data, const char *class_expr, const gp_class *cls,
                  size_t n) {
  fprintf(f, "array class_rgb[%zu] = [", n);
  for (size_t i = 0; i < n; ++i) {
    fprintf(f, "%s0x%06x", i > 0 ? ", " : "", cls[i].rgb);
  }
  /* the argument is a dummy: the expression reads the row being plotted */
  fprintf(f,
          "]\npoint_class(row) = %s\nrgb_of(row) = int(class_rgb[int(point_class(row))])\n"
          "set key outside right top Left reverse samplen 1.5 noenhanced\nplot ",
          class_expr);
  gp_quote(f, data);
  /* rgbimage with the colours given: a palette would blend them */
  fputs(" using 1:2:(rgb_of(0) >> 16 & 255):(rgb_of(0) >> 8 & 255):(rgb_of(0) & 255) "
        "with rgbimage notitle",
        f);
  for (size_t i = 0; i < n; ++i) {
    fprintf(f, ", keyentry with boxes fill solid 1.0 border lc rgb 'black' fc rgb '#%06x' title ",
            cls[i].rgb);
    gp_quote(f, cls[i].label);
  }
  fputs("\n", f);
}

/* Copy what gnuplot printed (captured in f) to stderr. */
static void show_captured(FILE *f, const char *prog) {
  if (f == NULL || fseek(f, 0L, SEEK_SET) != 0) {
    return;
  }
  char line[1024];
  while (fgets(line, sizeof line, f) != NULL) {
    fprintf(stderr, CLI_PROG ": %s: %s", prog, line);
    size_t n = strlen(line);
    if (n > 0 && line[n - 1] != '\n')
      fputc('\n', stderr);
  }
}

/* gnuplot (prog) started on script, its stdout and stderr into cap, and
 * recorded as the child a signal that ends us must end too
 * (atomic_set_child): signals are held from the spawn until it is
 * recorded, and gnuplot starts with our usual mask.  0 and *pid, or -1
 * with the message in err. */
static int spawn_gnuplot(const char *prog, const char *script, FILE *cap, pid_t *pid, char *err,
                         size_t errlen) {
  char *argv[3] = {(char *)prog, (char *)script, NULL};
  posix_spawn_file_actions_t fa;
  if (posix_spawn_file_actions_init(&fa) != 0 ||
      posix_spawn_file_actions_adddup2(&fa, fileno(cap), STDOUT_FILENO) != 0 ||
      posix_spawn_file_actions_adddup2(&fa, fileno(cap), STDERR_FILENO) != 0) {
    snprintf(err, errlen, "cannot set up gnuplot's output");
    return -1;
  }
  sigset_t saved;
  posix_spawnattr_t attr;
  if (atomic_block_signals(&saved) != 0) {
    snprintf(err, errlen, "cannot block signals: %s", strerror(errno));
    posix_spawn_file_actions_destroy(&fa);
    return -1;
  }
  int attr_rc = posix_spawnattr_init(&attr);
  if (attr_rc != 0 || posix_spawnattr_setsigmask(&attr, &saved) != 0 ||
      posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK) != 0) {
    if (attr_rc == 0) {
      posix_spawnattr_destroy(&attr);
    }
    (void)atomic_unblock_signals(&saved); /* error path: the setup failure is reported */
    snprintf(err, errlen, "cannot set up gnuplot's signal mask");
    posix_spawn_file_actions_destroy(&fa);
    return -1;
  }
  int rc = posix_spawnp(pid, prog, &fa, &attr, argv, environ);
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&fa);
  if (rc == 0) {
    atomic_set_child((long)*pid);
  }
  if (atomic_unblock_signals(&saved) != 0) {
    /* cannot happen (a valid mask); signals then stay held until exit */
  }
  if (rc == ENOENT) {
    snprintf(err, errlen,
             "gnuplot not found ('%s' is not on PATH); install gnuplot (Debian: apt-get install "
             "gnuplot-nox) or drop --plot",
             prog);
  } else if (rc != 0) {
    snprintf(err, errlen, "cannot run %s: %s", prog, strerror(rc));
  }
  return rc == 0 ? 0 : -1;
}

/* gnuplot's exit status into *status (waitpid, through EINTR); then it is
 * no longer the child to end.  0, or -1 with the message in err. */
static int wait_gnuplot(pid_t pid, const char *prog, int *status, char *err, size_t errlen) {
  while (waitpid(pid, status, 0) < 0) {
    if (errno != EINTR) {
      atomic_set_child(0);
      snprintf(err, errlen, "waiting for %s: %s", prog, strerror(errno));
      return -1;
    }
  }
  atomic_set_child(0);
  return 0;
}

int gp_run(const char *script, int verbose, char *err, size_t errlen) {
  const char *prog = getenv("SPARKY_DYN_GNUPLOT");
  if (prog == NULL || prog[0] == '\0') {
    prog = "gnuplot";
  }
  /* gnuplot's stdout and stderr go to an anonymous temporary file: its
   * warnings are noise unless it fails (or --verbose), and stdout carries
   * our data only. */
  FILE *cap = tmpfile();
  if (cap == NULL) {
    snprintf(err, errlen, "cannot create a temporary file for gnuplot's messages: %s",
             strerror(errno));
    return -1;
  }
  pid_t pid = 0;
  int status = 0;
  if (spawn_gnuplot(prog, script, cap, &pid, err, errlen) != 0 ||
      wait_gnuplot(pid, prog, &status, err, errlen) != 0) {
    (void)fclose(cap); /* read only */
    return -1;
  }
  int failed = !WIFEXITED(status) || WEXITSTATUS(status) != 0;
  if (failed || verbose) {
    show_captured(cap, prog);
  }
  (void)fclose(cap); /* read only: nothing to lose */
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127) {
    snprintf(err, errlen,
             "gnuplot not found ('%s' could not be run); install gnuplot (Debian: gnuplot-nox)",
             prog);
    return -1;
  }
  if (failed) {
    snprintf(err, errlen, "%s failed on %s (status %d)", prog, script,
             WIFEXITED(status) ? WEXITSTATUS(status) : -1);
    return -1;
  }
  return 0;
}

static int ends_with(const char *s, const char *suf) {
  size_t a = strlen(s), b = strlen(suf);
  return a >= b && strcmp(s + a - b, suf) == 0;
}

/* The terminals of the images, their height (px) left to fill in. */
#define GP_TERM_SVG "svg size 1000,%d dynamic enhanced font 'sans,11'"
#define GP_TERM_PNG "pngcairo size 1000,%d enhanced font 'sans,10'"
#define GP_HEIGHT_PX 750

void gp_canvas_height(FILE *f, int height_px) {
  fprintf(f,
          "if (GPVAL_TERM eq 'svg') { set terminal " GP_TERM_SVG
          " } else { set terminal " GP_TERM_PNG " }\n",
          height_px, height_px);
}

/* Header of every script: output file, terminal by kind's extension, CSV. */
static void script_header(FILE *f, const char *image, const char *kind) {
  fputs("# gnuplot script written by " CLI_PROG " (run: gnuplot THIS_FILE)\n", f);
  if (ends_with(kind, ".svg")) {
    fprintf(f, "set terminal " GP_TERM_SVG "\n", GP_HEIGHT_PX);
  } else {
    fprintf(f, "set terminal " GP_TERM_PNG "\n", GP_HEIGHT_PX);
  }
  fputs("set output ", f);
  gp_quote(f, image);
  fputs("\nset datafile separator ','\nset key outside right top\nset grid\n", f);
}

/* Render into a pending temporary image (img): temporary script,
 * gnuplot, checks.  The image is renamed by the caller. */
static int render(const char *image, const char *data, cli_plot_fn plot, void *ctx, int verbose,
                  atomic_file *img) {
  char err[8192];
  if (atomic_open(img, image, err, sizeof err) != 0) {
    cli_error("--plot %s", err);
    return CLI_RUNTIME;
  }
  if (img->direct) {
    atomic_abort(img);
    cli_error("--plot %s: not a regular file", image);
    return CLI_RUNTIME;
  }
  if (fclose(img->f) != 0) { /* gnuplot writes the temporary image itself */
    img->f = NULL;
    cli_error("--plot %s: %s", image, strerror(errno));
    atomic_abort(img);
    return CLI_RUNTIME;
  }
  img->f = NULL;
  char script[4200];
  snprintf(script, sizeof script, "%s.gp", img->target);
  atomic_file gp;
  if (atomic_open(&gp, script, err, sizeof err) != 0) {
    cli_error("%s", err);
    atomic_abort(img);
    return CLI_RUNTIME;
  }
  script_header(gp.f, img->tmp, image);
  plot(gp.f, data, ctx);
  fputs("unset output\n", gp.f);
  if (atomic_finish(&gp, err, sizeof err) != 0) {
    cli_error("%s", err);
    atomic_abort(img);
    return CLI_RUNTIME;
  }
  int rc = gp_run(gp.tmp, verbose, err, sizeof err);
  atomic_abort(&gp); /* removes the temporary script */
  if (rc != 0) {
    cli_error("--plot %s: %s", image, err);
    atomic_abort(img);
    return CLI_RUNTIME;
  }
  struct stat st;
  if (stat(img->tmp, &st) != 0 || st.st_size == 0) {
    cli_error("--plot %s: gnuplot wrote no image", image);
    atomic_abort(img);
    return CLI_RUNTIME;
  }
  int fd = open(img->tmp, O_RDONLY | O_CLOEXEC);
  int synced = fd >= 0 && fsync(fd) == 0;
  int saved = errno;
  if (fd >= 0 && close(fd) != 0 && synced) {
    synced = 0;
    saved = errno;
  }
  if (!synced) {
    cli_error("--plot %s: cannot sync the image: %s", image, strerror(saved));
    atomic_abort(img);
    return CLI_RUNTIME;
  }
  return CLI_OK;
}

/* Name derived from a script name: FILE.gp -> FILE.suffix. */
static void derived(char *out, size_t len, const char *gp, const char *suffix) {
  snprintf(out, len, "%s", gp);
  size_t n = strlen(out);
  if (n > 3 && strcmp(out + n - 3, ".gp") == 0) {
    out[n - 3] = '\0';
  }
  strncat(out, suffix, len - strlen(out) - 1);
}

/* Write data into a pending atomic file (finished, not yet renamed). */
static int data_file(atomic_file *af, const char *path, cli_format fmt, cli_data_fn data,
                     void *ctx) {
  char err[8192];
  if (atomic_open(af, path, err, sizeof err) != 0) {
    cli_error("%s", err);
    return CLI_RUNTIME;
  }
  errno = 0;
  int rc = data(af->f, fmt, ctx);
  if (rc != 0) {
    int saved = errno != 0 ? errno : EIO;
    if (rc == CLI_DATA_WRITE_ERROR) {
      cli_error("%s: write error: %s", path, strerror(saved));
    }
    atomic_abort(af);
    return CLI_RUNTIME;
  }
  if (atomic_finish(af, err, sizeof err) != 0) {
    cli_error("%s", err);
    return CLI_RUNTIME;
  }
  return CLI_OK;
}

enum { F_OUT, F_DATA, F_SCRIPT, F_IMAGE, F_COUNT };

/* One cli_emit: what it writes, and its files, each pending (finished, not
 * yet renamed) until all are written. */
typedef struct emission {
  const cli_common *c;
  cli_format fmt; /* of the data: --output's, or standard output's */
  cli_data_fn data;
  void *data_ctx;
  cli_plot_fn plot;
  void *plot_ctx;
  atomic_file af[F_COUNT];
  int used[F_COUNT];
  int keep_data; /* 0: the CSV copy is a temporary file for --plot alone */
} emission;

/* The CSV file the plot reads: now (*read_path) and in the saved script
 * (final_path): --output's when it is one, else a file of its own. */
static int plot_data(emission *m, char *final_path, size_t len, const char **read_path) {
  const cli_common *c = m->c;
  if (c->output != NULL && m->fmt == CLI_FMT_CSV && !m->af[F_OUT].direct) {
    snprintf(final_path, len, "%s", c->output);
    *read_path = m->af[F_OUT].tmp;
    return CLI_OK;
  }
  if (c->gnuplot != NULL) {
    derived(final_path, len, c->gnuplot, ".csv");
  } else {
    snprintf(final_path, len, "%s.data.csv", c->plot);
    m->keep_data = 0;
  }
  int rc = data_file(&m->af[F_DATA], final_path, CLI_FMT_CSV, m->data, m->data_ctx);
  if (rc != CLI_OK) {
    return rc;
  }
  m->used[F_DATA] = 1;
  if (m->af[F_DATA].direct) {
    cli_error("%s: the plot's data file must be a regular file", final_path);
    return CLI_RUNTIME;
  }
  *read_path = m->af[F_DATA].tmp;
  return CLI_OK;
}

/* --gnuplot's script, reading data_path and drawing into --plot's image or
 * FILE.png. */
static int write_script(emission *m, const char *data_path) {
  const cli_common *c = m->c;
  char image[4200], err[8192];
  if (c->plot != NULL) {
    snprintf(image, sizeof image, "%s", c->plot);
  } else {
    derived(image, sizeof image, c->gnuplot, ".png");
  }
  atomic_file *script = &m->af[F_SCRIPT];
  if (atomic_open(script, c->gnuplot, err, sizeof err) != 0) {
    cli_error("--gnuplot %s", err);
    return CLI_RUNTIME;
  }
  m->used[F_SCRIPT] = 1;
  script_header(script->f, image, image);
  m->plot(script->f, data_path, m->plot_ctx);
  fputs("unset output\n", script->f);
  if (atomic_finish(script, err, sizeof err) != 0) {
    cli_error("%s", err);
    return CLI_RUNTIME;
  }
  return CLI_OK;
}

/* The plot's files: its data, --gnuplot's script, --plot's image. */
static int plot_files(emission *m) {
  char final_path[4200];
  const char *read_path = NULL;
  int rc = plot_data(m, final_path, sizeof final_path, &read_path);
  if (rc == CLI_OK && m->c->gnuplot != NULL) {
    rc = write_script(m, final_path);
  }
  if (rc == CLI_OK && m->c->plot != NULL) {
    rc = render(m->c->plot, read_path, m->plot, m->plot_ctx, m->c->verbose, &m->af[F_IMAGE]);
    if (rc == CLI_OK)
      m->used[F_IMAGE] = 1;
  }
  return rc;
}

/* The data on standard output: last, since once there they cannot be
 * taken back. */
static int data_to_stdout(const emission *m) {
  errno = 0;
  int drc = m->data(stdout, m->fmt, m->data_ctx);
  int saved = errno != 0 ? errno : EIO;
  if (drc == 0 && (fflush(stdout) != 0 || ferror(stdout))) {
    drc = CLI_DATA_WRITE_ERROR;
    saved = errno != 0 ? errno : EIO;
  }
  if (drc != 0) {
    if (drc == CLI_DATA_WRITE_ERROR) {
      cli_error("standard output: write error: %s", strerror(saved));
    }
    return CLI_RUNTIME;
  }
  return CLI_OK;
}

/* Every pending file renamed onto its name; the plot's temporary data
 * removed. */
static int install_all(emission *m) {
  char err[8192];
  for (int i = 0; i < F_COUNT; ++i) {
    if (!m->used[i])
      continue;
    m->used[i] = 0;
    if (i == F_DATA && !m->keep_data) {
      atomic_abort(&m->af[i]);
    } else if (atomic_install(&m->af[i], err, sizeof err) != 0) {
      cli_error("%s", err);
      return CLI_RUNTIME;
    }
  }
  return CLI_OK;
}

/* Which files --gnuplot wrote beside the ones named, and what its script
 * will draw into: a name the user did not give must not go unsaid. */
static void note_script(const cli_common *c, int derived_data) {
  char data[4200], image[4200];
  derived(data, sizeof data, c->gnuplot, ".csv");
  if (c->plot != NULL) {
    snprintf(image, sizeof image, "%s", c->plot);
  } else {
    derived(image, sizeof image, c->gnuplot, ".png");
  }
  if (derived_data) {
    fprintf(stderr,
            CLI_PROG ": %s: wrote %s (gnuplot script) and %s (its data); gnuplot %s draws %s\n",
            c->sub, c->gnuplot, data, c->gnuplot, image);
  } else {
    fprintf(stderr, CLI_PROG ": %s: wrote %s (gnuplot script, reading %s); gnuplot %s draws %s\n",
            c->sub, c->gnuplot, c->output, c->gnuplot, image);
  }
}

int cli_emit(const cli_common *c, cli_data_fn data, void *data_ctx, cli_plot_fn plot,
             void *plot_ctx) {
  emission m = {.c = c,
                .fmt = c->format,
                .data = data,
                .data_ctx = data_ctx,
                .plot = plot,
                .plot_ctx = plot_ctx,
                .keep_data = 1};
  int rc = CLI_OK;
  if (c->output != NULL) {
    if (m.fmt == CLI_FMT_AUTO) {
      m.fmt = CLI_FMT_CSV;
    }
    rc = data_file(&m.af[F_OUT], c->output, m.fmt, data, data_ctx);
    m.used[F_OUT] = rc == CLI_OK;
  } else {
    m.fmt = cli_resolve_format(m.fmt, stdout);
  }
  if (rc == CLI_OK && plot != NULL && (c->gnuplot != NULL || c->plot != NULL)) {
    rc = plot_files(&m);
  }
  if (rc == CLI_OK && c->output == NULL) {
    rc = data_to_stdout(&m);
  }
  const int derived_data = m.used[F_DATA] && m.keep_data;
  if (rc == CLI_OK) {
    rc = install_all(&m);
  }
  if (rc != CLI_OK) {
    for (int i = 0; i < F_COUNT; ++i) {
      if (m.used[i])
        atomic_abort(&m.af[i]);
    }
    return rc;
  }
  if (!c->quiet && c->gnuplot != NULL && (derived_data || c->plot == NULL)) {
    note_script(c, derived_data);
  }
  return CLI_OK;
}
