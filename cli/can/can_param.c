/* can_param.c - `sparky-dyn can param get|set|list|dump|load|save|erase`:
 * the node's parameters by ParamGet / ParamSet, and its saved copy by
 * ParamSave / ParamErase (docs/protocol.md, Parameters, Saved parameters). */
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "../../firmware/core/fw_core.h"
#include "../../firmware/core/fw_params.h"
#include "../../firmware/proto/sparky_can.h"
#include "../atomic.h"
#include "../gains_core.h"
#include "../paramfile.h"
#include "../parse.h"
#include "../textfile.h"
#include "can_cmd.h"
#include "can_print_gen.h"
#include "can_util.h"

/* ------------------------------------------------------------------------ */
/* param                                                                    */
/* ------------------------------------------------------------------------ */

static const char *status_name(unsigned s) {
  static const char *const names[] = {
      "ok",           "unknown parameter id", "value not finite",
      "out of range", "invalid model",        "refused in this state (ACTIVE)",
      "read-only"};
  return s < sizeof names / sizeof names[0] ? names[s] : "unknown status";
}

typedef struct reply_arg {
  uint8_t id, token;
} reply_arg;

static int reply_match(const can_msg *m, void *arg) {
  reply_arg *a = arg;
  struct sparky_can_param_reply_t r;
  sparky_can_param_reply_unpack(&r, m->data, 8);
  return r.param_id == a->id && r.token == a->token;
}

/* One ParamGet (set 0) or ParamSet (set 1, of value) of parameter id, and
 * the node's ParamReply to it (the same id and token) into *reply: 1
 * answered, 0 no answer within timeout_s, -1 a send or receive error (said
 * by can_sock). */
static int param_request(int fd, long node, uint8_t id, uint8_t token, int set, float value,
                         double timeout_s, struct sparky_can_param_reply_t *reply) {
  uint8_t data[8];
  if (set) {
    struct sparky_can_param_set_t m;
    sparky_can_param_set_init(&m);
    m.param_id = id;
    m.token = token;
    m.value = value;
    sparky_can_param_set_pack(data, &m, 8);
  } else {
    struct sparky_can_param_get_t m;
    sparky_can_param_get_init(&m);
    m.param_id = id;
    m.token = token;
    sparky_can_param_get_pack(data, &m, 8);
  }
  can_msg f =
      can_frame(node, set ? SPARKY_CAN_PARAM_SET_FRAME_ID : SPARKY_CAN_PARAM_GET_FRAME_ID, data);
  if (can_sock_send(fd, &f) != 0) {
    return -1;
  }
  can_msg rep;
  reply_arg ra = {id, token};
  int w = can_wait_for(fd, FW_FRAME_ID((uint32_t)node, SPARKY_CAN_PARAM_REPLY_FRAME_ID),
                       reply_match, &ra, can_mono_s() + timeout_s, &rep);
  if (w == 1) {
    sparky_can_param_reply_unpack(reply, rep.data, 8);
  }
  return w;
}

/* The shortest decimal that reads back as the same 32-bit float (0.1, not
 * 0.100000001): the node holds floats, and the file should say what a
 * person would have written. */
static void float_text(char *buf, size_t n, float v) {
  int prec = 1;
  while (prec < 9) {
    (void)snprintf(buf, n, "%.*g", prec, (double)v);
    if (strtof(buf, NULL) == v) {
      break;
    }
    ++prec;
  }
  (void)snprintf(buf, n, "%.*g", prec, (double)v);
  /* %g writes 20 at one digit as 2e+01: an exponent of at least the
   * digits means a whole number, written out where that stays short
   * (%.0f prints a float's exact value, which reads back the same) */
  if (strchr(buf, 'e') != NULL && fabsf(v) >= 1.0f && fabsf(v) < 1e9f) {
    (void)snprintf(buf, n, "%.0f", (double)v);
  }
}

