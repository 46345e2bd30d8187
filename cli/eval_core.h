/* eval_core.h - the testable core of `sparky-dyn eval`. */
#ifndef SPARKY_CLI_EVAL_CORE_H
#define SPARKY_CLI_EVAL_CORE_H

#include <stddef.h>

#include "output.h"
#include "sparky/sparky.h"
#include "statecols.h"

/** Columns of eval: theta phi torque direction mode + the state columns. */
#define EVAL_NCOLS (5 + CLI_STATE_NCOLS)

/** Solve one state.  Returns 0, or -1 when the evaluation is invalid
 *  (SPARKY_FLAGS_INVALID: singular geometry, ill-posed, bad input or
 *  parameters) with a one-line reason in err. */
int eval_run(const sparky_params *p, const sparky_input *in, sparky_direction dir, sparky_mode mode,
             sparky_state *st, char *err, size_t errlen);

/** The invalid flags of flags by name ("geometry|ill_posed"), the input
 *  flag with the limits it stands for, into buf. */
const char *eval_invalid_text(uint32_t flags, char *buf, size_t len);

/** The column descriptors and the cells of one evaluation. */
void eval_columns(out_col *cols);
void eval_cells(const sparky_input *in, sparky_direction dir, sparky_mode mode,
                const sparky_state *st, out_cell *cells, char *flagbuf, size_t flaglen);

#endif
