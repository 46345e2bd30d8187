/*
 * _core.c - sparky._core, the CPython module over libsparky and
 * libsparky_f32 (numpy C API).  The public API and its manual are the
 * Python package (sparky/__init__.py, _api.py); this module checks its
 * arguments (the package always passes contiguous arrays of the model's
 * precision and a result array of the row's layout, but a caller of the
 * private module gets a TypeError rather than a crash), releases the GIL and
 * runs a loop of _kernels.c.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

#include <string.h>

#include "_fwsim.h"
#include "_kernels.h"
/* constants only: the calls go through _kernels.c, one translation unit per precision */
#include "sparky/sparky.h"

/* ------------------------------------------------------------------------ */
/* Model: a parameter set checked once (sparky_model), in one precision      */
/* ------------------------------------------------------------------------ */

typedef struct {
  PyObject_HEAD int single; /* 1: libsparky_f32 */
  uint32_t check_bits;      /* sparky_params_check() of the caller's set */
  int first_error;          /* sparky_params_first_error(check_bits) */
  void *model;              /* a sparky_model of that precision */
} ModelObject;

static void Model_dealloc(ModelObject *self) {
  PyMem_Free(self->model);
  Py_TYPE(self)->tp_free((PyObject *)self);
}

static int Model_init(ModelObject *self, PyObject *args, PyObject *kwds) {
  static char *kwlist[] = {"values", "single", NULL};
  PyObject *values = NULL;
  int single = 0;
  if (!PyArg_ParseTupleAndKeywords(args, kwds, "Op", kwlist, &values, &single))
    return -1;
  PyObject *seq = PySequence_Fast(values, "values must be a sequence of 15 numbers");
  if (seq == NULL)
    return -1;
  if (PySequence_Fast_GET_SIZE(seq) != KPARAM_COUNT) {
    Py_DECREF(seq);
    PyErr_Format(PyExc_ValueError, "values must hold %d numbers", KPARAM_COUNT);
    return -1;
  }
  double v[KPARAM_COUNT];
  for (Py_ssize_t i = 0; i < KPARAM_COUNT; ++i) {
    v[i] = PyFloat_AsDouble(PySequence_Fast_GET_ITEM(seq, i));
    if (v[i] == -1.0 && PyErr_Occurred()) {
      Py_DECREF(seq);
      return -1;
    }
  }
  Py_DECREF(seq);
  size_t size = single ? sk_f_model_size() : sk_d_model_size();
  void *m = PyMem_Malloc(size);
  if (m == NULL) {
    PyErr_NoMemory();
    return -1;
  }
  PyMem_Free(self->model);
  self->model = m;
  self->single = single;
  self->check_bits = single ? sk_f_model_init(m, v, &self->first_error)
                            : sk_d_model_init(m, v, &self->first_error);
  return 0;
}

static PyObject *Model_get_check_bits(ModelObject *self, void *closure) {
  (void)closure;
  return PyLong_FromUnsignedLong(self->check_bits);
}
static PyObject *Model_get_first_error(ModelObject *self, void *closure) {
  (void)closure;
  return PyLong_FromLong(self->first_error);
}
static PyObject *Model_get_single(ModelObject *self, void *closure) {
  (void)closure;
  return PyBool_FromLong(self->single);
}

static PyGetSetDef Model_getset[] = {
    {"check_bits", (getter)Model_get_check_bits, NULL, "sparky_params_check() of the set", NULL},
    {"first_error", (getter)Model_get_first_error, NULL, "its first sparky_error code (0: valid)",
     NULL},
    {"single", (getter)Model_get_single, NULL, "True for libsparky_f32", NULL},
    {NULL, NULL, NULL, NULL, NULL}};

static PyTypeObject ModelType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "sparky._core.Model",
    .tp_basicsize = sizeof(ModelObject),
    .tp_dealloc = (destructor)Model_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "Model(values, single): a parameter set checked once (sparky_model_init).",
    .tp_getset = Model_getset,
    .tp_init = (initproc)Model_init,
    .tp_new = PyType_GenericNew,
};

