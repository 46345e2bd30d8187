/*
 * message.h - the one-line messages the CLI prints on stderr.
 *
 * Every error and note starts with the program's name, "sparky-dyn: ", and
 * takes one line.  A message may quote what the user gave (an argument, a
 * file's contents): its control bytes are shown as \xNN, so that they can
 * neither split the line nor move the cursor, recolour or clear the
 * user's terminal.
 */
#ifndef SPARKY_CLI_MESSAGE_H
#define SPARKY_CLI_MESSAGE_H

/** The program's name, the first word of every message. */
#define CLI_PROG "sparky-dyn"

/** Print "sparky-dyn: MESSAGE\n" on stderr (one line): control bytes in the
 *  message (from a file or an argument it quotes) are shown as \xNN.  A
 *  message longer than 1023 bytes is shown whole when memory allows, else
 *  its first 1023 bytes; one that cannot be formatted is replaced by
 *  "(message could not be formatted)". */
void cli_error(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

#endif
