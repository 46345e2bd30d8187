/*
 * fmt17.h - a fast formatter that writes exactly what printf("%.17g")
 * writes for a double (the CSV number format: it reads back exactly).
 *
 * Why: sweep writes millions of numbers and glibc's printf costs about half a
 * microsecond per %.17g.  For finite values with 1e-7 <= |v| < 1e21 (and 0)
 * the 17 significant digits are computed exactly in 128-bit integer
 * arithmetic (the double is m * 2^e with m < 2^53; m * 10^q fits in 128 bits)
 * with round-half-even, as glibc does in the default rounding mode; every
 * other value goes to snprintf.  tests/cli/check_cli.c compares the two on
 * millions of values.
 */
#ifndef SPARKY_CLI_FMT17_H
#define SPARKY_CLI_FMT17_H

#include <stddef.h>

/** Write v as "%.17g" into buf (at least 32 bytes); returns the length. */
size_t fmt17(char *buf, double v);

#endif
