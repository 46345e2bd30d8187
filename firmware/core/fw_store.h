/*
 * fw_store.h - saved parameters: two copies in two flash sectors.
 *
 * A save writes every writable parameter (fw_param_table: the model, the
 * controller settings, boot_node_id) as one record into the sector that
 * does NOT hold the newest valid copy, so that the newest valid copy is
 * never touched:
 *
 *   word 0        FW_STORE_MAGIC
 *   word 1        FW_STORE_FORMAT | n << 16      (n parameter pairs)
 *   word 2        sequence number (1 more than the newest copy's; never 0)
 *   words 3..     n pairs: parameter id, value (IEEE float32 bits)
 *   word 3 + 2n   CRC-32 (IEEE 802.3, reflected, as zlib's crc32) of words 0 .. 2 + 2n
 *
 * The CRC word is programmed last, in a call of its own: a record whose
 * programming was cut (power lost during the erase or any program call)
 * fails its CRC and is ignored, and the other sector's copy is still there.
 * A load takes the valid copy with the newest sequence number (serial
 * arithmetic: newer = (int32_t)(a - b) > 0), checks every value against the
 * parameter's limits and the whole set as boot does (fw_model_check,
 * fw_config_check), and falls back to the other copy, then to the compiled
 * defaults.  Unknown ids in a record (written by a newer firmware) are
 * skipped; a value outside its limits makes the copy invalid.
 *
 * The flash is the port's (fw_flash, fw_hw.h): an erase and programming are
 * slow (STM32F405: a 128 KiB sector erases in 1 to 2 s, the core stalls
 * meanwhile), so the core saves only on request (ParamSave), never while
 * ACTIVE.  No heap, no stdio; the stack use is a few dozen bytes (records are
 * streamed, never buffered whole).
 */
#ifndef SPARKY_FW_STORE_H
#define SPARKY_FW_STORE_H

#include <stdint.h>

#include <sparky/sparky.h>

#include "fw_hw.h"
#include "fw_params.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FW_STORE_MAGIC 0x5053504Bu /* "KPSP" in memory order */
#define FW_STORE_FORMAT 1u
/** Most pairs a record may hold (a larger n makes it invalid). */
#define FW_STORE_MAX_PAIRS 64u
/** Bytes of the largest record: a sector must hold at least this many. */
#define FW_STORE_RECORD_MAX_BYTES (4u * (4u + 2u * FW_STORE_MAX_PAIRS))

/** Result of a save, an erase or a load (ParamStoreReply.Status). */
typedef enum fw_store_status {
  FW_STORE_OK = 0,          /**< done (load: a saved copy is in force) */
  FW_STORE_NONE = 1,        /**< the port has no flash for parameters */
  FW_STORE_WRONG_STATE = 2, /**< refused while ACTIVE (or at boot) */
  FW_STORE_FLASH_ERROR = 3, /**< an erase, program or read failed, or the record
                                   read back differs (the older copy, if any, is kept) */
  FW_STORE_INVALID = 4,     /**< the parameters in force fail the boot checks: not saved */
  FW_STORE_DEFAULTS = 5,    /**< load: no copy at all, the compiled defaults are in force */
  FW_STORE_BAD_COPIES = 6   /**< load: copies exist but none is valid (CRC, format or
                                   values): the compiled defaults are in force */
} fw_store_status;

/** What a load found. */
typedef struct fw_store_info {
  uint32_t seq;         /**< sequence number of the copy in force, 0 for the defaults */
  uint8_t status;       /**< FW_STORE_OK, _DEFAULTS, _BAD_COPIES or _FLASH_ERROR */
  uint8_t slot;         /**< sector (0 or 1) of the copy in force */
  uint8_t valid_copies; /**< copies that passed the CRC, 0..2 */
} fw_store_info;

/** Load the newest valid copy into *p and *cfg.  On entry *p and *cfg hold
 *  the compiled defaults (and the port's node id and tick rate, which a
 *  record never changes); they keep them unless a valid copy is found.
 *  A NULL flash gives FW_STORE_NONE.  Returns info->status. */
fw_store_status fw_store_load(const fw_flash *flash, sparky_params *p, fw_config *cfg,
                              fw_store_info *info);

/** Save *p and *cfg as a new copy; *info (the last load's or save's) says
 *  which copy is newest and is updated.  The caller checks the state. */
fw_store_status fw_store_save(const fw_flash *flash, const sparky_params *p, const fw_config *cfg,
                              fw_store_info *info);

/** Erase both sectors (the older copy first): the next boot uses the
 *  compiled defaults.  The parameters in force do not change. */
fw_store_status fw_store_erase(const fw_flash *flash, fw_store_info *info);

/** CRC-32 (zlib's crc32()) of n bytes, continuing from crc (0 to start). */
uint32_t fw_store_crc32(uint32_t crc, const void *data, uint32_t n);

#ifdef __cplusplus
}
#endif

#endif
