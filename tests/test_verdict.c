/* test_verdict.c — the dynamics verdict (dynamics.h) and the aperiodic verdict (settle.h)
 * on the gear model: jobs of speed.ini's protocol (transient = auto, record_periods = 7,
 * aperiodic_periods at its default) with lyapunov = 1.
 *  1. periodic: b_b = 0, τ = 0 at 800 r/min settles with a period, λ₁ < 0 beyond its
 *     uncertainty, `periodic`;
 *  2. chaotic: the defaults at 1500 r/min end their transient by the aperiodic verdict
 *     (or, on a chaotic orbit whose distance happens to shrink a block longer, by the λ₁
 *     test: which of the two comes first depends on rounding, and a fresh Debian root's
 *     libraries gave the test) well before the cap t_end, record aperiodic_periods common
 *     periods, and λ₁ > 0 beyond its uncertainty: `chaotic`;
 *  3. quasi-periodic: the defaults at 3300 r/min do not repeat, λ₁ is within its
 *     uncertainty of 0 and the Poincaré points lie on a closed curve: `quasiperiodic`;
 *  4. the slow edge: the defaults at 750 r/min converge slowly to period 8 — the job is
 *     never `chaotic` and never the cap's `aperiodic`: period 8 (or quasi-periodic with λ₁
 *     within its uncertainty of 0).  It settles after the λ₁ test of a long transient,
 *     which finds λ₁ ≈ 0 and lets the transient go on.
 *  6. the λ₁ test ends a long chaotic transient: at 900 r/min (defaults) the settle
 *     distance goes on shrinking past the aperiodic verdict's blocks (with lyapunov = 0
 *     the job reaches the cap), and λ₁ > 0 beyond its uncertainty ends the transient
 *     at the test, well before the cap: `chaotic`, with an aperiodic window.
 *  5. aperiodic_rtol: the window of a job that does not repeat is integrated apart at it —
 *     at 1500 r/min the transient is the same (and ends the same way) as with
 *     aperiodic_rtol = 0 (the job's rtol throughout), the window as long, costs fewer right-hand-side evaluations and draws
 *     the chaotic band with a p2p of y_p within 10 %; a periodic job (800 r/min, b_b = 0,
 *     τ = 0) is not touched by it, bit for bit.
 *  7. the cap's window keeps rtol: at 750 r/min, on starts of basin_fractions.ini's box with
 *     t_end = 1 s, a job that reaches the cap unjudged shows the slow edge's period 8 in its
 *     window at rtol (repeating with it, converged or still creeping toward it), while the
 *     same window integrated on its own from the same state at aperiodic_rtol shows none —
 *     why job.c runs only judged windows apart.
 *  8. the edge of the first chaotic range (b_b = 0, τ = 0, 892–900 r/min in 0.2 r/min
 *     steps): the chaotic speeds of 895–900 r/min have errors of at most 15 % of λ₁, and no
 *     speed is `periodic` with λ₁ > Λ (a repeat beside a positive λ₁ is decided by the
 *     samples after the window, with the reason in the message).
 * tier: fast
 */
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "testutil.h"

#include "job.h"
#include "plan.h"

/* A job of speed.ini's protocol at rpm (b_b = 0 and τ = 0 with bb0), with up to two more
 * keys set (NULL: none). */
static void run_kv(const char *rpm, int bb0, const char *key, const char *value, const char *key2,
                   const char *value2, job_output *out)
{
    gs_config cfg;
    config_defaults(&cfg);
    if (bb0) {
        set(&cfg, "bearing_clearance_um", "0");
        set(&cfg, "torque_fluct", "0");
    }
    set(&cfg, "speed_rpm", rpm);
    set(&cfg, "transient", "auto");
    set(&cfg, "record_periods", "7");
    set(&cfg, "lyapunov", "1");
    if (key) set(&cfg, key, value);
    if (key2) set(&cfg, key2, value2);
    char err[512];
    if (config_validate(&cfg, err, sizeof err) != GS_OK) fail_msg("config: %s", err);
    gear_model m;
    assert_int_equal(model_init(&m, &cfg.model, err, sizeof err), GS_OK);
    const job_options opt = {.poincare_period = run_poincare_period(&cfg.run, &m.d)};
    run_job_alone(&cfg, &opt, out);
    printf("  %s r/min%s%s%s%s%s: period %d, transient %.4g s (end %d%s), lambda_1 = %.3f +- %.3f /s, %zu points: %s\n",
           rpm, bb0 ? " (b_b = 0, tau = 0)" : "", key ? ", " : "", key ? key : "", key ? "=" : "", key ? value : "", out->period,
           out->transient_s, (int)out->transient_end, out->lyap_tested ? ", lambda_1 tested" : "", out->lyap.lambda[0],
           out->lyap.error[0], out->observer.n_poincare, dynamics_name(out->dynamics));
}

