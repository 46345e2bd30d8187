/* cmd_can.c - `sparky-dyn can ...`: the SocketCAN host tools live in
 * cli/can/ (another part of the tree); this file only dispatches to them,
 * or explains that they were not built. */
#include "cli.h"

#if defined(CLI_HAVE_CAN) && CLI_HAVE_CAN
#include "can/can_cmd.h"
int cmd_can(int argc, char **argv) { return cli_can_main(argc, argv); }
#else
int cmd_can(int argc, char **argv) {
  (void)argc;
  (void)argv;
  cli_error("can: built without CAN tools (cli/can/*.c was not present at build time)");
  return CLI_RUNTIME;
}
#endif
