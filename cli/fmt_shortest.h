/*
 * fmt_shortest.h - a double as the shortest decimal that reads back exactly
 * (the CSV and JSON number format).
 *
 * The digits are the shortest that strtod (or Python's float, numpy, any
 * correctly rounding reader) turns back into the same double, bit for bit;
 * among equally short ones, the closest to the value.  They come from C++17
 * std::to_chars (GCC's libstdc++, Ryu-based); fmt_shortest lays them out as
 * printf's %g does with precision 17: plain decimal when the decimal
 * exponent X is -4 <= X < 17, else d.ddde+XX (at least two exponent digits).
 * So 0.1 is "0.1" (%.17g: "0.10000000000000001"), 1e-5 is "1e-05",
 * 123456789012345 is "123456789012345", -0 is "-0", the smallest subnormal
 * is "5e-324".
 * NaN and infinities are written "nan", "inf", "-inf" (callers do not write
 * them as data: see output.h).
 */
#ifndef SPARKY_CLI_FMT_SHORTEST_H
#define SPARKY_CLI_FMT_SHORTEST_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Size of a buffer that holds any fmt_shortest result with its NUL
 *  (the longest is 24 characters, e.g. "-2.2250738585072014e-308"). */
#define FMT_SHORTEST_BUF 32

/** Write v into buf (at least FMT_SHORTEST_BUF bytes), NUL-terminated;
 *  returns the length without the NUL. */
size_t fmt_shortest(char *buf, double v);

/** fmt_shortest(buf, v), returning buf: a number in a message, as the user
 *  would type it ("theta=0.1", not %.17g's "theta=0.10000000000000001"). */
static inline const char *fmt_num(char *buf, double v) {
  (void)fmt_shortest(buf, v);
  return buf;
}

#ifdef __cplusplus
}
#endif

#endif