/* ------------------------------------------------------------------------ */
/* Argument checks                                                           */
/* ------------------------------------------------------------------------ */

static ModelObject *as_model(PyObject *o) {
  if (!PyObject_TypeCheck(o, &ModelType)) {
    PyErr_SetString(PyExc_TypeError, "model must be a sparky._core.Model");
    return NULL;
  }
  return (ModelObject *)o;
}

/* o as a contiguous array of the model's real type; *n its size (the first
 * array sets it, the others must match). */
static const void *real_array(PyObject *o, const ModelObject *m, const char *what, npy_intp *n) {
  int want = m->single ? NPY_FLOAT32 : NPY_FLOAT64;
  if (!PyArray_Check(o) || PyArray_TYPE((PyArrayObject *)o) != want ||
      !PyArray_IS_C_CONTIGUOUS((PyArrayObject *)o)) {
    PyErr_Format(PyExc_TypeError, "%s must be a contiguous %s array", what,
                 m->single ? "float32" : "float64");
    return NULL;
  }
  npy_intp size = PyArray_SIZE((PyArrayObject *)o);
  if (*n >= 0 && size != *n) {
    PyErr_Format(PyExc_ValueError, "%s has %zd values, expected %zd", what, (Py_ssize_t)size,
                 (Py_ssize_t)*n);
    return NULL;
  }
  *n = size;
  return PyArray_DATA((PyArrayObject *)o);
}

static void *row_array(PyObject *o, size_t itemsize, npy_intp n) {
  if (!PyArray_Check(o) || !PyArray_IS_C_CONTIGUOUS((PyArrayObject *)o) ||
      !PyArray_ISWRITEABLE((PyArrayObject *)o) ||
      (size_t)PyArray_ITEMSIZE((PyArrayObject *)o) != itemsize ||
      PyArray_SIZE((PyArrayObject *)o) != n) {
    PyErr_Format(PyExc_TypeError,
                 "out must be a writable contiguous array of %zd rows of %zu bytes", (Py_ssize_t)n,
                 itemsize);
    return NULL;
  }
  return PyArray_DATA((PyArrayObject *)o);
}

static size_t itemsize_of(int kind, int single) {
  size_t s = 0;
  (void)(single ? sk_f_fields(kind, &s) : sk_d_fields(kind, &s));
  return s;
}

/* ------------------------------------------------------------------------ */
/* The loops                                                                 */
/* ------------------------------------------------------------------------ */

typedef uint32_t (*eval3_fn)(const void *, const void *, const void *, const void *, size_t, int,
                             int, void *);
typedef uint32_t (*eval2_fn)(const void *, const void *, const void *, size_t, int, int, void *);

/* forward / inverse: (model, theta, phi, x, direction, mode, out) -> OR of flags */
static PyObject *run3(PyObject *args, eval3_fn fd, eval3_fn ff, int inverse) {
  PyObject *mo, *t, *p, *x, *out;
  int dir, mode;
  if (!PyArg_ParseTuple(args, "OOOOiiO", &mo, &t, &p, &x, &dir, &mode, &out))
    return NULL;
  ModelObject *m = as_model(mo);
  if (m == NULL)
    return NULL;
  npy_intp n = -1;
  const void *tv = real_array(t, m, "theta", &n);
  const void *pv = tv ? real_array(p, m, "phi", &n) : NULL;
  const void *xv = pv ? real_array(x, m, inverse ? "accel" : "torque", &n) : NULL;
  if (xv == NULL)
    return NULL;
  size_t itemsize = inverse ? (m->single ? sk_f_inverse_itemsize() : sk_d_inverse_itemsize())
                            : itemsize_of(KIND_STATE, m->single);
  void *rows = row_array(out, itemsize, n);
  if (rows == NULL)
    return NULL;
  uint32_t all;
  Py_BEGIN_ALLOW_THREADS all =
      (m->single ? ff : fd)(m->model, tv, pv, xv, (size_t)n, dir, mode, rows);
  Py_END_ALLOW_THREADS return PyLong_FromUnsignedLong(all);
}

