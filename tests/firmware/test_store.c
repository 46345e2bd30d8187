/*
 * test_store.c - saved parameters (firmware/core/fw_store.c) over a RAM
 * flash that behaves as NOR flash (erase to 0xFF, programming only clears
 * bits) and can lose power in the middle of any erase or program call; and
 * the ParamSave / ParamErase / ParamStoreReply frames of the core.
 */
#include <check.h>
#include <math.h>
#include <string.h>

#include "fake_hw.h"
#include "fw_core.h"
#include "fw_store.h"
#include "sparky_can.h"
#include "sparky_params_default.h"

#define SECTOR_BYTES 1024u
#define NODE 1u

/* The power is cut at call number cut_at (counting erase and program calls
 * from 0): that call does part of its work (cut_mode), later calls none. */
enum { CUT_NONE = 0, CUT_NOTHING, CUT_HALF, CUT_GARBLE };
typedef struct ram_flash {
  uint8_t mem[2][SECTOR_BYTES];
  unsigned calls;
  unsigned cut_at;
  int cut_mode;
  int fail_read, fail_erase; /* fail those calls (a controller error) */
} ram_flash;

static int powered(ram_flash *f, int *partial) {
  unsigned n = f->calls++;
  *partial = f->cut_mode != CUT_NONE && n == f->cut_at;
  return f->cut_mode == CUT_NONE || n < f->cut_at;
}

static int rf_erase(void *ctx, unsigned sector) {
  ram_flash *f = (ram_flash *)ctx;
  int partial;
  if (sector > 1u || f->fail_erase) {
    return -1;
  }
  if (powered(f, &partial)) {
    memset(f->mem[sector], 0xFF, SECTOR_BYTES);
    return 0;
  }
  if (partial && f->cut_mode == CUT_HALF) {
    memset(f->mem[sector], 0xFF, SECTOR_BYTES / 2u);
  } else if (partial && f->cut_mode == CUT_GARBLE) {
    for (unsigned i = 0; i < SECTOR_BYTES; i += 3u) {
      f->mem[sector][i] |= 0x5Au;
    }
  }
  return -1;
}

static int rf_program(void *ctx, unsigned sector, uint32_t offset, const uint32_t *w, uint32_t n) {
  ram_flash *f = (ram_flash *)ctx;
  int partial;
  if (sector > 1u || offset % 4u != 0u || offset + 4u * n > SECTOR_BYTES) {
    return -1;
  }
  int on = powered(f, &partial);
  uint32_t done = on ? n : (partial && f->cut_mode != CUT_NOTHING ? n / 2u : 0u);
  for (uint32_t i = 0; i < done; ++i) {
    uint32_t cur;
    memcpy(&cur, &f->mem[sector][offset + 4u * i], 4u);
    cur &= w[i];
    memcpy(&f->mem[sector][offset + 4u * i], &cur, 4u);
  }
  if (!on && partial && f->cut_mode == CUT_GARBLE && done < n) {
    uint32_t cur; /* a word cut half programmed: some of its bits cleared */
    memcpy(&cur, &f->mem[sector][offset + 4u * done], 4u);
    cur &= w[done] | 0x0F0F0F0Fu;
    memcpy(&f->mem[sector][offset + 4u * done], &cur, 4u);
  }
  return on ? 0 : -1;
}

static int rf_read(void *ctx, unsigned sector, uint32_t offset, void *buf, uint32_t n) {
  ram_flash *f = (ram_flash *)ctx;
  if (sector > 1u || offset > SECTOR_BYTES || n > SECTOR_BYTES - offset || f->fail_read) {
    return -1;
  }
  memcpy(buf, &f->mem[sector][offset], n);
  return 0;
}

static fw_flash rf_table(ram_flash *f) {
  fw_flash t = {f, SECTOR_BYTES, rf_erase, rf_program, rf_read};
  return t;
}

static void rf_init(ram_flash *f) {
  memset(f, 0, sizeof *f);
  memset(f->mem, 0xFF, sizeof f->mem);
}

/* A parameter set that differs from the defaults in a model value, a
 * setting and the boot node id: tag selects the values. */
