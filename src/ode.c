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
     * g_i, +1 for g_i = 0 at a start); g and its rate at the end of the last step (at
     * t_ends, NAN: none since the last start), and at a step's start; g on the interpolant
     * where a step integrated again is to end; scratch for g and its rate; ERKStep's root
     * info; the directions reported */
    int capacity;
    signed char *side;
    double t_ends;
    double *g_end, *rate_end, *g_start, *rate_start, *g_cross, *gv;
    int *info, *dirs;
    char solver_msg[256];
};

static int ode_rhs(realtype t, N_Vector y, N_Vector ydot, void *user_data)
{
    ode_integrator *o = user_data;
    return o->f(o->user, t, VDATA(y), VDATA(ydot)) ? -1 : 0;
}

static int ode_roots(realtype t, N_Vector y, realtype *g, void *user_data)
{
    ode_integrator *o = user_data;
    return o->g(o->user, t, VDATA(y), g) ? -1 : 0;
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
    free(o->g_end);
    free(o->info);
    free(o->dirs);
    free(o);
}

/* The side of a root function's value: +1 for g ≥ 0 (a function exactly at zero at a start
 * counts as positive). */
static signed char side_of(double g) { return g >= 0 ? 1 : -1; }

/* g strictly on the other side of s (a zero is on neither side). */
static int beyond(double g, signed char s) { return s > 0 ? g < 0 : g > 0; }

/* Room for nroots root functions (root_storage's arrays of struct ode_integrator). */
static gs_status root_storage(ode_integrator *o, int nroots, char *err, size_t errlen)
{
    if (nroots <= o->capacity) return GS_OK;
    signed char *side = realloc(o->side, (size_t)nroots * sizeof *side);
    if (side) o->side = side;
    double *g = realloc(o->g_end, 7 * (size_t)nroots * sizeof *g);
    if (g) o->g_end = g;
    int *info = realloc(o->info, (size_t)nroots * sizeof *info);
    if (info) o->info = info;
    int *dirs = realloc(o->dirs, (size_t)nroots * sizeof *dirs);
    if (dirs) o->dirs = dirs;
    if (!side || !g || !info || !dirs) return gs_fail(err, errlen, GS_ERR_NOMEM, "generic integrator: out of memory");
    o->rate_end = o->g_end + nroots;
    o->g_start = o->rate_end + nroots;
    o->rate_start = o->g_start + nroots;
    o->g_cross = o->rate_start + nroots;
    o->gv = o->g_cross + nroots;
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
    o->t_ends = NAN;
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
    o->g_rate = o->nroots > 0 ? g_rate : NULL;
    return GS_OK;
}

/* The resolution of a crossing's time, as ERKStep's root search has it. */
static double root_tolerance(double t, double h) { return 100.0 * DBL_EPSILON * fmax(fabs(t), fabs(h)); }

/* The root functions, and with rates their rates, at (t, y) into g and rate. */
static gs_status eval_roots(ode_integrator *o, double t, const double *y, double *g, double *rate, char *err,
                            size_t errlen)
{
    if (o->g(o->user, t, y, g) || (rate && o->g_rate(o->user, t, y, rate)))
        return gs_fail(err, errlen, GS_ERR_SOLVER, "generic integrator: the root functions failed at t = %.9g", t);
    return GS_OK;
}

/* A fresh start at the current time and state (o->t, o->y), with the last step size (or,
 * after a step integrated again up to a crossing, the size of the step before it, which the
 * error test accepted) as the first guess. */
static gs_status start_here(ode_integrator *o, char *err, size_t errlen)
{
    realtype h = o->h_resume;
    o->h_resume = 0;
    o->t_ends = NAN;
    if (h == 0.0) ODE_CHECK(ERKStepGetLastStep(o->erk_mem, &h));
    if (o->nroots > 0) {
        /* ERKStep takes a root function exactly at zero at a start for inactive, and its
         * value a tenth of the first step later as where it starts: a contact shorter than
         * that would go unseen.  A small first step keeps that look ahead short. */
        gs_status st = eval_roots(o, o->t, VDATA(o->y), o->gv, NULL, err, errlen);
        if (st != GS_OK) return st;
        int zero = 0;
        for (int i = 0; i < o->nroots; i++) zero |= o->gv[i] == 0.0;
        if (zero) h *= 1e-3;
    }
    if (h != 0.0) ODE_CHECK(ERKStepSetInitStep(o->erk_mem, h));
    ODE_CHECK(ERKStepReset(o->erk_mem, o->t, o->y));
    return GS_OK;
}