/* "param OP NAME: refused by node N: why (value in force: V)" on stderr. */
static void say_refused(const char *op, const char *name, long node,
                        const struct sparky_can_param_reply_t *pr) {
  char v[32];
  float_text(v, sizeof v, pr->value);
  if (pr->status == FW_PARAM_INVALID) {
    cli_error("can: param %s %s: refused by node %ld: %s: %s (value in force: %s)", op, name, node,
              status_name(pr->status), sparky_error_name((sparky_error)pr->error), v);
  } else {
    cli_error("can: param %s %s: refused by node %ld: %s (value in force: %s)", op, name, node,
              status_name(pr->status), v);
  }
}

static int param_list(void) {
  (void)printf("%-4s %-18s %-6s %-12s %-12s %s\n", "id", "name", "unit", "min", "max", "access");
  for (unsigned i = 0; i < FW_PARAM_COUNT; ++i) {
    const fw_param_desc *d = &fw_param_table[i];
    (void)printf("%-4u %-18s %-6s %-12g %-12g %s\n", (unsigned)d->id, d->name,
                 d->unit[0] ? d->unit : "-", (double)d->min, (double)d->max,
                 d->read_only ? "read-only"
                              : (d->id <= FW_PARAM_EQ6_INERTIA ? "rw (library-validated)" : "rw"));
  }
  return CLI_OK;
}

/* ------------------------------------------------------------------------ */
/* param dump, param load: the node's model as a parameter file             */
/* ------------------------------------------------------------------------ */

/* The firmware's entry for model key i (cli_param_keys order). */
static const fw_param_desc *model_desc(size_t i) {
  const fw_param_desc *d = fw_param_by_name(cli_param_keys[i]);
  return d != NULL && d->id <= FW_PARAM_EQ6_INERTIA ? d : NULL;
}

/* The 15 model parameters in force on the node into v, by ParamGet. */
static int read_model(int fd, long node, const char *op, double timeout_s,
                      float v[CLI_PARAM_COUNT]) {
  uint8_t token = can_token_now();
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    const fw_param_desc *d = model_desc(i);
    if (d == NULL) {
      cli_error(
          "can: param %s: %s is not a model parameter of the firmware (its table and the CLI's "
          "keys differ)",
          op, cli_param_keys[i]);
      return -1;
    }
    struct sparky_can_param_reply_t pr;
    int w = param_request(fd, node, d->id, (uint8_t)(token + i), 0, 0.0f, timeout_s, &pr);
    if (w == 0) {
      cli_error("can: param %s: no ParamReply for %s from node %ld within %g s", op, d->name, node,
                timeout_s);
    }
    if (w != 1) {
      return -1;
    }
    if (pr.status != FW_PARAM_OK) {
      say_refused(op, d->name, node, &pr);
      return -1;
    }
    v[i] = pr.value;
  }
  return 0;
}

static int write_model_file(FILE *f, long node, const float v[CLI_PARAM_COUNT]) {
  int bad =
      fprintf(
          f,
          "# Model parameters in force on node %ld (sparky-dyn can param dump): the keys of\n"
          "# data/sparky.params, SI units; the node holds each as a 32-bit float.\n"
          "# sparky-dyn --params FILE evaluates with them; can param load FILE writes them back.\n",
          node) < 0;
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    char text[32];
    float_text(text, sizeof text, v[i]);
    const char *unit = cli_param_unit(cli_param_keys[i]);
    bad |= fprintf(f, "%s = %s%s%s\n", cli_param_keys[i], text, unit[0] != '\0' ? "  # " : "",
                   unit) < 0;
  }
  return bad ? -1 : 0;
}

