/* newton.c — newton.h through SUNDIALS KINSOL 6.4.1 (see the header for the contract).
 *
 * Method: KINSOL's Newton iteration with a dense direct linear solver (LU by LAPACK
 * dgetf2/dgetrs behind the SUNLinearSolver interface, on a SUNDenseMatrix; by blocks when
 * the caller gives the structure, newton_blocklu) and, if asked, its global line search.  The
 * Jacobian is refreshed at every iteration (KINSetMaxSetupCalls(1)): the harmonic-balance
 * Jacobian of a dead-zone system changes abruptly when a contact switch moves past a
 * sample, and a stale one stalls the iteration.  KINSOL's messages are captured into the
 * caller's buffer instead of being printed (only cli/main print).
 */
#include "newton.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <kinsol/kinsol.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sunmatrix/sunmatrix_dense.h>

/* ---- a dense direct linear solver on LAPACK ----
 * Debian's SUNDIALS 6.4.1 is built without optimisation and without its LAPACK solver, so
 * its own dense LU (SUNDlsMat_denseGETRF) would dominate a harmonic-balance continuation;
 * this SUNLinearSolver does the same LU through LAPACK dgetf2/dgetrs. */
/* dgetf2 is LAPACK's unblocked LU (same partial pivoting as dgetrf): at the orders met here
 * (≤ a few hundred) with the reference BLAS it beats the blocked dgetrf, whose recursive
 * panels cost more calls than they save */
void dgetf2_(const int *m, const int *n, double *a, const int *lda, int *ipiv, int *info);
void dgetrs_(const char *trans, const int *n, const int *nrhs, const double *a, const int *lda, const int *ipiv,
             double *b, const int *ldb, int *info);

int newton_blocklu_init(newton_blocklu *L, size_t n, size_t m, const size_t *perm)
{
    memset(L, 0, sizeof *L);
    L->n = n;
    L->m = (perm && m < n) ? m : 0;
    L->perm = perm;
    const size_t r = n - L->m;
    L->full = malloc(n * n * sizeof *L->full);
    L->ipiv = malloc(n * sizeof *L->ipiv);
    L->b = malloc(n * sizeof *L->b);
    if (L->m > 0) {
        L->a11 = malloc(L->m * L->m * sizeof *L->a11);
        L->a21 = malloc(r * L->m * sizeof *L->a21);
        L->a22 = malloc(r * r * sizeof *L->a22);
    }
    if (!L->full || !L->ipiv || !L->b || (L->m > 0 && (!L->a11 || !L->a21 || !L->a22))) {
        newton_blocklu_free(L);
        return -1;
    }
    return 0;
}

void newton_blocklu_free(newton_blocklu *L)
{
    free(L->a11);
    free(L->a21);
    free(L->a22);
    free(L->full);
    free(L->ipiv);
    free(L->b);
    memset(L, 0, sizeof *L);
}

int newton_blocklu_factor(newton_blocklu *L, const double *A)
{
    const size_t n = L->n, m = L->m, r = n - m;
    const size_t *p = L->perm;
    int info = 0;
    L->dense = 1;
    if (m > 0) {
        L->dense = 0;
        for (size_t l = m; l < n && !L->dense; l++)
            for (size_t k = 0; k < m; k++)
                if (A[p[l] * n + p[k]] != 0.0) {
                    L->dense = 1;
                    break;
                }
    }
    if (L->dense) {
        const int ni = (int)n;
        memcpy(L->full, A, n * n * sizeof *A);
        dgetf2_(&ni, &ni, L->full, &ni, L->ipiv, &info);
        if (info == 0) L->factorizations++;
        return info;
    }
    for (size_t l = 0; l < m; l++) {
        const double *col = A + p[l] * n;
        for (size_t k = 0; k < m; k++) L->a11[l * m + k] = col[p[k]];
        for (size_t k = 0; k < r; k++) L->a21[l * r + k] = col[p[m + k]];
    }
    for (size_t l = 0; l < r; l++) {
        const double *col = A + p[m + l] * n;
        for (size_t k = 0; k < r; k++) L->a22[l * r + k] = col[p[m + k]];
    }
    const int mi = (int)m, ri = (int)r;
    dgetf2_(&mi, &mi, L->a11, &mi, L->ipiv, &info);
    if (info != 0) return info;
    dgetf2_(&ri, &ri, L->a22, &ri, L->ipiv + m, &info);
    if (info == 0) L->factorizations++;
    return info > 0 ? info + mi : info;
}

