/* test_lyapunov.c — Lyapunov exponents (src/lyapunov.c) and the model's Jacobian (MODEL.md §11).
 *
 * 1. The state Jacobian of model.c equals central differences of the right-hand side
 *    (both forms of F_a, both stiffness shapes), at a state inside and one outside the
 *    clearances; the same from held branches; model_tangent_k equals the matrix's product.
 * 2. Lorenz (σ = 10, ρ = 28, β = 8/3), a right-hand side of this test: (0.9056, 0, −14.5723)
 *    to 1 %, the zero one to ±0.01, the sum to −(σ + 1 + β).
 * 3. The linear case of MODEL.md §9 with ε_k = 0: the ten exponents are the real parts
 *    −ζᵢωᵢ of the modes module's eigenvalues, each twice (mean of each pair to 1 %).
 * 4. The sum of all ten exponents of a chaotic orbit equals −tr(M⁻¹C), assembled here from
 *    the parameters by MODEL.md §11's formula, to 1e-6 relative (harmonic and rectangular
 *    stiffness).
 * 5. A periodic orbit (b_b = 0, τ = 0, 800 r/min): λ₁ = ln|μ_max| / T from harmonic
 *    balance's Floquet multipliers, to 1 %.
 * 5b. The defaults at 600 r/min, where the axial pair floats (MODEL.md §12): the common
 *    axial shift is neutral (the finite-difference maps leave it unchanged), the motion's
 *    λ₁ — the neutral direction kept out — is negative beyond its uncertainty and equals
 *    ln|μ|/T of the largest other multiplier of the monodromy by central differences on
 *    the quotient, to 3 %, while in the whole tangent space λ₁ is the neutral 0 and the
 *    motion's comes second.
 * 6. A chaotic orbit (defaults, 1500 r/min): the tangent estimate of λ₁ agrees within its
 *    uncertainty with a two-trajectory (finite separation, renormalised) estimate made
 *    here with the generic integrator on the same span, and is positive beyond it.
 * 7. Bad options are refused with a message.
 * tier: fast
 */
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "hbm.h"
#include "integ.h"
#include "ode.h"
#include "lyapunov.h"
#include "model.h"
#include "modes.h"
#include "params.h"
#include "spectrum.h"
#include "dynamics.h"

static int cmp_desc(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x < y) - (x > y);
}

/* The state after `periods` stroboscopic periods from rest (k = 0: the state alone). */
static void settle(const gs_config *cfg, double periods, double *s, double *t)
{
    char err[512];
    lyap_result r;
    const lyap_gear_options g = {.k = 0, .periods = periods};
    if (lyapunov_gear(cfg, &g, 0.0, NULL, s, &r, err, sizeof err) != GS_OK) fail_msg("transient: %s", err);
    *t = r.t_end;
}

/* ---- 1. the Jacobian against differences of the right-hand side ---- */

