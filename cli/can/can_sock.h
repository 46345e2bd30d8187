/* can_sock.h - SocketCAN access and frame text for the host tools
 * (`sparky-dyn can ...`); errors are said with cli_error (cli.h). */
#ifndef SPARKY_CLI_CAN_SOCK_H
#define SPARKY_CLI_CAN_SOCK_H

#include <stddef.h>
#include <stdint.h>

/** One received or sent classic CAN frame. */
typedef struct can_msg {
  uint32_t id; /**< 11-bit, or 29-bit when ext */
  uint8_t ext, rtr, err;
  uint8_t dlc; /**< 0..8 */
  uint8_t data[8];
  double t_s; /**< receive time, seconds since the epoch (CLOCK_REALTIME) */
} can_msg;

/** Open a CAN_RAW socket bound to iface (all frames, error frames too when
 *  want_errors).  Returns the descriptor, or -1 after printing a clear
 *  message (no CAN in the kernel, no such interface, interface down). */
int can_sock_open(const char *iface, int want_errors);

/** Close a descriptor from can_sock_open (or any descriptor only read from
 *  or written with whole frames, so a failing close loses no data): a
 *  failure is printed as a warning and otherwise ignored, since the
 *  descriptor is released either way (Linux close(2)). */
void can_sock_close(int fd);

/** Send one frame.  0 on success, -1 after printing the error. */
int can_sock_send(int fd, const can_msg *m);

/** Wait up to timeout_s (< 0: forever) for a frame.  Returns 1 with *m
 *  filled, 0 on timeout, -1 on error (printed), -2 when interrupted by a
 *  signal. */
int can_sock_recv(int fd, can_msg *m, double timeout_s);

/** candump -L line without the newline: "(1699999999.123456) IFACE 123#0011..". */
void can_format_log(const can_msg *m, const char *iface, char *buf, size_t n);

/** Parse a candump line, in the -L log format "(T) IFACE ID#DATA" or the
 *  default format "  IFACE  ID   [N]  DD DD ..".  Returns 0, or -1 when the
 *  line is neither (comments and blank lines also give -1). iface (may be
 *  NULL) receives the interface name. */
int can_parse_line(const char *line, can_msg *m, char *iface, size_t iface_n);

/** Decoded one-line description of a Sparky frame: "node=N Name Sig=..",
 *  or why it does not decode.  Returns 0 when the frame decoded cleanly (or
 *  is an error frame, described as such); 1 when it is not a Sparky frame
 *  (extended id, unknown command, remote request, wrong length) or a signal
 *  is outside its DBC range (marked "!" in the text). */
int can_describe(const can_msg *m, char *buf, size_t n);

/** Seconds since the epoch (CLOCK_REALTIME; whole seconds from time() in
 *  the unexpected case that clock_gettime fails). */
double can_now_s(void);

#endif
