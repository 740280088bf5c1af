/* test_settle.c — job_run's stroboscopic analysis on the integrated model: `transient =
 * auto`, the window's period and the dominant spectral order (the detector alone, on
 * synthetic signals: test_settle_unit.c).
 *
 * 1. transient = fixed integrates exactly as a plain observer run does (same numbers).
 * 2. A periodic case (b_b = 0, τ = 0, 1000 r/min: period 1) settles in far fewer periods
 *    than a long fixed transient, on a whole common period, and its Poincaré points and
 *    peak-to-peak agree with the long run's to the settle tolerance; the final state is
 *    the window's end, and a job continued from it settles at once on the same point.
 * 3. A period-2 case (b_b = 0, τ = 0, 2600 r/min) is found period 2 both ways and the
 *    two points agree.
 * 3b. With torque fluctuation (shaft-period stroboscope, 3000 r/min) auto settles within
 *    four shaft periods on the long run's point and peak-to-peak.
 * 4. The chaotic case (defaults with τ = 0 at 1000 r/min, MODEL.md §8) is aperiodic over
 *    100 mesh periods, and transient = auto ends its transient by the aperiodic verdict
 *    (settle.h) before the cap t_end, on a whole common period, and reports it aperiodic.
 * 5. f_dom_order on linear cases whose spectrum is known: mesh order 1 for the
 *    transmission error alone, 1/z_p for the torque fluctuation alone.
 * 6. transient = auto without record_periods is refused ("record_periods: …").
 * tier: fast
 */
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "job.h"
#include "poincare.h"

static integ_workspace *ws;

static int sanitized(void)
{
    const char *s = getenv("GS_SANITIZE");
    return s && s[0] && strcmp(s, "0") != 0;
}

/* b_b = 0, τ = 0 at `rpm`: periodic responses (period 1 at 1000 r/min, 2 at 2600). */
static void periodic_config(gs_config *cfg, const char *rpm)
{
    config_defaults(cfg);
    set(cfg, "bearing_clearance_um", "0");
    set(cfg, "torque_fluct", "0");
    set(cfg, "speed_rpm", rpm);
    set(cfg, "record_periods", "20");
}

static void run(const gs_config *cfg, job_output *out)
{
    char err[512];
    if (config_validate(cfg, err, sizeof err) != GS_OK) fail_msg("config: %s", err);
    gear_model m;
    assert_int_equal(model_init(&m, &cfg->model, err, sizeof err), GS_OK);
    const job_options opt = {.samples_per_period = 0, .poincare_period = run_poincare_period(&cfg->run, &m.d)};
    if (job_run(ws, cfg, NULL, &opt, out) != GS_OK) fail_msg("job_run: %s", out->message);
}

/* The repeat tolerances the engine uses, from the long run's window (its sizes). */
static void window_tolerances(const gs_config *cfg, const job_output *o, double *tol)
{
    double size[2] = {0, 0};
    for (int i = 0; i < MODEL_DOF; i++) {
        size[0] = fmax(size[0], o->obs.stat[OBS_YP + i].p2p);
        size[1] = fmax(size[1], o->obs.stat[OBS_V_YP + i].p2p);
    }
    for (int i = 0; i < MODEL_NSTATE; i++) tol[i] = cfg->run.settle_tol * size[i < MODEL_DOF ? 0 : 1];
}

/* max over states of |a − b| / tol */
static double distance(const double *a, const double *b, const double *tol)
{
    double d = 0;
    for (int i = 0; i < MODEL_NSTATE; i++) d = fmax(d, fabs(a[i] - b[i]) / tol[i]);
    return d;
}

static void assert_whole_periods(double t, double T, const char *what)
{
    const double k = t / T;
    assert_close(k, round(k), 0, 1e-9, what);
}

