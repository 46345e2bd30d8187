/*
 * lx_link.c - SocketCAN link with reopen/back-off (see lx_link.h).
 */
#include "lx_link.h"

#include <errno.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

uint64_t lx_now_us(void) {
  struct timespec ts;
  if (clock_gettime(CLOCK_MONOTONIC, &ts) != 0) {
    return 0u; /* cannot happen on Linux; main() checks the clock at start-up */
  }
  return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

const char *lx_error_hint(int err) {
  switch (err) {
  case EAFNOSUPPORT:
  case EPROTONOSUPPORT:
    return "this kernel has no SocketCAN support (load the can and can_raw modules, "
           "or run inside the vcan test VM)";
  case ENODEV:
    return "no such interface (for a virtual bus: ip link add dev vcan0 type vcan && ip link set "
           "vcan0 up)";
  case ENETDOWN: return "interface is down (ip link set IFACE up)";
  default: return strerror(err);
  }
}

static void say(lx_link *l, const char *fmt, int err) {
  if (l->log == NULL) {
    return;
  }
  char msg[512];
  if (err != 0) {
    (void)snprintf(msg, sizeof msg, fmt, l->iface, lx_error_hint(err));
  } else {
    (void)snprintf(msg, sizeof msg, fmt, l->iface, "");
  }
  l->log(l->log_arg, msg);
}

void lx_link_init(lx_link *l, const char *iface, uint8_t node, const lx_ops *ops) {
  memset(l, 0, sizeof *l);
  l->iface = iface;
  l->node = node;
  l->ops = *ops;
  l->fd = -1;
  l->bus.bus_off = 1; /* not up yet */
  l->backoff_us = LX_BACKOFF_MIN_US;
}

static uint32_t add_sat_u32(uint32_t a, uint32_t b) {
  return a > 0xFFFFFFFFu - b ? 0xFFFFFFFFu : a + b;
}

/* The closing socket's drops join the closed sockets' total: bus.rx_lost
 * already is that total plus them. */
static void close_socket(lx_link *l) {
  /* The descriptor is released even when close fails (Linux), and a raw
   * CAN socket holds no unwritten data: nothing to handle. */
  (void)close(l->fd);
  l->fd = -1;
  l->rx_lost_closed = l->bus.rx_lost;
}

static void link_down(lx_link *l, int err, uint64_t now_us) {
  if (l->fd >= 0) {
    close_socket(l);
    l->bus.bus_off = 1;
    l->bus.bus_off_count++;
    l->last_err = err;
    say(l, "%s: link down: %s; reopening with back-off", err);
  }
  l->backoff_us = LX_BACKOFF_MIN_US;
  l->next_try_us = now_us + l->backoff_us;
}

void lx_link_close(lx_link *l) {
  if (l->fd >= 0) {
    close_socket(l);
  }
  l->bus.bus_off = 1;
}

void lx_link_service(lx_link *l, uint64_t now_us) {
  l->now_us = now_us;
  if (l->fd >= 0) {
    if (l->ops.check != NULL && now_us >= l->next_check_us) {
      l->next_check_us = now_us + LX_CHECK_US;
      int r = l->ops.check(l->ops.arg, l->fd, l->iface, l->ifindex);
      if (r < 0) {
        link_down(l, -r, now_us);
      }
    }
    return;
  }
  if (now_us < l->next_try_us) {
    return;
  }
  int ifindex = 0;
  int fd = l->ops.open(l->ops.arg, l->iface, l->node, &ifindex);
  if (fd < 0) {
    int err = -fd;
    if (err != l->last_err) {
      say(l, "%s: cannot open: %s; retrying", err);
      l->last_err = err;
    }
    l->next_try_us = now_us + l->backoff_us;
    l->backoff_us = l->backoff_us * 2u > LX_BACKOFF_MAX_US ? LX_BACKOFF_MAX_US : l->backoff_us * 2u;
    return;
  }
  l->fd = fd;
  l->ifindex = ifindex;
  l->last_err = 0;
  l->bus.bus_off = 0;
  l->next_check_us = now_us + LX_CHECK_US;
  l->backoff_us = LX_BACKOFF_MIN_US;
  if (l->ever_up) {
    l->reopen_count++;
  }
  l->ever_up = 1;
  say(l, "%s: up%s", 0);
}

static int is_down_errno(int e) {
  return e == ENETDOWN || e == ENODEV || e == ENXIO || e == EBADF || e == ENOTCONN || e == EPIPE ||
         e == ECONNRESET;
}

static int l_send(void *ctx, const fw_frame *f) {
  lx_link *l = ctx;
  if (l->fd < 0) {
    return -1;
  }
  struct can_frame cf;
  memset(&cf, 0, sizeof cf);
  cf.can_id = f->id & ((f->flags & FW_FRAME_EXT) ? CAN_EFF_MASK : CAN_SFF_MASK);
  if (f->flags & FW_FRAME_EXT) {
    cf.can_id |= CAN_EFF_FLAG;
  }
  cf.can_dlc = f->dlc > 8u ? 8u : f->dlc;
  memcpy(cf.data, f->data, 8);
  ssize_t n = send(l->fd, &cf, sizeof cf, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (n == (ssize_t)sizeof cf) {
    l->tx_frames++;
    return 0;
  }
  if (n < 0 && is_down_errno(errno)) {
    link_down(l, errno, l->now_us);
  }
  return -1;
}

static void error_frame(lx_link *l, const struct can_frame *cf) {
  if (cf->can_id & CAN_ERR_BUSOFF) {
    if (!l->bus.bus_off) {
      l->bus.bus_off_count++;
    }
    l->bus.bus_off = 1;
  }
  if (cf->can_id & CAN_ERR_RESTARTED) {
    l->bus.bus_off = 0;
  }
  if (cf->can_id & CAN_ERR_CRTL) {
    l->bus.tx_errors = cf->data[6];
    l->bus.rx_errors = cf->data[7];
  }
}

static int l_receive(void *ctx, fw_frame *f) {
  lx_link *l = ctx;
  if (l->fd < 0) {
    return 0;
  }
  for (;;) {
    struct can_frame cf;
    struct iovec iov = {&cf, sizeof cf};
    char ctrl[CMSG_SPACE(sizeof(uint32_t))];
    struct msghdr mh;
    memset(&mh, 0, sizeof mh);
    mh.msg_iov = &iov;
    mh.msg_iovlen = 1;
    mh.msg_control = ctrl;
    mh.msg_controllen = sizeof ctrl;
    ssize_t n = recvmsg(l->fd, &mh, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) {
        continue;
      }
      if (errno != EAGAIN && errno != EWOULDBLOCK) {
        link_down(l, errno, l->now_us);
      }
      return 0;
    }
    if (n == 0) {
      link_down(l, ENOTCONN, l->now_us); /* peer gone (socketpair) */
      return 0;
    }
    for (struct cmsghdr *c = CMSG_FIRSTHDR(&mh); c != NULL; c = CMSG_NXTHDR(&mh, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
        uint32_t drops; /* this socket's, since it was opened */
        memcpy(&drops, CMSG_DATA(c), sizeof drops);
        l->bus.rx_lost = add_sat_u32(l->rx_lost_closed, drops);
      }
    }
    if (n != (ssize_t)sizeof cf) {
      continue; /* not a classic CAN frame (CAN FD): not ours */
    }
    if (cf.can_id & CAN_ERR_FLAG) {
      error_frame(l, &cf);
      continue;
    }
    l->rx_frames++;
    memset(f, 0, sizeof *f);
    f->flags = (uint8_t)(((cf.can_id & CAN_EFF_FLAG) ? FW_FRAME_EXT : 0u) |
                         ((cf.can_id & CAN_RTR_FLAG) ? FW_FRAME_RTR : 0u));
    f->id = cf.can_id & ((cf.can_id & CAN_EFF_FLAG) ? CAN_EFF_MASK : CAN_SFF_MASK);
    f->dlc = cf.can_dlc;
    memcpy(f->data, cf.data, 8);
    return 1;
  }
}

static uint64_t l_now(void *ctx) {
  (void)ctx;
  return lx_now_us();
}

static void l_torque(void *ctx, sparky_real t) { ((lx_link *)ctx)->torque_Nm = t; }

static uint32_t l_cycles(void *ctx) {
  (void)ctx;
  struct timespec ts;
  if (clock_gettime(CLOCK_MONOTONIC, &ts) != 0) {
    return 0u; /* cannot happen on Linux; main() checks the clock at start-up */
  }
  return (uint32_t)((uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec);
}

static void l_bus(void *ctx, fw_bus_status *st) { *st = ((lx_link *)ctx)->bus; }

fw_hw lx_link_hw(lx_link *l) {
  fw_hw hw;
  hw.ctx = l;
  hw.send = l_send;
  hw.receive = l_receive;
  hw.now_us = l_now;
  hw.set_torque = l_torque;
  hw.cycles = l_cycles;
  hw.bus_status = l_bus;
  return hw;
}

/* ------------------------------------------------------------------------ */
/* SocketCAN                                                                */
/* ------------------------------------------------------------------------ */

static int iface_flags(int fd, const char *iface, short *flags) {
  struct ifreq ifr;
  memset(&ifr, 0, sizeof ifr);
  if (strlen(iface) >= sizeof ifr.ifr_name) {
    return -ENODEV;
  }
  memcpy(ifr.ifr_name, iface, strlen(iface));
  if (ioctl(fd, SIOCGIFFLAGS, &ifr) < 0) {
    return -errno;
  }
  *flags = ifr.ifr_flags;
  return 0;
}

static int sc_open(void *arg, const char *iface, uint8_t node, int *ifindex) {
  (void)arg;
  int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    return -errno;
  }
  int err = 0;
  unsigned idx = if_nametoindex(iface);
  short flags = 0;
  if (idx == 0) {
    err = ENODEV;
  } else {
    int r = iface_flags(fd, iface, &flags);
    if (r < 0) {
      err = -r;
    } else if (!(flags & IFF_UP)) {
      err = ENETDOWN;
    }
  }
  if (err == 0) {
    struct can_filter filt[2];
    filt[0].can_id = (canid_t)node << 5;
    filt[0].can_mask = 0x7E0u;
    filt[1].can_id = 0u;
    filt[1].can_mask = 0x7E0u;
    can_err_mask_t em = CAN_ERR_BUSOFF | CAN_ERR_CRTL | CAN_ERR_RESTARTED;
    int one = 1;
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = (int)idx;
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filt, sizeof filt) < 0 ||
        setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &em, sizeof em) < 0 ||
        setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) < 0 ||
        bind(fd, (struct sockaddr *)&addr, sizeof addr) < 0) {
      err = errno;
    }
  }
  if (err != 0) {
    (void)close(fd); /* set-up failed: err is the error reported */
    return -err;
  }
  *ifindex = (int)idx;
  return fd;
}

static int sc_check(void *arg, int fd, const char *iface, int ifindex) {
  (void)arg;
  unsigned idx = if_nametoindex(iface);
  if (idx == 0) {
    return -ENODEV;
  }
  if ((int)idx != ifindex) {
    return -ENODEV; /* deleted and created again: rebind */
  }
  short flags = 0;
  int r = iface_flags(fd, iface, &flags);
  if (r < 0) {
    return r;
  }
  return (flags & IFF_UP) ? 0 : -ENETDOWN;
}

const lx_ops lx_socketcan_ops = {sc_open, sc_check, NULL};
