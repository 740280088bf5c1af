/* test_shoot_slow.c — shooting and continuation checks that take minutes.
 * tier: slow
 *
 * 1. Unstable orbits at chaotic speeds (defaults, 1550 and 900 r/min): multiple shooting
 *    from a close return of the integrated trajectory converges, max |μ| > 1; at 900 r/min
 *    one period integrated from the orbit stays within 1e-6 of y_p's p2p of its segment
 *    starts (at 1550 r/min the orbits found have max |μ| of 1e5–1e8 per shaft period,
 *    which amplifies even a 1e-12 integration error past 1e-6 within one period).
 * 2. Period doublings at b_b = 0, τ = 0: the period-1 branch of a continuation over
 *    700–1100 r/min has exactly two; each is located to 0.05 r/min (the orbits 0.025 r/min
 *    either side differ in stability), both agree with harmonic balance's (H = 64,
 *    hbm_locate between its continuation's points) within 0.1 r/min, and a brute-force
 *    step of 0.1 r/min across each (3000 mesh periods of the integrator from the stable
 *    side's orbit) changes the period from 1 there (to 2 at the first); the period-2 branch switched onto at the first meets the integrator's
 *    period-2 points at 915 r/min (from rest) to 1e-6 of each state's size.
 * 3. The third orbit of the defaults at 800 r/min, followed to its ends, is
 *    tests/test_shoot_third_orbit.c (down) and test_shoot_third_orbit_up.c (up).
 */
#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "shoot_testutil.h"

#include "continuation.h"
#include "hbm.h"
#include "integ.h"
#include "job.h"
#include "model.h"
#include "params.h"
#include "plan.h"
#include "shoot.h"
#include "shoot_start.h"
#include "tolerance.h"

/* ---- 1. unstable orbits inside the chaotic range ---- */

/* Multiple shooting from a close return of the trajectory at speed; the orbit, max |μ|
 * and how far one period integrated from it (segment by segment ends compared, the
 * integration carried on) strays from it relative to y_p's p2p.  The orbit is solved at
 * rtol 1e-13, tighter than the checking integration's 1e-12, so that the stray measures
 * the orbit and the integrator, not the shooting flow's own error (at 1e-12 both, 900 r/min
 * strayed 1.3e-6). */
static void unstable_orbit(const char *speed, double *max_mu, double *stray)
{
    gs_config cfg;
    config_defaults(&cfg);
    set(&cfg, "speed_rpm", speed);
    char err[512];
    cfg.run.rtol = 1e-10;
    double s0[MODEL_NSTATE], dist;
    assert_int_equal(shoot_start_recurrence(&cfg, 1, 400, s0, &dist, err, sizeof err), GS_OK);
    shoot_problem *sp = make(&cfg, 1, 0, 1e-13, 1e-9);
    shoot_info info;
    double *S = solve_from(sp, s0, &info);
    gear_model m;
    assert_int_equal(model_init(&m, &cfg.model, err, sizeof err), GS_OK);
    shoot_measure ms;
    assert_int_equal(shoot_measure_orbit(sp, S, &ms, NULL, err, sizeof err), GS_OK);
    const double size = ms.obs.stat[OBS_YP].p2p;
    run_options r = cfg.run;
    r.rtol = 1e-12;
    double y[MODEL_NSTATE], worst = 0;
    memcpy(y, S, sizeof y);
    const int mseg = shoot_segments(sp);
    integ_workspace *ws = NULL;
    assert_int_equal(integ_workspace_create(&ws, err, sizeof err), GS_OK);
    for (int j = 1; j <= mseg; j++) {
        const double t0 = shoot_period(sp) * (j - 1) / mseg, t1 = shoot_period(sp) * j / mseg;
        assert_int_equal(integ_run(ws, &m, &r, t0, y, t1, NULL, NULL, y, NULL, NULL, err, sizeof err), GS_OK);
        const double *want = S + (size_t)(j % mseg) * MODEL_NSTATE;
        for (int i = 0; i < MODEL_DOF; i++)
            if (i != Q_ZP && i != Q_ZG) worst = fmax(worst, fabs(y[i] - want[i]) / size);
    }
    integ_workspace_free(ws);
    printf("  defaults, %s r/min: close return %.3g, %d segments, %d iterations (residual %.2g), max |mu| %.4g; one "
           "period integrated from it strays %.2g of y_p's p2p (%.4g um)\n",
           speed, dist, mseg, info.iters, info.residual, info.max_multiplier, worst, size * 1e6);
    *max_mu = info.max_multiplier;
    *stray = worst;
    free(S);
    shoot_free(sp);
}