static void variant(sparky_params *p, fw_config *cfg, int tag) {
  *p = (sparky_params)SPARKY_PARAMS_DEFAULT_INIT;
  *cfg = fw_config_default(NODE, 1000u);
  p->M_kg = (sparky_real)(10 + tag);
  cfg->watchdog_s = (sparky_real)(0.2 + 0.1 * tag);
  cfg->boot_node_id = (uint8_t)(5 + tag);
}

/* Load into the defaults; the tag of the set loaded (-1: the defaults). */
static int boot_tag(const fw_flash *t, fw_store_info *info) {
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  fw_config cfg = fw_config_default(NODE, 1000u);
  fw_store_status st = fw_store_load(t, &p, &cfg, info);
  if (st != FW_STORE_OK) {
    ck_assert_msg(p.M_kg == (sparky_real)SPARKY_DEFAULT_M_KG && cfg.boot_node_id == 0u,
                  "a failed load changed the parameters");
    return -1;
  }
  int tag = (int)lround((double)p.M_kg) - 10;
  sparky_params want_p;
  fw_config want_cfg;
  variant(&want_p, &want_cfg, tag);
  /* Values travel as float32: compared as the protocol shows them. */
  for (unsigned k = 0; k < FW_PARAM_COUNT; ++k) {
    float got = 0.0f, want = 0.0f;
    (void)fw_param_get(&p, &cfg, fw_param_table[k].id, &got);
    (void)fw_param_get(&want_p, &want_cfg, fw_param_table[k].id, &want);
    ck_assert_msg(got == want, "loaded %s is not set %d's", fw_param_table[k].name, tag);
  }
  return tag;
}

START_TEST(crc32_matches_zlib) {
  ck_assert_uint_eq(fw_store_crc32(0u, "123456789", 9u), 0xCBF43926u);
  ck_assert_uint_eq(fw_store_crc32(fw_store_crc32(0u, "1234", 4u), "56789", 5u), 0xCBF43926u);
}
END_TEST

START_TEST(empty_flash_gives_defaults) {
  ram_flash f;
  rf_init(&f);
  fw_flash t = rf_table(&f);
  fw_store_info info;
  ck_assert_int_eq(boot_tag(&t, &info), -1);
  ck_assert_uint_eq(info.status, FW_STORE_DEFAULTS);
  ck_assert_uint_eq(info.valid_copies, 0);
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  fw_config cfg = fw_config_default(NODE, 1000u);
  ck_assert_int_eq(fw_store_load(NULL, &p, &cfg, &info), FW_STORE_NONE);
}
END_TEST

START_TEST(saves_alternate_and_newest_wins) {
  ram_flash f;
  rf_init(&f);
  fw_flash t = rf_table(&f);
  fw_store_info info;
  (void)boot_tag(&t, &info);
  for (int tag = 0; tag < 5; ++tag) {
    sparky_params p;
    fw_config cfg;
    variant(&p, &cfg, tag);
    ck_assert_int_eq(fw_store_save(&t, &p, &cfg, &info), FW_STORE_OK);
    ck_assert_uint_eq(info.slot, (unsigned)tag % 2u);
    ck_assert_uint_eq(info.seq, (unsigned)tag + 1u);
    fw_store_info li;
    ck_assert_int_eq(boot_tag(&t, &li), tag);
    ck_assert_uint_eq(li.seq, (unsigned)tag + 1u);
    ck_assert_uint_eq(li.valid_copies, tag == 0 ? 1u : 2u);
  }
  ck_assert_int_eq(fw_store_erase(&t, &info), FW_STORE_OK);
  ck_assert_int_eq(boot_tag(&t, &info), -1);
  ck_assert_uint_eq(info.status, FW_STORE_DEFAULTS);
}
END_TEST

/* The newest copy damaged (a bit flipped): the older one is loaded; both
 * damaged: defaults, said as bad copies. */
START_TEST(damaged_copy_falls_back) {
  ram_flash f;
  rf_init(&f);
  fw_flash t = rf_table(&f);
  fw_store_info info = {0};
  for (int tag = 0; tag < 2; ++tag) {
    sparky_params p;
    fw_config cfg;
    variant(&p, &cfg, tag);
    ck_assert_int_eq(fw_store_save(&t, &p, &cfg, &info), FW_STORE_OK);
  }
  f.mem[1][20] ^= 0x04u;
  ck_assert_int_eq(boot_tag(&t, &info), 0);
  ck_assert_uint_eq(info.valid_copies, 1);
  f.mem[0][13] ^= 0x80u;
  ck_assert_int_eq(boot_tag(&t, &info), -1);
  ck_assert_uint_eq(info.status, FW_STORE_BAD_COPIES);
  f.fail_read = 1;
  ck_assert_int_eq(boot_tag(&t, &info), -1);
  ck_assert_uint_eq(info.status, FW_STORE_FLASH_ERROR);
}
END_TEST

