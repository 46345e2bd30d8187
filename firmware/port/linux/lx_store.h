/*
 * lx_store.h - sparky-fw's saved parameters in a file (--param-file): the
 * parameter store's two sectors (fw_flash, fw_hw.h) as two slots of
 * LX_STORE_SLOT_BYTES in one file, with flash semantics (an erase writes
 * 0xFF over a slot, programming ANDs words in), each erase and program
 * followed by fsync().  So a save is atomic in the store's sense: the older
 * slot is rewritten, the newer is never touched, and a record cut by a
 * crash fails its CRC (fw_store.h).  A missing file is created erased, as a
 * temporary file renamed into place (never half there); a file of another
 * size is not a parameter file and is refused.
 */
#ifndef SPARKY_LX_STORE_H
#define SPARKY_LX_STORE_H

#include "fw_hw.h"

#define LX_STORE_SLOT_BYTES 4096u

typedef struct lx_store {
  int fd;
  int last_err; /**< errno of the last failure, 0 if none */
} lx_store;

/** Open path (creating it erased if missing) and fill *t.  Returns 0, or -1
 *  with a message for the user in msg (errno-based or "not a parameter file"). */
int lx_store_open(lx_store *s, const char *path, fw_flash *t, char *msg, unsigned msg_len);

void lx_store_close(lx_store *s);

#endif
