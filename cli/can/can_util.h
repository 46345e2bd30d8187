/*
 * can_util.h - what the `sparky-dyn can` subcommands share (internal to
 * cli/can/): their options, number parsing, frames and waiting for the
 * node's answer.
 */
#ifndef SPARKY_CLI_CAN_UTIL_H
#define SPARKY_CLI_CAN_UTIL_H

#include <stdint.h>
#include <stdio.h>

#include "../cli.h"
#include "can_sock.h"

/* Messages are cli_error()'s, "sparky-dyn: can: ..."; exit statuses
 * CLI_OK, CLI_RUNTIME and CLI_USAGE (cli.h).  A usage error ends with this
 * hint. */
#define CAN_SEE_HELP " (see " CLI_PROG " can --help)"

/** The command line of one subcommand: each option's text as given (NULL
 *  when absent), each flag 0 or 1. */
typedef struct can_opts {
  const char *iface, *node, *mode, *setpoint, *theta, *phi, *contact, *direction, *seq;
  const char *velocity; /* send --mode velocity's set point */
  const char *name, *id, *value, *timeout, *output, *input, *count, *duration, *repeat, *period_ms;
  int wait_reply, clear_estop, all, strict, help;
} can_opts;

/** The options of subcommand sub ("send", "param get", ...) into *o:
 *  argv[0] is the subcommand's last word, its options follow, parsed as
 *  everywhere in sparky-dyn (cli_next_option: names in full, "--name VALUE"
 *  or "--name=VALUE"); each at most once, only those sub takes, no other
 *  arguments.  Returns 1 when the subcommand is done with status *rc: a
 *  usage error (said), or CLI_OK after --help (or -h: the usage on stdout;
 *  it wins over anything missing); 0 when it should go on with *o. */
int can_parse_or_help(int argc, char **argv, const char *sub, can_opts *o, int *rc);

/** Option opt's text s as a decimal number in [lo, hi] into *out: 0, or -1
 *  (said: "OPT: 'S' is not a number in [LO, HI]"). */
int can_num(const char *opt, const char *s, double lo, double hi, double *out);

/** The same for a whole number in decimal digits. */
int can_whole(const char *opt, const char *s, long lo, long hi, long *out);

/** -1 (said: "OPT is required", a usage error) when v is NULL, else 0. */
int can_need(const char *v, const char *opt);

/** --iface and --node (1..FW_NODE_MAX, 63), required, and --timeout (default 1 s). */
int can_bus_opts(const can_opts *o, long *node, double *timeout_s);

/** Monotonic seconds (for deadlines). */
double can_mono_s(void);

/** An 8-byte data frame of the node with the command id of frame_id_node1
 *  (the DBC's node-1 identifier). */
can_msg can_frame(long node, uint32_t frame_id_node1, const uint8_t d[8]);

/** Accepts or rejects a received frame (arg: the caller's). */
typedef int (*can_match_fn)(const can_msg *m, void *arg);

/** Wait for an 8-byte data frame with identifier id until deadline
 *  (can_mono_s() seconds); match, unless NULL, may reject it.  1 found (in
 *  *out), 0 timeout, -1 error. */
int can_wait_for(int fd, uint32_t id, can_match_fn match, void *arg, double deadline, can_msg *out);

/** A request token that differs between runs (milliseconds, mod 256). */
uint8_t can_token_now(void);

/** The usage text of `sparky-dyn can` on f. */
void can_usage(FILE *f);

#endif
