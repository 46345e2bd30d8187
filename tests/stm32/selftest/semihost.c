/* semihost.c - see semihost.h. */
#include "semihost.h"

#include <stdint.h>

#define SYS_GET_CMDLINE 0x15

int semihost_cmdline(char *buf, size_t len) {
  if (buf == NULL || len == 0u) {
    return -1;
  }
  buf[0] = '\0';
  volatile uint32_t block[2] = {(uint32_t)(uintptr_t)buf, (uint32_t)len};
  register uint32_t r0 __asm("r0") = SYS_GET_CMDLINE;
  register volatile uint32_t *r1 __asm("r1") = block;
  __asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  if (r0 != 0u) {
    buf[0] = '\0';
    return -1;
  }
  buf[len - 1u] = '\0';
  return 0;
}
