/*
 * fw_store.c - saved parameters, two copies (see fw_store.h for the record).
 */
#include "fw_store.h"

#include <stddef.h>
#include <string.h>

#define HEADER_WORDS 3u
/* Pairs programmed per call: a small buffer on the stack. */
#define CHUNK_PAIRS 4u

uint32_t fw_store_crc32(uint32_t crc, const void *data, uint32_t n) {
  const unsigned char *b = (const unsigned char *)data;
  crc = ~crc;
  for (uint32_t i = 0; i < n; ++i) {
    crc ^= b[i];
    for (unsigned k = 0; k < 8u; ++k) {
      crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
  }
  return ~crc;
}

static uint32_t float_bits(float v) {
  uint32_t w;
  memcpy(&w, &v, sizeof w);
  return w;
}

static float bits_float(uint32_t w) {
  float v;
  memcpy(&v, &w, sizeof v);
  return v;
}

static int newer(uint32_t a, uint32_t b) { return (int32_t)(a - b) > 0; }

/* ------------------------------------------------------------------------ */
/* Reading a copy                                                           */
/* ------------------------------------------------------------------------ */

typedef struct copy_info {
  uint32_t seq;
  uint32_t pairs;
  int valid; /* magic, format, size and CRC good */
} copy_info;

static int read_word(const fw_flash *f, unsigned sector, uint32_t index, uint32_t *w) {
  return f->read(f->ctx, sector, 4u * index, w, 4u);
}

/* Check one sector's copy: header, then the CRC streamed word by word. */
static int scan_copy(const fw_flash *f, unsigned sector, copy_info *ci) {
  uint32_t h[HEADER_WORDS] = {0};
  ci->valid = 0;
  if (f->read(f->ctx, sector, 0u, h, sizeof h) != 0) {
    return -1;
  }
  uint32_t pairs = h[1] >> 16;
  if (h[0] != FW_STORE_MAGIC || (h[1] & 0xFFFFu) != FW_STORE_FORMAT || pairs > FW_STORE_MAX_PAIRS ||
      h[2] == 0u) {
    return 0;
  }
  uint32_t crc = fw_store_crc32(0u, h, sizeof h);
  uint32_t w = 0u;
  for (uint32_t i = 0; i < 2u * pairs; ++i) {
    if (read_word(f, sector, HEADER_WORDS + i, &w) != 0) {
      return -1;
    }
    crc = fw_store_crc32(crc, &w, 4u);
  }
  if (read_word(f, sector, HEADER_WORDS + 2u * pairs, &w) != 0) {
    return -1;
  }
  ci->valid = w == crc;
  ci->seq = h[2];
  ci->pairs = pairs;
  return 0;
}

/* Apply a valid copy's pairs to candidates; 0 if every value and the whole
 * set pass, -1 otherwise (the candidates are then garbage). */
static int apply_copy(const fw_flash *f, unsigned sector, const copy_info *ci, sparky_params *p,
                      fw_config *cfg) {
  for (uint32_t i = 0; i < ci->pairs; ++i) {
    uint32_t pair[2] = {0u, 0u};
    if (f->read(f->ctx, sector, 4u * (HEADER_WORDS + 2u * i), pair, sizeof pair) != 0) {
      return -1;
    }
    const fw_param_desc *d = fw_param_by_id(pair[0]);
    if (d == NULL) {
      continue; /* a newer firmware's parameter */
    }
    if (fw_param_put(p, cfg, pair[0], bits_float(pair[1])) != FW_PARAM_OK) {
      return -1;
    }
  }
  return fw_model_check(p) == 0u && fw_config_check(cfg) == 0 ? 0 : -1;
}

fw_store_status fw_store_load(const fw_flash *flash, sparky_params *p, fw_config *cfg,
                              fw_store_info *info) {
  memset(info, 0, sizeof *info);
  info->status = FW_STORE_NONE;
  if (flash == NULL) {
    return FW_STORE_NONE;
  }
  copy_info ci[2];
  int read_failed = 0;
  int present = 0;
  for (unsigned s = 0; s < 2u; ++s) {
    uint32_t magic = 0u;
    read_failed |= scan_copy(flash, s, &ci[s]) != 0;
    present |= read_word(flash, s, 0u, &magic) == 0 && magic == FW_STORE_MAGIC;
    info->valid_copies = (uint8_t)(info->valid_copies + (ci[s].valid ? 1u : 0u));
  }
  /* Newest first; the other as the fallback. */
  unsigned first = ci[1].valid && (!ci[0].valid || newer(ci[1].seq, ci[0].seq)) ? 1u : 0u;
  for (unsigned k = 0; k < 2u; ++k) {
    unsigned s = k == 0u ? first : 1u - first;
    if (!ci[s].valid) {
      continue;
    }
    sparky_params cp = *p;
    fw_config cc = *cfg;
    if (apply_copy(flash, s, &ci[s], &cp, &cc) == 0) {
      *p = cp;
      *cfg = cc;
      info->seq = ci[s].seq;
      info->slot = (uint8_t)s;
      info->status = FW_STORE_OK;
      return FW_STORE_OK;
    }
  }
  info->status =
      read_failed ? FW_STORE_FLASH_ERROR : (present ? FW_STORE_BAD_COPIES : FW_STORE_DEFAULTS);
  return (fw_store_status)info->status;
}

/* ------------------------------------------------------------------------ */
/* Writing a copy                                                           */
/* ------------------------------------------------------------------------ */

/* The writable parameters, in table order: pair k into *id, *value.
 * Returns the count when pair is past the end. */
static uint32_t writable_pair(const sparky_params *p, const fw_config *cfg, uint32_t k,
                              uint32_t *id, float *value) {
  uint32_t n = 0;
  for (unsigned i = 0; i < FW_PARAM_COUNT; ++i) {
    if (fw_param_table[i].read_only) {
      continue;
    }
    if (n == k) {
      *id = fw_param_table[i].id;
      (void)fw_param_get(p, cfg, *id, value);
    }
    ++n;
  }
  return n;
}

/* Program the header and the pairs (not the CRC word); the CRC so far into *crc. */
static int program_body(const fw_flash *f, unsigned sector, uint32_t seq, const sparky_params *p,
                        const fw_config *cfg, uint32_t *crc) {
  uint32_t id = 0u;
  float v = 0.0f;
  uint32_t pairs = writable_pair(p, cfg, 0xFFFFFFFFu, &id, &v);
  uint32_t h[HEADER_WORDS] = {FW_STORE_MAGIC, FW_STORE_FORMAT | (pairs << 16), seq};
  *crc = fw_store_crc32(0u, h, sizeof h);
  if (f->program(f->ctx, sector, 0u, h, HEADER_WORDS) != 0) {
    return -1;
  }
  for (uint32_t k = 0; k < pairs; k += CHUNK_PAIRS) {
    uint32_t buf[2u * CHUNK_PAIRS] = {0};
    uint32_t n = 0;
    for (uint32_t *w = buf; n < CHUNK_PAIRS && k + n < pairs; ++n, w += 2) {
      (void)writable_pair(p, cfg, k + n, &w[0], &v);
      w[1] = float_bits(v);
    }
    *crc = fw_store_crc32(*crc, buf, 8u * n);
    if (f->program(f->ctx, sector, 4u * (HEADER_WORDS + 2u * k), buf, 2u * n) != 0) {
      return -1;
    }
  }
  return (int)pairs;
}

fw_store_status fw_store_save(const fw_flash *flash, const sparky_params *p, const fw_config *cfg,
                              fw_store_info *info) {
  if (flash == NULL) {
    return FW_STORE_NONE;
  }
  if (fw_model_check(p) != 0u || fw_config_check(cfg) != 0) {
    return FW_STORE_INVALID;
  }
  /* Re-read what is there: the sector with the newest valid copy is kept. */
  copy_info ci[2];
  for (unsigned s = 0; s < 2u; ++s) {
    if (scan_copy(flash, s, &ci[s]) != 0) {
      return FW_STORE_FLASH_ERROR;
    }
  }
  int have = ci[0].valid || ci[1].valid;
  unsigned keep = ci[1].valid && (!ci[0].valid || newer(ci[1].seq, ci[0].seq)) ? 1u : 0u;
  unsigned target = have ? 1u - keep : 0u;
  uint32_t seq = have ? ci[keep].seq + 1u : 1u;
  seq = seq == 0u ? 1u : seq;
  uint32_t crc = 0u;
  int pairs = -1;
  if (flash->erase(flash->ctx, target) != 0 ||
      (pairs = program_body(flash, target, seq, p, cfg, &crc)) < 0 ||
      flash->program(flash->ctx, target, 4u * (HEADER_WORDS + 2u * (uint32_t)pairs), &crc, 1u) !=
          0) {
    return FW_STORE_FLASH_ERROR;
  }
  copy_info check;
  if (scan_copy(flash, target, &check) != 0 || !check.valid || check.seq != seq) {
    return FW_STORE_FLASH_ERROR;
  }
  info->seq = seq;
  info->slot = (uint8_t)target;
  info->status = FW_STORE_OK;
  info->valid_copies = (uint8_t)(have ? 2u : 1u);
  return FW_STORE_OK;
}

fw_store_status fw_store_erase(const fw_flash *flash, fw_store_info *info) {
  if (flash == NULL) {
    return FW_STORE_NONE;
  }
  copy_info ci[2];
  unsigned newest = 0u;
  if (scan_copy(flash, 0u, &ci[0]) == 0 && scan_copy(flash, 1u, &ci[1]) == 0) {
    newest = ci[1].valid && (!ci[0].valid || newer(ci[1].seq, ci[0].seq)) ? 1u : 0u;
  }
  if (flash->erase(flash->ctx, 1u - newest) != 0 || flash->erase(flash->ctx, newest) != 0) {
    return FW_STORE_FLASH_ERROR;
  }
  info->valid_copies = 0u;
  return FW_STORE_OK;
}
