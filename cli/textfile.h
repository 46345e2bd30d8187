/*
 * textfile.h - reading a whole input text file (parameter file, profile)
 * with a size limit.
 *
 * An input name may be anything open(2) accepts: a regular file, but also a
 * device (/dev/zero), a FIFO, a pipe (/dev/stdin) or a /proc file, which may
 * never end.  The file is read through read(2) in bounded requests, so that
 * at most limit + 1 bytes are ever taken from it (a pipe keeps the rest), and
 * each piece is checked for a NUL byte as it arrives: an endless or binary
 * input fails at once, with the line of the first NUL, instead of filling
 * the memory.
 */
#ifndef SPARKY_CLI_TEXTFILE_H
#define SPARKY_CLI_TEXTFILE_H

#include <stddef.h>

/** Read the file at path, at most limit bytes of text without a NUL byte.
 *  On success *text is a malloc'd copy with a terminating NUL (free it),
 *  *len its length, and 0 is returned.  On failure -1, *text NULL and a
 *  one-line message in err:
 *    "PATH: cannot open WHAT: REASON", "PATH: read error: REASON",
 *    "PATH: larger than LIMIT bytes (not a WHAT?)",
 *    "PATH:LINE: not a text file (NUL byte)", "PATH: out of memory".
 *  what names the kind of file ("parameter file", "profile"). */
int cli_read_text_file(const char *path, size_t limit, const char *what, char **text, size_t *len,
                       char *err, size_t errlen);

#endif
