/* test_shoot_slow.c — shooting and continuation checks that take minutes (tier: slow).
 *
 * 1. Unstable orbits at chaotic speeds (defaults, 1500 and 900 r/min): multiple shooting
 *    from a close return of the integrated trajectory converges, max |μ| > 1; at 900 r/min
 *    one period integrated from the orbit stays within 1e-6 of y_p's p2p of its segment
 *    starts (at 1500 r/min the orbits found have max |μ| of 1e5–1e8 per shaft period,
 *    which amplifies even a 1e-12 integration error past 1e-6 within one period).
 */
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "integ.h"
#include "model.h"
#include "params.h"
#include "shoot.h"
#include "shoot_start.h"

static shoot_problem *make(const gs_config *cfg, int p, int segments, double rtol, double tol)
{
    char err[512];
    const shoot_options o = {.period = p, .segments = segments, .rtol = rtol, .tol = tol, .max_iters = 30};
    shoot_problem *sp = NULL;
    if (shoot_create(&sp, cfg, NULL, &o, err, sizeof err) != GS_OK) fail_msg("shoot_create: %s", err);
    return sp;
}

/* Newton from s0 (at phase 0) spread over the segments; S (10 m) is allocated here. */
static double *solve_from(shoot_problem *sp, const double *s0, shoot_info *info)
{
    char err[512];
    double *S = malloc(shoot_unknowns(sp) * sizeof *S);
    assert_non_null(S);
    if (shoot_spread(sp, s0, S, err, sizeof err) != GS_OK) fail_msg("shoot_spread: %s", err);
    if (shoot_solve(sp, S, info, err, sizeof err) != GS_OK) fail_msg("shoot_solve: %s", err);
    return S;
}

/* ---- 1. unstable orbits inside the chaotic range ---- */

/* Multiple shooting from a close return of the trajectory at speed; the orbit, max |μ|
 * and how far one period integrated from it (segment by segment ends compared, the
 * integration carried on) strays from it relative to y_p's p2p. */
static void unstable_orbit(const char *speed, double *max_mu, double *stray)
{
    gs_config cfg;
    config_defaults(&cfg);
    set(&cfg, "speed_rpm", speed);
    char err[512];
    cfg.run.rtol = 1e-10;
    double s0[MODEL_NSTATE], dist;
    assert_int_equal(shoot_start_recurrence(&cfg, 1, 400, s0, &dist, err, sizeof err), GS_OK);
    shoot_problem *sp = make(&cfg, 1, 0, 1e-12, 1e-9);
    shoot_info info;
    double *S = solve_from(sp, s0, &info);
    gear_model m;
    assert_int_equal(model_init(&m, &cfg.model, err, sizeof err), GS_OK);
    shoot_measure ms;
    assert_int_equal(shoot_measure_orbit(sp, S, &ms, NULL, err, sizeof err), GS_OK);
    const double size = ms.obs.stat[OBS_YP].p2p;
    run_options r = cfg.run;
    r.rtol = 1e-12;
    double y[MODEL_NSTATE], worst = 0;
    memcpy(y, S, sizeof y);
    const int mseg = shoot_segments(sp);
    integ_workspace *ws = NULL;
    assert_int_equal(integ_workspace_create(&ws, err, sizeof err), GS_OK);
    for (int j = 1; j <= mseg; j++) {
        const double t0 = shoot_period(sp) * (j - 1) / mseg, t1 = shoot_period(sp) * j / mseg;
        assert_int_equal(integ_run(ws, &m, &r, t0, y, t1, NULL, NULL, y, NULL, NULL, err, sizeof err), GS_OK);
        const double *want = S + (size_t)(j % mseg) * MODEL_NSTATE;
        for (int i = 0; i < MODEL_DOF; i++)
            if (i != Q_ZP && i != Q_ZG) worst = fmax(worst, fabs(y[i] - want[i]) / size);
    }
    integ_workspace_free(ws);
    printf("  defaults, %s r/min: close return %.3g, %d segments, %d iterations (residual %.2g), max |mu| %.4g; one "
           "period integrated from it strays %.2g of y_p's p2p (%.4g um)\n",
           speed, dist, mseg, info.iters, info.residual, info.max_multiplier, worst, size * 1e6);
    *max_mu = info.max_multiplier;
    *stray = worst;
    free(S);
    shoot_free(sp);
}

/* 1500 r/min: converges, unstable; the integration check at 900 r/min, also chaotic
 * (results/speed), where max |μ| is a few hundred. */
static void test_unstable(void **state)
{
    (void)state;
    double mu, stray;
    unstable_orbit("1500", &mu, &stray);
    assert_true(mu > 1.0);
    unstable_orbit("900", &mu, &stray);
    assert_true(mu > 1.0);
    assert_true(stray < 1e-6);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_unstable),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
