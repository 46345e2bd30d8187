/*
 * completion.h - `sparky-dyn completion bash`: the bash completion script,
 * generated from the program's own tables so that it cannot drift from
 * them: the subcommands (main.c), each one's options as cli_common_parse
 * would accept them (cli_set_describer), the `can` subcommands and options
 * (cli/can/), the parameter keys (paramfile.h), the modes (sparky.h) and
 * directions.  It completes subcommands, options, the values of --mode,
 * --direction, --format, --on-violation, the keys of --set and --vary (with
 * their '='), and file names for the options that take a file.
 */
#ifndef SPARKY_CLI_COMPLETION_H
#define SPARKY_CLI_COMPLETION_H

#include <stddef.h>
#include <stdio.h>

/** A subcommand of sparky-dyn (main.c's table). */
typedef struct cli_subcommand {
  const char *name;
  int (*run)(int argc, char **argv);
  const char *summary;
} cli_subcommand;

/** Write the bash completion script for the n subcommands subs to f.
 *  "can" is described by its own table (cmd_can_subcommand), "completion"
 *  by its one argument (bash); every other one is run with
 *  cli_set_describer set.
 *  Returns 0, or -1 (message printed) if a table does not fit. */
int cli_completion_bash(FILE *f, const cli_subcommand *subs, size_t n);

#endif
