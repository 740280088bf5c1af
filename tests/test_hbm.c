/* test_hbm.c — harmonic balance (src/hbm.c, src/newton.c) against exact and integrated
 * solutions.
 *
 * 1. MODEL.md §9 linear case: the HB coefficients equal the complex-amplitude solution
 *    (K − ω²M + iωC) Q = F, with M, C, K, F assembled here from MODEL.md §5–6 (not from
 *    model_linear_matrices), to 1e-10 relative; on the mesh base and on the shaft base
 *    with torque fluctuation.
 *    Both with axial_force = static and dynamic (MODEL.md §3).
 * 2. The analytic AFT Jacobian equals central differences of the residual (both forms of
 *    F_a; the dynamic one adds entries only in the axial rows' transverse columns).
 * 3. Nonlinear periodic cases (b_b = 0, τ = 0 at 800 and 1400 r/min): p2p of y_p and δ_y
 *    converge with H toward a long, tight time integration (job_run); the table is printed.
 * tier: fast
 */
#include <complex.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "cli_hbm.h"
#include "frf.h"
#include "hbm.h"
#include "integ.h"
#include "job.h"
#include "modes.h"
#include "newton.h"
#include "params.h"
#include "spectrum.h"

#include "linear_exact.h"

/* Complex 5×5 solve by Gaussian elimination with partial pivoting (A is destroyed). */
static void csolve5(double complex A[5][5], double complex b[5])
{
    for (int k = 0; k < 5; k++) {
        int p = k;
        for (int i = k + 1; i < 5; i++)
            if (cabs(A[i][k]) > cabs(A[p][k])) p = i;
        for (int j = 0; j < 5; j++) {
            double complex t = A[k][j];
            A[k][j] = A[p][j];
            A[p][j] = t;
        }
        double complex t = b[k];
        b[k] = b[p];
        b[p] = t;
        for (int i = k + 1; i < 5; i++) {
            double complex f = A[i][k] / A[k][k];
            for (int j = k; j < 5; j++) A[i][j] -= f * A[k][j];
            b[i] -= f * b[k];
        }
    }
    for (int k = 4; k >= 0; k--) {
        for (int j = k + 1; j < 5; j++) b[k] -= A[k][j] * b[j];
        b[k] /= A[k][k];
    }
}

/* The linear system of MODEL.md §9 from MODEL.md §3–6 directly.  Order y_p z_p y_g z_g x.
 * Forcing: f0 (static), the transmission error at ω_m as Fm_sin sin + Fm_cos cos, and the
 * torque fluctuation at Ω as FO_sin sin. */
typedef struct {
    double M[5][5], C[5][5], K[5][5];
    double f0[5], Fm_sin[5], Fm_cos[5], FO_sin[5];
    double omega_m, Omega;
} linear_system;

static void build_linear(const gear_params *p, linear_system *L)
{
    gear_derived d;
    char err[256];
    assert_int_equal(params_derive(p, &d, err, sizeof err), GS_OK);
    memset(L, 0, sizeof *L);
    const double cb = cos(d.beta), sb = sin(d.beta), tb = tan(d.beta);
    const double km = p->mesh_k, cm = p->mesh_c;
    L->M[0][0] = L->M[1][1] = p->mass_pinion;
    L->M[2][2] = L->M[3][3] = p->mass_gear;
    L->M[4][4] = d.m_e;
    /* δ_y = y_p − y_g + x − e_y;  δ_z = z_p − z_g − tan β (y_p − y_g + x) − e_z  (MODEL.md §5) */
    const double gy[5] = {1, 0, -1, 0, 1};
    const double gz[5] = {-tb, 1, tb, -1, -tb};
    /* F_y enters rows y_p (+), y_g (−), x (+); F_z rows z_p (+), z_g (−)  (MODEL.md §6, left side) */
    const double ry[5] = {1, 0, -1, 0, 1};
    const double rz[5] = {0, 1, 0, -1, 0};
    for (int i = 0; i < 5; i++)
        for (int j = 0; j < 5; j++) {
            L->K[i][j] = ry[i] * km * cb * gy[j] + rz[i] * km * sb * gz[j];
            L->C[i][j] = ry[i] * cm * cb * gy[j] + rz[i] * cm * sb * gz[j];
        }
    L->K[0][0] += p->bearing_k_radial;
    L->K[2][2] += p->bearing_k_radial;
    L->K[1][1] += p->bearing_k_axial;
    L->K[3][3] += p->bearing_k_axial;
    L->C[0][0] += p->bearing_c_radial;
    L->C[2][2] += p->bearing_c_radial;
    L->C[1][1] += p->bearing_c_axial;
    L->C[3][3] += p->bearing_c_axial;
    const double e_y = p->te * cb;
    L->omega_m = d.omega_m;
    L->Omega = d.Omega;
    /* the −e_y sin ω_m t inside δ_y and the −e_z sin ω_m t inside δ_z moved to the right */
    const double e_z = p->te * sb;
    for (int i = 0; i < 5; i++) {
        L->Fm_sin[i] = ry[i] * km * cb * e_y + rz[i] * km * sb * e_z;
        L->Fm_cos[i] = d.omega_m * (ry[i] * cm * cb * e_y + rz[i] * cm * sb * e_z);
    }
    /* F_a of MODEL.md §3: from the input torque (static), or c_a F_y (dynamic), whose δ_y and
     * δ̇_y terms join the axial rows (−c_a on z_p, +c_a on z_g, moved left) and whose e(t)
     * terms join the mesh forcing */
    const int dynamic = p->axial_force == AXIAL_FORCE_DYNAMIC;
    const double c_a = cos(d.alpha_t) * tan(p->pressure_angle) * sin(p->cone_angle) / cb;
    if (dynamic)
        for (int j = 0; j < 5; j++) {
            L->K[1][j] -= c_a * km * cb * gy[j];
            L->K[3][j] += c_a * km * cb * gy[j];
            L->C[1][j] -= c_a * cm * cb * gy[j];
            L->C[3][j] += c_a * cm * cb * gy[j];
            const double sgn = j == 1 ? -1.0 : j == 3 ? 1.0 : 0.0;
            L->Fm_sin[j] += sgn * c_a * e_y * km * cb;
            L->Fm_cos[j] += sgn * c_a * e_y * d.omega_m * cm * cb;
        }
    const double Fa0 = dynamic ? 0.0 : 2 * p->torque / d.d_p * tan(p->pressure_angle) * sin(p->cone_angle) / cb;
    L->f0[1] = Fa0;
    L->f0[3] = -Fa0;
    L->f0[4] = p->torque / d.r_p;
    L->FO_sin[1] = Fa0 * p->torque_fluct;
    L->FO_sin[3] = -Fa0 * p->torque_fluct;
    L->FO_sin[4] = d.m_e * (d.r_p / p->inertia_pinion) * p->torque * p->torque_fluct;
}

/* Steady state at one frequency w for the forcing Fs sin wt + Fc cos wt:
 * q = Re(Q e^{iwt}) with F = Fc − i Fs; cos coefficient Re Q, sin coefficient −Im Q. */
static void linear_response(const linear_system *L, double w, const double *Fs, const double *Fc, double *a,
                            double *b)
{
    double complex A[5][5], Q[5];
    for (int i = 0; i < 5; i++) {
        for (int j = 0; j < 5; j++) A[i][j] = L->K[i][j] - w * w * L->M[i][j] + I * w * L->C[i][j];
        Q[i] = (Fc ? Fc[i] : 0.0) - I * (Fs ? Fs[i] : 0.0);
    }
    csolve5(A, Q);
    for (int i = 0; i < 5; i++) a[i] = creal(Q[i]), b[i] = -cimag(Q[i]);
}

static void linear_case(gs_config *cfg)
{
    config_defaults(cfg);
    set(cfg, "backlash_um", "0");
    set(cfg, "bearing_clearance_um", "0");
    set(cfg, "mesh_k_var", "0");
    set(cfg, "torque_fluct", "0");
}

