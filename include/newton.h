/* newton.h — a SUNDIALS-free interface to a damped Newton solver for F(u) = 0.
 *
 * Implemented in src/newton.c with SUNDIALS KINSOL (Newton with a line search and a
 * dense direct linear solver).  KINSOL is a SUNDIALS package, so by the project rule
 * (only solver wrappers include SUNDIALS headers) it lives in its own module: callers
 * such as the harmonic balance (hbm.c) see plain double arrays only.
 *
 * Scaling: KINSOL measures the residual as max_i |f_scale[i] · F_i| and steps as
 * max_i |u_scale[i] · Δu_i|, so give u_scale ≈ 1/(typical size of u_i) and
 * f_scale ≈ 1/(typical size of F_i) (NULL: all ones).
 *
 * One call creates and frees its own SUNContext and solver memory: a context serves one
 * solve, so concurrent calls from different threads are safe.
 */
#ifndef GS_NEWTON_H
#define GS_NEWTON_H

#include <stddef.h>

#include "status.h"

/* F(u): return 0 on success, > 0 for a recoverable failure (the line search backs off),
 * < 0 to stop. */
typedef int (*newton_fn)(void *ctx, const double *u, double *f);
/* ∂F/∂u at u (f = F(u) already evaluated), column-major: J[j·n + i] = ∂F_i/∂u_j.
 * Same return convention. */
typedef int (*newton_jac_fn)(void *ctx, const double *u, const double *f, double *J);

typedef struct {
    double fnorm_tol;      /* stop when max |f_scale·F| ≤ this */
    double step_tol;       /* stop (as stalled) when the scaled step falls below this */
    int max_iters;         /* Newton iterations */
    int line_search;       /* 1: KINSOL's global line search; 0: full Newton steps */
    double max_step;       /* largest scaled Newton step (0: KINSOL's default) */
    const double *u_scale; /* n entries or NULL */
    const double *f_scale; /* n entries or NULL */
} newton_options;

typedef struct {
    long iters;            /* nonlinear iterations */
    long f_evals;          /* residual evaluations (excluding those of a DQ Jacobian) */
    double fnorm;          /* final max |f_scale·F| */
    int converged;         /* fnorm ≤ fnorm_tol */
} newton_stats;

void newton_default_options(newton_options *o);

/* Solve F(u) = 0 from the guess in u (overwritten with the last iterate).  jac NULL:
 * KINSOL's own difference-quotient Jacobian.  GS_OK only when fnorm ≤ fnorm_tol;
 * otherwise GS_ERR_SOLVER with a message naming KINSOL's return flag and the residual. */
gs_status newton_solve(size_t n, double *u, newton_fn f, newton_jac_fn jac, void *ctx,
                       const newton_options *opt, newton_stats *stats, char *err, size_t errlen);

#endif