static void test_fixed_path_unchanged(void **state)
{
    (void)state;
    gs_config cfg;
    config_defaults(&cfg);
    set(&cfg, "t_end", "0.06");
    set(&cfg, "record_from", "0.05");
    /* fresh workspaces for both: integ.c's rhs_evals counter of a job depends on whether
     * the workspace ran a job before (the solution does not) */
    integ_workspace *w1, *w2;
    char werr[256];
    assert_int_equal(integ_workspace_create(&w1, werr, sizeof werr), GS_OK);
    assert_int_equal(integ_workspace_create(&w2, werr, sizeof werr), GS_OK);
    job_output out;
    const job_options opt = {.samples_per_period = 16, .poincare_period = 0};
    assert_int_equal(job_run(w1, &cfg, NULL, &opt, &out), GS_OK);

    /* the same integration by hand: observer straight into integ_run */
    char err[512];
    gear_model m;
    assert_int_equal(model_init(&m, &cfg.model, err, sizeof err), GS_OK);
    observer o;
    assert_int_equal(observe_init(&o, &m, 0.05, 0.06, 16, 0, err, sizeof err), GS_OK);
    const double rest[MODEL_NSTATE] = {0};
    double s_final[MODEL_NSTATE], t_final;
    integ_stats st;
    assert_int_equal(integ_run(w2, &m, &cfg.run, 0.0, rest, 0.06, observe_segment, &o, s_final, &t_final, &st, err,
                               sizeof err),
                     GS_OK);
    obs_result r;
    observe_result(&o, &r);
    assert_int_equal(out.stats.steps, st.steps);
    assert_int_equal(out.stats.rhs_evals, st.rhs_evals);
    assert_true(out.t_final == t_final);
    assert_memory_equal(out.s_final, s_final, sizeof s_final);
    for (int c = 0; c < OBS_COUNT; c++) {
        assert_true(out.obs.stat[c].mean == r.stat[c].mean);
        assert_true(out.obs.stat[c].p2p == r.stat[c].p2p);
        assert_true(out.obs.stat[c].rms == r.stat[c].rms);
    }
    assert_int_equal(out.observer.n_samples, o.n_samples);
    assert_memory_equal(out.observer.samples, o.samples, o.n_samples * OBS_TS_COLS * sizeof *o.samples);
    assert_true(out.transient_s == 0.05);
    assert_true(isfinite(out.f_dom_order));
    observe_free(&o);
    job_output_free(&out);
    integ_workspace_free(w1);
    integ_workspace_free(w2);
}

static void test_auto_matches_long_fixed_period1(void **state)
{
    (void)state;
    gs_config fixed, autoc;
    periodic_config(&fixed, "1000");
    set(&fixed, "transient_periods", sanitized() ? "300" : "600");
    periodic_config(&autoc, "1000");
    set(&autoc, "transient", "auto");
    job_output lf, au;
    run(&fixed, &lf);
    run(&autoc, &au);
    const double Tc = au.model.d.common_period;
    assert_int_equal(lf.period, 1);
    assert_int_equal(au.period, 1);
    /* the window starts on a whole common period, after the minimum, well before the long run's */
    assert_whole_periods(au.transient_s, Tc, "auto window start in common periods");
    assert_true(au.transient_s >= autoc.run.settle_min_periods * Tc - 1e-12);
    assert_true(au.transient_s < 0.25 * lf.transient_s);
    /* the same Poincaré point and the same peak-to-peak, to the settle tolerance */
    double tol[MODEL_NSTATE];
    window_tolerances(&fixed, &lf, tol);
    assert_int_equal(au.observer.n_poincare, 21);
    for (size_t k = 0; k < au.observer.n_poincare; k++) {
        const double d = distance(au.observer.poincare + k * OBS_PC_COLS + 1, lf.observer.poincare + 1, tol);
        if (!(d <= 1.0)) fail_msg("auto Poincaré point %zu is %.3g tolerances from the long run's", k, d);
    }
    for (int c = 0; c < OBS_DISPLACEMENTS; c++)
        assert_close(au.obs.stat[c].p2p, lf.obs.stat[c].p2p, autoc.run.settle_tol, 1e-12, observe_channel_names[c]);
    /* the job ends at the window's end: the last Poincaré point is its final state */
    assert_close(au.t_final, au.transient_s + 20 * Tc, 1e-12, 0, "t_final");
    assert_whole_periods(au.t_final, Tc, "t_final in common periods");
    const double *last = au.observer.poincare + (au.observer.n_poincare - 1) * OBS_PC_COLS;
    assert_close(last[0], au.t_final, 1e-12, 0, "last Poincaré time");
    for (int i = 0; i < MODEL_NSTATE; i++) assert_close(au.s_final[i], last[1 + i], 0, 1e-9 * tol[i], "s_final");

    /* continuation: from that state the next job settles at the minimum, on the same point */
    job_output next;
    gear_model m;
    char err[256];
    assert_int_equal(model_init(&m, &autoc.model, err, sizeof err), GS_OK);
    const job_options opt = {.poincare_period = run_poincare_period(&autoc.run, &m.d)};
    assert_int_equal(job_run(ws, &autoc, au.s_final, &opt, &next), GS_OK);
    assert_int_equal(next.period, 1);
    /* it settles as early as the test can decide: the whole-orbit test and the convergence
     * test (2L + POINCARE_GROUP samples at lag L = n_sub) first pass at mesh sample
     * max(need, 2L + POINCARE_GROUP) − 1, differences at the solver's error passing at once,
     * with the candidate window of the common period before */
    const double T_m = m.d.mesh_period;
    const long n_sub = lround(opt.poincare_period / T_m), n_common = lround(Tc / T_m);
    const long need = (long)poincare_lag_samples_needed(1, (int)n_sub);
    const long first = need > 2 * n_sub + POINCARE_GROUP ? need : 2 * n_sub + POINCARE_GROUP;
    const double earliest = fmax((double)((first - 2) / n_common) * Tc, ceil(autoc.run.settle_min_periods) * Tc);
    assert_close(next.transient_s, earliest, 1e-12, 0, "continued job's transient");
    assert_true(distance(next.observer.poincare + 1, lf.observer.poincare + 1, tol) <= 1.0);
    job_output_free(&next);
    job_output_free(&lf);
    job_output_free(&au);
}

