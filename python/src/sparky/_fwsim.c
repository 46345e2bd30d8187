/*
 * _fwsim.c - sparky._core.SimCore: the motor controller's core
 * (firmware/core, linked against libsparky in double as sparky-fw links it)
 * on a hardware layer of queues and a clock that Python drives: frames are
 * pushed in, each tick() advances the clock by the microseconds given, runs
 * fw_core_tick() once and returns the frames the core sent.  No OS, no
 * device, no real time: sparky.can.SimulatedNode puts it on a python-can
 * bus for tests.  With store=True the node has a parameter store, as
 * sparky-fw has with --param-file: two sectors of flash in memory (flash
 * semantics: an erase sets 0xFF, programming only clears bits), loaded at
 * boot (fw_store_load) from an image given to the constructor, e.g. the
 * flash of a node before its "reboot".
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <string.h>

#include "_fwsim.h"
#include "fw_core.h"
#include "fw_params.h"
#include "fw_store.h"
#include "sparky_params_default.h"

/* More than the core can send in one tick (FW_TX_MAX_PER_TICK) and more than
 * a test queues between two ticks. */
#define SIM_RX_CAP 1024
#define SIM_TX_CAP (2 * FW_TX_MAX_PER_TICK)
/* Bytes of each of the two flash sectors of the store: room for the largest
 * record (the STM32F405's sectors are larger; the store uses what it needs). */
#define SIM_SECTOR_BYTES 4096u
_Static_assert(SIM_SECTOR_BYTES >= FW_STORE_RECORD_MAX_BYTES, "a sector holds a record");

typedef struct {
  PyObject_HEAD fw_core core;
  fw_frame rx[SIM_RX_CAP];
  size_t rx_head, rx_count;
  fw_frame tx[SIM_TX_CAP];
  size_t tx_count;
  uint64_t now_us;
  double torque_Nm;
  unsigned long torque_calls;
  int tx_fail;
  fw_bus_status bus;
  int have_store; /* store=True: the flash below is the node's parameter store */
  int flash_fail; /* set_flash_fail(True): every erase, program and read fails */
  fw_flash flash_table;
  uint8_t flash[2][SIM_SECTOR_BYTES];
} SimObject;

static int sim_send(void *ctx, const fw_frame *f) {
  SimObject *s = ctx;
  if (s->tx_fail || s->tx_count == SIM_TX_CAP)
    return 1;
  s->tx[s->tx_count++] = *f;
  return 0;
}

static int sim_receive(void *ctx, fw_frame *f) {
  SimObject *s = ctx;
  if (s->rx_count == 0)
    return 0;
  *f = s->rx[s->rx_head];
  s->rx_head = (s->rx_head + 1) % SIM_RX_CAP;
  --s->rx_count;
  return 1;
}

static uint64_t sim_now(void *ctx) { return ((SimObject *)ctx)->now_us; }

static void sim_set_torque(void *ctx, sparky_real torque_Nm) {
  SimObject *s = ctx;
  s->torque_Nm = (double)torque_Nm;
  ++s->torque_calls;
}

static void sim_bus_status(void *ctx, fw_bus_status *st) { *st = ((SimObject *)ctx)->bus; }

/* The flash of fw_hw.h in memory: sector 0 or 1, byte ranges inside it. */
static int flash_range_ok(const SimObject *s, unsigned sector, uint32_t offset, uint32_t n) {
  return !s->flash_fail && sector <= 1u && offset <= SIM_SECTOR_BYTES &&
         n <= SIM_SECTOR_BYTES - offset;
}

static int flash_erase(void *ctx, unsigned sector) {
  SimObject *s = ctx;
  if (!flash_range_ok(s, sector, 0, SIM_SECTOR_BYTES))
    return 1;
  memset(s->flash[sector], 0xFF, SIM_SECTOR_BYTES);
  return 0;
}

static int flash_program(void *ctx, unsigned sector, uint32_t offset, const uint32_t *words,
                         uint32_t n_words) {
  SimObject *s = ctx;
  if (offset % 4u != 0u || n_words > SIM_SECTOR_BYTES / 4u ||
      !flash_range_ok(s, sector, offset, 4u * n_words))
    return 1;
  for (uint32_t i = 0; i < n_words; ++i) {
    uint32_t cur;
    memcpy(&cur, &s->flash[sector][offset + 4u * i], 4);
    cur &= words[i]; /* flash: bits only go from 1 to 0 */
    memcpy(&s->flash[sector][offset + 4u * i], &cur, 4);
  }
  return 0;
}

