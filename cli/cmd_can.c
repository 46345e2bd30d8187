/* cmd_can.c - `sparky-dyn can SUBCOMMAND [options]`: the host tools for the
 * motor controller on SocketCAN; the subcommands are in cli/can/. */
#include <string.h>

#include "can/can_cmd.h"
#include "cli.h"

static const struct {
  const char *name;
  int (*run)(const can_opts *o);
} bus_cmds[] = {
    {"send", can_cmd_send},       {"monitor", can_cmd_monitor},
    {"log", can_cmd_log},         {"decode", can_cmd_decode},
    {"estop", can_cmd_estop},     {"clear-faults", can_cmd_clear_faults},
    {"version", can_cmd_version},
};

int cmd_can(int argc, char **argv) {
  if (argc < 2 || strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0 ||
      strcmp(argv[1], "help") == 0) {
    can_usage(argc < 2 ? stderr : stdout);
    return argc < 2 ? CLI_USAGE : CLI_OK;
  }
  const char *sub = argv[1];
  if (strcmp(sub, "param") == 0) {
    return can_cmd_param(argc - 1, argv + 1);
  }
  for (size_t i = 0; i < sizeof bus_cmds / sizeof bus_cmds[0]; ++i) {
    if (strcmp(sub, bus_cmds[i].name) == 0) {
      can_opts o;
      int rc;
      return can_parse_or_help(argc - 1, argv + 1, sub, &o, &rc) ? rc : bus_cmds[i].run(&o);
    }
  }
  cli_error("can: unknown subcommand '%s'" CAN_SEE_HELP, sub);
  return CLI_USAGE;
}
