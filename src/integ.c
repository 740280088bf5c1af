/* integ.c — SUNDIALS (6.4.1) behind integ.h.
 *
 * Why the loop looks the way it does:
 *  - The solver runs in one-step mode so that every accepted step is handed to the
 *    segment callback with a valid dense interpolant (extrema, samples, Poincaré points).
 *  - The dead zones of MODEL.md §4 make the acceleration kink where u = ±h.  A step
 *    across a kink loses the method's order and tends to be rejected; with
 *    switch_roots = true the switch is located by SUNDIALS' rootfinding on u ∓ h and the
 *    integrator is restarted there (ERKStepReset / CVodeReInit), keeping the last step
 *    size as the first guess.  Each restart evaluates f again and carries the dense
 *    output's error at the located switch into the new start, so stepping across the
 *    kinks under error control is the default (switch_roots = false); scripts/bench.sh
 *    compares the two.
 *  - method = erk uses the Cash–Karp 5(4) table by default: at this problem's tight
 *    tolerances it takes fewer RHS evaluations than Dormand–Prince 5(4) (6 stages
 *    against 7: ERKStep does not reuse the last stage) at the same accuracy;
 *    erk_table = dormand_prince selects the latter.
 *  - The error weights are SUNDIALS' own, w_i = 1/(rtol |y_i| + atol_i), with one absolute
 *    tolerance per state from tolerance.h (scaled from the problem, or the user's atol_um);
 *    for ERKStep they are made in one pass (error_weights), the same to the bit.
 *  - Every vector carries the kernels of nvector_kernels.h (the library's own are built
 *    without optimisation).
 *  - The rectangular mesh stiffness jumps at known times: the integration stops there
 *    (stop time) and restarts, and the right-hand side holds the stiffness of the current
 *    piece fixed, so no step ever straddles a jump.
 */
#include "integ.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "nvector_kernels.h"
#include "tolerance.h"

enum { SEG_LANES = MODEL_DOF + 1 };

struct integ_workspace {
    SUNContext ctx;
    N_Vector y, atol, dky;
    void *erk_mem;
    void *cvode_mem;
    SUNMatrix A;
    SUNLinearSolver LS;
    ARKodeButcherTable rk4_table;
    ARKodeButcherTable erk_tables[2]; /* by erk_table: Cash–Karp, Dormand–Prince */
    int erk_stages;             /* stages ERKStep's memory holds storage for (0: none yet) */
    ARKodeButcherTable erk_sized_for; /* the table of that size */
    ARKodeButcherTable erk_last_table; /* table of the last ERKStep job */
    int erk_last_nswitch;       /* its number of switching functions */
    int cvode_initialised;
    int active_method;          /* method of the job in progress */
    const gear_model *model;    /* the job in progress */
    double k_segment;           /* rectangular: stiffness of the current piece */
    int hold_stiffness;         /* 1 for the rectangular shape */
    char solver_msg[256];       /* last message of SUNDIALS' error handler */
    double rtol;                /* the job's relative tolerance (error_weights) */
    /* the last right-hand side evaluated: its time and the vector it went into (step_end_rhs) */
    double rhs_t;
    N_Vector rhs_out;
    /* dense output of the current segment (see "dense output" below) */
    double seg_t0, seg_t1, seg_h;
    double seg_y0[MODEL_NSTATE], seg_y1[MODEL_NSTATE];
    double seg_f0[MODEL_NSTATE], seg_f1[MODEL_NSTATE]; /* right-hand sides at its ends */
    int seg_fitted;             /* seg_c holds this segment's quintics (made at the first evaluation) */
    /* the quintics in s = (t − t0)/h, seg_c[j][i] the coefficient of s^j of coordinate i:
     * each power's coefficients side by side, with one lane to spare (always 0), so that
     * an evaluation of all coordinates runs in pairs of lanes */
    double seg_c[6][SEG_LANES];
};

#define VDATA(v) NV_DATA_S(v)

/* ---- right-hand side and switching functions, as SUNDIALS wants them ---- */

