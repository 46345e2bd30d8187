/* names.c - names of modes, directions, flags and formats (see names.h). */
#include "names.h"

#include <string.h>
#include <unistd.h>

int cli_parse_mode(const char *s, sparky_mode *m) {
  for (int i = 0; i < SPARKY_MODE_COUNT; ++i) {
    if (strcmp(s, sparky_mode_name((sparky_mode)i)) == 0) {
      *m = (sparky_mode)i;
      return 0;
    }
  }
  return -1;
}

int cli_parse_direction(const char *s, sparky_direction *d) {
  if (strcmp(s, "forward") == 0) {
    *d = SPARKY_DIR_FORWARD;
  } else if (strcmp(s, "backward") == 0) {
    *d = SPARKY_DIR_BACKWARD;
  } else if (strcmp(s, "rest") == 0) {
    *d = SPARKY_DIR_REST;
  } else {
    return -1;
  }
  return 0;
}

const char *cli_direction_name(sparky_direction d) {
  switch (d) {
  case SPARKY_DIR_FORWARD: return "forward";
  case SPARKY_DIR_BACKWARD: return "backward";
  case SPARKY_DIR_REST: return "rest";
  }
  return "?";
}

const char *cli_flag_names(unsigned flags, char *buf, size_t len) {
  size_t used = 0;
  buf[0] = '\0';
  for (unsigned i = 0; i < SPARKY_FLAG_COUNT; ++i) {
    if ((flags & (1u << i)) == 0u)
      continue;
    const char *name = sparky_flag_name(1u << i);
    size_t n = strlen(name);
    if (used + n + 2 > len)
      break;
    if (used > 0)
      buf[used++] = '|';
    memcpy(buf + used, name, n + 1);
    used += n;
  }
  if (used == 0 && len >= 5) {
    memcpy(buf, "none", 5);
  }
  return buf;
}

int cli_parse_format(const char *s, int npy_ok, cli_format *f) {
  if (strcmp(s, "table") == 0) {
    *f = CLI_FMT_TABLE;
  } else if (strcmp(s, "csv") == 0) {
    *f = CLI_FMT_CSV;
  } else if (strcmp(s, "json") == 0) {
    *f = CLI_FMT_JSON;
  } else if (strcmp(s, "npy") == 0 && npy_ok) {
    *f = CLI_FMT_NPY;
  } else {
    return -1;
  }
  return 0;
}

cli_format cli_resolve_format(cli_format f, FILE *dest) {
  if (f != CLI_FMT_AUTO) {
    return f;
  }
  return isatty(fileno(dest)) ? CLI_FMT_TABLE : CLI_FMT_CSV;
}