/* The defaults with the bearings closed (b_b = 0) and a steady torque (τ = 0): the
 * backlash is the one clearance. */
static void closed_bearings_case(gs_config *cfg)
{
    config_defaults(cfg);
    set(cfg, "bearing_clearance_um", "0");
    set(cfg, "torque_fluct", "0");
}

/* The linear case at 3 harmonics solved from zero: *hp and *X (hbm_size entries) are the
 * caller's to free. */
static void solve_linear_case(gs_config *cfg, hbm_problem **hp, double **X)
{
    char err[512];
    linear_case(cfg);
    cfg->hbm.harmonics = 3;
    *hp = NULL;
    assert_int_equal(hbm_create(hp, cfg, err, sizeof err), GS_OK);
    *X = calloc(hbm_size(*hp), sizeof **X);
    assert_non_null(*X);
    hbm_solve_info info;
    assert_int_equal(hbm_solve(*hp, *X, &info, err, sizeof err), GS_OK);
}

/* HB on cfg vs the exact solution: returns the error relative to the largest coefficient. */
static double linear_error(const gs_config *cfg)
{
    char err[512];
    hbm_problem *hp = NULL;
    gs_status st = hbm_create(&hp, cfg, err, sizeof err);
    if (st != GS_OK) fail_msg("hbm_create: %s", err);
    const size_t n = hbm_size(hp), nc = n / 5;
    double *X = calloc(n, sizeof *X), *Xe = calloc(n, sizeof *Xe);
    assert_non_null(X);
    assert_non_null(Xe);
    hbm_solve_info info;
    st = hbm_solve(hp, X, &info, err, sizeof err);
    if (st != GS_OK) fail_msg("hbm_solve: %s", err);

    linear_system L;
    build_linear(&cfg->model, &L);
    /* static part K q_s = f0 */
    double as[5], bs[5];
    linear_response(&L, 0.0, NULL, L.f0, as, bs);
    const double w = hbm_base_omega(hp);
    const int km = (int)lround(L.omega_m / w), kO = (int)lround(L.Omega / w);
    double am[5], bm[5], aO[5], bO[5];
    linear_response(&L, L.omega_m, L.Fm_sin, L.Fm_cos, am, bm);
    linear_response(&L, L.Omega, L.FO_sin, NULL, aO, bO);
    for (int i = 0; i < 5; i++) {
        Xe[i * nc] = as[i];
        Xe[i * nc + 2 * (size_t)km - 1] += am[i];
        Xe[i * nc + 2 * (size_t)km] += bm[i];
        if (cfg->model.torque_fluct != 0) {
            Xe[i * nc + 2 * (size_t)kO - 1] += aO[i];
            Xe[i * nc + 2 * (size_t)kO] += bO[i];
        }
    }
    double emax = 0, xmax = 0;
    for (size_t j = 0; j < n; j++) {
        emax = fmax(emax, fabs(X[j] - Xe[j]));
        xmax = fmax(xmax, fabs(Xe[j]));
    }
    printf("  linear case, H = %d, N = %d: %ld Newton iterations, max |X_hb − X_exact| / max |X| = %.3g\n",
           hbm_harmonics(hp), hbm_samples(hp), info.iters, emax / xmax);
    free(X);
    free(Xe);
    hbm_free(hp);
    return emax / xmax;
}

static void test_linear_mesh(void **state)
{
    (void)state;
    gs_config cfg;
    linear_case(&cfg);
    cfg.hbm.harmonics = 3;
    assert_true(linear_error(&cfg) <= 1e-10);
    /* the same at another speed, with more harmonics than needed (they must come out 0) */
    set(&cfg, "speed_rpm", "1500");
    cfg.hbm.harmonics = 5;
    cfg.hbm.samples = 64;
    assert_true(linear_error(&cfg) <= 1e-10);
    /* linearize = true on the defaults' clearances and stiffness variation is this same
     * linear system (the exact solution does not involve b, b_b or ε_k) */
    config_defaults(&cfg);
    set(&cfg, "torque_fluct", "0");
    cfg.hbm.linearize = 1;
    cfg.hbm.harmonics = 3;
    assert_true(linear_error(&cfg) <= 1e-10);
}

static void test_linear_shaft_base(void **state)
{
    (void)state;
    gs_config cfg;
    linear_case(&cfg);
    set(&cfg, "torque_fluct", "0.2");
    cfg.hbm.base = HBM_BASE_SHAFT;
    cfg.hbm.harmonics = cfg.model.teeth_pinion;
    assert_true(linear_error(&cfg) <= 1e-10);
}

/* axial_force = dynamic: the same linear comparisons with F_a = c_a F_y (MODEL.md §3) */
static void test_linear_dynamic_axial(void **state)
{
    (void)state;
    gs_config cfg;
    linear_case(&cfg);
    set(&cfg, "axial_force", "dynamic");
    cfg.hbm.harmonics = 3;
    assert_true(linear_error(&cfg) <= 1e-10);
    set(&cfg, "torque_fluct", "0.2");
    cfg.hbm.base = HBM_BASE_SHAFT;
    cfg.hbm.harmonics = cfg.model.teeth_pinion;
    assert_true(linear_error(&cfg) <= 1e-10);
}

/* ---- observables of the linear case (MODEL.md §8–9) ---- */

/* Largest relative error of hbm_observe's p2p and mean of all six channels against the
 * exact statistics of tests/linear_exact.h (over `period`, the exact solution's common
 * period); X solved by hbm_solve from rest. */
static double linear_observables_error(const gs_config *cfg, double period)
{
    char err[512];
    hbm_problem *hp = NULL;
    if (hbm_create(&hp, cfg, err, sizeof err) != GS_OK) fail_msg("hbm_create: %s", err);
    double *X = calloc(hbm_size(hp), sizeof *X);
    assert_non_null(X);
    hbm_solve_info info;
    if (hbm_solve(hp, X, &info, err, sizeof err) != GS_OK) fail_msg("hbm_solve: %s", err);
    hbm_observables o;
    hbm_observe(hp, X, &o);
    lx_system L;
    assert_int_equal(lx_build(&L, &cfg->model), 0);
    double e = 0;
    for (int c = 0; c < LX_CH; c++) {
        lx_stat st;
        lx_stats(&L, c, period, &st);
        e = fmax(e, fabs(o.p2p[c] - st.p2p) / st.p2p);
        e = fmax(e, fabs(o.mean[c] - st.mean) / fabs(st.mean));
    }
    free(X);
    hbm_free(hp);
    return e;
}

/* The first `rows` data rows of DIR/frf.csv against the exact solution at each row's
 * parameter (speed_rpm, printed to round trip): the largest relative p2p error over
 * y_p z_p y_g z_g δ_y. */
static double frf_linear_error(const char *dir, const gs_config *base, int *rows)
{
    char path[512], line[8192];
    snprintf(path, sizeof path, "%s/frf.csv", dir);
    FILE *fp = fopen(path, "r");
    if (!fp) fail_msg("no %s", path);
    assert_non_null(fgets(line, sizeof line, fp));
    double e = 0;
    *rows = 0;
    while (fgets(line, sizeof line, fp)) {
        double v[14];
        char *p = line;
        for (int k = 0; k < 14; k++) {
            v[k] = strtod(p, &p);
            if (*p == ',') p++;
        }
        gs_config cfg = *base;
        char speed[64];
        snprintf(speed, sizeof speed, "%.17g", v[0]);
        set(&cfg, "speed_rpm", speed);
        lx_system L;
        assert_int_equal(lx_build(&L, &cfg.model), 0);
        static const int chans[] = {0, 1, 2, 3, 5}; /* frf.csv: <obs>_p2p_um at column 2 + 2·channel */
        for (size_t k = 0; k < sizeof chans / sizeof chans[0]; k++) {
            const int c = chans[k];
            lx_stat st;
            lx_stats(&L, c, 2 * M_PI / L.omega_m, &st);
            e = fmax(e, fabs(v[2 + 2 * c] * 1e-6 - st.p2p) / st.p2p);
        }
        (*rows)++;
    }
    fclose(fp);
    return e;
}

