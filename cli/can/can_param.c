/* can_param.c - `sparky-dyn can param get|set|list|dump|load`: the node's
 * parameters by ParamGet / ParamSet (docs/protocol.md, Parameters). */
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../../firmware/core/fw_core.h"
#include "../../firmware/core/fw_params.h"
#include "../../firmware/proto/sparky_can.h"
#include "../atomic.h"
#include "../paramfile.h"
#include "../parse.h"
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
    (void)fprintf(
        stderr, "sparky-dyn: can: param %s %s: refused by node %ld: %s: %s (value in force: %s)\n",
        op, name, node, status_name(pr->status), sparky_error_name((sparky_error)pr->error), v);
  } else {
    (void)fprintf(stderr,
                  "sparky-dyn: can: param %s %s: refused by node %ld: %s (value in force: %s)\n",
                  op, name, node, status_name(pr->status), v);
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
  return RC_OK;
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
      can_error("param %s: %s is not a model parameter of the firmware (its table and the CLI's "
                "keys differ)",
                op, cli_param_keys[i]);
      return -1;
    }
    struct sparky_can_param_reply_t pr;
    int w = param_request(fd, node, d->id, (uint8_t)(token + i), 0, 0.0f, timeout_s, &pr);
    if (w == 0) {
      can_error("param %s: no ParamReply for %s from node %ld within %g s", op, d->name, node,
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
    can_error("param dump: %s", err);
    return RC_USAGE;
  }
  int fd = can_sock_open(o->iface, 0);
  if (fd < 0) {
    return RC_RUNTIME;
  }
  float v[CLI_PARAM_COUNT];
  int r = read_model(fd, node, "dump", timeout_s, v);
  can_sock_close(fd);
  if (r != 0) {
    return RC_RUNTIME;
  }
  if (o->output == NULL) {
    if (write_model_file(stdout, node, v) != 0 || fflush(stdout) != 0) {
      can_error("param dump: write error on standard output: %s", strerror(errno));
      return RC_RUNTIME;
    }
    return RC_OK;
  }
  /* whole or not at all, as every output file of sparky-dyn */
  atomic_file af;
  if (atomic_open(&af, o->output, err, sizeof err) != 0) {
    can_error("param dump: %s", err);
    return RC_RUNTIME;
  }
  if (write_model_file(af.f, node, v) != 0) {
    atomic_abort(&af);
    can_error("param dump: write error on %s; not written", o->output);
    return RC_RUNTIME;
  }
  if (atomic_commit(&af, err, sizeof err) != 0) {
    can_error("param dump: %s", err);
    return RC_RUNTIME;
  }
  return RC_OK;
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
 * RC_USAGE (said). */
static int load_values(const char *path, float want[CLI_PARAM_COUNT]) {
  sparky_params p;
  char err[8400];
  if (cli_params_load(path, &p, err, sizeof err) != 0) {
    can_error("param load: %s", err);
    return RC_USAGE;
  }
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    const fw_param_desc *d = model_desc(i);
    double v = (double)*cli_param_field(&p, cli_param_keys[i]);
    if (d == NULL || !(v >= (double)d->min && v <= (double)d->max) ||
        (d->integer && v != floor(v))) {
      can_error("param load: %s: %s = %.9g is beyond the node's limits [%g, %g]%s (sparky-dyn can "
                "param list)",
                path, cli_param_keys[i], v, d != NULL ? (double)d->min : 0.0,
                d != NULL ? (double)d->max : 0.0,
                d != NULL && d->integer ? ", a whole number" : "");
      return RC_USAGE;
    }
    want[i] = (float)v;
  }
  sparky_error e = model_error(want);
  if (e != SPARKY_OK) {
    can_error("param load: %s: the node would refuse this set: %s", path, sparky_error_name(e));
    return RC_USAGE;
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

static int param_load(const can_opts *o, long node, double timeout_s) {
  float want[CLI_PARAM_COUNT], cur[CLI_PARAM_COUNT];
  if (can_need(o->input, "--input") != 0) {
    return RC_USAGE;
  }
  int r = load_values(o->input, want);
  if (r != 0) {
    return r;
  }
  int fd = can_sock_open(o->iface, 0);
  if (fd < 0) {
    return RC_RUNTIME;
  }
  if (read_model(fd, node, "load", timeout_s, cur) != 0) {
    can_sock_close(fd);
    return RC_RUNTIME;
  }
  int written = 0, todo = 0;
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    todo += !same_float(cur[i], want[i]);
  }
  const int changed = todo;
  uint8_t token = can_token_now();
  int rc = RC_OK;
  for (; todo > 0; --todo) {
    int i = next_write(cur, want);
    if (i < 0) {
      can_error("param load: no order of writes keeps node %ld's set valid", node);
      rc = RC_RUNTIME;
      break;
    }
    const fw_param_desc *d = model_desc((size_t)i);
    struct sparky_can_param_reply_t pr;
    int w = param_request(fd, node, d->id, (uint8_t)(token + written), 1, want[i], timeout_s, &pr);
    if (w == 0) {
      can_error("param load: no ParamReply for %s from node %ld within %g s", d->name, node,
                timeout_s);
    }
    if (w == 1 && pr.status != FW_PARAM_OK) {
      say_refused("load", d->name, node, &pr);
    } else if (w == 1 && !same_float(pr.value, want[i])) {
      /* ParamReply carries the value in force after the write */
      char held[32], asked[32];
      float_text(held, sizeof held, pr.value);
      float_text(asked, sizeof asked, want[i]);
      can_error("param load: node %ld answered ok for %s but holds %s, not %s", node, d->name, held,
                asked);
    }
    if (w != 1 || pr.status != FW_PARAM_OK || !same_float(pr.value, want[i])) {
      rc = RC_RUNTIME;
      break;
    }
    char from[32], to[32];
    float_text(from, sizeof from, cur[i]);
    float_text(to, sizeof to, want[i]);
    (void)printf("%s: %s -> %s\n", d->name, from, to);
    cur[i] = want[i];
    written++;
  }
  can_sock_close(fd);
  if (rc != RC_OK) {
    /* what the node holds now, so that nothing is left unsaid */
    can_error("param load: stopped: %d of the %d changed parameter(s) written (listed above), the "
              "other %d keep "
              "their values on node %ld",
              written, changed, changed - written, node);
    return rc;
  }
  (void)printf("node %ld: %d parameter(s) written, %d already as in %s\n", node, written,
               CLI_PARAM_COUNT - changed, o->input);
  return RC_OK;
}

int can_cmd_param(int argc, char **argv) {
  if (argc >= 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
    can_usage(stdout);
    return RC_OK;
  }
  if (argc < 2 || argv[1][0] == '-') {
    (void)fprintf(
        stderr,
        "sparky-dyn: can: param needs get, set, list, dump or load (try sparky-dyn can --help)\n");
    return RC_USAGE;
  }
  const char *op = argv[1];
  char sub[32];
  (void)snprintf(sub, sizeof sub, "param %s", op);
  can_opts o;
  int r;
  if (can_parse_or_help(argc, argv, 2, sub, &o, &r)) {
    return r;
  }
  if (strcmp(op, "list") == 0) {
    return param_list();
  }
  if (strcmp(op, "dump") == 0 || strcmp(op, "load") == 0) {
    long node;
    double timeout_s;
    if (can_bus_opts(&o, &node, &timeout_s) != 0) {
      return RC_USAGE;
    }
    return op[0] == 'd' ? param_dump(&o, node, timeout_s) : param_load(&o, node, timeout_s);
  }
  int set = strcmp(op, "set") == 0;
  if (!set && strcmp(op, "get") != 0) {
    return can_usage_error("param: '%s' is not get, set, list, dump or load%s", op, "");
  }
  if (o.name != NULL && o.id != NULL) {
    /* one parameter per request: which of the two was meant is a guess */
    return can_usage_error("param %s: --name and --id exclude each other (give one)%s", op, "");
  }
  long node;
  double timeout_s;
  if (can_bus_opts(&o, &node, &timeout_s) != 0) {
    return RC_USAGE;
  }
  const fw_param_desc *d = NULL;
  if (o.name != NULL) {
    d = fw_param_by_name(o.name);
    if (d == NULL) {
      can_error("param: unknown name '%s' (sparky-dyn can param list)", o.name);
      return RC_USAGE;
    }
  } else if (o.id != NULL) {
    long id;
    if (can_whole("--id", o.id, 0, 255, &id) != 0) {
      return RC_USAGE;
    }
    d = fw_param_by_id((uint32_t)id);
    if (d == NULL) {
      (void)fprintf(stderr, "sparky-dyn: can: param: no parameter has id %ld (sending anyway)\n",
                    id);
    }
    static fw_param_desc unknown;
    if (d == NULL) {
      unknown.id = (uint8_t)id;
      unknown.name = o.id;
      unknown.unit = "";
      d = &unknown;
    }
  } else {
    (void)fprintf(stderr, "sparky-dyn: can: param %s needs --name KEY (or --id N)\n", op);
    return RC_USAGE;
  }
  float value = 0.0f;
  if (set) {
    double v = 0.0;
    if (can_need(o.value, "--value") != 0) {
      return RC_USAGE;
    }
    cli_num_status st = cli_parse_double(o.value, &v);
    if (st == CLI_NUM_EMPTY || st == CLI_NUM_SYNTAX) {
      can_error("--value: '%s' is not a number", o.value);
      return RC_USAGE;
    }
    /* The value travels as a 32-bit float: NaN, infinity and anything that
     * rounds to infinity can only be refused by the node, so they are a
     * usage error here, before a socket is opened.  A finite value beyond a
     * parameter's limits is still sent: the node judges it (and says why). */
    if (st != CLI_NUM_OK || fabs(v) > (double)FLT_MAX) {
      return can_usage_error(
          "--value: '%s' is not a finite number (a 32-bit float, |V| <= %.17g)%s", o.value,
          (double)FLT_MAX, "");
    }
    value = (float)v;
  }
  int fd = can_sock_open(o.iface, 0);
  if (fd < 0) {
    return RC_RUNTIME;
  }
  struct sparky_can_param_reply_t pr;
  int w = param_request(fd, node, d->id, can_token_now(), set, value, timeout_s, &pr);
  can_sock_close(fd);
  if (w != 1) {
    if (w == 0) {
      (void)fprintf(stderr,
                    "sparky-dyn: can: param %s %s: no ParamReply from node %ld within %g s\n", op,
                    d->name, node, timeout_s);
    }
    return RC_RUNTIME;
  }
  if (pr.status != FW_PARAM_OK) {
    say_refused(op, d->name, node, &pr);
    return RC_RUNTIME;
  }
  (void)printf("%s = %.9g%s%s\n", d->name, (double)pr.value, d->unit[0] ? " " : "", d->unit);
  return RC_OK;
}
