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
    /* Optional structure of ∂F/∂u (see newton_blocklu): block_lead > 0 and block_perm
     * (n entries) → the LU is done by blocks whenever the permuted upper-right block is
     * exactly zero (checked at every factorisation; dense otherwise). */
    size_t block_lead;
    const size_t *block_perm;
    /* Optional: factorise into this caller-owned newton_blocklu (initialised for this n;
     * then block_lead/block_perm are its own) and leave the last factorisation there —
     * the Jacobian at the last-but-one iterate — for the caller to reuse. */
    struct newton_blocklu *lu;
    /* 1: once converged, one more full Newton step with a fresh Jacobian (jac needed), kept
     * if it does not raise the residual: the answer is then converged to rounding rather
     * than just below fnorm_tol, for the price of one Jacobian and LU. */
    int polish;
} newton_options;

typedef struct {
    long iters;            /* nonlinear iterations */
    long f_evals;          /* residual evaluations (excluding those of a DQ Jacobian) */
    double fnorm;          /* final max |f_scale·F| */
    int converged;         /* fnorm ≤ fnorm_tol */
    int singular;          /* stopped because the Jacobian could not be factorised */
} newton_stats;

void newton_default_options(newton_options *o);

/* LU of a matrix A (n × n, column-major) that becomes block lower triangular under one
 * symmetric permutation: with B[k][l] = A[perm[k]][perm[l]] and a leading block of order
 * m, B = [B11 0; B21 B22].  Then A x = b is B11 x1 = b1, B22 x2 = b2 − B21 x1: two LUs of
 * orders m and n − m instead of one of order n (for m ≈ 0.6 n, a third of the flops).
 * Used for one-way coupled systems (the axial motion of MODEL.md §5 is driven by the
 * transverse one and never feeds back).  newton_blocklu_factor checks that B12 is exactly
 * zero and otherwise falls back to the dense LU of A, so a wrong structure costs speed,
 * never correctness.  m = 0 or perm = NULL: always dense. */
typedef struct newton_blocklu {
    size_t n, m;
    const size_t *perm;       /* perm[k]: the original index at permuted position k */
    double *a11, *a21, *a22;  /* the blocks of B, column-major (their LU factors) */
    double *full;             /* n × n: the dense fallback's LU */
    int *ipiv;                /* n */
    double *b;                /* n: permuted right side */
    int dense;                /* the last factorisation was dense */
    long factorizations;      /* successful ones so far */
} newton_blocklu;

/* 0, or −1 when out of memory (L is then safe to free). */
int newton_blocklu_init(newton_blocklu *L, size_t n, size_t m, const size_t *perm);
void newton_blocklu_free(newton_blocklu *L);
/* LAPACK dgetf2's info: 0 success, > 0 an exactly singular block. */
int newton_blocklu_factor(newton_blocklu *L, const double *A);
/* x ← A⁻¹ x after a successful factorisation. */
void newton_blocklu_solve(newton_blocklu *L, double *x);

/* Solve F(u) = 0 from the guess in u (overwritten with the last iterate).  jac NULL:
 * KINSOL's own difference-quotient Jacobian.  GS_OK only when fnorm ≤ fnorm_tol;
 * otherwise GS_ERR_SOLVER with a message naming KINSOL's return flag and the residual. */
gs_status newton_solve(size_t n, double *u, newton_fn f, newton_jac_fn jac, void *ctx,
                       const newton_options *opt, newton_stats *stats, char *err, size_t errlen);

#endif