static void run_cli_hbm(const char *dir, const char *const *sets, int n_sets)
{
    char *argv[64];
    int argc = 0;
    argv[argc++] = (char *)"gearsweep";
    argv[argc++] = (char *)"hbm";
    for (int i = 0; i < n_sets; i++) {
        argv[argc++] = (char *)"--set";
        argv[argc++] = (char *)sets[i];
    }
    argv[argc++] = (char *)"--force";
    argv[argc++] = (char *)"-o";
    argv[argc++] = (char *)dir;
    argv[argc] = NULL;
    assert_int_equal(cli_hbm(argc, argv), 0);
}

/* MODEL.md §9: the HB coefficients are exact, so the reported p2p and means must be the
 * exact ones — extrema taken on the series itself, the CSV printed to round trip, each
 * continuation point converged to rounding. */
static void test_linear_observables(void **state)
{
    (void)state;
    gs_config cfg;
    linear_case(&cfg);
    cfg.hbm.harmonics = 3;
    double e = 0;
    static const char *const speeds[] = {"400", "1517", "3000", "4000"};
    for (size_t i = 0; i < sizeof speeds / sizeof speeds[0]; i++) {
        set(&cfg, "speed_rpm", speeds[i]);
        const double ei = linear_observables_error(&cfg, 2 * M_PI / (cfg.model.teeth_pinion * cfg.model.speed));
        printf("  linear case, H = 3, %s r/min: p2p and means within %.3g of the exact ones\n", speeds[i], ei);
        e = fmax(e, ei);
    }
    assert_true(e <= 1e-12);
    /* two lines (shaft and mesh): several extrema a period */
    linear_case(&cfg);
    set(&cfg, "torque_fluct", "0.2");
    cfg.hbm.base = HBM_BASE_SHAFT;
    cfg.hbm.harmonics = cfg.model.teeth_pinion;
    e = linear_observables_error(&cfg, 2 * M_PI / cfg.model.speed);
    printf("  linear case, shaft base, tau = 0.2: within %.3g\n", e);
    assert_true(e <= 1e-12);

    /* frf.csv of `gearsweep hbm`: a single point and a continuation */
    char dir[] = "/tmp/test_hbm_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char out[600];
    snprintf(out, sizeof out, "%s/frf", dir);
    linear_case(&cfg);
    static const char *const one[] = {"backlash_um=0", "bearing_clearance_um=0", "mesh_k_var=0", "torque_fluct=0",
                                      "harmonics=3", "speed_rpm=3000"};
    static const char *const curve[] = {"backlash_um=0", "bearing_clearance_um=0", "mesh_k_var=0", "torque_fluct=0",
                                        "harmonics=3", "from=400", "to=4000"};
    int rows = 0;
    run_cli_hbm(out, one, 6);
    e = frf_linear_error(out, &cfg, &rows);
    printf("  frf.csv, 3000 r/min: p2p within %.3g of the exact ones\n", e);
    assert_int_equal(rows, 1);
    assert_true(e <= 1e-12);
    run_cli_hbm(out, curve, 7);
    e = frf_linear_error(out, &cfg, &rows);
    printf("  frf.csv, continuation 400-4000 r/min (%d points): p2p within %.3g of the exact ones\n", rows, e);
    assert_true(rows > 10);
    assert_true(e <= 1e-12);
    char cmd[700];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    assert_int_equal(system(cmd), 0);
}

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Linear case: the monodromy of a constant system is e^{AT}, so the multipliers' moduli
 * are e^{Re λ_i T} with λ_i the eigenvalues of A = [0 I; −M⁻¹K −M⁻¹C] (built here). */
static void test_floquet_linear(void **state)
{
    (void)state;
    gs_config cfg;
    hbm_problem *hp;
    double *X;
    solve_linear_case(&cfg, &hp, &X);
    char err[512];
    double mr[10], mi[10], mmax;
    assert_int_equal(hbm_floquet(hp, X, 0, mr, mi, &mmax, err, sizeof err), GS_OK);
    linear_system L;
    build_linear(&cfg.model, &L);
    double a[100], wr[10], wi[10], work[400], dummy[1];
    memset(a, 0, sizeof a);
    for (int i = 0; i < 5; i++) {
        a[(5 + i) * 10 + i] = 1.0; /* column-major: a[col·10 + row], row i, col 5+i */
        for (int j = 0; j < 5; j++) {
            a[j * 10 + 5 + i] = -L.K[i][j] / L.M[i][i];
            a[(5 + j) * 10 + 5 + i] = -L.C[i][j] / L.M[i][i];
        }
    }
    const int n10 = 10, one = 1, lwork = 400;
    int inf = 0;
    dgeev_("N", "N", &n10, a, &n10, wr, wi, dummy, &one, dummy, &one, work, &lwork, &inf);
    assert_int_equal(inf, 0);
    const double T = 2 * M_PI / hbm_base_omega(hp);
    double got[10], want[10];
    for (int i = 0; i < 10; i++) {
        got[i] = hypot(mr[i], mi[i]);
        want[i] = exp(wr[i] * T);
    }
    qsort(got, 10, sizeof *got, cmp_double);
    qsort(want, 10, sizeof *want, cmp_double);
    /* RK4's error grows on the fast, heavily damped modes: judge all against the largest;
     * the default 200 steps per mesh period, then 1600 (fourth order: 4096 times smaller) */
    for (int i = 0; i < 10; i++)
        assert_close(got[i], want[i], 1e-6, 1e-5 * want[9], "|Floquet multiplier| vs e^{Re λ T}");
    printf("  linear case: max |multiplier| %.10f, exact %.10f\n", mmax, want[9]);
    assert_close(mmax, want[9], 1e-6, 0, "max |multiplier|");
    assert_int_equal(hbm_floquet(hp, X, 1600, mr, mi, &mmax, err, sizeof err), GS_OK);
    for (int i = 0; i < 10; i++) got[i] = hypot(mr[i], mi[i]);
    qsort(got, 10, sizeof *got, cmp_double);
    for (int i = 0; i < 10; i++)
        assert_close(got[i], want[i], 1e-9, 1e-9 * want[9], "|Floquet multiplier| (1600 steps) vs e^{Re λ T}");
    free(X);
    hbm_free(hp);
}

/* hbm_orbit of the linear case satisfies the equations of motion pointwise: its q̈ equals
 * model_rhs's acceleration at its (t, q, q̇), and its δ_y is model_mesh_deflection's. */
static void test_orbit_linear(void **state)
{
    (void)state;
    gs_config cfg;
    hbm_problem *hp;
    double *X;
    solve_linear_case(&cfg, &hp, &X);
    enum { ROWS = 50 };
    double o[ROWS * HBM_ORBIT_COLS];
    hbm_orbit(hp, X, ROWS, o);
    double dmax = 0, amax = 0;
    for (int r = 0; r < ROWS; r++) {
        const double *row = o + r * HBM_ORBIT_COLS;
        double s[MODEL_NSTATE], ds[MODEL_NSTATE], dy;
        memcpy(s, row + 1, MODEL_NSTATE * sizeof *s);
        model_rhs(hbm_model(hp), row[0], s, ds);
        for (int i = 0; i < 5; i++) {
            dmax = fmax(dmax, fabs(row[11 + i] - ds[5 + i]));
            amax = fmax(amax, fabs(ds[5 + i]));
        }
        model_mesh_deflection(hbm_model(hp), row[0], s, &dy, NULL);
        assert_close(row[16], dy, 1e-14, 1e-20, "orbit delta_y");
    }
    printf("  linear orbit: max |q'' - a(t, q, q')| / max |a| = %.3g\n", dmax / amax);
    assert_true(dmax <= 1e-10 * amax);
    free(X);
    hbm_free(hp);
}

/* A deterministic pseudo-random sequence in [−1, 1]. */
static double lcg(unsigned long *s)
{
    *s = *s * 6364136223846793005UL + 1442695040888963407UL;
    return (double)(*s >> 11) / (double)(1UL << 52) - 1.0;
}

