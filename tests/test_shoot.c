/* test_shoot.c — periodic orbits by shooting (src/shoot.c, MODEL.md §12).
 *
 * 1. The linear case of MODEL.md §9: the orbit (multiple shooting over the shaft period,
 *    τ = 0.05) equals the exact steady state of linear_exact.h to 1e-9 of each state's
 *    response size; at τ = 0 the multipliers equal exp(s_i T_m), s_i the eigenvalues
 *    rebuilt from the modes module's frequencies and damping ratios, to 1e-8.
 * 2. Against the integrator (b_b = 0, τ = 0, 800 and 1400 r/min): the orbit, shot from the
 *    H = 16 harmonic balance solution, equals a long integration's stroboscopic point to 1e-7 of each state's response size; max |μ|
 *    equals harmonic balance's (H = 64, hbm_floquet) to 1e-3; ln|μ_max| / T equals the
 *    Lyapunov module's λ₁ of the same orbit within three of its standard errors (or 0.2 %).
 * 3. The defaults at 600 r/min (b_b = 20 μm, τ = 0.05, shaft period): the orbit equals a
 *    long fixed-transient integration's stroboscopic point (shot from rest) to 1e-7 in the
 *    radial and torsional states and in z_p − z_g and the axial velocities (the common
 *    axial position is the neutral direction); the floating pair's multiplier is set apart (exactly 1 in
 *    entry 9, out of max |μ| < 1), and the orbit shifted along it is an orbit too.
 * 4. Bad options are refused (p ≤ 0); a start far from any orbit fails with a message.
 * tier: fast
 */
#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "shoot_testutil.h"

#include "hbm.h"
#include "integ.h"
#include "linear_exact.h"
#include "lyapunov.h"
#include "model.h"
#include "modes.h"
#include "params.h"
#include "shoot.h"
#include "shoot_start.h"
#include "tolerance.h"

/* The integrator's state after n common periods from rest, at rtol. */
static void long_integration(const gs_config *cfg, double n, double rtol, double *s)
{
    gear_model m;
    char err[512];
    assert_int_equal(model_init(&m, &cfg->model, err, sizeof err), GS_OK);
    run_options r = cfg->run;
    r.rtol = rtol;
    integrate_from_rest(&m, &r, n * m.d.common_period, s, NULL);
}

/* ---- 1. the linear case ---- */

static void linear_config(gs_config *cfg)
{
    config_defaults(cfg);
    set(cfg, "backlash_um", "0");
    set(cfg, "bearing_clearance_um", "0");
    set(cfg, "mesh_k_var", "0");
}

static void test_linear(void **state)
{
    (void)state;
    gs_config cfg;
    linear_config(&cfg);
    lx_system L;
    assert_int_equal(lx_build(&L, &cfg.model), 0);
    /* τ = 0.05: the shaft period, 9 segments */
    shoot_problem *sp = make(&cfg, 1, 0, 1e-12, 1e-11);
    assert_int_equal(shoot_segments(sp), 9);
    const double rest[MODEL_NSTATE] = {0};
    shoot_info info;
    double *S = solve_from(sp, rest, &info);
    const double *D = shoot_scales(sp);
    double worst = 0;
    for (int i = 0; i < MODEL_DOF; i++) {
        const double q = lx_value(&L, i, 0.0), v = lx_rate(&L, i, 0.0);
        worst = fmax(worst, fabs(S[i] - q) / D[i]);
        worst = fmax(worst, fabs(S[MODEL_DOF + i] - v) / D[MODEL_DOF + i]);
    }
    printf("  linear, tau = 0.05 (shaft period, %d segments): %d iterations, worst state error %.2g of its size\n",
           shoot_segments(sp), info.iters, worst);
    assert_true(worst < 1e-9);
    free(S);
    shoot_free(sp);

    /* τ = 0: the mesh period; the multipliers exp(s_i T) */
    set(&cfg, "torque_fluct", "0");
    sp = make(&cfg, 1, 0, 1e-12, 1e-11);
    S = solve_from(sp, rest, &info);
    char err[512];
    linear_modes modes;
    assert_int_equal(modes_linear(shoot_model(sp), &modes, err, sizeof err), GS_OK);
    const double T = shoot_period(sp);
    double want_re[10], want_im[10];
    int n = 0;
    for (int k = 0; k < modes.n; k++) {
        const double mag = 2 * M_PI * modes.freq_hz[k], z = modes.zeta[k];
        const double re = -z * mag, im = z < 1 ? mag * sqrt(1 - z * z) : 0;
        for (int sgn = (im > 0 ? -1 : 1); sgn <= 1; sgn += 2) {
            want_re[n] = exp(re * T) * cos(sgn * im * T);
            want_im[n] = exp(re * T) * sin(sgn * im * T);
            n++;
        }
    }
    assert_int_equal(n, 10);
    double mworst = 0;
    for (int i = 0; i < 10; i++) {
        /* each wanted multiplier has a computed one within 1e-8 */
        double best = INFINITY;
        for (int j = 0; j < 10; j++) best = fmin(best, hypot(info.mu_re[j] - want_re[i], info.mu_im[j] - want_im[i]));
        mworst = fmax(mworst, best);
    }
    printf("  linear, tau = 0 (mesh period): max |mu| = %.10f, worst multiplier error %.2g\n", info.max_multiplier,
           mworst);
    assert_true(mworst < 1e-8);
    free(S);
    shoot_free(sp);
}

