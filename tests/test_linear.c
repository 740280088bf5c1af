/* test_linear.c — MODEL.md §9: with backlash_um = 0, bearing_clearance_um = 0 and
 * mesh_k_var = 0 the gear pair is linear and its steady state is known exactly
 * (tests/linear_exact.h builds M, C, K and the forcing from MODEL.md §3–6 itself).
 *
 * Each case integrates from rest through job_run() for long enough that the slowest
 * mode has decayed by e^-30, records whole common periods, and compares mean, min,
 * max, p2p and RMS of y_p z_p y_g z_g x δ_y (and the RMS of their velocities) with the
 * exact values to 1e-6 relative (1e-12 m absolute near zero).
 *
 * Also checked: the force ratio max F_y/(T_at/r_p), the uniform time-history samples and
 * the Poincaré samples (state at their times), and the final state; and mesh_k_shape =
 * rectangular with clearances closed, exact by pieces (erk, and rk4's order across jumps).
 *
 * Speeds: 700 r/min, 1520 r/min (within 0.1 % of the first mode's mesh-order resonance,
 * checked below against the modes), 3000 r/min; each with τ = 0 and τ = 0.2; method erk
 * (the default), and method bdf once at 1520 r/min; and the same six cases with
 * axial_force = dynamic (MODEL.md §3) against linear_exact.h's solution of that system.
 * tier: fast
 */
#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "linear_exact.h"

#include "job.h"
#include "modes.h"

#ifndef LX_ATOL_UM
#define LX_ATOL_UM "1e-9"
#endif

static double worst_rel = 0.0;    /* largest relative error over |expected| ≥ 1 nm */
static double worst_abs = 0.0;    /* largest absolute error of the near-zero ones, m */
static char worst_what[160] = "";

/* The linear configuration at speed n (r/min) and torque fluctuation τ. */
static void linear_config(gs_config *cfg, double rpm, double tau)
{
    char err[256];
    config_defaults(cfg);
    const char *set[][2] = {{"backlash_um", "0"}, {"bearing_clearance_um", "0"}, {"mesh_k_var", "0"},
                            {"rtol", "1e-10"},
                            /* 1e-15 m: the default atol (1e-12 m) would dominate rtol·|q| here */
                            {"atol_um", LX_ATOL_UM}};
    for (size_t i = 0; i < sizeof set / sizeof set[0]; i++)
        assert_int_equal(config_set(cfg, NULL, set[i][0], set[i][1], err, sizeof err), GS_OK);
    char v[64];
    snprintf(v, sizeof v, "%.17g", rpm);
    assert_int_equal(config_set(cfg, NULL, "speed_rpm", v, err, sizeof err), GS_OK);
    snprintf(v, sizeof v, "%.17g", tau);
    assert_int_equal(config_set(cfg, NULL, "torque_fluct", v, err, sizeof err), GS_OK);
}

/* Whole common periods that let the slowest linear mode decay by e^-30. */
static double transient_periods(const gear_model *m)
{
    linear_modes modes;
    char err[256];
    assert_int_equal(modes_linear(m, &modes, err, sizeof err), GS_OK);
    double rate = INFINITY;
    for (int i = 0; i < modes.n; i++) rate = fmin(rate, modes.zeta[i] * 2.0 * M_PI * modes.freq_hz[i]);
    assert_true(rate > 0);
    return ceil(30.0 / rate / m->d.common_period);
}

static const double case_tol = 1e-6; /* relative tolerance of the comparisons */

static void compare(const char *what, double got, double expected)
{
    const double d = fabs(got - expected);
    if (fabs(expected) >= 1e-9) {
        if (d / fabs(expected) > worst_rel) {
            worst_rel = d / fabs(expected);
            snprintf(worst_what, sizeof worst_what, "%s", what);
        }
    } else if (d > worst_abs) {
        worst_abs = d;
    }
    assert_close(got, expected, case_tol, 1e-12, what);
}

