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

#if NPY_ABI_VERSION < 0x02000000
#define PyDataType_ELSIZE(descr) ((descr)->elsize)
#define PyDataType_SET_ELSIZE(descr, size) ((descr)->elsize = (int)(size))
#endif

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
  if (kind == KIND_INVERSE)
    return single ? sk_f_inverse_itemsize() : sk_d_inverse_itemsize();
  size_t s = 0;
  (void)(single ? sk_f_fields(kind, &s) : sk_d_fields(kind, &s));
  return s;
}

/* ------------------------------------------------------------------------ */
/* The loops                                                                 */
/* ------------------------------------------------------------------------ */

/* The strided loop of each row kind, in both precisions, and its inputs. */
typedef struct kernel {
  int inputs;    /* theta, phi, and a third (torque or accel) when 3 */
  kloop loop[2]; /* [0] libsparky, [1] libsparky_f32 */
} kernel;

static const kernel kernels[] = {
    [KIND_STATE] = {3, {sk_d_forward, sk_f_forward}},
    [KIND_RANGE] = {2, {sk_d_torque_range, sk_f_torque_range}},
    [KIND_ENVELOPE] = {2, {sk_d_envelope, sk_f_envelope}},
    [KIND_PUSH_PULL] = {2, {sk_d_push_pull, sk_f_push_pull}},
    [KIND_RESIDUALS] = {0, {NULL, NULL}},
    [KIND_INVERSE] = {3, {sk_d_inverse, sk_f_inverse}},
};

#define KMAX_OPERANDS 4

static const kernel *kernel_of(int kind) {
  if (kind < 0 || (size_t)kind >= sizeof kernels / sizeof kernels[0] || kernels[kind].inputs == 0) {
    PyErr_Format(PyExc_ValueError, "no loop for row kind %d", kind);
    return NULL;
  }
  return &kernels[kind];
}

/* numpy.recarray: what the package returns. */
static PyTypeObject *recarray_type;

/* The package's own arguments to run and point: the kernel, the model and
 * the tuple of inputs of its length. */
static const kernel *loop_args(int kind, PyObject *mo, PyObject *inputs, ModelObject **m) {
  const kernel *k = kernel_of(kind);
  if (k == NULL || (*m = as_model(mo)) == NULL)
    return NULL;
  if (PyTuple_GET_SIZE(inputs) != k->inputs) {
    PyErr_Format(PyExc_ValueError, "row kind %d takes %d inputs, not %zd", kind, k->inputs,
                 PyTuple_GET_SIZE(inputs));
    return NULL;
  }
  return k;
}

/* Every input an aligned array of the model's real type, of any strides;
 * out a writable aligned array of the kind's rows of their broadcast shape. */
static int check_operands(PyObject *inputs, PyObject *out, const ModelObject *m, int kind,
                          PyArrayObject **ops) {
  int want = m->single ? NPY_FLOAT32 : NPY_FLOAT64;
  Py_ssize_t n = PyTuple_GET_SIZE(inputs);
  for (Py_ssize_t i = 0; i < n; ++i) {
    PyObject *o = PyTuple_GET_ITEM(inputs, i);
    if (!PyArray_Check(o) || PyArray_TYPE((PyArrayObject *)o) != want ||
        !PyArray_ISALIGNED((PyArrayObject *)o)) {
      PyErr_Format(PyExc_TypeError, "input %zd must be an aligned %s array", i,
                   m->single ? "float32" : "float64");
      return -1;
    }
    ops[i] = (PyArrayObject *)o;
  }
  size_t itemsize = itemsize_of(kind, m->single);
  if (!PyArray_Check(out) || !PyArray_ISWRITEABLE((PyArrayObject *)out) ||
      !PyArray_ISALIGNED((PyArrayObject *)out) ||
      (size_t)PyArray_ITEMSIZE((PyArrayObject *)out) != itemsize) {
    PyErr_Format(PyExc_TypeError, "out must be a writable aligned array of rows of %zu bytes",
                 itemsize);
    return -1;
  }
  ops[n] = (PyArrayObject *)out;
  return 0;
}