/* A copy with a good CRC but a value outside its limits, or a set the
 * boot checks refuse, is not loaded; an unknown id is skipped. */
static void write_record(ram_flash *f, unsigned sector, uint32_t seq, const uint32_t *pairs,
                         uint32_t n) {
  uint32_t w[3 + 2 * 8 + 1];
  w[0] = FW_STORE_MAGIC;
  w[1] = FW_STORE_FORMAT | (n << 16);
  w[2] = seq;
  memcpy(&w[3], pairs, 8u * n);
  w[3 + 2 * n] = fw_store_crc32(0u, w, 4u * (3u + 2u * n));
  memset(f->mem[sector], 0xFF, SECTOR_BYTES);
  memcpy(f->mem[sector], w, 4u * (4u + 2u * n));
}

static uint32_t fbits(float v) {
  uint32_t u;
  memcpy(&u, &v, 4);
  return u;
}

START_TEST(copy_values_checked) {
  ram_flash f;
  rf_init(&f);
  fw_flash t = rf_table(&f);
  fw_store_info info;
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  fw_config cfg = fw_config_default(NODE, 1000u);
  uint32_t good[4] = {FW_PARAM_M, fbits(12.0f), 250u, fbits(1.0f)}; /* 250: unknown, skipped */
  write_record(&f, 0, 7u, good, 2);
  ck_assert_int_eq(fw_store_load(&t, &p, &cfg, &info), FW_STORE_OK);
  ck_assert(p.M_kg == (sparky_real)12.0);
  ck_assert_uint_eq(info.seq, 7u);
  uint32_t bad_limit[2] = {FW_PARAM_WATCHDOG_S, fbits(100.0f)};
  uint32_t bad_model[2] = {FW_PARAM_M1, fbits(-1.0f)};
  uint32_t read_only[2] = {FW_PARAM_TICK_HZ, fbits(10.0f)};
  const uint32_t *cases[3] = {bad_limit, bad_model, read_only};
  for (int k = 0; k < 3; ++k) {
    write_record(&f, 1, 8u, cases[k], 1);
    p = (sparky_params)SPARKY_PARAMS_DEFAULT_INIT;
    cfg = fw_config_default(NODE, 1000u);
    ck_assert_int_eq(fw_store_load(&t, &p, &cfg, &info), FW_STORE_OK); /* the older copy */
    ck_assert_uint_eq(info.seq, 7u);
    ck_assert(p.M_kg == (sparky_real)12.0 && cfg.watchdog_s == (sparky_real)0.1 &&
              cfg.tick_hz == 1000u);
  }
  memset(f.mem[0], 0xFF, SECTOR_BYTES);
  ck_assert_int_eq(fw_store_load(&t, &p, &cfg, &info), FW_STORE_BAD_COPIES);
}
END_TEST

START_TEST(save_refuses_invalid_and_reports_flash_errors) {
  ram_flash f;
  rf_init(&f);
  fw_flash t = rf_table(&f);
  fw_store_info info = {0};
  sparky_params p;
  fw_config cfg;
  variant(&p, &cfg, 0);
  ck_assert_int_eq(fw_store_save(&t, &p, &cfg, &info), FW_STORE_OK);
  sparky_params bad = p;
  bad.m1_kg = -1;
  ck_assert_int_eq(fw_store_save(&t, &bad, &cfg, &info), FW_STORE_INVALID);
  f.fail_erase = 1;
  variant(&p, &cfg, 1);
  ck_assert_int_eq(fw_store_save(&t, &p, &cfg, &info), FW_STORE_FLASH_ERROR);
  ck_assert_int_eq(fw_store_erase(&t, &info), FW_STORE_FLASH_ERROR);
  f.fail_erase = 0;
  ck_assert_int_eq(boot_tag(&t, &info), 0);
  ck_assert_int_eq(fw_store_save(NULL, &p, &cfg, &info), FW_STORE_NONE);
  ck_assert_int_eq(fw_store_erase(NULL, &info), FW_STORE_NONE);
}
END_TEST