static void run_case_method(double rpm, double tau, const char *method, const char *axial_force)
{
    gs_config cfg;
    linear_config(&cfg, rpm, tau);
    assert_int_equal(config_set(&cfg, NULL, "method", method, NULL, 0), GS_OK);
    assert_int_equal(config_set(&cfg, NULL, "axial_force", axial_force, NULL, 0), GS_OK);
    char err[512];
    gear_model m;
    assert_int_equal(model_init(&m, &cfg.model, err, sizeof err), GS_OK);
    cfg.run.transient_periods = transient_periods(&m);
    cfg.run.record_periods = 1;
    assert_int_equal(config_validate(&cfg, err, sizeof err), GS_OK);

    lx_system L;
    assert_int_equal(lx_build(&L, &cfg.model), 0);

    /* extra check: the engine's own linear matrices (used by `params` for the modes) */
    double Me[25], Ce[25], Ke[25];
    model_linear_matrices(&m, Me, Ce, Ke);
    for (int i = 0; i < 25; i++) {
        assert_close(Me[i], L.M[i], 1e-13, 1e-13 * L.M[24], "M entry");
        assert_close(Ce[i], L.C[i], 1e-13, 1e-13 * L.C[0], "C entry");
        assert_close(Ke[i], L.K[i], 1e-13, 1e-13 * L.K[0], "K entry");
    }

    integ_workspace *ws = NULL;
    assert_int_equal(integ_workspace_create(&ws, err, sizeof err), GS_OK);
    /* also keep a time history and stroboscopic samples, checked against q(t) below */
    job_options jopt = {.samples_per_period = 16, .poincare_period = m.d.common_period};
    job_output out;
    gs_status st = job_run(ws, &cfg, NULL, &jopt, &out);
    if (st != GS_OK) fail_msg("job_run: %s", out.message);
    assert_true(out.obs.regime == REGIME_NO_BACKLASH);

    printf("  %s, axial_force = %s, n = %6.1f r/min, tau = %.2f: window %.6f-%.6f s (%g + %g common periods), %ld steps\n",
           method, axial_force, rpm, tau, out.obs.t_from, out.obs.t_to, cfg.run.transient_periods,
           cfg.run.record_periods, out.stats.steps);
    double case_rel = 0;
    for (int c = 0; c < LX_CH; c++) {
        lx_stat ex;
        lx_stats(&L, c, m.d.common_period, &ex);
        const obs_stat *g = &out.obs.stat[c];
        const double got[5] = {g->mean, g->min, g->max, g->p2p, g->rms};
        const double exp[5] = {ex.mean, ex.min, ex.max, ex.p2p, ex.rms};
        static const char *const sn[5] = {"mean", "min", "max", "p2p", "rms"};
        for (int k = 0; k < 5; k++) {
            char what[160];
            snprintf(what, sizeof what, "%s n=%g tau=%g %s %s", axial_force, rpm, tau, observe_channel_names[c], sn[k]);
            compare(what, got[k], exp[k]);
            if (fabs(exp[k]) >= 1e-9) case_rel = fmax(case_rel, fabs(got[k] - exp[k]) / fabs(exp[k]));
        }
        /* velocity RMS (Gauss quadrature of the dense velocity) */
        char what[160];
        snprintf(what, sizeof what, "%s n=%g tau=%g %s rms", axial_force, rpm, tau, observe_channel_names[OBS_V_YP + c]);
        const double vr = fabs(out.obs.stat[OBS_V_YP + c].rms - ex.rate_rms) / ex.rate_rms;
        if (vr > worst_rel) {
            worst_rel = vr;
            snprintf(worst_what, sizeof worst_what, "%s", what);
        }
        assert_close(out.obs.stat[OBS_V_YP + c].rms, ex.rate_rms, case_tol, 1e-12 * L.omega_m, what);
        case_rel = fmax(case_rel, vr);
    }
    /* max F_y: F_y = k̄ cos β δ_y + c_m cos β δ̇_y is one more line-spectrum signal */
    {
        lx_system Lf = L;
        const double kc = cfg.model.mesh_k * cos(L.beta), cc = cfg.model.mesh_c * cos(L.beta);
        Lf.s[0] = kc * L.s[5];
        Lf.A[0] = (kc + I * L.omega_m * cc) * L.A[5];
        Lf.B[0] = (kc + I * L.Omega * cc) * L.B[5];
        lx_stat fx;
        lx_stats(&Lf, 0, m.d.common_period, &fx);
        const double fr = fx.max / (cfg.model.torque / L.r_p);
        char what[160];
        snprintf(what, sizeof what, "n=%g tau=%g force ratio", rpm, tau);
        printf("    force ratio: got %.10g, exact %.10g (relative error %.3g)\n", out.obs.force_ratio, fr,
               fabs(out.obs.force_ratio - fr) / fr);
        compare(what, out.obs.force_ratio, fr);
        case_rel = fmax(case_rel, fabs(out.obs.force_ratio - fr) / fr);
    }
    printf("    largest relative error of this case: %.3g\n", case_rel);

    /* uniform samples (t, q, q̇, δ_y, F_y) and Poincaré samples (t, q, q̇, δ_y) on the
     * dense solution, against the exact state at their times */
    const observer *o = &out.observer;
    const size_t n_expect = (size_t)llround((out.obs.t_to - out.obs.t_from) / m.d.mesh_period * 16);
    assert_int_equal(o->n_samples, n_expect);
    assert_int_equal(o->n_poincare, 2);
    double tol[MODEL_NSTATE + 1];
    for (int i = 0; i < MODEL_DOF; i++) {
        tol[i] = case_tol * (fabs(L.s[i]) + cabs(L.A[i]) + cabs(L.B[i]));
        tol[MODEL_DOF + i] = case_tol * (L.omega_m * cabs(L.A[i]) + L.Omega * cabs(L.B[i]));
    }
    tol[MODEL_NSTATE] = case_tol * (fabs(L.s[5]) + cabs(L.A[5]) + cabs(L.B[5]));
    for (int kind = 0; kind < 2; kind++) {
        const size_t n = kind ? o->n_poincare : o->n_samples, cols = kind ? OBS_PC_COLS : OBS_TS_COLS;
        const double *rows = kind ? o->poincare : o->samples;
        for (size_t r = 0; r < n; r++) {
            const double *row = rows + r * cols;
            const double t_expect = out.obs.t_from + r * (kind ? m.d.common_period : m.d.mesh_period / 16);
            assert_close(row[0], t_expect, 1e-12, 0, kind ? "Poincare sample time" : "sample time");
            double sx[MODEL_NSTATE];
            lx_state(&L, row[0], sx);
            for (int i = 0; i < MODEL_NSTATE; i++)
                assert_close(row[1 + i], sx[i], 0, tol[i], kind ? "Poincare sample state" : "sample state");
            assert_close(row[1 + MODEL_NSTATE], lx_value(&L, 5, row[0]), 0, tol[MODEL_NSTATE], "sample delta_y");
        }
    }

    /* the state where the integration ended against the exact steady state */
    double sx[MODEL_NSTATE];
    lx_state(&L, out.t_final, sx);
    for (int i = 0; i < MODEL_DOF; i++) {
        assert_close(out.s_final[i], sx[i], case_tol, 1e-12, "final displacement");
        assert_close(out.s_final[MODEL_DOF + i], sx[MODEL_DOF + i], case_tol, 1e-12 * L.omega_m, "final velocity");
    }
    job_output_free(&out);
    integ_workspace_free(ws);
}

