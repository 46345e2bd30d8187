/* atomic.c - temporary file, then rename (see atomic.h). */
#include "atomic.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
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

/* Follow symbolic links (also a dangling one: its target is the name to
 * create).  Returns 0, or -1 with a message. */
static int resolve_links(const char *target, char *out, size_t outlen, char *err, size_t errlen) {
  char cur[4096];
  if (snprintf(cur, sizeof cur, "%s", target) >= (int)sizeof cur) {
    snprintf(err, errlen, "%s: path too long", target);
    return -1;
  }
  for (int hops = 0;; ++hops) {
    struct stat st;
    if (lstat(cur, &st) != 0 || !S_ISLNK(st.st_mode)) {
      break;
    }
    if (hops >= 40) {
      snprintf(err, errlen, "%s: too many levels of symbolic links", target);
      return -1;
    }
    char link[4096];
    ssize_t n = readlink(cur, link, sizeof link - 1);
    if (n < 0) {
      snprintf(err, errlen, "%s: cannot read symbolic link: %s", target, strerror(errno));
      return -1;
    }
    link[n] = '\0';
    char next[4096];
    const char *slash = strrchr(cur, '/');
    int len;
    if (link[0] == '/' || slash == NULL) {
      len = snprintf(next, sizeof next, "%s", link);
    } else {
      len = snprintf(next, sizeof next, "%.*s/%s", (int)(slash - cur), cur, link);
    }
    if (len < 0 || (size_t)len >= sizeof next) {
      snprintf(err, errlen, "%s: path too long", target);
      return -1;
    }
    memcpy(cur, next, (size_t)len + 1);
  }
  if (snprintf(out, outlen, "%s", cur) >= (int)outlen) {
    snprintf(err, errlen, "%s: path too long", target);
    return -1;
  }
  return 0;
}

atomic_kind atomic_classify(const char *target, char *resolved, size_t rlen, char *err,
                            size_t errlen) {
  if (target == NULL || target[0] == '\0') {
    snprintf(err, errlen, "empty file name");
    return ATOMIC_REFUSED;
  }
  struct stat st;
  if (stat(target, &st) == 0 && !S_ISREG(st.st_mode)) {
    /* Not a regular file: decided by what the name finally points to (also
     * through /proc's "magic" links such as /dev/stdout -> pipe:[...]). */
    if (snprintf(resolved, rlen, "%s", target) >= (int)rlen) {
      snprintf(err, errlen, "%s: path too long", target);
      return ATOMIC_REFUSED;
    }
    if (S_ISDIR(st.st_mode)) {
      snprintf(err, errlen, "%s: is a directory", target);
      return ATOMIC_REFUSED;
    }
    if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)) {
      return ATOMIC_DIRECT;
    }
    snprintf(err, errlen, "%s: not a regular file, character device or FIFO", target);
    return ATOMIC_REFUSED;
  }
  if (resolve_links(target, resolved, rlen, err, errlen) != 0) {
    return ATOMIC_REFUSED;
  }
  if (stat(resolved, &st) == 0) {
    if (!S_ISREG(st.st_mode)) {
      snprintf(err, errlen, "%s: not a regular file", target);
      return ATOMIC_REFUSED;
    }
  } else if (errno != ENOENT) {
    snprintf(err, errlen, "%s: %s", target, strerror(errno));
    return ATOMIC_REFUSED;
  }
  size_t len = strlen(resolved);
  if (len > 0 && resolved[len - 1] == '/') {
    snprintf(err, errlen, "%s: is a directory name", target);
    return ATOMIC_REFUSED;
  }
  char dir[4096];
  const char *slash = strrchr(resolved, '/');
  if (slash == NULL) {
    snprintf(dir, sizeof dir, ".");
  } else if (slash == resolved) {
    snprintf(dir, sizeof dir, "/");
  } else {
    snprintf(dir, sizeof dir, "%.*s", (int)(slash - resolved), resolved);
  }
  struct stat ds;
  if (stat(dir, &ds) != 0) {
    snprintf(err, errlen, "%s: directory %s: %s", target, dir, strerror(errno));
    return ATOMIC_REFUSED;
  }
  if (!S_ISDIR(ds.st_mode)) {
    snprintf(err, errlen, "%s: %s is not a directory", target, dir);
    return ATOMIC_REFUSED;
  }
  if (access(dir, W_OK | X_OK) != 0) {
    snprintf(err, errlen, "%s: directory %s is not writable: %s", target, dir, strerror(errno));
    return ATOMIC_REFUSED;
  }
  return ATOMIC_REPLACE;
}

