/* ode.c — the generic integrator of ode.h: ARKODE ERKStep on a system of any dimension,
 * with the same vector kernels as the gear job.  Independent of integ.c's workspace (own
 * context, vectors and memory), so that nothing here can change a gear job's results.
 */
#include "ode.h"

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
    N_Vector y, atol;
    void *erk_mem;
    ARKodeButcherTable tables[2]; /* by erk_table: Cash–Karp, Dormand–Prince */
    ARKodeButcherTable sized_for; /* the table the memory's stage vectors were made for */
    int n;
    ode_rhs_fn f;
    ode_root_fn g;
    int nroots;
    void *user;
    double rtol;
    double t;                     /* current time */
    int started;
    long restarts;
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
    if (!o->y || !o->atol) goto fail;
    if (N_VEnableFusedOps_Serial(o->y, SUNTRUE) != 0) goto fail;
    nvector_kernels_install(o->y);
    nvector_kernels_install(o->atol);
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
    if (o->ctx) SUNContext_Free(&o->ctx);
    free(o);
}

gs_status ode_start(ode_integrator *o, ode_rhs_fn f, void *user, int table_choice, double rtol, const double *atol,
                    double max_steps, int nroots, ode_root_fn g, double t0, const double *y0, char *err,
                    size_t errlen)
{
    if (nroots < 0 || (nroots > 0 && !g))
        return gs_fail(err, errlen, GS_ERR_INPUT, "generic integrator: %d root functions without a function", nroots);
    if (!(rtol > 0.0)) return gs_fail(err, errlen, GS_ERR_INPUT, "generic integrator: rtol %g is not positive", rtol);
    if (!(max_steps >= 1.0)) return gs_fail(err, errlen, GS_ERR_INPUT, "generic integrator: max_steps %g is below 1", max_steps);
    o->f = f;
    o->g = g;
    o->nroots = nroots;
    o->user = user;
    o->rtol = rtol;
    o->t = t0;
    o->started = 0;
    o->restarts = 0;
    o->solver_msg[0] = '\0';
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

gs_status ode_advance(ode_integrator *o, double tout, double *y, int *root_dirs, char *err, size_t errlen)
{
    if (root_dirs)
        for (int i = 0; i < o->nroots; i++) root_dirs[i] = 0;
    if (!o->started) return gs_fail(err, errlen, GS_ERR_INTERNAL, "generic integrator: not started");
    if (!(tout > o->t)) {
        memcpy(y, VDATA(o->y), (size_t)o->n * sizeof *y);
        return tout == o->t ? GS_OK
                            : gs_fail(err, errlen, GS_ERR_INTERNAL, "generic integrator: tout %.17g s is before t = %.17g s",
                                      tout, o->t);
    }
    ODE_CHECK(ERKStepSetStopTime(o->erk_mem, tout));
    realtype tret = o->t;
    int flag = ERKStepEvolve(o->erk_mem, tout, o->y, &tret, ARK_NORMAL);
    if (flag < 0) return ode_error(o, "ERKStepEvolve", flag, err, errlen);
    o->t = tret;
    if (flag == ARK_ROOT_RETURN && root_dirs) ODE_CHECK(ERKStepGetRootInfo(o->erk_mem, root_dirs));
    const double *yd = VDATA(o->y);
    for (int i = 0; i < o->n; i++)
        if (!isfinite(yd[i])) return gs_fail(err, errlen, GS_ERR_NAN, "component %d is not finite at t = %.9g s", i, tret);
    memcpy(y, yd, (size_t)o->n * sizeof *y);
    return GS_OK;
}

gs_status ode_reset(ode_integrator *o, const double *y, char *err, size_t errlen)
{
    if (!o->started) return gs_fail(err, errlen, GS_ERR_INTERNAL, "generic integrator: not started");
    realtype h = 0;
    ODE_CHECK(ERKStepGetLastStep(o->erk_mem, &h));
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
    if (!o->erk_mem) return;
    long nst = 0, nfe = 0, netf = 0;
    /* counters of a live memory: these getters fail only for a NULL memory */
    if (ERKStepGetNumSteps(o->erk_mem, &nst) == ARK_SUCCESS) s->steps += nst;
    if (ERKStepGetNumRhsEvals(o->erk_mem, &nfe) == ARK_SUCCESS) s->rhs_evals += nfe;
    if (ERKStepGetNumErrTestFails(o->erk_mem, &netf) == ARK_SUCCESS) s->rejected += netf;
}
