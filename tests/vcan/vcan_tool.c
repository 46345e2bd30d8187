/* vcan_tool.c - the vcan harness's own SocketCAN client, independent of the
 * firmware: a frame echo responder, a round-trip latency probe, and a bulk
 * transfer between two raw sockets that checks for loss.
 *
 *   vcan-tool echo  --iface IF --rx ID --tx ID [--count N]
 *       Answer every classic frame with identifier RX by the same payload
 *       with identifier TX.  Stops after N echoes (0: never) or on SIGTERM.
 *       Prints "echo: ready" once its socket is bound, so a script can wait.
 *   vcan-tool ping  --iface IF --tx ID --rx ID --count N [--period-us P]
 *                   [--timeout-ms T]
 *       Send N frames with identifier TX, one at a time, each carrying its
 *       sequence number, and wait up to T ms (default 200) for the answer
 *       with identifier RX and the same sequence number.  With P > 0 the
 *       sends are paced on an absolute period of P microseconds (1000 = a
 *       1 kHz stream).  Prints one line:
 *         ping: sent=N answered=M lost=K median_us=.. p99_us=.. max_us=..
 *       Exit status 0 only when every frame was answered.
 *   vcan-tool blast --iface IF --id ID --count N [--sender-cpu C]
 *       Fork a receiver on its own raw socket, send N frames from another,
 *       and check that all N arrive, in order, with their payloads intact;
 *       socket queue overflows are read from SO_RXQ_OVFL.  The sender keeps
 *       at most BLAST_WINDOW frames ahead of the receiver (flow control is
 *       the application's on CAN).  Prints
 *         blast: sent=N received=M gaps=G corrupt=C overflow_drops=D seconds=S
 *       Exit status 0 only when M == N and G == C == D == 0.  With
 *       --sender-cpu the sending process is pinned to CPU C.
 *
 * Identifiers are 11-bit, given in hexadecimal (with or without 0x).
 * Exit status: 0 ok, 1 test failure or runtime error, 2 usage error. */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "vcan_common.h"

/* Payload of the probe frames: bytes 0-3 the sequence number (LE), bytes
 * 4-7 a pattern derived from it, so a corrupted or foreign frame shows. */
static void put_probe(uint8_t data[8], uint32_t seq) {
  uint32_t pattern = seq * 2654435761u ^ 0xA5A5A5A5u;
  for (unsigned i = 0; i < 4; i++) {
    data[i] = (uint8_t)(seq >> (8 * i));
    data[4 + i] = (uint8_t)(pattern >> (8 * i));
  }
}

/* Returns 1 when data is a well-formed probe, storing its sequence. */
static int get_probe(const uint8_t data[8], uint32_t *seq) {
  uint32_t s = 0;
  for (unsigned i = 0; i < 4; i++)
    s |= (uint32_t)data[i] << (8 * i);
  uint8_t expect[8];
  put_probe(expect, s);
  if (memcmp(expect, data, 8) != 0)
    return 0;
  *seq = s;
  return 1;
}

static volatile sig_atomic_t g_stop;

/* blast: frames the receiver has taken (shared memory), and how far ahead
 * of it the sender may be (well inside the receiver's 8 MiB socket queue). */
#define BLAST_WINDOW 1000
static volatile long *g_progress;
static void on_signal(int sig) {
  (void)sig;
  g_stop = 1;
}

struct opts {
  const char *iface;
  long rx, tx, id;
  long count;
  long period_us;
  long timeout_ms;
  long cpu;
};

