/* progress.c - progress bars and -v run times (progress.h). */
#include "progress.h"

#include <unistd.h>

#include "cli.h"

/* Characters of the bar itself. */
#define BAR_WIDTH 40

void cli_clock(struct timespec *t) {
  if (clock_gettime(CLOCK_MONOTONIC, t) != 0) {
    t->tv_sec = 0;
    t->tv_nsec = 0;
  }
}

double cli_seconds(const struct timespec *t0, const struct timespec *t1) {
  return (double)(t1->tv_sec - t0->tv_sec) + 1e-9 * (double)(t1->tv_nsec - t0->tv_nsec);
}

static void draw(cli_progress *p, int pct) {
  char bar[BAR_WIDTH + 1];
  int fill = pct * BAR_WIDTH / 100;
  for (int i = 0; i < BAR_WIDTH; ++i) {
    bar[i] = i < fill ? '#' : '.';
  }
  bar[BAR_WIDTH] = '\0';
  /* stderr is unbuffered: the line appears now */
  int n = fprintf(stderr, "\r" CLI_PROG " %s: [%s] %3d%%", p->label, bar, pct);
  if (n > 1 && n - 1 > p->width)
    p->width = n - 1;
  p->drawn = 1;
  p->last_pct = pct;
  cli_clock(&p->last);
}

static int percent(const cli_progress *p, double done) {
  double f = done / p->total;
  if (!(f > 0.0))
    return 0; /* NaN too */
  return f >= 1.0 ? 100 : (int)(100.0 * f);
}

void cli_progress_begin(cli_progress *p, const char *label, double total, int wanted, FILE *data) {
  p->label = label;
  p->total = total > 0.0 ? total : 1.0;
  p->drawn = 0;
  p->width = 0;
  p->last_pct = -1;
  p->on = wanted && isatty(STDERR_FILENO) && (data == NULL || !isatty(fileno(data)));
  if (p->on) {
    draw(p, 0);
  }
}

void cli_progress_update(cli_progress *p, double done) {
  if (!p->on)
    return;
  int pct = percent(p, done);
  if (pct == p->last_pct && p->drawn)
    return;
  struct timespec now;
  cli_clock(&now);
  if (p->drawn && cli_seconds(&p->last, &now) < CLI_PROGRESS_PERIOD_S)
    return;
  draw(p, pct);
}

void cli_progress_clear(cli_progress *p) {
  if (!p->drawn)
    return;
  /* spaces over the whole line, not an escape sequence: any terminal */
  fprintf(stderr, "\r%*s\r", p->width, "");
  p->drawn = 0;
}

void cli_progress_end(cli_progress *p) {
  cli_progress_clear(p);
  p->on = 0;
}

const char *cli_rate_text(char *buf, size_t len, double count, const char *units, double seconds,
                          const char *rate_note) {
  char t[32];
  if (seconds < 1e-3) {
    snprintf(t, sizeof t, "%.0f us", seconds * 1e6);
  } else if (seconds < 1.0) {
    snprintf(t, sizeof t, "%.1f ms", seconds * 1e3);
  } else {
    snprintf(t, sizeof t, "%.3f s", seconds);
  }
  if (seconds >= CLI_RATE_MIN_S) {
    snprintf(buf, len, "%.0f %s in %s (%.3g %s/s%s)", count, units, t, count / seconds, units,
             rate_note);
  } else {
    snprintf(buf, len, "%.0f %s in %s (too short to give a rate)", count, units, t);
  }
  return buf;
}