static PyObject *run2(PyObject *args, eval2_fn fd, eval2_fn ff, int kind) {
  PyObject *mo, *t, *p, *out;
  int dir, mode;
  if (!PyArg_ParseTuple(args, "OOOiiO", &mo, &t, &p, &dir, &mode, &out))
    return NULL;
  ModelObject *m = as_model(mo);
  if (m == NULL)
    return NULL;
  npy_intp n = -1;
  const void *tv = real_array(t, m, "theta", &n);
  const void *pv = tv ? real_array(p, m, "phi", &n) : NULL;
  if (pv == NULL)
    return NULL;
  void *rows = row_array(out, itemsize_of(kind, m->single), n);
  if (rows == NULL)
    return NULL;
  uint32_t all;
  Py_BEGIN_ALLOW_THREADS all = (m->single ? ff : fd)(m->model, tv, pv, (size_t)n, dir, mode, rows);
  Py_END_ALLOW_THREADS return PyLong_FromUnsignedLong(all);
}

static PyObject *py_forward(PyObject *self, PyObject *args) {
  (void)self;
  return run3(args, sk_d_forward, sk_f_forward, 0);
}
static PyObject *py_inverse(PyObject *self, PyObject *args) {
  (void)self;
  return run3(args, sk_d_inverse, sk_f_inverse, 1);
}
static PyObject *py_torque_range(PyObject *self, PyObject *args) {
  (void)self;
  return run2(args, sk_d_torque_range, sk_f_torque_range, KIND_RANGE);
}
static PyObject *py_envelope(PyObject *self, PyObject *args) {
  (void)self;
  return run2(args, sk_d_envelope, sk_f_envelope, KIND_ENVELOPE);
}

static PyObject *py_push_pull(PyObject *self, PyObject *args) {
  (void)self;
  PyObject *mo, *t, *p, *out;
  if (!PyArg_ParseTuple(args, "OOOO", &mo, &t, &p, &out))
    return NULL;
  ModelObject *m = as_model(mo);
  if (m == NULL)
    return NULL;
  npy_intp n = -1;
  const void *tv = real_array(t, m, "theta", &n);
  const void *pv = tv ? real_array(p, m, "phi", &n) : NULL;
  if (pv == NULL)
    return NULL;
  void *rows = row_array(out, itemsize_of(KIND_PUSH_PULL, m->single), n);
  if (rows == NULL)
    return NULL;
  uint32_t all;
  Py_BEGIN_ALLOW_THREADS all = m->single ? sk_f_push_pull(m->model, tv, pv, (size_t)n, rows)
                                         : sk_d_push_pull(m->model, tv, pv, (size_t)n, rows);
  Py_END_ALLOW_THREADS return PyLong_FromUnsignedLong(all);
}

/* residuals(model, theta, phi, torque, state, direction, out): state is a
 * contiguous (n, KSTATE_COUNT) array of the real type (a, N_x .. F_Oy). */
static PyObject *py_residuals(PyObject *self, PyObject *args) {
  (void)self;
  PyObject *mo, *t, *p, *x, *s, *out;
  int dir;
  if (!PyArg_ParseTuple(args, "OOOOOiO", &mo, &t, &p, &x, &s, &dir, &out))
    return NULL;
  ModelObject *m = as_model(mo);
  if (m == NULL)
    return NULL;
  npy_intp n = -1;
  const void *tv = real_array(t, m, "theta", &n);
  const void *pv = tv ? real_array(p, m, "phi", &n) : NULL;
  const void *xv = pv ? real_array(x, m, "torque", &n) : NULL;
  if (xv == NULL)
    return NULL;
  npy_intp ns = n * KSTATE_COUNT;
  const void *sv = real_array(s, m, "state", &ns);
  if (sv == NULL)
    return NULL;
  void *rows = row_array(out, itemsize_of(KIND_RESIDUALS, m->single), n);
  if (rows == NULL)
    return NULL;
  Py_BEGIN_ALLOW_THREADS if (m->single)
      sk_f_residuals(m->model, tv, pv, xv, sv, (size_t)n, dir, rows);
  else sk_d_residuals(m->model, tv, pv, xv, sv, (size_t)n, dir, rows);
  Py_END_ALLOW_THREADS Py_RETURN_NONE;
}

