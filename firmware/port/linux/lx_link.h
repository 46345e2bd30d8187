/*
 * lx_link.h - the Linux port's hardware layer: a SocketCAN raw socket that
 * survives its interface going away.
 *
 * The link owns one file descriptor carrying struct can_frame records (a
 * CAN_RAW socket in sparky-fw; one end of a socketpair in the tests).  It
 * implements fw_hw (fw_hw.h) for the core:
 *   send     send() one frame, non-blocking; EAGAIN/ENOBUFS count as a
 *            failed send; ENETDOWN, ENODEV, ENXIO, EBADF, ENOTCONN, EPIPE,
 *            ECONNRESET mean the link is down
 *   receive  recvmsg() one frame, non-blocking; the kernel's drop counter
 *            (SO_RXQ_OVFL) goes into fw_bus_status.rx_lost, summed over
 *            the sockets of a reopened link (saturating); end of file or
 *            a link error mean the link is down; error frames update
 *            bus_off (CAN_ERR_BUSOFF / CAN_ERR_RESTARTED) and the TEC/REC
 *   now_us   CLOCK_MONOTONIC;  cycles: CLOCK_MONOTONIC in ns (mod 2^32)
 *   set_torque  stored in lx_link.torque_Nm (no motor on Linux)
 * While the link is down, bus_status() reports bus_off = 1, so the core
 * raises its bus_off fault (torque 0) and reports it when the link is back.
 *
 * Recovery: lx_link_service(), called before every tick, reopens the link
 * when it is down, with a back-off from LX_BACKOFF_MIN_US doubling to
 * LX_BACKOFF_MAX_US, and checks an open link every LX_CHECK_US (interface
 * still up, same index).  Each change of state is reported once through the
 * log callback (never once per retry).
 */
#ifndef SPARKY_LX_LINK_H
#define SPARKY_LX_LINK_H

#include <stddef.h>
#include <stdint.h>

#include "fw_hw.h"

#define LX_BACKOFF_MIN_US 50000u
#define LX_BACKOFF_MAX_US 1000000u
#define LX_CHECK_US 200000u

/** How the link opens and checks its descriptor. */
typedef struct lx_ops {
  /** Open: return a non-blocking descriptor of can_frame records, or
   *  -errno.  *ifindex receives the interface index (0 if none). */
  int (*open)(void *arg, const char *iface, uint8_t node, int *ifindex);
  /** Check an open link: 0 if usable, -errno if not (may be NULL). */
  int (*check)(void *arg, int fd, const char *iface, int ifindex);
  void *arg;
} lx_ops;

typedef struct lx_link {
  const char *iface;
  uint8_t node;
  lx_ops ops;
  int fd; /**< -1 while down */
  int ifindex;
  int last_err; /**< errno of the last failure, 0 when up */
  int ever_up;
  uint64_t now_us; /**< time of the last lx_link_service(): the clock of the
                        back-off, also for losses seen in send/receive */
  uint64_t next_try_us, backoff_us, next_check_us;
  fw_bus_status bus; /**< bus.rx_lost: rx_lost_closed + the open socket's drops (saturating) */
  /** SO_RXQ_OVFL counts per socket from 0: the drops of the sockets closed
   *  so far are kept apart, so that rx_lost never goes down at a reopen. */
  uint32_t rx_lost_closed;
  uint64_t rx_frames, tx_frames, reopen_count;
  sparky_real torque_Nm;
  /** Message sink for state changes (may be NULL). */
  void (*log)(void *arg, const char *msg);
  void *log_arg;
} lx_link;

void lx_link_init(lx_link *l, const char *iface, uint8_t node, const lx_ops *ops);
/** Reopen or check the link as due at now_us. */
void lx_link_service(lx_link *l, uint64_t now_us);
/** The fw_hw table for the core. */
fw_hw lx_link_hw(lx_link *l);
/** Close the descriptor (the link is then down). */
void lx_link_close(lx_link *l);

/** CLOCK_MONOTONIC in microseconds; 0 should clock_gettime fail (it cannot
 *  on Linux: the program checks the clock once at start-up, main.c). */
uint64_t lx_now_us(void);

/** The real thing: a CAN_RAW socket bound to iface, filtered to node's ids
 *  (id & 0x7E0 == node << 5) and the broadcast ids (id & 0x7E0 == 0), with
 *  bus-off / controller / restart error frames and SO_RXQ_OVFL.  -ENODEV if
 *  the interface does not exist, -ENETDOWN if it is down,
 *  -EAFNOSUPPORT if the kernel has no CAN. */
extern const lx_ops lx_socketcan_ops;

/** Text for a link error (strerror plus advice for the common cases). */
const char *lx_error_hint(int err);

#endif
