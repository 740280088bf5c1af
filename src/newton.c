/* newton.c — newton.h through SUNDIALS KINSOL 6.4.1 (see the header for the contract).
 *
 * Method: KINSOL's Newton iteration with a dense direct linear solver
 * (SUNLinSol_Dense on a SUNDenseMatrix) and, if asked, its global line search.  The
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
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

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

gs_status newton_solve(size_t n, double *u, newton_fn f, newton_jac_fn jac, void *ctx,
                       const newton_options *opt, newton_stats *stats, char *err, size_t errlen)
{
    newton_call call = {.f = f, .jac = jac, .ctx = ctx, .n = n};
    memset(stats, 0, sizeof *stats);
    stats->fnorm = NAN;
    SUNContext sctx = NULL;
    N_Vector uu = NULL, us = NULL, fs = NULL;
    SUNMatrix J = NULL;
    SUNLinearSolver LS = NULL;
    void *kin = NULL;
    gs_status st = GS_OK;
    const char *what = NULL;
    int flag = 0;

    if (n == 0) return gs_fail(err, errlen, GS_ERR_INTERNAL, "newton: empty system");
    if (SUNContext_Create(NULL, &sctx) != 0) {
        sctx = NULL;
        what = "SUNContext_Create";
        goto fail;
    }
    const sunindextype N = (sunindextype)n;
    uu = N_VMake_Serial(N, u, sctx); /* wraps the caller's array: the solution lands in u */
    us = N_VNew_Serial(N, sctx);
    fs = N_VNew_Serial(N, sctx);
    J = SUNDenseMatrix(N, N, sctx);
    if (!uu || !us || !fs || !J) {
        st = GS_ERR_NOMEM;
        what = "vectors";
        goto fail;
    }
    LS = SUNLinSol_Dense(uu, J, sctx);
    kin = KINCreate(sctx);
    if (!LS || !kin) {
        st = GS_ERR_NOMEM;
        what = "KINCreate";
        goto fail;
    }
    double *usd = N_VGetArrayPointer(us), *fsd = N_VGetArrayPointer(fs);
    for (size_t i = 0; i < n; i++) {
        usd[i] = opt->u_scale ? opt->u_scale[i] : 1.0;
        fsd[i] = opt->f_scale ? opt->f_scale[i] : 1.0;
    }
    if ((flag = KINInit(kin, sys_fn, uu)) != KIN_SUCCESS) { what = "KINInit"; goto fail; }
    if ((flag = KINSetErrHandlerFn(kin, err_handler, &call)) != KIN_SUCCESS) { what = "KINSetErrHandlerFn"; goto fail; }
    if ((flag = KINSetUserData(kin, &call)) != KIN_SUCCESS) { what = "KINSetUserData"; goto fail; }
    if ((flag = KINSetLinearSolver(kin, LS, J)) != KIN_SUCCESS) { what = "KINSetLinearSolver"; goto fail; }
    if (jac && (flag = KINSetJacFn(kin, jac_fn)) != KIN_SUCCESS) { what = "KINSetJacFn"; goto fail; }
    if ((flag = KINSetMaxSetupCalls(kin, 1)) != KIN_SUCCESS) { what = "KINSetMaxSetupCalls"; goto fail; }
    if ((flag = KINSetFuncNormTol(kin, opt->fnorm_tol)) != KIN_SUCCESS) { what = "KINSetFuncNormTol"; goto fail; }
    if ((flag = KINSetScaledStepTol(kin, opt->step_tol)) != KIN_SUCCESS) { what = "KINSetScaledStepTol"; goto fail; }
    if ((flag = KINSetNumMaxIters(kin, opt->max_iters)) != KIN_SUCCESS) { what = "KINSetNumMaxIters"; goto fail; }
    if (opt->max_step > 0 && (flag = KINSetMaxNewtonStep(kin, opt->max_step)) != KIN_SUCCESS) {
        what = "KINSetMaxNewtonStep";
        goto fail;
    }

    flag = KINSol(kin, uu, opt->line_search ? KIN_LINESEARCH : KIN_NONE, us, fs);
    long iters = 0;
    double fnorm = NAN;
    KINGetNumNonlinSolvIters(kin, &iters);
    KINGetFuncNorm(kin, &fnorm);
    stats->iters = iters;
    stats->f_evals = call.f_evals;
    if (flag == KIN_INITIAL_GUESS_OK || iters == 0) {
        /* KINSOL does not report the norm of an accepted initial guess: measure it */
        const double *fv = N_VGetArrayPointer(fs);
        N_Vector fu = N_VNew_Serial(N, sctx);
        if (fu && f(ctx, u, N_VGetArrayPointer(fu)) == 0) {
            fnorm = 0;
            const double *fd = N_VGetArrayPointer(fu);
            for (size_t i = 0; i < n; i++) fnorm = fmax(fnorm, fabs(fd[i] * fv[i]));
        }
        if (fu) N_VDestroy(fu);
    }
    stats->fnorm = fnorm;
    stats->converged = fnorm <= opt->fnorm_tol;
    if (flag < 0 || !stats->converged) {
        char *name = KINGetReturnFlagName(flag); /* malloc'd by KINSOL */
        st = gs_fail(err, errlen, GS_ERR_SOLVER, "newton: KINSol returned %s after %ld iterations, residual %.3g (tolerance %.3g)%s%s",
                     name ? name : "?", iters, fnorm, opt->fnorm_tol, call.kin_msg[0] ? ": " : "", call.kin_msg);
        free(name);
    }
    goto done;

fail:
    if (st == GS_OK) st = GS_ERR_SOLVER;
    gs_fail(err, errlen, st, "newton: %s failed (flag %d)%s%s", what, flag, call.kin_msg[0] ? ": " : "", call.kin_msg);
done:
    if (kin) KINFree(&kin);
    if (LS) SUNLinSolFree(LS);
    if (J) SUNMatDestroy(J);
    if (fs) N_VDestroy(fs);
    if (us) N_VDestroy(us);
    if (uu) N_VDestroy(uu);
    if (sctx) SUNContext_Free(&sctx);
    return st;
}
