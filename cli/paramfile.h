/*
 * paramfile.h - parameter files (key = value, '#' comments) and --set.
 *
 * A parameter file must give every key of sparky_params exactly once (keys
 * as in data/sparky.params: m1 m2 M r1 r2 l2 mu3 g e_x e_y l_L mu_w mu_L
 * T_max eq6_inertia), each with one finite number, unless its first
 * key = value line is the directive `base = default` (the default set,
 * cli_params_installed_path: never $SPARKY_DYN_PARAMS, which may name such
 * a file itself) or `base = FILE` (relative to the directory of the file
 * that says it): then the file gives only the keys it overrides, each at
 * most once, over that set.  A base may have its own base, up to
 * CLI_PARAM_MAX_FILES files in a chain; a file met twice is a cycle
 * (error).  Every file is checked as strictly as a whole one, and a
 * message names the file that has the error.  Sections, unknown keys,
 * duplicates, missing values, text where a number belongs, NaN and infinity
 * are errors; the message names the file, the line and the key.  Exactly
 * the documented format is accepted: `key = value`, '#' starts a comment
 * anywhere on a line; ':' as a delimiter and ';' comments (which inih itself
 * would accept) are errors.  A line may hold at most CLI_PARAM_MAX_LINE
 * characters before its comment (comments may be longer), and the file at
 * most CLI_PARAM_MAX_BYTES; a NUL byte is an error.  Parsing is done
 * by libinih (Debian's libinih-dev).
 *
 * BODY KEYS.  J_w, I2 and restitution (sparky/full.h's sparky_body_params:
 * kg m^2, kg m^2, 1) are the full model's own parameters (`simulate --model
 * full`).  They are optional in every file, each at most once per file (a
 * file over its bases wins), and a base directive must precede them as the
 * other keys; absent, the documented defaults apply (a solid disc, a rod,
 * plastic).  data/sparky.params does not give them: the firmware's
 * generator (firmware/params/gen_params.py) takes exactly the keys of
 * sparky_params.  cli_params_load() checks and skips them;
 * cli_params_load_body() reads them; --set accepts them (cli_params_set
 * checks and skips them, cli_params_set_body applies them).
 */
#ifndef SPARKY_CLI_PARAMFILE_H
#define SPARKY_CLI_PARAMFILE_H

#include <stddef.h>

#include "sparky/sparky.h"

/** Number of parameter keys. */
#define CLI_PARAM_COUNT 15

/** Longest line (without its '#' comment) in a parameter file: inih's
 *  fixed buffer (INI_MAX_LINE = 200 in Debian's build) less the newline and
 *  terminator, and one spare. */
#define CLI_PARAM_MAX_LINE 197

/** Largest parameter file, in bytes: 1 MiB.  A real one (data/sparky.params:
 *  one line per key, with comments) is far smaller, and even every key at
 *  the longest line plus long comments stays far below; the limit is there
 *  because a name such as /dev/zero, a FIFO or /dev/stdin may never end.
 *  At most CLI_PARAM_MAX_BYTES + 1 bytes are read before refusing. */
#define CLI_PARAM_MAX_BYTES ((size_t)1 << 20)

/** Most files in one chain of bases (the file given and its bases). */
#define CLI_PARAM_MAX_FILES 8

/** Number of body keys (see BODY KEYS). */
#define CLI_BODY_KEY_COUNT 3

/** Body key names: J_w, I2, restitution (sparky_body_params' order). */
extern const char *const cli_body_keys[CLI_BODY_KEY_COUNT];

/** The body keys given (by a file's chain, then --set), in cli_body_keys'
 *  order: given[k] set when key k was given, value[k] its number (finite:
 *  the reader refuses NaN and infinity; ranges are checked by
 *  sparky_body_params_check), where[k] who gave it ("FILE:LINE" or
 *  "--set KEY=VALUE"), for messages. */
typedef struct cli_body_set {
  int given[CLI_BODY_KEY_COUNT];
  double value[CLI_BODY_KEY_COUNT];
  int file[CLI_BODY_KEY_COUNT]; /**< internal: index in the chain of files */
  int line[CLI_BODY_KEY_COUNT]; /**< the line in that file */
  char where[CLI_BODY_KEY_COUNT][4200];
} cli_body_set;