static void test_jacobian_vs_fd(void **state)
{
    (void)state;
    gs_config cfg;
    config_defaults(&cfg);
    set(&cfg, "torque_fluct", "0");      /* keep the defaults' clearances and stiffness variation */
    cfg.hbm.harmonics = 4;
    cfg.hbm.samples = 64;
    char err[512];
    hbm_problem *hp = NULL;
    assert_int_equal(hbm_create(&hp, &cfg, err, sizeof err), GS_OK);
    const size_t n = hbm_size(hp);
    double *X = malloc(n * sizeof *X), *Ja = malloc(n * n * sizeof *Ja), *Jf = malloc(n * n * sizeof *Jf);
    assert_non_null(X);
    assert_non_null(Ja);
    assert_non_null(Jf);
    unsigned long seed = 12345;
    /* coefficients of ~10 μm: the samples fall both inside and outside every clearance */
    for (size_t j = 0; j < n; j++) X[j] = 10e-6 * lcg(&seed);
    hbm_jacobian(hp, X, Ja);
    hbm_jacobian_fd(hp, X, Jf);
    double dmax = 0, jmax = 0;
    for (size_t j = 0; j < n * n; j++) {
        dmax = fmax(dmax, fabs(Ja[j] - Jf[j]));
        jmax = fmax(jmax, fabs(Jf[j]));
    }
    printf("  Jacobian %zu×%zu: max |analytic − FD| / max |J| = %.3g\n", n, n, dmax / jmax);
    assert_true(dmax <= 1e-7 * jmax);
    /* axial_force = dynamic (MODEL.md §11): the axial rows gain c_a times F_y's terms; the
     * same comparison, and the axial-row entries the dynamic force adds must be there */
    {
        gs_config dc = cfg;
        set(&dc, "axial_force", "dynamic");
        hbm_problem *hd = NULL;
        assert_int_equal(hbm_create(&hd, &dc, err, sizeof err), GS_OK);
        double *Jd = malloc(n * n * sizeof *Jd);
        assert_non_null(Jd);
        hbm_jacobian(hd, X, Jd);
        hbm_jacobian_fd(hd, X, Jf);
        double ddmax = 0, djmax = 0, added = 0;
        for (size_t j = 0; j < n * n; j++) {
            ddmax = fmax(ddmax, fabs(Jd[j] - Jf[j]));
            djmax = fmax(djmax, fabs(Jf[j]));
            added = fmax(added, fabs(Jd[j] - Ja[j]));
        }
        printf("  Jacobian, axial_force = dynamic: max |analytic − FD| / max |J| = %.3g; largest entry the dynamic F_a "
               "adds %.3g of max |J|\n", ddmax / djmax, added / djmax);
        assert_true(ddmax <= 1e-7 * djmax);
        assert_true(added >= 1e-4 * djmax);
        /* the added entries lie in the axial rows, in the transverse columns only */
        const size_t nc = n / 5;
        for (size_t col = 0; col < n; col++)
            for (size_t row = 0; row < n; row++) {
                const size_t ir = row / nc, ic = col / nc;
                const int axial_row = ir == Q_ZP || ir == Q_ZG, transverse_col = ic != Q_ZP && ic != Q_ZG;
                if (!(axial_row && transverse_col)) assert_true(Jd[col * n + row] == Ja[col * n + row]);
            }
        free(Jd);
        hbm_free(hd);
    }
    /* the dead zones matter here: the closed-clearance Jacobian must differ */
    gs_config lin = cfg;
    lin.hbm.linearize = 1;
    hbm_problem *hl = NULL;
    assert_int_equal(hbm_create(&hl, &lin, err, sizeof err), GS_OK);
    hbm_jacobian(hl, X, Jf);
    dmax = 0;
    for (size_t j = 0; j < n * n; j++) dmax = fmax(dmax, fabs(Ja[j] - Jf[j]));
    assert_true(dmax > 1e-3 * jmax);
    hbm_free(hl);

    /* Newton with the finite-difference fallback lands on the same solution */
    gs_config fc = cfg;
    set(&fc, "bearing_clearance_um", "0");
    set(&fc, "speed_rpm", "800");
    fc.hbm.harmonics = 8;
    fc.hbm.samples = 128;
    double *Xs[2] = {NULL, NULL};
    long iters[2];
    for (int mode = 0; mode < 2; mode++) {
        fc.hbm.jacobian = mode ? HBM_JAC_FD : HBM_JAC_ANALYTIC;
        hbm_problem *hf = NULL;
        assert_int_equal(hbm_create(&hf, &fc, err, sizeof err), GS_OK);
        Xs[mode] = calloc(hbm_size(hf), sizeof(double));
        assert_non_null(Xs[mode]);
        assert_int_equal(hbm_guess(hf, Xs[mode], err, sizeof err), GS_OK);
        hbm_solve_info info;
        if (hbm_solve(hf, Xs[mode], &info, err, sizeof err) != GS_OK) fail_msg("jacobian mode %d: %s", mode, err);
        iters[mode] = info.iters;
        hbm_free(hf);
    }
    double xd = 0, xm = 0;
    for (size_t j = 0; j < 5 * 17; j++) {
        xd = fmax(xd, fabs(Xs[0][j] - Xs[1][j]));
        xm = fmax(xm, fabs(Xs[0][j]));
    }
    printf("  Newton at 800 r/min, H = 8: analytic %ld, fd %ld iterations, solutions differ by %.3g relative\n", iters[0],
           iters[1], xd / xm);
    assert_true(xd <= 1e-9 * xm);
    free(Xs[0]);
    free(Xs[1]);
    free(X);
    free(Ja);
    free(Jf);
    hbm_free(hp);
}

/* ---- nonlinear periodic cases against the integrator ---- */

typedef struct {
    double p2p_yp, p2p_dy;
    int period;
} reference;

static reference integrate_reference(const gs_config *base)
{
    gs_config cfg = *base;
    cfg.run.rtol = 1e-10;
    set(&cfg, "atol_um", "1e-8");
    cfg.run.transient_periods = 1500;  /* mesh periods (τ = 0): the slowest mode has decayed ~e^-30 */
    cfg.run.record_periods = 20;
    char err[512];
    integ_workspace *ws = NULL;
    assert_int_equal(integ_workspace_create(&ws, err, sizeof err), GS_OK);
    job_output out;
    const job_options jopt = {.samples_per_period = 0, .poincare_period = 0};
    gs_status st = job_run(ws, &cfg, NULL, &jopt, &out);
    if (st != GS_OK) fail_msg("job_run: %s", out.message);
    reference r = {.p2p_yp = out.obs.stat[OBS_YP].p2p, .p2p_dy = out.obs.stat[OBS_DELTA_Y].p2p, .period = out.period};
    job_output_free(&out);
    integ_workspace_free(ws);
    return r;
}

