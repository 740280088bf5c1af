/* sundials_info.h — which SUNDIALS the program runs on, for `gearsweep --version` and every
 * manifest.json: the version the library itself reports, the shared object loaded at run
 * time, and what the build linked (where it came from, its C flags where they can be
 * known).  Debian's libsundials-dev is built without optimisation and costs every job
 * about 1.4× (results/bench/README.md), so a result records which one produced it.
 *
 * No SUNDIALS types here: the manifest writer reads this without knowing the solver.
 */
#ifndef GS_SUNDIALS_INFO_H
#define GS_SUNDIALS_INFO_H

#include <stddef.h>

typedef struct {
    char version[32];    /* SUNDIALSGetVersion of the library loaded, e.g. "6.4.1" */
    char library[1024];  /* the ARKODE shared object loaded ("" if linked statically or unknown) */
    const char *origin;  /* the SUNDIALS the build linked: Debian's package, a SUNDIALS_DIR, … */
    const char *cflags;  /* its C flags, "unknown" where they cannot be known */
    int linked;          /* 1: the library loaded is the one the build linked (so origin and
                          * cflags describe it); 0: another one (LD_LIBRARY_PATH, a moved
                          * prefix), whose flags are unknown */
} sundials_info;

/* Fill *info (nothing can fail: what cannot be found is left "" or "unknown"). */
void sundials_info_get(sundials_info *info);

/* One line for --version: "SUNDIALS 6.4.1, LIBRARY (ORIGIN; C flags CFLAGS)". */
void sundials_info_line(const sundials_info *info, char *out, size_t n);

#endif