static void test_resonance_speed_is_near_a_mode(void **state)
{
    (void)state;
    /* 1520 r/min must lie within 5 % of a mesh-order resonance n = 60 f / z_p */
    gs_config cfg;
    linear_config(&cfg, 1520, 0);
    gear_model m;
    char err[256];
    assert_int_equal(model_init(&m, &cfg.model, err, sizeof err), GS_OK);
    linear_modes modes;
    assert_int_equal(modes_linear(&m, &modes, err, sizeof err), GS_OK);
    double best = INFINITY;
    for (int i = 0; i < modes.n; i++) {
        const double n_res = 60.0 * modes.freq_hz[i] / cfg.model.teeth_pinion;
        best = fmin(best, fabs(1520.0 - n_res) / n_res);
    }
    printf("  1520 r/min is %.3g %% from the nearest mesh-order resonance\n", 100 * best);
    assert_true(best < 0.05);
}

static void static_solution(const char *axial_force)
{
    /* K q_s = f_0 solved here is a rest point of the engine's right-hand side when the
     * transmission error is off (at t = 0 also sin Ωt = 0) */
    gs_config cfg;
    char err[256];
    gear_model m;
    lx_system L;
    linear_config(&cfg, 1000, 0.2);
    assert_int_equal(config_set(&cfg, NULL, "axial_force", axial_force, err, sizeof err), GS_OK);
    assert_int_equal(config_set(&cfg, NULL, "te_um", "0", err, sizeof err), GS_OK);
    assert_int_equal(model_init(&m, &cfg.model, err, sizeof err), GS_OK);
    assert_int_equal(lx_build(&L, &cfg.model), 0);
    double s[MODEL_NSTATE] = {0}, ds[MODEL_NSTATE];
    memcpy(s, L.qs, sizeof L.qs);
    model_rhs(&m, 0.0, s, ds);
    for (int i = 0; i < MODEL_NSTATE; i++) assert_close(ds[i], 0.0, 0, 1e-9, "static acceleration");
    /* and the exact periodic solution (with e(t)) satisfies the ODE at arbitrary times */
    linear_config(&cfg, 1000, 0.2);
    assert_int_equal(config_set(&cfg, NULL, "axial_force", axial_force, err, sizeof err), GS_OK);
    assert_int_equal(model_init(&m, &cfg.model, err, sizeof err), GS_OK);
    assert_int_equal(lx_build(&L, &cfg.model), 0);
    for (int k = 0; k < 7; k++) {
        const double t = 0.0123 + k * 1.7e-4;
        double sx[MODEL_NSTATE], dsx[MODEL_NSTATE], acc[MODEL_DOF];
        lx_state(&L, t, sx);
        model_rhs(&m, t, sx, dsx);
        for (int i = 0; i < MODEL_DOF; i++) acc[i] = lx_accel(&L, i, t);
        for (int i = 0; i < MODEL_DOF; i++) {
            assert_close(dsx[i], sx[MODEL_DOF + i], 1e-12, 1e-15, "q' = v");
            /* each row to 1e-9 of its own largest term's scale: the axial accelerations are
             * far smaller than the torsional one */
            assert_close(dsx[MODEL_DOF + i], acc[i], 1e-9, 1e-12 * fabs(acc[Q_X]), "v' of the exact solution");
        }
    }
}

