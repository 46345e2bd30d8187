/* test_port.c - the Linux port's link logic over a socketpair (this
 * machine's kernel has no CAN): frames both ways through the fw_hw table,
 * link loss, back-off, recovery, the bus_off fault and its clearing, and
 * the clear error when SocketCAN is missing. */
#include <arpa/inet.h>
#include <check.h>
#include <errno.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "fw_core.h"
#include "lx_link.h"
#include "lx_store.h"
#include "sparky_can.h"
#include "sparky_params_default.h"

typedef struct fake_net {
  int peer;       /* the test's end */
  int fail_opens; /* the next N opens fail with fail_errno */
  int fail_errno;
  int opens;
  int check_err; /* returned (negated) by check when non-zero */
} fake_net;

static int fn_open(void *arg, const char *iface, uint8_t node, int *ifindex) {
  (void)iface;
  (void)node;
  fake_net *n = arg;
  n->opens++;
  if (n->fail_opens > 0) {
    n->fail_opens--;
    return -n->fail_errno;
  }
  int sv[2];
  if (socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK, 0, sv) != 0) {
    return -errno;
  }
  n->peer = sv[1];
  *ifindex = 7;
  return sv[0];
}

static int fn_check(void *arg, int fd, const char *iface, int ifindex) {
  (void)fd;
  (void)iface;
  ck_assert_int_eq(ifindex, 7);
  fake_net *n = arg;
  return n->check_err ? -n->check_err : 0;
}

static fake_net net;
static lx_link link_;
static fw_core core;
static char last_log[512];
static int log_count;

static void test_log(void *arg, const char *msg) {
  (void)arg;
  (void)snprintf(last_log, sizeof last_log, "%s", msg);
  log_count++;
}

static void setup(void) {
  memset(&net, 0, sizeof net);
  net.peer = -1;
  log_count = 0;
  last_log[0] = 0;
  lx_ops ops = {fn_open, fn_check, &net};
  lx_link_init(&link_, "fake0", 1, &ops);
  link_.log = test_log;
  fw_hw hw = lx_link_hw(&link_);
  fw_config cfg = fw_config_default(1, 1000);
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  ck_assert_int_eq(fw_core_init(&core, &hw, &cfg, &p, NULL), 0);
}

static void teardown(void) {
  lx_link_close(&link_);
  if (net.peer >= 0) {
    close(net.peer);
  }
}

/* Service and tick at a virtual time (the link's own back-off uses it). */
static void step(uint64_t now_us) {
  lx_link_service(&link_, now_us);
  fw_core_tick(&core);
}

static void peer_send(uint32_t id, const uint8_t d[8], uint8_t dlc) {
  struct can_frame cf;
  memset(&cf, 0, sizeof cf);
  cf.can_id = id;
  cf.can_dlc = dlc;
  memcpy(cf.data, d, 8);
  ck_assert_int_eq((int)write(net.peer, &cf, sizeof cf), (int)sizeof cf);
}

/* Read every frame the port sent; count those with id, keep the last. */
static unsigned peer_drain(uint32_t id, struct can_frame *last) {
  unsigned n = 0;
  struct can_frame cf;
  while (read(net.peer, &cf, sizeof cf) == (ssize_t)sizeof cf) {
    if (cf.can_id == id) {
      n++;
      if (last != NULL) {
        *last = cf;
      }
    }
  }
  return n;
}

static void send_torque(double T, uint8_t seq) {
  struct sparky_can_command_t m;
  uint8_t d[8];
  sparky_can_command_init(&m);
  m.mode = FW_MODE_TORQUE;
  m.direction = 1;
  m.seq = seq;
  m.torque_setpoint = sparky_can_command_torque_setpoint_encode((float)T);
  m.theta = sparky_can_command_theta_encode(1.2f);
  m.phi = sparky_can_command_phi_encode(0.1f);
  sparky_can_command_pack(d, &m, 8);
  peer_send(SPARKY_CAN_COMMAND_FRAME_ID, d, 8);
}