static int flash_read(void *ctx, unsigned sector, uint32_t offset, void *buf, uint32_t n_bytes) {
  SimObject *s = ctx;
  if (!flash_range_ok(s, sector, offset, n_bytes))
    return 1;
  memcpy(buf, &s->flash[sector][offset], n_bytes);
  return 0;
}

/* store / flash of the constructor: the flash image (erased when None),
 * 2 * SIM_SECTOR_BYTES bytes. */
static int flash_image(SimObject *self, PyObject *image) {
  memset(self->flash, 0xFF, sizeof self->flash);
  if (image == Py_None)
    return 0;
  Py_buffer b;
  if (PyObject_GetBuffer(image, &b, PyBUF_SIMPLE) != 0)
    return -1;
  int ok = b.len == (Py_ssize_t)sizeof self->flash;
  if (ok)
    memcpy(self->flash, b.buf, sizeof self->flash);
  PyBuffer_Release(&b);
  if (!ok)
    PyErr_Format(PyExc_ValueError, "flash must be %zu bytes (two sectors), as SimCore.flash",
                 sizeof self->flash);
  return ok ? 0 : -1;
}

static int Sim_init(SimObject *self, PyObject *args, PyObject *kwds) {
  static char *kwlist[] = {"node_id", "tick_hz", "build_id", "store", "flash", NULL};
  unsigned int node = 1, tick_hz = 1000, build_id = 0;
  int store = 0;
  PyObject *image = Py_None;
  if (!PyArg_ParseTupleAndKeywords(args, kwds, "|IIIpO", kwlist, &node, &tick_hz, &build_id, &store,
                                   &image))
    return -1;
  if (node < 1 || node > FW_NODE_MAX) {
    PyErr_Format(PyExc_ValueError, "node_id must be 1..%u, not %u", FW_NODE_MAX, node);
    return -1;
  }
  if (tick_hz < 1 || tick_hz > 10000) {
    PyErr_Format(PyExc_ValueError, "tick_hz must be 1..10000, not %u", tick_hz);
    return -1;
  }
  if (image != Py_None && !store) {
    PyErr_SetString(PyExc_ValueError, "flash is the image of a store: give store=True too");
    return -1;
  }
  if (flash_image(self, image) != 0)
    return -1;
  self->rx_head = self->rx_count = self->tx_count = 0;
  self->now_us = 0;
  self->torque_Nm = 0.0;
  self->torque_calls = 0;
  self->tx_fail = 0;
  self->flash_fail = 0;
  self->have_store = store;
  memset(&self->bus, 0, sizeof self->bus);
  fw_hw hw = {self, sim_send, sim_receive, sim_now, sim_set_torque, NULL, sim_bus_status};
  fw_flash table = {self, SIM_SECTOR_BYTES, flash_erase, flash_program, flash_read};
  self->flash_table = table;
  fw_config cfg = fw_config_default((uint8_t)node, tick_hz);
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  fw_store_info info;
  /* as sparky-fw --param-file: the newest valid saved copy over the defaults */
  (void)fw_store_load(store ? &self->flash_table : NULL, &p, &cfg, &info);
  fw_identity ident = {build_id & 0xFFFFFFu};
  if (fw_core_init(&self->core, &hw, &cfg, &p, &ident) != 0) {
    PyErr_SetString(PyExc_RuntimeError, "fw_core_init failed");
    return -1;
  }
  if (store)
    fw_core_attach_store(&self->core, &self->flash_table, &info);
  return 0;
}