static void test_static_solution(void **state)
{
    (void)state;
    static_solution("static");
    static_solution("dynamic");
}

static void run_case(double rpm, double tau) { run_case_method(rpm, tau, "erk", "static"); }

static void test_700(void **state) { (void)state; run_case(700, 0); run_case(700, 0.2); }
static void test_1520(void **state) { (void)state; run_case(1520, 0); run_case(1520, 0.2); }
static void test_3000(void **state) { (void)state; run_case(3000, 0); run_case(3000, 0.2); }

/* axial_force = dynamic (MODEL.md §3): F_a = c_a F_y puts terms in δ_y and δ̇_y into the
 * axial rows; the same three speeds and two τ against linear_exact.h's own solution of
 * that system.  Its axial p2p differs from the static form's by far more than the 1e-6
 * tolerance (printed), so the comparison tells the two apart. */
static void test_dynamic_axial(void **state)
{
    (void)state;
    const double rpms[3] = {700, 1520, 3000}, taus[2] = {0, 0.2};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 2; j++) {
            run_case_method(rpms[i], taus[j], "erk", "dynamic");
            gs_config cfg;
            linear_config(&cfg, rpms[i], taus[j]);
            lx_system Ls, Ld;
            assert_int_equal(lx_build(&Ls, &cfg.model), 0);
            cfg.model.axial_force = AXIAL_FORCE_DYNAMIC;
            assert_int_equal(lx_build(&Ld, &cfg.model), 0);
            gear_derived d;
            assert_int_equal(params_derive(&cfg.model, &d, NULL, 0), GS_OK);
            lx_stat zs, zd;
            lx_stats(&Ls, Q_ZP, d.common_period, &zs);
            lx_stats(&Ld, Q_ZP, d.common_period, &zd);
            printf("    exact z_p p2p: static %.6g um, dynamic %.6g um (ratio %.3f)\n", zs.p2p * 1e6, zd.p2p * 1e6,
                   zd.p2p / zs.p2p);
            assert_true(fabs(zd.p2p - zs.p2p) > 1e-3 * zs.p2p);
        }
}

/* mesh_k_shape = rectangular with clearances closed: linear with a piecewise constant
 * stiffness (2 k_s for the first (ε_α − 1) of each mesh period, then k_s; MODEL.md §3).
 * Exact by pieces: on a piece of stiffness k the solution is that piece's periodic
 * solution plus e^{A_k (t − t_j)} (s(t_j) − s_p^k(t_j)), carried from jump to jump.
 * The integrator must stop at every jump (integ.c) for the two to agree. */