static void check_jacobian(const gs_config *cfg, const double *s, double t, const char *what)
{
    char err[512];
    gear_model m;
    assert_int_equal(model_init(&m, &cfg->model, err, sizeof err), GS_OK);
    double J[100], Jb[100], g[MODEL_MAX_SWITCHES];
    model_state_jacobian_k(&m, t, model_mesh_stiffness(&m, t), NULL, s, J);
    /* the branches held from the switching functions' sides give the same Jacobian */
    signed char side[MODEL_MAX_SWITCHES], br[MODEL_BRANCHES];
    model_switch_functions(&m, t, s, g);
    for (int i = 0; i < model_switch_count(&m); i++) side[i] = g[i] > 0 ? 1 : -1;
    model_branches_from_sides(&m, side, br);
    model_state_jacobian_k(&m, t, model_mesh_stiffness(&m, t), br, s, Jb);
    for (int i = 0; i < 100; i++)
        if (Jb[i] != J[i]) fail_msg("%s: J[%d] = %.10g from the state, %.10g from the held branches", what, i, J[i], Jb[i]);
    /* the matrix-free product of the tangent equations equals the matrix's, for three
     * vectors at once, with the slopes from the state and from the branches */
    double V[30], W[30], Wb[30];
    for (int i = 0; i < 30; i++) V[i] = sin(1.0 + 3.7 * i) * (i % 10 < 5 ? 1.0 : 5000.0);
    model_tangent_k(&m, t, model_mesh_stiffness(&m, t), NULL, s, 3, V, W);
    model_tangent_k(&m, t, model_mesh_stiffness(&m, t), br, s, 3, V, Wb);
    for (int j = 0; j < 3; j++)
        for (int i = 0; i < 10; i++) {
            double want = 0, size = 0;
            for (int l = 0; l < 10; l++) {
                want += J[i * 10 + l] * V[j * 10 + l];
                size += fabs(J[i * 10 + l] * V[j * 10 + l]);
            }
            assert_close(W[j * 10 + i], want, 0, 1e-13 * size, "model_tangent_k vs the state Jacobian");
            assert_close(Wb[j * 10 + i], want, 0, 1e-13 * size, "model_tangent_k (held branches) vs the state Jacobian");
        }
    const double scale[10] = {1e-5, 1e-5, 1e-5, 1e-5, 1e-5, 0.05, 0.05, 0.05, 0.05, 0.05};
    double worst = 0;
    for (int j = 0; j < 10; j++) {
        const double h = 1e-7 * scale[j];
        double sp[10], sm[10], fp[10], fm[10];
        memcpy(sp, s, sizeof sp);
        memcpy(sm, s, sizeof sm);
        sp[j] += h;
        sm[j] -= h;
        model_rhs(&m, t, sp, fp);
        model_rhs(&m, t, sm, fm);
        for (int i = 0; i < 10; i++) {
            const double fd = (fp[i] - fm[i]) / (2 * h), an = J[i * 10 + j];
            /* against the row's largest entry: the rows mix stiffness and damping scales */
            double rowmax = 0;
            for (int l = 0; l < 10; l++) rowmax = fmax(rowmax, fabs(J[i * 10 + l] * scale[l]));
            const double e = fabs(fd - an) * scale[j] / fmax(rowmax, 1e-300);
            if (e > worst) worst = e;
            if (!(e < 1e-6)) fail_msg("%s: J[%d][%d] = %.10g, differences %.10g", what, i, j, an, fd);
        }
    }
    printf("  %s: worst relative difference %.2g\n", what, worst);
}

static void test_jacobian_vs_differences(void **state)
{
    (void)state;
    /* in contact with every bearing outside its clearance, and a state with the teeth
     * apart and the bearings inside (nothing at a kink: |u| ≠ h by far more than h) */
    const double outside[10] = {3e-5, -2.5e-5, -3.1e-5, 2.7e-5, 4e-5, 0.01, -0.02, 0.03, 0.015, -0.04};
    const double inside[10] = {1e-6, -2e-6, 1.5e-6, 0.5e-6, -1e-6, 0.01, -0.02, 0.03, 0.015, -0.04};
    const char *shapes[2] = {"harmonic", "rectangular"}, *axial[2] = {"static", "dynamic"};
    for (int a = 0; a < 2; a++)
        for (int sh = 0; sh < 2; sh++) {
            gs_config cfg;
            config_defaults(&cfg);
            set(&cfg, "axial_force", axial[a]);
            set(&cfg, "mesh_k_shape", shapes[sh]);
            char what[128];
            /* t = 0.3 ms: inside the first rectangular piece, away from its jumps */
            snprintf(what, sizeof what, "%s stiffness, %s F_a, clearances closed", shapes[sh], axial[a]);
            check_jacobian(&cfg, outside, 3e-4, what);
            snprintf(what, sizeof what, "%s stiffness, %s F_a, inside the clearances", shapes[sh], axial[a]);
            check_jacobian(&cfg, inside, 3e-4, what);
        }
}

/* ---- 2. Lorenz ---- */

