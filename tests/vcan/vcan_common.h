/* vcan_common.h - small SocketCAN helpers shared by the harness's own C
 * clients (vcan-tool, fw-client).  Linux only; every function reports its
 * error on stderr with the system's reason before returning it. */
#ifndef SPARKY_VCAN_COMMON_H
#define SPARKY_VCAN_COMMON_H

#include <linux/can.h>
#include <stddef.h>
#include <stdint.h>

/** Open a classic-CAN raw socket bound to iface.  When mask is non-zero
 *  the socket receives only frames with (can_id & mask) == (id & mask);
 *  mask 0 receives everything.  Returns the descriptor, or -1. */
int vt_open(const char *iface, canid_t id, canid_t mask);

/** Open as vt_open(), receiving only the frames that match one of the n
 *  filters (struct can_filter: (can_id & mask) == (id & mask)).  n = 0
 *  receives nothing.  Returns the descriptor, or -1. */
int vt_open_filters(const char *iface, const struct can_filter *filters, size_t n);

/** Write one frame.  ENOBUFS (a full transmit queue) is retried for up to
 *  one second.  Returns 0, or -1 with the reason printed. */
int vt_send(int fd, const struct can_frame *f);

/** Wait up to timeout_ms for one frame.  Returns 1 with *f filled (and
 *  *t_ns, when not NULL, the CLOCK_MONOTONIC time it was read), 0 on
 *  timeout, -1 on error.  ENETDOWN (the interface went down) returns -2
 *  so a caller that expects it can carry on. */
int vt_recv(int fd, struct can_frame *f, int timeout_ms, uint64_t *t_ns);

/** CLOCK_MONOTONIC in nanoseconds. */
uint64_t vt_now_ns(void);

/** Sleep until the CLOCK_MONOTONIC time t_ns (absolute, so a periodic
 *  stream does not drift). */
void vt_sleep_until(uint64_t t_ns);

/** Parse an 11-bit identifier in hexadecimal ("123" or "0x123").
 *  Returns 1 and stores it, or 0. */
int vt_parse_id(const char *s, long *out);

/** Parse a decimal integer within [lo, hi].  Returns 1 and stores it, or 0. */
int vt_parse_long(const char *s, long lo, long hi, long *out);

/** Latency summary of n samples in nanoseconds (sorted in place), in
 *  microseconds.  All zero when n == 0. */
struct vt_stats {
  double median_us, p99_us, max_us;
};
void vt_stats(uint64_t *ns, size_t n, struct vt_stats *out);

#endif
