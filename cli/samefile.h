/*
 * samefile.h - whether two paths name the same file.
 *
 * An output must never overwrite an input, nor two outputs one another,
 * whatever the paths look like: ./a, a, dir/../a and a symbolic link to a
 * all name one file.  Files that exist compare by identity (device and
 * inode, so hard links are the same file too); a name that does not exist
 * yet (an output about to be created) compares by the real path of its
 * directory and its last component.
 */
#ifndef SPARKY_CLI_SAMEFILE_H
#define SPARKY_CLI_SAMEFILE_H

/** Nonzero when paths a and b name the same file (symbolic links
 *  resolved; a path that does not exist yet compares by its directory's real
 *  path and its name; when even that cannot be resolved, by the text of the
 *  two paths). */
int cli_same_file(const char *a, const char *b);

#endif