static int lorenz_rhs(void *user, double t, const double *y, const signed char *side, double *dy)
{
    (void)user;
    (void)side;
    (void)t;
    dy[0] = 10.0 * (y[1] - y[0]);
    dy[1] = y[0] * (28.0 - y[2]) - y[1];
    dy[2] = y[0] * y[1] - 8.0 / 3.0 * y[2];
    return 0;
}

static int lorenz_jacobian(void *user, double t, const double *y, const signed char *side, double *J)
{
    (void)user;
    (void)side;
    (void)t;
    const double row[9] = {-10.0, 10.0, 0.0, 28.0 - y[2], -1.0, -y[0], y[1], y[0], -8.0 / 3.0};
    memcpy(J, row, sizeof row);
    return 0;
}

static void test_lorenz(void **state)
{
    (void)state;
    const double atol[3] = {1e-9, 1e-9, 1e-9};
    const lyap_system sys = {.n = 3, .rhs = lorenz_rhs, .jacobian = lorenz_jacobian, .atol = atol};
    /* averaged over 16000 time units after 20 of alignment, renormalised every unit: the
     * estimates of shorter runs scatter by ±0.4 % (5000 units) */
    const lyap_options opt = {.k = 3, .interval = 1.0, .discard = 20, .intervals = 16000, .blocks = 10,
                              .rtol = 1e-8, .tangent_atol = 1e-8, .erk_table = ERK_TABLE_CASH_KARP,
                              .max_steps = 1e6};
    double y[3] = {1.0, 1.0, 20.0};
    lyap_result r;
    char err[512];
    if (lyapunov_run(&sys, &opt, 0.0, y, &r, err, sizeof err) != GS_OK) fail_msg("lyapunov_run: %s", err);
    printf("  Lorenz: %.5f ± %.5f, %.5f ± %.5f, %.5f ± %.5f (sum %.8f; %ld steps)\n", r.lambda[0], r.error[0],
           r.lambda[1], r.error[1], r.lambda[2], r.error[2], r.sum, r.stats.steps);
    assert_close(r.lambda[0], 0.9056, 0.01, 0, "Lorenz lambda_1");
    assert_close(r.lambda[1], 0.0, 0, 0.01, "Lorenz lambda_2");
    assert_close(r.lambda[2], -14.5723, 0.01, 0, "Lorenz lambda_3");
    /* tr J = −(σ + 1 + β) everywhere */
    assert_close(r.sum, -(10.0 + 1.0 + 8.0 / 3.0), 1e-6, 0, "Lorenz sum of exponents");
    assert_true(r.error[0] > 0 && r.error[0] < 0.01);
}

/* ---- 3. the linear case ---- */

static void test_linear_pairs(void **state)
{
    (void)state;
    gs_config cfg;
    config_defaults(&cfg);
    set(&cfg, "backlash_um", "0");
    set(&cfg, "bearing_clearance_um", "0");
    set(&cfg, "mesh_k_var", "0");
    char err[512];
    gear_model m;
    assert_int_equal(model_init(&m, &cfg.model, err, sizeof err), GS_OK);
    linear_modes lm;
    assert_int_equal(modes_linear(&m, &lm, err, sizeof err), GS_OK);
    assert_int_equal(lm.n, 5);
    double want[5];
    for (int i = 0; i < 5; i++) {
        assert_true(lm.zeta[i] < 1.0); /* five oscillatory modes: each a complex pair */
        want[i] = -lm.zeta[i] * 2 * M_PI * lm.freq_hz[i];
    }
    qsort(want, 5, sizeof *want, cmp_desc);
    /* from rest: the tangent dynamics of a linear system do not depend on the state */
    lyap_result r;
    const lyap_gear_options g = {.k = 10, .periods = 5};
    if (lyapunov_gear(&cfg, &g, 0.0, NULL, NULL, &r, err, sizeof err) != GS_OK) fail_msg("lyapunov_gear: %s", err);
    double got[10];
    memcpy(got, r.lambda, sizeof got);
    qsort(got, 10, sizeof *got, cmp_desc);
    for (int i = 0; i < 5; i++) {
        const double mean = 0.5 * (got[2 * i] + got[2 * i + 1]);
        printf("  linear mode %d: -zeta omega = %.3f /s; exponents %.3f, %.3f (mean %.3f)\n", i + 1, want[i],
               got[2 * i], got[2 * i + 1], mean);
        assert_close(mean, want[i], 0.01, 0, "mean of the pair vs -zeta omega of modes_linear");
    }
}

