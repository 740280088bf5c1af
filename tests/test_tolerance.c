/* test_tolerance.c — do the solver tolerances mean what they say, axial motion included?
 *
 * The case: 2600 r/min, bearing_clearance_um = 0, torque_fluct = 0 (a mesh-periodic
 * response with backlash impacts), from rest over 0–1 s, statistics over 0.95–1 s.  The
 * axial coordinates move two orders of magnitude less than the transverse ones (MODEL.md
 * §5), so one absolute tolerance for all of them leaves the axial ones atol-limited; the
 * default absolute tolerance is therefore scaled per coordinate (tolerance.h).
 *
 * 1. tolerance_scales is the size of the linearised problem's response: in the linear
 *    case of MODEL.md §9 (mesh_k_var = 0) it equals |q_s| + |Q_m| + |Q_Ω| of the exact
 *    solution (tests/linear_exact.h, derived independently of model.c), velocities
 *    ω_m |Q_m| + Ω |Q_Ω| — at the defaults and in the paper's HBM case, where the axial
 *    scale is two orders of magnitude below x's; atol_um > 0 overrides it (atol,
 *    atol·ω_m), atol_um = 0 gives rtol × scale.
 * 2. At rtol 1e-10 and the default absolute tolerance, p2p(z_p) is within 1e-6 relative of
 *    a converged run (rtol 1e-12, atol_um 1e-12).
 * 3. Over rtol 1e-6 … 1e-10 (default absolute tolerance) the error of every reported p2p
 *    and mean of y_p z_p y_g z_g x δ_y against a converged run (rtol 1e-12, default
 *    absolute tolerance) falls with every tenfold tightening unless it is already below
 *    rtol/10, or was already below rtol at the looser rung (an error that small is set by
 *    where the steps happen to fall, not by the tolerance: y_g's mean is off by 5.9e-10 at
 *    rtol 1e-7 and 7.3e-10 at 1e-8; in a fresh Debian root, whose libraries place the steps
 *    a little differently, x's mean by 4.35e-9 at 1e-8 and 5.24e-9 at 1e-9), stays below
 *    1000 × rtol, and at the default rtol is below 1e-5; the test prints the table.
 * tier: fast
 */
#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "linear_exact.h"

#include "job.h"
#include "tolerance.h"

enum { NOBS = OBS_DISPLACEMENTS, NSTAT = 2 * OBS_DISPLACEMENTS, NRTOL = 5 };

static const char *const rtols[NRTOL] = {"1e-6", "1e-7", "1e-8", "1e-9", "1e-10"};
enum { K_DEFAULT = 2 }; /* the default rtol's place on the ladder */

typedef struct {
    double v[NSTAT]; /* p2p then mean of each displacement observable, m */
    long steps;
} case_result;

/* computed once for the whole program: the references and the rtol ladder */
static case_result ref_override, ref_scaled, ladder[NRTOL];

static void case_config(gs_config *cfg, const char *rtol, const char *atol_um)
{
    config_defaults(cfg);
    set(cfg, "speed_rpm", "2600");
    set(cfg, "bearing_clearance_um", "0");
    set(cfg, "torque_fluct", "0");
    set(cfg, "t_end", "1");
    set(cfg, "record_from", "0.95");
    set(cfg, "rtol", rtol);
    if (atol_um) set(cfg, "atol_um", atol_um);
    char err[512];
    if (config_validate(cfg, err, sizeof err) != GS_OK) fail_msg("%s", err);
}

static void run_case(const char *rtol, const char *atol_um, case_result *r)
{
    gs_config cfg;
    case_config(&cfg, rtol, atol_um);
    const job_options jopt = {0};
    job_output out;
    run_job_alone(&cfg, &jopt, &out);
    for (int o = 0; o < NOBS; o++) {
        r->v[2 * o] = out.obs.stat[o].p2p;
        r->v[2 * o + 1] = out.obs.stat[o].mean;
    }
    r->steps = out.stats.steps;
    job_output_free(&out);
}

