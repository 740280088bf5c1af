/* ode.c — the generic integrator of ode.h: ARKODE ERKStep on a system of any dimension,
 * with the same vector kernels as the gear job.  Independent of integ.c's workspace (own
 * context, vectors and memory), so that nothing here can change a gear job's results.
 */
#include "ode.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include "nvector_kernels.h"
#include "params.h"

#define VDATA(v) NV_DATA_S(v)

struct ode_integrator {
    SUNContext ctx;
    N_Vector y, atol, dense;      /* dense: the interpolant at a time inside the last step */
    void *erk_mem;
    ARKodeButcherTable tables[2]; /* by erk_table: Cash–Karp, Dormand–Prince */
    ARKodeButcherTable sized_for; /* the table the memory's stage vectors were made for */
    int n;
    ode_rhs_fn f;
    ode_root_fn g, g_rate;        /* the root functions and, where given, their rates */
    int nroots;
    void *user;
    double rtol;
    double t;                     /* current time */
    int started;
    long restarts, brief, unlocated;
    double h_resume;              /* > 0: the step to resume with after a step integrated again */
    /* per root function (capacity entries): its side on the current piece (the sign of
     * g_i, +1 for g_i = 0 at a start), and scratch for g, g's rates and the root info of
     * both */
    int capacity;
    signed char *side;
    double *gv;
    int *info, *dirs;
    char solver_msg[256];
};

static int ode_rhs(realtype t, N_Vector y, N_Vector ydot, void *user_data)
{
    ode_integrator *o = user_data;
    return o->f(o->user, t, VDATA(y), VDATA(ydot)) ? -1 : 0;
}

/* ERKStep's root functions: the nroots g_i, then (with rates) their nroots rates ġ_i, whose
 * zeros are the extrema of the g_i */
static int ode_roots(realtype t, N_Vector y, realtype *g, void *user_data)
{
    ode_integrator *o = user_data;
    if (o->g(o->user, t, VDATA(y), g)) return -1;
    return o->g_rate && o->g_rate(o->user, t, VDATA(y), g + o->nroots) ? -1 : 0;
}

/* the gear job's error weights, w_i = 1/(rtol |y_i| + atol_i), with this integrator's rtol
 * and atol */
static int ode_weights(N_Vector y, N_Vector ewt, void *user_data)
{
    const ode_integrator *o = user_data;
    const realtype *yd = VDATA(y), *ad = VDATA(o->atol);
    realtype *wd = VDATA(ewt);
    for (int i = 0; i < o->n; i++) {
        const realtype d = o->rtol * fabs(yd[i]) + ad[i];
        if (!(d > 0.0)) return -1;
        wd[i] = 1.0 / d;
    }
    return 0;
}

static void ode_keep_message(int code, const char *module, const char *function, char *msg, void *data)
{
    (void)code;
    ode_integrator *o = data;
    snprintf(o->solver_msg, sizeof o->solver_msg, "%s/%s: %s", module, function, msg);
}

static gs_status ode_error(ode_integrator *o, const char *call, int flag, char *err, size_t errlen)
{
    char *name = ERKStepGetReturnFlagName(flag);
    gs_status st = gs_fail(err, errlen, GS_ERR_SOLVER, "%s failed: %s%s%s", call, name ? name : "?",
                           o->solver_msg[0] ? " — " : "", o->solver_msg);
    free(name);
    return st;
}