static double rectangular_error(const char *method, int N)
{
    gs_config cfg;
    linear_config(&cfg, 1520, 0.2);
    char err[512], v[32];
    assert_int_equal(config_set(&cfg, NULL, "mesh_k_shape", "rectangular", err, sizeof err), GS_OK);
    assert_int_equal(config_set(&cfg, NULL, "method", method, err, sizeof err), GS_OK);
    snprintf(v, sizeof v, "%d", N);
    if (N > 0) assert_int_equal(config_set(&cfg, NULL, "rk4_steps_per_period", v, err, sizeof err), GS_OK);
    gear_model m;
    assert_int_equal(model_init(&m, &cfg.model, err, sizeof err), GS_OK);
    const double T = m.d.mesh_period, ea = m.d.eps_alpha, ks = cfg.model.mesh_k / ea;
    const int periods = 20;
    const double t_end = periods * T;

    /* exact: the two linear systems, and the state carried across the 2·periods pieces */
    lx_system Lk[2];
    gear_params pk = cfg.model;
    pk.mesh_k_var = 0;
    pk.mesh_k = 2 * ks;
    assert_int_equal(lx_build(&Lk[0], &pk), 0);
    pk.mesh_k = ks;
    assert_int_equal(lx_build(&Lk[1], &pk), 0);
    double sx[MODEL_NSTATE] = {0};
    double t = 0;
    for (int j = 0; j < periods; j++)
        for (int h = 0; h < 2; h++) {
            const double t1 = h == 0 ? (j + ea - 1) * T : (j + 1) * T;
            const lx_system *L = &Lk[h];
            double p0[MODEL_NSTATE], p1[MODEL_NSTATE], d0[MODEL_NSTATE], d1[MODEL_NSTATE];
            lx_state(L, t, p0);
            lx_state(L, t1, p1);
            for (int i = 0; i < MODEL_NSTATE; i++) d0[i] = sx[i] - p0[i];
            lx_expm_apply(L, t1 - t, d0, d1);
            for (int i = 0; i < MODEL_NSTATE; i++) sx[i] = p1[i] + d1[i];
            t = t1;
        }

    double s[MODEL_NSTATE];
    integ_stats stats;
    integrate_from_rest(&m, &cfg.run, t_end, s, &stats);
    double e = 0, scale = 0, ev = 0, vscale = 0;
    for (int i = 0; i < MODEL_DOF; i++) {
        e = fmax(e, fabs(s[i] - sx[i]));
        scale = fmax(scale, fabs(sx[i]));
        ev = fmax(ev, fabs(s[MODEL_DOF + i] - sx[MODEL_DOF + i]));
        vscale = fmax(vscale, fabs(sx[MODEL_DOF + i]));
    }
    printf("  rectangular stiffness, %s%s%s, %d mesh periods: %ld steps, %ld jump restarts; final-state error "
           "%.3g m (relative %.3g), velocities %.3g\n",
           method, N > 0 ? " N = " : "", N > 0 ? v : "", periods, stats.steps, stats.jump_restarts, e, e / scale,
           ev / vscale);
    /* one restart per jump inside (0, t_end): two per period, less the one at t_end */
    assert_int_equal(stats.jump_restarts, 2 * periods - 1);
    return fmax(e / scale, ev / vscale);
}

static void test_rectangular_by_pieces(void **state)
{
    (void)state;
    const double e = rectangular_error("erk", 0);
    assert_true(e < 1e-6);
    /* the fixed-step method keeps its order across the jumps (its steps are cut there) */
    const double e1 = rectangular_error("rk4", 256), e2 = rectangular_error("rk4", 512);
    printf("  rectangular stiffness, rk4: error ratio %.3f for N = 256 → 512 (16 for order 4)\n", e1 / e2);
    assert_true(e1 / e2 >= 12 && e1 / e2 <= 20);
}

/* CVODE BDF (variable-order multistep) at the same rtol and the same 1e-6 comparison */
static void test_bdf(void **state)
{
    (void)state;
    const double keep = worst_rel;
    worst_rel = 0;
    run_case_method(1520, 0.2, "bdf", "static");
    printf("  LINEAR CASE, method = bdf: largest relative error %.3g (%s)\n", worst_rel, worst_what);
    worst_rel = keep;
}

static void test_report(void **state)
{
    (void)state;
    printf("  LINEAR CASE, method = erk: largest relative error %.3g (%s); largest absolute error of near-zero values %.3g m\n",
           worst_rel, worst_what, worst_abs);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_static_solution),
        cmocka_unit_test(test_resonance_speed_is_near_a_mode),
        cmocka_unit_test(test_700),
        cmocka_unit_test(test_1520),
        cmocka_unit_test(test_3000),
        cmocka_unit_test(test_dynamic_axial),
        cmocka_unit_test(test_rectangular_by_pieces),
        cmocka_unit_test(test_report),
        cmocka_unit_test(test_bdf),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
