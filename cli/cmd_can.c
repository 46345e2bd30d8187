/* cmd_can.c - `sparky-dyn can ...`: the SocketCAN host tools live in
 * cli/can/ (another part of the tree); this file only dispatches to them.
 * cli_can_main is referenced weakly, so the command still links (and says
 * so clearly) while cli/can/ has no entry point yet. */
#include <stddef.h>

#include "can/can_cmd.h"
#include "cli.h"

/* Redeclared on purpose: the weak attribute is what lets the command link
 * without cli/can/'s entry point. */
extern int cli_can_main(int argc, char **argv) __attribute__((weak)); /* NOLINT(readability-redundant-declaration) */

/* The same for what the shell completion reads of the CAN tools' tables. */
// NOLINTNEXTLINE(readability-redundant-declaration)
extern const char *cli_can_subcommand(size_t i, const char **opts) __attribute__((weak));
// NOLINTNEXTLINE(readability-redundant-declaration)
extern int cli_can_option_takes_value(const char *opt) __attribute__((weak));

const char *cmd_can_subcommand(size_t i, const char **opts) {
  return cli_can_subcommand != NULL ? cli_can_subcommand(i, opts) : NULL;
}

int cmd_can_option_takes_value(const char *opt) {
  return cli_can_option_takes_value != NULL ? cli_can_option_takes_value(opt) : -1;
}

int cmd_can(int argc, char **argv) {
  if (cli_can_main == NULL) {
    cli_error("can: built without CAN tools (cli/can/ provided no cli_can_main at build time)");
    return CLI_RUNTIME;
  }
  return cli_can_main(argc, argv);
}
