/* can_cmd.h - `sparky-dyn can ...`: host tools on SocketCAN (send, param,
 * monitor, log, decode, estop, clear-faults, version). */
#ifndef SPARKY_CLI_CAN_CMD_H
#define SPARKY_CLI_CAN_CMD_H

#include <stddef.h>

/** Entry point of `sparky-dyn can`.  argv[0] is "can".  Returns the process
 *  exit status (0 ok, 1 runtime failure, 2 usage error). */
int cli_can_main(int argc, char **argv);

/** For the shell completion (sparky-dyn completion): the i-th subcommand
 *  ("send", "param get", ...) with its options in *opts, as can_parse_opts
 *  takes them (" --iface --node ... "); NULL past the last. */
const char *cli_can_subcommand(size_t i, const char **opts);

/** 1 when option opt ("--iface") takes a value, 0 for a flag, -1 when no
 *  subcommand has it. */
int cli_can_option_takes_value(const char *opt);

#endif
