/* main.c - sparky-dyn: dispatch to the subcommands. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "atomic.h"
#include "cli.h"
#include "completion.h"
#include "ode.h"

static int cmd_completion(int argc, char **argv);

static const cli_subcommand subs[] = {
    {"eval", cmd_eval, "one evaluation: acceleration, internal forces, flags and margins"},
    {"simulate", cmd_simulate, "integrate the motion with SUNDIALS CVODE, with events"},
    {"sweep", cmd_sweep, "vary one or two inputs or parameters over a grid"},
    {"push-pull", cmd_push_pull, "compare push, lift-push and lift-pull over masses or frictions"},
    {"envelope", cmd_envelope, "largest feasible acceleration over a theta x phi grid"},
    {"can", cmd_can, "motor-controller tools on SocketCAN: send, param, monitor, log, decode, ..."},
    {"gains", cmd_gains,
     "LQR gains that balance Sparky: the full model linearised, discrete Riccati"},
    {"plant", cmd_plant, "the full model in real time on a CAN bus: a node's sensors and drive"},
    {"completion", cmd_completion, "print the bash completion script (make install installs it)"},
};

/* `sparky-dyn completion bash`: generated from the tables above and the
 * parsers', so it cannot drift from the options. */
static int cmd_completion(int argc, char **argv) {
  if (argc == 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
    fputs("Usage: " CLI_PROG " completion bash\n"
          "Print the bash completion script of " CLI_PROG ": subcommands, their options, the\n"
          "values of --mode, --direction, --format and --on-violation, the keys of --set\n"
          "and --vary, file names.  make install puts it in\n"
          "PREFIX/share/bash-completion/completions/" CLI_PROG "; to try it:\n"
          "  source <(" CLI_PROG " completion bash)\n",
          stdout);
    return CLI_OK;
  }
  if (argc != 2 || strcmp(argv[1], "bash") != 0) {
    cli_error("completion: give the shell: bash (the only one; see " CLI_PROG
              " completion --help)");
    return CLI_USAGE;
  }
  return cli_completion_bash(stdout, subs, sizeof subs / sizeof subs[0]) == 0 ? CLI_OK
                                                                              : CLI_RUNTIME;
}

static void usage(FILE *f) {
  fputs("Usage: " CLI_PROG " SUBCOMMAND [options]\n"
        "       " CLI_PROG " SUBCOMMAND --help\n"
        "       " CLI_PROG " --version\n\n"
        "Dynamics of the Sparky mobile manipulator pushing or pulling a box (SI units).\n\n"
        "Subcommands:\n",
        f);
  for (size_t i = 0; i < sizeof subs / sizeof subs[0]; ++i) {
    fprintf(f, "  %-10s %s\n", subs[i].name, subs[i].summary);
  }
  fputs("\nExit status: 0 ok, 1 runtime failure, 2 usage error or bad input.\n"
        "See sparky-dyn(1).\n",
        f);
}

/* Every exit path goes through here: data lost on stdout (a full disk, a
 * closed pipe) is a failure, also for --help and --version. */
static int finish(int rc) {
  errno = 0;
  int bad = fflush(stdout) != 0 || ferror(stdout);
  int saved = errno != 0 ? errno : EIO;
  if (fclose(stdout) != 0 && !bad) {
    bad = 1;
    saved = errno != 0 ? errno : EIO;
  }
  if (bad && rc == CLI_OK) {
    cli_error("standard output: write error: %s", strerror(saved));
    rc = CLI_RUNTIME;
  }
  atomic_cleanup_all();
  return rc;
}

/* `sparky-dyn help SUBCOMMAND`: the subcommand's own --help. */
static int help_for(const char *name) {
  for (size_t i = 0; i < sizeof subs / sizeof subs[0]; ++i) {
    if (strcmp(name, subs[i].name) == 0) {
      char prog[] = CLI_PROG, help[] = "--help";
      char *args[] = {prog, help, NULL};
      return subs[i].run(2, args);
    }
  }
  cli_error("help: unknown subcommand '%s' (try " CLI_PROG " --help)", name);
  return CLI_USAGE;
}

int main(int argc, char **argv) {
  atomic_install_signal_cleanup();
  if (argc < 2) {
    usage(stderr);
    return finish(CLI_USAGE);
  }
  const char *cmd = argv[1];
  if (strcmp(cmd, "help") == 0 && argc > 2) {
    return finish(help_for(argv[2]));
  }
  if (strcmp(cmd, "--help") == 0 || strcmp(cmd, "-h") == 0 || strcmp(cmd, "help") == 0) {
    usage(stdout);
    return finish(CLI_OK);
  }
  if (strcmp(cmd, "--version") == 0 || strcmp(cmd, "-V") == 0) {
    printf(CLI_PROG " %s (libsparky %s, %s)\n", SPARKY_VERSION_STRING, SPARKY_VERSION_STRING,
           ode_version());
    return finish(CLI_OK);
  }
  for (size_t i = 0; i < sizeof subs / sizeof subs[0]; ++i) {
    if (strcmp(cmd, subs[i].name) == 0) {
      return finish(subs[i].run(argc - 1, argv + 1));
    }
  }
  cli_error("unknown subcommand '%s' (try " CLI_PROG " --help)", cmd);
  return finish(CLI_USAGE);
}