/* The crossing of root function i, from side s at t_lo to the other at t_hi, by bisection
 * on the last step's interpolant down to ttol: *t_cross is the bracket's end past it, where
 * g_i already has its new sign (as ERKStep returns a root). */
static gs_status bisect_crossing(ode_integrator *o, int i, signed char s, double t_lo, double t_hi, double ttol,
                                 double *t_cross, char *err, size_t errlen)
{
    while (t_hi - t_lo > ttol) {
        const double t_mid = 0.5 * (t_lo + t_hi);
        ODE_CHECK(ERKStepGetDky(o->erk_mem, t_mid, 0, o->dense));
        gs_status st = eval_roots(o, t_mid, VDATA(o->dense), o->gv, NULL, err, errlen);
        if (st != GS_OK) return st;
        if (beyond(o->gv[i], s))
            t_hi = t_mid;
        else
            t_lo = t_mid;
    }
    *t_cross = t_hi;
    return GS_OK;
}

/* The extremum of root function i inside [t_lo, t_hi], where its rate turns from toward
 * side s's boundary (s·ġ < 0) to away from it: the rate's zero by bisection on the last
 * step's interpolant down to ttol; *g_ext is g_i there. */
static gs_status find_extremum(ode_integrator *o, int i, signed char s, double t_lo, double t_hi, double ttol,
                               double *t_ext, double *g_ext, char *err, size_t errlen)
{
    double *g = o->gv, *rate = o->gv + o->nroots;
    while (t_hi - t_lo > ttol) {
        const double t_mid = 0.5 * (t_lo + t_hi);
        ODE_CHECK(ERKStepGetDky(o->erk_mem, t_mid, 0, o->dense));
        gs_status st = eval_roots(o, t_mid, VDATA(o->dense), g, rate, err, errlen);
        if (st != GS_OK) return st;
        if (s * rate[i] < 0)
            t_lo = t_mid;
        else
            t_hi = t_mid;
    }
    *t_ext = 0.5 * (t_lo + t_hi);
    ODE_CHECK(ERKStepGetDky(o->erk_mem, *t_ext, 0, o->dense));
    gs_status st = eval_roots(o, *t_ext, VDATA(o->dense), g, NULL, err, errlen);
    *g_ext = g[i];
    return st;
}

/* After a step that reported no root (it ended at o->t with o->y): the first root function
 * that crossed zero and back inside it (a contact shorter than the step).  Each g_i holds
 * its side s at both ends; only where its rate turns inside the step from toward the
 * boundary to away from it (s·ġ from < 0 to > 0: an extremum on the way to zero) and the
 * ends lie near enough for the extremum to reach it — within h·|Δġ|, twice what a quadratic
 * through the ends' rates dips — is that extremum found (its rate's zero on the step's
 * interpolant) and, beyond zero, its first crossing bracketed.  *which is its index (−1:
 * none), *t_cross the end past the crossing, *t_lo the step's start. */
static gs_status step_excursion(ode_integrator *o, int *which, double *t_cross, double *t_lo, char *err,
                                size_t errlen)
{
    *which = -1;
    *t_cross = o->t;
    const int nr = o->nroots;
    realtype h = 0;
    ODE_CHECK(ERKStepGetLastStep(o->erk_mem, &h));
    *t_lo = o->t - h;
    /* the ends: the start from the step before where it ended there, else on the
     * interpolant (exact at the step's start) */
    gs_status st = GS_OK;
    if (o->t_ends == *t_lo) {
        memcpy(o->g_start, o->g_end, (size_t)nr * sizeof *o->g_start);
        memcpy(o->rate_start, o->rate_end, (size_t)nr * sizeof *o->rate_start);
    } else {
        ODE_CHECK(ERKStepGetDky(o->erk_mem, *t_lo, 0, o->dense));
        st = eval_roots(o, *t_lo, VDATA(o->dense), o->g_start, o->rate_start, err, errlen);
    }
    if (st == GS_OK) st = eval_roots(o, o->t, VDATA(o->y), o->g_end, o->rate_end, err, errlen);
    if (st != GS_OK) return st;
    o->t_ends = o->t;
    const double ttol = root_tolerance(o->t, h);
    for (int i = 0; i < nr; i++) {
        const signed char s = o->side[i];
        const double ga = s * o->g_start[i], gb = s * o->g_end[i], ra = s * o->rate_start[i], rb = s * o->rate_end[i];
        if (!(ga >= 0 && gb >= 0 && ra < 0 && rb > 0)) continue;
        if (fmin(ga, gb) > fabs(h) * (rb - ra)) continue;
        double t_e = 0, g_e = 0;
        if ((st = find_extremum(o, i, s, *t_lo, o->t, ttol, &t_e, &g_e, err, errlen)) != GS_OK) return st;
        if (!beyond(g_e, s) || !(t_e - *t_lo > 2 * ttol)) continue;
        double tc = t_e;
        if ((st = bisect_crossing(o, i, s, *t_lo, t_e, ttol, &tc, err, errlen)) != GS_OK) return st;
        if (*which < 0 || tc < *t_cross) {
            *which = i;
            *t_cross = tc;
        }
    }
    return GS_OK;
}

