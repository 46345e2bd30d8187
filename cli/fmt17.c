/* fmt17.c - exact %.17g in 128-bit arithmetic (fmt17.h). */
#include "fmt17.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

__extension__ typedef unsigned __int128 u128;

static const uint64_t P10_16 = 10000000000000000ull; /* 10^16 */

/* 10^n as u128, n in 0..38 */
static u128 pow10_u128(int n) {
  static u128 table[39];
  static int ready = 0;
  if (!ready) {
    u128 r = 1;
    for (int i = 0; i < 39; ++i) {
      table[i] = r;
      r *= 10u;
    }
    ready = 1;
  }
  return table[n];
}

/* round(num / den) with ties to even; den > 0. */
static u128 div_round(u128 num, u128 den) {
  u128 q = num / den, r = num % den;
  u128 twice = r * 2u;
  if (twice > den || (twice == den && (q & 1u) != 0u)) q += 1u;
  return q;
}

/* round(m * 2^e * 10^q) exactly, for the ranges used below; 0 if unsupported. */
static int scaled(uint64_t m, int e, int q, u128 *out) {
  u128 num = m, den = 1;
  if (q >= 0) {
    if (q > 22) return -1; /* m * 10^q < 2^53 * 2^74 */
    num *= pow10_u128(q);
  } else {
    if (-q > 38) return -1;
    den = pow10_u128(-q);
  }
  if (q >= 0 && e < 0) {
    /* the common case: divide by 2^-e with a shift, ties to even */
    int sh = -e;
    if (sh > 126) return -1;
    u128 qq = num >> sh;
    u128 rem = num - (qq << sh);
    u128 half = (u128)1 << (sh - 1);
    if (rem > half || (rem == half && (qq & 1u) != 0u)) qq += 1u;
    *out = qq;
    return 0;
  }
  if (e >= 0) {
    /* num * 2^e must fit: keep num < 2^127 / 2^e */
    if (e > 126 || (num >> (126 - e)) != 0u) return -1;
    num <<= e;
  } else {
    if (-e > 126) return -1;
    /* divide by 2^-e: den * 2^-e must fit */
    if ((den >> (126 + e)) != 0u) return -1;
    den <<= -e;
  }
  *out = div_round(num, den);
  return 0;
}

static size_t fallback(char *buf, double v) {
  int n = snprintf(buf, 32, "%.17g", v);
  return n > 0 ? (size_t)n : 0;
}

size_t fmt17(char *buf, double v) {
  if (v == 0.0) {
    if (signbit(v)) {
      memcpy(buf, "-0", 3);
      return 2;
    }
    memcpy(buf, "0", 2);
    return 1;
  }
  double a = fabs(v);
  if (!(a >= 1e-7 && a < 1e21)) { /* also NaN and infinity */
    return fallback(buf, v);
  }
  int e2;
  double fr = frexp(a, &e2); /* a = fr * 2^e2, fr in [0.5, 1) */
  uint64_t m = (uint64_t)ldexp(fr, 53);
  int e = e2 - 53;
  /* decimal exponent estimate from the binary one (log10(2) ~ 0.30103);
   * off by at most one, corrected below */
  int k = (int)floor((double)(e2 - 1) * 0.30102999566398120);
  u128 n = 0;
  for (int tries = 0; tries < 3; ++tries) {
    if (scaled(m, e, 16 - k, &n) != 0) return fallback(buf, v);
    if (n >= (u128)P10_16 * 10u) {
      ++k;
    } else if (n < (u128)P10_16) {
      --k;
    } else {
      break;
    }
  }
  if (n < (u128)P10_16 || n >= (u128)P10_16 * 10u) return fallback(buf, v);
  char dig[17];
  uint64_t d = (uint64_t)n;
  for (int i = 16; i >= 0; --i) {
    dig[i] = (char)('0' + (int)(d % 10u));
    d /= 10u;
  }
  int nd = 17; /* strip trailing zeros (%g without '#') */
  while (nd > 1 && dig[nd - 1] == '0') --nd;
  char *p = buf;
  if (v < 0) *p++ = '-';
  if (k < -4 || k >= 17) {
    *p++ = dig[0];
    if (nd > 1) {
      *p++ = '.';
      memcpy(p, dig + 1, (size_t)(nd - 1));
      p += nd - 1;
    }
    *p++ = 'e';
    int x = k;
    *p++ = x < 0 ? '-' : '+';
    if (x < 0) x = -x;
    if (x >= 100) *p++ = (char)('0' + x / 100);
    *p++ = (char)('0' + (x / 10) % 10);
    *p++ = (char)('0' + x % 10);
  } else if (k >= 0) {
    int intd = k + 1; /* digits before the point */
    if (nd <= intd) {
      memcpy(p, dig, (size_t)nd);
      p += nd;
      for (int i = nd; i < intd; ++i) *p++ = '0';
    } else {
      memcpy(p, dig, (size_t)intd);
      p += intd;
      *p++ = '.';
      memcpy(p, dig + intd, (size_t)(nd - intd));
      p += nd - intd;
    }
  } else {
    *p++ = '0';
    *p++ = '.';
    for (int i = 0; i < -k - 1; ++i) *p++ = '0';
    memcpy(p, dig, (size_t)nd);
    p += nd;
  }
  *p = '\0';
  return (size_t)(p - buf);
}