/* ---- 2. against the integrator, harmonic balance and the Lyapunov module ---- */

static void against_integrator(const char *speed, double lambda_err_floor)
{
    gs_config cfg;
    config_defaults(&cfg);
    set(&cfg, "bearing_clearance_um", "0");
    set(&cfg, "torque_fluct", "0");
    set(&cfg, "speed_rpm", speed);
    char err[512];
    /* the integrator's orbit: long from rest, at a tight tolerance */
    double s_int[MODEL_NSTATE], s_start[MODEL_NSTATE];
    long_integration(&cfg, 1500, 1e-11, s_int);
    /* the start: the harmonic balance solution of the default H = 16 (not the integration) */
    assert_int_equal(shoot_start_hbm(&cfg, 1, s_start, err, sizeof err), GS_OK);
    shoot_problem *sp = make(&cfg, 1, 0, 1e-11, 1e-9);
    shoot_info info;
    double *S = solve_from(sp, s_start, &info);
    const double *D = shoot_scales(sp);
    double worst = 0;
    for (int i = 0; i < MODEL_NSTATE; i++) worst = fmax(worst, fabs(S[i] - s_int[i]) / D[i]);
    /* harmonic balance, H = 64 */
    cfg.hbm.harmonics = 64;
    hbm_problem *hp = NULL;
    if (hbm_create(&hp, &cfg, err, sizeof err) != GS_OK) fail_msg("hbm_create: %s", err);
    double *X = calloc(hbm_size(hp), sizeof *X);
    assert_non_null(X);
    hbm_solve_info hinfo;
    if (hbm_solve_cold(hp, X, &hinfo, err, sizeof err) != GS_OK) fail_msg("hbm_solve_cold: %s", err);
    double mr[10], mi[10], hmax;
    assert_int_equal(hbm_floquet(hp, X, 0, mr, mi, &hmax, err, sizeof err), GS_OK);
    free(X);
    hbm_free(hp);
    /* the Lyapunov module on the same orbit */
    lyap_result r;
    const lyap_gear_options g = {.k = 1, .periods = 1000};
    gs_config lc = cfg;
    lc.run.rtol = 1e-10;
    if (lyapunov_gear(&lc, &g, 0.0, S, NULL, &r, err, sizeof err) != GS_OK) fail_msg("lyapunov_gear: %s", err);
    const double T = shoot_period(sp), lam = log(info.max_multiplier) / T;
    printf("  %s r/min: %d iterations, orbit vs integration %.2g of the sizes; max |mu| %.8f (hbm H = 64: %.8f); "
           "ln|mu|/T = %.3f /s, lambda_1 = %.3f ± %.3f /s\n",
           speed, info.iters, worst, info.max_multiplier, hmax, lam, r.lambda[0], r.error[0]);
    assert_true(worst < 1e-7);
    assert_close(info.max_multiplier, hmax, 1e-3, 0, "max |mu| vs harmonic balance H = 64");
    assert_close(lam, r.lambda[0], 0, fmax(3 * r.error[0], lambda_err_floor * fabs(lam)), "ln|mu|/T vs lambda_1");
    free(S);
    shoot_free(sp);
}

static void test_integrator_800(void **state)
{
    (void)state;
    against_integrator("800", 2e-3);
}

static void test_integrator_1400(void **state)
{
    (void)state;
    against_integrator("1400", 2e-3);
}

/* ---- 3. the defaults at 600 r/min: the floating axial pair ---- */

