/* samefile.c - whether two paths name the same file (see samefile.h). */
#include "samefile.h"

#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* Canonical name of a path that may not exist yet. */
static int canonical(const char *path, char *out, size_t len) {
  char *r = realpath(path, NULL);
  if (r != NULL) {
    int ok = (size_t)snprintf(out, len, "%s", r) < len;
    free(r);
    return ok ? 0 : -1;
  }
  char dir[4096];
  const char *slash = strrchr(path, '/');
  const char *base = slash != NULL ? slash + 1 : path;
  if (slash == NULL) {
    snprintf(dir, sizeof dir, ".");
  } else if (slash == path) {
    snprintf(dir, sizeof dir, "/");
  } else {
    snprintf(dir, sizeof dir, "%.*s", (int)(slash - path), path);
  }
  r = realpath(dir, NULL);
  if (r == NULL) {
    return -1;
  }
  int ok = (size_t)snprintf(out, len, "%s/%s", strcmp(r, "/") == 0 ? "" : r, base) < len;
  free(r);
  return ok ? 0 : -1;
}

int cli_same_file(const char *a, const char *b) {
  struct stat sa, sb;
  if (stat(a, &sa) == 0 && stat(b, &sb) == 0) {
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  }
  char ca[4200], cb[4200];
  if (canonical(a, ca, sizeof ca) != 0 || canonical(b, cb, sizeof cb) != 0) {
    return strcmp(a, b) == 0;
  }
  return strcmp(ca, cb) == 0;
}
