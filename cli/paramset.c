/* paramset.c - the parameter set of a command line (see paramset.h). */
#include "paramset.h"

#include <stdio.h>
#include <string.h>

#include "outpaths.h"
#include "paramfile.h"

/* The last --set of key idx, or -1. */
static long set_of_key(const cli_common *c, size_t idx) {
  long found = -1;
  size_t klen = strlen(cli_param_keys[idx]);
  for (size_t i = 0; i < c->nsets; ++i) {
    if (strncmp(c->sets[i], cli_param_keys[idx], klen) == 0 && c->sets[i][klen] == '=')
      found = (long)i;
  }
  return found;
}

static size_t key_index(const char *k) {
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    if (strcmp(cli_param_keys[i], k) == 0)
      return i;
  }
  return CLI_PARAM_COUNT;
}

/* An invalid parameter set: name the key and where it was given (the
 * file of the chain of bases that gave it). */
static void explain_invalid(const cli_common *c, const cli_param_origin *o, sparky_error e) {
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    char reason[512];
    if (cli_param_key_check(&c->params, i, reason, sizeof reason) == 0)
      continue;
    long s = set_of_key(c, i);
    size_t l_L = key_index("l_L"), e_y = key_index("e_y");
    if (s < 0 && i == l_L && set_of_key(c, e_y) >= 0) {
      s = set_of_key(c, e_y); /* l_L from the file, made invalid by --set e_y */
    }
    /* l_L from a base, made invalid by an e_y of a file over it */
    size_t k = s < 0 && i == l_L && o->file_of[e_y] < o->file_of[l_L] ? e_y : i;
    if (s >= 0) {
      cli_error("%s: --set %s: %s", c->sub, c->sets[s], reason);
    } else {
      cli_error("%s: %s:%d: key '%s': %s", c->sub, o->files[o->file_of[k]], o->line_of[k],
                cli_param_keys[k], reason);
    }
    return;
  }
  cli_error("%s: %s%s: invalid parameters: %s", c->sub, c->params_used,
            c->nsets > 0 ? " with --set" : "", sparky_error_name(e));
}

/* Each --set key at most once: a second value would silently win. */
static int check_sets_once(const cli_common *c) {
  for (size_t i = 0; i < c->nsets; ++i) {
    const char *eq = strchr(c->sets[i], '=');
    size_t klen = eq != NULL ? (size_t)(eq - c->sets[i]) : strlen(c->sets[i]);
    for (size_t k = 0; k < i; ++k) {
      if (strncmp(c->sets[k], c->sets[i], klen) == 0 && c->sets[k][klen] == '=' && eq != NULL) {
        cli_error("%s: --set %s: key '%.*s' already set by --set %s", c->sub, c->sets[i], (int)klen,
                  c->sets[i], c->sets[k]);
        return CLI_USAGE;
      }
    }
  }
  return CLI_OK;
}

/* The file and its bases into c->params, its name into c->params_used. */
static int load_file(cli_common *c, cli_param_origin *origin) {
  char err[8192];
  if (c->params_path != NULL) {
    snprintf(c->params_used, sizeof c->params_used, "%s", c->params_path);
  } else if (cli_params_default_path(c->params_used, sizeof c->params_used, err, sizeof err) != 0) {
    cli_error("%s: %s", c->sub, err);
    return CLI_USAGE;
  }
  if (c->verbose) {
    fprintf(stderr, CLI_PROG ": %s: parameters from %s\n", c->sub, c->params_used);
  }
  if (cli_params_load_origin(c->params_used, &c->params, origin, err, sizeof err) != 0) {
    cli_error("%s: %s", c->sub, err);
    return CLI_USAGE;
  }
  for (size_t i = 1; i < origin->nfiles; ++i) {
    if (c->verbose) {
      fprintf(stderr, CLI_PROG ": %s: over the base %s\n", c->sub, origin->files[i]);
    }
    /* a base is an input too: an output must not overwrite it */
    if (cli_check_input(c, "--params' base", origin->files[i]) != CLI_OK) {
      return CLI_USAGE;
    }
  }
  return CLI_OK;
}

/* The parameter file's last check; then the note on eq6_inertia = -1. */
static int params_accepted(const cli_common *c) {
  int rc = cli_check_input(c, "--params", c->params_used);
  if (rc == CLI_OK && !c->quiet && c->params.eq6_inertia < 0.0) {
    fprintf(stderr,
            CLI_PROG
            ": %s: note: eq6_inertia = -1: Eq. 6 as printed in the source (not Newton-Euler; "
            "docs/model.md E5), to reproduce its numbers\n",
            c->sub);
  }
  return rc;
}

int cli_paramset_load(cli_common *c) {
  if (check_sets_once(c) != CLI_OK) {
    return CLI_USAGE;
  }
  static cli_param_origin origin; /* too large for the stack (cli_param_origin) */
  if (load_file(c, &origin) != CLI_OK) {
    return CLI_USAGE;
  }
  char err[8192];
  for (size_t i = 0; i < c->nsets; ++i) {
    if (cli_params_set(&c->params, c->sets[i], err, sizeof err) != 0) {
      cli_error("%s: %s", c->sub, err);
      return CLI_USAGE;
    }
  }
  sparky_error e = sparky_params_validate(&c->params);
  if (e != SPARKY_OK) {
    explain_invalid(c, &origin, e);
    return CLI_USAGE;
  }
  return params_accepted(c);
}