static void test_defaults_600(void **state)
{
    (void)state;
    gs_config cfg;
    config_defaults(&cfg);
    set(&cfg, "speed_rpm", "600");
    char err[512];
    double s_int[MODEL_NSTATE], s_start[MODEL_NSTATE];
    long_integration(&cfg, 60, 1e-11, s_int); /* 6 s, fixed */
    /* the start: rest (any transient has settled within a shaft period, λ₁ ≈ −400 /s, so a
     * start from one would leave Newton nothing to do) */
    memset(s_start, 0, sizeof s_start);
    shoot_problem *sp = make(&cfg, 1, 0, 1e-11, 1e-9);
    shoot_info info;
    double *S = solve_from(sp, s_start, &info);
    const double *D = shoot_scales(sp);
    double worst = 0;
    for (int i = 0; i < MODEL_NSTATE; i++) {
        if (i == Q_ZP || i == Q_ZG) continue;
        worst = fmax(worst, fabs(S[i] - s_int[i]) / D[i]);
    }
    const double dz = (S[Q_ZP] - S[Q_ZG]) - (s_int[Q_ZP] - s_int[Q_ZG]);
    worst = fmax(worst, fabs(dz) / D[Q_ZP]);
    printf("  defaults, 600 r/min: %d iterations, floating %d, max |mu| %.4g, orbit vs integration %.2g of the sizes "
           "(axial common shift %.3g um)\n",
           info.iters, info.floating, info.max_multiplier, worst,
           0.5 * ((S[Q_ZP] + S[Q_ZG]) - (s_int[Q_ZP] + s_int[Q_ZG])) * 1e6);
    assert_true(worst < 1e-7);
    assert_true(info.iters >= 2);
    assert_int_equal(info.floating, 1);
    assert_true(info.mu_re[9] == 1.0 && info.mu_im[9] == 0.0);
    assert_true(info.max_multiplier < 1.0);
    assert_close(info.max_multiplier, hypot(info.mu_re[0], info.mu_im[0]), 1e-15, 0, "max |mu| is entry 0");
    /* the orbit shifted by 0.1 μm along e = (z_p, z_g) is an orbit too: Newton from it keeps
     * the shift (the axial-centre condition holds the start's invariant) and the rest */
    const size_t n = shoot_unknowns(sp);
    double *T = malloc(n * sizeof *T);
    assert_non_null(T);
    memcpy(T, S, n * sizeof *T);
    for (int j = 0; j < shoot_segments(sp); j++) {
        T[j * MODEL_NSTATE + Q_ZP] += 1e-7;
        T[j * MODEL_NSTATE + Q_ZG] += 1e-7;
    }
    shoot_info shifted;
    assert_int_equal(shoot_solve(sp, T, &shifted, err, sizeof err), GS_OK);
    double moved = 0;
    for (size_t i = 0; i < n; i++) {
        const int q = (int)(i % MODEL_NSTATE);
        const double want = (q == Q_ZP || q == Q_ZG) ? S[i] + 1e-7 : S[i];
        moved = fmax(moved, fabs(T[i] - want) / D[q]);
    }
    printf("  shifted by 0.1 um along the neutral direction: %d iterations, residual %.2g, the orbit moved "
           "otherwise by %.2g of the sizes\n", shifted.iters, shifted.residual, moved);
    /* already an orbit: at most noise-level steps — one with the reference LAPACK, two with
     * OpenBLAS (a fresh Debian root's -llapack, through libsundials-dev's dependencies),
     * whose rounding leaves the first step's residual just above tol — against the 2 or
     * more from the integrated start above */
    assert_true(shifted.iters <= 2);
    assert_true(moved < 1e-7);
    free(T);
    free(S);
    shoot_free(sp);
}

/* ---- 4. bad options and no orbit ---- */

static void test_refusals(void **state)
{
    (void)state;
    gs_config cfg;
    config_defaults(&cfg);
    char err[512];
    shoot_problem *sp = NULL;
    const shoot_options bad = {.period = 0, .rtol = 1e-10, .tol = 1e-8, .max_iters = 10};
    assert_int_equal(shoot_create(&sp, &cfg, NULL, &bad, err, sizeof err), GS_ERR_INPUT);
    assert_null(sp);
    printf("  p = 0: %s\n", err);
    assert_non_null(strstr(err, "period"));
    /* a guess far from every orbit: Newton gives up with a message, GS_ERR_SOLVER */
    set(&cfg, "speed_rpm", "1500");
    const shoot_options o = {.period = 1, .segments = 1, .rtol = 1e-8, .tol = 1e-10, .max_iters = 3};
    assert_int_equal(shoot_create(&sp, &cfg, NULL, &o, err, sizeof err), GS_OK);
    double S[MODEL_NSTATE] = {0};
    shoot_info info;
    assert_int_equal(shoot_solve(sp, S, &info, err, sizeof err), GS_ERR_SOLVER);
    printf("  from rest at 1500 r/min, 3 iterations: %s\n", err);
    assert_non_null(strstr(err, "Newton"));
    shoot_free(sp);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_linear),
        cmocka_unit_test(test_integrator_800),
        cmocka_unit_test(test_integrator_1400),
        cmocka_unit_test(test_defaults_600),
        cmocka_unit_test(test_refusals),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