/* The sides at a stop (y(t) in o->y): a root function that reports no crossing and lies on
 * the other side of the one it holds crossed where nothing located it — it is reported
 * here, late. */
static gs_status check_sides(ode_integrator *o, int *dirs, char *err, size_t errlen)
{
    gs_status st = eval_roots(o, o->t, VDATA(o->y), o->gv, NULL, err, errlen);
    if (st != GS_OK) return st;
    for (int i = 0; i < o->nroots; i++) {
        if (dirs[i] || !beyond(o->gv[i], o->side[i])) continue;
        dirs[i] = o->gv[i] > 0 ? 1 : -1;
        o->side[i] = (signed char)dirs[i];
        o->unlocated++;
    }
    return GS_OK;
}

/* Integrate the last step again from its start t_lo (its state, exact on the interpolant)
 * up to the crossing it found, without root functions: it is the crossing's (ERKStep would
 * only search for it again); and resume afterwards with that step's size. */
static gs_status restart_step(ode_integrator *o, double t_lo, char *err, size_t errlen)
{
    realtype h = 0;
    ODE_CHECK(ERKStepGetDky(o->erk_mem, t_lo, 0, o->dense));
    ODE_CHECK(ERKStepGetLastStep(o->erk_mem, &h));
    if (h != 0.0) ODE_CHECK(ERKStepSetInitStep(o->erk_mem, h));
    ODE_CHECK(ERKStepRootInit(o->erk_mem, 0, NULL));
    ODE_CHECK(ERKStepReset(o->erk_mem, t_lo, o->dense));
    o->h_resume = h;
    o->t = t_lo;
    o->t_ends = NAN;
    return GS_OK;
}

/* At the end of a step integrated again up to the crossings dirs (o->t, o->y; no root
 * functions): g into o->gv, and where a crossing function's state there is still short of
 * its new side — the step's interpolant, on which the crossing was located, and the
 * integrated state differ at the crossing by the interpolant's error — on a little further:
 * a Newton step on the function's rate, doubled, at most three times and not past tout.
 * Another function on its held side there on the interpolant (o->g_cross) and beyond it
 * here crossed within that difference, or on such a bit: a crossing here too (in dirs). */
static gs_status reach_new_sides(ode_integrator *o, int *dirs, double tout, char *err, size_t errlen)
{
    double *g = o->gv, *rate = o->gv + o->nroots;
    for (int tries = 0;; tries++) {
        gs_status st = eval_roots(o, o->t, VDATA(o->y), g, o->g_rate ? rate : NULL, err, errlen);
        if (st != GS_OK) return st;
        for (int i = 0; i < o->nroots; i++)
            if (!dirs[i] && beyond(g[i], o->side[i]) && !beyond(o->g_cross[i], o->side[i])) dirs[i] = -o->side[i];
        if (!o->g_rate || tries == 3 || !(o->t < tout)) return GS_OK;
        double dt = 0;
        for (int i = 0; i < o->nroots; i++) {
            if (!dirs[i] || !beyond(g[i], (signed char)dirs[i])) continue;
            if (!(dirs[i] * rate[i] > 0)) return GS_OK; /* not on its way there */
            dt = fmax(dt, -2.0 * g[i] / rate[i]);
        }
        if (dt == 0) return GS_OK;
        const double stop = fmin(o->t + dt + root_tolerance(o->t, dt), tout);
        ODE_CHECK(ERKStepSetStopTime(o->erk_mem, stop));
        realtype tret = o->t;
        const int flag = ERKStepEvolve(o->erk_mem, stop, o->y, &tret, ARK_NORMAL);
        if (flag < 0) return ode_error(o, "ERKStepEvolve", flag, err, errlen);
        o->t = tret;
    }
}

