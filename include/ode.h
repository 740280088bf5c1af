/* ode.h — the generic integrator: ẏ = f(t, y) of any dimension n, through ARKODE ERKStep
 * (adaptive 5(4), the tables of erk_table), for systems other than the gear job: the
 * Lyapunov module's state plus tangent vectors, and test systems.
 *
 * Each integrator owns its SUNContext, so one per thread.  It knows nothing of the model:
 * discontinuities in time (the rectangular mesh stiffness) are the caller's to stop at
 * (ode_advance never steps past tout) and to restart after (ode_reset).  With integ,
 * newton and nvector_kernels, the only module that includes SUNDIALS headers.
 */
#ifndef GS_ODE_H
#define GS_ODE_H

#include <stddef.h>

#include "status.h"

typedef struct ode_integrator ode_integrator;

/* ẏ = f(t, y); return 0, or non-zero for a failure (the integration stops). */
typedef int (*ode_rhs_fn)(void *user, double t, const double *y, double *dy);
/* Root functions g(t, y) (nroots of them) whose sign changes stop the integration. */
typedef int (*ode_root_fn)(void *user, double t, const double *y, double *g);

typedef struct {
    long steps;      /* accepted steps */
    long rejected;   /* steps rejected by the error test */
    long rhs_evals;  /* right-hand-side evaluations */
    long restarts;   /* ode_reset calls */
} ode_stats;

gs_status ode_create(ode_integrator **out, int n, char *err, size_t errlen);
void ode_free(ode_integrator *o);

/* Start at (t0, y0): error weights 1/(rtol |y_i| + atol_i) (atol: n entries, copied),
 * Butcher table table_choice (erk_table), at most max_steps steps per ode_advance, and
 * nroots root functions g (0 and NULL: none).  Counters start from zero. */
gs_status ode_start(ode_integrator *o, ode_rhs_fn f, void *user, int table_choice, double rtol, const double *atol,
                    double max_steps, int nroots, ode_root_fn g, double t0, const double *y0, char *err,
                    size_t errlen);

/* Integrate from the current time to tout exactly (a stop time: no right-hand side is
 * evaluated beyond tout), or to the first root of g before it; y (n entries) receives the
 * state there.  root_dirs (nroots entries, may be NULL) receives for each root function
 * +1 or −1 if it crossed zero rising or falling at the stop, else 0.  After a root the
 * step that found it lies beyond: continue with ode_reset. */
gs_status ode_advance(ode_integrator *o, double tout, double *y, int *root_dirs, char *err, size_t errlen);

/* Continue from the current time with the state y instead (a changed state, or a new
 * smooth piece of f): a fresh start that keeps the last step size as its first guess. */
gs_status ode_reset(ode_integrator *o, const double *y, char *err, size_t errlen);

double ode_time(const ode_integrator *o);
void ode_get_stats(const ode_integrator *o, ode_stats *stats);

#endif
