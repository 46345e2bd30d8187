/* message.c - the one-line messages on stderr (see message.h). */
#include "message.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

/* Writes msg with every control byte as \xNN: file contents and
 * arguments quoted in a message could otherwise move the cursor, recolour
 * or clear the user's terminal, or split the one-line message. */
static void put_escaped(const char *msg, FILE *f) {
  for (const unsigned char *p = (const unsigned char *)msg; *p != '\0'; ++p) {
    if (*p < 0x20u || *p == 0x7fu) {
      fprintf(f, "\\x%02x", (unsigned)*p);
    } else {
      fputc(*p, f);
    }
  }
}

void cli_error(const char *fmt, ...) {
  char small[1024];
  va_list ap;
  va_start(ap, fmt);
  va_list again;
  va_copy(again, ap);
  int n = vsnprintf(small, sizeof small, fmt, ap);
  va_end(ap);
  char *msg = small;
  if (n >= (int)sizeof small) {
    char *big = malloc((size_t)n + 1u);
    if (big != NULL && vsnprintf(big, (size_t)n + 1u, fmt, again) == n) {
      msg = big;
    } else {
      free(big); /* the first 1023 bytes are shown */
    }
  }
  va_end(again);
  fputs(CLI_PROG ": ", stderr);
  put_escaped(n < 0 ? "(message could not be formatted)" : msg, stderr);
  fputc('\n', stderr);
  if (msg != small) {
    free(msg);
  }
}