static int parse_opts(int argc, char **argv, struct opts *o) {
  static const struct option longopts[] = {
      {"iface", required_argument, NULL, 'i'},
      {"rx", required_argument, NULL, 'r'},
      {"tx", required_argument, NULL, 't'},
      {"id", required_argument, NULL, 'd'},
      {"count", required_argument, NULL, 'n'},
      {"period-us", required_argument, NULL, 'p'},
      {"timeout-ms", required_argument, NULL, 'T'},
      {"sender-cpu", required_argument, NULL, 'c'},
      {NULL, 0, NULL, 0},
  };
  o->iface = NULL;
  o->rx = o->tx = o->id = -1;
  o->count = 0;
  o->period_us = 0;
  o->timeout_ms = 200;
  o->cpu = -1;
  int c;
  optind = 1;
  while ((c = getopt_long(argc, argv, "", longopts, NULL)) != -1) {
    int ok = 1;
    switch (c) {
    case 'i': o->iface = optarg; break;
    case 'r': ok = vt_parse_id(optarg, &o->rx); break;
    case 't': ok = vt_parse_id(optarg, &o->tx); break;
    case 'd': ok = vt_parse_id(optarg, &o->id); break;
    case 'n': ok = vt_parse_long(optarg, 0, 100000000L, &o->count); break;
    case 'p': ok = vt_parse_long(optarg, 0, 10000000L, &o->period_us); break;
    case 'T': ok = vt_parse_long(optarg, 1, 600000L, &o->timeout_ms); break;
    case 'c': ok = vt_parse_long(optarg, 0, 1023, &o->cpu); break;
    default: return 0;
    }
    if (!ok) {
      fprintf(stderr, "vcan-tool: bad value '%s'\n", optarg);
      return 0;
    }
  }
  if (optind != argc) {
    fprintf(stderr, "vcan-tool: unexpected argument '%s'\n", argv[optind]);
    return 0;
  }
  if (o->iface == NULL) {
    fprintf(stderr, "vcan-tool: --iface is required\n");
    return 0;
  }
  return 1;
}

static int cmd_echo(const struct opts *o) {
  if (o->rx < 0 || o->tx < 0) {
    fprintf(stderr, "vcan-tool echo: --rx and --tx are required\n");
    return 2;
  }
  int fd = vt_open(o->iface, (canid_t)o->rx, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG);
  if (fd < 0)
    return 1;
  printf("echo: ready\n");
  fflush(stdout);
  long echoed = 0;
  while (!g_stop && (o->count == 0 || echoed < o->count)) {
    struct can_frame f;
    int r = vt_recv(fd, &f, 500, NULL);
    if (r < 0) {
      close(fd);
      return 1;
    }
    if (r == 0)
      continue;
    f.can_id = (canid_t)o->tx;
    if (vt_send(fd, &f) != 0) {
      close(fd);
      return 1;
    }
    echoed++;
  }
  printf("echo: echoed=%ld\n", echoed);
  close(fd);
  return 0;
}

static int cmd_ping(const struct opts *o) {
  if (o->rx < 0 || o->tx < 0 || o->count <= 0) {
    fprintf(stderr, "vcan-tool ping: --rx, --tx and --count > 0 are required\n");
    return 2;
  }
  int fd = vt_open(o->iface, (canid_t)o->rx, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG);
  if (fd < 0)
    return 1;
  uint64_t *rtt = calloc((size_t)o->count, sizeof *rtt);
  if (rtt == NULL) {
    fprintf(stderr, "vcan-tool ping: out of memory\n");
    close(fd);
    return 1;
  }
  size_t answered = 0;
  uint64_t next = vt_now_ns();
  int err = 0;
  for (long i = 0; i < o->count && !err; i++) {
    if (o->period_us > 0) {
      vt_sleep_until(next);
      next += (uint64_t)o->period_us * 1000u;
    }
    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = (canid_t)o->tx;
    f.len = 8;
    put_probe(f.data, (uint32_t)i);
    uint64_t t0 = vt_now_ns();
    if (vt_send(fd, &f) != 0) {
      err = 1;
      break;
    }
    uint64_t deadline = t0 + (uint64_t)o->timeout_ms * 1000000u;
    for (;;) {
      uint64_t now = vt_now_ns();
      if (now >= deadline)
        break; /* lost */
      int wait_ms = (int)((deadline - now + 999999u) / 1000000u);
      struct can_frame r;
      uint64_t t_rx = 0;
      int got = vt_recv(fd, &r, wait_ms, &t_rx);
      if (got < 0) {
        err = 1;
        break;
      }
      if (got == 0)
        continue;
      uint32_t seq;
      if (r.len == 8 && get_probe(r.data, &seq) && seq == (uint32_t)i) {
        rtt[answered++] = t_rx - t0;
        break;
      }
      /* A late answer to an earlier probe, or foreign traffic: ignore. */
    }
  }
  long lost = o->count - (long)answered;
  struct vt_stats st;
  vt_stats(rtt, answered, &st);
  printf("ping: sent=%ld answered=%zu lost=%ld median_us=%.1f p99_us=%.1f max_us=%.1f\n", o->count,
         answered, lost, st.median_us, st.p99_us, st.max_us);
  free(rtt);
  close(fd);
  return (err || lost != 0) ? 1 : 0;
}

