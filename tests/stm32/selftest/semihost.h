/* semihost.h - the one ARM semihosting call the self-test needs beyond
 * newlib's rdimon (which provides stdio and exit). */
#ifndef SEMIHOST_H
#define SEMIHOST_H

#include <stddef.h>

/** SYS_GET_CMDLINE (0x15): the arguments given to qemu with
 *  -semihosting-config arg=...; returns 0 and a NUL-terminated string in buf,
 *  or -1 (buf then holds ""). */
int semihost_cmdline(char *buf, size_t len);

#endif