static int param_dump(const can_opts *o, long node, double timeout_s) {
  char resolved[4096], err[8400];
  if (o->output != NULL &&
      atomic_classify(o->output, resolved, sizeof resolved, err, sizeof err) == ATOMIC_REFUSED) {
    /* found before the bus is asked anything */
    cli_error("can: param dump: %s", err);
    return CLI_USAGE;
  }
  int fd = can_sock_open(o->iface, 0);
  if (fd < 0) {
    return CLI_RUNTIME;
  }
  float v[CLI_PARAM_COUNT];
  int r = read_model(fd, node, "dump", timeout_s, v);
  can_sock_close(fd);
  if (r != 0) {
    return CLI_RUNTIME;
  }
  if (o->output == NULL) {
    if (write_model_file(stdout, node, v) != 0 || fflush(stdout) != 0) {
      cli_error("can: param dump: write error on standard output: %s", strerror(errno));
      return CLI_RUNTIME;
    }
    return CLI_OK;
  }
  /* whole or not at all, as every output file of sparky-dyn */
  atomic_file af;
  if (atomic_open(&af, o->output, err, sizeof err) != 0) {
    cli_error("can: param dump: %s", err);
    return CLI_RUNTIME;
  }
  if (write_model_file(af.f, node, v) != 0) {
    atomic_abort(&af);
    cli_error("can: param dump: write error on %s; not written", o->output);
    return CLI_RUNTIME;
  }
  if (atomic_commit(&af, err, sizeof err) != 0) {
    cli_error("can: param dump: %s", err);
    return CLI_RUNTIME;
  }
  return CLI_OK;
}

/* sparky_params_validate() of the model of values v (as the node would hold
 * them), which the node applies to every write. */
static sparky_error model_error(const float v[CLI_PARAM_COUNT]) {
  sparky_params p;
  memset(&p, 0, sizeof p);
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    *cli_param_field(&p, cli_param_keys[i]) = (sparky_real)v[i];
  }
  return sparky_params_validate(&p);
}

/* The file's values as 32-bit floats into want, checked as the node will
 * check them: each within the firmware's limits, the set valid.  0, or
 * CLI_USAGE (said). */
static int load_values(const char *path, float want[CLI_PARAM_COUNT]) {
  sparky_params p;
  char err[8400];
  if (cli_params_load(path, &p, err, sizeof err) != 0) {
    cli_error("can: param load: %s", err);
    return CLI_USAGE;
  }
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    const fw_param_desc *d = model_desc(i);
    double v = (double)*cli_param_field(&p, cli_param_keys[i]);
    if (d == NULL || !(v >= (double)d->min && v <= (double)d->max) ||
        (d->integer && v != floor(v))) {
      cli_error(
          "can: param load: %s: %s = %.9g is beyond the node's limits [%g, %g]%s (sparky-dyn can "
          "param list)",
          path, cli_param_keys[i], v, d != NULL ? (double)d->min : 0.0,
          d != NULL ? (double)d->max : 0.0, d != NULL && d->integer ? ", a whole number" : "");
      return CLI_USAGE;
    }
    want[i] = (float)v;
  }
  sparky_error e = model_error(want);
  if (e != SPARKY_OK) {
    cli_error("can: param load: %s: the node would refuse this set: %s", path,
              sparky_error_name(e));
    return CLI_USAGE;
  }
  return 0;
}

/* The same 32-bit pattern: -0 differs from 0 here, as it would on the node. */
static int same_float(float a, float b) {
  uint32_t x, y;
  memcpy(&x, &a, sizeof x);
  memcpy(&y, &b, sizeof y);
  return x == y;
}

/* Index of a key still to write whose write keeps the node's set valid, or
 * -1.  The one rule that ties two keys (|l_L| <= e_y/2) always leaves one
 * of them writable first, as both the old and the new set keep it. */
static int next_write(const float cur[CLI_PARAM_COUNT], const float want[CLI_PARAM_COUNT]) {
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    if (!same_float(cur[i], want[i])) {
      float cand[CLI_PARAM_COUNT];
      memcpy(cand, cur, sizeof cand);
      cand[i] = want[i];
      if (model_error(cand) == SPARKY_OK) {
        return (int)i;
      }
    }
  }
  return -1;
}

/* A ParamGet (set 0) or ParamSet (set 1, of v) of d for param load, its
 * reply into *pr: 0 when the node answered ok, or -1 (said). */
static int load_request(int fd, long node, const fw_param_desc *d, uint8_t token, int set, float v,
                        double timeout_s, struct sparky_can_param_reply_t *pr) {
  int w = param_request(fd, node, d->id, token, set, v, timeout_s, pr);
  if (w == 0)
    cli_error("can: param load: no ParamReply for %s from node %ld within %g s", d->name, node,
              timeout_s);
  if (w != 1)
    return -1;
  if (pr->status != FW_PARAM_OK) {
    say_refused("load", d->name, node, pr);
    return -1;
  }
  return 0;
}