int atomic_probe_create(const char *target, const char *resolved, char *err, size_t errlen) {
  char probe[4096 + 32];
  const char *slash = strrchr(resolved, '/');
  int dlen = slash == NULL ? 0 : (int)(slash - resolved) + 1;
  if (snprintf(probe, sizeof probe, "%.*s.sparky-probe.XXXXXX", dlen, resolved) >=
      (int)sizeof probe) {
    snprintf(err, errlen, "%s: path too long", target);
    return -1;
  }
  int fd = mkostemp(probe, O_CLOEXEC);
  if (fd < 0) {
    /* the directory as a user names it: "/" for the root, else no final slash */
    const int shown = dlen > 1 ? dlen - 1 : dlen;
    snprintf(err, errlen, "%s: no file can be created in %.*s: %s", target, shown > 0 ? shown : 1,
             shown > 0 ? resolved : ".", strerror(errno));
    return -1;
  }
  (void)close(fd);     /* nothing was written: a failed close loses nothing */
  (void)unlink(probe); /* a probe left behind is harmless; it has no data */
  return 0;
}

int atomic_open(atomic_file *af, const char *target, char *err, size_t errlen) {
  af->f = NULL;
  af->slot = -1;
  af->direct = 0;
  af->tmp[0] = '\0';
  atomic_kind kind = atomic_classify(target, af->target, sizeof af->target, err, errlen);
  if (kind == ATOMIC_REFUSED) {
    return -1;
  }
  if (kind == ATOMIC_DIRECT) {
    /* A device or FIFO: write into it; never create, truncate or replace. */
    int fd = open(af->target, O_WRONLY | O_NOCTTY | O_CLOEXEC);
    if (fd < 0) {
      snprintf(err, errlen, "%s: cannot open: %s", target, strerror(errno));
      return -1;
    }
    af->f = fdopen(fd, "w");
    if (af->f == NULL) {
      snprintf(err, errlen, "%s: cannot open: %s", target, strerror(errno));
      (void)close(fd); /* error path: the open failure is reported */
      return -1;
    }
    af->direct = 1;
    return 0;
  }
  /* TARGET.tmpXXXXXX, the name shortened so that a target whose name is
   * near the length limit still gets a temporary file beside it. */
  const char *slash = strrchr(af->target, '/');
  size_t dirlen = slash != NULL ? (size_t)(slash - af->target) + 1 : 0;
  size_t baselen = strlen(af->target + dirlen);
  const size_t suffix = sizeof ".tmpXXXXXX" - 1;
  if (baselen + suffix > NAME_MAX) {
    baselen = NAME_MAX - suffix;
  }
  if (snprintf(af->tmp, sizeof af->tmp, "%.*s.tmpXXXXXX", (int)(dirlen + baselen), af->target) >=
      (int)sizeof af->tmp) {
    snprintf(err, errlen, "%s: path too long", target);
    return -1;
  }
  int fd = mkstemp(af->tmp);
  if (fd < 0) {
    snprintf(err, errlen, "%s: cannot create: %s", target, strerror(errno));
    return -1;
  }
  af->slot = add_pending(af->tmp);
  if (af->slot < 0) {
    (void)close(fd); /* error path: the open failure is reported */
    unlink(af->tmp);
    snprintf(err, errlen, "%s: too many output files", target);
    return -1;
  }
  /* mkstemp makes the file 0600; a new output file gets the usual
   * 0666 & ~umask, a replaced one keeps its mode (a private 0600 file must
   * not turn world-readable). */
  mode_t mask = umask(0);
  umask(mask);
  mode_t mode = (mode_t)(0666 & ~mask);
  struct stat old;
  if (stat(af->target, &old) == 0 && S_ISREG(old.st_mode)) {
    mode = old.st_mode & 0777;
  }
  if (fchmod(fd, mode) != 0) {
    /* not fatal: the file is still written */
  }
  af->f = fdopen(fd, "w");
  if (af->f == NULL) {
    snprintf(err, errlen, "%s: cannot open: %s", target, strerror(errno));
    (void)close(fd); /* error path: the open failure is reported */
    unlink(af->tmp);
    drop_pending(af->slot);
    af->slot = -1;
    return -1;
  }
  return 0;
}