/* Receiver half of blast: runs in the child, reports through its exit
 * status and one printed line. */
static int blast_receiver(const struct opts *o, int ready_fd) {
  int fd = vt_open(o->iface, (canid_t)o->id, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG);
  if (fd < 0)
    return 1;
  int bufsize = 8 * 1024 * 1024;
  if (setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &bufsize, sizeof bufsize) != 0 &&
      setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &bufsize, sizeof bufsize) != 0) {
    fprintf(stderr, "vcan-tool blast: SO_RCVBUF: %s\n", strerror(errno));
    close(fd);
    return 1;
  }
  int one = 1;
  if (setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) != 0) {
    fprintf(stderr, "vcan-tool blast: SO_RXQ_OVFL: %s\n", strerror(errno));
    close(fd);
    return 1;
  }
  if (write(ready_fd, "R", 1) != 1) {
    fprintf(stderr, "vcan-tool blast: ready pipe: %s\n", strerror(errno));
    close(fd);
    return 1;
  }
  close(ready_fd);
  long received = 0, gaps = 0, corrupt = 0;
  uint32_t expect = 0, drops = 0;
  while (received < o->count) {
    struct pollfd p = {.fd = fd, .events = POLLIN, .revents = 0};
    int pr = poll(&p, 1, 2000);
    if (pr < 0 && errno == EINTR)
      continue;
    if (pr < 0) {
      fprintf(stderr, "vcan-tool blast: poll: %s\n", strerror(errno));
      break;
    }
    if (pr == 0)
      break; /* idle 2 s: the sender is done, the rest is lost */
    struct can_frame f;
    char ctrl[CMSG_SPACE(sizeof(uint32_t))];
    struct iovec iov = {.iov_base = &f, .iov_len = sizeof f};
    struct msghdr msg;
    memset(&msg, 0, sizeof msg);
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = ctrl;
    msg.msg_controllen = sizeof ctrl;
    ssize_t n = recvmsg(fd, &msg, 0);
    if (n < 0 && errno == EINTR)
      continue;
    if (n != (ssize_t)sizeof f) {
      fprintf(stderr, "vcan-tool blast: recvmsg: %s\n", n < 0 ? strerror(errno) : "short frame");
      break;
    }
    for (struct cmsghdr *c = CMSG_FIRSTHDR(&msg); c != NULL; c = CMSG_NXTHDR(&msg, c))
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL)
        memcpy(&drops, CMSG_DATA(c), sizeof drops);
    uint32_t seq;
    if (f.len != 8 || !get_probe(f.data, &seq)) {
      corrupt++;
      continue;
    }
    if (seq != expect)
      gaps++;
    expect = seq + 1;
    received++;
    *g_progress = received;
  }
  close(fd);
  printf("blast: received=%ld gaps=%ld corrupt=%ld overflow_drops=%u\n", received, gaps, corrupt,
         drops);
  fflush(stdout);
  return (received == o->count && gaps == 0 && corrupt == 0 && drops == 0) ? 0 : 1;
}