/* ParamGet of d into *v: 0, or -1 (said). */
static int get_one(int fd, long node, const fw_param_desc *d, uint8_t token, double timeout_s,
                   float *v) {
  struct sparky_can_param_reply_t pr;
  if (load_request(fd, node, d, token, 0, 0.0f, timeout_s, &pr) != 0)
    return -1;
  *v = pr.value;
  return 0;
}

/* ParamSet of d to v, checked against the ParamReply (the value in force
 * after the write): 0, or -1 (said). */
static int set_one(int fd, long node, const fw_param_desc *d, uint8_t token, double timeout_s,
                   float v) {
  struct sparky_can_param_reply_t pr;
  if (load_request(fd, node, d, token, 1, v, timeout_s, &pr) != 0)
    return -1;
  if (!same_float(pr.value, v)) {
    char held[32], asked[32];
    float_text(held, sizeof held, pr.value);
    float_text(asked, sizeof asked, v);
    cli_error("can: param load: node %ld answered ok for %s but holds %s, not %s", node, d->name,
              held, asked);
    return -1;
  }
  return 0;
}

/* ParamSet of model key i to want[i] (token: the request's): set_one. */
static int write_key(int fd, long node, size_t i, uint8_t token, double timeout_s,
                     const float want[CLI_PARAM_COUNT]) {
  return set_one(fd, node, model_desc(i), token, timeout_s, want[i]);
}

/* The todo keys where cur and want differ written one by one, in an order
 * that keeps the node's set valid (next_write), each said on stdout; cur
 * follows.  CLI_OK, or CLI_RUNTIME (said) with *written of them done. */
static int write_changes(int fd, long node, double timeout_s, float cur[CLI_PARAM_COUNT],
                         const float want[CLI_PARAM_COUNT], int todo, int *written) {
  uint8_t token = can_token_now();
  *written = 0;
  for (; todo > 0; --todo) {
    int i = next_write(cur, want);
    if (i < 0) {
      cli_error("can: param load: no order of writes keeps node %ld's set valid", node);
      return CLI_RUNTIME;
    }
    if (write_key(fd, node, (size_t)i, (uint8_t)(token + *written), timeout_s, want) != 0) {
      return CLI_RUNTIME;
    }
    char from[32], to[32];
    float_text(from, sizeof from, cur[i]);
    float_text(to, sizeof to, want[i]);
    (void)printf("%s: %s -> %s\n", model_desc((size_t)i)->name, from, to);
    cur[i] = want[i];
    (*written)++;
  }
  return CLI_OK;
}

/* ------------------------------------------------------------------------ */
/* param load of a gains file (`sparky-dyn gains`)                          */
/* ------------------------------------------------------------------------ */

/* 1 when path is a regular file that sets a key of a gains file (rate_Hz,
 * K_x, ...): `sparky-dyn gains` writes those, a parameter file none.  A
 * pipe or device is not looked into (it could be read once only). */
static int is_gains_file(const char *path) {
  struct stat st;
  char *text = NULL, err[256];
  size_t len = 0;
  if (stat(path, &st) != 0 || !S_ISREG(st.st_mode) ||
      cli_read_text_file(path, (size_t)1 << 20, "gains file", &text, &len, err, sizeof err) != 0)
    return 0;
  int found = 0;
  for (const char *line = text; !found && line != NULL && *line != '\0';) {
    line += strspn(line, " \t");
    const size_t n = strcspn(line, " \t=\n");
    for (int k = 0; k < GAINS_FILE_KEYS; ++k)
      found |= n == strlen(gains_file_keys[k]) && strncmp(line, gains_file_keys[k], n) == 0 &&
               line[n + strspn(line + n, " \t")] == '=';
    line = strchr(line, '\n');
    line = line != NULL ? line + 1 : NULL;
  }
  free(text);
  return found;
}

