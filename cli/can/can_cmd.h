/* can_cmd.h - the subcommands of `sparky-dyn can` (cli/cmd_can.c
 * dispatches to them): host tools for the Sparky motor controller on
 * SocketCAN (protocol: data/sparky.dbc, docs/protocol.md).  Each returns the
 * exit status: CLI_OK, CLI_RUNTIME (no CAN, no reply, refused; decode: a bad
 * line) or CLI_USAGE (cli.h). */
#ifndef SPARKY_CLI_CAN_CMD_H
#define SPARKY_CLI_CAN_CMD_H

#include <stdint.h>

#include "can_util.h"

/* The bus subcommands of can_cmd.c (o: their parsed options). */
int can_cmd_send(const can_opts *o);
/** The Command `can send` sends first from its options o, checked as send
 *  checks them before it opens the bus (its Seq --seq, or 0 when the node's
 *  echo would give it): 0 and its 8 data bytes in data, or -1 (a usage
 *  error, said). */
int can_send_command_data(const can_opts *o, uint8_t data[8]);
int can_cmd_monitor(const can_opts *o);
int can_cmd_log(const can_opts *o);
int can_cmd_decode(const can_opts *o);
int can_cmd_estop(const can_opts *o);
int can_cmd_clear_faults(const can_opts *o);
int can_cmd_version(const can_opts *o);

/** `sparky-dyn can param ...` (argv[0] is "param"): get, set, list, dump,
 *  load (can_param.c); parses its own options (its second word chooses
 *  them). */
int can_cmd_param(int argc, char **argv);

#endif