static void convergence_case(const char *rpm)
{
    gs_config cfg;
    closed_bearings_case(&cfg);
    set(&cfg, "speed_rpm", rpm);
    const reference ref = integrate_reference(&cfg);
    printf("  n = %s r/min: integration (rtol 1e-10, 1500 + 20 mesh periods) p2p y_p = %.6f um, delta_y = %.6f um\n",
           rpm, ref.p2p_yp * 1e6, ref.p2p_dy * 1e6);
    printf("  %4s %5s %5s %12s %12s %10s %10s\n", "H", "N", "iters", "y_p p2p um", "dy p2p um", "err y_p", "err dy");
    static const int Hs[] = {1, 2, 4, 8, 16, 32, 64};
    const int nH = (int)(sizeof Hs / sizeof Hs[0]);
    double *prev = NULL;
    int prevH = 0, n_conv = 0, last_failed = -1;
    double err_first = NAN, err_last = NAN;
    for (int h = 0; h < nH; h++) {
        cfg.hbm.harmonics = Hs[h];
        cfg.hbm.samples = 16 * Hs[h] < 64 ? 64 : 16 * Hs[h];
        char err[512];
        hbm_problem *hp = NULL;
        assert_int_equal(hbm_create(&hp, &cfg, err, sizeof err), GS_OK);
        const size_t n = hbm_size(hp), nc = n / 5;
        double *X = calloc(n, sizeof *X);
        assert_non_null(X);
        /* start from the previous H's solution (its higher harmonics zero), else from the
         * linear solution shifted into contact */
        if (prev)
            for (int i = 0; i < 5; i++)
                memcpy(X + (size_t)i * nc, prev + (size_t)i * (2 * (size_t)prevH + 1), (2 * (size_t)prevH + 1) * sizeof *X);
        else
            assert_int_equal(hbm_guess(hp, X, err, sizeof err), GS_OK);
        hbm_solve_info info;
        gs_status st = hbm_solve(hp, X, &info, err, sizeof err);
        if (st != GS_OK) {
            /* with impacts a few harmonics may admit no balanced solution at all */
            printf("  %4d %5d %5ld   no convergence (residual %.3g)\n", Hs[h], hbm_samples(hp), info.iters, info.residual);
            last_failed = h;
            free(X);
            hbm_free(hp);
            continue;
        }
        hbm_observables o;
        hbm_observe(hp, X, &o);
        const double eyp = fabs(o.p2p[0] - ref.p2p_yp) / ref.p2p_yp;
        const double edy = fabs(o.p2p[5] - ref.p2p_dy) / ref.p2p_dy;
        printf("  %4d %5d %5ld %12.6f %12.6f %10.2e %10.2e\n", Hs[h], hbm_samples(hp), info.iters, o.p2p[0] * 1e6,
               o.p2p[5] * 1e6, eyp, edy);
        const double e = fmax(eyp, edy);
        if (h == nH - 1) {
            /* the integrator settled onto this orbit, so it must be stable */
            double mr[10], mi[10], mmax;
            assert_int_equal(hbm_floquet(hp, X, 0, mr, mi, &mmax, err, sizeof err), GS_OK);
            printf("  H = %d: max |Floquet multiplier| = %.6f\n", Hs[h], mmax);
            assert_true(mmax < 1.0);
        }
        if (n_conv++ == 0) err_first = e;
        err_last = e;
        free(prev);
        prev = X;
        prevH = Hs[h];
        hbm_free(hp);
    }
    free(prev);
    /* every H from the first converged one on must converge, the error must fall, and the
     * largest H must agree with the integration to 1e-3 */
    assert_true(last_failed < nH - n_conv);
    assert_true(n_conv >= 3);
    assert_true(err_last < err_first);
    assert_true(err_last <= 1e-3);
}

static void test_nonlinear_800(void **state)
{
    (void)state;
    convergence_case("800");
}

static void test_nonlinear_1400(void **state)
{
    (void)state;
    convergence_case("1400");
}

/* ---- period doubling (b_b = 0, τ = 0, 2600 r/min) ---- */

typedef struct {
    double *X;
    size_t n;
    double lambda;
} last_point;

static int keep_last(void *ctx, const hbm_problem *hp, double lambda, const double *X, const hbm_solve_info *info)
{
    (void)hp;
    (void)info;
    last_point *lp = ctx;
    memcpy(lp->X, X, lp->n * sizeof *X);
    lp->lambda = lambda;
    return 0;
}

/* The period-1 orbit is unstable through a real multiplier below −1, and the
 * subharmonic = 2 balance, started from the integrator's own orbit, converges to a
 * period-2 solution whose p2p equals the integration's. */
static void test_period_doubling(void **state)
{
    (void)state;
    gs_config cfg;
    closed_bearings_case(&cfg);
    set(&cfg, "speed_rpm", "2600");
    char err[512];

    /* period 1: H = 16 continued in speed from 2200 r/min (a cold Newton start at 2600
     * stalls at the onset of back-side contact), then H = 32 from that */
    cfg.hbm.harmonics = 16;
    set(&cfg, "speed_rpm", "2200");
    cfg.hbm.from = 2200;
    cfg.hbm.to = 2600;
    hbm_problem *hp = NULL;
    assert_int_equal(hbm_create(&hp, &cfg, err, sizeof err), GS_OK);
    last_point lp = {.X = calloc(hbm_size(hp), sizeof(double)), .n = hbm_size(hp)};
    assert_non_null(lp.X);
    long np = 0;
    double fp = 0, fr = 0;
    if (hbm_continue(hp, keep_last, &lp, &np, &fp, &fr, err, sizeof err) != GS_OK || isfinite(fp))
        fail_msg("continuation to 2600 r/min: %s", err);
    assert_true(lp.lambda == 2600);
    double *X16 = lp.X;
    hbm_free(hp);
    set(&cfg, "speed_rpm", "2600");
    cfg.hbm.from = cfg.hbm.to = NAN;
    hbm_solve_info info;
    cfg.hbm.harmonics = 32;
    assert_int_equal(hbm_create(&hp, &cfg, err, sizeof err), GS_OK);
    double *X = calloc(hbm_size(hp), sizeof *X);
    assert_non_null(X);
    for (int i = 0; i < 5; i++) memcpy(X + i * 65, X16 + i * 33, 33 * sizeof *X);
    free(X16);
    if (hbm_solve(hp, X, &info, err, sizeof err) != GS_OK) fail_msg("period 1, H = 32: %s", err);
    double mr[10], mi[10], mmax;
    assert_int_equal(hbm_floquet(hp, X, 0, mr, mi, &mmax, err, sizeof err), GS_OK);
    /* the RK4 steps end on the orbit's contact switches, so the impacting orbit's
     * multipliers converge at the method's order: the default steps agree with 16 times more */
    double mr2[10], mi2[10], mmax2;
    assert_int_equal(hbm_floquet(hp, X, 3200, mr2, mi2, &mmax2, err, sizeof err), GS_OK);
    printf("  2600 r/min period 1: max |mu| %.8f (200 steps per mesh period), %.8f (3200)\n", mmax, mmax2);
    assert_close(mmax, mmax2, 1e-5, 0, "max |mu| vs 16 times more steps");
    double most_negative = 0;
    for (int i = 0; i < 10; i++)
        if (fabs(mi[i]) < 1e-9 && mr[i] < most_negative) most_negative = mr[i];
    hbm_observables o1;
    hbm_observe(hp, X, &o1);
    printf("  2600 r/min period 1 (H = 32): y_p p2p %.5f um, max |mu| %.4f, most negative real mu %.4f\n",
           o1.p2p[0] * 1e6, mmax, most_negative);
    assert_true(most_negative < -1.0);
    free(X);
    hbm_free(hp);

    /* the integrator's orbit over two mesh periods */
    gs_config ic = cfg;
    ic.run.rtol = 1e-10;
    set(&ic, "atol_um", "1e-8");
    ic.run.transient_periods = 3000;
    ic.run.record_periods = 40;
    integ_workspace *ws = NULL;
    assert_int_equal(integ_workspace_create(&ws, err, sizeof err), GS_OK);
    job_output out;
    const job_options jopt = {.samples_per_period = 64};
    if (job_run(ws, &ic, NULL, &jopt, &out) != GS_OK) fail_msg("job_run: %s", out.message);
    const double p2p_yp = out.obs.stat[OBS_YP].p2p, p2p_dy = out.obs.stat[OBS_DELTA_Y].p2p;

    cfg.hbm.subharmonic = 2;
    cfg.hbm.harmonics = 64;
    cfg.hbm.samples = 1024;
    assert_int_equal(hbm_create(&hp, &cfg, err, sizeof err), GS_OK);
    const size_t n = hbm_size(hp), nc = n / 5;
    X = calloc(n, sizeof *X);
    assert_non_null(X);
    const size_t ns = 128; /* two mesh periods of samples */
    assert_true(out.observer.n_samples >= ns);
    const double w = hbm_base_omega(hp);
    for (size_t j = 0; j < ns; j++) {
        const double *row = out.observer.samples + j * OBS_TS_COLS;
        const double t = row[0];
        for (int i = 0; i < 5; i++) {
            double *c = X + (size_t)i * nc;
            c[0] += row[1 + i] / (double)ns;
            for (int k = 1; k <= hbm_harmonics(hp) && k < 64; k++) {
                c[2 * k - 1] += 2.0 * row[1 + i] * cos(k * w * t) / (double)ns;
                c[2 * k] += 2.0 * row[1 + i] * sin(k * w * t) / (double)ns;
            }
        }
    }
    job_output_free(&out);
    integ_workspace_free(ws);
    if (hbm_solve(hp, X, &info, err, sizeof err) != GS_OK) fail_msg("period 2: %s", err);
    hbm_observables o2;
    hbm_observe(hp, X, &o2);
    /* a genuine period-2 orbit: its odd harmonics of ω_m/2 are not zero */
    double odd = 0;
    for (int k = 1; k <= hbm_harmonics(hp); k += 2) odd = fmax(odd, hypot(X[Q_YP * nc + 2 * (size_t)k - 1], X[Q_YP * nc + 2 * (size_t)k]));
    assert_int_equal(hbm_floquet(hp, X, 0, mr, mi, &mmax, err, sizeof err), GS_OK);
    printf("  2600 r/min period 2 (H = 64 of w_m/2): y_p p2p %.5f um (integration %.5f), delta_y p2p %.5f um (%.5f), "
           "largest odd harmonic of y_p %.3g um, max |mu| %.4f\n",
           o2.p2p[0] * 1e6, p2p_yp * 1e6, o2.p2p[5] * 1e6, p2p_dy * 1e6, odd * 1e6, mmax);
    assert_true(odd > 1e-3 * o2.p2p[0]);
    assert_close(o2.p2p[0], p2p_yp, 1e-3, 0, "period-2 p2p y_p vs integration");
    assert_close(o2.p2p[5], p2p_dy, 1e-3, 0, "period-2 p2p delta_y vs integration");
    assert_true(mmax < 1.0);
    free(X);
    hbm_free(hp);
}

