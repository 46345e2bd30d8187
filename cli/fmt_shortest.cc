// fmt_shortest.cc - shortest round-trip digits from std::to_chars, laid out
// as %g with precision 17 (fmt_shortest.h).  C++ only for <charconv>; the
// interface is C.
#include "fmt_shortest.h"

#include <charconv>
#include <cstring>
#include <system_error>

namespace {

// Copy n bytes; the destination is sized by the caller (FMT_SHORTEST_BUF).
char *put(char *p, const char *s, size_t n) {
  std::memcpy(p, s, n);
  return p + n;
}

}  // namespace

extern "C" size_t fmt_shortest(char *buf, double v) {
  // Scientific form first: "[-]d[.ddd]e(+|-)XX[X]", the shortest digits.
  char sci[FMT_SHORTEST_BUF];
  std::to_chars_result r = std::to_chars(sci, sci + sizeof sci - 1, v, std::chars_format::scientific);
  if (r.ec != std::errc()) {  // cannot happen: 24 characters at most
    std::memcpy(buf, "nan", 4);
    return 3;
  }
  size_t len = static_cast<size_t>(r.ptr - sci);
  // The exponent is the last 2 or 3 characters, after "e+" or "e-".
  const char *e = r.ptr - 4;
  if (len >= 5 && *e != 'e') --e;
  if (len < 4 || *e != 'e') {  // "nan", "inf", "-inf"
    std::memcpy(buf, sci, len);
    buf[len] = '\0';
    return len;
  }
  int x = 0;  // the decimal exponent
  for (const char *q = e + 2; q < r.ptr; ++q) x = x * 10 + (*q - '0');
  if (e[1] == '-') x = -x;
  if (x < -4 || x >= 17) {  // %g keeps the exponent form
    std::memcpy(buf, sci, len);
    buf[len] = '\0';
    return len;
  }
  // Digits: lead = s[0], then rest (after the point, if any) up to e.
  const char *s = sci;
  char *p = buf;
  if (*s == '-') {
    *p++ = '-';
    ++s;
  }
  const char lead = s[0];
  const char *rest = s[1] == '.' ? s + 2 : s + 1;
  const int nrest = static_cast<int>(e - rest);
  if (x >= 0) {  // x digits of rest before the point, then zeros or the others after it
    *p++ = lead;
    if (nrest <= x) {
      p = put(p, rest, static_cast<size_t>(nrest));
      for (int i = nrest; i < x; ++i) *p++ = '0';
    } else {
      p = put(p, rest, static_cast<size_t>(x));
      *p++ = '.';
      p = put(p, rest + x, static_cast<size_t>(nrest - x));
    }
  } else {  // 0.000ddd
    p = put(p, "0.000", static_cast<size_t>(1 - x));
    *p++ = lead;
    p = put(p, rest, static_cast<size_t>(nrest));
  }
  *p = '\0';
  return static_cast<size_t>(p - buf);
}
