/*
 * fuzz_main.c - standalone driver for the fuzz targets: runs
 * LLVMFuzzerTestOneInput() once on each file named on the command line.
 *
 * Why: the regression inputs (tests/fuzz/corpus/<target>/ and
 * tests/fuzz/regress/<target>/) must be re-checked by every `make check`,
 * also with gcc and under valgrind, where libFuzzer's own main is not
 * available.  A failing invariant aborts (see fuzz_common.h); a file that
 * cannot be read is an error (exit status 2), never a silent pass.
 */
#include "fuzz_common.h"

static int run_file(const char *path) {
  FILE *f = fopen(path, "rb");
  if (f == NULL) {
    fprintf(stderr, "fuzz_main: cannot open %s\n", path);
    return 2;
  }
  size_t cap = 4096, len = 0;
  uint8_t *buf = malloc(cap);
  if (buf == NULL) {
    fclose(f);
    fprintf(stderr, "fuzz_main: out of memory\n");
    return 2;
  }
  for (;;) {
    if (len == cap) {
      uint8_t *grown = realloc(buf, cap * 2);
      if (grown == NULL) {
        free(buf);
        fclose(f);
        fprintf(stderr, "fuzz_main: out of memory\n");
        return 2;
      }
      buf = grown;
      cap *= 2;
    }
    size_t got = fread(buf + len, 1, cap - len, f);
    len += got;
    if (got == 0) {
      break;
    }
  }
  int bad = ferror(f);
  if (fclose(f) != 0 || bad) {
    free(buf);
    fprintf(stderr, "fuzz_main: read error on %s\n", path);
    return 2;
  }
  /* Copy into an exact-size block so that ASan/valgrind see overreads. */
  uint8_t *exact = malloc(len > 0 ? len : 1);
  if (exact == NULL) {
    free(buf);
    fprintf(stderr, "fuzz_main: out of memory\n");
    return 2;
  }
  memcpy(exact, buf, len);
  free(buf);
  (void)LLVMFuzzerTestOneInput(exact, len);
  free(exact);
  return 0;
}

int main(int argc, char **argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: %s FILE...\n", argv[0]);
    return 2;
  }
  for (int i = 1; i < argc; ++i) {
    int rc = run_file(argv[i]);
    if (rc != 0) {
      return rc;
    }
  }
  printf("%d inputs ran\n", argc - 1);
  return 0;
}