static int rhs(realtype t, N_Vector y, N_Vector ydot, void *user_data)
{
    integ_workspace *ws = user_data;
    ws->rhs_t = t;
    ws->rhs_out = ydot;
    /* NV_DATA_S, not N_VGetArrayPointer: two unoptimised library calls less per evaluation */
    if (ws->hold_stiffness)
        model_rhs_k(ws->model, t, ws->k_segment, VDATA(y), VDATA(ydot));
    else
        model_rhs(ws->model, t, VDATA(y), VDATA(ydot));
    return 0;
}

/* The error weights w_i = 1/(rtol |y_i| + atol_i), as ERKStepSVtolerances would make them
 * (the same arithmetic, so the same weights to the bit) in one pass instead of four vector
 * operations and the library's N_VMin per step. */
static int error_weights(N_Vector y, N_Vector ewt, void *user_data)
{
    const integ_workspace *ws = user_data;
    return nvector_kernels_error_weights(ws->rtol, y, ws->atol, ewt);
}

static int switches(realtype t, N_Vector y, realtype *g, void *user_data)
{
    integ_workspace *ws = user_data;
    model_switch_functions(ws->model, t, VDATA(y), g);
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

/* ERKStepFree frees the stage vectors of the table set last: set the one the memory
 * was sized for so that none is left behind. */
static void erk_free(integ_workspace *ws)
{
    if (!ws->erk_mem) return;
    if (ws->erk_sized_for) (void)ERKStepSetTable(ws->erk_mem, ws->erk_sized_for); /* a failure only leaks */
    ERKStepFree(&ws->erk_mem);
}

static int erk_create(integ_workspace *ws)
{
    ws->erk_mem = ERKStepCreate(rhs, 0.0, ws->y, ws->ctx);
    ws->erk_stages = 0;
    ws->erk_sized_for = NULL;
    if (!ws->erk_mem) return -1;
    if (ERKStepSetUserData(ws->erk_mem, ws) != ARK_SUCCESS) return -1;
    if (ERKStepSetErrHandlerFn(ws->erk_mem, keep_erk_message, ws) != ARK_SUCCESS) return -1;
    return 0;
}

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
    /* fused vector operations cut the per-stage overhead of the 10-element state; the
     * solvers' vectors are cloned from y and inherit its operations */
    if (N_VEnableFusedOps_Serial(ws->y, SUNTRUE) != 0) goto fail;
    nvector_kernels_install(ws->y);
    nvector_kernels_install(ws->atol);
    nvector_kernels_install(ws->dky);
    N_VConst(0.0, ws->y);

    if (erk_create(ws) != 0) goto fail;
    ws->erk_tables[ERK_TABLE_CASH_KARP] = ARKodeButcherTable_LoadERK(ARKODE_CASH_KARP_6_4_5);
    ws->erk_tables[ERK_TABLE_DORMAND_PRINCE] = ARKodeButcherTable_LoadERK(ARKODE_DORMAND_PRINCE_7_4_5);
    if (!ws->erk_tables[0] || !ws->erk_tables[1]) goto fail;

    /* classical RK4, c = (0, ½, ½, 1), b = (⅙, ⅓, ⅓, ⅙), no embedding — written in its
     * first-same-as-last form with a fifth stage f(t + h, y_n+1) (row 5 of A = b, b_5 = 0).
     * Why: SUNDIALS 6.4.1 takes any table with c_s = 1 for FSAL and reuses its last stage
     * as f(t_n+1, y_n+1) (llnl/sundials#311).  For the plain 4-stage table that stage is
     * f(t + h, y_n + h k_3), so every step would start from a wrong slope and the method
     * would be of order 3 (tests/test_convergence.c, test_rk4_order).  In this form the reuse
     * is right, y_n+1 is unchanged (b_5 = 0) and a step still costs four evaluations. */
    const realtype c[5] = {0.0, 0.5, 0.5, 1.0, 1.0};
    const realtype A[25] = {0, 0, 0, 0, 0,
                            0.5, 0, 0, 0, 0,
                            0, 0.5, 0, 0, 0,
                            0, 0, 1.0, 0, 0,
                            1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0, 0};
    const realtype b[5] = {1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0, 0.0};
    ws->rk4_table = ARKodeButcherTable_Create(5, 4, 0, (realtype *)c, (realtype *)A, (realtype *)b, NULL);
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
    erk_free(ws);
    if (ws->cvode_mem) CVodeFree(&ws->cvode_mem);
    if (ws->LS) SUNLinSolFree(ws->LS);
    if (ws->A) SUNMatDestroy(ws->A);
    if (ws->rk4_table) ARKodeButcherTable_Free(ws->rk4_table);
    for (int i = 0; i < 2; i++)
        if (ws->erk_tables[i]) ARKodeButcherTable_Free(ws->erk_tables[i]);
    if (ws->y) N_VDestroy(ws->y);
    if (ws->atol) N_VDestroy(ws->atol);
    if (ws->dky) N_VDestroy(ws->dky);
    if (ws->ctx) SUNContext_Free(&ws->ctx);
    free(ws);
}