/* ---- 4. the trace ---- */

/* tr(M⁻¹C) of MODEL.md §11 from the parameters (β and m_e of MODEL.md §2). */
static double damping_trace(const gs_config *cfg)
{
    char err[512];
    gear_derived d;
    assert_int_equal(params_derive(&cfg->model, &d, err, sizeof err), GS_OK);
    const gear_params *p = &cfg->model;
    const double inv = 1.0 / p->mass_pinion + 1.0 / p->mass_gear;
    return (p->mesh_c * cos(d.beta) + p->bearing_c_radial) * inv + (p->mesh_c * sin(d.beta) + p->bearing_c_axial) * inv +
           p->mesh_c * cos(d.beta) / d.m_e;
}

static void trace_case(const char *shape)
{
    gs_config cfg;
    config_defaults(&cfg);
    set(&cfg, "speed_rpm", "1500");
    set(&cfg, "mesh_k_shape", shape);
    double s[10], t0;
    settle(&cfg, 4, s, &t0);
    char err[512];
    lyap_result r;
    const lyap_gear_options g = {.k = 10, .periods = 3};
    if (lyapunov_gear(&cfg, &g, t0, s, NULL, &r, err, sizeof err) != GS_OK) fail_msg("lyapunov_gear: %s", err);
    const double want = -damping_trace(&cfg);
    printf("  1500 r/min, %s stiffness: lambda_1 = %.1f ± %.1f /s, sum of 10 = %.6f /s, -tr(M^-1 C) = %.6f /s "
           "(relative %.2g)\n",
           shape, r.lambda[0], r.error[0], r.sum, want, fabs(r.sum - want) / fabs(want));
    assert_close(r.sum, want, 1e-6, 0, "sum of the ten exponents vs -tr(M^-1 C)");
}

static void test_trace_sum(void **state)
{
    (void)state;
    trace_case("harmonic");
    trace_case("rectangular");
}

/* ---- 5. a periodic orbit against harmonic balance's Floquet multipliers ---- */

static void test_floquet(void **state)
{
    (void)state;
    gs_config cfg;
    config_defaults(&cfg);
    set(&cfg, "bearing_clearance_um", "0");
    set(&cfg, "torque_fluct", "0");
    set(&cfg, "speed_rpm", "800");
    cfg.hbm.harmonics = 24;
    char err[512];
    hbm_problem *hp = NULL;
    if (hbm_create(&hp, &cfg, err, sizeof err) != GS_OK) fail_msg("hbm_create: %s", err);
    double *X = calloc(hbm_size(hp), sizeof *X);
    assert_non_null(X);
    hbm_solve_info info;
    if (hbm_solve_cold(hp, X, &info, err, sizeof err) != GS_OK) fail_msg("hbm_solve_cold: %s", err);
    double mr[10], mi[10], mmax;
    assert_int_equal(hbm_floquet(hp, X, 0, mr, mi, &mmax, err, sizeof err), GS_OK);
    const double T = 2 * M_PI / hbm_base_omega(hp);
    free(X);
    hbm_free(hp);
    const double want = log(mmax) / T;

    /* τ = 0: the stroboscopic period is the mesh period (T) */
    double s[10], t0;
    settle(&cfg, 200, s, &t0);
    lyap_result r;
    const lyap_gear_options g = {.k = 1, .periods = 1000};
    if (lyapunov_gear(&cfg, &g, t0, s, NULL, &r, err, sizeof err) != GS_OK) fail_msg("lyapunov_gear: %s", err);
    printf("  800 r/min, b_b = 0, tau = 0: max |mu| = %.6f per %.6g s, ln|mu|/T = %.3f /s; lambda_1 = %.3f ± %.3f /s\n",
           mmax, T, want, r.lambda[0], r.error[0]);
    assert_true(mmax < 1.0);
    assert_close(r.lambda[0], want, 0.01, 0, "lambda_1 vs ln|mu_max|/T of harmonic balance");
}

