/*
 * lx_ifname.h - the check of a network interface name, shared by the two
 * Linux programs that take one on the command line (sparky-fw and
 * sparky-dyn can): header-only, so neither links the other's code.
 */
#ifndef LX_IFNAME_H
#define LX_IFNAME_H

#include <string.h>

/** 1 if s is a name Linux could give an interface (the kernel's
 *  dev_valid_name): 1..15 bytes, not "." or "..", no '/', ':', white space
 *  or control byte.  Checked up front, so that a typo is a usage error
 *  rather than "no such interface". */
static inline int lx_iface_name_ok(const char *s) {
  size_t n = strlen(s);
  if (n == 0 || n > 15 || strcmp(s, ".") == 0 || strcmp(s, "..") == 0) {
    return 0;
  }
  for (const unsigned char *p = (const unsigned char *)s; *p != '\0'; ++p) {
    if (*p == '/' || *p == ':' || *p <= ' ' || *p == 0x7fu) {
      return 0;
    }
  }
  return 1;
}

#endif