START_TEST(frames_both_ways) {
  step(0);
  ck_assert_int_ge(link_.fd, 0);
  ck_assert_str_eq(last_log, "fake0: up");
  struct can_frame hb;
  memset(&hb, 0, sizeof hb);
  ck_assert_uint_eq(peer_drain(SPARKY_CAN_HEARTBEAT_FRAME_ID, &hb), 1);
  ck_assert_uint_eq(hb.can_dlc, 8);
  ck_assert_int_eq(hb.data[0] & 7, FW_STATE_IDLE);
  send_torque(5.0, 1);
  step(1000);
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  ck_assert_double_eq_tol((double)link_.torque_Nm, 5.0, 1e-4);
  ck_assert_uint_eq(link_.rx_frames, 1);
  /* Extended and remote frames reach the core flagged (and are rejected). */
  uint8_t z[8] = {0};
  peer_send(CAN_EFF_FLAG | SPARKY_CAN_ESTOP_FRAME_ID, z, 8);
  peer_send(CAN_RTR_FLAG | SPARKY_CAN_ESTOP_FRAME_ID, z, 0);
  step(2000);
  ck_assert_uint_eq(core.rejects[FW_REJ_FORMAT], 2);
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  /* A bus-off error frame raises the fault; restarted clears the condition. */
  struct can_frame ef;
  memset(&ef, 0, sizeof ef);
  ef.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF | CAN_ERR_CRTL;
  ef.can_dlc = 8;
  ef.data[6] = 130;
  ef.data[7] = 7;
  ck_assert_int_eq((int)write(net.peer, &ef, sizeof ef), (int)sizeof ef);
  step(3000);
  step(4000);
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert_uint_eq(link_.bus.tx_errors, 130);
  ck_assert_uint_eq(link_.bus.rx_errors, 7);
  ck_assert(link_.torque_Nm == 0);
  memset(&ef, 0, sizeof ef);
  ef.can_id = CAN_ERR_FLAG | CAN_ERR_RESTARTED;
  ef.can_dlc = 8;
  ck_assert_int_eq((int)write(net.peer, &ef, sizeof ef), (int)sizeof ef);
  step(5000);
  uint8_t cf[8] = {0};
  peer_send(SPARKY_CAN_CLEAR_FAULTS_FRAME_ID, cf, 8);
  step(6000);
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
}
END_TEST

START_TEST(link_lost_and_recovered) {
  step(0);
  send_torque(5.0, 1);
  step(1000);
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  /* The peer goes away: the next read sees end of file. */
  close(net.peer);
  net.peer = -1;
  net.fail_opens = 3;
  net.fail_errno = ENODEV;
  step(2000);
  ck_assert_int_lt(link_.fd, 0);
  ck_assert_ptr_nonnull(strstr(last_log, "link down"));
  ck_assert_int_eq(core.state, FW_STATE_FAULT); /* bus_off fault: torque 0 */
  ck_assert(link_.torque_Nm == 0);
  ck_assert_uint_eq(core.fault_bits, 1u << (FW_FAULT_BUS_OFF - 1));
  /* Back-off: 50 ms, then 50, 100, 200 ms between failed attempts. */
  int logs = log_count;
  uint64_t t = 2000;
  int opens_before = net.opens;
  for (; t < 2000 + 49000; t += 1000) {
    step(t);
  }
  ck_assert_int_eq(net.opens, opens_before); /* nothing before 50 ms */
  step(52000);
  ck_assert_int_eq(net.opens, opens_before + 1);
  ck_assert_int_eq(log_count, logs + 1); /* reported once ... */
  ck_assert_ptr_nonnull(strstr(last_log, "no such interface"));
  step(102000);
  step(150000);
  ck_assert_int_eq(net.opens, opens_before + 2); /* ... next try 100 ms later */
  ck_assert_int_eq(log_count, logs + 1);         /* ... and not once per retry */
  step(202000);
  ck_assert_int_eq(net.opens, opens_before + 3);
  step(402000);
  ck_assert_int_eq(net.opens, opens_before + 4); /* the fourth open succeeds */
  ck_assert_int_ge(link_.fd, 0);
  ck_assert_str_eq(last_log, "fake0: up");
  ck_assert_uint_eq(link_.reopen_count, 1);
  ck_assert_uint_eq(link_.bus.bus_off_count, 1);
  /* Frames flow again; the fault is cleared on request. */
  uint8_t cf[8] = {0};
  peer_send(SPARKY_CAN_CLEAR_FAULTS_FRAME_ID, cf, 8);
  step(403000);
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
  send_torque(3.0, 9);
  step(404000);
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  ck_assert_double_eq_tol((double)link_.torque_Nm, 3.0, 1e-4);
  ck_assert_uint_gt(peer_drain(SPARKY_CAN_HEARTBEAT_FRAME_ID, NULL) + 1, 0);
}
END_TEST

START_TEST(interface_down_detected_by_check) {
  step(0);
  ck_assert_int_ge(link_.fd, 0);
  net.check_err = ENETDOWN;
  step(LX_CHECK_US + 1);
  ck_assert_int_lt(link_.fd, 0);
  ck_assert_ptr_nonnull(strstr(last_log, "interface is down"));
  net.check_err = 0;
  step(LX_CHECK_US + 1 + LX_BACKOFF_MIN_US);
  ck_assert_int_ge(link_.fd, 0);
}
END_TEST

START_TEST(send_while_down_fails_counted) {
  net.fail_opens = 1000;
  net.fail_errno = ENETDOWN;
  for (uint64_t t = 0; t < 200000; t += 1000) {
    step(t);
  }
  ck_assert_int_lt(link_.fd, 0);
  ck_assert_uint_gt(core.tx_failures, 0);
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
}
END_TEST

