/* can_driver.c - `sparky-can ARGS` = `sparky-dyn can ARGS`: a driver that
 * links cli/can/ alone, so the host tools are tested without the rest of
 * the CLI. */
#include "can_cmd.h"

int main(int argc, char **argv) {
  argv[0] = "can";
  return cli_can_main(argc, argv);
}
