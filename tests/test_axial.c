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
 *
 * The transmission error's axial part e_z (MODEL.md §5) likewise reaches only the axial
 * rows.  The model with e_z negated is the earlier transcription of §5 (δ_z = (z_p − z_g)
 * − δ_y tan β, i.e. +e_z): integrated side by side with the model itself (integ_run and
 * the observer, no detector in between), every transverse observable is the same — so the
 * radial outputs of the δ_z correction equal those of the code before it — while z_p's p2p
 * is not.
 *  - the smoke sweep's grid (sweeps/smoke.ini: 600–1400 r/min × b_b = 0, 20 μm, defaults,
 *    10 shaft periods of transient and a window of 8) with rk4: to 1e-9 of each p2p (in
 *    fact exactly), periodic and chaotic jobs alike;
 *  - a continuation chain over the same speeds (b_b = 20 μm, up, each job from the last
 *    one's final state) with rk4: the same, and the transverse half of every handed-on
 *    state identical;
 *  - the grid's b_b = 0 jobs (periodic) with erk at rtol 1e-10: to the solver's accuracy,
 *    1e-5 of p2p (the step sizes see the axial error too).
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

/* ---- the axial transmission error against its earlier sign ---- */

/* Statistics of the window [t_from, t_end] of m from (0, s0); s_final receives the end state. */
static void integrate_window(const gear_model *m, const run_options *run, const double *s0, double t_from,
                             double t_end, obs_result *r, double *s_final)
{
    char err[512];
    integ_workspace *ws = NULL;
    assert_int_equal(integ_workspace_create(&ws, err, sizeof err), GS_OK);
    observer o;
    assert_int_equal(observe_init(&o, m, t_from, t_end, 0, 0, err, sizeof err), GS_OK);
    double t_final;
    integ_stats st;
    if (integ_run(ws, m, run, 0.0, s0, t_end, observe_segment, &o, s_final, &t_final, &st, err, sizeof err) != GS_OK)
        fail_msg("integ_run: %s", err);
    observe_result(&o, r);
    observe_free(&o);
    integ_workspace_free(ws);
}

/* The largest difference of the transverse observables of a and b relative to each one's
 * p2p in a (asserted ≤ tol), the force ratio and regime equal; returns the largest. */
static double transverse_difference(const obs_result *a, const obs_result *b, double tol, const char *what)
{
    double worst = 0;
    for (size_t i = 0; i < sizeof transverse / sizeof transverse[0]; i++) {
        const int c = transverse[i];
        const obs_stat *s = &a->stat[c], *d = &b->stat[c];
        assert_true(s->p2p > 0);
        const double got[5] = {d->mean, d->min, d->max, d->p2p, d->rms};
        const double exp[5] = {s->mean, s->min, s->max, s->p2p, s->rms};
        for (int k = 0; k < 5; k++) {
            worst = fmax(worst, fabs(got[k] - exp[k]) / s->p2p);
            if (!(fabs(got[k] - exp[k]) <= tol * s->p2p))
                fail_msg("%s: %s differs by %.3g of its p2p (bound %g)", what, observe_channel_names[c],
                         fabs(got[k] - exp[k]) / s->p2p, tol);
        }
    }
    assert_close(b->force_ratio, a->force_ratio, tol, 0, "force ratio");
    assert_int_equal(b->regime, a->regime);
    return worst;
}

/* The defaults at speed rpm and bearing clearance b_b (μm), method given. */
static void smoke_job(gs_config *cfg, double rpm, double b_b, const char *method)
{
    config_defaults(cfg);
    char v[32];
    snprintf(v, sizeof v, "%g", rpm);
    set(cfg, "speed_rpm", v);
    snprintf(v, sizeof v, "%g", b_b);
    set(cfg, "bearing_clearance_um", v);
    set(cfg, "method", method);
}

/* m and its mirror with the axial transmission error of the other sign. */
static void model_and_mirror(const gs_config *cfg, gear_model *m, gear_model *mirror)
{
    char err[512];
    assert_int_equal(model_init(m, &cfg->model, err, sizeof err), GS_OK);
    *mirror = *m;
    mirror->e_z = -m->e_z;
    assert_true(m->e_z > 0);
}

static const double smoke_rpm[] = {600, 800, 1000, 1200, 1400};
enum { SMOKE_SPEEDS = sizeof smoke_rpm / sizeof smoke_rpm[0] };

static void test_axial_te_smoke_grid_rk4(void **state)
{
    (void)state;
    double worst = 0;
    for (int b = 0; b < 2; b++)
        for (int k = 0; k < SMOKE_SPEEDS; k++) {
            gs_config cfg;
            smoke_job(&cfg, smoke_rpm[k], b ? 20 : 0, "rk4");
            gear_model m, mirror;
            model_and_mirror(&cfg, &m, &mirror);
            /* sweeps/smoke.ini: 10 shaft periods of transient, 8 recorded */
            const double T = m.d.common_period, rest[MODEL_NSTATE] = {0};
            double sa[MODEL_NSTATE], sb[MODEL_NSTATE];
            obs_result a, o;
            integrate_window(&m, &cfg.run, rest, 10 * T, 18 * T, &a, sa);
            integrate_window(&mirror, &cfg.run, rest, 10 * T, 18 * T, &o, sb);
            char what[96];
            snprintf(what, sizeof what, "%g r/min, b_b = %d um", smoke_rpm[k], b ? 20 : 0);
            worst = fmax(worst, transverse_difference(&a, &o, 1e-9, what));
            const double zn = a.stat[OBS_ZP].p2p, zo = o.stat[OBS_ZP].p2p;
            printf("  %s: z_p p2p %.4g um (earlier sign %.4g um)\n", what, zn * 1e6, zo * 1e6);
            assert_true(fabs(zn - zo) > 0.1 * zo);
        }
    printf("  smoke grid, rk4: the transverse observables differ by at most %.3g of their p2p\n", worst);
}

static void test_axial_te_continuation_rk4(void **state)
{
    (void)state;
    double sa[MODEL_NSTATE] = {0}, sb[MODEL_NSTATE] = {0}, worst = 0;
    for (int k = 0; k < SMOKE_SPEEDS; k++) {
        gs_config cfg;
        smoke_job(&cfg, smoke_rpm[k], 20, "rk4");
        gear_model m, mirror;
        model_and_mirror(&cfg, &m, &mirror);
        const double T = m.d.common_period;
        double a0[MODEL_NSTATE], b0[MODEL_NSTATE];
        memcpy(a0, sa, sizeof a0);
        memcpy(b0, sb, sizeof b0);
        obs_result a, o;
        integrate_window(&m, &cfg.run, a0, 10 * T, 18 * T, &a, sa);
        integrate_window(&mirror, &cfg.run, b0, 10 * T, 18 * T, &o, sb);
        char what[96];
        snprintf(what, sizeof what, "chain up, %g r/min", smoke_rpm[k]);
        worst = fmax(worst, transverse_difference(&a, &o, 1e-9, what));
        /* the state handed on: its transverse half identical, the axial half not */
        static const int tq[] = {Q_YP, Q_YG, Q_X};
        for (int i = 0; i < 3; i++) {
            assert_true(sa[tq[i]] == sb[tq[i]]);
            assert_true(sa[5 + tq[i]] == sb[5 + tq[i]]);
        }
        assert_true(sa[Q_ZP] != sb[Q_ZP]);
        assert_true(fabs(a.stat[OBS_ZP].p2p - o.stat[OBS_ZP].p2p) > 0.1 * o.stat[OBS_ZP].p2p);
    }
    printf("  continuation chain 600-1400 r/min (b_b = 20 um), rk4: transverse observables differ by at most %.3g "
           "of their p2p\n", worst);
}

static void test_axial_te_periodic_erk(void **state)
{
    (void)state;
    double worst = 0;
    for (int k = 0; k < SMOKE_SPEEDS; k++) {
        gs_config cfg;
        smoke_job(&cfg, smoke_rpm[k], 0, "erk");
        set(&cfg, "rtol", "1e-10");
        gear_model m, mirror;
        model_and_mirror(&cfg, &m, &mirror);
        const double T = m.d.common_period, rest[MODEL_NSTATE] = {0};
        double sa[MODEL_NSTATE], sb[MODEL_NSTATE];
        obs_result a, o;
        integrate_window(&m, &cfg.run, rest, 10 * T, 18 * T, &a, sa);
        integrate_window(&mirror, &cfg.run, rest, 10 * T, 18 * T, &o, sb);
        char what[96];
        snprintf(what, sizeof what, "%g r/min, b_b = 0, erk", smoke_rpm[k]);
        worst = fmax(worst, transverse_difference(&a, &o, 1e-5, what));
        assert_true(fabs(a.stat[OBS_ZP].p2p - o.stat[OBS_ZP].p2p) > 0.1 * o.stat[OBS_ZP].p2p);
    }
    printf("  b_b = 0 jobs, erk at rtol 1e-10: transverse observables differ by at most %.3g of their p2p\n", worst);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_periodic_rk4),
        cmocka_unit_test(test_periodic_erk),
        cmocka_unit_test(test_bearing_clearance_rk4),
        cmocka_unit_test(test_axial_te_smoke_grid_rk4),
        cmocka_unit_test(test_axial_te_continuation_rk4),
        cmocka_unit_test(test_axial_te_periodic_erk),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