/* ---- 5b. λ₁ of the motion where the axial pair floats: the defaults at 600 r/min ---- */

typedef struct {
    gear_model m;
} one_system;

static int one_rhs(void *user, double t, const double *y, double *dy)
{
    const one_system *o = user;
    model_rhs(&o->m, t, y, dy);
    return 0;
}

/* φ(t0 → t1, y) in place, at rtol 1e-12 from a fresh start. */
static void flow(ode_integrator *ode, one_system *o, double t0, double t1, double *y, const double *atol)
{
    char err[512];
    if (ode_start(ode, one_rhs, o, 0, 1e-12, atol, 1e8, 0, NULL, t0, y, err, sizeof err) != GS_OK)
        fail_msg("ode_start: %s", err);
    if (ode_advance(ode, t1, y, NULL, err, sizeof err) != GS_OK) fail_msg("ode_advance: %s", err);
}

/* The largest Floquet multiplier other than the neutral one of the shaft-periodic orbit
 * through (t0, s0), independently of the tangent integration: the monodromy as the product
 * of the 45 mesh-period maps' Jacobians, each by central differences of integrations from
 * the orbit's state, taken in the scaled units of lyapunov_gear and on the quotient by the
 * common axial shift ê (each map leaves ê unchanged: asserted), so that the product never
 * mixes the multiplier 1 with ones of e^-50; eigenvalues by LAPACK.  *neutral_dev: the
 * largest |Φ ê − ê| of the maps. */