/* Power lost at every erase/program call of a save, in every way the model
 * knows: boot then finds the set saved before (or the defaults when there
 * was none), or the new set when the cut came after its last call. */
static void save_with_cut(int before_tags) {
  for (int mode = CUT_NOTHING; mode <= CUT_GARBLE; ++mode) {
    for (unsigned cut = 0;; ++cut) {
      ram_flash f;
      rf_init(&f);
      fw_flash t = rf_table(&f);
      fw_store_info info = {0};
      for (int tag = 0; tag < before_tags; ++tag) {
        sparky_params p;
        fw_config cfg;
        variant(&p, &cfg, tag);
        ck_assert_int_eq(fw_store_save(&t, &p, &cfg, &info), FW_STORE_OK);
      }
      f.calls = 0;
      f.cut_at = cut;
      f.cut_mode = mode;
      sparky_params p;
      fw_config cfg;
      variant(&p, &cfg, before_tags);
      fw_store_status st = fw_store_save(&t, &p, &cfg, &info);
      int completed = f.calls <= cut;
      f.cut_mode = CUT_NONE; /* power back: boot */
      int tag = boot_tag(&t, &info);
      if (completed) {
        ck_assert_int_eq(st, FW_STORE_OK);
        ck_assert_int_eq(tag, before_tags);
        break;
      }
      ck_assert_int_ne(st, FW_STORE_OK);
      ck_assert_msg(tag == before_tags - 1 || (mode != CUT_NOTHING && tag == before_tags),
                    "cut at call %u (mode %d) after %d saves: boot found set %d", cut, mode,
                    before_tags, tag);
      /* and a save after the loss works */
      ck_assert_int_eq(fw_store_save(&t, &p, &cfg, &info), FW_STORE_OK);
      ck_assert_int_eq(boot_tag(&t, &info), before_tags);
    }
  }
}

START_TEST(power_loss_at_every_step_of_a_save) {
  save_with_cut(0); /* onto empty flash */
  save_with_cut(1); /* one copy there */
  save_with_cut(2); /* both sectors used: the older is overwritten */
  save_with_cut(3);
}
END_TEST

/* ---- the frames ------------------------------------------------------- */

static fake_hw hw;
static fw_core core;
static ram_flash rflash;

static void boot_with_store(void) {
  fake_init(&hw);
  fw_hw t = fake_table(&hw);
  fw_flash ft = rf_table(&rflash);
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  fw_config cfg = fw_config_default(NODE, 1000u);
  fw_store_info info;
  (void)fw_store_load(&ft, &p, &cfg, &info);
  ck_assert_int_eq(fw_core_init(&core, &t, &cfg, &p, NULL), 0);
  fw_core_attach_store(&core, &ft, &info);
  fw_core_tick(&core);
  hw.now_us += 1000u;
}

static void push(uint32_t fid, const uint8_t *d) {
  fake_push(&hw, FW_FRAME_ID(NODE, fid), d, 8, 0);
}

static struct sparky_can_param_store_reply_t store_reply(void) {
  const fw_frame *f = fake_last(&hw, FW_FRAME_ID(NODE, SPARKY_CAN_PARAM_STORE_REPLY_FRAME_ID));
  ck_assert_ptr_nonnull(f);
  struct sparky_can_param_store_reply_t r;
  ck_assert_int_eq(sparky_can_param_store_reply_unpack(&r, f->data, 8), 0);
  return r;
}

static void tick(void) {
  fw_core_tick(&core);
  hw.now_us += 1000u;
}

static void param_set(uint8_t id, float v) {
  struct sparky_can_param_set_t m = {id, 1, v};
  uint8_t d[8];
  ck_assert_int_eq(sparky_can_param_set_pack(d, &m, 8), 8);
  push(SPARKY_CAN_PARAM_SET_FRAME_ID, d);
}

