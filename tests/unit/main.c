/* main.c - runs every Check suite of lib/ for one precision (the same
 * sources are built for double and for float, see unit.mk). */
#include <stdio.h>
#include <stdlib.h>

#include "testutil.h"

int main(void) {
  printf("sparky unit tests, %s build (sparky_real = %s), seed 0x%llx (SPARKY_TEST_SEED)\n",
         PRECISION_NAME, SPARKY_REAL_IS_FLOAT ? "float" : "double",
         (unsigned long long)test_seed());
  SRunner *sr = srunner_create(suite_params());
  srunner_add_suite(sr, suite_trig());
  srunner_add_suite(sr, suite_dynamics());
  srunner_add_suite(sr, suite_robust());
  srunner_add_suite(sr, suite_constraints());
  srunner_add_suite(sr, suite_envelope());
  srunner_add_suite(sr, suite_model());
  srunner_add_suite(sr, suite_full());
  srunner_add_suite(sr, suite_ctrl());
  srunner_add_suite(sr, suite_push());
  srunner_run_all(sr, CK_NORMAL);
  int failed = srunner_ntests_failed(sr);
  int ran = srunner_ntests_run(sr);
  srunner_free(sr);
  /* CK_RUN_SUITE / CK_RUN_CASE naming nothing runs no test, and Check
   * reports that as "100%: Checks: 0": a run that checked nothing fails. */
  if (ran == 0) {
    fprintf(stderr, "no test ran (CK_RUN_SUITE or CK_RUN_CASE names no suite or case)\n");
    return EXIT_FAILURE;
  }
  return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