/* ---- dense output ----
 *
 * Observers evaluate the solution inside every step (means, extrema, samples), many
 * times per step.  SUNDIALS' own dense output is costly here: ARKODE's default degree-5
 * Hermite interpolant bootstraps itself through two extra right-hand-side evaluations
 * on every call (four, counting the quartic it builds on), several times per step.
 * Instead, each step is fitted once: for every coordinate
 * q the quintic Hermite polynomial through q, q̇ and q̈ at both ends of the step — q̇ is
 * a velocity state and q̈ the right-hand side of that velocity, all known exactly at the
 * ends — and the velocities are its derivative.  The coordinates are then of order 6 in
 * h, the velocities of order 5, like the 5(4) methods themselves, and an evaluation is
 * a few Horner steps.  The end data come from the solver's interpolant at the two ends
 * (exact there: ERKStep's values and right-hand sides, CVODE's Nordsieck history), set
 * to the cubic degree that needs no extra evaluations; at an ordinary ERKStep step end
 * the right-hand side is read from where the solver's last evaluation put it instead
 * (step_end_rhs).  A segment is fitted at its first evaluation only: most steps of a
 * transient are never evaluated inside. */

static gs_status solver_error(integ_workspace *ws, const char *call, int flag, char *err, size_t errlen);

/* The quintics of the current segment from its end data.  The workspace is const to the
 * callbacks that evaluate the segment, but never a const object (integ_workspace_create
 * allocates it): the fit is a cache filled at their first evaluation. */
static void fit_segment(const integ_workspace *cws)
{
    integ_workspace *ws = (integ_workspace *)cws;
    const double h = ws->seg_h;
    const double *y0 = ws->seg_y0, *y1 = ws->seg_y1, *f0 = ws->seg_f0, *f1 = ws->seg_f1;
    ws->seg_fitted = 1;
    for (int i = 0; i < MODEL_DOF; i++) {
        const double dq = y1[i] - y0[i];
        const double v0 = h * y0[MODEL_DOF + i], v1 = h * y1[MODEL_DOF + i];
        const double a0 = h * h * f0[MODEL_DOF + i], a1 = h * h * f1[MODEL_DOF + i];
        double (*c)[SEG_LANES] = ws->seg_c;
        c[0][i] = y0[i];
        c[1][i] = v0;
        c[2][i] = 0.5 * a0;
        c[3][i] = 10.0 * dq - 6.0 * v0 - 4.0 * v1 - 0.5 * (3.0 * a0 - a1);
        c[4][i] = -15.0 * dq + 8.0 * v0 + 7.0 * v1 + 0.5 * (3.0 * a0 - 2.0 * a1);
        c[5][i] = 6.0 * dq - 3.0 * (v0 + v1) - 0.5 * (a0 - a1);
    }
}

/* What ended a step: nothing (an ordinary step), the stop time (a stiffness jump or
 * t_end) or a located switch. */
typedef enum { STEP_ON, STEP_AT_STOP, STEP_AT_SWITCH } step_end;

/* The right-hand side at the end t1 of the step just taken, into f1: the derivative of the
 * solver's interpolant there (ERKStepGetDky, CVodeGetDky).  For ERKStep that interpolant
 * is the cubic Hermite through the step's end values, whose derivative at its end is
 * 0·y_old − 0·y_new + 0·f_old + 1·f_new: the right-hand side ERKStep evaluated last, at
 * (t1, y1) (the end of a table without first-same-as-last, the last stage of one with
 * it).  That evaluation is still in the vector rhs() last wrote, so where its time is t1
 * the values are read from there, which is the same to the bit when no element is zero
 * or not finite (a zero's sign would come from the other terms); otherwise, at a located
 * switch (the interpolant is read inside the step), and for CVODE the interpolant is
 * asked. */