static double quotient_multiplier(const gs_config *cfg, double t0, const double *s0, double *neutral_dev)
{
    enum { N = 10, M = 9 };
    char err[512];
    one_system o;
    assert_int_equal(model_init(&o.m, &cfg->model, err, sizeof err), GS_OK);
    const double T_m = o.m.d.mesh_period, w = o.m.d.omega_m;
    const long per = lround(run_poincare_period(&cfg->run, &o.m.d) / T_m);
    double scale[N], atol[N];
    for (int i = 0; i < N; i++) {
        scale[i] = i < 5 ? 1.0 : w;
        atol[i] = 1e-18 * scale[i];
    }
    /* ê and an orthonormal basis Q of its complement (scaled units) */
    double e[N] = {0}, Q[M][N];
    e[Q_ZP] = e[Q_ZG] = 1.0 / sqrt(2.0);
    for (int j = 0, c = 0; c < N; c++) {
        if (c == Q_ZG) continue;
        double *q = Q[j];
        for (int l = 0; l < N; l++) q[l] = l == c ? 1.0 : 0.0;
        double d = 0;
        for (int l = 0; l < N; l++) d += e[l] * q[l];
        for (int l = 0; l < N; l++) q[l] -= d * e[l];
        for (int i = 0; i < j; i++) {
            d = 0;
            for (int l = 0; l < N; l++) d += Q[i][l] * q[l];
            for (int l = 0; l < N; l++) q[l] -= d * Q[i][l];
        }
        d = 0;
        for (int l = 0; l < N; l++) d += q[l] * q[l];
        for (int l = 0; l < N; l++) q[l] /= sqrt(d);
        j++;
    }
    ode_integrator *ode = NULL;
    assert_int_equal(ode_create(&ode, N, err, sizeof err), GS_OK);
    double x[N], P[M * M], A[M * M], T[M * M];
    memcpy(x, s0, sizeof x);
    for (int i = 0; i < M * M; i++) P[i] = i % (M + 1) == 0 ? 1.0 : 0.0;
    *neutral_dev = 0;
    for (long j = 0; j < per; j++) {
        const double ta = t0 + (double)j * T_m, tb = ta + T_m;
        /* Φ (scaled) column by column: Φ_u[:, c] = S⁻¹ ∂φ/∂v_c S_c */
        double Phi[N][N];
        for (int c = 0; c < N; c++) {
            const double h = 1e-10 * scale[c];
            double yp[N], ym[N];
            memcpy(yp, x, sizeof yp);
            memcpy(ym, x, sizeof ym);
            yp[c] += h;
            ym[c] -= h;
            flow(ode, &o, ta, tb, yp, atol);
            flow(ode, &o, ta, tb, ym, atol);
            for (int r = 0; r < N; r++) Phi[r][c] = (yp[r] - ym[r]) / (2 * h) * scale[c] / scale[r];
        }
        for (int r = 0; r < N; r++) {
            double v = -e[r];
            for (int c = 0; c < N; c++) v += Phi[r][c] * e[c];
            *neutral_dev = fmax(*neutral_dev, fabs(v));
        }
        /* A = Qᵀ Φ Q, P ← A P */
        for (int a = 0; a < M; a++)
            for (int b = 0; b < M; b++) {
                double v = 0;
                for (int r = 0; r < N; r++)
                    for (int c = 0; c < N; c++) v += Q[a][r] * Phi[r][c] * Q[b][c];
                A[a * M + b] = v;
            }
        for (int a = 0; a < M; a++)
            for (int b = 0; b < M; b++) {
                double v = 0;
                for (int c = 0; c < M; c++) v += A[a * M + c] * P[c * M + b];
                T[a * M + b] = v;
            }
        memcpy(P, T, sizeof P);
        flow(ode, &o, ta, tb, x, atol);
    }
    ode_free(ode);
    /* LAPACK is column-major: the transpose has the same eigenvalues */
    double wr[M], wi[M], work[8 * M];
    const int n = M, lwork = 8 * M, one = 1;
    int info = 0;
    double dummy;
    dgeev_("N", "N", &n, P, &n, wr, wi, &dummy, &one, &dummy, &one, work, &lwork, &info);
    assert_int_equal(info, 0);
    double mmax = 0;
    for (int i = 0; i < M; i++) mmax = fmax(mmax, hypot(wr[i], wi[i]));
    return mmax;
}

static void test_neutral_axial(void **state)
{
    (void)state;
    gs_config cfg;
    config_defaults(&cfg);
    set(&cfg, "speed_rpm", "600");
    char err[512];
    double s[10], t0;
    settle(&cfg, 30, s, &t0);
    /* the motion's exponents (the neutral direction kept out) and the whole tangent space's */
    lyap_result r, full;
    lyap_gear_options g = {.k = 2, .periods = 10};
    if (lyapunov_gear(&cfg, &g, t0, s, NULL, &r, err, sizeof err) != GS_OK) fail_msg("lyapunov_gear: %s", err);
    g.full_space = 1;
    if (lyapunov_gear(&cfg, &g, t0, s, NULL, &full, err, sizeof err) != GS_OK) fail_msg("lyapunov_gear: %s", err);
    double dev;
    const double mu = quotient_multiplier(&cfg, t0, s, &dev);
    gear_model m;
    assert_int_equal(model_init(&m, &cfg.model, err, sizeof err), GS_OK);
    const double T = run_poincare_period(&cfg.run, &m.d); /* τ ≠ 0: the shaft period */
    const double want = log(mu) / T;
    printf("  600 r/min, defaults: the motion's lambda_1 = %.3f ± %.3f /s, lambda_2 = %.3f (neutral kept out: %d); "
           "whole space: %.3g, %.3f /s; finite-difference monodromy on the quotient: max |mu| = %.4g per %.3g s, "
           "ln|mu|/T = %.3f /s; |Phi e - e| <= %.2g\n",
           r.lambda[0], r.error[0], r.lambda[1], r.neutral, full.lambda[0], full.lambda[1], mu, T, want, dev);
    /* the axial pair floats along the orbit: ê is neutral, and kept out by construction */
    assert_true(dev < 1e-3);
    assert_int_equal(r.neutral, 1);
    assert_int_equal(full.neutral, 0);
    /* in the whole space λ₁ is that neutral direction's 0, and the motion's λ₁ comes second */
    assert_true(fabs(full.lambda[0]) < 1e-3 * fabs(r.lambda[0]));
    assert_close(full.lambda[1], r.lambda[0], 0.03, 0, "the whole space's lambda_2 vs the motion's lambda_1");
    /* the motion's λ₁: negative beyond its uncertainty, and ln|μ|/T of the largest other
     * multiplier to 3 % */
    assert_true(r.lambda[0] < -DYN_ERR_FACTOR * r.error[0]);
    assert_close(r.lambda[0], want, 0.03, 0, "lambda_1 vs ln|mu|/T of the finite-difference monodromy");
}

