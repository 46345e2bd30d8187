/* cmd_plant.c - `sparky-dyn plant`: the full model of robot and box in real
 * time on a CAN bus, standing in for the board a motor-controller node
 * drives (plant.h; sparky-dyn(1)). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "parse.h"
#include "plant.h"
#include "sim.h"
#include "sim_closed.h"
#include "sim_full.h"

enum {
  O_IFACE = 1,
  O_NODE,
  O_RATE,
  O_DURATION,
  O_DT_OUT,
  O_BOX_GAP,
  O_TIMEOUT,
  O_RTOL,
  O_ATOL,
  O_HOLD,
  O_FALL,
  O_LOCKSTEP,
  O_LOCKSTEP_TIMEOUT,
  O_DROP,
  O_JITTER,
  O_SEED
};

static const cli_extra_opt extras[] = {{"iface", 1, O_IFACE, 0},
                                       {"node", 1, O_NODE, 0},
                                       {"rate", 1, O_RATE, 0},
                                       {"duration", 1, O_DURATION, 0},
                                       {"dt-out", 1, O_DT_OUT, 0},
                                       {"box-gap", 1, O_BOX_GAP, 0},
                                       {"timeout", 1, O_TIMEOUT, 0},
                                       {"rtol", 1, O_RTOL, 0},
                                       {"atol", 1, O_ATOL, 0},
                                       {"hold", 1, O_HOLD, 0},
                                       {"fall-pitch", 1, O_FALL, 0},
                                       {"lockstep", 0, O_LOCKSTEP, 0},
                                       {"lockstep-timeout", 1, O_LOCKSTEP_TIMEOUT, 0},
                                       {"drop-sensors", 1, O_DROP, 0},
                                       {"sensor-jitter", 1, O_JITTER, 0},
                                       {"seed", 1, O_SEED, 0},
                                       {NULL, 0, 0, 0}};

/* Defaults: a run of 10 s, rows every 10 ms, the box out of reach. */
#define PLANT_DEFAULT_DURATION_S 10.0
#define PLANT_DEFAULT_DT_OUT_S 0.01
#define PLANT_DEFAULT_BOX_GAP_M 100.0
#define PLANT_MAX_DURATION_S 86400.0
#define PLANT_MAX_BOX_GAP_M 1000.0

static void usage(FILE *f) {
  fputs("Usage: " CLI_PROG " plant --iface IF --node N [--lockstep] [options]\n"
        "The board of a Sparky motor-controller node on SocketCAN: the full model of\n"
        "robot and box (simulate --model full) in real time at the node's tick rate.\n"
        "Each tick (an absolute deadline on CLOCK_MONOTONIC) it sends the sensor\n"
        "frames a board would (SensorImu: pitch, pitch rate, the sample time;\n"
        "SensorWheel: wheel travel and velocity) and holds the torque of the node's\n"
        "newest DriveTorque over the tick (a zero-order hold; through up to 3 ticks\n"
        "without a new one, then the drive's command is lost: 0 N*m, counted).  The\n"
        "node sends DriveTorque with sensors_required = 1 or in velocity mode.  The\n"
        "robot starts at rest, the box --box-gap ahead of the hand.  The rows are\n"
        "simulate --model full's (CSV on stdout or -o; --plot).\n"
        "\n"
        "  --iface IF           the CAN interface (e.g. vcan0)\n"
        "  --node N             the node (1 .. 63)\n"
        "  --rate HZ            the tick rate (1 .. 10000; default: the node's tick_hz,\n"
        "                       asked with ParamGet)\n"
        "  --timeout S          wait this long for the node's answer (default 1)\n"
        "  --duration S         real (and simulated) time to run (default 10; at most\n"
        "                       86400)\n"
        "  --dt-out S           row spacing (default 0.01)\n"
        "  --box-gap M          the box this far ahead of the hand (0 .. 1000 m,\n"
        "                       default 100: out of reach)\n"
        "  --hold S             hold the robot on a stand (the samples of its pose\n"
        "                       each tick) until the node goes active, at most S s\n"
        "                       (exit 1 after); released in the next tick\n"
        "  --fall-pitch RAD     a pitch beyond this is a fall: the run ends there\n"
        "                       (0.01 .. 1.5, default 1, as simulate's); with the arm\n"
        "                       in the source's pose the hand reaches the floor first\n"
        "                       when the robot falls forward: the full model ends\n"
        "                       there (exit 4)\n"
        "  --rtol R, --atol A   CVODE tolerances (simulate's defaults and limits)\n"
        "  --lockstep           the bench's sync producer instead of real time: each tick\n"
        "                       sends the sensor frames, then Sync (broadcast id 0x001:\n"
        "                       TickCount, PeriodUs), waits for the node's DriveTorque\n"
        "                       (sparky-fw --tick sync ticks once per Sync), applies it,\n"
        "                       integrates one period: simulated time runs as fast as the\n"
        "                       bus allows and a stall of any process stops the bench\n"
        "                       (--duration is simulated time; the summary gives the\n"
        "                       ratio to wall time)\n"
        "  --lockstep-timeout S wall time to wait for a tick's DriveTorque (0.001 .. 60,\n"
        "                       default 1): a miss is counted (drive_timeouts) and said\n"
        "                       once, the last torque held; 4 in a row end the run (exit 1)\n"
        "  --drop-sensors P     with --lockstep: drop each sensor frame with probability P\n"
        "                       (0 .. 0.5, default 0), seeded by --seed\n"
        "  --sensor-jitter S    with --lockstep: deliver each sample 0 .. S s late in\n"
        "                       simulated time, uniformly (0 .. 8 ticks)\n"
        "  --seed N             the draws' seed (default 1)\n"
        "\n"
        "--phi is the initial pitch (default 0 here: upright), --theta the arm's angle\n"
        "as in simulate --model full; --torque is the node's to give.  Unless -q,\n"
        "stderr notes each change of the node's state (from DriveTorque.State) and\n"
        "ends with a summary line of NAME=value counts: ticks, late (reached over half\n"
        "a period after the deadline), missed (no frames sent: catching up, within\n"
        "half a period of the last sent), max_late_ms, work_mean_ms and work_max_ms\n"
        "(the integration between ticks), max_gap_ms (the longest between two ticks'\n"
        "samples sent), frames_out, drive_in, rejects (by class), held, lost,\n"
        "DriveTorques by node state and non-zero among them, the applied torques'\n"
        "sample age in ticks.\n"
        "Exit status: 0 the run reached --duration, 1 the robot fell (said on stderr,\n"
        "also with -q; the rows up to the fall are written) or the bus failed, 2 usage\n"
        "error, 4 the motion jammed (as simulate).\n\n",
        f);
  cli_print_common_help(f, CLI_OPT_INPUT | CLI_OPT_PLOT);
}