static gs_status step_end_rhs(integ_workspace *ws, double t1, step_end end, double *f1, char *err, size_t errlen)
{
    const int bdf = ws->active_method == METHOD_BDF;
    if (!bdf && end != STEP_AT_SWITCH && ws->rhs_out && ws->rhs_t == t1) {
        const double *f = NV_DATA_S(ws->rhs_out);
        if (nvector_kernels_all_finite(f, 1)) {
            memcpy(f1, f, MODEL_NSTATE * sizeof *f1);
            return GS_OK;
        }
    }
    const int flag = bdf ? CVodeGetDky(ws->cvode_mem, t1, 1, ws->dky) : ERKStepGetDky(ws->erk_mem, t1, 1, ws->dky);
    if (flag < 0) return solver_error(ws, bdf ? "CVodeGetDky" : "ERKStepGetDky", flag, err, errlen);
    memcpy(f1, NV_DATA_S(ws->dky), MODEL_NSTATE * sizeof *f1);
    return GS_OK;
}

/* The step just taken, [t0, t1], as the current segment, from the solver's end values: its
 * start is the previous step's end, or the state the solver was (re)started from
 * (start_segment), so one right-hand side per step, and the dense solution is continuous
 * with two derivatives across steps.  (ERKStep's interpolant read back at t0 after the
 * step is not exactly the previous end in the accelerations.) */
static gs_status fit_step(integ_workspace *ws, double t0, double t1, const double *y1, step_end end, char *err,
                          size_t errlen)
{
    if (ws->seg_t1 != t0)
        return gs_fail(err, errlen, GS_ERR_INTERNAL,
                       "dense output: the step from t = %.17g s does not start at the last end or restart (%.17g s)", t0,
                       ws->seg_t1);
    memcpy(ws->seg_y0, ws->seg_y1, sizeof ws->seg_y0);
    memcpy(ws->seg_f0, ws->seg_f1, sizeof ws->seg_f0);
    gs_status st = step_end_rhs(ws, t1, end, ws->seg_f1, err, errlen);
    if (st != GS_OK) return st;
    memcpy(ws->seg_y1, y1, sizeof ws->seg_y1);
    ws->seg_t0 = t0;
    ws->seg_t1 = t1;
    ws->seg_h = t1 - t0;
    ws->seg_fitted = 0;
    return GS_OK;
}

/* The solver (re)starts at (t, ws->y): record that state and its right-hand side (the
 * right limit, after a stiffness jump) as the start of the next fitted step.  This one
 * evaluation per (re)start is the dense output's, not the solver's: integ_stats does not
 * count it. */
static void start_segment(integ_workspace *ws, double t)
{
    rhs(t, ws->y, ws->dky, ws);
    ws->seg_t1 = t;
    memcpy(ws->seg_y1, NV_DATA_S(ws->y), sizeof ws->seg_y1);
    memcpy(ws->seg_f1, NV_DATA_S(ws->dky), sizeof ws->seg_f1);
}

void integ_dense_coordinate(const integ_workspace *ws, int i, double t, double *q, double *v)
{
    if (!ws->seg_fitted) fit_segment(ws);
    const double h = ws->seg_h;
    const double x = h != 0.0 ? (t - ws->seg_t0) / h : 0.0;
    const double (*c)[SEG_LANES] = ws->seg_c;
    *q = c[0][i] + x * (c[1][i] + x * (c[2][i] + x * (c[3][i] + x * (c[4][i] + x * c[5][i]))));
    *v = h != 0.0 ? (c[1][i] + x * (2.0 * c[2][i] + x * (3.0 * c[3][i] + x * (4.0 * c[4][i] + x * 5.0 * c[5][i])))) / h
                  : ws->seg_y0[MODEL_DOF + i];
}

double integ_segment_length(const integ_workspace *ws) { return ws->seg_h; }

