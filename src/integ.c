/* integ.c — SUNDIALS (6.4.1) behind integ.h.
 *
 * Why the loop looks the way it does:
 *  - The solver runs in one-step mode so that every accepted step is handed to the
 *    segment callback with a valid dense interpolant (extrema, samples, Poincaré points).
 *  - The dead zones of MODEL.md §4 make the acceleration kink where u = ±h.  A step
 *    across a kink loses the method's order and tends to be rejected; with
 *    switch_roots = true the switch is located by SUNDIALS' rootfinding on u ∓ h and the
 *    integrator is restarted there (ERKStepReset / CVodeReInit), keeping the last step
 *    size as the first guess so the restart is cheap.
 *  - The rectangular mesh stiffness jumps at known times: the integration stops there
 *    (stop time) and restarts, and the right-hand side holds the stiffness of the current
 *    piece fixed, so no step ever straddles a jump.
 */
#include "integ.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

struct integ_workspace {
    SUNContext ctx;
    N_Vector y, atol, dky;
    void *erk_mem;
    void *cvode_mem;
    SUNMatrix A;
    SUNLinearSolver LS;
    ARKodeButcherTable rk4_table;
    int cvode_initialised;
    int active_method;          /* method of the job in progress */
    const gear_model *model;    /* the job in progress */
    double k_segment;           /* rectangular: stiffness of the current piece */
    int hold_stiffness;         /* 1 for the rectangular shape */
    char solver_msg[256];       /* last message of SUNDIALS' error handler */
};

/* ---- right-hand side and switching functions, as SUNDIALS wants them ---- */