static void test_auto_matches_long_fixed_period2(void **state)
{
    (void)state;
    gs_config fixed, autoc;
    periodic_config(&fixed, "2600");
    set(&fixed, "transient_periods", "1000");
    periodic_config(&autoc, "2600");
    set(&autoc, "transient", "auto");
    job_output lf, au;
    run(&fixed, &lf);
    run(&autoc, &au);
    assert_int_equal(lf.period, 2);
    assert_int_equal(au.period, 2);
    assert_true(au.transient_s < 0.25 * lf.transient_s);
    double tol[MODEL_NSTATE];
    window_tolerances(&fixed, &lf, tol);
    /* the two points of the orbit differ by far more than the tolerance … */
    assert_true(distance(lf.observer.poincare + 1, lf.observer.poincare + OBS_PC_COLS + 1, tol) > 100);
    /* … and each point of the auto window is one of the long run's two (the phase of the
     * 2-cycle depends on the window's start) */
    for (size_t k = 0; k < au.observer.n_poincare; k++) {
        const double *pt = au.observer.poincare + k * OBS_PC_COLS + 1;
        const double d = fmin(distance(pt, lf.observer.poincare + 1, tol),
                              distance(pt, lf.observer.poincare + OBS_PC_COLS + 1, tol));
        if (!(d <= 1.0)) fail_msg("auto Poincaré point %zu is %.3g tolerances from the long run's orbit", k, d);
    }
    job_output_free(&lf);
    job_output_free(&au);
}

/* With torque fluctuation the stroboscope is the shaft period (45 mesh periods): the
 * whole-orbit test settles within a few shaft periods, on the long run's Poincaré point
 * and peak-to-peak. */
static void test_auto_shaft_period(void **state)
{
    (void)state;
    gs_config fixed, autoc;
    periodic_config(&fixed, "3000");
    set(&fixed, "torque_fluct", "0.05");
    set(&fixed, "record_periods", "7");
    set(&fixed, "transient_periods", sanitized() ? "20" : "40");
    autoc = fixed;
    set(&autoc, "transient", "auto");
    job_output lf, au;
    run(&fixed, &lf);
    run(&autoc, &au);
    const double Ts = au.model.d.shaft_period;
    assert_close(au.model.d.common_period, Ts, 1e-15, 0, "common period = shaft period");
    assert_int_equal(lf.period, 1);
    assert_int_equal(au.period, 1);
    assert_whole_periods(au.transient_s, Ts, "auto window start in shaft periods");
    assert_true(au.transient_s >= 2 * Ts - 1e-12);
    assert_true(au.transient_s <= 4 * Ts + 1e-12);
    assert_int_equal(au.observer.n_poincare, 8);
    double tol[MODEL_NSTATE];
    window_tolerances(&fixed, &lf, tol);
    for (size_t k = 0; k < au.observer.n_poincare; k++) {
        const double d = distance(au.observer.poincare + k * OBS_PC_COLS + 1, lf.observer.poincare + 1, tol);
        if (!(d <= 1.0)) fail_msg("auto Poincaré point %zu is %.3g tolerances from the long run's", k, d);
    }
    for (int c = 0; c < OBS_DISPLACEMENTS; c++)
        assert_close(au.obs.stat[c].p2p, lf.obs.stat[c].p2p, autoc.run.settle_tol, 1e-12, observe_channel_names[c]);

    /* a window shorter than a shaft period: the candidate that the test accepts must not
     * have ended already (it had, and the job failed on a dense output in the past) */
    set(&autoc, "record_periods", "0.3");
    job_output sh;
    run(&autoc, &sh);
    assert_int_equal(sh.status, GS_OK);
    assert_whole_periods(sh.transient_s, Ts, "short window's start");
    assert_close(sh.t_final, sh.transient_s + 0.3 * Ts, 1e-12, 0, "short window's end");
    job_output_free(&sh);
    job_output_free(&lf);
    job_output_free(&au);
}