/* ---- 6. tangent against two trajectories at a chaotic speed ---- */

typedef struct {
    gear_model m;
} pair_system;

/* the reference and the perturbed state side by side: one error control for both */
static int pair_rhs(void *user, double t, const double *y, double *dy)
{
    const pair_system *p = user;
    model_rhs(&p->m, t, y, dy);
    model_rhs(&p->m, t, y + 10, dy + 10);
    return 0;
}

/* λ₁ from the separation of two trajectories, renormalised to d0 (in the tangent space's
 * units of lyapunov_gear: displacements, velocities / ω_m) every mesh period; `discard`
 * periods first, then `intervals` averaged — the same span as lyapunov_gear's — and *se,
 * the standard error of its 5 block averages (as lyapunov_gear's). */
enum { TWO_BLOCKS = 5 };
static double two_trajectory(const gs_config *cfg, double t0, const double *s0, long discard, long intervals,
                             double d0, double *se)
{
    char err[512];
    pair_system p;
    assert_int_equal(model_init(&p.m, &cfg->model, err, sizeof err), GS_OK);
    const double w = p.m.d.omega_m, T = p.m.d.mesh_period;
    double scale[10], atol[20], y[20];
    for (int i = 0; i < 5; i++) {
        scale[i] = 1.0;
        scale[5 + i] = w;
    }
    for (int i = 0; i < 20; i++) atol[i] = cfg->run.atol * scale[i % 10];
    memcpy(y, s0, 10 * sizeof *y);
    for (int i = 0; i < 10; i++) y[10 + i] = s0[i] + d0 * scale[i] / sqrt(10.0);
    ode_integrator *ode = NULL;
    assert_int_equal(ode_create(&ode, 20, err, sizeof err), GS_OK);
    if (ode_start(ode, pair_rhs, &p, cfg->run.erk_table, cfg->run.rtol, atol, 1e8, 0, NULL, t0, y, err, sizeof err) !=
        GS_OK)
        fail_msg("ode_start: %s", err);
    double sum = 0, block[TWO_BLOCKS] = {0};
    for (long i = 1; i <= discard + intervals; i++) {
        if (ode_advance(ode, t0 + (double)i * T, y, NULL, err, sizeof err) != GS_OK) fail_msg("ode_advance: %s", err);
        double d2 = 0;
        for (int j = 0; j < 10; j++) d2 += pow((y[10 + j] - y[j]) / scale[j], 2);
        const double d = sqrt(d2);
        if (i > discard) {
            sum += log(d / d0);
            block[(i - discard - 1) * TWO_BLOCKS / intervals] += log(d / d0);
        }
        for (int j = 0; j < 10; j++) y[10 + j] = y[j] + (y[10 + j] - y[j]) * (d0 / d);
        if (ode_reset(ode, y, err, sizeof err) != GS_OK) fail_msg("ode_reset: %s", err);
    }
    ode_free(ode);
    const double mean = sum / ((double)intervals * T), block_t = (double)intervals * T / TWO_BLOCKS;
    double ss = 0;
    for (int b = 0; b < TWO_BLOCKS; b++) ss += pow(block[b] / block_t - mean, 2);
    *se = sqrt(ss / (TWO_BLOCKS - 1) / TWO_BLOCKS);
    return mean;
}

