/* sundials_info.c — sundials_info.h: the version from the library (SUNDIALSGetVersion), the
 * shared object from the dynamic loader (dladdr on an ARKODE function), and what the build
 * linked from $(BUILD)/sundials_build.h, which scripts/sundials_config.sh writes. */
#include "sundials_info.h"

#include <dlfcn.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <arkode/arkode_erkstep.h>
#include <sundials/sundials_version.h>

#include "sundials_build.h"

/* Whether the directory of the file at path is dir, both resolved (symbolic links, /lib
 * against /usr/lib). */
static int in_directory(const char *path, const char *dir)
{
    char file[PATH_MAX], want[PATH_MAX];
    if (!realpath(path, file) || !realpath(dir, want)) return 0;
    char *slash = strrchr(file, '/');
    if (!slash) return 0;
    *slash = '\0';
    return strcmp(file, want) == 0;
}

void sundials_info_get(sundials_info *info)
{
    memset(info, 0, sizeof *info);
    if (SUNDIALSGetVersion(info->version, (int)sizeof info->version) != 0) snprintf(info->version, sizeof info->version, "?");
    info->origin = GS_SUNDIALS_ORIGIN;
    info->cflags = GS_SUNDIALS_CFLAGS;
    /* the object that holds ERKStepEvolve is the ARKODE library the integrator calls */
    Dl_info dl;
    void *fn;
    int (*evolve)(void *, realtype, N_Vector, realtype *, int) = ERKStepEvolve;
    memcpy(&fn, &evolve, sizeof fn); /* a function's address as a data pointer (POSIX dladdr) */
    char self[PATH_MAX];
    const ssize_t len = readlink("/proc/self/exe", self, sizeof self - 1);
    self[len > 0 ? len : 0] = '\0';
    if (dladdr(fn, &dl) && dl.dli_fname && dl.dli_fname[0]) {
        char resolved[PATH_MAX];
        const char *name = realpath(dl.dli_fname, resolved) ? resolved : dl.dli_fname;
        if (strcmp(name, self) != 0) snprintf(info->library, sizeof info->library, "%s", dl.dli_fname);
    }
    /* statically linked: the build's own; else the loaded object must be in the linked directory */
    info->linked = info->library[0] == '\0' || in_directory(info->library, GS_SUNDIALS_LIBDIR);
}

void sundials_info_line(const sundials_info *info, char *out, size_t n)
{
    if (info->linked)
        snprintf(out, n, "SUNDIALS %s, %s (%s; C flags %s)", info->version,
                 info->library[0] ? info->library : "linked statically", info->origin, info->cflags);
    else
        snprintf(out, n, "SUNDIALS %s, %s (not the one the build linked, %s: C flags unknown)", info->version,
                 info->library, info->origin);
}