/* 1550 r/min (aperiodic both ways in results/speed): converges, unstable — at 1500 r/min
 * the close return of 400 periods, 0.034 of the sizes since the axial mesh deflection δ_z
 * of MODEL.md §5, leads Newton nowhere; the integration check at 900 r/min, also chaotic
 * (results/speed), where max |μ| is a few thousand. */
static void test_unstable(void **state)
{
    (void)state;
    double mu, stray;
    unstable_orbit("1550", &mu, &stray);
    assert_true(mu > 1.0);
    unstable_orbit("900", &mu, &stray);
    assert_true(mu > 1.0);
    assert_true(stray < 1e-6);
}

/* ---- 2. period doublings at b_b = 0, τ = 0 ---- */

static void pd_config(gs_config *cfg, const char *speed)
{
    config_defaults(cfg);
    set(cfg, "bearing_clearance_um", "0");
    set(cfg, "torque_fluct", "0");
    set(cfg, "speed_rpm", speed);
}

/* The orbit of period p at speed lam, Newton from the guess S (overwritten); its max |μ|. */
static double orbit_at(shoot_problem *sp, double lam, double *S)
{
    char err[512];
    shoot_info info;
    if (shoot_set_param(sp, lam, err, sizeof err) != GS_OK) fail_msg("shoot_set_param: %s", err);
    if (shoot_solve(sp, S, &info, err, sizeof err) != GS_OK) fail_msg("orbit at %.4f: %s", lam, err);
    return info.max_multiplier;
}

/* The period the integrator settles to at speed lam from the state s0: after 3000 mesh
 * periods (rtol 1e-11) the stroboscopic points P_n, P_{n+1}, P_{n+2} — period 1 when P_{n+1}
 * repeats P_n to 1e-7 of the sizes, 2 when only P_{n+2} does and P_{n+1} lies 1e-5 or more
 * away, else 0.  (Near a doubling the two points of the period-2 orbit differ by a few 1e-4
 * of the response, below the sweep's repeat tolerance, so the comparison is made here.) */
static int integrated_period(double lam, const double *s0)
{
    gs_config cfg;
    char buf[32];
    snprintf(buf, sizeof buf, "%.10g", lam);
    pd_config(&cfg, buf);
    double D[MODEL_NSTATE], P[3][MODEL_NSTATE];
    stroboscopic_points(&cfg, 1e-11, s0, 3000, 2, P, D); /* τ = 0: the common period is the mesh period */
    double d1 = 0, d2 = 0;
    for (int i = 0; i < MODEL_NSTATE; i++) {
        d1 = fmax(d1, fabs(P[1][i] - P[0][i]) / D[i]);
        d2 = fmax(d2, fabs(P[2][i] - P[0][i]) / D[i]);
    }
    printf("      %.4f r/min: |P1 - P0| %.2g, |P2 - P0| %.2g of the sizes\n", lam, d1, d2);
    return d1 < 1e-7 ? 1 : (d2 < 1e-7 && d1 >= 1e-5 ? 2 : 0);
}

/* hbm H = 64 over [from, to]: its stability changes located (hbm_locate, 14 halvings). */
typedef struct {
    size_t n, cap, nx;
    double *lam, *X, *mmax;
} hb_points;

