/* can_sock.c - see can_sock.h. */
#include "can_sock.h"

#include <ctype.h>
#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "../../firmware/core/fw_core.h"
#include "../cli.h"
#include "can_print_gen.h"

double can_now_s(void) {
  struct timespec ts;
  if (clock_gettime(CLOCK_REALTIME, &ts) != 0) {
    /* CLOCK_REALTIME always exists on Linux; keep a usable time anyway. */
    return (double)time(NULL);
  }
  return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

void can_sock_close(int fd) {
  if (close(fd) != 0) {
    cli_error("can: warning: close: %s", strerror(errno));
  }
}

int can_sock_open(const char *iface, int want_errors) {
  int fd = socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    int e = errno;
    if (e == EAFNOSUPPORT || e == EPROTONOSUPPORT) {
      cli_error("can: cannot create a CAN socket: %s (this kernel has no SocketCAN support; "
                "load the can and can_raw modules, or run inside the vcan test VM)",
                strerror(e));
    } else {
      cli_error("can: socket(PF_CAN): %s", strerror(e));
    }
    return -1;
  }
  struct ifreq ifr;
  memset(&ifr, 0, sizeof ifr);
  unsigned idx = if_nametoindex(iface);
  if (idx == 0 || strlen(iface) >= sizeof ifr.ifr_name) {
    cli_error("can: %s: no such interface (for a virtual bus: ip link add dev %s type vcan && "
              "ip link set %s up)",
              iface, iface, iface);
    can_sock_close(fd);
    return -1;
  }
  memcpy(ifr.ifr_name, iface, strlen(iface));
  if (ioctl(fd, SIOCGIFFLAGS, &ifr) == 0 && !(ifr.ifr_flags & IFF_UP)) {
    cli_error("can: %s: interface is down (ip link set %s up)", iface, iface);
    can_sock_close(fd);
    return -1;
  }
  if (want_errors) {
    can_err_mask_t em = CAN_ERR_MASK;
    (void)setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &em, sizeof em);
  }
  struct sockaddr_can addr;
  memset(&addr, 0, sizeof addr);
  addr.can_family = AF_CAN;
  addr.can_ifindex = (int)idx;
  if (bind(fd, (struct sockaddr *)&addr, sizeof addr) != 0) {
    cli_error("can: bind %s: %s", iface, strerror(errno));
    can_sock_close(fd);
    return -1;
  }
  return fd;
}

int can_sock_send(int fd, const can_msg *m) {
  struct can_frame cf;
  memset(&cf, 0, sizeof cf);
  cf.can_id = m->id | (m->ext ? CAN_EFF_FLAG : 0u) | (m->rtr ? CAN_RTR_FLAG : 0u);
  cf.can_dlc = m->dlc > 8 ? 8 : m->dlc;
  memcpy(cf.data, m->data, 8);
  for (int tries = 0; tries < 100; ++tries) {
    ssize_t n = write(fd, &cf, sizeof cf);
    if (n == (ssize_t)sizeof cf) {
      return 0;
    }
    if (n < 0 && errno == ENOBUFS) {
      struct timespec ts = {0, 1000000}; /* TX queue full: wait 1 ms and retry */
      nanosleep(&ts, NULL);
      continue;
    }
    cli_error("can: send: %s", n < 0 ? strerror(errno) : "short write");
    return -1;
  }
  cli_error("can: send: transmit queue full for 100 ms (is anyone acknowledging?)");
  return -1;
}

int can_sock_recv(int fd, can_msg *m, double timeout_s) {
  struct pollfd p = {fd, POLLIN, 0};
  int ms = timeout_s < 0 ? -1 : (int)(timeout_s * 1000.0 + 0.999);
  int r = poll(&p, 1, ms);
  if (r < 0) {
    if (errno == EINTR) {
      return -2;
    }
    cli_error("can: poll: %s", strerror(errno));
    return -1;
  }
  if (r == 0) {
    return 0;
  }
  struct can_frame cf;
  ssize_t n = read(fd, &cf, sizeof cf);
  if (n < 0) {
    if (errno == EINTR) {
      return -2;
    }
    cli_error("can: read: %s", strerror(errno));
    return -1;
  }
  if (n != (ssize_t)sizeof cf) {
    return 0; /* not a classic frame */
  }
  memset(m, 0, sizeof *m);
  m->ext = (cf.can_id & CAN_EFF_FLAG) != 0;
  m->rtr = (cf.can_id & CAN_RTR_FLAG) != 0;
  m->err = (cf.can_id & CAN_ERR_FLAG) != 0;
  m->id = cf.can_id & (m->ext || m->err ? CAN_EFF_MASK : CAN_SFF_MASK);
  m->dlc = cf.can_dlc > 8 ? 8 : cf.can_dlc;
  memcpy(m->data, cf.data, 8);
  m->t_s = can_now_s();
  return 1;
}