/* The node's entry of gain k (K_x .. K_phi_dot, the gains file's order). */
static const fw_param_desc *gain_desc(int k) { return fw_param_by_name(gains_file_keys[k + 1]); }

/* The gains file's gains as 32-bit floats into want, each within the
 * node's limits: 0, or CLI_USAGE (said). */
static int gains_values(const char *path, gains_file *g, float want[GAINS_N]) {
  char err[8400];
  if (gains_read_file(path, g, err, sizeof err) != 0) {
    cli_error("can: param load: %s", err);
    return CLI_USAGE;
  }
  for (int k = 0; k < GAINS_N; ++k) {
    const fw_param_desc *d = gain_desc(k);
    if (d == NULL || !(g->K[k] >= (double)d->min && g->K[k] <= (double)d->max)) {
      cli_error("can: param load: %s: %s = %.9g is beyond the node's limits [%g, %g] (sparky-dyn "
                "can param list)",
                path, gains_file_keys[k + 1], g->K[k], d != NULL ? (double)d->min : 0.0,
                d != NULL ? (double)d->max : 0.0);
      return CLI_USAGE;
    }
    want[k] = (float)g->K[k];
  }
  return 0;
}

/* The node's tick rate against the file's rate_Hz (the controller runs at
 * the tick rate and the node never sees the file): 0, or -1 (said). */
static int rate_matches(int fd, long node, const char *path, const gains_file *g,
                        double timeout_s) {
  const fw_param_desc *d = fw_param_by_name("tick_hz");
  float tick = 0.0f;
  if (d == NULL || get_one(fd, node, d, can_token_now(), timeout_s, &tick) != 0)
    return -1;
  if ((double)tick != g->rate_Hz) {
    cli_error("can: param load: %s: rate_Hz = %.9g is not node %ld's tick_hz %.9g: gains for "
              "another rate would not balance it (sparky-dyn gains --rate-hz %.9g); nothing "
              "written",
              path, g->rate_Hz, node, (double)tick, (double)tick);
    return -1;
  }
  return 0;
}

/* param load of a gains file: rate_Hz checked against the node's tick_hz,
 * then the gains that differ written (ParamSet, each read back), said on
 * stdout as the model's keys are. */
static int gains_load(const can_opts *o, long node, double timeout_s) {
  gains_file g;
  float want[GAINS_N], cur[GAINS_N];
  int rc = gains_values(o->input, &g, want);
  if (rc != 0)
    return rc;
  int fd = can_sock_open(o->iface, 0);
  if (fd < 0)
    return CLI_RUNTIME;
  const uint8_t token = (uint8_t)(can_token_now() + 1u);
  rc = rate_matches(fd, node, o->input, &g, timeout_s) != 0 ? CLI_RUNTIME : CLI_OK;
  for (int k = 0; rc == CLI_OK && k < GAINS_N; ++k)
    rc = get_one(fd, node, gain_desc(k), (uint8_t)(token + k), timeout_s, &cur[k]) != 0
             ? CLI_RUNTIME
             : CLI_OK;
  int written = 0, changed = 0;
  for (int k = 0; rc == CLI_OK && k < GAINS_N; ++k) {
    if (same_float(cur[k], want[k]))
      continue;
    changed++;
    if (set_one(fd, node, gain_desc(k), (uint8_t)(token + GAINS_N + k), timeout_s, want[k]) != 0) {
      rc = CLI_RUNTIME;
      cli_error("can: param load: stopped: %d gain(s) written (listed above), the others keep "
                "their values on node %ld",
                written, node);
      break;
    }
    char from[32], to[32];
    float_text(from, sizeof from, cur[k]);
    float_text(to, sizeof to, want[k]);
    (void)printf("%s: %s -> %s\n", gain_desc(k)->name, from, to);
    written++;
  }
  can_sock_close(fd);
  if (rc == CLI_OK)
    (void)printf("node %ld: %d gain(s) written, %d already as in %s (rate_Hz %.9g = tick_hz)\n",
                 node, written, GAINS_N - changed, o->input, g.rate_Hz);
  return rc;
}