static int hb_point(void *ctx, const hbm_problem *hp, double lambda, const double *X, const hbm_solve_info *info)
{
    (void)hp;
    hb_points *h = ctx;
    if (h->n == h->cap) {
        h->cap = h->cap ? 2 * h->cap : 64;
        h->lam = realloc(h->lam, h->cap * sizeof *h->lam);
        h->mmax = realloc(h->mmax, h->cap * sizeof *h->mmax);
        h->X = realloc(h->X, h->cap * h->nx * sizeof *h->X);
    }
    h->lam[h->n] = lambda;
    h->mmax[h->n] = info->max_multiplier;
    memcpy(h->X + h->n * h->nx, X, h->nx * sizeof *X);
    h->n++;
    return 0;
}

static int hbm_doublings(double from, double to, double *at, int cap)
{
    gs_config cfg;
    pd_config(&cfg, "880");
    cfg.hbm.harmonics = 64;
    cfg.hbm.from = from;
    cfg.hbm.to = to;
    char err[512];
    hbm_problem *hp = NULL;
    if (hbm_create(&hp, &cfg, err, sizeof err) != GS_OK) fail_msg("hbm_create: %s", err);
    hb_points h = {.nx = hbm_size(hp)};
    long np = 0;
    double fp, fr;
    if (hbm_continue(hp, hb_point, &h, &np, &fp, &fr, err, sizeof err) != GS_OK) fail_msg("hbm_continue: %s", err);
    int n = 0;
    for (size_t i = 1; i < h.n && n < cap; i++)
        if ((h.mmax[i - 1] < 1) != (h.mmax[i] < 1) &&
            hbm_locate(hp, h.X + (i - 1) * h.nx, h.lam[i - 1], h.X + i * h.nx, h.lam[i], 14, &at[n], err, sizeof err) ==
                GS_OK)
            n++;
    free(h.lam), free(h.mmax), free(h.X);
    hbm_free(hp);
    return n;
}