void can_format_log(const can_msg *m, const char *iface, char *buf, size_t n) {
  char id[16];
  if (m->err) {
    (void)snprintf(id, sizeof id, "%08X", (unsigned)(m->id | CAN_ERR_FLAG));
  } else if (m->ext) {
    (void)snprintf(id, sizeof id, "%08X", (unsigned)m->id);
  } else {
    (void)snprintf(id, sizeof id, "%03X", (unsigned)m->id);
  }
  char data[24] = "R";
  if (!m->rtr) {
    static const char hex[] = "0123456789ABCDEF";
    size_t n_bytes = m->dlc > 8 ? 8u : (size_t)m->dlc;
    for (size_t i = 0; i < n_bytes; ++i) {
      data[2u * i] = hex[m->data[i] >> 4];
      data[2u * i + 1u] = hex[m->data[i] & 0xFu];
    }
    data[2u * n_bytes] = '\0';
  }
  double sec = 0.0;
  double frac = 0.0;
  long long whole = (long long)m->t_s;
  sec = (double)whole;
  frac = m->t_s - sec;
  long long us = (long long)(frac * 1e6 + 0.5);
  if (us >= 1000000) {
    whole++;
    us -= 1000000;
  }
  (void)snprintf(buf, n, "(%lld.%06lld) %s %s#%s", whole, us, iface, id, data);
}

static int hexval(int c) {
  if (c >= '0' && c <= '9') {
    return c - '0';
  }
  c = tolower(c);
  return c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1;
}

/* "ID#DATA" of the log format. */
/* The identifier's len hexadecimal digits at s into *id: 0, or -1 when
 * len is not 3 (standard) or 8 (extended) or a digit is not hexadecimal. */
static int hex_id(const char *s, size_t len, uint32_t *id) {
  if (len != 3 && len != 8) {
    return -1;
  }
  *id = 0;
  for (size_t i = 0; i < len; ++i) {
    int v = hexval((unsigned char)s[i]);
    if (v < 0) {
      return -1;
    }
    *id = *id << 4 | (uint32_t)v;
  }
  return 0;
}

/* The frame of a -L log line, "ID#DATA" (or "ID#R" with an optional
 * length), into *m: 0, or -1. */
static int parse_frame_token(const char *s, can_msg *m) {
  const char *hash = strchr(s, '#');
  uint32_t id = 0;
  size_t idlen = hash != NULL ? (size_t)(hash - s) : 0;
  if (hash == NULL || hex_id(s, idlen, &id) != 0) {
    return -1;
  }
  memset(m->data, 0, sizeof m->data);
  m->err = idlen == 8 && (id & CAN_ERR_FLAG) != 0;
  m->ext = idlen == 8 && !m->err;
  m->id = id & (idlen == 8 ? CAN_EFF_MASK : CAN_SFF_MASK);
  const char *d = hash + 1;
  if (*d == 'R' || *d == 'r') {
    m->rtr = 1;
    m->dlc = (uint8_t)(isdigit((unsigned char)d[1]) ? d[1] - '0' : 0);
    return 0;
  }
  m->rtr = 0;
  unsigned k = 0;
  while (d[0] != '\0' && !isspace((unsigned char)d[0])) {
    if (d[0] == '.') {
      ++d;
      continue;
    }
    int hi = hexval((unsigned char)d[0]);
    int lo = d[1] != '\0' ? hexval((unsigned char)d[1]) : -1;
    if (hi < 0 || lo < 0 || k >= 8) {
      return -1;
    }
    m->data[k++] = (uint8_t)(hi << 4 | lo);
    d += 2;
  }
  m->dlc = (uint8_t)k;
  return 0;
}