gs_status integ_dense_state(const integ_workspace *ws, double t, double *s)
{
    const double h = ws->seg_h;
    /* a little slack for times computed as k·T that round past an end */
    const double slack = 1e-9 * fabs(h) + 4.0 * DBL_EPSILON * fabs(ws->seg_t1);
    if (!(t >= ws->seg_t0 - slack && t <= ws->seg_t1 + slack)) return GS_ERR_SOLVER;
    if (t == ws->seg_t1) {
        memcpy(s, ws->seg_y1, sizeof ws->seg_y1);
        return GS_OK;
    }
    if (t == ws->seg_t0 || h == 0.0) {
        memcpy(s, ws->seg_y0, sizeof ws->seg_y0);
        return GS_OK;
    }
    if (!ws->seg_fitted) fit_segment(ws);
    const double x = (t - ws->seg_t0) / h;
    const double (*c)[SEG_LANES] = ws->seg_c;
    /* all lanes alike (the compiler pairs them), the spare one dropped */
    double q[SEG_LANES], v[SEG_LANES];
    for (int i = 0; i < SEG_LANES; i++) {
        q[i] = c[0][i] + x * (c[1][i] + x * (c[2][i] + x * (c[3][i] + x * (c[4][i] + x * c[5][i]))));
        v[i] = (c[1][i] + x * (2.0 * c[2][i] + x * (3.0 * c[3][i] + x * (4.0 * c[4][i] + x * 5.0 * c[5][i])))) / h;
    }
    memcpy(s, q, MODEL_DOF * sizeof *s);
    memcpy(s + MODEL_DOF, v, MODEL_DOF * sizeof *s);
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

/* CVODE for a method = bdf job from (t0, ws->y): created with its dense linear solver at
 * the first such job, re-initialised at the next. */
static gs_status setup_bdf(integ_workspace *ws, const run_options *opt, double t0, int nswitch, char *err,
                           size_t errlen)
{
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

/* ERKStep for a method = erk or rk4 job from (t0, ws->y). */
static gs_status setup_erk(integ_workspace *ws, const run_options *opt, double t0, int nswitch, char *err,
                           size_t errlen)
{
    const gear_model *m = ws->model;
    const ARKodeButcherTable table = ws->active_method == METHOD_RK4 ? ws->rk4_table
                                     : ws->erk_tables[opt->erk_table == ERK_TABLE_DORMAND_PRINCE];
    if (ws->erk_stages > 0 && (table != ws->erk_last_table || nswitch != ws->erk_last_nswitch)) {
        /* A job of another kind (table, hence method, or rootfinding set-up) than the
         * last one gets a fresh ERKStep memory, for two reasons.  SUNDIALS 6.4.1
         * allocates the stage vectors (and its fused-op arrays) once, at the first step
         * after ERKStepCreate, for the table set then, and never grows them: a later
         * table with more stages would write past them.  And ERKStepReInit does not
         * clear everything a previous job of another kind leaves (an erk job after an
         * rk4 one would differ in the last digits, the RHS count after a rootfinding job
         * by a few): the results must not depend on which jobs a thread ran before. */
        erk_free(ws);
        if (erk_create(ws) != 0) return gs_fail(err, errlen, GS_ERR_SOLVER, "ERKStepCreate failed");
    }
    ws->erk_last_table = table;
    ws->erk_last_nswitch = nswitch;
    CHECK(ERKStepReInit(ws->erk_mem, rhs, t0, ws->y));
    CHECK(ERKStepSetTable(ws->erk_mem, table));
    /* the cubic needs no extra right-hand sides; the observers' dense output is our own
     * quintic (fit_step), and rootfinding (switch_roots) reads this one */
    CHECK(ERKStepSetInterpolantDegree(ws->erk_mem, 3));
    if (table->stages > ws->erk_stages) {
        ws->erk_stages = table->stages;
        ws->erk_sized_for = table;
    }
    if (ws->active_method == METHOD_RK4) {
        CHECK(ERKStepSetFixedStep(ws->erk_mem, m->d.mesh_period / opt->rk4_steps_per_period));
    } else {
        CHECK(ERKStepSetFixedStep(ws->erk_mem, 0.0)); /* back to adaptive */
        ws->rtol = opt->rtol;
        CHECK(ERKStepWFtolerances(ws->erk_mem, error_weights));
        /* the step controller is 6.4.1's default PI: where the step is held by
         * stability (a damped state at rest) the plain I controller jitters more than
         * tests/test_static.c allows */
        CHECK(ERKStepSetInitStep(ws->erk_mem, 0.0));
    }
    CHECK(ERKStepRootInit(ws->erk_mem, nswitch, nswitch ? switches : NULL));
    if (nswitch) CHECK(ERKStepSetNoInactiveRootWarn(ws->erk_mem));
    return GS_OK;
}


static gs_status setup_job(integ_workspace *ws, const run_options *opt, double t0, int nswitch,
                           char *err, size_t errlen)
{
    /* one absolute tolerance per state (tolerance.h: scaled from the problem, or the user's atol_um) */
    tolerance_absolute(ws->model, opt, NV_DATA_S(ws->atol));
    return ws->active_method == METHOD_BDF ? setup_bdf(ws, opt, t0, nswitch, err, errlen)
                                           : setup_erk(ws, opt, t0, nswitch, err, errlen);
}

/* Add the solver's counters since its last (re)initialisation to acc. */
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

/* Restart the solver at (t, y) after a stiffness jump (the next piece: its stiffness and
 * stop time, *tstop) or a located switch, keeping the last step size as the first guess. */
static gs_status restart(integ_workspace *ws, step_end end, double t, double t_end, double *tstop, integ_stats *acc,
                         char *err, size_t errlen)
{
    if (end == STEP_AT_STOP) {
        acc->jump_restarts++;
        *tstop = fmin(enter_stiffness_piece(ws, t), t_end);
    } else {
        acc->switch_restarts++;
    }
    if (ws->active_method == METHOD_BDF) {
        /* CVodeReInit clears the counters: bank them first */
        gs_status st = read_counters(ws, acc, err, errlen);
        if (st != GS_OK) return st;
        realtype h = 0;
        CHECK(CVodeGetLastStep(ws->cvode_mem, &h));
        start_segment(ws, t);
        CHECK(CVodeReInit(ws->cvode_mem, t, ws->y));
        CHECK(CVodeSetInitStep(ws->cvode_mem, h));
        CHECK(CVodeSetStopTime(ws->cvode_mem, *tstop));
        return GS_OK;
    }
    if (ws->active_method != METHOD_RK4) {
        realtype h = 0;
        CHECK(ERKStepGetLastStep(ws->erk_mem, &h));
        CHECK(ERKStepSetInitStep(ws->erk_mem, h));
    }
    start_segment(ws, t); /* the restart state, not the fitted end */
    CHECK(ERKStepReset(ws->erk_mem, t, ws->y));
    /* a reset forgets the stop time: arm it again */
    CHECK(ERKStepSetStopTime(ws->erk_mem, *tstop));
    return GS_OK;
}

/* Set the workspace up for the job (model m, options opt) and start the solver at
 * (t0, s0), with its stop time *tstop at the end of the first stiffness piece or t_end. */
static gs_status start_job(integ_workspace *ws, const gear_model *m, const run_options *opt, double t0,
                           const double *s0, double t_end, double *tstop, char *err, size_t errlen)
{
    ws->model = m;
    ws->active_method = opt->method;
    ws->hold_stiffness = m->p.mesh_k_shape == MESH_K_RECTANGULAR;
    ws->solver_msg[0] = '\0';
    memcpy(NV_DATA_S(ws->y), s0, MODEL_NSTATE * sizeof *s0);

    if (!(t_end > t0)) return gs_fail(err, errlen, GS_ERR_INPUT, "t_end: %.10g is not after the start %.10g", t_end, t0);
    /* the paper's fixed-step method crosses kinks as they come; the adaptive ones may locate them */
    const int nswitch = (opt->switch_roots && opt->method != METHOD_RK4) ? model_switch_count(m) : 0;
    gs_status st = setup_job(ws, opt, t0, nswitch, err, errlen);
    if (st != GS_OK) return st;

    *tstop = fmin(enter_stiffness_piece(ws, t0), t_end);
    start_segment(ws, t0); /* after the piece is entered: its stiffness is the start's */
    if (ws->active_method == METHOD_BDF) {
        int flag = CVodeSetStopTime(ws->cvode_mem, *tstop);
        if (flag < 0) return solver_error(ws, "CVodeSetStopTime", flag, err, errlen);
    } else {
        int flag = ERKStepSetStopTime(ws->erk_mem, *tstop);
        if (flag < 0) return solver_error(ws, "ERKStepSetStopTime", flag, err, errlen);
    }
    return GS_OK;
}

/* One step of the solver from t toward tstop: *tret where it ended, *end what ended it.
 * A state that is not finite is a failure (GS_ERR_NAN). */
static gs_status take_step(integ_workspace *ws, double t, double tstop, double *tret, step_end *end, char *err,
                           size_t errlen)
{
    const int bdf = ws->active_method == METHOD_BDF;
    realtype tr = t;
    const int flag = bdf ? CVode(ws->cvode_mem, tstop, ws->y, &tr, CV_ONE_STEP)
                         : ERKStepEvolve(ws->erk_mem, tstop, ws->y, &tr, ARK_ONE_STEP);
    if (flag < 0) return solver_error(ws, bdf ? "CVode" : "ERKStepEvolve", flag, err, errlen);
    const double *y = NV_DATA_S(ws->y);
    if (!nvector_kernels_all_finite(y, 0))
        for (int i = 0; i < MODEL_NSTATE; i++)
            if (!isfinite(y[i])) return gs_fail(err, errlen, GS_ERR_NAN, "state %d is not finite at t = %.9g s", i, tr);
    *tret = tr;
    if (flag == (bdf ? CV_TSTOP_RETURN : ARK_TSTOP_RETURN))
        *end = STEP_AT_STOP;
    else if (flag == (bdf ? CV_ROOT_RETURN : ARK_ROOT_RETURN))
        *end = STEP_AT_SWITCH;
    else
        *end = STEP_ON;
    return GS_OK;
}

/* Fit the step [t, tret] and hand it to the segment callback; *stop = 1 if the callback
 * ends the integration there. */
static gs_status observe_step(integ_workspace *ws, integ_segment_fn on_segment, void *ctx, double t, double tret,
                              step_end end, int *stop, char *err, size_t errlen)
{
    const double *y = NV_DATA_S(ws->y);
    gs_status st = fit_step(ws, t, tret, y, end, err, errlen);
    if (st != GS_OK) return st;
    const int rc = on_segment(ctx, ws, t, tret, y);
    if (rc < 0) return gs_fail(err, errlen, GS_ERR_INTERNAL, "observer failed at t = %.9g s", tret);
    *stop = rc > 0;
    return GS_OK;
}

gs_status integ_run(integ_workspace *ws, const gear_model *m, const run_options *opt,
                    double t0, const double *s0, double t_end,
                    integ_segment_fn on_segment, void *ctx,
                    double *s_final, double *t_final, integ_stats *stats,
                    char *err, size_t errlen)
{
    double tstop = t_end;
    gs_status st = start_job(ws, m, opt, t0, s0, t_end, &tstop, err, errlen);
    if (st != GS_OK) return st;

    /* step by step until t_end, the callback's stop or a failure; t is the last step's end */
    integ_stats acc = {0};
    double t = t0;
    for (long steps_taken = 0;;) {
        double tret = t;
        step_end end = STEP_ON;
        if ((st = take_step(ws, t, tstop, &tret, &end, err, errlen)) != GS_OK) break;
        if (on_segment) {
            int stop = 0;
            if ((st = observe_step(ws, on_segment, ctx, t, tret, end, &stop, err, errlen)) != GS_OK) break;
            if (stop) {
                t = tret;
                break;
            }
        }
        t = tret;
        if (++steps_taken >= (long)opt->max_steps) {
            st = gs_fail(err, errlen, GS_ERR_STEPS, "max_steps = %.0f reached at t = %.9g s", opt->max_steps, t);
            break;
        }
        if (end == STEP_AT_STOP && tstop >= t_end) break;
        if (end != STEP_ON && (st = restart(ws, end, t, t_end, &tstop, &acc, err, errlen)) != GS_OK) break;
    }

    char cerr[64];
    gs_status cst = read_counters(ws, &acc, cerr, sizeof cerr);
    if (st == GS_OK && cst != GS_OK) st = gs_fail(err, errlen, cst, "%s", cerr);
    if (stats) *stats = acc;
    if (s_final) memcpy(s_final, NV_DATA_S(ws->y), MODEL_NSTATE * sizeof *s_final);
    if (t_final) *t_final = t;
    return st;
}