/* hbm_locate brackets the period doubling of the period-1 branch near 2355 r/min: just
 * below the located speed the orbit is stable, just above it is not. */
static double solve_at(const gs_config *base, double rpm, double *X, size_t n, int *stable)
{
    gs_config cfg = *base;
    char err[512], v[64];
    snprintf(v, sizeof v, "%.17g", rpm);
    set(&cfg, "speed_rpm", v);
    hbm_problem *hp = NULL;
    assert_int_equal(hbm_create(&hp, &cfg, err, sizeof err), GS_OK);
    assert_int_equal(hbm_size(hp), n);
    hbm_solve_info info;
    if (hbm_solve(hp, X, &info, err, sizeof err) != GS_OK) fail_msg("%g r/min: %s", rpm, err);
    double mr[10], mi[10], m;
    assert_int_equal(hbm_floquet(hp, X, 0, mr, mi, &m, err, sizeof err), GS_OK);
    *stable = m < 1.0;
    hbm_free(hp);
    return m;
}

static void test_locate_period_doubling(void **state)
{
    (void)state;
    gs_config cfg;
    closed_bearings_case(&cfg);
    set(&cfg, "speed_rpm", "2340");
    cfg.hbm.harmonics = 16;
    char err[512];
    hbm_problem *hp = NULL;
    assert_int_equal(hbm_create(&hp, &cfg, err, sizeof err), GS_OK);
    const size_t n = hbm_size(hp);
    double *Xa = calloc(n, sizeof *Xa), *Xb = calloc(n, sizeof *Xb), *Xt = calloc(n, sizeof *Xt);
    assert_non_null(Xa);
    assert_non_null(Xb);
    assert_non_null(Xt);
    hbm_solve_info info;
    if (hbm_solve_cold(hp, Xa, &info, err, sizeof err) != GS_OK) fail_msg("2340 r/min: %s", err);
    memcpy(Xb, Xa, n * sizeof *Xb);
    int sa, sb;
    solve_at(&cfg, 2340, Xa, n, &sa);
    solve_at(&cfg, 2370, Xb, n, &sb);
    assert_true(sa && !sb);
    double at = NAN;
    assert_int_equal(hbm_locate(hp, Xa, 2340, Xb, 2370, 12, &at, err, sizeof err), GS_OK);
    assert_true(hbm_get_param(hp) == 2340); /* restored */
    int s_lo, s_hi;
    memcpy(Xt, Xa, n * sizeof *Xt);
    const double m_lo = solve_at(&cfg, at - 0.05, Xt, n, &s_lo);
    memcpy(Xt, Xb, n * sizeof *Xt);
    const double m_hi = solve_at(&cfg, at + 0.05, Xt, n, &s_hi);
    printf("  period doubling located at %.3f r/min: max |mu| %.4f at -0.05, %.4f at +0.05\n", at, m_lo, m_hi);
    assert_true(s_lo && !s_hi);
    free(Xa);
    free(Xb);
    free(Xt);
    hbm_free(hp);
}

/* ---- continuation ---- */

typedef struct {
    long n;
    double lambda[4096];
    double p2p_yp[4096];
    double max_residual;
} curve;

static int collect(void *ctx, const hbm_problem *hp, double lambda, const double *X, const hbm_solve_info *info)
{
    curve *c = ctx;
    if (c->n >= 4096) return 1;
    hbm_observables o;
    hbm_observe(hp, X, &o);
    c->lambda[c->n] = lambda;
    c->p2p_yp[c->n] = o.p2p[0];
    c->max_residual = fmax(c->max_residual, info->residual);
    c->n++;
    return 0;
}

/* p2p of y_p by Newton at fixed speed (from the linear guess) at `rpm`. */
static double fixed_point_p2p(const gs_config *base, double rpm)
{
    gs_config cfg = *base;
    char err[512], v[64];
    snprintf(v, sizeof v, "%.17g", rpm);
    set(&cfg, "speed_rpm", v);
    cfg.hbm.from = cfg.hbm.to = NAN;
    hbm_problem *hp = NULL;
    assert_int_equal(hbm_create(&hp, &cfg, err, sizeof err), GS_OK);
    double *X = calloc(hbm_size(hp), sizeof *X);
    assert_non_null(X);
    assert_int_equal(hbm_guess(hp, X, err, sizeof err), GS_OK);
    hbm_solve_info info;
    if (hbm_solve(hp, X, &info, err, sizeof err) != GS_OK) fail_msg("fixed point at %g r/min: %s", rpm, err);
    hbm_observables o;
    hbm_observe(hp, X, &o);
    free(X);
    hbm_free(hp);
    return o.p2p[0];
}

/* Arc-length continuation over the 1500 r/min resonance (b_b = 0, τ = 0): reaches `to`
 * exactly, every point is a solution (the points picked at random along the curve equal
 * Newton at that fixed speed), and the peak lies inside the range. */
static void test_continuation_speed(void **state)
{
    (void)state;
    gs_config cfg;
    closed_bearings_case(&cfg);
    cfg.hbm.harmonics = 16;
    cfg.hbm.from = 1300;
    cfg.hbm.to = 1700;
    char err[512];
    hbm_problem *hp = NULL;
    assert_int_equal(hbm_create(&hp, &cfg, err, sizeof err), GS_OK);
    static curve c;
    memset(&c, 0, sizeof c);
    long np = 0;
    double fp = 0, fr = 0;
    gs_status st = hbm_continue(hp, collect, &c, &np, &fp, &fr, err, sizeof err);
    if (st != GS_OK || isfinite(fp)) fail_msg("continuation: %s", err);
    hbm_free(hp);
    printf("  continuation 1300 to 1700 r/min: %ld points, largest residual %.3g\n", c.n, c.max_residual);
    assert_int_equal(np, c.n);
    assert_true(c.n >= 5);
    assert_true(c.lambda[0] == 1300 && c.lambda[c.n - 1] == 1700);
    long peak = 0;
    for (long i = 0; i < c.n; i++) {
        if (i > 0) assert_true(c.lambda[i] > c.lambda[i - 1]); /* no fold on this curve */
        if (c.p2p_yp[i] > c.p2p_yp[peak]) peak = i;
    }
    assert_true(peak > 0 && peak < c.n - 1);
    const long pick[3] = {1, c.n / 2, c.n - 1};
    for (int k = 0; k < 3; k++) {
        const double p = fixed_point_p2p(&cfg, c.lambda[pick[k]]);
        assert_close(c.p2p_yp[pick[k]], p, 1e-8, 0, "p2p y_p on the curve vs Newton at fixed speed");
    }
}