/* The -L log format, "(T) IFACE ID#DATA", from p (at its '('): 0, or -1. */
static int parse_log_format(const char *p, can_msg *m, char ifbuf[64]) {
  char *end = NULL;
  m->t_s = strtod(p + 1, &end);
  if (end == NULL || *end != ')') {
    return -1;
  }
  char tok[64];
  if (sscanf(end + 1, " %63s %63s", ifbuf, tok) != 2 || parse_frame_token(tok, m) != 0) {
    return -1;
  }
  return 0;
}

/* The data bytes "DD DD .." (dlc of them) or "remote request" at q. */
static int parse_default_data(const char *q, unsigned dlc, can_msg *m) {
  q += strspn(q, " \t");
  if (strncmp(q, "remote request", 14) == 0) {
    m->rtr = 1;
    return 0;
  }
  for (unsigned i = 0; i < dlc; ++i) {
    q += strspn(q, " \t");
    int hi = hexval((unsigned char)q[0]);
    int lo = hi < 0 ? -1 : hexval((unsigned char)q[1]);
    if (hi < 0 || lo < 0) {
      return -1;
    }
    m->data[i] = (uint8_t)(hi << 4 | lo);
    q += 2;
  }
  return 0;
}

/* candump's default format, "IFACE ID [N] DD DD ..", from q: 0, or -1. */
static int parse_default_format(const char *q, can_msg *m, char ifbuf[64]) {
  size_t n_if = strcspn(q, " \t");
  if (n_if == 0 || n_if >= 64) {
    return -1;
  }
  memcpy(ifbuf, q, n_if);
  ifbuf[n_if] = '\0';
  q += n_if;
  q += strspn(q, " \t");
  size_t idlen = strcspn(q, " \t");
  uint32_t id = 0;
  if (hex_id(q, idlen, &id) != 0) {
    return -1;
  }
  q += idlen;
  q += strspn(q, " \t");
  if (q[0] != '[' || q[1] < '0' || q[1] > '8' || q[2] != ']') {
    return -1;
  }
  m->ext = idlen == 8;
  m->id = id;
  m->dlc = (uint8_t)(q[1] - '0');
  return parse_default_data(q + 3, m->dlc, m);
}

int can_parse_line(const char *line, can_msg *m, char *iface, size_t iface_n) {
  memset(m, 0, sizeof *m);
  const char *p = line;
  while (isspace((unsigned char)*p)) {
    ++p;
  }
  char ifbuf[64] = "";
  if (*p == '\0' || *p == '#' ||
      (*p == '(' ? parse_log_format(p, m, ifbuf) : parse_default_format(p, m, ifbuf)) != 0) {
    return -1;
  }
  if (iface != NULL && iface_n > 0) {
    (void)snprintf(iface, iface_n, "%s", ifbuf);
  }
  return 0;
}

int can_describe(const can_msg *m, char *buf, size_t n) {
  if (m->err) {
    (void)snprintf(buf, n, "error frame (class 0x%08X)", (unsigned)m->id);
    return 0; /* a bus event, reported as such */
  }
  if (m->ext) {
    (void)snprintf(buf, n, "extended id: not a Sparky frame");
    return 1;
  }
  uint32_t node = m->id >> FW_NODE_SHIFT;
  uint32_t cmd = m->id & FW_CMD_MASK;
  uint32_t dbc_id = node == 0 ? m->id : (0x20u | cmd);
  const char *name = can_print_name(dbc_id);
  if (name == NULL) {
    (void)snprintf(buf, n, "node=%u unknown command id 0x%02X", (unsigned)node, (unsigned)cmd);
    return 1;
  }
  if (m->rtr) {
    (void)snprintf(buf, n, "node=%u %s: remote request (not used by the protocol)", (unsigned)node,
                   name);
    return 1;
  }
  char sig[512];
  int r = can_print_signals(dbc_id, m->data, m->dlc, sig, sizeof sig);
  if (r < 0) {
    (void)snprintf(buf, n, "node=%u %s: wrong length %u (expected 8)", (unsigned)node, name,
                   (unsigned)m->dlc);
    return 1;
  }
  (void)snprintf(buf, n, "node=%u %s%s", (unsigned)node, name, sig);
  return r > 0;
}