static void drop_tmp(atomic_file *af) {
  if (af->slot >= 0) {
    unlink(af->tmp);
    drop_pending(af->slot);
    af->slot = -1;
  }
}

int atomic_finish(atomic_file *af, char *err, size_t errlen) {
  if (af->f == NULL) {
    snprintf(err, errlen, "%s: not open", af->target);
    return -1;
  }
  errno = 0;
  int bad = ferror(af->f);
  int saved = bad ? EIO : 0;
  if (fflush(af->f) != 0) {
    bad = 1;
    saved = errno;
  }
  /* Data on disk before the rename makes them visible (a crash then leaves
   * the old file or the new one, never an empty one). */
  if (!bad && !af->direct && fsync(fileno(af->f)) != 0) {
    bad = 1;
    saved = errno;
  }
  if (fclose(af->f) != 0 && !bad) {
    bad = 1;
    saved = errno;
  }
  af->f = NULL;
  if (bad) {
    drop_tmp(af);
    snprintf(err, errlen, "%s: write error: %s", af->target, strerror(saved != 0 ? saved : EIO));
    return -1;
  }
  return 0;
}

int atomic_install(atomic_file *af, char *err, size_t errlen) {
  if (af->direct || af->slot < 0) {
    return 0;
  }
  if (rename(af->tmp, af->target) != 0) {
    int saved = errno;
    drop_tmp(af);
    snprintf(err, errlen, "%s: cannot rename into place: %s", af->target, strerror(saved));
    return -1;
  }
  drop_pending(af->slot);
  af->slot = -1;
  return 0;
}

int atomic_commit(atomic_file *af, char *err, size_t errlen) {
  if (atomic_finish(af, err, errlen) != 0) {
    return -1;
  }
  return atomic_install(af, err, errlen);
}

void atomic_abort(atomic_file *af) {
  if (af->f != NULL) {
    (void)fclose(af->f); /* discarded anyway: its errors do not matter */
    af->f = NULL;
  }
  if (af->slot >= 0) {
    unlink(af->tmp);
    drop_pending(af->slot);
    af->slot = -1;
  }
}

void atomic_cleanup_all(void) {
  for (int i = 0; i < MAX_PENDING; ++i) {
    if (pending_used[i]) {
      unlink(pending[i]);
      pending_used[i] = 0;
    }
  }
}

/* pid_t fits in an int on Linux, as sig_atomic_t. */
static volatile sig_atomic_t child_pid;

void atomic_set_child(long pid) { child_pid = (sig_atomic_t)pid; }

static const int caught[] = {SIGINT, SIGTERM, SIGHUP, SIGPIPE};
#define N_CAUGHT (sizeof caught / sizeof caught[0])

int atomic_block_signals(sigset_t *saved) {
  sigset_t set;
  sigemptyset(&set);
  for (size_t i = 0; i < N_CAUGHT; ++i) {
    sigaddset(&set, caught[i]);
  }
  return sigprocmask(SIG_BLOCK, &set, saved);
}

int atomic_unblock_signals(const sigset_t *saved) { return sigprocmask(SIG_SETMASK, saved, NULL); }

static void on_signal(int sig) {
  pid_t child = (pid_t)child_pid;
  if (child > 0) {
    /* gnuplot would go on and create its (pending) image after we are gone */
    kill(child, SIGKILL);    /* async-signal-safe */
    waitpid(child, NULL, 0); /* async-signal-safe */
  }
  for (int i = 0; i < MAX_PENDING; ++i) {
    if (pending_used[i]) {
      unlink(pending[i]); /* async-signal-safe */
    }
  }
  signal(sig, SIG_DFL);
  raise(sig);
}

void atomic_install_signal_cleanup(void) {
  const int *sigs = caught;
  for (size_t i = 0; i < N_CAUGHT; ++i) {
    /* A signal ignored by whoever started us stays ignored: nohup's SIGHUP,
     * a background job's SIGINT (else they would end the run). */
    struct sigaction old;
    if (sigaction(sigs[i], NULL, &old) == 0 && old.sa_handler == SIG_IGN) {
      continue;
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(sigs[i], &sa, NULL);
  }
}
