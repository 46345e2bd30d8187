/* main.c - runner of the firmware's Check suites. */
#include <check.h>
#include <stdlib.h>

Suite *core_suite(void);
Suite *proto_suite(void);
Suite *encode_suite(void);
Suite *port_suite(void);
Suite *sync_suite(void);
Suite *store_suite(void);
Suite *sensors_suite(void);
Suite *closed_suite(void);

int main(void) {
  SRunner *sr = srunner_create(core_suite());
  srunner_add_suite(sr, proto_suite());
  srunner_add_suite(sr, encode_suite());
  srunner_add_suite(sr, store_suite());
  srunner_add_suite(sr, sensors_suite());
  srunner_add_suite(sr, closed_suite());
#ifdef FW_TEST_PORT
  srunner_add_suite(sr, port_suite());
  srunner_add_suite(sr, sync_suite());
#endif
  srunner_run_all(sr, CK_NORMAL);
  int failed = srunner_ntests_failed(sr);
  srunner_free(sr);
  return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