static int rhs(realtype t, N_Vector y, N_Vector ydot, void *user_data)
{
    integ_workspace *ws = user_data;
    const double k_m = ws->hold_stiffness ? ws->k_segment : model_mesh_stiffness(ws->model, t);
    model_rhs_k(ws->model, t, k_m, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
    return 0;
}

static int switches(realtype t, N_Vector y, realtype *g, void *user_data)
{
    integ_workspace *ws = user_data;
    model_switch_functions(ws->model, t, N_VGetArrayPointer(y), g);
    return 0;
}

static void keep_erk_message(int code, const char *module, const char *function, char *msg, void *data)
{
    (void)code;
    integ_workspace *ws = data;
    snprintf(ws->solver_msg, sizeof ws->solver_msg, "%s/%s: %s", module, function, msg);
}

static void keep_cvode_message(int code, const char *module, const char *function, char *msg, void *data)
{
    keep_erk_message(code, module, function, msg, data);
}

/* ---- workspace ---- */

gs_status integ_workspace_create(integ_workspace **out, char *err, size_t errlen)
{
    integ_workspace *ws = calloc(1, sizeof *ws);
    if (!ws) return gs_fail(err, errlen, GS_ERR_NOMEM, "integrator workspace: out of memory");
    *out = ws;
    if (SUNContext_Create(NULL, &ws->ctx) != 0) goto fail;
    ws->y = N_VNew_Serial(MODEL_NSTATE, ws->ctx);
    ws->atol = N_VNew_Serial(MODEL_NSTATE, ws->ctx);
    ws->dky = N_VNew_Serial(MODEL_NSTATE, ws->ctx);
    if (!ws->y || !ws->atol || !ws->dky) goto fail;
    /* fused vector operations cut the per-stage overhead of the 10-element state */
    if (N_VEnableFusedOps_Serial(ws->y, SUNTRUE) != 0) goto fail;
    N_VConst(0.0, ws->y);

    ws->erk_mem = ERKStepCreate(rhs, 0.0, ws->y, ws->ctx);
    if (!ws->erk_mem) goto fail;
    if (ERKStepSetUserData(ws->erk_mem, ws) != ARK_SUCCESS) goto fail;
    if (ERKStepSetErrHandlerFn(ws->erk_mem, keep_erk_message, ws) != ARK_SUCCESS) goto fail;

    /* classical RK4: c = (0, ½, ½, 1), b = (⅙, ⅓, ⅓, ⅙), no embedding */
    const realtype c[4] = {0.0, 0.5, 0.5, 1.0};
    const realtype A[16] = {0, 0, 0, 0, 0.5, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 1.0, 0};
    const realtype b[4] = {1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0};
    ws->rk4_table = ARKodeButcherTable_Create(4, 4, 0, (realtype *)c, (realtype *)A, (realtype *)b, NULL);
    if (!ws->rk4_table) goto fail;
    return GS_OK;
fail:
    integ_workspace_free(ws);
    *out = NULL;
    return gs_fail(err, errlen, GS_ERR_SOLVER, "could not create the SUNDIALS workspace");
}

void integ_workspace_free(integ_workspace *ws)
{
    if (!ws) return;
    if (ws->erk_mem) ERKStepFree(&ws->erk_mem);
    if (ws->cvode_mem) CVodeFree(&ws->cvode_mem);
    if (ws->LS) SUNLinSolFree(ws->LS);
    if (ws->A) SUNMatDestroy(ws->A);
    if (ws->rk4_table) ARKodeButcherTable_Free(ws->rk4_table);
    if (ws->y) N_VDestroy(ws->y);
    if (ws->atol) N_VDestroy(ws->atol);
    if (ws->dky) N_VDestroy(ws->dky);
    if (ws->ctx) SUNContext_Free(&ws->ctx);
    free(ws);
}

gs_status integ_dense_state(const integ_workspace *cws, double t, double *s)
{
    integ_workspace *ws = (integ_workspace *)cws; /* GetDky writes only into dky */
    int flag = ws->active_method == METHOD_BDF ? CVodeGetDky(ws->cvode_mem, t, 0, ws->dky)
                                               : ERKStepGetDky(ws->erk_mem, t, 0, ws->dky);
    if (flag != 0) return GS_ERR_SOLVER;
    memcpy(s, N_VGetArrayPointer(ws->dky), MODEL_NSTATE * sizeof *s);
    return GS_OK;
}

/* ---- one job ---- */

static gs_status solver_error(integ_workspace *ws, const char *call, int flag, char *err, size_t errlen)
{
    char *name = ws->active_method == METHOD_BDF ? CVodeGetReturnFlagName(flag) : ERKStepGetReturnFlagName(flag);
    gs_status st = gs_fail(err, errlen, GS_ERR_SOLVER, "%s failed: %s%s%s", call, name ? name : "?",
                           ws->solver_msg[0] ? " — " : "", ws->solver_msg);
    free(name);
    return st;
}

#define CHECK(call)                                                      \
    do {                                                                 \
        int flag_ = (call);                                              \
        if (flag_ < 0) return solver_error(ws, #call, flag_, err, errlen); \
    } while (0)

/* Set the stiffness piece that starts at t and return where it ends. */
static double enter_stiffness_piece(integ_workspace *ws, double t)
{
    double next = model_next_stiffness_jump(ws->model, t);
    if (ws->hold_stiffness)
        /* the middle of the piece is safely away from rounding at either jump */
        ws->k_segment = model_mesh_stiffness(ws->model, 0.5 * (t + next));
    return next;
}

static gs_status setup_job(integ_workspace *ws, const run_options *opt, double t0, int nswitch,
                           char *err, size_t errlen)
{
    const gear_model *m = ws->model;
    double *atol = N_VGetArrayPointer(ws->atol);
    for (int i = 0; i < MODEL_DOF; i++) {
        atol[i] = opt->atol;
        atol[MODEL_DOF + i] = opt->atol * m->d.omega_m;
    }
    if (ws->active_method == METHOD_BDF) {
        if (!ws->cvode_mem) {
            ws->cvode_mem = CVodeCreate(CV_BDF, ws->ctx);
            if (!ws->cvode_mem) return gs_fail(err, errlen, GS_ERR_SOLVER, "CVodeCreate failed");
            CHECK(CVodeSetErrHandlerFn(ws->cvode_mem, keep_cvode_message, ws));
            CHECK(CVodeInit(ws->cvode_mem, rhs, t0, ws->y));
            CHECK(CVodeSetUserData(ws->cvode_mem, ws));
            ws->A = SUNDenseMatrix(MODEL_NSTATE, MODEL_NSTATE, ws->ctx);
            ws->LS = ws->A ? SUNLinSol_Dense(ws->y, ws->A, ws->ctx) : NULL;
            if (!ws->LS) return gs_fail(err, errlen, GS_ERR_SOLVER, "dense linear solver: creation failed");
            CHECK(CVodeSetLinearSolver(ws->cvode_mem, ws->LS, ws->A));
        } else {
            CHECK(CVodeReInit(ws->cvode_mem, t0, ws->y));
        }
        CHECK(CVodeSVtolerances(ws->cvode_mem, opt->rtol, ws->atol));
        CHECK(CVodeSetInitStep(ws->cvode_mem, 0.0));
        CHECK(CVodeRootInit(ws->cvode_mem, nswitch, nswitch ? switches : NULL));
        if (nswitch) CHECK(CVodeSetNoInactiveRootWarn(ws->cvode_mem));
        return GS_OK;
    }
    CHECK(ERKStepReInit(ws->erk_mem, rhs, t0, ws->y));
    if (ws->active_method == METHOD_RK4) {
        CHECK(ERKStepSetTable(ws->erk_mem, ws->rk4_table));
        CHECK(ERKStepSetFixedStep(ws->erk_mem, m->d.mesh_period / opt->rk4_steps_per_period));
    } else {
        CHECK(ERKStepSetTableNum(ws->erk_mem, ARKODE_DORMAND_PRINCE_7_4_5));
        CHECK(ERKStepSetFixedStep(ws->erk_mem, 0.0)); /* back to adaptive */
        CHECK(ERKStepSVtolerances(ws->erk_mem, opt->rtol, ws->atol));
        CHECK(ERKStepSetInitStep(ws->erk_mem, 0.0));
    }
    CHECK(ERKStepRootInit(ws->erk_mem, nswitch, nswitch ? switches : NULL));
    if (nswitch) CHECK(ERKStepSetNoInactiveRootWarn(ws->erk_mem));
    return GS_OK;
}

/* Restart the solver at (t, y): after a located switch or a stiffness jump. */
static gs_status restart(integ_workspace *ws, double t, double tstop, char *err, size_t errlen, integ_stats *acc)
{
    if (ws->active_method == METHOD_BDF) {
        /* CVodeReInit clears the counters: bank them first */
        long nst = 0, nfe = 0, netf = 0, nfeLS = 0;
        CHECK(CVodeGetNumSteps(ws->cvode_mem, &nst));
        CHECK(CVodeGetNumRhsEvals(ws->cvode_mem, &nfe));
        CHECK(CVodeGetNumErrTestFails(ws->cvode_mem, &netf));
        CHECK(CVodeGetNumLinRhsEvals(ws->cvode_mem, &nfeLS));
        acc->steps += nst;
        acc->rhs_evals += nfe + nfeLS;
        acc->rejected += netf;
        realtype h = 0;
        CHECK(CVodeGetLastStep(ws->cvode_mem, &h));
        CHECK(CVodeReInit(ws->cvode_mem, t, ws->y));
        CHECK(CVodeSetInitStep(ws->cvode_mem, h));
        CHECK(CVodeSetStopTime(ws->cvode_mem, tstop));
        return GS_OK;
    }
    if (ws->active_method != METHOD_RK4) {
        realtype h = 0;
        CHECK(ERKStepGetLastStep(ws->erk_mem, &h));
        CHECK(ERKStepSetInitStep(ws->erk_mem, h));
    }
    CHECK(ERKStepReset(ws->erk_mem, t, ws->y));
    /* a reset forgets the stop time: arm it again */
    CHECK(ERKStepSetStopTime(ws->erk_mem, tstop));
    return GS_OK;
}

static gs_status read_counters(integ_workspace *ws, integ_stats *acc, char *err, size_t errlen)
{
    long nst = 0, nfe = 0, netf = 0;
    if (ws->active_method == METHOD_BDF) {
        long nfeLS = 0;
        CHECK(CVodeGetNumSteps(ws->cvode_mem, &nst));
        CHECK(CVodeGetNumRhsEvals(ws->cvode_mem, &nfe));
        CHECK(CVodeGetNumErrTestFails(ws->cvode_mem, &netf));
        CHECK(CVodeGetNumLinRhsEvals(ws->cvode_mem, &nfeLS));
        nfe += nfeLS;
    } else {
        CHECK(ERKStepGetNumSteps(ws->erk_mem, &nst));
        CHECK(ERKStepGetNumRhsEvals(ws->erk_mem, &nfe));
        CHECK(ERKStepGetNumErrTestFails(ws->erk_mem, &netf));
    }
    acc->steps += nst;
    acc->rhs_evals += nfe;
    acc->rejected += netf;
    return GS_OK;
}

gs_status integ_run(integ_workspace *ws, const gear_model *m, const run_options *opt,
                    double t0, const double *s0, double t_end,
                    integ_segment_fn on_segment, void *ctx,
                    double *s_final, double *t_final, integ_stats *stats,
                    char *err, size_t errlen)
{
    integ_stats acc = {0};
    gs_status st = GS_OK;
    ws->model = m;
    ws->active_method = opt->method;
    ws->hold_stiffness = m->p.mesh_k_shape == MESH_K_RECTANGULAR;
    ws->solver_msg[0] = '\0';
    double *y = N_VGetArrayPointer(ws->y);
    memcpy(y, s0, MODEL_NSTATE * sizeof *y);

    if (!(t_end > t0)) return gs_fail(err, errlen, GS_ERR_INPUT, "t_end: %.10g is not after the start %.10g", t_end, t0);
    /* the paper's fixed-step method crosses kinks as they come; the adaptive ones may locate them */
    const int nswitch = (opt->switch_roots && opt->method != METHOD_RK4) ? model_switch_count(m) : 0;
    if ((st = setup_job(ws, opt, t0, nswitch, err, errlen)) != GS_OK) return st;

    double t = t0;
    double piece_end = enter_stiffness_piece(ws, t);
    double tstop = fmin(piece_end, t_end);
    if (ws->active_method == METHOD_BDF) {
        int flag = CVodeSetStopTime(ws->cvode_mem, tstop);
        if (flag < 0) return solver_error(ws, "CVodeSetStopTime", flag, err, errlen);
    } else {
        int flag = ERKStepSetStopTime(ws->erk_mem, tstop);
        if (flag < 0) return solver_error(ws, "ERKStepSetStopTime", flag, err, errlen);
    }

    long steps_taken = 0;
    for (;;) {
        realtype tret = t;
        int flag = ws->active_method == METHOD_BDF ? CVode(ws->cvode_mem, tstop, ws->y, &tret, CV_ONE_STEP)
                                                   : ERKStepEvolve(ws->erk_mem, tstop, ws->y, &tret, ARK_ONE_STEP);
        if (flag < 0) {
            st = solver_error(ws, ws->active_method == METHOD_BDF ? "CVode" : "ERKStepEvolve", flag, err, errlen);
            break;
        }
        for (int i = 0; i < MODEL_NSTATE; i++)
            if (!isfinite(y[i])) {
                st = gs_fail(err, errlen, GS_ERR_NAN, "state %d is not finite at t = %.9g s", i, tret);
                goto done;
            }
        if (on_segment) {
            int rc = on_segment(ctx, ws, t, tret, y);
            if (rc < 0) {
                st = gs_fail(err, errlen, GS_ERR_INTERNAL, "observer failed at t = %.9g s", tret);
                break;
            }
            if (rc > 0) {
                t = tret;
                break;
            }
        }
        t = tret;
        if (++steps_taken >= (long)opt->max_steps) {
            st = gs_fail(err, errlen, GS_ERR_STEPS, "max_steps = %.0f reached at t = %.9g s", opt->max_steps, t);
            break;
        }
        const int at_stop = (ws->active_method == METHOD_BDF) ? flag == CV_TSTOP_RETURN : flag == ARK_TSTOP_RETURN;
        const int at_root = (ws->active_method == METHOD_BDF) ? flag == CV_ROOT_RETURN : flag == ARK_ROOT_RETURN;
        if (at_stop && tstop >= t_end) break;
        if (at_stop) {
            /* a stiffness jump: next piece, new stop time, fresh start */
            acc.jump_restarts++;
            piece_end = enter_stiffness_piece(ws, t);
            tstop = fmin(piece_end, t_end);
            if ((st = restart(ws, t, tstop, err, errlen, &acc)) != GS_OK) break;
        } else if (at_root) {
            acc.switch_restarts++;
            if ((st = restart(ws, t, tstop, err, errlen, &acc)) != GS_OK) break;
        }
    }
done:
    {
        char cerr[64];
        gs_status cst = read_counters(ws, &acc, cerr, sizeof cerr);
        if (st == GS_OK && cst != GS_OK) st = gs_fail(err, errlen, cst, "%s", cerr);
    }
    if (stats) *stats = acc;
    if (s_final) memcpy(s_final, y, MODEL_NSTATE * sizeof *y);
    if (t_final) *t_final = t;
    return st;
}