static int setup_runs(void **state)
{
    (void)state;
    run_case("1e-12", "1e-12", &ref_override);
    run_case("1e-12", NULL, &ref_scaled);
    for (int k = 0; k < NRTOL; k++) run_case(rtols[k], NULL, &ladder[k]);
    return 0;
}

static double rel_error(const case_result *a, const case_result *ref, int j)
{
    return fabs(a->v[j] - ref->v[j]) / fabs(ref->v[j]);
}

/* tolerance_scales of cfg against the exact linear response (MODEL.md §9) of the same
 * parameters with the clearances closed; scale receives the scales */
static void check_scales(const gs_config *cfg, double *scale)
{
    char err[256];
    gear_model m;
    assert_int_equal(model_init(&m, &cfg->model, err, sizeof err), GS_OK);
    gear_params lp = cfg->model;
    lp.backlash = 0;
    lp.bearing_clearance = 0;
    lx_system L;
    assert_int_equal(lx_build(&L, &lp), 0);
    tolerance_scales(&m, scale);
    for (int i = 0; i < MODEL_DOF; i++) {
        const double want = fabs(L.qs[i]) + cabs(L.Qm[i]) + cabs(L.QO[i]);
        const double want_v = L.omega_m * cabs(L.Qm[i]) + L.Omega * cabs(L.QO[i]);
        printf("  %-4s scale %.6e m (exact %.6e), velocity %.6e m/s (exact %.6e)\n", observe_channel_names[i],
               scale[i], want, scale[MODEL_DOF + i], want_v);
        assert_close(scale[i], want, 1e-9, 0, "displacement scale vs the exact linear response");
        assert_close(scale[MODEL_DOF + i], want_v, 1e-9, 0, "velocity scale vs the exact linear response");
    }
}

/* 1. the scale is the linear response, and the override */
static void test_scales_are_the_linear_response(void **state)
{
    (void)state;
    gs_config cfg;
    double scale[MODEL_NSTATE];
    /* the paper's HBM case (MODEL.md §10, Figs. 12–13): no torque, so only e_z (MODEL.md §5)
     * moves the axial pair, two orders of magnitude less than x; it must keep its own scale */
    config_defaults(&cfg);
    set(&cfg, "mesh_k_var", "0");
    set(&cfg, "speed_rpm", "500");
    set(&cfg, "torque_Nm", "0");
    set(&cfg, "torque_fluct", "0");
    set(&cfg, "te_um", "10");
    printf("  paper's HBM case, 500 r/min:\n");
    check_scales(&cfg, scale);
    assert_true(scale[Q_ZP] < 1e-2 * scale[Q_X]);

    config_defaults(&cfg);
    set(&cfg, "mesh_k_var", "0");
    set(&cfg, "speed_rpm", "2600");
    printf("  defaults, 2600 r/min:\n");
    check_scales(&cfg, scale);
    char err[256];
    gear_model m;
    assert_int_equal(model_init(&m, &cfg.model, err, sizeof err), GS_OK);
    /* the axial scales are the small ones: that is why one atol cannot serve all */
    assert_true(scale[Q_ZP] < 0.1 * scale[Q_YP]);
    assert_true(scale[Q_ZG] < 0.1 * scale[Q_YG]);

    double atol[MODEL_NSTATE];
    tolerance_absolute(&m, &cfg.run, atol); /* default: atol_um = 0 */
    assert_close(cfg.run.atol, 0.0, 0, 0, "default atol_um");
    for (int i = 0; i < MODEL_NSTATE; i++) assert_close(atol[i], cfg.run.rtol * scale[i], 1e-15, 0, "rtol x scale");
    set(&cfg, "atol_um", "1e-6");
    tolerance_absolute(&m, &cfg.run, atol);
    for (int i = 0; i < MODEL_DOF; i++) {
        assert_close(atol[i], 1e-12, 1e-15, 0, "override: displacements");
        assert_close(atol[MODEL_DOF + i], 1e-12 * m.d.omega_m, 1e-15, 0, "override: velocities atol x omega_m");
    }

    /* nothing excites the pair (no torque, no transmission error): still positive */
    set(&cfg, "atol_um", "0");
    set(&cfg, "torque_Nm", "0");
    set(&cfg, "te_um", "0");
    assert_int_equal(model_init(&m, &cfg.model, err, sizeof err), GS_OK);
    tolerance_absolute(&m, &cfg.run, atol);
    for (int i = 0; i < MODEL_NSTATE; i++) assert_true(atol[i] > 0.0 && isfinite(atol[i]));
}

