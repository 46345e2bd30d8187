/*
 * atomic.h - output files written whole or not at all.
 *
 * atomic_open resolves the target first:
 *   - a symbolic link is followed (to its final target, also when that does
 *     not exist yet): the target is replaced, the link is kept;
 *   - a regular file or a new name: a temporary file is created beside the
 *     (resolved) target (same directory, so rename(2) is atomic);
 *     atomic_finish flushes, fsyncs and closes it, atomic_install renames
 *     it onto the target (atomic_commit does both); atomic_abort removes it;
 *   - an existing character device or FIFO (/dev/null, /dev/stdout, a named
 *     pipe) is opened for writing as it is (O_WRONLY, no O_CREAT/O_TRUNC, no
 *     rename): it cannot be replaced, and the data go there directly;
 *   - a directory, socket, block device or the empty name is refused.
 * Temporary files still pending when the process exits or is killed by
 * SIGINT/SIGTERM/SIGHUP/SIGPIPE are removed (atomic_cleanup_all and a signal
 * handler), so a failed run never leaves a partial output behind.
 */
#ifndef SPARKY_CLI_ATOMIC_H
#define SPARKY_CLI_ATOMIC_H

#include <signal.h>
#include <stddef.h>
#include <stdio.h>

typedef struct atomic_file {
  FILE *f;             /**< write here */
  char target[4096];   /**< final path (symbolic links resolved) */
  char tmp[4096 + 16]; /**< temporary path (unused when direct) */
  int slot;            /**< index in the pending list, -1 when none */
  int direct;          /**< 1: writing straight into a device or FIFO */
} atomic_file;

/** How a path would be written (see the file comment). */
typedef enum atomic_kind {
  ATOMIC_REPLACE = 0, /**< new or regular file: temporary file + rename */
  ATOMIC_DIRECT = 1,  /**< existing character device or FIFO: written as is */
  ATOMIC_REFUSED = -1 /**< not writable as an output (message in err) */
} atomic_kind;

/** Resolve target (symbolic links followed, at most 40) into resolved and
 *  classify it; for ATOMIC_REPLACE also check that its directory exists and
 *  is writable.  Nothing is created.  ATOMIC_REFUSED comes with a one-line
 *  message naming target in err. */
atomic_kind atomic_classify(const char *target, char *resolved, size_t rlen, char *err,
                            size_t errlen);

/** Whether a file can really be created beside resolved (a path that
 *  atomic_classify gave ATOMIC_REPLACE): a probe is created in its directory
 *  and removed at once.  Permission bits do not tell (root passes them all)
 *  and some file systems refuse new files whatever they say (/proc).
 *  Returns 0, or -1 with a one-line message naming target in err. */
int atomic_probe_create(const char *target, const char *resolved, char *err, size_t errlen);

/** Open target for writing (see the file comment).  Returns 0, or -1 with a
 *  message in err (the target's name and the reason). */
int atomic_open(atomic_file *af, const char *target, char *err, size_t errlen);

/** Flush, fsync and close the temporary file, keeping it pending (or flush
 *  and close a direct target).  Returns 0, or -1 (message in err naming the
 *  target, with strerror; the temporary file is removed). */
int atomic_finish(atomic_file *af, char *err, size_t errlen);

/** Rename a finished temporary file onto its target (no-op for a direct
 *  target).  Returns 0, or -1 (message in err; the temporary file removed). */
int atomic_install(atomic_file *af, char *err, size_t errlen);

/** atomic_finish, then atomic_install. */
int atomic_commit(atomic_file *af, char *err, size_t errlen);

/** Close and remove the temporary file (no-op if not open). */
void atomic_abort(atomic_file *af);

/** Remove every temporary file still pending. */
void atomic_cleanup_all(void);

/** The child process (gnuplot) that writes a pending file, or 0 for none.
 *  The signal handler kills (SIGKILL) and reaps it before it removes the
 *  pending files, so that it cannot create one again after them. */
void atomic_set_child(long pid);

/** Block the signals the handler catches, the previous mask kept in *saved;
 *  atomic_unblock_signals restores it.  Both return 0 or -1 (errno set). */
int atomic_block_signals(sigset_t *saved);
int atomic_unblock_signals(const sigset_t *saved);

/** Install the signal handler that removes pending files (for SIGINT,
 *  SIGTERM, SIGHUP and SIGPIPE; one that is ignored stays ignored). */
void atomic_install_signal_cleanup(void);

#endif