/* The kernel over every point of the iterator, in its inner loops (numpy
 * broadcasts: a stride 0 is a repeated value), the GIL released. */
static int iterate(NpyIter *it, kloop loop, const ModelObject *m, int nop, int dir, int mode,
                   uint32_t *all) {
  *all = 0u;
  if (NpyIter_GetIterSize(it) == 0)
    return 0;
  NpyIter_IterNextFunc *next = NpyIter_GetIterNext(it, NULL);
  if (next == NULL)
    return -1;
  char **data = NpyIter_GetDataPtrArray(it);
  const npy_intp *strides = NpyIter_GetInnerStrideArray(it);
  const npy_intp *size = NpyIter_GetInnerLoopSizePtr(it);
  uint32_t flags = 0u;
  Py_BEGIN_ALLOW_THREADS;
  do {
    ptrdiff_t stride[KMAX_OPERANDS];
    for (int i = 0; i < nop; ++i)
      stride[i] = (ptrdiff_t)strides[i];
    flags |= loop(m->model, data, stride, (size_t)*size, dir, mode);
  } while (next(it));
  Py_END_ALLOW_THREADS;
  *all = flags;
  return 0;
}

/* run(kind, model, inputs, dir, mode, out) -> OR of flags: the inputs
 * broadcast together into out, written whole. */
static PyObject *py_run(PyObject *self, PyObject *args) {
  (void)self;
  int kind, dir, mode;
  PyObject *mo, *inputs, *out;
  if (!PyArg_ParseTuple(args, "iOO!iiO", &kind, &mo, &PyTuple_Type, &inputs, &dir, &mode, &out))
    return NULL;
  ModelObject *m;
  const kernel *k = loop_args(kind, mo, inputs, &m);
  PyArrayObject *ops[KMAX_OPERANDS];
  if (k == NULL || check_operands(inputs, out, m, kind, ops) != 0)
    return NULL;
  int nop = k->inputs + 1;
  npy_uint32 op_flags[KMAX_OPERANDS];
  for (int i = 0; i < nop; ++i)
    op_flags[i] = i < k->inputs ? NPY_ITER_READONLY : NPY_ITER_WRITEONLY;
  NpyIter *it = NpyIter_MultiNew(nop, ops, NPY_ITER_EXTERNAL_LOOP | NPY_ITER_ZEROSIZE_OK,
                                 NPY_KEEPORDER, NPY_NO_CASTING, op_flags, NULL);
  if (it == NULL)
    return NULL;
  uint32_t all;
  int rc = iterate(it, k->loop[m->single], m, nop, dir, mode, &all);
  if (NpyIter_Deallocate(it) != NPY_SUCCEED || rc != 0)
    return NULL;
  return PyLong_FromUnsignedLong(all);
}

/* A Python float (or subclass: numpy.float64) or int of 64 bits as the
 * model's real, rounded once, as numpy.asarray(x).astype(real) rounds it.
 * 0: not such a number (the caller takes the array path). */
static int scalar_of(PyObject *o, int single, double *d, float *f) {
  if (PyFloat_Check(o)) {
    *d = PyFloat_AS_DOUBLE(o);
    *f = (float)*d;
    return 1;
  }
  if (PyLong_CheckExact(o)) {
    int overflow = 0;
    long long v = PyLong_AsLongLongAndOverflow(o, &overflow);
    if (overflow != 0 || (v == -1 && PyErr_Occurred())) {
      PyErr_Clear();
      return 0;
    }
    if (single)
      *f = (float)v;
    else
      *d = (double)v;
    return 1;
  }
  return 0;
}

/* A 0-d numpy.recarray of the row dtype descr, its bytes not initialised
 * (the loop writes every one).  numpy looks up a structured dtype's fields
 * to zero-fill the memory of every array it allocates, which costs more than
 * the point itself: the memory is an unstructured array of the row's size,
 * which the record array views. */