void newton_blocklu_solve(newton_blocklu *L, double *x)
{
    const size_t n = L->n, m = L->m, r = n - m;
    const int one = 1;
    int info = 0;
    if (L->dense) {
        const int ni = (int)n;
        dgetrs_("N", &ni, &one, L->full, &ni, L->ipiv, x, &ni, &info);
        return;
    }
    const size_t *p = L->perm;
    double *b = L->b;
    for (size_t k = 0; k < n; k++) b[k] = x[p[k]];
    const int mi = (int)m, ri = (int)r;
    dgetrs_("N", &mi, &one, L->a11, &mi, L->ipiv, b, &mi, &info);
    for (size_t l = 0; l < m; l++) {
        const double bl = b[l];
        if (bl == 0.0) continue;
        const double *col = L->a21 + l * r;
        for (size_t k = 0; k < r; k++) b[m + k] -= col[k] * bl;
    }
    dgetrs_("N", &ri, &one, L->a22, &ri, L->ipiv + m, b + m, &ri, &info);
    for (size_t k = 0; k < n; k++) x[p[k]] = b[k];
}

typedef struct {
    newton_blocklu own;
    newton_blocklu *bl;       /* &own or the caller's (newton_options.lu) */
    sunindextype last_flag;
} lapack_ls;

static SUNLinearSolver_Type lapack_gettype(SUNLinearSolver S)
{
    (void)S;
    return SUNLINEARSOLVER_DIRECT;
}

static int lapack_initialize(SUNLinearSolver S)
{
    ((lapack_ls *)S->content)->last_flag = 0;
    return SUNLS_SUCCESS;
}

static int lapack_setup(SUNLinearSolver S, SUNMatrix A)
{
    lapack_ls *c = S->content;
    const int info = newton_blocklu_factor(c->bl, SUNDenseMatrix_Data(A));
    c->last_flag = info;
    /* a singular matrix is recoverable for KINSOL (it may retry with a fresh Jacobian) */
    return info < 0 ? SUNLS_ILL_INPUT : info > 0 ? SUNLS_LUFACT_FAIL : SUNLS_SUCCESS;
}

static int lapack_solve(SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b, realtype tol)
{
    (void)A;
    (void)tol;
    lapack_ls *c = S->content;
    N_VScale(1.0, b, x);
    newton_blocklu_solve(c->bl, N_VGetArrayPointer(x));
    c->last_flag = 0;
    return SUNLS_SUCCESS;
}

static sunindextype lapack_lastflag(SUNLinearSolver S) { return ((lapack_ls *)S->content)->last_flag; }

static int lapack_free(SUNLinearSolver S)
{
    if (!S) return SUNLS_SUCCESS;
    lapack_ls *c = S->content;
    if (c) {
        newton_blocklu_free(&c->own);
        free(c);
    }
    S->content = NULL;
    SUNLinSolFreeEmpty(S);
    return SUNLS_SUCCESS;
}

static SUNLinearSolver lapack_dense(size_t n, size_t m, const size_t *perm, newton_blocklu *ext, SUNContext sctx)
{
    SUNLinearSolver S = SUNLinSolNewEmpty(sctx);
    if (!S) return NULL;
    lapack_ls *c = calloc(1, sizeof *c);
    S->content = c;
    S->ops->gettype = lapack_gettype;
    S->ops->initialize = lapack_initialize;
    S->ops->setup = lapack_setup;
    S->ops->solve = lapack_solve;
    S->ops->lastflag = lapack_lastflag;
    S->ops->free = lapack_free;
    if (!c || (!ext && newton_blocklu_init(&c->own, n, m, perm) != 0) || (ext && ext->n != n)) {
        lapack_free(S);
        return NULL;
    }
    c->bl = ext ? ext : &c->own;
    return S;
}

typedef struct {
    newton_fn f;
    newton_jac_fn jac;
    void *ctx;
    size_t n;
    long f_evals;
    char kin_msg[256];
} newton_call;

void newton_default_options(newton_options *o)
{
    memset(o, 0, sizeof *o);
    o->fnorm_tol = 1e-10;
    o->step_tol = 1e-14;
    o->max_iters = 50;
    o->line_search = 1;
}

static int sys_fn(N_Vector u, N_Vector fval, void *user)
{
    newton_call *c = user;
    c->f_evals++;
    int rc = c->f(c->ctx, N_VGetArrayPointer(u), N_VGetArrayPointer(fval));
    return rc < 0 ? -1 : rc;
}

static int jac_fn(N_Vector u, N_Vector fu, SUNMatrix J, void *user, N_Vector t1, N_Vector t2)
{
    (void)t1;
    (void)t2;
    newton_call *c = user;
    /* SUNDenseMatrix stores columns contiguously: element (i, j) at j·n + i, the layout
     * newton_jac_fn promises */
    int rc = c->jac(c->ctx, N_VGetArrayPointer(u), N_VGetArrayPointer(fu), SUNDenseMatrix_Data(J));
    return rc < 0 ? -1 : rc;
}