static int param_load(const can_opts *o, long node, double timeout_s) {
  float want[CLI_PARAM_COUNT], cur[CLI_PARAM_COUNT];
  if (can_need(o->input, "--input") != 0) {
    return CLI_USAGE;
  }
  if (is_gains_file(o->input)) {
    return gains_load(o, node, timeout_s);
  }
  int r = load_values(o->input, want);
  if (r != 0) {
    return r;
  }
  int fd = can_sock_open(o->iface, 0);
  if (fd < 0) {
    return CLI_RUNTIME;
  }
  if (read_model(fd, node, "load", timeout_s, cur) != 0) {
    can_sock_close(fd);
    return CLI_RUNTIME;
  }
  int changed = 0, written = 0;
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    changed += !same_float(cur[i], want[i]);
  }
  int rc = write_changes(fd, node, timeout_s, cur, want, changed, &written);
  can_sock_close(fd);
  if (rc != CLI_OK) {
    /* what the node holds now, so that nothing is left unsaid */
    cli_error("can: param load: stopped: %d of the %d changed parameter(s) written (listed above), "
              "the other %d keep their values on node %ld",
              written, changed, changed - written, node);
    return rc;
  }
  (void)printf("node %ld: %d parameter(s) written, %d already as in %s\n", node, written,
               CLI_PARAM_COUNT - changed, o->input);
  return CLI_OK;
}

/* --name or --id of param get / set: the firmware's entry into *d.  An id
 * the firmware does not know is sent anyway (said), as *unknown.  0, or -1
 * (a usage error, said). */
static int param_target(const can_opts *o, fw_param_desc *unknown, const fw_param_desc **d) {
  if (o->name != NULL) {
    *d = fw_param_by_name(o->name);
    if (*d == NULL) {
      cli_error("can: param: unknown name '%s' (sparky-dyn can param list)", o->name);
      return -1;
    }
    return 0;
  }
  long id;
  if (can_whole("--id", o->id, (long)CAN_LIMIT_PARAM_GET_PARAM_ID_MIN,
                (long)CAN_LIMIT_PARAM_GET_PARAM_ID_MAX, &id) != 0) {
    return -1;
  }
  *d = fw_param_by_id((uint32_t)id);
  if (*d == NULL) {
    cli_error("can: param: no parameter has id %ld (sending anyway)", id);
    unknown->id = (uint8_t)id;
    unknown->name = o->id;
    unknown->unit = "";
    *d = unknown;
  }
  return 0;
}

/* --value of param set into *value: 0, or -1 (a usage error, said). */
static int param_value(const can_opts *o, float *value) {
  double v = 0.0;
  if (can_need(o->value, "--value") != 0) {
    return -1;
  }
  cli_num_status st = cli_parse_double(o->value, &v);
  if (st == CLI_NUM_EMPTY || st == CLI_NUM_SYNTAX) {
    cli_error("can: --value: '%s' is not a number", o->value);
    return -1;
  }
  /* The value travels as a 32-bit float: NaN, infinity and anything that
   * rounds to infinity can only be refused by the node, so they are a
   * usage error here, before a socket is opened.  A finite value beyond a
   * parameter's limits is still sent: the node judges it (and says why). */
  if (st != CLI_NUM_OK || fabs(v) > (double)FLT_MAX) {
    cli_error(
        "can: --value: '%s' is not a finite number (a 32-bit float, |V| <= %.17g)" CAN_SEE_HELP,
        o->value, (double)FLT_MAX);
    return -1;
  }
  *value = (float)v;
  return 0;
}

/* param get, or param set (set 1): one request, and the value in force
 * that the node's reply carries printed. */