static void run_with(const char *rpm, int bb0, const char *key, const char *value, job_output *out)
{
    run_kv(rpm, bb0, key, value, NULL, NULL, out);
}

static void run_at(const char *rpm, int bb0, job_output *out)
{
    run_with(rpm, bb0, NULL, NULL, out);
    assert_true(out->have_lyap);
}

static void test_periodic(void **state)
{
    (void)state;
    job_output o;
    run_at("800", 1, &o);
    assert_true(o.period > 0);
    assert_int_equal(o.transient_end, JOB_END_SETTLED);
    assert_true(o.lyap.lambda[0] < -DYN_ERR_FACTOR * o.lyap.error[0]);
    assert_int_equal(o.dynamics, DYN_PERIODIC);
    job_output_free(&o);
}

static void test_chaotic(void **state)
{
    (void)state;
    job_output o;
    run_at("1500", 0, &o);
    const double Tc = o.model.d.common_period;
    assert_int_equal(o.period, 0);
    assert_true(o.transient_end == JOB_END_VERDICT || o.transient_end == JOB_END_LYAPUNOV);
    assert_true(o.transient_s < 0.5 * 3.0); /* well before the cap t_end = 3 s */
    gs_config d;
    config_defaults(&d);
    assert_close(o.t_final - o.transient_s, d.run.aperiodic_periods * Tc, 1e-9, 0, "aperiodic window");
    assert_true(o.lyap.lambda[0] > DYN_ERR_FACTOR * o.lyap.error[0]);
    assert_int_equal(o.dynamics, DYN_CHAOTIC);
    job_output_free(&o);
}

static void test_quasiperiodic(void **state)
{
    (void)state;
    job_output o;
    run_at("3300", 0, &o);
    assert_int_equal(o.period, 0);
    assert_true(dynamics_closed_curve(o.observer.poincare, o.observer.n_poincare, OBS_PC_COLS, 1, MODEL_NSTATE));
    assert_int_equal(o.dynamics, DYN_QUASIPERIODIC);
    job_output_free(&o);
}

static void test_slow_edge_750(void **state)
{
    (void)state;
    job_output o;
    run_at("750", 0, &o);
    assert_int_not_equal(o.dynamics, DYN_CHAOTIC);
    assert_true(o.lyap_tested);
    assert_true(o.period > 0 || o.transient_end != JOB_END_CAP);
    if (o.period > 0)
        assert_int_equal(o.period, 8);
    else
        assert_int_equal(o.dynamics, DYN_QUASIPERIODIC);
    job_output_free(&o);
}

static void test_aperiodic_rtol(void **state)
{
    (void)state;
    job_output loose, tight;
    run_with("1500", 0, NULL, NULL, &loose);
    run_with("1500", 0, "aperiodic_rtol", "0", &tight);
    assert_true(loose.transient_end == JOB_END_VERDICT || loose.transient_end == JOB_END_LYAPUNOV);
    assert_int_equal(tight.transient_end, loose.transient_end);
    assert_true(loose.transient_s == tight.transient_s);
    assert_close(loose.t_final - loose.transient_s, tight.t_final - tight.transient_s, 1e-12, 0, "window length");
    printf("  1500 r/min: %ld RHS evaluations with the default aperiodic_rtol, %ld at rtol; p2p(y_p) %.4f / %.4f um\n",
           loose.stats.rhs_evals, tight.stats.rhs_evals, loose.obs.stat[OBS_YP].p2p * 1e6,
           tight.obs.stat[OBS_YP].p2p * 1e6);
    assert_true(loose.stats.rhs_evals < tight.stats.rhs_evals);
    assert_close(loose.obs.stat[OBS_YP].p2p, tight.obs.stat[OBS_YP].p2p, 0.1, 0, "p2p(y_p) of the chaotic band");
    job_output_free(&loose);
    job_output_free(&tight);

    job_output a, b;
    run_with("800", 1, "aperiodic_rtol", "1e-3", &a);
    run_with("800", 1, "aperiodic_rtol", "0", &b);
    assert_true(a.period > 0);
    assert_memory_equal(&a.obs, &b.obs, sizeof a.obs);
    assert_memory_equal(a.s_final, b.s_final, sizeof a.s_final);
    assert_memory_equal(&a.stats, &b.stats, sizeof a.stats);
    job_output_free(&a);
    job_output_free(&b);
}