static PyObject *new_row(PyArray_Descr *descr) {
  PyArray_Descr *bytes = PyArray_DescrNewFromType(NPY_VOID);
  if (bytes == NULL)
    return NULL;
  PyDataType_SET_ELSIZE(bytes, PyDataType_ELSIZE(descr));
  PyObject *base = PyArray_NewFromDescr(&PyArray_Type, bytes, 0, NULL, NULL, NULL, 0, NULL);
  if (base == NULL)
    return NULL;
  Py_INCREF(descr);
  PyObject *row = PyArray_NewFromDescr(recarray_type, descr, 0, NULL, NULL,
                                       PyArray_DATA((PyArrayObject *)base), NPY_ARRAY_CARRAY, NULL);
  if (row == NULL) {
    Py_DECREF(base);
    return NULL;
  }
  if (PyArray_SetBaseObject((PyArrayObject *)row, base) != 0) { /* base taken, even then */
    Py_DECREF(row);
    return NULL;
  }
  return row;
}

/* point(kind, model, values, dir, mode, dtype) -> (row, flags) or None:
 * the fast path of one point given as Python numbers, its row a 0-d
 * numpy.recarray of dtype; None when a value is not a float or an int of
 * 64 bits (then the package broadcasts arrays). */
static PyObject *py_point(PyObject *self, PyObject *args) {
  (void)self;
  int kind, dir, mode;
  PyObject *mo, *values;
  PyArray_Descr *descr;
  if (!PyArg_ParseTuple(args, "iOO!iiO!", &kind, &mo, &PyTuple_Type, &values, &dir, &mode,
                        &PyArrayDescr_Type, &descr))
    return NULL;
  ModelObject *m;
  const kernel *k = loop_args(kind, mo, values, &m);
  if (k == NULL)
    return NULL;
  if ((size_t)PyDataType_ELSIZE(descr) != itemsize_of(kind, m->single)) {
    PyErr_SetString(PyExc_TypeError, "dtype is not the row of this kind");
    return NULL;
  }
  double d[KMAX_OPERANDS - 1];
  float f[KMAX_OPERANDS - 1];
  for (int i = 0; i < k->inputs; ++i)
    if (!scalar_of(PyTuple_GET_ITEM(values, i), m->single, &d[i], &f[i]))
      Py_RETURN_NONE;
  PyObject *out = new_row(descr);
  if (out == NULL)
    return NULL;
  char *data[KMAX_OPERANDS];
  ptrdiff_t stride[KMAX_OPERANDS] = {0, 0, 0, 0};
  for (int i = 0; i < k->inputs; ++i)
    data[i] = m->single ? (char *)&f[i] : (char *)&d[i];
  data[k->inputs] = PyArray_DATA((PyArrayObject *)out);
  uint32_t all = k->loop[m->single](m->model, data, stride, 1, dir, mode);
  return Py_BuildValue("(Nk)", out, (unsigned long)all);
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
    {"run", py_run, METH_VARARGS, "run(kind, model, inputs, dir, mode, out) -> flags OR"},
    {"point", py_point, METH_VARARGS,
     "point(kind, model, values, dir, mode, dtype) -> (row, flags OR) or None"},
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
  PyObject *np = PyImport_ImportModule("numpy");
  PyObject *rec = np != NULL ? PyObject_GetAttrString(np, "recarray") : NULL;
  Py_XDECREF(np);
  if (rec == NULL || !PyType_Check(rec)) {
    Py_XDECREF(rec);
    Py_DECREF(mod);
    return NULL;
  }
  recarray_type = (PyTypeObject *)rec;
  if (sk_fwsim_register(mod) < 0) {
    Py_DECREF(mod);
    return NULL;
  }
  if (PyModule_AddIntConstant(mod, "KIND_STATE", KIND_STATE) < 0 ||
      PyModule_AddIntConstant(mod, "KIND_RANGE", KIND_RANGE) < 0 ||
      PyModule_AddIntConstant(mod, "KIND_ENVELOPE", KIND_ENVELOPE) < 0 ||
      PyModule_AddIntConstant(mod, "KIND_PUSH_PULL", KIND_PUSH_PULL) < 0 ||
      PyModule_AddIntConstant(mod, "KIND_RESIDUALS", KIND_RESIDUALS) < 0 ||
      PyModule_AddIntConstant(mod, "KIND_INVERSE", KIND_INVERSE) < 0 ||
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