static void test_two_trajectory(void **state)
{
    (void)state;
    gs_config cfg;
    config_defaults(&cfg);
    set(&cfg, "speed_rpm", "1500");
    double s[10], t0;
    settle(&cfg, 8, s, &t0);
    char err[512];
    lyap_result r;
    const double periods = 40;
    const lyap_gear_options g = {.k = 1, .periods = periods};
    if (lyapunov_gear(&cfg, &g, t0, s, NULL, &r, err, sizeof err) != GS_OK) fail_msg("lyapunov_gear: %s", err);
    gear_model m;
    assert_int_equal(model_init(&m, &cfg.model, err, sizeof err), GS_OK);
    const long per = lround(run_poincare_period(&cfg.run, &m.d) / m.d.mesh_period);
    double two_se;
    const double two = two_trajectory(&cfg, t0, s, per, (long)periods * per, 1e-10, &two_se);
    printf("  1500 r/min: tangent lambda_1 = %.2f ± %.2f /s, two trajectories (d0 = 1e-10) %.2f ± %.2f /s\n",
           r.lambda[0], r.error[0], two, two_se);
    assert_true(r.lambda[0] > 3 * r.error[0]); /* chaotic: positive beyond its uncertainty */
    /* the two integrations take different steps, so on a chaotic orbit their trajectories
     * part within a few periods: two samples of the attractor, each with its standard
     * error; they agree when their difference is within 3 combined standard errors */
    const double combined = sqrt(r.error[0] * r.error[0] + two_se * two_se);
    assert_close(two, r.lambda[0], 0, 3 * combined, "two-trajectory lambda_1 vs the tangent estimate");
    assert_true(combined < 0.15 * r.lambda[0]); /* the comparison is tight enough to mean something */
}

/* ---- 7. bad options ---- */

static void test_bad_options(void **state)
{
    (void)state;
    const double atol[3] = {1e-9, 1e-9, 1e-9};
    const lyap_system sys = {.n = 3, .rhs = lorenz_rhs, .jacobian = lorenz_jacobian, .atol = atol};
    lyap_options opt = {.k = 4, .interval = 1.0, .discard = 0, .intervals = 10, .blocks = 5, .rtol = 1e-8,
                        .tangent_atol = 1e-8, .max_steps = 1e5};
    double y[3] = {1, 1, 20};
    lyap_result r;
    char err[512];
    assert_int_equal(lyapunov_run(&sys, &opt, 0.0, y, &r, err, sizeof err), GS_ERR_INPUT);
    assert_non_null(strstr(err, "4 exponents of a 3-dimensional system"));
    opt.k = 2;
    opt.blocks = 11;
    assert_int_equal(lyapunov_run(&sys, &opt, 0.0, y, &r, err, sizeof err), GS_ERR_INPUT);
    assert_non_null(strstr(err, "11 blocks for 10 intervals"));
    opt.blocks = 5;
    opt.interval = 0;
    assert_int_equal(lyapunov_run(&sys, &opt, 0.0, y, &r, err, sizeof err), GS_ERR_INPUT);
    assert_non_null(strstr(err, "interval"));
    gs_config cfg;
    config_defaults(&cfg);
    const lyap_gear_options g = {.k = 1, .periods = 1};
    assert_int_equal(lyapunov_gear(&cfg, &g, 0.0, NULL, NULL, &r, err, sizeof err), GS_ERR_INPUT);
    assert_non_null(strstr(err, "lyapunov_periods: 1 is below 2"));
}

int main(void)
{
    spectrum_global_init();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_jacobian_vs_differences),
        cmocka_unit_test(test_lorenz),
        cmocka_unit_test(test_linear_pairs),
        cmocka_unit_test(test_trace_sum),
        cmocka_unit_test(test_floquet),
        cmocka_unit_test(test_neutral_axial),
        cmocka_unit_test(test_two_trajectory),
        cmocka_unit_test(test_bad_options),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