static void test_period_doublings(void **state)
{
    (void)state;
    gs_config cfg;
    pd_config(&cfg, "700");
    char err[1024];
    double s0[MODEL_NSTATE];
    assert_int_equal(shoot_start_transient(&cfg, NULL, s0, err, sizeof err), GS_OK);
    const shoot_options so = {.period = 1, .rtol = 1e-10, .tol = 1e-7, .max_iters = 20};
    const config_key *speed = config_find("model", "speed_rpm");
    shoot_problem *sp = NULL;
    assert_int_equal(shoot_create(&sp, &cfg, speed, &so, err, sizeof err), GS_OK);
    double S[MODEL_NSTATE];
    memcpy(S, s0, sizeof S);
    const cont_options co = {.from = 700, .to = 1100, .step = 4, .lambda_ref = 400, .max_points = 4000,
                             .locate_tol = 1e-3};
    cont_branch b;
    if (cont_trace(sp, S, 700, 1, NULL, &co, &b, err, sizeof err) != GS_OK) fail_msg("cont_trace: %s", err);
    printf("  700-1100 r/min: %zu points, ended: %s\n", b.n, b.end);
    double pd[4];
    const cont_bif *first = NULL;
    int n = 0;
    for (size_t i = 0; i < b.nbif; i++)
        if (b.bifs[i].kind == BIF_PD) {
            if (n < 4) pd[n] = b.bifs[i].lambda;
            if (!first) first = &b.bifs[i];
            n++;
        }
    assert_int_equal(n, 2);
    /* each located to 0.05 r/min: the stability differs 0.025 r/min either side */
    for (int k = 0; k < 2; k++) {
        double Sa[MODEL_NSTATE], Sb[MODEL_NSTATE];
        const cont_bif *f = NULL;
        for (size_t i = 0; i < b.nbif; i++)
            if (b.bifs[i].kind == BIF_PD && b.bifs[i].lambda == pd[k]) f = &b.bifs[i];
        memcpy(Sa, f->S, sizeof Sa);
        memcpy(Sb, f->S, sizeof Sb);
        const double ma = orbit_at(sp, pd[k] - 0.025, Sa), mb = orbit_at(sp, pd[k] + 0.025, Sb);
        printf("  period doubling at %.4f r/min: max |mu| %.4f at -0.025, %.4f at +0.025\n", pd[k], ma, mb);
        assert_true((ma < 1) != (mb < 1));
        /* a brute-force step of 0.1 r/min across it, from the stable side's orbit */
        const double stable_at = ma < 1 ? pd[k] - 0.05 : pd[k] + 0.05, other = ma < 1 ? pd[k] + 0.05 : pd[k] - 0.05;
        double Ss[MODEL_NSTATE];
        memcpy(Ss, f->S, sizeof Ss);
        (void)orbit_at(sp, stable_at, Ss);
        const int p_stable = integrated_period(stable_at, Ss), p_other = integrated_period(other, Ss);
        printf("    the integrator from that orbit: period %d at %.4f, %d at %.4f\n", p_stable, stable_at, p_other, other);
        /* the supercritical first doubling gives a small period-2 orbit nearby; past the
         * subcritical second one the trajectory leaves for the far part of the period-2
         * bubble, still on its way after 3000 periods: the period is no longer 1 */
        assert_int_equal(p_stable, 1);
        if (k == 0) assert_int_equal(p_other, 2);
        else assert_true(p_other != 1);
    }
    double hb[4];
    const int nh = hbm_doublings(885, 935, hb, 4);
    printf("  harmonic balance H = 64: %d stability changes", nh);
    for (int k = 0; k < nh; k++) printf(" %.4f", hb[k]);
    printf(" r/min\n");
    assert_int_equal(nh, 2);
    for (int k = 0; k < 2; k++) assert_close(pd[k], hb[k], 0, 0.1, "period doubling vs harmonic balance H = 64");
    /* the period-2 branch from the first doubling, at 915 r/min against the integrator */
    shoot_options so2 = so;
    so2.period = 2;
    so2.segments = 2;
    shoot_problem *sp2 = NULL;
    assert_int_equal(shoot_create(&sp2, &cfg, speed, &so2, err, sizeof err), GS_OK);
    cont_branch b2;
    if (cont_switch_pd(sp2, first, 1, &co, &b2, err, sizeof err) != GS_OK) fail_msg("cont_switch_pd: %s", err);
    size_t near = 0;
    for (size_t i = 0; i < b2.n; i++)
        if (fabs(b2.pts[i].lambda - 915) < fabs(b2.pts[near].lambda - 915)) near = i;
    double S2[2 * MODEL_NSTATE];
    memcpy(S2, b2.pts[near].S, sizeof S2);
    const double m2 = orbit_at(sp2, 915, S2);
    gs_config c915;
    pd_config(&c915, "915");
    double s_int[MODEL_NSTATE], s_next[MODEL_NSTATE];
    gear_model m;
    assert_int_equal(model_init(&m, &c915.model, err, sizeof err), GS_OK);
    run_options r = c915.run;
    r.rtol = 1e-11;
    integrate_from_rest(&m, &r, 3000 * m.d.mesh_period, s_int, NULL);
    integrate_from_rest(&m, &r, 3001 * m.d.mesh_period, s_next, NULL);
    const double *D = shoot_scales(sp2);
    double d_same = 0, d_swap = 0;
    for (int i = 0; i < MODEL_NSTATE; i++) {
        d_same = fmax(d_same, fmax(fabs(S2[i] - s_int[i]), fabs(S2[MODEL_NSTATE + i] - s_next[i])) / D[i]);
        d_swap = fmax(d_swap, fmax(fabs(S2[i] - s_next[i]), fabs(S2[MODEL_NSTATE + i] - s_int[i])) / D[i]);
    }
    printf("  period-2 branch (%zu points, ended: %s): at 915 r/min max |mu| %.4f, its two points vs the "
           "integrator's %.2g of the sizes\n", b2.n, b2.end, m2, fmin(d_same, d_swap));
    assert_true(m2 < 1);
    assert_true(fmin(d_same, d_swap) < 1e-6);
    cont_branch_free(&b2);
    cont_branch_free(&b);
    shoot_free(sp2);
    shoot_free(sp);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_period_doublings),
        cmocka_unit_test(test_unstable),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
