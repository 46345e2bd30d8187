/* can_cmd.h - `sparky-dyn can ...`: host tools on SocketCAN (send, param,
 * monitor, log, decode, estop, clear-faults, version). */
#ifndef SPARKY_CLI_CAN_CMD_H
#define SPARKY_CLI_CAN_CMD_H

/** Entry point of `sparky-dyn can`.  argv[0] is "can".  Returns the process
 *  exit status (0 ok, 1 runtime failure, 2 usage error). */
int cli_can_main(int argc, char **argv);

#endif