/* 2. the axial p2p at rtol 1e-10 */
static void test_axial_p2p_at_rtol_1e10(void **state)
{
    (void)state;
    const case_result *r = &ladder[NRTOL - 1];
    const int j = 2 * Q_ZP; /* p2p(z_p) */
    printf("  p2p(z_p): rtol 1e-10, default atol %.9g um (%ld steps); rtol 1e-12, atol_um 1e-12 %.9g um (%ld steps);"
           " relative difference %.3g\n",
           r->v[j] * 1e6, r->steps, ref_override.v[j] * 1e6, ref_override.steps, rel_error(r, &ref_override, j));
    assert_close(r->v[j], ref_override.v[j], 1e-6, 0, "p2p(z_p) at rtol 1e-10 vs converged (rtol 1e-12, atol_um 1e-12)");
    /* the two converged references agree with each other, axial included */
    for (int s = 0; s < NSTAT; s++)
        assert_close(ref_scaled.v[s], ref_override.v[s], 1e-6, 0, "references: default atol vs atol_um 1e-12 at rtol 1e-12");
}

/* 3. the convergence table */
static void test_errors_fall_with_rtol(void **state)
{
    (void)state;
    printf("  CONVERGENCE TABLE: relative error against rtol 1e-12 (default atol), 2600 r/min, b_b = 0, tau = 0\n");
    printf("  %-6s %8s", "rtol", "steps");
    for (int o = 0; o < NOBS; o++) printf(" %7s_p2p %6s_mean", observe_channel_names[o], observe_channel_names[o]);
    printf("  max/rtol\n");
    gs_config def;
    config_defaults(&def);
    assert_close(def.run.rtol, atof(rtols[K_DEFAULT]), 0, 0, "the default rtol is on the ladder");
    double err[NRTOL][NSTAT];
    for (int k = 0; k < NRTOL; k++) {
        double worst = 0;
        printf("  %-6s %8ld", rtols[k], ladder[k].steps);
        for (int s = 0; s < NSTAT; s++) {
            err[k][s] = rel_error(&ladder[k], &ref_scaled, s);
            worst = fmax(worst, err[k][s]);
            printf(" %11.2e", err[k][s]);
        }
        printf("  %8.0f\n", worst / atof(rtols[k]));
    }
    for (int s = 0; s < NSTAT; s++) {
        const char *what = s % 2 ? "mean" : "p2p";
        const char *obs = observe_channel_names[s / 2];
        for (int k = 0; k < NRTOL; k++) {
            if (k > 0 && !(err[k][s] < err[k - 1][s]) && !(err[k][s] < 0.1 * atof(rtols[k])) &&
                !(err[k - 1][s] < atof(rtols[k - 1])))
                fail_msg("%s %s: error %.3g at rtol %s is not below %.3g at rtol %s", obs, what, err[k][s], rtols[k],
                         err[k - 1][s], rtols[k - 1]);
            if (!(err[k][s] <= 1e3 * atof(rtols[k])))
                fail_msg("%s %s: error %.3g at rtol %s exceeds 1000 rtol", obs, what, err[k][s], rtols[k]);
        }
        /* the default rtol: every p2p and mean right to 1e-5 */
        if (!(err[K_DEFAULT][s] <= 1e-5)) fail_msg("%s %s: error %.3g at the default rtol exceeds 1e-5", obs, what, err[K_DEFAULT][s]);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_scales_are_the_linear_response),
        cmocka_unit_test(test_axial_p2p_at_rtol_1e10),
        cmocka_unit_test(test_errors_fall_with_rtol),
    };
    return cmocka_run_group_tests(tests, setup_runs, NULL);
}