/* The integrator's up-sweep of cfg (each job from the previous one's final state) over a
 * few speeds below and above 1222 r/min: the two speeds between which y_p's p2p more than
 * doubles (NaN: no such jump) — where the lower branch ends. */
static void up_sweep_jump(const gs_config *cfg, double *jump_lo, double *jump_hi)
{
    gs_config ic = *cfg;
    ic.run.rtol = 1e-9;
    set(&ic, "atol_um", "1e-8");
    ic.run.transient_periods = 1500;
    ic.run.record_periods = 20;
    char err[512];
    integ_workspace *ws = NULL;
    assert_int_equal(integ_workspace_create(&ws, err, sizeof err), GS_OK);
    static const double speeds[] = {1200, 1210, 1215, 1219, 1221, 1222, 1222.5, 1223, 1224};
    double s_prev[MODEL_NSTATE], p2p_prev = NAN;
    *jump_lo = *jump_hi = NAN;
    for (size_t k = 0; k < sizeof speeds / sizeof speeds[0]; k++) {
        char v[32];
        snprintf(v, sizeof v, "%g", speeds[k]);
        set(&ic, "speed_rpm", v);
        job_output out;
        const job_options jopt = {0};
        if (job_run(ws, &ic, k ? s_prev : NULL, &jopt, &out) != GS_OK) fail_msg("job_run: %s", out.message);
        memcpy(s_prev, out.s_final, sizeof s_prev);
        const double p2p = out.obs.stat[OBS_YP].p2p;
        job_output_free(&out);
        if (k > 0 && isnan(*jump_hi) && p2p > 2 * p2p_prev) *jump_lo = speeds[k - 1], *jump_hi = speeds[k];
        p2p_prev = p2p;
    }
    integ_workspace_free(ws);
}

/* The rows of f where the parameter turns back by more than `reversal` (at most max of
 * them, into at); their count. */
static int turning_points(const frf_table *f, double reversal, long *at, int max)
{
    int turns = 0;
    const double l0 = frf_param(f, 0);
    double ext = l0;
    long iext = 0;
    int dirn = 0;
    for (size_t k = 1; k < f->rows; k++) {
        const double l = frf_param(f, k);
        if (dirn == 0) {
            if (fabs(l - l0) > reversal) dirn = l > l0 ? 1 : -1, ext = l, iext = (long)k;
            continue;
        }
        if (dirn * (l - ext) > 0) {
            ext = l, iext = (long)k;
            continue;
        }
        if (dirn * (ext - l) <= reversal) continue;
        if (turns < max) at[turns] = iext;
        turns++;
        dirn = -dirn, ext = l, iext = (long)k;
    }
    return turns;
}

/* Folds: with light damping (mesh_c and bearing damping × 0.2) and e_r = 5 μm the primary
 * resonance bends over at contact loss; the arc-length continuation must pass both turning
 * points of the resulting S (speed reverses twice), with the stability flipping there and
 * frf.h's table labelling it a fold (a real multiplier through +1) located at the turning
 * point. */
static void test_folds(void **state)
{
    (void)state;
    gs_config cfg;
    closed_bearings_case(&cfg);
    set(&cfg, "mesh_c", "519");
    set(&cfg, "bearing_c_radial", "541");
    set(&cfg, "bearing_c_axial", "392");
    set(&cfg, "te_um", "5");
    cfg.hbm.harmonics = 20;
    cfg.hbm.from = 1000;
    cfg.hbm.to = 2000;
    cfg.hbm.max_points = 200; /* enough to pass both turning points */
    char err[512];
    hbm_problem *hp = NULL;
    assert_int_equal(hbm_create(&hp, &cfg, err, sizeof err), GS_OK);
    frf_table f;
    frf_init(&f, hp);
    long np = 0;
    double fp = 0, fr = 0;
    assert_int_equal(hbm_continue(hp, frf_add_point, &f, &np, &fp, &fr, err, sizeof err), GS_OK);
    frf_locate(hp, &f);
    hbm_free(hp);
    /* turning points of the parameter: reversals by more than 0.5 r/min (near a fold the
     * AFT's sampled contact makes the nearly vertical curve wiggle by less) */
    const double reversal = 0.5;
    long at[8];
    const int turns = turning_points(&f, reversal, at, 8);
    double first_fold = NAN;
    for (int t = 0; t < turns && t < 8; t++) {
        const size_t i = (size_t)at[t];
        /* the fold label sits on the turning point or near it, and is located there */
        long labelled = -1;
        for (long j = at[t] - 3; j <= at[t] + 3; j++)
            if (j >= 0 && j < (long)f.rows && !strcmp(f.bif[j], "fold")) labelled = j;
        printf("  turning point %d at %.3f r/min (max |mu| %.3f, %.3f, %.3f around it), fold label %s, at %.3f\n",
               t + 1, frf_param(&f, i), frf_max_multiplier(&f, i - 1), frf_max_multiplier(&f, i),
               frf_max_multiplier(&f, i + 1), labelled >= 0 ? "yes" : "no", labelled >= 0 ? f.bif_at[labelled] : NAN);
        assert_true(labelled >= 0);
        assert_close(f.bif_at[labelled], frf_param(&f, i), 0, reversal, "fold's bifurcation_at vs the turning point");
        if (t == 0) first_fold = frf_param(&f, i);
    }
    assert_int_equal(turns, 2);
    frf_free(&f);

    /* the integrator's up-sweep must jump off the lower branch at the first fold */
    double jump_lo, jump_hi;
    up_sweep_jump(&cfg, &jump_lo, &jump_hi);
    printf("  integrator up-sweep jumps between %g and %g r/min; HB fold at %.3f r/min\n", jump_lo, jump_hi, first_fold);
    assert_true(isfinite(jump_lo));
    assert_true(first_fold >= jump_lo && first_fold <= jump_hi);
}

/* Largest |analytic − FD| over one row of the column-major Jacobians, relative to the
 * row's largest FD entry. */
static double row_mismatch(const double *Ja, const double *Jf, size_t n, size_t row)
{
    double d = 0, m = 0;
    for (size_t j = 0; j < n; j++) {
        d = fmax(d, fabs(Ja[j * n + row] - Jf[j * n + row]));
        m = fmax(m, fabs(Jf[j * n + row]));
    }
    return m > 0 ? d / m : d;
}

/* MODEL.md §6 at the defaults' clearances (b_b = 20 μm; τ = 0): the axial pair floats.
 * The balance is regular with the axial centre condition (mean of z_p + z_g zero), and the
 * solution is the one a start from rest settles on: same axial means, same p2p; the
 * common axial shift's multiplier is 1 and is not what decides stability.  H = 64: the
 * axial mesh deflection, driven by e_z (MODEL.md §5), crosses its dead zone ±h_z every mesh
 * period (inside it 8 % of the time here), and the series of those kinks converges slowly:
 * z_p's mean is 2.3e-5 from the integration's at H = 16, 1.4e-5 at H = 32, 6e-7 at H = 64. */
