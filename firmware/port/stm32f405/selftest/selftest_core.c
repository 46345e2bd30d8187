/* selftest_core.c - placeholder until firmware/core/ exists: says so, adds no check. */
#include <stdio.h>

#include "selftest_core.h"

void selftest_core(selftest_check_fn check) {
  (void)check;
  printf("note: firmware/core not integrated in this build: no core checks run\n");
}

int selftest_core_icount(void) {
  printf("note: firmware/core not integrated in this build: no tick instruction count\n");
  return 0;
}
