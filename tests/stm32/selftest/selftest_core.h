/* selftest_core.h - the firmware core's tick on the emulated MCU, compared
 * with the host (see selftest_core.c). */
#ifndef SELFTEST_CORE_H
#define SELFTEST_CORE_H

typedef void (*selftest_check_fn)(int ok, const char *what, const char *detail);

/** Run the scripted frame sequence through the core and report checks. */
void selftest_core(selftest_check_fn check);

/** Under -icount (called by icount_run after calibration): print the core
 *  tick's instruction counts; 0 if they meet their checks. */
int selftest_core_icount(void);

#endif
