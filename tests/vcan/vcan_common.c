/* vcan_common.c - see vcan_common.h. */
#define _GNU_SOURCE
#include "vcan_common.h"

#include <errno.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

static int vt_open_impl(const char *iface, const struct can_filter *flt, size_t n, int set_filter);

int vt_open(const char *iface, canid_t id, canid_t mask) {
  struct can_filter flt = {.can_id = id, .can_mask = mask};
  return vt_open_impl(iface, &flt, 1, mask != 0);
}

int vt_open_filters(const char *iface, const struct can_filter *filters, size_t n) {
  return vt_open_impl(iface, filters, n, 1);
}

static int vt_open_impl(const char *iface, const struct can_filter *flt, size_t n, int set_filter) {
  if (strlen(iface) >= IFNAMSIZ) {
    fprintf(stderr, "vcan: interface name too long: %s\n", iface);
    return -1;
  }
  unsigned idx = if_nametoindex(iface);
  if (idx == 0) {
    fprintf(stderr, "vcan: interface %s: %s\n", iface, strerror(errno));
    return -1;
  }
  int fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) {
    fprintf(stderr, "vcan: socket(PF_CAN): %s\n", strerror(errno));
    return -1;
  }
  if (set_filter) {
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, n > 0 ? flt : NULL,
                   (socklen_t)(n * sizeof *flt)) != 0) {
      fprintf(stderr, "vcan: CAN_RAW_FILTER: %s\n", strerror(errno));
      close(fd);
      return -1;
    }
  }
  struct sockaddr_can addr;
  memset(&addr, 0, sizeof addr);
  addr.can_family = AF_CAN;
  addr.can_ifindex = (int)idx;
  if (bind(fd, (struct sockaddr *)&addr, sizeof addr) != 0) {
    fprintf(stderr, "vcan: bind %s: %s\n", iface, strerror(errno));
    close(fd);
    return -1;
  }
  return fd;
}

int vt_send(int fd, const struct can_frame *f) {
  uint64_t give_up = vt_now_ns() + 1000000000u;
  for (;;) {
    ssize_t n = write(fd, f, sizeof *f);
    if (n == (ssize_t)sizeof *f)
      return 0;
    if (n < 0 && (errno == ENOBUFS || errno == EAGAIN) && vt_now_ns() < give_up) {
      struct timespec ts = {0, 50000};
      nanosleep(&ts, NULL);
      continue;
    }
    if (n < 0 && errno == EINTR)
      continue;
    fprintf(stderr, "vcan: write: %s\n", n < 0 ? strerror(errno) : "short write");
    return -1;
  }
}

int vt_recv(int fd, struct can_frame *f, int timeout_ms, uint64_t *t_ns) {
  struct pollfd p = {.fd = fd, .events = POLLIN, .revents = 0};
  int r = poll(&p, 1, timeout_ms);
  if (r < 0) {
    if (errno == EINTR)
      return 0;
    fprintf(stderr, "vcan: poll: %s\n", strerror(errno));
    return -1;
  }
  if (r == 0)
    return 0;
  ssize_t n = read(fd, f, sizeof *f);
  if (t_ns != NULL)
    *t_ns = vt_now_ns();
  if (n == (ssize_t)sizeof *f)
    return 1;
  if (n < 0 && errno == EINTR)
    return 0;
  if (n < 0 && errno == ENETDOWN)
    return -2;
  fprintf(stderr, "vcan: read: %s\n", n < 0 ? strerror(errno) : "short frame");
  return -1;
}

uint64_t vt_now_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

void vt_sleep_until(uint64_t t_ns) {
  struct timespec ts = {.tv_sec = (time_t)(t_ns / 1000000000u),
                        .tv_nsec = (long)(t_ns % 1000000000u)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
  }
}

int vt_parse_id(const char *s, long *out) {
  char *end;
  errno = 0;
  long v = strtol(s, &end, 16);
  if (errno != 0 || end == s || *end != '\0' || v < 0 || v > (long)CAN_SFF_MASK)
    return 0;
  *out = v;
  return 1;
}

int vt_parse_long(const char *s, long lo, long hi, long *out) {
  char *end;
  errno = 0;
  long v = strtol(s, &end, 10);
  if (errno != 0 || end == s || *end != '\0' || v < lo || v > hi)
    return 0;
  *out = v;
  return 1;
}

static int cmp_u64(const void *a, const void *b) {
  uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
  return (x > y) - (x < y);
}

void vt_stats(uint64_t *ns, size_t n, struct vt_stats *out) {
  out->median_us = out->p99_us = out->max_us = 0.0;
  if (n == 0)
    return;
  qsort(ns, n, sizeof *ns, cmp_u64);
  size_t p99 = (n * 99 + 99) / 100; /* ceil(0.99 n), 1-based */
  out->median_us = (double)ns[n / 2] / 1e3;
  out->p99_us = (double)ns[p99 - 1] / 1e3;
  out->max_us = (double)ns[n - 1] / 1e3;
}
