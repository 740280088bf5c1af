/* shoot_testutil.h — the shooting tests' shared set-up: a shoot problem from a
 * configuration, Newton from a state at phase 0 (test_shoot.c, test_shoot_slow.c), and the
 * integrator's stroboscopic points that confirm what shooting found (test_shoot_slow.c,
 * third_orbit.h). */
#ifndef GS_SHOOT_TESTUTIL_H
#define GS_SHOOT_TESTUTIL_H

#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "integ.h"
#include "model.h"
#include "shoot.h"
#include "tolerance.h"

/* A problem of period p (common periods) over `segments` segments (0: shoot's choice). */
static inline shoot_problem *make(const gs_config *cfg, int p, int segments, double rtol, double tol)
{
    char err[512];
    const shoot_options o = {.period = p, .segments = segments, .rtol = rtol, .tol = tol, .max_iters = 30};
    shoot_problem *sp = NULL;
    if (shoot_create(&sp, cfg, NULL, &o, err, sizeof err) != GS_OK) fail_msg("shoot_create: %s", err);
    return sp;
}

/* Newton from s0 (at phase 0) spread over the segments; S (10 m) is allocated here. */
static inline double *solve_from(shoot_problem *sp, const double *s0, shoot_info *info)
{
    char err[512];
    double *S = malloc(shoot_unknowns(sp) * sizeof *S);
    assert_non_null(S);
    if (shoot_spread(sp, s0, S, err, sizeof err) != GS_OK) fail_msg("shoot_spread: %s", err);
    if (shoot_solve(sp, S, info, err, sizeof err) != GS_OK) fail_msg("shoot_solve: %s", err);
    return S;
}

/* The integrator (integ.h, at rtol) from s0 at phase 0 over `transient` common periods of
 * cfg's model, then count more: P[0] … P[count] the stroboscopic points from there (count + 1
 * states), and the state scales (tolerance.h) into D. */
static inline void stroboscopic_points(const gs_config *cfg, double rtol, const double *s0, long transient, int count,
                                       double (*P)[MODEL_NSTATE], double *D)
{
    char err[512];
    gear_model m;
    if (model_init(&m, &cfg->model, err, sizeof err) != GS_OK) fail_msg("model_init: %s", err);
    tolerance_scales(&m, D);
    run_options r = cfg->run;
    r.rtol = rtol;
    integ_workspace *ws = NULL;
    if (integ_workspace_create(&ws, err, sizeof err) != GS_OK) fail_msg("integ_workspace_create: %s", err);
    const double Tc = m.d.common_period;
    memcpy(P[0], s0, sizeof P[0]);
    if (integ_run(ws, &m, &r, 0.0, P[0], (double)transient * Tc, NULL, NULL, P[0], NULL, NULL, err, sizeof err) != GS_OK)
        fail_msg("integ_run: %s", err);
    for (int k = 1; k <= count; k++) {
        memcpy(P[k], P[k - 1], sizeof P[k]);
        if (integ_run(ws, &m, &r, 0.0, P[k], Tc, NULL, NULL, P[k], NULL, NULL, err, sizeof err) != GS_OK)
            fail_msg("integ_run: %s", err);
    }
    integ_workspace_free(ws);
}

#endif