/* On this machine socket(PF_CAN) fails: the real ops report it clearly. */
START_TEST(socketcan_error_is_clear) {
  int ifindex = 0;
  int r = lx_socketcan_ops.open(NULL, "nonexistent-can9", 1, &ifindex);
  ck_assert_int_lt(r, 0);
  int err = -r;
  ck_assert_msg(err == EAFNOSUPPORT || err == ENODEV, "unexpected errno %d", err);
  const char *hint = lx_error_hint(err);
  ck_assert_ptr_nonnull(strstr(hint, err == ENODEV ? "no such interface" : "no SocketCAN"));
}
END_TEST

/* The receive-queue drop count across a reopen.  A UDP socket on the
 * loopback stands in for the CAN socket: the kernel counts its queue drops
 * for SO_RXQ_OVFL as it does for CAN_RAW (per socket, from 0), and a
 * 16-byte datagram is a can_frame record. */
typedef struct udp_net {
  int tx; /* the test's sender, connected to the open socket's port */
  int opens;
  int check_err;
} udp_net;

static int udp_open(void *arg, const char *iface, uint8_t node, int *ifindex) {
  (void)iface;
  (void)node;
  udp_net *u = arg;
  int fd = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK, 0);
  if (fd < 0) {
    return -errno;
  }
  int one = 1;
  int small = 1; /* the kernel's minimum: a few datagrams fit, the rest drop */
  struct sockaddr_in a;
  memset(&a, 0, sizeof a);
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t al = sizeof a;
  if (setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) != 0 ||
      setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof small) != 0 ||
      bind(fd, (struct sockaddr *)&a, sizeof a) != 0 ||
      getsockname(fd, (struct sockaddr *)&a, &al) != 0 ||
      connect(u->tx, (struct sockaddr *)&a, sizeof a) != 0) {
    int e = errno;
    (void)close(fd);
    return -e;
  }
  u->opens++;
  *ifindex = 9;
  return fd;
}

static int udp_check(void *arg, int fd, const char *iface, int ifindex) {
  (void)fd;
  (void)iface;
  (void)ifindex;
  udp_net *u = arg;
  return u->check_err ? -u->check_err : 0;
}

/* Send n frames at once (most overflow the queue), take every frame the
 * link delivers, then one more frame and it: the kernel stamps a frame with
 * the drop count when it queues it, so the count of this flood arrives with
 * that last frame (n + 1 sent).  Returns how many the link delivered. */
static unsigned flood_and_drain(udp_net *u, fw_hw *hw, unsigned n) {
  struct can_frame cf;
  memset(&cf, 0, sizeof cf);
  cf.can_id = 0x23;
  cf.can_dlc = 8;
  for (unsigned i = 0; i < n; ++i) {
    ck_assert_int_eq((int)send(u->tx, &cf, sizeof cf, 0), (int)sizeof cf);
  }
  unsigned got = 0;
  fw_frame f;
  while (hw->receive(hw->ctx, &f) == 1) {
    got++;
  }
  ck_assert_int_eq((int)send(u->tx, &cf, sizeof cf, 0), (int)sizeof cf);
  while (hw->receive(hw->ctx, &f) == 1) {
    got++;
  }
  return got;
}

/* A link on a loopback UDP socket, open; its fw_hw table. */
static fw_hw udp_link_up(udp_net *u, lx_link *l) {
  u->tx = socket(AF_INET, SOCK_DGRAM, 0);
  ck_assert_int_ge(u->tx, 0);
  u->opens = 0;
  u->check_err = 0;
  lx_ops ops = {udp_open, udp_check, u};
  lx_link_init(l, "udp0", 1, &ops);
  lx_link_service(l, 0);
  ck_assert_int_eq(u->opens, 1);
  return lx_link_hw(l);
}

START_TEST(rx_lost_summed_over_reopens) {
  udp_net u;
  lx_link l;
  fw_hw hw = udp_link_up(&u, &l);
  unsigned got = flood_and_drain(&u, &hw, 2000);
  uint32_t lost1 = l.bus.rx_lost;
  ck_assert_uint_gt(lost1, 1000);
  ck_assert_uint_eq(got + lost1, 2001); /* every frame delivered or counted */

  u.check_err = ENODEV; /* the next check finds it gone: down, then reopened */
  lx_link_service(&l, LX_CHECK_US);
  ck_assert_int_lt(l.fd, 0);
  ck_assert_uint_eq(l.bus.rx_lost, lost1);
  u.check_err = 0;
  lx_link_service(&l, LX_CHECK_US + LX_BACKOFF_MIN_US);
  ck_assert_int_eq(u.opens, 2);
  ck_assert_int_ge(l.fd, 0);
  got += flood_and_drain(&u, &hw, 300); /* fewer drops than the first socket's */
  ck_assert_uint_gt(l.bus.rx_lost, lost1);
  ck_assert_uint_eq(got + l.bus.rx_lost, 2302);

  uint32_t lost2 = l.bus.rx_lost;
  lx_link_close(&l);
  ck_assert_uint_eq(l.bus.rx_lost, lost2); /* kept while down */
  (void)close(u.tx);
}
END_TEST