static void test_chaotic_is_aperiodic(void **state)
{
    (void)state;
    gs_config cfg;
    config_defaults(&cfg); /* b_b = 20 μm, backlash 10 μm, 1000 r/min */
    set(&cfg, "torque_fluct", "0");
    set(&cfg, "transient_periods", "150");
    set(&cfg, "record_periods", "100");
    job_output fx;
    run(&cfg, &fx);
    assert_int_equal(fx.observer.n_poincare, 101);
    assert_int_equal(fx.period, 0);
    job_output_free(&fx);

    /* auto: no repeat; the verdict ends the transient before the cap t_end and the window
     * (record_periods, above aperiodic_periods) follows at the next common period */
    set(&cfg, "transient", "auto");
    set(&cfg, "t_end", "0.1");
    set(&cfg, "record_periods", "40");
    job_output au;
    run(&cfg, &au);
    const double Tc = au.model.d.common_period;
    assert_int_equal(au.transient_end, JOB_END_VERDICT);
    assert_true(au.transient_s < ceil(0.1 / Tc - 1e-9) * Tc);
    assert_close(au.transient_s, round(au.transient_s / Tc) * Tc, 1e-9, 0, "window start on a common period");
    assert_int_equal(au.period, 0);
    assert_close(au.t_final, au.transient_s + 40 * Tc, 1e-12, 0, "capped job's end");
    job_output_free(&au);
}

/* Linear cases (MODEL.md §9) with one excitation each. */
static void test_dominant_order(void **state)
{
    (void)state;
    gs_config cfg;
    config_defaults(&cfg);
    set(&cfg, "backlash_um", "0");
    set(&cfg, "bearing_clearance_um", "0");
    set(&cfg, "mesh_k_var", "0");
    set(&cfg, "torque_fluct", "0");
    set(&cfg, "transient_periods", "300");
    set(&cfg, "record_periods", "10");
    job_output a;
    run(&cfg, &a);
    assert_close(a.f_dom_order, 1.0, 1e-12, 0, "transmission error alone: mesh order");
    assert_int_equal(a.period, 1);
    job_output_free(&a);

    /* torque fluctuation alone: the shaft line, 1/z_p of the mesh frequency; the window
     * of 4 shaft periods resolves it exactly (resolution 1/window) */
    set(&cfg, "te_um", "0");
    set(&cfg, "torque_fluct", "0.5");
    set(&cfg, "transient_periods", "10");
    set(&cfg, "record_periods", "4");
    job_output b;
    run(&cfg, &b);
    assert_close(b.f_dom_order, 1.0 / cfg.model.teeth_pinion, 1e-12, 0, "torque fluctuation alone: shaft order");
    job_output_free(&b);
}

static void test_auto_needs_record_periods(void **state)
{
    (void)state;
    gs_config cfg;
    config_defaults(&cfg);
    set(&cfg, "transient", "auto");
    char err[512];
    assert_int_equal(config_validate(&cfg, err, sizeof err), GS_ERR_INPUT);
    assert_true(strncmp(err, "record_periods: ", 16) == 0);
    job_output out;
    const job_options opt = {0};
    assert_int_equal(job_run(ws, &cfg, NULL, &opt, &out), GS_ERR_INPUT);
    assert_true(strncmp(out.message, "record_periods: ", 16) == 0);
    job_output_free(&out);
}

static int setup(void **state)
{
    (void)state;
    char err[256];
    return integ_workspace_create(&ws, err, sizeof err) == GS_OK ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    integ_workspace_free(ws);
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fixed_path_unchanged),
        cmocka_unit_test(test_auto_matches_long_fixed_period1),
        cmocka_unit_test(test_auto_matches_long_fixed_period2),
        cmocka_unit_test(test_auto_shaft_period),
        cmocka_unit_test(test_chaotic_is_aperiodic),
        cmocka_unit_test(test_dominant_order),
        cmocka_unit_test(test_auto_needs_record_periods),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