typedef struct plant_opts {
  const char *iface;
  long node;
  double rate_Hz, timeout_s, box_gap_m;
  double hold_s;   /**< --hold: at most this long (0: no hold) */
  double fall_rad; /**< --fall-pitch */
  int lockstep, drop_given, jitter_given;
  double lockstep_timeout_s, drop_p, jitter_s;
  long seed;
  sim_config cfg;
} plant_opts;

/* A number option within [lo, hi]; CLI_OK or CLI_USAGE (said). */
static int bounded(const char *opt, const char *arg, double lo, double hi, const char *unit,
                   double *out) {
  if (cli_number_option("plant", opt, arg, out) != CLI_OK)
    return CLI_USAGE;
  if (!(*out >= lo && *out <= hi)) {
    cli_error("plant: --%s: '%s' is outside %g .. %g%s", opt, arg, lo, hi, unit);
    return CLI_USAGE;
  }
  return CLI_OK;
}

static int on_opt(int code, const char *arg, void *ctx) {
  plant_opts *o = ctx;
  switch (code) {
  case O_IFACE:
    if (arg[0] == '\0' || strlen(arg) >= 16) {
      cli_error("plant: --iface: '%s' is not an interface name (1 to 15 characters)", arg);
      return CLI_USAGE;
    }
    o->iface = arg;
    return CLI_OK;
  case O_NODE:
    if (cli_parse_whole(arg, 1, 63, &o->node) != 0) {
      cli_error("plant: --node: '%s' is not a node id in 1 .. 63", arg);
      return CLI_USAGE;
    }
    return CLI_OK;
  case O_RATE: return bounded("rate", arg, 1.0, 10000.0, " Hz", &o->rate_Hz);
  case O_TIMEOUT: return bounded("timeout", arg, 0.001, 60.0, " s", &o->timeout_s);
  case O_DURATION:
    return bounded("duration", arg, 1e-3, PLANT_MAX_DURATION_S, " s", &o->cfg.duration_s);
  case O_DT_OUT: return bounded("dt-out", arg, 1e-6, PLANT_MAX_DURATION_S, " s", &o->cfg.dt_out_s);
  case O_BOX_GAP: return bounded("box-gap", arg, 0.0, PLANT_MAX_BOX_GAP_M, " m", &o->box_gap_m);
  case O_FALL: return bounded("fall-pitch", arg, 0.01, 1.5, " rad", &o->fall_rad);
  case O_HOLD: return bounded("hold", arg, 0.001, 3600.0, " s", &o->hold_s);
  case O_LOCKSTEP: o->lockstep = 1; return CLI_OK;
  case O_LOCKSTEP_TIMEOUT:
    return bounded("lockstep-timeout", arg, 0.001, 60.0, " s", &o->lockstep_timeout_s);
  case O_DROP: o->drop_given = 1; return bounded("drop-sensors", arg, 0.0, 0.5, "", &o->drop_p);
  case O_JITTER:
    o->jitter_given = 1;
    return bounded("sensor-jitter", arg, 0.0, 1.0, " s", &o->jitter_s);
  case O_SEED:
    if (cli_parse_whole(arg, 0, 2147483647L, &o->seed) != 0) {
      cli_error("plant: --seed: '%s' is not a whole number in 0 .. 2147483647", arg);
      return CLI_USAGE;
    }
    return CLI_OK;
  case O_RTOL: return cli_number_option("plant", "rtol", arg, &o->cfg.rtol);
  default: /* O_ATOL */ return cli_number_option("plant", "atol", arg, &o->cfg.atol);
  }
}