static int cmd_blast(const struct opts *o) {
  if (o->id < 0 || o->count <= 0) {
    fprintf(stderr, "vcan-tool blast: --id and --count > 0 are required\n");
    return 2;
  }
  /* The receiver's progress, shared with the sender: the sender stays at
     * most BLAST_WINDOW frames ahead, so a receiver that is not scheduled for
     * a while (an emulator on a busy machine) does not overflow its socket
     * queue.  Flow control is the application's on CAN; what is tested is
     * that every frame the stack accepted arrives, in order, intact. */
  volatile long *progress =
      mmap(NULL, sizeof(long), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (progress == MAP_FAILED) {
    fprintf(stderr, "vcan-tool blast: mmap: %s\n", strerror(errno));
    return 1;
  }
  *progress = 0;
  g_progress = progress;
  int pipefd[2];
  if (pipe(pipefd) != 0) {
    fprintf(stderr, "vcan-tool blast: pipe: %s\n", strerror(errno));
    return 1;
  }
  fflush(stdout);
  pid_t pid = fork();
  if (pid < 0) {
    fprintf(stderr, "vcan-tool blast: fork: %s\n", strerror(errno));
    return 1;
  }
  if (pid == 0) {
    close(pipefd[0]);
    _exit(blast_receiver(o, pipefd[1]));
  }
  close(pipefd[1]);
  char ready;
  ssize_t rn = read(pipefd[0], &ready, 1);
  close(pipefd[0]);
  int status = 0;
  if (rn != 1) {
    fprintf(stderr, "vcan-tool blast: the receiver did not start\n");
    (void)waitpid(pid, &status, 0);
    return 1;
  }
  /* The sender stays on one CPU: vcan hands each frame to the backlog of
     * the CPU that sends it, so a sender that migrates can have frames
     * delivered out of order, which is the scheduler's doing, not the bus's. */
  if (o->cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET((size_t)o->cpu, &set);
    if (sched_setaffinity(0, sizeof set, &set) != 0) {
      fprintf(stderr, "vcan-tool blast: sched_setaffinity(%ld): %s\n", o->cpu, strerror(errno));
      return 1;
    }
  }
  /* The sender's socket receives nothing: an empty filter list. */
  int fd = vt_open(o->iface, 0, 0);
  int err = fd < 0;
  if (!err && setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, NULL, 0) != 0) {
    fprintf(stderr, "vcan-tool blast: CAN_RAW_FILTER: %s\n", strerror(errno));
    err = 1;
  }
  uint64_t t0 = vt_now_ns();
  long sent = 0;
  long waits = 0;
  for (long i = 0; i < o->count && !err; i++) {
    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = (canid_t)o->id;
    f.len = 8;
    put_probe(f.data, (uint32_t)i);
    for (int spins = 0; i - *progress >= BLAST_WINDOW; spins++) {
      if (spins == 0)
        waits++;
      struct timespec ts = {0, 100000};
      nanosleep(&ts, NULL);
      if (waitpid(pid, &status, WNOHANG) == pid) {
        fprintf(stderr, "vcan-tool blast: the receiver stopped after %ld frames\n", *progress);
        err = 1;
        break;
      }
    }
    if (err)
      break;
    if (vt_send(fd, &f) != 0)
      err = 1;
    else
      sent++;
  }
  if (fd >= 0)
    close(fd);
  if (!err && waitpid(pid, &status, 0) != pid) {
    fprintf(stderr, "vcan-tool blast: waitpid: %s\n", strerror(errno));
    return 1;
  }
  double secs = (double)(vt_now_ns() - t0) / 1e9;
  printf("blast: sent=%ld seconds=%.2f window=%d sender_waits=%ld\n", sent, secs, BLAST_WINDOW,
         waits);
  if (err || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    return 1;
  return 0;
}

static void usage(void) {
  fprintf(stderr, "usage: vcan-tool echo  --iface IF --rx ID --tx ID [--count N]\n"
                  "       vcan-tool ping  --iface IF --tx ID --rx ID --count N [--period-us P] "
                  "[--timeout-ms T]\n"
                  "       vcan-tool blast --iface IF --id ID --count N [--sender-cpu C]\n");
}

int main(int argc, char **argv) {
  if (argc < 2) {
    usage();
    return 2;
  }
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  if (sigaction(SIGTERM, &sa, NULL) != 0 || sigaction(SIGINT, &sa, NULL) != 0) {
    perror("vcan-tool: sigaction");
    return 1;
  }
  struct opts o;
  if (!parse_opts(argc - 1, argv + 1, &o)) {
    usage();
    return 2;
  }
  if (strcmp(argv[1], "echo") == 0)
    return cmd_echo(&o);
  if (strcmp(argv[1], "ping") == 0)
    return cmd_ping(&o);
  if (strcmp(argv[1], "blast") == 0)
    return cmd_blast(&o);
  fprintf(stderr, "vcan-tool: unknown command '%s'\n", argv[1]);
  usage();
  return 2;
}
