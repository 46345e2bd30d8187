/*
 * full_speed.c - `sparky-dyn simulate` timed in process (bench/full_speed.py).
 *
 * Usage: bench_full_speed OUT REPS simulate [OPTIONS...]
 *
 * Runs the simulate subcommand of the CLI's own code (cmd_simulate, linked
 * from the CLI's core library: the same parsing, integration and CSV
 * formatting as the program) REPS times with the options given, its
 * standard output to /dev/null, and writes one line per run to OUT:
 *
 *     run K CPU_S WALL_S STATUS
 *
 * CPU_S is the thread's CPU time (CLOCK_THREAD_CPUTIME_ID: time spent
 * waiting for a core on this shared machine is left out), WALL_S the
 * monotonic clock's, STATUS the subcommand's exit status.  What the whole
 * process adds (loading, dynamic linking, the parameter file found again
 * each run, which is counted here too) is measured by the driver beside it.
 * Exits 0 when every run's status is 0 or 4 (a jam ends a run normally), 1
 * otherwise, 2 on bad usage.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli.h"

#define MAX_ARGS 64

static double seconds(clockid_t id) {
  struct timespec ts;
  if (clock_gettime(id, &ts) != 0)
    return -1.0;
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* One run of cmd_simulate on a fresh copy of args (getopt_long permutes
 * its argv); its status, the times into *cpu_s and *wall_s. */
static int one_run(int n, char *const *args, double *cpu_s, double *wall_s) {
  char *argv[MAX_ARGS + 1];
  for (int i = 0; i < n; ++i)
    argv[i] = args[i];
  argv[n] = NULL;
  const double c0 = seconds(CLOCK_THREAD_CPUTIME_ID), w0 = seconds(CLOCK_MONOTONIC);
  const int rc = cmd_simulate(n, argv);
  if (fflush(stdout) != 0)
    return -1;
  *cpu_s = seconds(CLOCK_THREAD_CPUTIME_ID) - c0;
  *wall_s = seconds(CLOCK_MONOTONIC) - w0;
  return rc;
}

int main(int argc, char **argv) {
  if (argc < 4 || strcmp(argv[3], "simulate") != 0 || argc - 3 > MAX_ARGS) {
    fputs("Usage: bench_full_speed OUT REPS simulate [OPTIONS...]\n", stderr);
    return 2;
  }
  char *end = NULL;
  const long reps = strtol(argv[2], &end, 10);
  if (end == argv[2] || *end != '\0' || reps < 1 || reps > 1000000) {
    fputs("bench_full_speed: REPS must be an integer in 1..1000000\n", stderr);
    return 2;
  }
  if (freopen("/dev/null", "w", stdout) == NULL) {
    perror("/dev/null");
    return 2;
  }
  FILE *out = fopen(argv[1], "w");
  if (out == NULL) {
    perror(argv[1]);
    return 2;
  }
  int bad = 0;
  for (long k = 0; k < reps; ++k) {
    double cpu = 0.0, wall = 0.0;
    const int rc = one_run(argc - 3, argv + 3, &cpu, &wall);
    if (rc != CLI_OK && rc != CLI_JAM)
      bad = 1;
    if (fprintf(out, "run %ld %.9f %.9f %d\n", k, cpu, wall, rc) < 0)
      bad = 1;
  }
  if (fclose(out) != 0)
    bad = 1;
  return bad;
}
