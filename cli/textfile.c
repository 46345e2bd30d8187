/* textfile.c - whole input text files with a size limit (textfile.h). */
#include "textfile.h"

#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* First buffer for an input whose size is not known in advance (a pipe, a
 * device): a parameter file fits; a profile grows it by doubling. */
#define FIRST_CAP ((size_t)65536)

/* 1 + the number of line breaks before at: the line a byte is on. */
static long line_of(const char *text, const char *at) {
  long line = 1;
  for (const char *s = text; s < at; ++s) {
    if (*s == '\n') {
      ++line;
    }
  }
  return line;
}

static int fail(int fd, char *buf, char **text) {
  free(buf);
  *text = NULL;
  if (fd >= 0) {
    (void)close(fd); /* read only: nothing to lose */
  }
  return -1;
}

/* An input being read: cap bytes allocated, n of them read. */
typedef struct text_buf {
  char *buf;
  size_t cap, n;
} text_buf;

/* The first buffer's size, at most limit + 2; 0 when fd is a regular file
 * larger than limit.  A regular file's size is known: one too large is
 * refused before any of it is read, and one within the limit gets a buffer
 * of its size.  It may still grow while being read, so the limit is
 * checked on the bytes read in any case.  Devices, pipes and /proc files
 * (size 0) are read. */
static size_t first_cap(int fd, size_t limit) {
  size_t cap = FIRST_CAP;
  struct stat st;
  if (fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
    if ((uintmax_t)st.st_size > (uintmax_t)limit) {
      return 0;
    }
    cap = (size_t)st.st_size + 2; /* + 1 to see the end of file, + 1 for the terminator */
  }
  return cap > limit + 2 ? limit + 2 : cap;
}

/* fd read to its end into t (grown up to limit + 2 bytes), each piece
 * checked for a NUL byte and the total for the limit as they arrive.  0,
 * or -1 with the message in err. */
static int read_all(int fd, size_t limit, text_buf *t, const char *path, const char *what,
                    char *err, size_t errlen) {
  for (;;) {
    if (t->n + 1 == t->cap) { /* full (one byte kept for the terminator) */
      size_t ncap = t->cap > (limit + 2) / 2 ? limit + 2 : 2 * t->cap;
      char *q = realloc(t->buf, ncap);
      if (q == NULL) {
        snprintf(err, errlen, "%s: out of memory", path);
        return -1;
      }
      t->buf = q;
      t->cap = ncap;
    }
    /* Never ask for more than limit + 1 bytes in all: one byte past the
     * limit tells a file of exactly limit bytes from a larger one. */
    size_t want = t->cap - 1 - t->n;
    ssize_t got = read(fd, t->buf + t->n, want);
    if (got < 0) {
      if (errno == EINTR) {
        continue;
      }
      snprintf(err, errlen, "%s: read error: %s", path, strerror(errno));
      return -1;
    }
    if (got == 0) {
      return 0;
    }
    /* Checked as it arrives: /dev/zero fails on its first read. */
    const char *nul = memchr(t->buf + t->n, '\0', (size_t)got);
    if (nul != NULL) {
      snprintf(err, errlen, "%s:%ld: not a text file (NUL byte)", path, line_of(t->buf, nul));
      return -1;
    }
    t->n += (size_t)got;
    if (t->n > limit) {
      snprintf(err, errlen, "%s: larger than %zu bytes (not a %s?)", path, limit, what);
      return -1;
    }
  }
}

int cli_read_text_file(const char *path, size_t limit, const char *what, char **text, size_t *len,
                       char *err, size_t errlen) {
  *text = NULL;
  *len = 0;
  if (limit >= SIZE_MAX - 1) {
    snprintf(err, errlen, "%s: size limit %zu is too large", path, limit);
    return -1;
  }
  int fd = open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    snprintf(err, errlen, "%s: cannot open %s: %s", path, what, strerror(errno));
    return -1;
  }
  text_buf t = {NULL, first_cap(fd, limit), 0};
  if (t.cap == 0) {
    snprintf(err, errlen, "%s: larger than %zu bytes (not a %s?)", path, limit, what);
    return fail(fd, NULL, text);
  }
  t.buf = malloc(t.cap);
  if (t.buf == NULL) {
    snprintf(err, errlen, "%s: out of memory", path);
    return fail(fd, NULL, text);
  }
  if (read_all(fd, limit, &t, path, what, err, errlen) != 0) {
    return fail(fd, t.buf, text);
  }
  (void)close(fd); /* read only: everything needed has been read */
  t.buf[t.n] = '\0';
  *text = t.buf;
  *len = t.n;
  return 0;
}