static int param_get_set(const can_opts *o, const char *op, int set) {
  if (o->name != NULL && o->id != NULL) {
    /* one parameter per request: which of the two was meant is a guess */
    cli_error("can: param %s: --name and --id exclude each other (give one)" CAN_SEE_HELP, op);
    return CLI_USAGE;
  }
  long node;
  double timeout_s;
  if (can_bus_opts(o, &node, &timeout_s) != 0) {
    return CLI_USAGE;
  }
  if (o->name == NULL && o->id == NULL) {
    cli_error("can: param %s needs --name KEY (or --id N)", op);
    return CLI_USAGE;
  }
  fw_param_desc unknown;
  memset(&unknown, 0, sizeof unknown);
  const fw_param_desc *d = NULL;
  float value = 0.0f;
  if (param_target(o, &unknown, &d) != 0 || (set && param_value(o, &value) != 0)) {
    return CLI_USAGE;
  }
  int fd = can_sock_open(o->iface, 0);
  if (fd < 0) {
    return CLI_RUNTIME;
  }
  struct sparky_can_param_reply_t pr;
  int w = param_request(fd, node, d->id, can_token_now(), set, value, timeout_s, &pr);
  can_sock_close(fd);
  if (w != 1) {
    if (w == 0) {
      cli_error("can: param %s %s: no ParamReply from node %ld within %g s", op, d->name, node,
                timeout_s);
    }
    return CLI_RUNTIME;
  }
  if (pr.status != FW_PARAM_OK) {
    say_refused(op, d->name, node, &pr);
    return CLI_RUNTIME;
  }
  (void)printf("%s = %.9g%s%s\n", d->name, (double)pr.value, d->unit[0] ? " " : "", d->unit);
  return CLI_OK;
}

/* param dump or param load (load 1). */
static int param_file(const can_opts *o, int load) {
  long node;
  double timeout_s;
  if (can_bus_opts(o, &node, &timeout_s) != 0) {
    return CLI_USAGE;
  }
  return load ? param_load(o, node, timeout_s) : param_dump(o, node, timeout_s);
}

/* ------------------------------------------------------------------------ */
/* param save, param erase: the node's saved copy                           */
/* ------------------------------------------------------------------------ */

/* A save stops the node for a sector erase of at most 2 s (STM32F405,
 * docs/protocol.md, Saved parameters): the default wait leaves room. */
#define STORE_TIMEOUT_S 5.0

/* ParamStoreReply.Status as the DBC names it, and what it means here. */
static const char *store_status_name(unsigned s) {
  static const char *const names[] = {"ok",      "no_store", "wrong_state", "flash_error",
                                      "invalid", "defaults", "bad_copies"};
  return s < sizeof names / sizeof names[0] ? names[s] : "unknown status";
}

static const char *store_status_why(unsigned s) {
  switch (s) {
  case SPARKY_CAN_PARAM_STORE_REPLY_STATUS_NO_STORE_CHOICE:
    return "the node has no parameter store (sparky-fw without --param-file)";
  case SPARKY_CAN_PARAM_STORE_REPLY_STATUS_WRONG_STATE_CHOICE:
    return "refused while the node is ACTIVE (stop it first: send --mode idle)";
  case SPARKY_CAN_PARAM_STORE_REPLY_STATUS_FLASH_ERROR_CHOICE:
    return "a flash erase, program or read failed; the older copy, if any, is kept";
  case SPARKY_CAN_PARAM_STORE_REPLY_STATUS_INVALID_CHOICE:
    return "the parameters in force fail the boot checks: nothing saved";
  default: return "not an answer to a save or an erase";
  }
}

typedef struct store_arg {
  uint8_t token, op;
} store_arg;

/* The reply to this request: its token and operation (not a boot report). */
static int store_match(const can_msg *m, void *arg) {
  const store_arg *a = arg;
  struct sparky_can_param_store_reply_t r;
  return sparky_can_param_store_reply_unpack(&r, m->data, 8) == 0 && r.token == a->token &&
         r.op == a->op;
}

/* ParamSave (erase 0) or ParamErase (erase 1) of token, and the node's
 * ParamStoreReply to it into *reply: as param_request. */
