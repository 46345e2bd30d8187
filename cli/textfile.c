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
  /* A regular file's size is known: one too large is refused before any of
   * it is read, and one within the limit gets a buffer of its size.  It may
   * still grow while being read, so the limit is checked on the bytes read
   * in any case.  Devices, pipes and /proc files (size 0) are read. */
  size_t cap = FIRST_CAP;
  struct stat st;
  if (fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
    if ((uintmax_t)st.st_size > (uintmax_t)limit) {
      snprintf(err, errlen, "%s: larger than %zu bytes (not a %s?)", path, limit, what);
      return fail(fd, NULL, text);
    }
    cap = (size_t)st.st_size + 2; /* + 1 to see the end of file, + 1 for the terminator */
  }
  if (cap > limit + 2) {
    cap = limit + 2;
  }
  char *buf = malloc(cap);
  if (buf == NULL) {
    snprintf(err, errlen, "%s: out of memory", path);
    return fail(fd, NULL, text);
  }
  size_t n = 0;
  for (;;) {
    if (n + 1 == cap) { /* full (one byte kept for the terminator) */
      size_t ncap = cap > (limit + 2) / 2 ? limit + 2 : 2 * cap;
      char *q = realloc(buf, ncap);
      if (q == NULL) {
        snprintf(err, errlen, "%s: out of memory", path);
        return fail(fd, buf, text);
      }
      buf = q;
      cap = ncap;
    }
    /* Never ask for more than limit + 1 bytes in all: one byte past the
     * limit tells a file of exactly limit bytes from a larger one. */
    size_t want = cap - 1 - n;
    ssize_t got = read(fd, buf + n, want);
    if (got < 0) {
      if (errno == EINTR) {
        continue;
      }
      snprintf(err, errlen, "%s: read error: %s", path, strerror(errno));
      return fail(fd, buf, text);
    }
    if (got == 0) {
      break;
    }
    /* Checked as it arrives: /dev/zero fails on its first read. */
    const char *nul = memchr(buf + n, '\0', (size_t)got);
    if (nul != NULL) {
      snprintf(err, errlen, "%s:%ld: not a text file (NUL byte)", path, line_of(buf, nul));
      return fail(fd, buf, text);
    }
    n += (size_t)got;
    if (n > limit) {
      snprintf(err, errlen, "%s: larger than %zu bytes (not a %s?)", path, limit, what);
      return fail(fd, buf, text);
    }
  }
  (void)close(fd); /* read only: everything needed has been read */
  buf[n] = '\0';
  *text = buf;
  *len = n;
  return 0;
}