static void test_lyapunov_ends_transient(void **state)
{
    (void)state;
    job_output blind, blind_rtol, o;
    run_with("900", 0, "lyapunov", "0", &blind);
    assert_int_equal(blind.transient_end, JOB_END_CAP);
    assert_false(blind.lyap_tested);
    /* the cap's window keeps rtol: aperiodic_rtol changes nothing there */
    run_kv("900", 0, "lyapunov", "0", "aperiodic_rtol", "0", &blind_rtol);
    assert_memory_equal(&blind.obs, &blind_rtol.obs, sizeof blind.obs);
    assert_memory_equal(blind.s_final, blind_rtol.s_final, sizeof blind.s_final);
    job_output_free(&blind);
    job_output_free(&blind_rtol);

    run_at("900", 0, &o);
    const double Tc = o.model.d.common_period;
    assert_true(o.lyap_tested);
    assert_int_equal(o.transient_end, JOB_END_LYAPUNOV);
    assert_int_equal(o.period, 0);
    /* the test at about 17 shaft periods (1.13 s) and its own 11 (0.73 s): well before the
     * cap t_end = 3 s */
    assert_true(o.transient_s < 2.0);
    /* the window starts at the first common period after the test's integration */
    assert_true(o.transient_s >= o.lyap.t_end - 1e-9 * Tc && o.transient_s < o.lyap.t_end + Tc);
    gs_config d;
    config_defaults(&d);
    assert_close(o.t_final - o.transient_s, d.run.aperiodic_periods * Tc, 1e-9, 0, "aperiodic window");
    assert_true(o.lyap.lambda[0] > dynamics_lambda_bound(o.lyap.error[0], o.observer.poincare_period));
    assert_int_equal(o.dynamics, DYN_CHAOTIC);
    job_output_free(&o);
}

/* The [basins] protocol of sweeps/basin_fractions.ini at one speed: its jobs are the
 * random starts (seed 1) of the box there. */
static const char basin_spec[] = "[run]\ntransient = auto\nt_end = 1\nrecord_periods = 16\n"
                                 "[sweep]\nspeed_rpm = 750\n"
                                 "[basins]\ny_p = -40, 20\nx = 0, 100\nv_x = -0.2, 0.2\nrandom = 80\nseed = 1\n";

/* Job j of plan s, from its own start; opt keeps the window's Poincaré points. */
static void run_start(const sweep_plan *s, size_t j, gs_config *cfg, double *s0, job_output *out)
{
    char err[512];
    if (plan_config(s, j, cfg, err, sizeof err) != GS_OK) fail_msg("plan_config: %s", err);
    assert_true(plan_unit_start(s, j, NULL, s0) == s0); /* no continuation: unit = job */
    gear_model m;
    assert_int_equal(model_init(&m, &cfg->model, err, sizeof err), GS_OK);
    const job_options opt = {.poincare_period = run_poincare_period(&cfg->run, &m.d)};
    integ_workspace *ws = NULL;
    assert_int_equal(integ_workspace_create(&ws, err, sizeof err), GS_OK);
    if (job_run(ws, cfg, s0, &opt, out) != GS_OK) fail_msg("job_run: %s", out->message);
    integ_workspace_free(ws);
}

/* The window of job o (of cfg, from s0), which reached the cap, integrated again on its own
 * from the state the transient reached there at rtol: the same common periods at relative
 * tolerance rtol.  Returns the period its samples repeat with: its period, or the one it
 * creeps with (job.h: repeats, not converged yet — the slow edge at the cap is still
 * converging). */
static int cap_window_again(const gs_config *cfg, const double *s0, const job_output *o, double rtol)
{
    const double Tc = o->model.d.common_period;
    gs_config tc = *cfg;
    /* the transient: fixed, its last common period as the window, ending at the cap */
    tc.run.transient = TRANSIENT_FIXED;
    tc.run.transient_periods = (double)(lround(o->transient_s / Tc) - 1);
    tc.run.record_periods = 1;
    const job_options none = {0};
    job_output tr, w;
    char err[512];
    integ_workspace *ws = NULL;
    assert_int_equal(integ_workspace_create(&ws, err, sizeof err), GS_OK);
    if (job_run(ws, &tc, s0, &none, &tr) != GS_OK) fail_msg("transient: %s", tr.message);
    assert_close(tr.t_final, o->transient_s, 1e-12, 0, "the transient's end");
    /* the window from there: the cap is a whole common period, so every excitation is at the
     * phase it has at t = 0 (MODEL.md §6) */
    tc.run.transient_periods = 0;
    tc.run.record_periods = (o->t_final - o->transient_s) / Tc;
    tc.run.rtol = rtol;
    const job_options opt = {.poincare_period = o->observer.poincare_period};
    if (job_run(ws, &tc, tr.s_final, &opt, &w) != GS_OK) fail_msg("window: %s", w.message);
    integ_workspace_free(ws);
    const int period = w.period > 0 ? w.period : w.creeping > 0 ? w.creeping : w.period;
    job_output_free(&tr);
    job_output_free(&w);
    return period;
}