#define ODE_CHECK(call)                                                    \
    do {                                                                   \
        int flag_ = (call);                                                \
        if (flag_ < 0) return ode_error(o, #call, flag_, err, errlen);     \
    } while (0)

static void ode_free_memory(ode_integrator *o)
{
    if (!o->erk_mem) return;
    /* ERKStepFree frees the stage vectors of the table set last (see erk_free) */
    if (o->sized_for) (void)ERKStepSetTable(o->erk_mem, o->sized_for);
    ERKStepFree(&o->erk_mem);
    o->sized_for = NULL;
}

gs_status ode_create(ode_integrator **out, int n, char *err, size_t errlen)
{
    *out = NULL;
    if (n < 1) return gs_fail(err, errlen, GS_ERR_INPUT, "generic integrator: dimension %d is not positive", n);
    ode_integrator *o = calloc(1, sizeof *o);
    if (!o) return gs_fail(err, errlen, GS_ERR_NOMEM, "generic integrator: out of memory");
    o->n = n;
    if (SUNContext_Create(NULL, &o->ctx) != 0) goto fail;
    o->y = N_VNew_Serial(n, o->ctx);
    o->atol = N_VNew_Serial(n, o->ctx);
    o->dense = N_VNew_Serial(n, o->ctx);
    if (!o->y || !o->atol || !o->dense) goto fail;
    if (N_VEnableFusedOps_Serial(o->y, SUNTRUE) != 0) goto fail;
    nvector_kernels_install(o->y);
    nvector_kernels_install(o->atol);
    nvector_kernels_install(o->dense);
    N_VConst(0.0, o->y);
    o->tables[ERK_TABLE_CASH_KARP] = ARKodeButcherTable_LoadERK(ARKODE_CASH_KARP_6_4_5);
    o->tables[ERK_TABLE_DORMAND_PRINCE] = ARKodeButcherTable_LoadERK(ARKODE_DORMAND_PRINCE_7_4_5);
    if (!o->tables[0] || !o->tables[1]) goto fail;
    *out = o;
    return GS_OK;
fail:
    ode_free(o);
    return gs_fail(err, errlen, GS_ERR_SOLVER, "generic integrator: could not create the SUNDIALS objects");
}

void ode_free(ode_integrator *o)
{
    if (!o) return;
    ode_free_memory(o);
    for (int i = 0; i < 2; i++)
        if (o->tables[i]) ARKodeButcherTable_Free(o->tables[i]);
    if (o->y) N_VDestroy(o->y);
    if (o->atol) N_VDestroy(o->atol);
    if (o->dense) N_VDestroy(o->dense);
    if (o->ctx) SUNContext_Free(&o->ctx);
    free(o->side);
    free(o->gv);
    free(o->info);
    free(o->dirs);
    free(o);
}

/* The side of a root function's value: +1 for g ≥ 0 (a function exactly at zero at a start
 * counts as positive). */
static signed char side_of(double g) { return g >= 0 ? 1 : -1; }

/* g strictly on the other side of s (a zero is on neither side). */
static int beyond(double g, signed char s) { return s > 0 ? g < 0 : g > 0; }

/* Room for nroots root functions: sides, values and rates, ERKStep's root info of both, and
 * the directions reported. */
static gs_status root_storage(ode_integrator *o, int nroots, char *err, size_t errlen)
{
    if (nroots <= o->capacity) return GS_OK;
    signed char *side = realloc(o->side, (size_t)nroots * sizeof *side);
    if (side) o->side = side;
    double *gv = realloc(o->gv, 2 * (size_t)nroots * sizeof *gv);
    if (gv) o->gv = gv;
    int *info = realloc(o->info, 2 * (size_t)nroots * sizeof *info);
    if (info) o->info = info;
    int *dirs = realloc(o->dirs, (size_t)nroots * sizeof *dirs);
    if (dirs) o->dirs = dirs;
    if (!side || !gv || !info || !dirs) return gs_fail(err, errlen, GS_ERR_NOMEM, "generic integrator: out of memory");
    o->capacity = nroots;
    return GS_OK;
}

gs_status ode_start(ode_integrator *o, ode_rhs_fn f, void *user, int table_choice, double rtol, const double *atol,
                    double max_steps, int nroots, ode_root_fn g, double t0, const double *y0, char *err,
                    size_t errlen)
{
    if (nroots < 0 || (nroots > 0 && !g))
        return gs_fail(err, errlen, GS_ERR_INPUT, "generic integrator: %d root functions without a function", nroots);
    if (!(rtol > 0.0)) return gs_fail(err, errlen, GS_ERR_INPUT, "generic integrator: rtol %g is not positive", rtol);
    if (!(max_steps >= 1.0)) return gs_fail(err, errlen, GS_ERR_INPUT, "generic integrator: max_steps %g is below 1", max_steps);
    gs_status st = root_storage(o, nroots, err, errlen);
    if (st != GS_OK) return st;
    o->f = f;
    o->g = g;
    o->g_rate = NULL;
    o->nroots = nroots;
    o->user = user;
    o->rtol = rtol;
    o->t = t0;
    o->started = 0;
    o->restarts = 0;
    o->brief = 0;
    o->h_resume = 0;
    o->unlocated = 0;
    o->solver_msg[0] = '\0';
    if (nroots > 0) {
        if (g(user, t0, y0, o->gv))
            return gs_fail(err, errlen, GS_ERR_SOLVER, "generic integrator: the root functions failed at t = %.9g", t0);
        for (int i = 0; i < nroots; i++) o->side[i] = side_of(o->gv[i]);
    }
    /* a fresh memory per start: nothing of an earlier integration (its table, its step
     * history) carries over, so results do not depend on what ran before */
    ode_free_memory(o);
    memcpy(VDATA(o->y), y0, (size_t)o->n * sizeof *y0);
    memcpy(VDATA(o->atol), atol, (size_t)o->n * sizeof *atol);
    const ARKodeButcherTable table = o->tables[table_choice == ERK_TABLE_DORMAND_PRINCE];
    o->erk_mem = ERKStepCreate(ode_rhs, t0, o->y, o->ctx);
    if (!o->erk_mem) return gs_fail(err, errlen, GS_ERR_SOLVER, "generic integrator: ERKStepCreate failed");
    ODE_CHECK(ERKStepSetUserData(o->erk_mem, o));
    ODE_CHECK(ERKStepSetErrHandlerFn(o->erk_mem, ode_keep_message, o));
    ODE_CHECK(ERKStepSetTable(o->erk_mem, table));
    o->sized_for = table;
    ODE_CHECK(ERKStepSetInterpolantDegree(o->erk_mem, 3));
    ODE_CHECK(ERKStepWFtolerances(o->erk_mem, ode_weights));
    ODE_CHECK(ERKStepSetMaxNumSteps(o->erk_mem, max_steps > 2e9 ? 2000000000L : (long)max_steps));
    if (nroots > 0) {
        ODE_CHECK(ERKStepRootInit(o->erk_mem, nroots, ode_roots));
        ODE_CHECK(ERKStepSetNoInactiveRootWarn(o->erk_mem));
    }
    o->started = 1;
    return GS_OK;
}

gs_status ode_set_root_rates(ode_integrator *o, ode_root_fn g_rate, char *err, size_t errlen)
{
    if (!o->started) return gs_fail(err, errlen, GS_ERR_INTERNAL, "generic integrator: not started");
    if (o->nroots == 0 || !g_rate) return GS_OK;
    o->g_rate = g_rate;
    ODE_CHECK(ERKStepRootInit(o->erk_mem, 2 * o->nroots, ode_roots));
    return GS_OK;
}

/* The sides at a stop (y(t) in o->y): a root function that reports no crossing and lies on
 * the other side of the one it holds crossed where nothing located it — it is reported
 * here, late. */
static gs_status check_sides(ode_integrator *o, int *dirs, char *err, size_t errlen)
{
    if (o->g(o->user, o->t, VDATA(o->y), o->gv))
        return gs_fail(err, errlen, GS_ERR_SOLVER, "generic integrator: the root functions failed at t = %.9g", o->t);
    for (int i = 0; i < o->nroots; i++) {
        if (dirs[i] || !beyond(o->gv[i], o->side[i])) continue;
        dirs[i] = o->gv[i] > 0 ? 1 : -1;
        o->side[i] = (signed char)dirs[i];
        o->unlocated++;
    }
    return GS_OK;
}

/* At a root return (o->info): the crossings whose step ends back on the side held before
 * them — contacts shorter than that step, found because their extremum was a root too
 * (ode_set_root_rates: ERKStep's root search, narrowing on the extremum, tried a time
 * inside the contact). */
static gs_status count_brief(ode_integrator *o, char *err, size_t errlen)
{
    if (!o->g_rate) return GS_OK;
    /* the root functions at the step's end (its state exact on the interpolant) */
    realtype t_cur = 0;
    ODE_CHECK(ERKStepGetCurrentTime(o->erk_mem, &t_cur));
    ODE_CHECK(ERKStepGetDky(o->erk_mem, t_cur, 0, o->dense));
    if (o->g(o->user, t_cur, VDATA(o->dense), o->gv))
        return gs_fail(err, errlen, GS_ERR_SOLVER, "generic integrator: the root functions failed at t = %.9g", t_cur);
    for (int i = 0; i < o->nroots; i++)
        if (o->info[i] && !beyond(o->gv[i], o->side[i])) o->brief++;
    return GS_OK;
}

/* At a return of extrema only (o->info; y(t) in o->y): whether one lies on the other side
 * of the side its function holds — a crossing and its return inside a step that the root
 * search did not resolve (check_sides takes it). */
static gs_status extremum_beyond(ode_integrator *o, int *beyond_side, char *err, size_t errlen)
{
    *beyond_side = 0;
    if (o->g(o->user, o->t, VDATA(o->y), o->gv))
        return gs_fail(err, errlen, GS_ERR_SOLVER, "generic integrator: the root functions failed at t = %.9g", o->t);
    for (int i = 0; i < o->nroots; i++)
        if (o->info[o->nroots + i] && beyond(o->gv[i], o->side[i])) *beyond_side = 1;
    return GS_OK;
}

/* Integrate the last step again from its start t_lo (its state, exact on the interpolant). */
static gs_status restart_step(ode_integrator *o, double t_lo, char *err, size_t errlen)
{
    realtype h = 0;
    ODE_CHECK(ERKStepGetDky(o->erk_mem, t_lo, 0, o->dense));
    ODE_CHECK(ERKStepGetLastStep(o->erk_mem, &h));
    if (h != 0.0) ODE_CHECK(ERKStepSetInitStep(o->erk_mem, h));
    ODE_CHECK(ERKStepReset(o->erk_mem, t_lo, o->dense));
    o->t = t_lo;
    return GS_OK;
}

gs_status ode_advance(ode_integrator *o, double tout, double *y, int *root_dirs, char *err, size_t errlen)
{
    if (!o->started) return gs_fail(err, errlen, GS_ERR_INTERNAL, "generic integrator: not started");
    int *dirs = o->dirs;
    for (int i = 0; i < o->nroots; i++) dirs[i] = 0;
    if (root_dirs)
        for (int i = 0; i < o->nroots; i++) root_dirs[i] = 0;
    if (!(tout > o->t)) {
        memcpy(y, VDATA(o->y), (size_t)o->n * sizeof *y);
        return tout == o->t ? GS_OK
                            : gs_fail(err, errlen, GS_ERR_INTERNAL, "generic integrator: tout %.17g s is before t = %.17g s",
                                      tout, o->t);
    }
    /* stop: tout, or a crossing up to which its step is integrated again (again) */
    double stop = tout;
    int again = 0;
    for (;;) {
        ODE_CHECK(ERKStepSetStopTime(o->erk_mem, stop));
        realtype tret = o->t;
        const int flag = ERKStepEvolve(o->erk_mem, stop, o->y, &tret, ARK_NORMAL);
        if (flag < 0) return ode_error(o, "ERKStepEvolve", flag, err, errlen);
        o->t = tret;
        if (flag != ARK_ROOT_RETURN) break; /* at tout, or again at the crossing (dirs set) */
        ODE_CHECK(ERKStepGetRootInfo(o->erk_mem, o->info));
        /* a crossing to the side a function already holds (a root found again just past a
         * stop that was put at it) changes nothing */
        int crossed = 0;
        for (int i = 0; i < o->nroots; i++) {
            const int d = o->info[i] > 0 ? 1 : (o->info[i] < 0 ? -1 : 0);
            o->info[i] = d != o->side[i] ? d : 0;
            crossed |= o->info[i] != 0;
        }
        if (crossed) {
            gs_status st = again ? GS_OK : count_brief(o, err, errlen);
            if (st != GS_OK) return st;
            for (int i = 0; i < o->nroots; i++) dirs[i] = o->info[i];
            realtype t_cur = 0, h = 0;
            ODE_CHECK(ERKStepGetCurrentTime(o->erk_mem, &t_cur));
            ODE_CHECK(ERKStepGetLastStep(o->erk_mem, &h));
            const double t_lo = t_cur - h;
            if (again || !(tret - t_lo > 100.0 * DBL_EPSILON * fmax(fabs(tret), fabs(h)))) break;
            /* The state at the crossing on the interpolant of a step whose part beyond it
             * was integrated with the functions on their old sides: where f depends on the
             * sides (a Jacobian held per piece) that part is wrong, and so is the
             * interpolated state.  The step is integrated again up to the crossing. */
            if ((st = restart_step(o, t_lo, err, errlen)) != GS_OK) return st;
            o->h_resume = h;
            stop = tret;
            again = 1;
            continue;
        }
        /* extrema only (the rates' roots): on the sides held, integrate on from here */
        int beyond_side;
        gs_status st = extremum_beyond(o, &beyond_side, err, errlen);
        if (st != GS_OK) return st;
        if (beyond_side) break;
    }
    for (int i = 0; i < o->nroots; i++)
        if (dirs[i]) o->side[i] = (signed char)dirs[i];
    if (o->nroots > 0) {
        gs_status st = check_sides(o, dirs, err, errlen);
        if (st != GS_OK) return st;
        if (root_dirs) memcpy(root_dirs, dirs, (size_t)o->nroots * sizeof *dirs);
    }
    const double *yd = VDATA(o->y);
    for (int i = 0; i < o->n; i++)
        if (!isfinite(yd[i])) return gs_fail(err, errlen, GS_ERR_NAN, "component %d is not finite at t = %.9g s", i, o->t);
    memcpy(y, yd, (size_t)o->n * sizeof *y);
    return GS_OK;
}

gs_status ode_reset(ode_integrator *o, const double *y, char *err, size_t errlen)
{
    if (!o->started) return gs_fail(err, errlen, GS_ERR_INTERNAL, "generic integrator: not started");
    realtype h = o->h_resume;
    /* after a step integrated again up to a crossing its last step is that part of it: the
     * step before, which the error test accepted, is the better guess */
    o->h_resume = 0;
    if (h == 0.0) ODE_CHECK(ERKStepGetLastStep(o->erk_mem, &h));
    if (h != 0.0) ODE_CHECK(ERKStepSetInitStep(o->erk_mem, h));
    memcpy(VDATA(o->y), y, (size_t)o->n * sizeof *y);
    ODE_CHECK(ERKStepReset(o->erk_mem, o->t, o->y));
    o->restarts++;
    return GS_OK;
}

double ode_time(const ode_integrator *o) { return o->t; }

void ode_get_stats(const ode_integrator *o, ode_stats *s)
{
    memset(s, 0, sizeof *s);
    s->restarts = o->restarts;
    s->brief = o->brief;
    s->unlocated = o->unlocated;
    if (!o->erk_mem) return;
    long nst = 0, nfe = 0, netf = 0;
    /* counters of a live memory: these getters fail only for a NULL memory */
    if (ERKStepGetNumSteps(o->erk_mem, &nst) == ARK_SUCCESS) s->steps += nst;
    if (ERKStepGetNumRhsEvals(o->erk_mem, &nfe) == ARK_SUCCESS) s->rhs_evals += nfe;
    if (ERKStepGetNumErrTestFails(o->erk_mem, &netf) == ARK_SUCCESS) s->rejected += netf;
}