/* push(id, data, flags=0, dlc=None): queue one frame for the core. */
static PyObject *Sim_push(SimObject *self, PyObject *args, PyObject *kwds) {
  static char *kwlist[] = {"id", "data", "flags", "dlc", NULL};
  unsigned int id, flags = 0;
  int dlc = -1;
  Py_buffer data;
  if (!PyArg_ParseTupleAndKeywords(args, kwds, "Iy*|Ii", kwlist, &id, &data, &flags, &dlc))
    return NULL;
  if (data.len > 8 || dlc > 15) {
    PyBuffer_Release(&data);
    PyErr_SetString(PyExc_ValueError, "a classic CAN frame: at most 8 bytes, dlc 0..15");
    return NULL;
  }
  if (self->rx_count == SIM_RX_CAP) {
    PyBuffer_Release(&data);
    PyErr_SetString(PyExc_OverflowError, "the node's receive queue is full: tick() first");
    return NULL;
  }
  fw_frame f;
  memset(&f, 0, sizeof f);
  f.id = id;
  f.flags = (uint8_t)flags;
  f.dlc = (uint8_t)(dlc >= 0 ? dlc : (int)data.len);
  memcpy(f.data, data.buf, (size_t)data.len);
  PyBuffer_Release(&data);
  self->rx[(self->rx_head + self->rx_count) % SIM_RX_CAP] = f;
  ++self->rx_count;
  Py_RETURN_NONE;
}

/* tick(dt_us) -> [(id, data, flags), ...]: the clock moves by dt_us, one
 * fw_core_tick() runs, the frames it sent are returned. */
static PyObject *Sim_tick(SimObject *self, PyObject *args) {
  unsigned long long dt_us;
  if (!PyArg_ParseTuple(args, "K", &dt_us))
    return NULL;
  self->now_us += dt_us;
  self->tx_count = 0;
  fw_core_tick(&self->core);
  PyObject *list = PyList_New((Py_ssize_t)self->tx_count);
  if (list == NULL)
    return NULL;
  for (size_t i = 0; i < self->tx_count; ++i) {
    const fw_frame *f = &self->tx[i];
    PyObject *item = Py_BuildValue("(Iy#I)", (unsigned int)f->id, (const char *)f->data,
                                   (Py_ssize_t)(f->dlc <= 8 ? f->dlc : 8), (unsigned int)f->flags);
    if (item == NULL) {
      Py_DECREF(list);
      return NULL;
    }
    PyList_SET_ITEM(list, (Py_ssize_t)i, item);
  }
  return list;
}

static PyObject *Sim_set_bus_off(SimObject *self, PyObject *args) {
  int off;
  if (!PyArg_ParseTuple(args, "p", &off))
    return NULL;
  if (off && !self->bus.bus_off)
    ++self->bus.bus_off_count;
  self->bus.bus_off = (uint8_t)off;
  Py_RETURN_NONE;
}

static PyObject *Sim_set_flash_fail(SimObject *self, PyObject *args) {
  int fail;
  if (!PyArg_ParseTuple(args, "p", &fail))
    return NULL;
  self->flash_fail = fail;
  Py_RETURN_NONE;
}

static PyObject *Sim_get_flash(SimObject *self, void *c) {
  (void)c;
  if (!self->have_store)
    Py_RETURN_NONE;
  return PyBytes_FromStringAndSize((const char *)self->flash, (Py_ssize_t)sizeof self->flash);
}

static PyObject *Sim_get_state(SimObject *self, void *c) {
  (void)c;
  return PyLong_FromLong((long)self->core.state);
}
static PyObject *Sim_get_torque(SimObject *self, void *c) {
  (void)c;
  return PyFloat_FromDouble(self->torque_Nm);
}
static PyObject *Sim_get_torque_calls(SimObject *self, void *c) {
  (void)c;
  return PyLong_FromUnsignedLong(self->torque_calls);
}
static PyObject *Sim_get_now(SimObject *self, void *c) {
  (void)c;
  return PyLong_FromUnsignedLongLong(self->now_us);
}
static PyObject *Sim_get_rejects(SimObject *self, void *c) {
  (void)c;
  PyObject *t = PyTuple_New(FW_REJ_COUNT);
  if (t == NULL)
    return NULL;
  for (int i = 0; i < FW_REJ_COUNT; ++i) {
    PyObject *v = PyLong_FromUnsignedLong(self->core.rejects[i]);
    if (v == NULL) {
      Py_DECREF(t);
      return NULL;
    }
    PyTuple_SET_ITEM(t, i, v);
  }
  return t;
}
static PyObject *Sim_get_queued(SimObject *self, void *c) {
  (void)c;
  return PyLong_FromSize_t(self->rx_count);
}

