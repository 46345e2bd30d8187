/* atomic.c - temporary file, then rename (see atomic.h). */
#include "atomic.h"

#include <errno.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define MAX_PENDING 16

/* Paths of pending temporary files, read by the signal handler: fixed
 * arrays, flagged volatile-atomically by the `used` markers. */
static char pending[MAX_PENDING][4096 + 16];
static volatile sig_atomic_t pending_used[MAX_PENDING];

static int add_pending(const char *path) {
  for (int i = 0; i < MAX_PENDING; ++i) {
    if (!pending_used[i]) {
      snprintf(pending[i], sizeof pending[i], "%s", path);
      pending_used[i] = 1;
      return i;
    }
  }
  return -1;
}

static void drop_pending(int slot) {
  if (slot >= 0 && slot < MAX_PENDING) {
    pending_used[slot] = 0;
  }
}

int atomic_open(atomic_file *af, const char *target, char *err, size_t errlen) {
  af->f = NULL;
  af->slot = -1;
  if (snprintf(af->target, sizeof af->target, "%s", target) >= (int)sizeof af->target) {
    snprintf(err, errlen, "%s: path too long", target);
    return -1;
  }
  snprintf(af->tmp, sizeof af->tmp, "%s.tmpXXXXXX", target);
  int fd = mkstemp(af->tmp);
  if (fd < 0) {
    snprintf(err, errlen, "%s: cannot create: %s", target, strerror(errno));
    return -1;
  }
  af->slot = add_pending(af->tmp);
  if (af->slot < 0) {
    close(fd);
    unlink(af->tmp);
    snprintf(err, errlen, "%s: too many output files", target);
    return -1;
  }
  /* mkstemp makes the file 0600; output files get the usual 0666 & ~umask. */
  mode_t mask = umask(0);
  umask(mask);
  if (fchmod(fd, (mode_t)(0666 & ~mask)) != 0) {
    /* not fatal: the file is still written */
  }
  af->f = fdopen(fd, "w");
  if (af->f == NULL) {
    snprintf(err, errlen, "%s: cannot open: %s", target, strerror(errno));
    close(fd);
    unlink(af->tmp);
    drop_pending(af->slot);
    af->slot = -1;
    return -1;
  }
  return 0;
}

int atomic_commit(atomic_file *af, char *err, size_t errlen) {
  if (af->f == NULL) {
    snprintf(err, errlen, "%s: not open", af->target);
    return -1;
  }
  int bad = ferror(af->f);
  if (fflush(af->f) != 0) {
    bad = 1;
  }
  int saved = errno;
  if (fclose(af->f) != 0) {
    bad = 1;
    saved = errno;
  }
  af->f = NULL;
  if (bad) {
    unlink(af->tmp);
    drop_pending(af->slot);
    af->slot = -1;
    snprintf(err, errlen, "%s: write error: %s", af->target, strerror(saved));
    return -1;
  }
  if (rename(af->tmp, af->target) != 0) {
    saved = errno;
    unlink(af->tmp);
    drop_pending(af->slot);
    af->slot = -1;
    snprintf(err, errlen, "%s: cannot rename into place: %s", af->target, strerror(saved));
    return -1;
  }
  drop_pending(af->slot);
  af->slot = -1;
  return 0;
}

void atomic_abort(atomic_file *af) {
  if (af->f != NULL) {
    fclose(af->f);
    af->f = NULL;
  }
  if (af->slot >= 0) {
    unlink(af->tmp);
    drop_pending(af->slot);
    af->slot = -1;
  }
}

void atomic_release(atomic_file *af) {
  if (af->f != NULL) {
    fclose(af->f);
    af->f = NULL;
  }
  drop_pending(af->slot);
  af->slot = -1;
}

void atomic_cleanup_all(void) {
  for (int i = 0; i < MAX_PENDING; ++i) {
    if (pending_used[i]) {
      unlink(pending[i]);
      pending_used[i] = 0;
    }
  }
}

static void on_signal(int sig) {
  for (int i = 0; i < MAX_PENDING; ++i) {
    if (pending_used[i]) {
      unlink(pending[i]); /* async-signal-safe */
    }
  }
  signal(sig, SIG_DFL);
  raise(sig);
}

void atomic_install_signal_cleanup(void) {
  const int sigs[] = {SIGINT, SIGTERM, SIGHUP, SIGPIPE};
  for (size_t i = 0; i < sizeof sigs / sizeof sigs[0]; ++i) {
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(sigs[i], &sa, NULL);
  }
}