static void test_default_clearances(void **state)
{
    (void)state;
    gs_config cfg;
    config_defaults(&cfg);
    set(&cfg, "torque_fluct", "0");
    set(&cfg, "speed_rpm", "600");
    cfg.hbm.harmonics = 64;
    char err[512];
    hbm_problem *hp = NULL;
    assert_int_equal(hbm_create(&hp, &cfg, err, sizeof err), GS_OK);
    const size_t n = hbm_size(hp), nc = n / 5;
    double *X = calloc(n, sizeof *X);
    assert_non_null(X);
    hbm_solve_info info;
    if (hbm_solve_cold(hp, X, &info, err, sizeof err) != GS_OK) fail_msg("default clearances, 600 r/min: %s", err);
    const double zp0 = X[1 * nc], zg0 = X[3 * nc];
    printf("  b_b = 20 um, 600 r/min, H = %d: %ld Newton iterations; axial means %.10f, %.10f um\n", cfg.hbm.harmonics,
           info.iters, zp0 * 1e6, zg0 * 1e6);
    assert_true(fabs(zp0 + zg0) <= 1e-12 * fabs(zp0));

    /* the integrator from rest at q = 0 */
    gs_config ic = cfg;
    ic.run.rtol = 1e-10;
    set(&ic, "atol_um", "1e-8");
    ic.run.transient_periods = 3000;
    ic.run.record_periods = 20;
    integ_workspace *ws = NULL;
    assert_int_equal(integ_workspace_create(&ws, err, sizeof err), GS_OK);
    job_output out;
    const job_options jopt = {.samples_per_period = 0, .poincare_period = 0};
    if (job_run(ws, &ic, NULL, &jopt, &out) != GS_OK) fail_msg("job_run: %s", out.message);
    hbm_observables o;
    hbm_observe(hp, X, &o);
    const double e_zmean = fabs(o.mean[1] - out.obs.stat[OBS_ZP].mean) / fabs(out.obs.stat[OBS_ZP].mean);
    const double e_yp = fabs(o.p2p[0] - out.obs.stat[OBS_YP].p2p) / out.obs.stat[OBS_YP].p2p;
    const double e_zp = fabs(o.p2p[1] - out.obs.stat[OBS_ZP].p2p) / out.obs.stat[OBS_ZP].p2p;
    printf("  against the integration from rest: z_p mean %.3g, y_p p2p %.3g, z_p p2p %.3g relative\n", e_zmean, e_yp,
           e_zp);
    assert_true(e_zmean <= 1e-6);
    assert_true(e_yp <= 1e-4);
    assert_true(e_zp <= 1e-4);
    job_output_free(&out);
    integ_workspace_free(ws);

    double mr[10], mi[10], mmax;
    assert_int_equal(hbm_floquet(hp, X, 0, mr, mi, &mmax, err, sizeof err), GS_OK);
    printf("  max |multiplier| without the neutral axial shift: %.6f\n", mmax);
    assert_true(mr[9] == 1.0 && mi[9] == 0.0);
    assert_true(mmax < 1.0);

    /* the condition's Jacobian row, centring and clamped: the second X puts the pinion
     * 0.5 um from its bearing while centring would need 1.25 um more room */
    double *Ja = malloc(n * n * sizeof *Ja), *Jf = malloc(n * n * sizeof *Jf);
    assert_non_null(Ja);
    assert_non_null(Jf);
    const size_t row = 3 * nc;
    for (int pass = 0; pass < 2; pass++) {
        if (pass == 1) {
            memset(X + nc, 0, nc * sizeof *X);
            memset(X + 3 * nc, 0, nc * sizeof *X);
            X[1 * nc] = 14.75e-6, X[1 * nc + 1] = 4.75e-6;
            X[3 * nc] = -17.5e-6, X[3 * nc + 1] = 0.5e-6;
        }
        hbm_jacobian(hp, X, Ja);
        hbm_jacobian_fd(hp, X, Jf);
        const double e = row_mismatch(Ja, Jf, n, row);
        printf("  axial centre row (%s): max |analytic - FD| = %.3g of the row\n", pass ? "clamped" : "centring", e);
        assert_true(e <= 1e-7);
    }
    double *R = malloc(n * sizeof *R);
    assert_non_null(R);
    hbm_residual(hp, X, R);
    /* clamped: E = k_z m_hi with m_hi = 20 − 19.5 um */
    const double k_z = cfg.model.bearing_k_axial;
    printf("  clamped: E = %.9g N, k_z m_hi = %.9g N\n", R[row], k_z * 0.5e-6);
    assert_true(fabs(R[row] - k_z * 0.5e-6) <= 1e-6 * k_z * 0.5e-6);
    free(R);
    free(Ja);
    free(Jf);
    free(X);
    hbm_free(hp);
}

static void test_bad_settings(void **state)
{
    (void)state;
    gs_config cfg;
    config_defaults(&cfg);
    char err[512];
    hbm_problem *hp = NULL;
    /* the defaults have τ = 0.05: refused on the mesh base */
    assert_int_equal(hbm_create(&hp, &cfg, err, sizeof err), GS_ERR_INPUT);
    assert_non_null(strstr(err, "base = shaft"));
    set(&cfg, "torque_fluct", "0");
    cfg.hbm.harmonics = 4;
    cfg.hbm.samples = 8;
    assert_int_equal(hbm_create(&hp, &cfg, err, sizeof err), GS_ERR_INPUT);
    assert_non_null(strstr(err, "samples"));
    cfg.hbm.samples = 0;
    cfg.hbm.subharmonic = 2;
    cfg.hbm.harmonics = 1;
    assert_int_equal(hbm_create(&hp, &cfg, err, sizeof err), GS_ERR_INPUT);
    assert_non_null(strstr(err, "harmonics"));
    assert_null(hp);
}

/* newton_blocklu: on a matrix that is block lower triangular under a permutation the
 * block solve equals the dense LU's to rounding; a non-zero entry in the upper-right block
 * makes it fall back to the dense LU (and still solve correctly). */
static void test_blocklu(void **state)
{
    (void)state;
    enum { n = 9, m = 5 };
    const size_t perm[n] = {0, 2, 4, 6, 8, 1, 3, 5, 7}; /* even indices lead */
    double A[n * n], x[n], b[n];
    unsigned seed = 12345;
    for (int pass = 0; pass < 2; pass++) {
        for (size_t j = 0; j < n; j++)
            for (size_t i = 0; i < n; i++) {
                seed = seed * 1103515245u + 12345u;
                double v = (double)(seed >> 8 & 0xffff) / 65536.0 - 0.5;
                /* the upper-right block (even row, odd column) is zero on pass 0 */
                if (i % 2 == 0 && j % 2 == 1) v = pass == 0 ? 0.0 : (i == 0 && j == 1 ? 0.3 : 0.0);
                A[j * n + i] = v + (i == j ? 3.0 : 0.0);
            }
        for (size_t i = 0; i < n; i++) x[i] = (double)i - 3.5;
        for (size_t i = 0; i < n; i++) {
            b[i] = 0;
            for (size_t j = 0; j < n; j++) b[i] += A[j * n + i] * x[j];
        }
        newton_blocklu L;
        assert_int_equal(newton_blocklu_init(&L, n, m, perm), 0);
        assert_int_equal(newton_blocklu_factor(&L, A), 0);
        assert_int_equal(L.dense, pass);
        newton_blocklu_solve(&L, b);
        for (size_t i = 0; i < n; i++) assert_close(b[i], x[i], 1e-13, 1e-13, "block solve");
        newton_blocklu_free(&L);
    }
}

int main(void)
{
    spectrum_global_init();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bad_settings),
        cmocka_unit_test(test_blocklu),
        cmocka_unit_test(test_linear_mesh),
        cmocka_unit_test(test_linear_shaft_base),
        cmocka_unit_test(test_linear_dynamic_axial),
        cmocka_unit_test(test_linear_observables),
        cmocka_unit_test(test_jacobian_vs_fd),
        cmocka_unit_test(test_floquet_linear),
        cmocka_unit_test(test_orbit_linear),
        cmocka_unit_test(test_nonlinear_800),
        cmocka_unit_test(test_nonlinear_1400),
        cmocka_unit_test(test_continuation_speed),
        cmocka_unit_test(test_period_doubling),
        cmocka_unit_test(test_locate_period_doubling),
        cmocka_unit_test(test_folds),
        cmocka_unit_test(test_default_clearances),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
