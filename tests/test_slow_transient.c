/* test_slow_transient.c — a transient that decays (or grows) slowly is not taken for a period
 * (settle.h's convergence test, MODEL.md §12).
 *
 * b_b = 0, τ = 0, 927 → 926 r/min in 0.1 r/min steps, continued down (each job from the one
 * before, the first from rest), speed_both_bb0.ini's lean protocol (transient = auto,
 * t_end = 1 s, a 16-period window, lyapunov = 1).  Just below the period doubling of the
 * period-1 orbit, a start from rest lingers near it with an alternation that grows by a
 * multiplier barely beyond −1: its period-2 differences stay a few hundredths of a tolerance
 * for hundreds of periods (the old settle test took it for a period 2 with a spread of
 * 0.05 μm, λ₁ ≈ 0).  Every job either reaches the large period-2 orbit — period 2 with the
 * peak-to-peak of every displacement that a 5000-period fixed transient from rest gives at
 * that speed, to 1e-4 of it — or is not settled: it reached the cap, says so (period not
 * 2, dynamics not periodic, the reason in its message).  At least one reaches the orbit.
 * tier: slow
 */
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "job.h"

static void configure(gs_config *cfg, double rpm, int fixed)
{
    char v[32];
    config_defaults(cfg);
    set(cfg, "bearing_clearance_um", "0");
    set(cfg, "torque_fluct", "0");
    snprintf(v, sizeof v, "%.1f", rpm);
    set(cfg, "speed_rpm", v);
    set(cfg, "record_periods", "16");
    if (fixed) {
        set(cfg, "transient", "fixed");
        set(cfg, "transient_periods", "5000");
    } else {
        set(cfg, "transient", "auto");
        set(cfg, "t_end", "1");
        set(cfg, "lyapunov", "1");
    }
    char err[512];
    if (config_validate(cfg, err, sizeof err) != GS_OK) fail_msg("config: %s", err);
}

static void run(integ_workspace *ws, const gs_config *cfg, const double *s0, job_output *out)
{
    char err[512];
    gear_model m;
    assert_int_equal(model_init(&m, &cfg->model, err, sizeof err), GS_OK);
    const job_options opt = {.poincare_period = run_poincare_period(&cfg->run, &m.d)};
    if (job_run(ws, cfg, s0, &opt, out) != GS_OK) fail_msg("job_run: %s", out->message);
}

static void test_down_sweep(void **state)
{
    (void)state;
    char err[512];
    integ_workspace *ws = NULL;
    assert_int_equal(integ_workspace_create(&ws, err, sizeof err), GS_OK);
    double s[MODEL_NSTATE];
    int have_state = 0, reached = 0;
    for (int i = 0; i <= 10; i++) {
        const double rpm = 927.0 - 0.1 * i;
        gs_config cfg, ref_cfg;
        configure(&cfg, rpm, 0);
        configure(&ref_cfg, rpm, 1);
        job_output o, ref;
        run(ws, &cfg, have_state ? s : NULL, &o);
        run(ws, &ref_cfg, NULL, &ref);
        assert_int_equal(ref.period, 2);
        const double p2p = o.obs.stat[OBS_YP].p2p, ref_p2p = ref.obs.stat[OBS_YP].p2p;
        printf("  %.1f r/min: period %d (transient %.4g s, end %d), p2p(y_p) %.6f um, the 5000-period reference %.6f "
               "um; lambda_1 = %.1f +- %.1f /s: %s%s%s\n",
               rpm, o.period, o.transient_s, (int)o.transient_end, p2p * 1e6, ref_p2p * 1e6, o.lyap.lambda[0],
               o.lyap.error[0], dynamics_name(o.dynamics), o.message[0] ? " — " : "", o.message);
        if (o.period == 2) {
            reached++;
            for (int c = 0; c < OBS_DISPLACEMENTS; c++)
                assert_close(o.obs.stat[c].p2p, ref.obs.stat[c].p2p, 1e-4, 0, observe_channel_names[c]);
        } else {
            /* not settled, and saying so */
            assert_int_equal(o.transient_end, JOB_END_CAP);
            assert_true(o.dynamics != DYN_PERIODIC);
            assert_non_null(strstr(o.message, "dynamics: undetermined"));
        }
        memcpy(s, o.s_final, sizeof s);
        have_state = 1;
        job_output_free(&o);
        job_output_free(&ref);
    }
    integ_workspace_free(ws);
    assert_true(reached >= 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_down_sweep),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
