/* test_convergence.c — does the answer converge as the solver is tightened?
 *
 * 1. The paper's base case with b_b = 0 (defaults otherwise, protocol 0–3 s, window
 *    2.95–3.00 s; a periodic response with backlash impacts): p2p(y_p) at rtol 1e-8 must
 *    agree with rtol 1e-10 at atol = 1e-15 m to 1e-6 relative, both with the default
 *    absolute tolerance (rtol × each coordinate's scale, tolerance.h) and with atol_um =
 *    1e-9 (1e-15 m, far below rtol·|q|, so that the comparison measures rtol).  The
 *    rtol 1e-10 reference is integrated once and shared.
 * 2. method = rk4 has order 4: on the linear case of MODEL.md §9, from rest over two mesh
 *    periods, the error of the final state against the exact solution (tests/
 *    linear_exact.h: periodic part plus e^{At} transient) falls by ≈ 16 per halving of
 *    the step (asserted within 12–20).  The transient matters: in the damped steady
 *    state RK4's h^4 term is so small that h^5 dominates at any practical N.
 * tier: fast
 */
#include <stdlib.h>

#include "testutil.h"
#include "linear_exact.h"

#include "job.h"

/* switch_roots: −1 keeps the default */
static double base_case_p2p(const char *rtol, const char *atol_um, int switch_roots, long *steps)
{
    gs_config cfg;
    config_defaults(&cfg);
    set(&cfg, "bearing_clearance_um", "0");
    set(&cfg, "rtol", rtol);
    if (atol_um) set(&cfg, "atol_um", atol_um);
    if (switch_roots >= 0) set(&cfg, "switch_roots", switch_roots ? "true" : "false");
    char err[512];
    assert_int_equal(config_validate(&cfg, err, sizeof err), GS_OK);
    assert_close(cfg.run.t_end, 3.0, 0, 0, "protocol t_end");
    assert_close(cfg.run.record_from, 2.95, 0, 0, "protocol record_from");
    const job_options jopt = {0};
    job_output out;
    run_job_alone(&cfg, &jopt, &out);
    const double p2p = out.obs.stat[OBS_YP].p2p;
    *steps = out.stats.steps;
    printf("  rtol %-6s atol %-5s um, switch_roots %d: p2p(y_p) = %.12g um  (%ld steps, %ld switch restarts, "
           "regime %s)\n",
           rtol, atol_um ? atol_um : "0", cfg.run.switch_roots, p2p * 1e6, out.stats.steps,
           out.stats.switch_restarts, observe_regime_name(out.obs.regime));
    job_output_free(&out);
    return p2p;
}

/* p2p(y_p) at rtol 1e-10, atol 1e-15 m, switch_roots as by default: integrated once */
static double reference_p2p(void)
{
    static double p2p = NAN;
    static long steps;
    if (isnan(p2p)) p2p = base_case_p2p("1e-10", "1e-9", -1, &steps);
    return p2p;
}

static void test_base_case_default_atol(void **state)
{
    (void)state;
    long s8;
    const double a = base_case_p2p("1e-8", NULL, -1, &s8), b = reference_p2p();
    printf("  CONVERGENCE (default atol): |p2p(1e-8) - p2p(1e-10, atol 1e-15 m)| / p2p = %.3g; %ld steps\n",
           fabs(a - b) / fabs(b), s8);
    assert_close(a, b, 1e-6, 0, "p2p(y_p) at rtol 1e-8 with the default atol vs rtol 1e-10, atol 1e-15 m");
}

static void test_base_case_small_atol(void **state)
{
    (void)state;
    long s8;
    const double a = base_case_p2p("1e-8", "1e-9", -1, &s8), b = reference_p2p();
    printf("  CONVERGENCE (atol 1e-15 m): |p2p(1e-8) - p2p(1e-10)| / p2p = %.3g; %ld steps\n", fabs(a - b) / fabs(b),
           s8);
    assert_close(a, b, 1e-6, 0, "p2p(y_p) at rtol 1e-8 vs 1e-10, atol 1e-15 m");
}

/* The other way of treating the kinks (switch_roots toggled from its default): located
 * switches with restarts against stepping across under error control, both at rtol 1e-10,
 * atol 1e-15 m, must give the same p2p — and rtol 1e-8 must agree with rtol 1e-10 too. */