static void test_cap_window_keeps_rtol(void **state)
{
    (void)state;
    char path[] = "/tmp/test_verdict_XXXXXX", err[1024];
    const int fd = mkstemp(path);
    assert_true(fd >= 0);
    assert_int_equal(write(fd, basin_spec, sizeof basin_spec - 1), (ssize_t)(sizeof basin_spec - 1));
    close(fd);
    sweep_plan s;
    if (plan_load(path, 1000, &s, err, sizeof err) != GS_OK) fail_msg("plan: %s", err);
    unlink(path);
    /* starts where the window at aperiodic_rtol lost the period (found over the 80 starts:
     * 12 of the 37 that end on the cap with period 8); one of them must show it */
    static const size_t starts[] = {24, 33, 35};
    int shown = 0;
    for (size_t i = 0; i < sizeof starts / sizeof starts[0]; i++) {
        gs_config cfg;
        double s0[MODEL_NSTATE];
        job_output o;
        run_start(&s, starts[i], &cfg, s0, &o);
        const int capped = o.transient_end == JOB_END_CAP && !o.lyap_tested;
        const int loose = capped ? cap_window_again(&cfg, s0, &o, cfg.run.aperiodic_rtol) : -1;
        const int shows = o.period > 0 ? o.period : o.creeping;
        printf("  750 r/min, start %zu: %s, period %d (creeping %d) at rtol; its window at aperiodic_rtol: period %d\n",
               starts[i], capped ? "the cap" : "judged", o.period, o.creeping, loose);
        if (capped && shows == 8) {
            /* the re-run is the job's window: at rtol it shows the period again */
            assert_int_equal(cap_window_again(&cfg, s0, &o, cfg.run.rtol), 8);
            shown |= loose <= 0;
        }
        job_output_free(&o);
    }
    plan_free(&s);
    assert_true(shown);
}

/* 8. The edge of the first chaotic range at b_b = 0, τ = 0: every speed of 892–900 r/min in
 * 0.2 r/min steps, each from rest (speed.ini's protocol).  Their exponents are averaged to
 * their accuracy: the chaotic ones of 895–900 r/min have errors of at most 15 % of λ₁ (the
 * rule's Λ is three of them); and no job is `periodic` with λ₁ > Λ — a window that repeats
 * beside a positive λ₁ (893.6 r/min: a period-2 band narrower than settle_tol) is decided by
 * the samples after it. */
static void test_chaotic_edge(void **state)
{
    (void)state;
    int chaotic = 0, in_range = 0, repeats_chaotic = 0;
    for (int i = 0; i <= 40; i++) {
        char rpm[16];
        snprintf(rpm, sizeof rpm, "%.1f", 892.0 + 0.2 * i);
        job_output o;
        run_at(rpm, 1, &o);
        const double n = atof(rpm), lam = o.lyap.lambda[0], err = o.lyap.error[0];
        const double bound = dynamics_lambda_bound(err, o.observer.poincare_period);
        if (o.dynamics == DYN_PERIODIC && lam > bound)
            fail_msg("%s r/min: periodic (period %d) with lambda_1 = %.1f +- %.1f > %.1f", rpm, o.period, lam, err, bound);
        if (o.period > 0 && lam > bound) {
            repeats_chaotic++;
            assert_non_null(strstr(o.message, "dynamics: "));
        }
        if (n >= 895.0 - 1e-9) {
            in_range++;
            if (o.dynamics == DYN_CHAOTIC) {
                chaotic++;
                if (!(err <= 0.15 * lam)) fail_msg("%s r/min: chaotic, lambda_1 = %.1f +- %.1f (over 15 %%)", rpm, lam, err);
            }
        }
        job_output_free(&o);
    }
    printf("  892-900 r/min: %d of the %d speeds of 895-900 chaotic, %d windows that repeat with lambda_1 > Lambda\n",
           chaotic, in_range, repeats_chaotic);
    /* the range is chaotic (so the error bound was tested), and the disagreement occurred */
    assert_true(chaotic >= in_range - 2);
    assert_true(repeats_chaotic >= 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_periodic),
        cmocka_unit_test(test_chaotic),
        cmocka_unit_test(test_quasiperiodic),
        cmocka_unit_test(test_slow_edge_750),
        cmocka_unit_test(test_aperiodic_rtol),
        cmocka_unit_test(test_lyapunov_ends_transient),
        cmocka_unit_test(test_cap_window_keeps_rtol),
        cmocka_unit_test(test_chaotic_edge),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