START_TEST(frames_save_boot_erase) {
  rf_init(&rflash);
  boot_with_store();
  struct sparky_can_param_store_reply_t r = store_reply();
  ck_assert_uint_eq(r.op, 2);
  ck_assert_uint_eq(r.status, FW_STORE_DEFAULTS);
  param_set(FW_PARAM_T_MAX, 20.0f);
  param_set(FW_PARAM_BOOT_NODE_ID, 9.0f);
  uint8_t d[8] = {42};
  push(SPARKY_CAN_PARAM_SAVE_FRAME_ID, d);
  tick();
  r = store_reply();
  ck_assert_uint_eq(r.op, 0);
  ck_assert_uint_eq(r.status, FW_STORE_OK);
  ck_assert_uint_eq(r.token, 42);
  ck_assert_uint_eq(r.copy_seq, 1);
  ck_assert_uint_eq(core.cfg.node_id, NODE); /* boot_node_id waits for the next boot */
  boot_with_store();                         /* a reset */
  r = store_reply();
  ck_assert_uint_eq(r.status, FW_STORE_OK);
  ck_assert_uint_eq(r.copy_seq, 1);
  ck_assert(core.params.T_max_Nm == (sparky_real)20.0);
  ck_assert_uint_eq(core.cfg.boot_node_id, 9);
  d[0] = 43;
  push(SPARKY_CAN_PARAM_ERASE_FRAME_ID, d);
  tick();
  r = store_reply();
  ck_assert_uint_eq(r.op, 1);
  ck_assert_uint_eq(r.status, FW_STORE_OK);
  ck_assert_uint_eq(r.valid_copies, 0);
  ck_assert(core.params.T_max_Nm == (sparky_real)20.0); /* in force until the reset */
  boot_with_store();
  ck_assert(core.params.T_max_Nm == (sparky_real)SPARKY_DEFAULT_T_MAX_NM);
  ck_assert_uint_eq(core.rejects[FW_REJ_STATE] + core.rejects[FW_REJ_RANGE], 0);
}
END_TEST

START_TEST(frames_refused_active_and_without_store) {
  rf_init(&rflash);
  boot_with_store();
  struct sparky_can_command_t c;
  memset(&c, 0, sizeof c);
  c.mode = FW_MODE_TORQUE;
  c.seq = 1;
  c.torque_setpoint = 500;
  c.theta = 12000;
  c.phi = 1000;
  c.direction = 1;
  uint8_t d[8];
  ck_assert_int_eq(sparky_can_command_pack(d, &c, 8), 8);
  push(SPARKY_CAN_COMMAND_FRAME_ID, d);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  uint8_t s[8] = {7};
  push(SPARKY_CAN_PARAM_SAVE_FRAME_ID, s);
  tick();
  ck_assert_uint_eq(store_reply().status, FW_STORE_WRONG_STATE);
  ck_assert_uint_eq(core.rejects[FW_REJ_STATE], 1);
  ck_assert_uint_eq(rflash.calls, 0); /* flash untouched */
  /* A core without a store answers no_store (counted, range), and sends no
   * ParamStoreReply at boot. */
  fake_init(&hw);
  fw_hw t = fake_table(&hw);
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  fw_config cfg = fw_config_default(NODE, 1000u);
  ck_assert_int_eq(fw_core_init(&core, &t, &cfg, &p, NULL), 0);
  tick();
  ck_assert_uint_eq(fake_count(&hw, FW_FRAME_ID(NODE, SPARKY_CAN_PARAM_STORE_REPLY_FRAME_ID)), 0);
  push(SPARKY_CAN_PARAM_ERASE_FRAME_ID, s);
  tick();
  ck_assert_uint_eq(store_reply().status, FW_STORE_NONE);
  ck_assert_uint_eq(store_reply().op, 1);
  ck_assert_uint_eq(core.rejects[FW_REJ_RANGE], 1);
}
END_TEST

Suite *store_suite(void) {
  Suite *s = suite_create("firmware-store");
  TCase *tc = tcase_create("store");
  tcase_set_timeout(tc, 60);
  tcase_add_test(tc, crc32_matches_zlib);
  tcase_add_test(tc, empty_flash_gives_defaults);
  tcase_add_test(tc, saves_alternate_and_newest_wins);
  tcase_add_test(tc, damaged_copy_falls_back);
  tcase_add_test(tc, copy_values_checked);
  tcase_add_test(tc, save_refuses_invalid_and_reports_flash_errors);
  tcase_add_test(tc, power_loss_at_every_step_of_a_save);
  tcase_add_test(tc, frames_save_boot_erase);
  tcase_add_test(tc, frames_refused_active_and_without_store);
  suite_add_tcase(s, tc);
  return s;
}
