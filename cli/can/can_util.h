/*
 * can_util.h - what the `sparky-dyn can` subcommands share (internal to
 * cli/can/): their options, messages, number parsing, frames and waiting for
 * the node's answer.
 */
#ifndef SPARKY_CLI_CAN_UTIL_H
#define SPARKY_CLI_CAN_UTIL_H

#include <stdint.h>
#include <stdio.h>

#include "can_sock.h"

/** Exit statuses of every subcommand. */
enum { RC_OK = 0, RC_RUNTIME = 1, RC_USAGE = 2 };

/** The command line of one subcommand: each option's text as given (NULL
 *  when absent), each flag 0 or 1. */
typedef struct can_opts {
  const char *iface, *node, *mode, *setpoint, *theta, *phi, *contact, *direction, *seq;
  const char *name, *id, *value, *timeout, *output, *input, *count, *duration, *repeat, *period_ms;
  int wait_reply, clear_estop, all, strict, help;
} can_opts;

/** Parse argv[first..argc) for subcommand sub ("send", "param get", ...):
 *  "--name VALUE" or "--name=VALUE", names in full, each at most once, only
 *  the options sub takes.  RC_OK, or RC_USAGE (said on stderr). */
int can_parse_opts(int argc, char **argv, int first, const char *sub, can_opts *o);

/** can_parse_opts(), and --help answered (it wins over anything missing):
 *  1 when the subcommand is done with status *rc (a usage error, or 0 after
 *  the usage text on stdout), 0 when it should go on with *o. */
int can_parse_or_help(int argc, char **argv, int first, const char *sub, can_opts *o, int *rc);

/** "sparky-dyn: can: MESSAGE" on stderr, control bytes shown as \xNN. */
__attribute__((format(printf, 1, 2))) void can_error(const char *fmt, ...);

/** can_error() with a hint to --help; returns RC_USAGE. */
__attribute__((format(printf, 1, 2))) int can_usage_error(const char *fmt, ...);

/** Option opt's text s as a decimal number in [lo, hi] into *out: 0, or -1
 *  (said). */
int can_num(const char *opt, const char *s, double lo, double hi, double *out);

/** The same for a whole number in decimal digits. */
int can_whole(const char *opt, const char *s, long lo, long hi, long *out);

/** -1 (said: "OPT is required") when v is NULL, else 0. */
int can_need(const char *v, const char *opt);

/** --iface and --node (1..63), required, and --timeout (default 1 s). */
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

/** `sparky-dyn can param ...` (argv[0] is "param"): get, set, list, dump,
 *  load (can_param.c). */
int can_cmd_param(int argc, char **argv);

#endif
