/* _fwsim.h - the simulated motor controller of the sparky extension (_fwsim.c). */
#ifndef SPARKY_PY_FWSIM_H
#define SPARKY_PY_FWSIM_H

#include <Python.h>

/** Add SimCore, fw_param_table() and the protocol constants to mod; 0, or -1
 *  with a Python exception set. */
int sk_fwsim_register(PyObject *mod);

#endif