static void err_handler(int code, const char *module, const char *function, char *msg, void *user)
{
    newton_call *c = user;
    snprintf(c->kin_msg, sizeof c->kin_msg, "%s %s (%d): %s", module, function, code, msg);
}

/* newton_options.polish: u ← u − J(u)⁻¹ F(u), kept if max |f_scale·F| does not grow.
 * Jd: n × n storage; bl: the factorisation to use.  0 if kept, 1 if not (a failed
 * evaluation or factorisation included), −1 out of memory. */
static int polish_step(size_t n, double *u, newton_fn f, newton_jac_fn jac, void *ctx, newton_blocklu *bl, double *Jd,
                       const double *fscale, double *fnorm)
{
    double *r = malloc(2 * n * sizeof *r);
    if (!r) return -1;
    double *u1 = r + n;
    int rc = 1;
    if (f(ctx, u, r) == 0 && jac(ctx, u, r, Jd) == 0 && newton_blocklu_factor(bl, Jd) == 0) {
        newton_blocklu_solve(bl, r);
        for (size_t i = 0; i < n; i++) u1[i] = u[i] - r[i];
        if (f(ctx, u1, r) == 0) {
            double fn = 0;
            for (size_t i = 0; i < n; i++) fn = fmax(fn, fabs(fscale[i] * r[i]));
            if (fn <= *fnorm) {
                memcpy(u, u1, n * sizeof *u);
                *fnorm = fn;
                rc = 0;
            }
        }
    }
    free(r);
    return rc;
}

/* The SUNDIALS objects of one newton_solve, and where setting them up failed. */
typedef struct {
    newton_call call; /* KINSOL's user data */
    SUNContext sctx;
    N_Vector uu, us, fs; /* the iterate (the caller's array), the scalings of u and F */
    SUNMatrix J;
    SUNLinearSolver LS;
    void *kin;
    const char *what; /* the call that failed */
    int flag;         /* its return flag (0: none) */
} newton_solver;

static gs_status setup_failure(const newton_solver *s, gs_status st, char *err, size_t errlen)
{
    return gs_fail(err, errlen, st, "newton: %s failed (flag %d)%s%s", s->what, s->flag,
                   s->call.kin_msg[0] ? ": " : "", s->call.kin_msg);
}

/* The context, vectors, matrix, linear solver and KINSOL memory of a solve on u (wrapped:
 * the solution lands in u), with the scalings of opt. */
static gs_status solver_create(newton_solver *s, size_t n, double *u, const newton_options *opt, char *err,
                               size_t errlen)
{
    if (SUNContext_Create(NULL, &s->sctx) != 0) {
        s->sctx = NULL;
        s->what = "SUNContext_Create";
        return setup_failure(s, GS_ERR_SOLVER, err, errlen);
    }
    const sunindextype N = (sunindextype)n;
    s->uu = N_VMake_Serial(N, u, s->sctx);
    s->us = N_VNew_Serial(N, s->sctx);
    s->fs = N_VNew_Serial(N, s->sctx);
    s->J = SUNDenseMatrix(N, N, s->sctx);
    if (!s->uu || !s->us || !s->fs || !s->J) {
        s->what = "vectors";
        return setup_failure(s, GS_ERR_NOMEM, err, errlen);
    }
    s->LS = lapack_dense(n, opt->block_perm ? opt->block_lead : 0, opt->block_perm, opt->lu, s->sctx);
    s->kin = KINCreate(s->sctx);
    if (!s->LS || !s->kin) {
        s->what = "KINCreate";
        return setup_failure(s, GS_ERR_NOMEM, err, errlen);
    }
    double *usd = N_VGetArrayPointer(s->us), *fsd = N_VGetArrayPointer(s->fs);
    for (size_t i = 0; i < n; i++) {
        usd[i] = opt->u_scale ? opt->u_scale[i] : 1.0;
        fsd[i] = opt->f_scale ? opt->f_scale[i] : 1.0;
    }
    return GS_OK;
}

/* A KINSOL call that must return KIN_SUCCESS: else the solve fails, naming it. */
#define KIN_SET(fn, ...)                                                              \
    do {                                                                              \
        if ((s->flag = fn(__VA_ARGS__)) != KIN_SUCCESS) {                             \
            s->what = #fn;                                                            \
            return setup_failure(s, GS_ERR_SOLVER, err, errlen);                      \
        }                                                                             \
    } while (0)

/* KINSOL's settings: the system, its Jacobian (or KINSOL's difference quotients), a fresh
 * Jacobian every iteration (see the top of the file) and the tolerances of opt. */
