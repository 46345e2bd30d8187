/*
 * atomic.h - output files written whole or not at all.
 *
 * atomic_open creates a temporary file beside the target (same directory,
 * so rename(2) is atomic); atomic_commit flushes, closes and renames it onto
 * the target; atomic_abort removes it.  Temporary files still pending when
 * the process exits or is killed by SIGINT/SIGTERM/SIGHUP/SIGPIPE are
 * removed (atomic_cleanup_all and a signal handler), so a failed run never
 * leaves a partial output behind.
 */
#ifndef SPARKY_CLI_ATOMIC_H
#define SPARKY_CLI_ATOMIC_H

#include <stdio.h>

typedef struct atomic_file {
  FILE *f;             /**< write here */
  char target[4096];   /**< final path */
  char tmp[4096 + 16]; /**< temporary path */
  int slot;            /**< index in the pending list, -1 when none */
} atomic_file;

/** Open a temporary file for target.  Returns 0, or -1 with a message in
 *  err (the target's name and the reason). */
int atomic_open(atomic_file *af, const char *target, char *err, size_t errlen);

/** Flush, close and rename onto the target.  Returns 0, or -1 (message in
 *  err; the temporary file is removed and the target untouched). */
int atomic_commit(atomic_file *af, char *err, size_t errlen);

/** Close and remove the temporary file (no-op if not open). */
void atomic_abort(atomic_file *af);

/** Forget the temporary file without removing it (after the caller renamed
 *  it into place itself). */
void atomic_release(atomic_file *af);

/** Remove every temporary file still pending. */
void atomic_cleanup_all(void);

/** Install the signal handler that removes pending files. */
void atomic_install_signal_cleanup(void);

#endif