/** Load path (as cli_params_load, with its bases, as strictly) and write
 *  the body keys it gives into *b (the rest of b cleared).  Returns 0, or
 *  -1 with the message in err. */
int cli_params_load_body(const char *path, cli_body_set *b, char *err, size_t errlen);

/** Apply one "KEY=VALUE" of a body key to *b: 1 applied, 0 not a body key
 *  (b untouched), -1 a malformed assignment or value (message in err). */
int cli_params_set_body(cli_body_set *b, const char *assignment, char *err, size_t errlen);

/** Where each key of a loaded set came from. */
typedef struct cli_param_origin {
  size_t nfiles;                               /**< files read: [0] the one given, then its bases */
  char files[CLI_PARAM_MAX_FILES][4096];       /**< their names (bases as resolved) */
  unsigned long long dev[CLI_PARAM_MAX_FILES]; /**< their identities (stat), for cycles */
  unsigned long long ino[CLI_PARAM_MAX_FILES];
  int file_of[CLI_PARAM_COUNT]; /**< index in files of the file that gave key i */
  int line_of[CLI_PARAM_COUNT]; /**< the line there */
} cli_param_origin;

/** Key names, in struct order. */
extern const char *const cli_param_keys[CLI_PARAM_COUNT];

/** SI unit of a parameter key ("kg", "m", "m/s^2", "N*m", "" for
 *  coefficients and eq6_inertia), or NULL if key is not a parameter. */
const char *cli_param_unit(const char *key);

/** Pointer to the field named key in p, or NULL if key is not a parameter. */
sparky_real *cli_param_field(sparky_params *p, const char *key);

/** Load a file into *p.  On failure writes a one-line message (file, line,
 *  key) into err and returns -1; *p may be partly written then. */
int cli_params_load(const char *path, sparky_params *p, char *err, size_t errlen);

/** As cli_params_load, and lines[i] = the line on which key i was given
 *  (in the file that gave it: see cli_params_load_origin). */
int cli_params_load_lines(const char *path, sparky_params *p, int lines[CLI_PARAM_COUNT], char *err,
                          size_t errlen);

/** As cli_params_load, and *o says which file and line gave each key. */
int cli_params_load_origin(const char *path, sparky_params *p, cli_param_origin *o, char *err,
                           size_t errlen);

/** Check key idx's own range in p: masses, lengths, g, T_max in
 *  [SPARKY_VALUE_MIN, SPARKY_VALUE_MAX]; frictions in [0, SPARKY_VALUE_MAX];
 *  |l_L| <= e_y/2 (and <= 1e6); eq6_inertia -1 or +1.  Returns 0, or -1 with
 *  the reason (value and rule, e.g. "0.0001 is below 1e-3 ...") in reason. */
int cli_param_key_check(const sparky_params *p, size_t idx, char *reason, size_t len);

/** Apply one "KEY=VALUE" override.  A body key is checked (its value a
 *  number) and leaves p as it is (0).  On failure writes a message into
 *  err and returns -1. */
int cli_params_set(sparky_params *p, const char *assignment, char *err, size_t errlen);

/** Find the default parameter file: $SPARKY_DYN_PARAMS if set and not empty;
 *  else, relative to the running executable, ../../data/sparky.params (the
 *  build tree: build/bin/sparky-dyn) and ../share/sparky-dyn/sparky.params
 *  (an installed tree); else SPARKY_DYN_DATADIR/sparky.params (compiled in:
 *  $(PREFIX)/share/sparky-dyn); else, only for a binary still in the build
 *  tree's bin directory (SPARKY_DYN_BUILDBIN), SPARKY_DYN_SRCDATA/sparky.params
 *  (the source tree it was built from; a copy elsewhere never uses it).  Writes the path into out and returns 0, or
 *  writes the places tried into err and returns -1. */
int cli_params_default_path(char *out, size_t outlen, char *err, size_t errlen);

/** cli_params_default_path without $SPARKY_DYN_PARAMS: the default set
 *  installed with the program (what `base = default` names). */
int cli_params_installed_path(char *out, size_t outlen, char *err, size_t errlen);

#endif