static gs_status solver_configure(newton_solver *s, const newton_options *opt, char *err, size_t errlen)
{
    void *kin = s->kin;
    KIN_SET(KINInit, kin, sys_fn, s->uu);
    KIN_SET(KINSetErrHandlerFn, kin, err_handler, &s->call);
    KIN_SET(KINSetUserData, kin, &s->call);
    KIN_SET(KINSetLinearSolver, kin, s->LS, s->J);
    if (s->call.jac) KIN_SET(KINSetJacFn, kin, jac_fn);
    KIN_SET(KINSetMaxSetupCalls, kin, 1);
    KIN_SET(KINSetFuncNormTol, kin, opt->fnorm_tol);
    KIN_SET(KINSetScaledStepTol, kin, opt->step_tol);
    KIN_SET(KINSetNumMaxIters, kin, opt->max_iters);
    if (opt->max_step > 0) KIN_SET(KINSetMaxNewtonStep, kin, opt->max_step);
    return GS_OK;
}

/* max |f_scale·F(u)|, for an initial guess that KINSOL accepted without reporting its
 * norm; NAN if F cannot be evaluated there. */
static double initial_guess_norm(const newton_solver *s, size_t n, const double *u)
{
    double fnorm = NAN;
    const double *fv = N_VGetArrayPointer(s->fs);
    N_Vector fu = N_VNew_Serial((sunindextype)n, s->sctx);
    if (fu && s->call.f(s->call.ctx, u, N_VGetArrayPointer(fu)) == 0) {
        fnorm = 0;
        const double *fd = N_VGetArrayPointer(fu);
        for (size_t i = 0; i < n; i++) fnorm = fmax(fnorm, fabs(fd[i] * fv[i]));
    }
    if (fu) N_VDestroy(fu);
    return fnorm;
}

/* KINSol from u, the polishing step if asked, the statistics and the verdict. */
static gs_status solver_run(newton_solver *s, size_t n, double *u, const newton_options *opt, newton_stats *stats,
                            char *err, size_t errlen)
{
    const newton_call *c = &s->call;
    const int flag = KINSol(s->kin, s->uu, opt->line_search ? KIN_LINESEARCH : KIN_NONE, s->us, s->fs);
    long iters = 0;
    double fnorm = NAN;
    KIN_SET(KINGetNumNonlinSolvIters, s->kin, &iters);
    KIN_SET(KINGetFuncNorm, s->kin, &fnorm);
    stats->iters = iters;
    stats->f_evals = c->f_evals;
    if (flag == KIN_INITIAL_GUESS_OK || iters == 0) {
        /* KINSOL does not report the norm of an accepted initial guess: measure it */
        const double measured = initial_guess_norm(s, n, u);
        if (!isnan(measured)) fnorm = measured;
    }
    if (flag >= 0 && fnorm <= opt->fnorm_tol && opt->polish && c->jac) {
        const int rc = polish_step(n, u, c->f, c->jac, c->ctx, ((lapack_ls *)s->LS->content)->bl,
                                   SUNDenseMatrix_Data(s->J), N_VGetArrayPointer(s->fs), &fnorm);
        if (rc < 0) return gs_fail(err, errlen, GS_ERR_NOMEM, "newton: the polishing step failed");
    }
    stats->fnorm = fnorm;
    stats->converged = fnorm <= opt->fnorm_tol;
    stats->singular = flag == KIN_LSETUP_FAIL;
    if (flag >= 0 && stats->converged) return GS_OK;
    char *name = KINGetReturnFlagName(flag); /* malloc'd by KINSOL */
    gs_status st = gs_fail(err, errlen, GS_ERR_SOLVER,
                           "newton: KINSol returned %s after %ld iterations, residual %.3g (tolerance %.3g)%s%s",
                           name ? name : "?", iters, fnorm, opt->fnorm_tol, c->kin_msg[0] ? ": " : "", c->kin_msg);
    free(name);
    return st;
}

static void solver_free(newton_solver *s)
{
    if (s->kin) KINFree(&s->kin);
    if (s->LS) SUNLinSolFree(s->LS);
    if (s->J) SUNMatDestroy(s->J);
    if (s->fs) N_VDestroy(s->fs);
    if (s->us) N_VDestroy(s->us);
    if (s->uu) N_VDestroy(s->uu);
    if (s->sctx) SUNContext_Free(&s->sctx);
}

gs_status newton_solve(size_t n, double *u, newton_fn f, newton_jac_fn jac, void *ctx,
                       const newton_options *opt, newton_stats *stats, char *err, size_t errlen)
{
    memset(stats, 0, sizeof *stats);
    stats->fnorm = NAN;
    if (n == 0) return gs_fail(err, errlen, GS_ERR_INTERNAL, "newton: empty system");
    newton_solver s = {.call = {.f = f, .jac = jac, .ctx = ctx, .n = n}};
    gs_status st = solver_create(&s, n, u, opt, err, errlen);
    if (st == GS_OK) st = solver_configure(&s, opt, err, errlen);
    if (st == GS_OK) st = solver_run(&s, n, u, opt, stats, err, errlen);
    solver_free(&s);
    return st;
}
