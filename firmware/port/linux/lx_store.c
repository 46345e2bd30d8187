/*
 * lx_store.c - saved parameters in a file (lx_store.h).
 */
#include "lx_store.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "fw_store.h"

_Static_assert(LX_STORE_SLOT_BYTES >= FW_STORE_RECORD_MAX_BYTES, "a slot holds the largest record");

static int fail(lx_store *s) {
  s->last_err = errno;
  return -1;
}

static int io_all(int fd, int write_it, void *buf, size_t n, off_t off) {
  unsigned char *p = (unsigned char *)buf;
  while (n > 0u) {
    ssize_t k = write_it ? pwrite(fd, p, n, off) : pread(fd, p, n, off);
    if (k < 0 && errno == EINTR) {
      continue;
    }
    if (k <= 0) {
      if (k == 0) {
        errno = EIO; /* the file is shorter than its slots */
      }
      return -1;
    }
    p += k;
    n -= (size_t)k;
    off += k;
  }
  return 0;
}

static int st_erase(void *ctx, unsigned sector) {
  lx_store *s = (lx_store *)ctx;
  unsigned char ff[LX_STORE_SLOT_BYTES];
  if (sector > 1u) {
    return -1;
  }
  memset(ff, 0xFF, sizeof ff);
  if (io_all(s->fd, 1, ff, sizeof ff, (off_t)sector * LX_STORE_SLOT_BYTES) != 0 ||
      fsync(s->fd) != 0) {
    return fail(s);
  }
  return 0;
}

static int st_program(void *ctx, unsigned sector, uint32_t offset, const uint32_t *w, uint32_t n) {
  lx_store *s = (lx_store *)ctx;
  if (sector > 1u || offset % 4u != 0u || offset > LX_STORE_SLOT_BYTES ||
      n > (LX_STORE_SLOT_BYTES - offset) / 4u) {
    return -1;
  }
  uint32_t cur[LX_STORE_SLOT_BYTES / 4u];
  const off_t at = (off_t)sector * LX_STORE_SLOT_BYTES + (off_t)offset;
  const size_t bytes = (size_t)n * 4u;
  if (io_all(s->fd, 0, cur, bytes, at) != 0) {
    return fail(s);
  }
  for (uint32_t i = 0; i < n; ++i) {
    cur[i] &= w[i]; /* flash: bits only go from 1 to 0 */
  }
  if (io_all(s->fd, 1, cur, bytes, at) != 0) {
    return fail(s);
  }
  return fsync(s->fd) != 0 ? fail(s) : 0;
}

static int st_read(void *ctx, unsigned sector, uint32_t offset, void *buf, uint32_t n) {
  lx_store *s = (lx_store *)ctx;
  if (sector > 1u || offset > LX_STORE_SLOT_BYTES || n > LX_STORE_SLOT_BYTES - offset) {
    return -1;
  }
  return io_all(s->fd, 0, buf, n, (off_t)sector * LX_STORE_SLOT_BYTES + offset) != 0 ? fail(s) : 0;
}

/* A new erased file, written under a temporary name and renamed. */
static int create_erased(const char *path, char *msg, unsigned msg_len) {
  char tmp[4096];
  if (snprintf(tmp, sizeof tmp, "%s.tmpXXXXXX", path) >= (int)sizeof tmp) {
    (void)snprintf(msg, msg_len, "%s: path too long", path);
    return -1;
  }
  int fd = mkstemp(tmp);
  if (fd < 0) {
    (void)snprintf(msg, msg_len, "%s: cannot create: %s", path, strerror(errno));
    return -1;
  }
  unsigned char ff[LX_STORE_SLOT_BYTES];
  memset(ff, 0xFF, sizeof ff);
  int ok = io_all(fd, 1, ff, sizeof ff, 0) == 0 &&
           io_all(fd, 1, ff, sizeof ff, LX_STORE_SLOT_BYTES) == 0 && fsync(fd) == 0;
  int err = errno;
  if (close(fd) != 0 || !ok || rename(tmp, path) != 0) {
    err = ok ? errno : err;
    (void)unlink(tmp);
    (void)snprintf(msg, msg_len, "%s: cannot create: %s", path, strerror(err));
    return -1;
  }
  return 0;
}

int lx_store_open(lx_store *s, const char *path, fw_flash *t, char *msg, unsigned msg_len) {
  s->fd = -1;
  s->last_err = 0;
  struct stat sb;
  if (stat(path, &sb) != 0) {
    if (errno != ENOENT) {
      (void)snprintf(msg, msg_len, "%s: %s", path, strerror(errno));
      return -1;
    }
    if (create_erased(path, msg, msg_len) != 0) {
      return -1;
    }
  } else if (!S_ISREG(sb.st_mode) || sb.st_size != (off_t)(2u * LX_STORE_SLOT_BYTES)) {
    (void)snprintf(msg, msg_len, "%s: not a parameter file (%u bytes expected)", path,
                   2u * LX_STORE_SLOT_BYTES);
    return -1;
  }
  s->fd = open(path, O_RDWR | O_CLOEXEC);
  if (s->fd < 0) {
    (void)snprintf(msg, msg_len, "%s: cannot open: %s", path, strerror(errno));
    return -1;
  }
  t->ctx = s;
  t->sector_bytes = LX_STORE_SLOT_BYTES;
  t->erase = st_erase;
  t->program = st_program;
  t->read = st_read;
  return 0;
}

void lx_store_close(lx_store *s) {
  if (s->fd >= 0) {
    (void)close(s->fd);
    s->fd = -1;
  }
}
