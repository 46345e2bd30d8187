/*
 * sweep_core.h - the testable core of `sparky-dyn sweep`: one or two axes
 * (an input theta/phi/torque/accel, or any parameter key except
 * eq6_inertia), the forward dynamics at every grid point (or, for a target
 * acceleration, the inverse dynamics and the evaluation at the torque
 * found), and the grid's fast writers (CSV and NumPy .npy) that sweep's hot
 * loop feeds.
 *
 * Why a writer of its own: a grid has up to 1e8 points, and the library
 * solves one in about 100 ns; the generic out_writer (output.h) costs more
 * than that per row (cells, flag names, checks per cell).  sweep_writer
 * decides everything per column once (sweep_columns: what each column reads,
 * by offset), keeps one output buffer for the whole run (no allocation, no
 * name lookup per point), caches the flag names per flag set, and writes in
 * large blocks.
 */
#ifndef SPARKY_CLI_SWEEP_CORE_H
#define SPARKY_CLI_SWEEP_CORE_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "constraint.h"
#include "parse.h"
#include "sparky/sparky.h"
#include "statecols.h"

typedef struct sweep_spec {
  sparky_params p;
  sparky_input in;
  sparky_direction dir;
  sparky_mode mode;
  cli_range axis[2];
  size_t naxes; /**< 1 or 2 */
  /** 1: inverse dynamics.  At every point the torque that gives the target
   *  acceleration (accel_mps2, or the axis named "accel") is solved
   *  (sparky_linear_inverse) and the state evaluated at it; in.torque_Nm is
   *  not used.  0: forward dynamics at in.torque_Nm (or the torque axis). */
  int accel_mode;
  double accel_mps2; /**< the target acceleration (m/s^2) when no axis is "accel" */
} sweep_spec;

/** Largest grid (points over both axes), as `envelope`. */
#define SWEEP_MAX_POINTS 1e8

/** Check the axis names, the grid size (at most SWEEP_MAX_POINTS), that the
 *  inputs stay in their ranges over the whole grid (theta in (0, pi) and
 *  phi in (-pi/2, pi/2) as cli_angle_check, |torque| and |accel| <=
 *  SPARKY_VALUE_MAX; the fixed inputs too) and that every corner of the grid is a valid parameter
 *  set (validity is convex in every key, so the corners suffice).  An axis
 *  "accel" needs accel_mode; in accel_mode no axis is "torque" (it is the
 *  result) and the direction is not rest (no torque moves a box at rest).
 *  Returns 0 or -1 with a one-line message. */
int sweep_check(const sweep_spec *s, char *err, size_t errlen);

/** Values kept per point: the two axes, then the torque used. */
#define SWEEP_VALS 3

/** Called for every grid point in order (axis 0 outer, axis 1 inner) with
 *  its SWEEP_VALS values (vals[0], vals[1]: the axis values, vals[1] 0 with
 *  one axis; vals[2]: in accel_mode the torque solved for the point, 0 where
 *  the state is invalid, else 0) and the solved state; return 0 to go on. */
typedef int (*sweep_fn)(const double *vals, const sparky_state *st, void *ctx);

/** Points per block of sweep_run_blocks (a block stays in the L1 cache). */
#define SWEEP_BLOCK 64

/** Consecutive grid points, solved: what sweep_run_blocks hands over. */
typedef struct sweep_block {
  size_t n;                    /**< points in the block, 1 .. SWEEP_BLOCK */
  double vals[SWEEP_BLOCK][SWEEP_VALS]; /**< as sweep_fn's vals */
  sparky_state st[SWEEP_BLOCK];
} sweep_block;

/** Called for every block in grid order; return 0 to go on. */
typedef int (*sweep_block_fn)(const sweep_block *b, void *ctx);

/** Evaluate the grid (s must have passed sweep_check) with the library's
 *  pre-validated model: with torque the inner (or only) axis, one
 *  linearisation per row evaluated at each torque, exactly sparky_forward()'s
 *  results; otherwise sparky_model_forward() at each point, sparky_forward()'s
 *  up to rounding (see sparky.h).  In accel_mode: sparky_model_linearize()
 *  (once per row when accel is the inner axis, else at each point),
 *  sparky_linear_inverse() for the torque and sparky_linear_evaluate() at
 *  it (sparky_linear_evaluate_n for a row's block of accelerations), exactly sparky_inverse() and then sparky_forward() (what `eval
 *  --accel` computes); the inverse's invalid flags (ill_posed: the torque
 *  hardly moves the box) are added to the state's.  Returns 0, or the first
 *  non-zero callback value. */
int sweep_run(const sweep_spec *s, sweep_fn fn, void *ctx);

/** sweep_run by blocks of up to SWEEP_BLOCK points in b (the grid's hot
 *  loop: one call per block, not per point).  Returns 0, or the first
 *  non-zero callback value. */
int sweep_run_blocks(const sweep_spec *s, sweep_block *b, sweep_block_fn fn, void *ctx);

/** Add every point of b to the violation tally t (cli_tally_add with the
 *  point's flags, margins and axis values vals[k][0], vals[k][1]): what
 *  sweep reports on stderr, gathered in its hot loop. */
void sweep_tally_block(cli_tally *t, const sweep_block *b);

/** Total number of grid points. */
double sweep_points(const sweep_spec *s);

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
typedef enum sweep_layout { SWEEP_LAYOUT_GENERIC, SWEEP_LAYOUT_SHORT, SWEEP_LAYOUT_ALL } sweep_layout;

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
  int failed; /**< a short write: the rest is not written */
  uint64_t axis0_bits;        /**< CSV: the outer axis value last formatted */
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