/* The root functions again after a step integrated again. */
static gs_status resume_roots(ode_integrator *o, char *err, size_t errlen)
{
    ODE_CHECK(ERKStepRootInit(o->erk_mem, o->nroots, ode_roots));
    ODE_CHECK(ERKStepSetNoInactiveRootWarn(o->erk_mem));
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
    /* With rates every step is looked at (one step per call); stop is tout, or a crossing
     * up to which its step is integrated again (again; pending: a crossing of a contact
     * shorter than that step, to report there). */
    const int task = o->g_rate ? ARK_ONE_STEP : ARK_NORMAL;
    double stop = tout;
    int again = 0, pending = -1;
    ODE_CHECK(ERKStepSetStopTime(o->erk_mem, stop));
    for (;;) {
        realtype tret = o->t;
        const int flag = ERKStepEvolve(o->erk_mem, stop, o->y, &tret, task);
        if (flag < 0) return ode_error(o, "ERKStepEvolve", flag, err, errlen);
        o->t = tret;
        gs_status st;
        if (flag == ARK_ROOT_RETURN) {
            ODE_CHECK(ERKStepGetRootInfo(o->erk_mem, o->info));
            /* a crossing to the side a function already holds (a root found again just past
             * a stop that was put at it) changes nothing */
            int crossed = 0;
            for (int i = 0; i < o->nroots; i++) {
                const int d = o->info[i] > 0 ? 1 : (o->info[i] < 0 ? -1 : 0);
                dirs[i] = d != o->side[i] ? d : 0;
                crossed |= dirs[i] != 0;
            }
            if (!crossed) continue;
            realtype t_cur = 0, h = 0;
            ODE_CHECK(ERKStepGetCurrentTime(o->erk_mem, &t_cur));
            ODE_CHECK(ERKStepGetLastStep(o->erk_mem, &h));
            const double t_lo = t_cur - h, ttol = root_tolerance(tret, h);
            if (!(tret - t_lo > ttol)) break;
            /* The state at the crossing on the interpolant of a step whose part beyond it was
             * integrated with the functions on their old sides: where f depends on the sides
             * (a Jacobian held per piece) that part is wrong, and so is the interpolated
             * state.  The step is integrated again up to the crossing. */
            if ((st = eval_roots(o, tret, VDATA(o->y), o->g_cross, NULL, err, errlen)) != GS_OK) return st;
            if ((st = restart_step(o, t_lo, err, errlen)) != GS_OK) return st;
            stop = tret;
            again = 1;
            ODE_CHECK(ERKStepSetStopTime(o->erk_mem, stop));
            continue;
        }
        if (task == ARK_ONE_STEP && !again) {
            /* a step ended without a root: a crossing and its return inside it? */
            int which;
            double t_cross, t_lo;
            if ((st = step_excursion(o, &which, &t_cross, &t_lo, err, errlen)) != GS_OK) return st;
            if (which >= 0) {
                ODE_CHECK(ERKStepGetDky(o->erk_mem, t_cross, 0, o->dense));
                if ((st = eval_roots(o, t_cross, VDATA(o->dense), o->g_cross, NULL, err, errlen)) != GS_OK) return st;
                if ((st = restart_step(o, t_lo, err, errlen)) != GS_OK) return st;
                stop = t_cross;
                again = 1;
                pending = which;
                ODE_CHECK(ERKStepSetStopTime(o->erk_mem, stop));
                continue;
            }
        }
        if (o->t < stop) continue;
        if (!again) break; /* at tout */
        /* The step integrated again has reached the crossing (of a contact shorter than
         * the step: pending).  Its state there need not lie on the new side (or at zero),
         * as the interpolant's did: then the crossing is a little further on, and is found
         * again from here — reported here, the function would hold a side that the rest of
         * the contact might never cross back from. */
        if (pending >= 0) dirs[pending] = -o->side[pending];
        if ((st = reach_new_sides(o, dirs, tout, err, errlen)) != GS_OK) return st;
        if ((st = resume_roots(o, err, errlen)) != GS_OK) return st;
        int crossed = 0;
        for (int i = 0; i < o->nroots; i++) {
            if (dirs[i] && beyond(o->gv[i], (signed char)dirs[i])) dirs[i] = 0;
            crossed |= dirs[i] != 0;
        }
        if (crossed) {
            if (pending >= 0 && dirs[pending]) o->brief++;
            break; /* the caller starts the next piece here (ode_reset) */
        }
        if ((st = start_here(o, err, errlen)) != GS_OK) return st;
        again = 0;
        pending = -1;
        stop = tout;
        ODE_CHECK(ERKStepSetStopTime(o->erk_mem, stop));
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
    memcpy(VDATA(o->y), y, (size_t)o->n * sizeof *y);
    gs_status st = start_here(o, err, errlen);
    if (st == GS_OK) o->restarts++;
    return st;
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