static PyMethodDef Sim_methods[] = {
    {"push", (PyCFunction)(void (*)(void))Sim_push, METH_VARARGS | METH_KEYWORDS,
     "push(id, data, flags=0, dlc=-1): queue a frame for the node"},
    {"tick", (PyCFunction)Sim_tick, METH_VARARGS,
     "tick(dt_us) -> [(id, data, flags)]: advance the clock, run one tick"},
    {"set_bus_off", (PyCFunction)Sim_set_bus_off, METH_VARARGS,
     "set_bus_off(off): the bus status the port reports"},
    {"set_flash_fail", (PyCFunction)Sim_set_flash_fail, METH_VARARGS,
     "set_flash_fail(fail): every erase, program and read of the store's flash fails"},
    {NULL, NULL, 0, NULL}};

static PyGetSetDef Sim_getset[] = {
    {"state", (getter)Sim_get_state, NULL, "fw_state: 0 boot .. 4 estop", NULL},
    {"torque_Nm", (getter)Sim_get_torque, NULL, "the torque of the last set_torque()", NULL},
    {"torque_calls", (getter)Sim_get_torque_calls, NULL, "set_torque() calls", NULL},
    {"now_us", (getter)Sim_get_now, NULL, "the node's clock", NULL},
    {"rejects", (getter)Sim_get_rejects, NULL, "rejected frames by class (fw_reject order)", NULL},
    {"queued", (getter)Sim_get_queued, NULL, "frames waiting for a tick", NULL},
    {"flash", (getter)Sim_get_flash, NULL,
     "the store's two flash sectors as bytes (None without a store)", NULL},
    {NULL, NULL, NULL, NULL, NULL}};

static PyTypeObject SimType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "sparky._core.SimCore",
    .tp_basicsize = sizeof(SimObject),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "SimCore(node_id=1, tick_hz=1000, build_id=0, store=False, flash=None): "
              "firmware/core on a fake clock, with a parameter store in memory when store.",
    .tp_methods = Sim_methods,
    .tp_getset = Sim_getset,
    .tp_init = (initproc)Sim_init,
    .tp_new = PyType_GenericNew,
};

/* The firmware's parameter table: [(id, name, unit, min, max, read_only, integer)]. */
static PyObject *param_table(PyObject *self, PyObject *noargs) {
  (void)self;
  (void)noargs;
  PyObject *list = PyList_New(FW_PARAM_COUNT);
  if (list == NULL)
    return NULL;
  for (int i = 0; i < FW_PARAM_COUNT; ++i) {
    const fw_param_desc *d = &fw_param_table[i];
    PyObject *item = Py_BuildValue("(IssddII)", (unsigned)d->id, d->name, d->unit, (double)d->min,
                                   (double)d->max, (unsigned)d->read_only, (unsigned)d->integer);
    if (item == NULL) {
      Py_DECREF(list);
      return NULL;
    }
    PyList_SET_ITEM(list, i, item);
  }
  return list;
}

static PyMethodDef fw_methods[] = {
    {"fw_param_table", param_table, METH_NOARGS, "the firmware's parameter table"},
    {NULL, NULL, 0, NULL}};

int sk_fwsim_register(PyObject *mod) {
  if (PyType_Ready(&SimType) < 0)
    return -1;
  Py_INCREF(&SimType);
  if (PyModule_AddObject(mod, "SimCore", (PyObject *)&SimType) < 0) {
    Py_DECREF(&SimType);
    return -1;
  }
  if (PyModule_AddFunctions(mod, fw_methods) < 0)
    return -1;
  if (PyModule_AddIntConstant(mod, "FW_PROTOCOL_MAJOR", FW_PROTOCOL_MAJOR) < 0 ||
      PyModule_AddIntConstant(mod, "FW_PROTOCOL_MINOR", FW_PROTOCOL_MINOR) < 0 ||
      PyModule_AddIntConstant(mod, "FW_FRAME_EXT", FW_FRAME_EXT) < 0 ||
      PyModule_AddIntConstant(mod, "FW_FRAME_RTR", FW_FRAME_RTR) < 0 ||
      PyModule_AddIntConstant(mod, "FW_SIM_FLASH_BYTES", 2 * SIM_SECTOR_BYTES) < 0)
    return -1;
  return 0;
}
