/*
 * paramset.h - the parameter set of a command line: --params FILE (or the
 * default set) and --set KEY=VALUE over it, validated.
 *
 * The file and its chain of bases are read by paramfile.h; here the
 * command line's pieces are put together and checked, and a set the
 * library refuses is explained by the key at fault and where it was given:
 * "--set K=V: reason", or "FILE:LINE: key 'K': reason" naming the file of
 * the chain that gave it.  |l_L| may not exceed e_y/2 (the contact point
 * would be off the object), so an l_L made invalid by an e_y given later (a
 * --set, or a file over the one that gave l_L) is reported at that e_y.
 */
#ifndef SPARKY_CLI_PARAMSET_H
#define SPARKY_CLI_PARAMSET_H

#include "cli.h"

/** Load c->params: each --set key at most once (else "--set K=V2: key 'K'
 *  already set by --set K=V1"); the file c->params_path, or the default
 *  one (cli_params_default_path), its name into c->params_used (-v says
 *  it, and each base it is over); none of the files (bases included) one
 *  of c's outputs (cli_check_input); the --set values applied in order;
 *  the whole set validated by sparky_params_validate.  Then, said without
 *  -v since the printed sign is the wrong physics and a parameter file can
 *  bring it in unseen, a one-line note on stderr (not with -q) when
 *  eq6_inertia = -1 is in force.  Returns CLI_OK or CLI_USAGE (message
 *  printed). */
int cli_paramset_load(cli_common *c);

#endif