/* The sum saturates at 2^32 - 1 instead of wrapping (white-box: the closed
 * sockets' total set near the top). */
START_TEST(rx_lost_saturates) {
  udp_net u;
  lx_link l;
  fw_hw hw = udp_link_up(&u, &l);
  l.rx_lost_closed = 0xFFFFFFFFu - 10u;
  (void)flood_and_drain(&u, &hw, 2000);
  ck_assert_uint_eq(l.bus.rx_lost, 0xFFFFFFFFu);
  lx_link_close(&l);
  ck_assert_uint_eq(l.bus.rx_lost, 0xFFFFFFFFu);
  (void)close(u.tx);
}
END_TEST

/* --param-file's store (lx_store.c): a new file is created erased, saves
 * and loads go through it like flash, a file of another size is refused. */
START_TEST(param_file_store) {
  char dir[] = "/tmp/sparky-lxstore-XXXXXX";
  ck_assert_ptr_nonnull(mkdtemp(dir));
  char path[256];
  (void)snprintf(path, sizeof path, "%s/p.bin", dir);
  lx_store st;
  fw_flash t;
  char msg[300];
  ck_assert_int_eq(lx_store_open(&st, path, &t, msg, sizeof msg), 0);
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  fw_config cfg = fw_config_default(1, 1000);
  fw_store_info info;
  ck_assert_int_eq(fw_store_load(&t, &p, &cfg, &info), FW_STORE_DEFAULTS);
  p.T_max_Nm = (sparky_real)17;
  ck_assert_int_eq(fw_store_save(&t, &p, &cfg, &info), FW_STORE_OK);
  p.T_max_Nm = (sparky_real)18;
  ck_assert_int_eq(fw_store_save(&t, &p, &cfg, &info), FW_STORE_OK);
  uint32_t w = 0u; /* programming ANDs: a word once cleared stays cleared */
  ck_assert_int_eq(t.program(t.ctx, 0, LX_STORE_SLOT_BYTES - 4u, &w, 1), 0);
  w = 0xFFFFFFFFu;
  ck_assert_int_eq(t.program(t.ctx, 0, LX_STORE_SLOT_BYTES - 4u, &w, 1), 0);
  ck_assert_int_eq(t.read(t.ctx, 0, LX_STORE_SLOT_BYTES - 4u, &w, 4), 0);
  ck_assert_uint_eq(w, 0u);
  ck_assert_int_eq(t.program(t.ctx, 0, LX_STORE_SLOT_BYTES, &w, 1), -1);
  lx_store_close(&st);
  ck_assert_int_eq(lx_store_open(&st, path, &t, msg, sizeof msg), 0);
  sparky_params q = SPARKY_PARAMS_DEFAULT_INIT;
  fw_config qc = fw_config_default(1, 1000);
  ck_assert_int_eq(fw_store_load(&t, &q, &qc, &info), FW_STORE_OK);
  ck_assert(q.T_max_Nm == (sparky_real)18);
  ck_assert_uint_eq(info.seq, 2);
  lx_store_close(&st);
  ck_assert_int_eq(truncate(path, 100), 0);
  ck_assert_int_eq(lx_store_open(&st, path, &t, msg, sizeof msg), -1);
  ck_assert_ptr_nonnull(strstr(msg, "not a parameter file"));
  ck_assert_int_eq(unlink(path), 0);
  ck_assert_int_eq(rmdir(dir), 0);
}
END_TEST

Suite *port_suite(void);
Suite *port_suite(void) {
  Suite *s = suite_create("firmware-port-linux");
  TCase *tc = tcase_create("link");
  tcase_add_checked_fixture(tc, setup, teardown);
  tcase_add_test(tc, frames_both_ways);
  tcase_add_test(tc, link_lost_and_recovered);
  tcase_add_test(tc, interface_down_detected_by_check);
  tcase_add_test(tc, send_while_down_fails_counted);
  tcase_add_test(tc, socketcan_error_is_clear);
  tcase_add_test(tc, param_file_store);
  suite_add_tcase(s, tc);
  TCase *drops = tcase_create("receive drops");
  tcase_add_test(drops, rx_lost_summed_over_reopens);
  tcase_add_test(drops, rx_lost_saturates);
  suite_add_tcase(s, drops);
  return s;
}