/* What the command line must hold beyond each option's own check. */
static int check_options(const plant_opts *o, const cli_common *c) {
  if (o->iface == NULL || o->node == 0) {
    cli_error("plant: --iface and --node are required (see " CLI_PROG " plant --help)");
    return CLI_USAGE;
  }
  if (!o->lockstep && (o->drop_given || o->jitter_given || o->lockstep_timeout_s > 0.0)) {
    cli_error("plant: --drop-sensors, --sensor-jitter and --lockstep-timeout need --lockstep");
    return CLI_USAGE;
  }
  if (c->torque_given) {
    cli_error("plant: --torque: the torque is the node's (DriveTorque), not an option");
    return CLI_USAGE;
  }
  return CLI_OK;
}

/* --sensor-jitter in whole ticks of rate_Hz (at most PLANT_JITTER_MAX_TICKS):
 * 1, or 0 after saying why not. */
static int jitter_fits(const plant_opts *o, double rate_Hz, int *ticks) {
  const double n = o->jitter_s * rate_Hz;
  if (fabs(n - round(n)) > 1e-6 || round(n) > PLANT_JITTER_MAX_TICKS) {
    cli_error("plant: --sensor-jitter: %g s is not a whole number of ticks at %g Hz, at most %d",
              o->jitter_s, rate_Hz, PLANT_JITTER_MAX_TICKS);
    return 0;
  }
  *ticks = (int)round(n);
  return 1;
}

/* The run's summary and its fall, on stderr. */
static void report(const plant_bus *b, const cli_common *c, double duration_s) {
  if (b->fell)
    cli_error("plant: event fall: the robot fell at t = %.4f s (pitch %.4g rad); the run ends "
              "there (of --duration %g s)",
              b->fell_t_s, b->fell_pitch_rad, duration_s);
  if (!c->quiet)
    plant_bus_summary(b, stderr);
}

int cmd_plant(int argc, char **argv) {
  plant_opts o;
  memset(&o, 0, sizeof o);
  sim_config_defaults(&o.cfg);
  o.cfg.duration_s = PLANT_DEFAULT_DURATION_S;
  o.cfg.dt_out_s = PLANT_DEFAULT_DT_OUT_S;
  o.timeout_s = 1.0;
  o.box_gap_m = PLANT_DEFAULT_BOX_GAP_M;
  o.fall_rad = SIM_CLOSED_FALL_RAD;
  o.seed = 1;
  cli_common c;
  memset(&c, 0, sizeof c);
  int rc = cli_common_parse(argc, argv, CLI_OPT_INPUT | CLI_OPT_PLOT, extras, on_opt, &o, &c);
  if (rc != CLI_OK)
    return rc;
  if (c.help) {
    usage(stdout);
    return CLI_OK;
  }
  rc = check_options(&o, &c);
  if (rc != CLI_OK)
    return rc;
  o.cfg.p = c.params;
  o.cfg.mode = SPARKY_MODE_PUSH;
  o.cfg.source = SIM_CONST;
  o.cfg.u = c.in;
  o.cfg.u.torque_Nm = 0;
  o.cfg.u.phi_rad = c.phi_given ? c.in.phi_rad : 0; /* balanced: upright */
  sim_full_opts full;
  memset(&full, 0, sizeof full);
  full.full = 1;
  int jitter_ticks = 0;
  if (o.lockstep && o.rate_Hz > 0.0 && !jitter_fits(&o, o.rate_Hz, &jitter_ticks))
    return CLI_USAGE; /* before any socket when the rate is given */
  plant_bus b;
  if (plant_bus_open(&b, o.iface, o.node, o.rate_Hz, o.timeout_s, c.quiet) != 0)
    return CLI_RUNTIME;
  b.r1_m = (double)c.params.r1_m;
  b.hold_s = o.hold_s;
  b.fall_rad = o.fall_rad;
  b.lockstep = o.lockstep;
  b.lockstep_timeout_s = o.lockstep_timeout_s > 0.0 ? o.lockstep_timeout_s : 1.0;
  b.drop_p = o.drop_p;
  b.rng = 0x9e3779b97f4a7c15ull ^ (uint64_t)(o.seed + 1);
  b.jitter_ticks = jitter_ticks;
  if (o.lockstep && !jitter_fits(&o, b.rate_Hz, &b.jitter_ticks)) {
    plant_bus_close(&b);
    return CLI_USAGE;
  }
  const sim_full_sampler smp = {b.rate_Hz, o.box_gap_m, plant_bus_sample, &b};
  int stopped = 0;
  rc = sim_full_command_sampled(&c, &o.cfg, &full, &smp, &stopped);
  if (b.started)
    report(&b, &c, o.cfg.duration_s);
  plant_bus_close(&b);
  return rc;
}