/* ------------------------------------------------------------------------ */
/* Layouts and names                                                         */
/* ------------------------------------------------------------------------ */

/* fields(kind, single) -> ([(name, kind_char, offset), ...], itemsize) */
static PyObject *py_fields(PyObject *self, PyObject *args) {
  (void)self;
  int kind, single;
  if (!PyArg_ParseTuple(args, "ip", &kind, &single))
    return NULL;
  size_t itemsize = 0;
  const kfield *f = single ? sk_f_fields(kind, &itemsize) : sk_d_fields(kind, &itemsize);
  if (f == NULL) {
    PyErr_SetString(PyExc_ValueError, "unknown row kind");
    return NULL;
  }
  PyObject *list = PyList_New(0);
  if (list == NULL)
    return NULL;
  for (; f->name != NULL; ++f) {
    PyObject *item = Py_BuildValue("(sCn)", f->name, (int)f->kind, (Py_ssize_t)f->offset);
    if (item == NULL || PyList_Append(list, item) != 0) {
      Py_XDECREF(item);
      Py_DECREF(list);
      return NULL;
    }
    Py_DECREF(item);
  }
  return Py_BuildValue("(Nn)", list, (Py_ssize_t)itemsize);
}

/* inverse_layout(single) -> (torque_offset, state_offset, itemsize) */
static PyObject *py_inverse_layout(PyObject *self, PyObject *args) {
  (void)self;
  int single;
  if (!PyArg_ParseTuple(args, "p", &single))
    return NULL;
  if (single)
    return Py_BuildValue("(nnn)", (Py_ssize_t)sk_f_inverse_torque_offset(),
                         (Py_ssize_t)sk_f_inverse_state_offset(),
                         (Py_ssize_t)sk_f_inverse_itemsize());
  return Py_BuildValue("(nnn)", (Py_ssize_t)sk_d_inverse_torque_offset(),
                       (Py_ssize_t)sk_d_inverse_state_offset(),
                       (Py_ssize_t)sk_d_inverse_itemsize());
}

static PyObject *py_error_name(PyObject *self, PyObject *args) {
  (void)self;
  int code, single = 0;
  if (!PyArg_ParseTuple(args, "i|p", &code, &single))
    return NULL;
  return PyUnicode_FromString(single ? sk_f_error_name(code) : sk_d_error_name(code));
}

static PyObject *py_flag_name(PyObject *self, PyObject *args) {
  (void)self;
  unsigned long bit;
  if (!PyArg_ParseTuple(args, "k", &bit))
    return NULL;
  const char *s = bit <= 0xffffffffUL ? sk_d_flag_name((uint32_t)bit) : NULL;
  if (s == NULL)
    Py_RETURN_NONE;
  return PyUnicode_FromString(s);
}

static PyObject *py_mode_name(PyObject *self, PyObject *args) {
  (void)self;
  int mode;
  if (!PyArg_ParseTuple(args, "i", &mode))
    return NULL;
  const char *s = sk_d_mode_name(mode);
  if (s == NULL)
    Py_RETURN_NONE;
  return PyUnicode_FromString(s);
}

