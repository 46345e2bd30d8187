/*
 * sweep_writer.h - the columns of a sweep grid and the fast writers (CSV
 * and NumPy .npy) that sweep's hot loop feeds with the blocks of
 * sweep_run_blocks (sweep_core.h).
 *
 * Why a writer of its own: a grid has up to 1e8 points, and the generic
 * out_writer (output.h) costs more per row (cells, flag names, checks per
 * cell) than the library's solve of the point (bench/RESULTS.md gives the
 * time per solve).  sweep_writer
 * decides everything per column once (sweep_columns: what each column reads,
 * by offset), keeps one output buffer for the whole run (no allocation, no
 * name lookup per point), caches the flag names per flag set, and writes in
 * large blocks.
 */
#ifndef SPARKY_CLI_SWEEP_WRITER_H
#define SPARKY_CLI_SWEEP_WRITER_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "sparky/sparky.h"
#include "statecols.h"
#include "sweep_core.h"

/* ------------------------------------------------------------- columns */

/** What one output column reads. */
typedef enum sweep_col_kind {
  SWEEP_COL_AXIS,      /**< the value of axis `arg` */
  SWEEP_COL_SOLVED,    /**< accel_mode's torque (vals[2]); like a real column:
                            empty (NaN in npy) where the state is invalid */
  SWEEP_COL_REAL,      /**< the sparky_real at byte offset `arg` in sparky_state */
  SWEEP_COL_FLAGS,     /**< flag names joined by '|' (text; not in npy) */
  SWEEP_COL_FLAG_BITS, /**< sparky_state.flags as an integer (npy: uint32) */
  SWEEP_COL_FEASIBLE   /**< 1 when no flag is set, else 0 (npy: uint8) */
} sweep_col_kind;

typedef struct sweep_col {
  const char *name;
  const char *unit; /**< "" when dimensionless or text */
  sweep_col_kind kind;
  size_t arg;
  size_t state; /**< the column's index in cli_state_cols (0 for an axis) */
} sweep_col;

/** Upper bound on the number of columns. */
#define SWEEP_MAX_COLS (3 + CLI_STATE_NCOLS)

/** The grid's columns, in output order: the axes, in accel_mode the torque
 *  solved (SWEEP_COL_SOLVED, named "torque"), then either the short set
 *  a F_Lx F_Ly F_Ox F_Oy x_p feasible flag_bits flags, or (all != 0) every
 *  state column of eval (statecols.h) in its order.  npy != 0 leaves out the
 *  text column flags (flag_bits carries the same).  Returns the count. */
size_t sweep_columns(const sweep_spec *s, int all, int npy, sweep_col *cols);

/* -------------------------------------------------------------- writer */

typedef enum sweep_enc { SWEEP_ENC_CSV, SWEEP_ENC_NPY } sweep_enc;

/** Output buffer size (one write per this many bytes). */
#define SWEEP_BUF_BYTES (256u * 1024u)

/** Flag-name cache entries (direct-mapped by flag set). */
#define SWEEP_FLAG_CACHE 64

typedef struct sweep_flag_text {
  uint32_t flags; /**< the flag set, or UINT32_MAX when the entry is empty */
  uint16_t len;
  char text[254]; /**< CSV field (quoted if it had to be) */
} sweep_flag_text;

/** One step of writing a point: a run of columns read alike (internal). */
typedef struct sweep_op {
  uint8_t kind; /**< sweep_col_kind */
  uint8_t n;    /**< columns in the run (axes, reals) */
  uint16_t off; /**< first axis index, or byte offset of the first real */
} sweep_op;

/** npy column lists with a fixed-copy writer (internal). */
typedef enum sweep_layout {
  SWEEP_LAYOUT_GENERIC,
  SWEEP_LAYOUT_SHORT,
  SWEEP_LAYOUT_ALL
} sweep_layout;

typedef struct sweep_writer {
  FILE *f;
  sweep_enc enc;
  const sweep_col *cols;
  size_t ncols;
  sweep_op ops[SWEEP_MAX_COLS]; /**< the columns as runs, decided once */
  size_t nops;
  size_t row_max;             /**< most bytes one point takes */
  size_t rec_bytes;           /**< npy: bytes per record */
  sweep_layout layout;        /**< npy: which writer */
  size_t layout_axes;         /**< npy: axes before the state columns */
  unsigned long long expect;  /**< points announced (npy header) */
  unsigned long long written; /**< points written */
  size_t used;
  int failed;          /**< a short write: the rest is not written */
  uint64_t axis0_bits; /**< CSV: the outer axis value last formatted */
  size_t axis0_len;
  char axis0_text[32];
  sweep_flag_text flag_cache[SWEEP_FLAG_CACHE];
  unsigned char buf[SWEEP_BUF_BYTES];
} sweep_writer;

/** Start writing npoints points of these columns to f: the CSV header row,
 *  or the npy header (shape (npoints,), fields named as the columns: axes
 *  and real columns '<f8', flag_bits '<u4', feasible '|u1'; see
 *  out_npy_header).  cols must outlive the writer.  Returns 0, or -1 with
 *  a message in err (npy: a column name unfit for numpy, or a header too
 *  long). */
int sweep_writer_begin(sweep_writer *w, FILE *f, sweep_enc enc, const sweep_col *cols, size_t ncols,
                       unsigned long long npoints, char *err, size_t errlen);

/** Returned by sweep_writer_point when the stream failed. */
#define SWEEP_WRITE_ERROR (-2)

/** One grid point (vals as sweep_fn's: SWEEP_VALS values when a column is
 *  SWEEP_COL_SOLVED, else the axes).  At a point with no physical solution
 *  (st->flags has a bit of SPARKY_FLAGS_INVALID) the real and solved columns
 *  are empty in CSV and NaN in npy; the axes, flags, flag_bits and feasible
 *  (0) are kept.  Returns 0;
 *  -1 (nothing written) when a real column of a valid point is not finite
 *  (an internal error: the library never gives one); or SWEEP_WRITE_ERROR
 *  when writing the buffer to the stream failed (errno set; nothing more
 *  is written). */
int sweep_writer_point(sweep_writer *w, const double *vals, const sparky_state *st);

/** sweep_writer_point for every point of a block, in order; returns as
 *  sweep_writer_point at the first failure (the points before it are
 *  written). */
int sweep_writer_block(sweep_writer *w, const sweep_block *b);

/** Write what is buffered and flush f.  Returns 0, or -1 when the stream
 *  failed (errno from the failing call), or when fewer points than
 *  announced were written to an npy file (errno EINVAL). */
int sweep_writer_end(sweep_writer *w);

#endif
