/* integ.h — the integrator wrapper: the model of model.h integrated through SUNDIALS.
 *
 * With ode, newton and nvector_kernels, the only modules that include SUNDIALS headers.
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

#endif