static PyMethodDef methods[] = {
    {"forward", py_forward, METH_VARARGS,
     "forward(model, theta, phi, torque, dir, mode, out) -> flags OR"},
    {"inverse", py_inverse, METH_VARARGS,
     "inverse(model, theta, phi, accel, dir, mode, out) -> flags OR"},
    {"torque_range", py_torque_range, METH_VARARGS,
     "torque_range(model, theta, phi, dir, mode, out)"},
    {"envelope", py_envelope, METH_VARARGS, "envelope(model, theta, phi, dir, mode, out)"},
    {"push_pull", py_push_pull, METH_VARARGS, "push_pull(model, theta, phi, out)"},
    {"residuals", py_residuals, METH_VARARGS,
     "residuals(model, theta, phi, torque, state, dir, out)"},
    {"fields", py_fields, METH_VARARGS, "fields(kind, single) -> (fields, itemsize)"},
    {"inverse_layout", py_inverse_layout, METH_VARARGS, "inverse_layout(single)"},
    {"error_name", py_error_name, METH_VARARGS, "sparky_error_name(code)"},
    {"flag_name", py_flag_name, METH_VARARGS, "sparky_flag_name(bit) or None"},
    {"mode_name", py_mode_name, METH_VARARGS, "sparky_mode_name(mode) or None"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef moduledef = {PyModuleDef_HEAD_INIT,
                                       "_core",
                                       "libsparky from numpy (private; use the sparky package).",
                                       -1,
                                       methods,
                                       NULL,
                                       NULL,
                                       NULL,
                                       NULL};

PyMODINIT_FUNC PyInit__core(void) {
  import_array();
  if (PyType_Ready(&ModelType) < 0)
    return NULL;
  PyObject *mod = PyModule_Create(&moduledef);
  if (mod == NULL)
    return NULL;
  Py_INCREF(&ModelType);
  if (PyModule_AddObject(mod, "Model", (PyObject *)&ModelType) < 0) {
    Py_DECREF(&ModelType);
    Py_DECREF(mod);
    return NULL;
  }
  if (sk_fwsim_register(mod) < 0) {
    Py_DECREF(mod);
    return NULL;
  }
  if (PyModule_AddIntConstant(mod, "KIND_STATE", KIND_STATE) < 0 ||
      PyModule_AddIntConstant(mod, "KIND_RANGE", KIND_RANGE) < 0 ||
      PyModule_AddIntConstant(mod, "KIND_ENVELOPE", KIND_ENVELOPE) < 0 ||
      PyModule_AddIntConstant(mod, "KIND_PUSH_PULL", KIND_PUSH_PULL) < 0 ||
      PyModule_AddIntConstant(mod, "KIND_RESIDUALS", KIND_RESIDUALS) < 0 ||
      PyModule_AddIntConstant(mod, "FLAG_COUNT", SPARKY_FLAG_COUNT) < 0 ||
      PyModule_AddIntConstant(mod, "FLAGS_INVALID", SPARKY_FLAGS_INVALID) < 0 ||
      PyModule_AddIntConstant(mod, "FLAG_INPUT", SPARKY_FLAG_INPUT) < 0 ||
      PyModule_AddIntConstant(mod, "FLAG_INFEASIBLE", SPARKY_FLAG_INFEASIBLE) < 0 ||
      PyModule_AddIntConstant(mod, "MODE_COUNT", SPARKY_MODE_COUNT) < 0 ||
      PyModule_AddObject(mod, "VALUE_MAX", PyFloat_FromDouble(SPARKY_VALUE_MAX)) < 0 ||
      PyModule_AddObject(mod, "VALUE_MIN", PyFloat_FromDouble(SPARKY_VALUE_MIN)) < 0 ||
      PyModule_AddObject(mod, "TRIG_MAX_RAD", PyFloat_FromDouble(SPARKY_TRIG_MAX_RAD)) < 0 ||
      PyModule_AddObject(mod, "SIN_THETA_MIN", PyFloat_FromDouble(SPARKY_SIN_THETA_MIN)) < 0 ||
      PyModule_AddStringConstant(mod, "LIB_VERSION", SPARKY_VERSION_STRING) < 0) {
    Py_DECREF(mod);
    return NULL;
  }
  return mod;
}
