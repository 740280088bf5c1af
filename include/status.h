/* status.h — the one list of gearsweep's error codes and their messages.
 *
 * Every function that can fail returns a gs_status and, where it has more to say,
 * fills a caller-owned message buffer.  Only main() prints and exits.  The codes and
 * their default texts come from one X-macro so they cannot drift apart.
 */
#ifndef GS_STATUS_H
#define GS_STATUS_H

#include <stddef.h>

/* X(code, exit code of the CLI, short name used in CSV `status` columns, text) */
#define GS_STATUS_LIST(X)                                                        \
    X(GS_OK,           0, "ok",          "success")                              \
    X(GS_ERR_INPUT,    2, "bad_input",   "invalid input")                        \
    X(GS_ERR_IO,       1, "io_error",    "file input/output failed")             \
    X(GS_ERR_NOMEM,    1, "no_memory",   "out of memory")                        \
    X(GS_ERR_SOLVER,   1, "solver_error","the integrator failed")                \
    X(GS_ERR_NAN,      1, "nan",         "the solution became NaN or infinite")  \
    X(GS_ERR_STEPS,    1, "step_limit",  "the step limit was reached")           \
    X(GS_ERR_EXISTS,   2, "exists",      "output exists (use --force)")          \
    X(GS_ERR_INTERNAL, 1, "internal",    "internal error")                       \
    X(GS_INTERRUPTED,130, "interrupted", "interrupted by a signal")

typedef enum {
#define GS_STATUS_ENUM(code, exitcode, name, text) code,
    GS_STATUS_LIST(GS_STATUS_ENUM)
#undef GS_STATUS_ENUM
    GS_STATUS_COUNT
} gs_status;

/* Short, stable, machine-readable name ("ok", "nan", ...). */
const char *gs_status_name(gs_status s);
/* One-line default description. */
const char *gs_status_text(gs_status s);
/* Process exit code main() uses for this status. */
int gs_status_exit_code(gs_status s);

/* printf-style helper: writes into err (if non-NULL) and returns s, so that a failure
 * path reads `return gs_fail(err, errlen, GS_ERR_INPUT, "...", ...);`. */
gs_status gs_fail(char *err, size_t errlen, gs_status s, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

#endif