static int store_request(int fd, long node, int erase, uint8_t token, double timeout_s,
                         struct sparky_can_param_store_reply_t *reply) {
  uint8_t data[8];
  if (erase) {
    struct sparky_can_param_erase_t m;
    sparky_can_param_erase_init(&m);
    m.token = token;
    sparky_can_param_erase_pack(data, &m, 8);
  } else {
    struct sparky_can_param_save_t m;
    sparky_can_param_save_init(&m);
    m.token = token;
    sparky_can_param_save_pack(data, &m, 8);
  }
  can_msg f = can_frame(
      node, erase ? SPARKY_CAN_PARAM_ERASE_FRAME_ID : SPARKY_CAN_PARAM_SAVE_FRAME_ID, data);
  if (can_sock_send(fd, &f) != 0) {
    return -1;
  }
  can_msg rep;
  store_arg sa = {token, (uint8_t)(erase ? SPARKY_CAN_PARAM_STORE_REPLY_OP_ERASE_CHOICE
                                         : SPARKY_CAN_PARAM_STORE_REPLY_OP_SAVE_CHOICE)};
  int w = can_wait_for(fd, FW_FRAME_ID((uint32_t)node, SPARKY_CAN_PARAM_STORE_REPLY_FRAME_ID),
                       store_match, &sa, can_mono_s() + timeout_s, &rep);
  if (w == 1) {
    (void)sparky_can_param_store_reply_unpack(reply, rep.data, 8);
  }
  return w;
}

/* param save or param erase (erase 1): the request, the status said. */
static int param_store(const can_opts *o, int erase) {
  const char *op = erase ? "erase" : "save";
  long node;
  double timeout_s;
  if (can_bus_opts(o, &node, &timeout_s) != 0) {
    return CLI_USAGE;
  }
  if (o->timeout == NULL) {
    timeout_s = STORE_TIMEOUT_S;
  }
  int fd = can_sock_open(o->iface, 0);
  if (fd < 0) {
    return CLI_RUNTIME;
  }
  struct sparky_can_param_store_reply_t r;
  int w = store_request(fd, node, erase, can_token_now(), timeout_s, &r);
  can_sock_close(fd);
  if (w != 1) {
    if (w == 0) {
      cli_error("can: param %s: no ParamStoreReply from node %ld within %g s", op, node, timeout_s);
    }
    return CLI_RUNTIME;
  }
  if (r.status != SPARKY_CAN_PARAM_STORE_REPLY_STATUS_OK_CHOICE) {
    cli_error("can: param %s: refused by node %ld: %s: %s (valid copies: %u)", op, node,
              store_status_name(r.status), store_status_why(r.status), (unsigned)r.valid_copies);
    return CLI_RUNTIME;
  }
  if (erase) {
    (void)printf("node %ld: param erase: ok (valid copies: %u; the next boot uses the "
                 "compiled-in defaults)\n",
                 node, (unsigned)r.valid_copies);
  } else {
    (void)printf("node %ld: param save: ok (copy %lu, valid copies: %u)\n", node,
                 (unsigned long)r.copy_seq, (unsigned)r.valid_copies);
  }
  return CLI_OK;
}

int can_cmd_param(int argc, char **argv) {
  if (argc >= 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
    can_usage(stdout);
    return CLI_OK;
  }
  if (argc < 2 || argv[1][0] == '-') {
    cli_error("can: param needs get, set, list, dump, load, save or erase" CAN_SEE_HELP);
    return CLI_USAGE;
  }
  const char *op = argv[1];
  char sub[32];
  (void)snprintf(sub, sizeof sub, "param %s", op);
  can_opts o;
  int rc;
  if (can_parse_or_help(argc - 1, argv + 1, sub, &o, &rc)) {
    return rc;
  }
  if (strcmp(op, "list") == 0) {
    return param_list();
  }
  if (strcmp(op, "dump") == 0 || strcmp(op, "load") == 0) {
    return param_file(&o, op[0] == 'l');
  }
  if (strcmp(op, "get") == 0 || strcmp(op, "set") == 0) {
    return param_get_set(&o, op, op[0] == 's');
  }
  if (strcmp(op, "save") == 0 || strcmp(op, "erase") == 0) {
    return param_store(&o, op[0] == 'e');
  }
  cli_error("can: param: '%s' is not get, set, list, dump, load, save or erase" CAN_SEE_HELP, op);
  return CLI_USAGE;
}