static void test_base_case_switch_roots_toggled(void **state)
{
    (void)state;
    gs_config def;
    config_defaults(&def);
    const int other = !def.run.switch_roots;
    long s8, s10;
    const double a = base_case_p2p("1e-8", "1e-9", other, &s8), b = base_case_p2p("1e-10", "1e-9", other, &s10);
    const double d = reference_p2p();
    printf("  CONVERGENCE (atol 1e-15 m, switch_roots %d): rtol 1e-8 vs 1e-10 %.3g; switch_roots %d vs %d at rtol "
           "1e-10: %.3g\n",
           other, fabs(a - b) / fabs(b), other, def.run.switch_roots, fabs(b - d) / fabs(d));
    assert_close(a, b, 1e-6, 0, "p2p(y_p) at rtol 1e-8 vs 1e-10, switch_roots toggled");
    assert_close(b, d, 1e-6, 0, "p2p(y_p) with switch_roots on vs off");
}

/* The linear case of MODEL.md §9 with torque fluctuation, from rest over two mesh
 * periods: the exact solution (tests/linear_exact.h, transient included through e^{At})
 * and the state reached by `method` with N steps per mesh period (rk4) or rtol (erk).
 * Returns the largest displacement error relative to the largest displacement. */
static double linear_transient_error(const char *method, int N, const char *rtol)
{
    gs_config cfg;
    config_defaults(&cfg);
    set(&cfg, "backlash_um", "0");
    set(&cfg, "bearing_clearance_um", "0");
    set(&cfg, "mesh_k_var", "0");
    set(&cfg, "torque_fluct", "0.2");
    set(&cfg, "method", method);
    char v[32];
    snprintf(v, sizeof v, "%d", N);
    if (N > 0) set(&cfg, "rk4_steps_per_period", v);
    if (rtol) {
        set(&cfg, "rtol", rtol);
        set(&cfg, "atol_um", "1e-10");
    }
    char err[512];
    gear_model m;
    assert_int_equal(model_init(&m, &cfg.model, err, sizeof err), GS_OK);
    lx_system L;
    assert_int_equal(lx_build(&L, &cfg.model), 0);
    /* two mesh periods: the free vibration started by the load step is still large, so
     * the error is that of the method on all five modes, not a damped steady state */
    const double t_end = 2.0 * m.d.mesh_period;
    const double rest[MODEL_NSTATE] = {0};
    double s[MODEL_NSTATE];
    integ_stats stats;
    integrate_from_rest(&m, &cfg.run, t_end, s, &stats);
    double sx[MODEL_NSTATE];
    lx_solution(&L, rest, t_end, sx);
    double e = 0, scale = 0;
    for (int i = 0; i < MODEL_DOF; i++) {
        e = fmax(e, fabs(s[i] - sx[i]));
        scale = fmax(scale, fabs(sx[i]));
    }
    char what[48];
    if (rtol)
        snprintf(what, sizeof what, "rtol %s", rtol);
    else
        snprintf(what, sizeof what, "N = %d", N);
    printf("  %s, %-10s: %6ld steps, %6ld RHS evaluations: final-state error %.4g m (relative %.4g)\n", method, what,
           stats.steps, stats.rhs_evals, e, e / scale);
    return e / scale;
}

static void test_exact_transient_reference(void **state)
{
    (void)state;
    /* the reference itself (e^{At} of linear_exact.h) against the adaptive method at a
     * tight tolerance: they must agree far below the RK4 errors measured next */
    const double e = linear_transient_error("erk", 0, "1e-12");
    assert_true(e < 1e-9);
}

static void test_rk4_order(void **state)
{
    (void)state;
    const int N0 = 128;
    const double e1 = linear_transient_error("rk4", N0, NULL), e2 = linear_transient_error("rk4", 2 * N0, NULL),
                 e4 = linear_transient_error("rk4", 4 * N0, NULL);
    const double r1 = e1 / e2, r2 = e2 / e4;
    printf("  RK4 ORDER: error ratios %.3f (N=%d→%d) and %.3f (N=%d→%d); observed order %.3f, %.3f\n", r1, N0,
           2 * N0, r2, 2 * N0, 4 * N0, log2(r1), log2(r2));
    if (!(r1 >= 12 && r1 <= 20 && r2 >= 12 && r2 <= 20))
        fail_msg("method = rk4 is not of order 4 (error ratios %.3g, %.3g; 16 expected, 8 would be order 3). With SUNDIALS 6.4.1 a table "
                 "with c_s = 1 is taken as FSAL (llnl/sundials#311): classical RK4 then starts each step from "
                 "f(t+h, y+h k3) instead of f(t+h, y_n+1).",
                 r1, r2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_exact_transient_reference),
        cmocka_unit_test(test_rk4_order),
        cmocka_unit_test(test_base_case_default_atol),
        cmocka_unit_test(test_base_case_small_atol),
        cmocka_unit_test(test_base_case_switch_roots_toggled),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
