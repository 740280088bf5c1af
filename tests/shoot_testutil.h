/* shoot_testutil.h — the shooting tests' shared set-up: a shoot problem from a
 * configuration, and Newton from a state at phase 0 (test_shoot.c, test_shoot_slow.c). */
#ifndef GS_SHOOT_TESTUTIL_H
#define GS_SHOOT_TESTUTIL_H

#include <stdlib.h>

#include "testutil.h"

#include "shoot.h"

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

#endif
