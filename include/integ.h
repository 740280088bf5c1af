/* integ.h — the integrator wrapper: the model of model.h integrated through SUNDIALS.
 *
 * With newton and nvector_kernels, the only modules that include SUNDIALS headers.
 * Methods (MODEL.md run keys):
 *   erk — ARKODE ERKStep, adaptive, 5(4) pair: Cash–Karp (default) or Dormand–Prince (erk_table);
 *   bdf — CVODE BDF with a dense direct linear solver, for stiff parameter sets;
 *   rk4 — ERKStep held at a fixed step with the classical RK4 table (the paper's method).
 *
 * One workspace per thread: it owns its SUNContext, vectors and solver memory, created
 * once and re-initialised for every job.  The integration reports itself step by step
 * to a caller-given segment callback which may evaluate the continuous (dense) solution
 * anywhere on the segment; that is how observers find extrema and samples without the
 * integrator knowing what they are for.
 */
#ifndef GS_INTEG_H
#define GS_INTEG_H

#include <stddef.h>

#include "model.h"
#include "status.h"

typedef struct integ_workspace integ_workspace;

/* What the integration cost. */
typedef struct {
    long steps;          /* accepted steps */
    long rejected;       /* steps rejected by the error test */
    long rhs_evals;      /* the solver's right-hand-side evaluations (incl. difference-quotient
                          * Jacobians; not the dense output's one per (re)start) */
    long switch_restarts;/* restarts at located clearance switches */
    long jump_restarts;  /* restarts at rectangular stiffness jumps */
} integ_stats;

/* Segment callback: the solution is known on [t0, t1] (one accepted step, or the part
 * of it up to a switch); s1 is the state at t1.  Return 0 to go on, 1 to stop the
 * integration here (success), or a negative value to abort (GS_ERR_INTERNAL). */
typedef int (*integ_segment_fn)(void *ctx, const integ_workspace *ws, double t0, double t1,
                                const double *s1);

gs_status integ_workspace_create(integ_workspace **ws, char *err, size_t errlen);
void integ_workspace_free(integ_workspace *ws);

/* The continuous solution at t inside the current segment (callbacks only): for each
 * coordinate the quintic Hermite polynomial through its value, velocity and acceleration
 * at both ends of the step, and its derivative for the velocities (integ.c, "dense
 * output").  GS_ERR_SOLVER for a t outside the segment. */
gs_status integ_dense_state(const integ_workspace *ws, double t, double *s);

/* Just coordinate i (0 … MODEL_DOF−1) and its velocity at t inside the current segment,
 * on the same polynomial: what a root search on one velocity needs (no range check). */
void integ_dense_coordinate(const integ_workspace *ws, int i, double t, double *q, double *v);

/* The current segment's length (the step). */
double integ_segment_length(const integ_workspace *ws);

/* Integrate from (t0, s0) to t_end (or until the callback stops it).  s_final (may be
 * NULL) receives the state where the integration ended, *t_final (may be NULL) its time. */
gs_status integ_run(integ_workspace *ws, const gear_model *m, const run_options *opt,
                    double t0, const double *s0, double t_end,
                    integ_segment_fn on_segment, void *ctx,
                    double *s_final, double *t_final, integ_stats *stats,
                    char *err, size_t errlen);

/* ---- generic integrator ----
 *
 * ẏ = f(t, y) of any dimension n, through ARKODE ERKStep (adaptive 5(4), the tables of
 * erk_table), for systems other than the gear job: the Lyapunov module's state plus
 * tangent vectors, and test systems.  Each integrator owns its SUNContext, so one per
 * thread.  It knows nothing of the model: discontinuities in time (the rectangular mesh
 * stiffness) are the caller's to stop at (ode_advance never steps past tout) and to
 * restart after (ode_reset). */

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
