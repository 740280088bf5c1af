/* test_shoot_third_orbit.c — the third orbit of the defaults at 800 r/min followed by
 * shooting to both its ends (MODEL.md §12).
 * tier: manual
 *
 * The period-2 attractor of results/basins/basin_fractions with the largest y_p p2p (its
 * representative job run again from its own start) is followed in speed both ways to where
 * it loses stability; past each end by 0.5 r/min the integrator from the orbit leaves it,
 * short of it by 0.5 r/min it stays.
 *
 * Not in make test (tier manual: scripts/run_tests.sh tests/test_shoot_third_orbit.c runs
 * it). On this orbit (18 segments, max |μ| about 2.5e-7) the corrector's residual, taken
 * from the tangent flow's end state, lies 3.6e-7 to 1.4e-6 of the state scales from the
 * state-only flow at rtol 1e-10, above tol = 1e-7: Newton iterates in that noise, the step
 * falls to its smallest, and the down branch had not ended after 16 CPU-minutes. A state
 * flow that locates the switches as the tangent flow does is the fix still to make; the
 * test is kept whole so that it shows when that fix works.
 */
#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "third_orbit.h"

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

/* ---- 3. the third orbit of the defaults at 800 r/min ---- */

/* The smallest q of 1, 2, 4, 8 with |P_{n+q} − P_n| < 1e-6 of the sizes (radial and
 * torsional states: the axial pair floats) after n common periods of the integrator at
 * speed lam from s0 (rtol 1e-10), or 0 (aperiodic, or still settling). */
static int settled_period(const gs_config *base, double lam, const double *s0, int n)
{
    gs_config cfg = *base;
    char buf[32], err[512];
    snprintf(buf, sizeof buf, "%.10g", lam);
    set(&cfg, "speed_rpm", buf);
    gear_model m;
    assert_int_equal(model_init(&m, &cfg.model, err, sizeof err), GS_OK);
    double D[MODEL_NSTATE], P[9][MODEL_NSTATE];
    tolerance_scales(&m, D);
    run_options r = cfg.run;
    r.rtol = 1e-10;
    integ_workspace *ws = NULL;
    assert_int_equal(integ_workspace_create(&ws, err, sizeof err), GS_OK);
    memcpy(P[0], s0, sizeof P[0]);
    const double Tc = m.d.common_period;
    if (integ_run(ws, &m, &r, 0.0, P[0], n * Tc, NULL, NULL, P[0], NULL, NULL, err, sizeof err) != GS_OK)
        fail_msg("integ_run: %s", err);
    for (int k = 1; k < 9; k++) {
        memcpy(P[k], P[k - 1], sizeof P[k]);
        if (integ_run(ws, &m, &r, 0.0, P[k], Tc, NULL, NULL, P[k], NULL, NULL, err, sizeof err) != GS_OK)
            fail_msg("integ_run: %s", err);
    }
    integ_workspace_free(ws);
    for (int q = 1; q <= 8; q *= 2) {
        double d = 0;
        for (int i = 0; i < MODEL_NSTATE; i++)
            if (i % MODEL_DOF != Q_ZP && i % MODEL_DOF != Q_ZG) d = fmax(d, fabs(P[q][i] - P[0][i]) / D[i]);
        if (d < 1e-6) return q;
    }
    return 0;
}

/* The first change of stability along b from its first point, its parameter; the stable
 * side's nearest point into *inside. */
static double first_end(const cont_branch *b, size_t *inside)
{
    for (size_t i = 1; i < b->n; i++)
        if ((b->pts[i].info.max_multiplier < 1) != (b->pts[i - 1].info.max_multiplier < 1)) {
            *inside = i - 1;
            for (size_t k = 0; k < b->nbif; k++)
                if (b->bifs[k].after == i - 1 && isfinite(b->bifs[k].lambda) &&
                    (b->bifs[k].kind == BIF_PD || b->bifs[k].kind == BIF_FOLD || b->bifs[k].kind == BIF_NS ||
                     b->bifs[k].kind == BIF_BP || b->bifs[k].kind == BIF_GRAZE)) {
                    printf("    ends at %s %.4f r/min (%s)\n", bif_kind_names[b->bifs[k].kind], b->bifs[k].lambda,
                           b->bifs[k].contact);
                    return b->bifs[k].lambda;
                }
            return 0.5 * (b->pts[i].lambda + b->pts[i - 1].lambda);
        }
    *inside = b->n - 1;
    return NAN;
}

static void test_third_orbit(void **state)
{
    (void)state;
    char err[1024];
    double want_p2p, s[MODEL_NSTATE];
    gs_config cfg;
    third_orbit_start(&cfg, s, &want_p2p);
    const shoot_options so = {.period = 2, .rtol = 1e-10, .tol = 1e-7, .max_iters = 20};
    shoot_problem *sp = NULL;
    assert_int_equal(shoot_create(&sp, &cfg, config_find("model", "speed_rpm"), &so, err, sizeof err), GS_OK);
    double *S = malloc(shoot_unknowns(sp) * sizeof *S);
    assert_non_null(S);
    assert_int_equal(shoot_spread(sp, s, S, err, sizeof err), GS_OK);
    const cont_options co = {.from = 700, .to = 900, .step = 2, .lambda_ref = 200, .max_points = 400, .locate_tol = 1e-3};
    int ends = 0;
    for (int dir = -1; dir <= 1; dir += 2) {
        cont_branch b;
        if (cont_trace(sp, S, 800, dir, NULL, &co, &b, err, sizeof err) != GS_OK) fail_msg("cont_trace: %s", err);
        const double p2p = b.pts[0].meas.obs.stat[OBS_YP].p2p * 1e6;
        printf("  800 r/min, the attractor's orbit: y_p p2p %.4f um (attractors.csv %.4f); %s: %zu points, %s\n", p2p,
               want_p2p, dir < 0 ? "down" : "up", b.n, b.end);
        assert_close(p2p, want_p2p, 0.01, 0, "the orbit's y_p p2p vs the attractor's");
        assert_true(b.pts[0].info.max_multiplier < 1);
        size_t in;
        const double end = first_end(&b, &in);
        assert_true(isfinite(end));
        /* just short of the end the integrator stays on the period-2 orbit, just past it not */
        double Sin[2 * 9 * MODEL_NSTATE];
        assert_true(shoot_unknowns(sp) <= sizeof Sin / sizeof *Sin);
        memcpy(Sin, b.pts[in].S, shoot_unknowns(sp) * sizeof *Sin);
        const double short_of = end - dir * 0.5, past = end + dir * 0.5;
        shoot_info info;
        assert_int_equal(shoot_set_param(sp, short_of, err, sizeof err), GS_OK);
        if (shoot_solve(sp, Sin, &info, err, sizeof err) != GS_OK) fail_msg("the orbit short of the end: %s", err);
        const int p_short = settled_period(&cfg, short_of, Sin, 100), p_past = settled_period(&cfg, past, Sin, 100);
        printf("    the integrator from the orbit: period %d at %.4f r/min, %d at %.4f r/min\n", p_short, short_of,
               p_past, past);
        assert_int_equal(p_short, 2);
        assert_true(p_past != 2);
        ends++;
        cont_branch_free(&b);
    }
    assert_int_equal(ends, 2);
    free(S);
    shoot_free(sp);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_third_orbit),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
