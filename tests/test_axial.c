/* test_axial.c — axial_force = dynamic keeps the one-way coupling of MODEL.md §5:
 * F_a = c_a F_y (MODEL.md §3) is driven by the transverse motion and acts only on the
 * axial rows, so every transverse observable (y_p, y_g, x, δ_y, their velocities, the force
 * ratio, the contact regime, the detected period) is the same as with axial_force = static,
 * while the axial response is not.
 *
 * Case: a periodic response with tooth impacts (b_b = 0, τ = 0, 800 r/min, period 1),
 * 300 mesh periods from rest, 20 recorded.
 *  - method = rk4 (fixed steps): the transverse arithmetic is the same for both forms, so
 *    the transverse observables agree to 1e-9 of their p2p (in fact exactly);
 *  - method = erk (adaptive, rtol 1e-10): the step sizes follow the error of all ten
 *    states, axial ones included, so the two runs take different steps; on the attracting
 *    orbit the transverse observables still agree to the solver's accuracy, 1e-5 of p2p
 *    (the least accurate are the velocity extrema, at the kinks of the tooth impacts);
 *  - with the defaults' bearing clearance (b_b = 20 μm, aperiodic at 1000 r/min, τ = 0.05)
 *    and rk4: the same to 1e-9, the axial dead zones in play.
 * In each case the axial p2p must differ between the two forms by more than 10 %.
 * tier: fast
 */
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "job.h"

static void run(const gs_config *base, const char *axial_force, job_output *out)
{
    gs_config cfg = *base;
    set(&cfg, "axial_force", axial_force);
    char err[512];
    assert_int_equal(config_validate(&cfg, err, sizeof err), GS_OK);
    integ_workspace *ws = NULL;
    assert_int_equal(integ_workspace_create(&ws, err, sizeof err), GS_OK);
    /* stroboscopic samples: the detected period is one of the transverse observables */
    gear_derived d;
    assert_int_equal(params_derive(&cfg.model, &d, err, sizeof err), GS_OK);
    const job_options jopt = {.poincare_period = run_poincare_period(&cfg.run, &d)};
    gs_status st = job_run(ws, &cfg, NULL, &jopt, out);
    integ_workspace_free(ws);
    if (st != GS_OK) fail_msg("job_run (%s): %s", axial_force, out->message);
}

/* The transverse channels: displacement and velocity of y_p, y_g, x, δ_y. */
static const int transverse[] = {OBS_YP, OBS_YG, OBS_X, OBS_DELTA_Y, OBS_V_YP, OBS_V_YG, OBS_V_X, OBS_V_DELTA_Y};

static void compare(const gs_config *cfg, const char *what, double tol, int expect_period)
{
    job_output a, b;
    run(cfg, "static", &a);
    run(cfg, "dynamic", &b);
    double worst = 0;
    char worst_what[96] = "all equal";
    for (size_t i = 0; i < sizeof transverse / sizeof transverse[0]; i++) {
        const int c = transverse[i];
        const obs_stat *s = &a.obs.stat[c], *d = &b.obs.stat[c];
        const double scale = s->p2p;
        assert_true(scale > 0);
        const double got[5] = {d->mean, d->min, d->max, d->p2p, d->rms};
        const double exp[5] = {s->mean, s->min, s->max, s->p2p, s->rms};
        for (int k = 0; k < 5; k++) {
            static const char *const sn[5] = {"mean", "min", "max", "p2p", "rms"};
            char name[96];
            snprintf(name, sizeof name, "%s %s", observe_channel_names[c], sn[k]);
            if (fabs(got[k] - exp[k]) / scale > worst) {
                worst = fabs(got[k] - exp[k]) / scale;
                snprintf(worst_what, sizeof worst_what, "%s", name);
            }
            assert_close(got[k], exp[k], 0, tol * scale, name);
        }
    }
    assert_close(b.obs.force_ratio, a.obs.force_ratio, tol, 0, "force ratio");
    assert_int_equal(b.obs.regime, a.obs.regime);
    assert_int_equal(b.period, a.period);
    if (expect_period) assert_int_equal(a.period, expect_period);
    const double zs = a.obs.stat[OBS_ZP].p2p, zd = b.obs.stat[OBS_ZP].p2p;
    printf("  %s: %ld / %ld steps, period %d, regime %s; transverse observables differ by %.3g of their p2p "
           "(%s; bound %g); z_p p2p static %.4g um, dynamic %.4g um\n",
           what, a.stats.steps, b.stats.steps, a.period, observe_regime_name(a.obs.regime), worst, worst_what, tol, zs * 1e6,
           zd * 1e6);
    assert_true(fabs(zd - zs) > 0.1 * zs);
    job_output_free(&a);
    job_output_free(&b);
}

static void periodic_case(gs_config *cfg, const char *method)
{
    config_defaults(cfg);
    set(cfg, "torque_fluct", "0");
    set(cfg, "bearing_clearance_um", "0");
    set(cfg, "speed_rpm", "800");
    set(cfg, "method", method);
    set(cfg, "rtol", "1e-10");
    set(cfg, "atol_um", "1e-9");
    cfg->run.transient_periods = 300;
    cfg->run.record_periods = 20;
}

static void test_periodic_rk4(void **state)
{
    (void)state;
    gs_config cfg;
    periodic_case(&cfg, "rk4");
    compare(&cfg, "800 r/min, b_b = 0, rk4", 1e-9, 1);
}

static void test_periodic_erk(void **state)
{
    (void)state;
    gs_config cfg;
    periodic_case(&cfg, "erk");
    compare(&cfg, "800 r/min, b_b = 0, erk", 1e-5, 1);
}

static void test_bearing_clearance_rk4(void **state)
{
    (void)state;
    gs_config cfg;
    config_defaults(&cfg);
    set(&cfg, "method", "rk4");
    cfg.run.t_end = 0.3;
    cfg.run.record_from = 0.24;
    compare(&cfg, "defaults (b_b = 20 um), rk4, 0.24-0.3 s", 1e-9, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_periodic_rk4),
        cmocka_unit_test(test_periodic_erk),
        cmocka_unit_test(test_bearing_clearance_rk4),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
