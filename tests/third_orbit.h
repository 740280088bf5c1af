/* third_orbit.h — the start of the defaults' "third orbit" at 800 r/min for the shooting
 * tests: the period-2 attractor of results/basins/basin_fractions with the largest y_p
 * p2p, its representative job run again from its own start, then on to phase 0
 * (shoot_start_transient).  Read from the source tree.  And what both ends of its
 * continuation are checked with: the period the integrator settles to, the first change of
 * stability along a branch. */
#ifndef GS_THIRD_ORBIT_H
#define GS_THIRD_ORBIT_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "shoot_testutil.h"

#include "continuation.h"
#include "model.h"
#include "params.h"
#include "plan.h"
#include "shoot.h"
#include "shoot_start.h"

/* The row of attractors.csv at 800 r/min of period 2 with the largest y_p p2p: its
 * representative job and that p2p (μm). */
static inline long third_attractor(double *p2p_um)
{
    FILE *fp = fopen("results/basins/basin_fractions/attractors.csv", "r");
    if (!fp) fail_msg("results/basins/basin_fractions/attractors.csv: cannot open (run from the source tree)");
    char line[4096];
    long rep = -1;
    *p2p_um = 0;
    if (!fgets(line, sizeof line, fp)) fail_msg("attractors.csv is empty");
    while (fgets(line, sizeof line, fp)) {
        /* point,speed_rpm,attractor,jobs,fraction,fraction_se,representative,period,y_p_p2p_um,… */
        double speed, frac, se, p2p;
        long point, id, jobs, r, period;
        if (sscanf(line, "%ld,%lf,%ld,%ld,%lf,%lf,%ld,%ld,%lf", &point, &speed, &id, &jobs, &frac, &se, &r, &period,
                   &p2p) == 9 && speed == 800 && period == 2 && p2p > *p2p_um)
            *p2p_um = p2p, rep = r;
    }
    fclose(fp);
    if (rep < 0) fail_msg("attractors.csv: no period-2 attractor at 800 r/min");
    return rep;
}

/* The representative's configuration into cfg and the state at phase 0 after its
 * transient into s (10 values); the attractor's y_p p2p (μm) into *p2p_um. */
static inline void third_orbit_start(gs_config *cfg, double *s, double *p2p_um)
{
    char err[1024];
    const long rep = third_attractor(p2p_um);
    sweep_plan plan;
    if (plan_load("results/basins/basin_fractions/spec.ini", 1000000, &plan, err, sizeof err) != GS_OK)
        fail_msg("plan_load: %s", err);
    assert_int_equal(plan_config(&plan, (size_t)rep, cfg, err, sizeof err), GS_OK);
    double own[BASINS_STATE];
    const double *s0 = plan_unit_start(&plan, (size_t)rep * (size_t)plan.n_dir, NULL, own);
    if (shoot_start_transient(cfg, s0, s, err, sizeof err) != GS_OK) fail_msg("shoot_start_transient: %s", err);
    plan_free(&plan);
}

/* The smallest q of 1, 2, 4, 8 with |P_{n+q} − P_n| < 1e-6 of the sizes (radial and
 * torsional states: the axial pair floats) after n common periods of the integrator at
 * speed lam from s0 (rtol 1e-10), or 0 (aperiodic, or still settling). */
static inline int settled_period(const gs_config *base, double lam, const double *s0, int n)
{
    gs_config cfg = *base;
    char buf[32];
    snprintf(buf, sizeof buf, "%.10g", lam);
    set(&cfg, "speed_rpm", buf);
    double D[MODEL_NSTATE], P[9][MODEL_NSTATE];
    stroboscopic_points(&cfg, 1e-10, s0, n, 8, P, D);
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
static inline double first_end(const cont_branch *b, size_t *inside)
{
    for (size_t i = 1; i < b->n; i++)
        if ((b->pts[i].info.max_multiplier < 1) != (b->pts[i - 1].info.max_multiplier < 1)) {
            *inside = i - 1;
            for (size_t k = 0; k < b->nbif; k++)
                if (b->bifs[k].after == i - 1 && isfinite(b->bifs[k].lambda) && b->bifs[k].kind != BIF_NONE) {
                    printf("    ends at %s %.4f r/min%s%s\n", bif_kind_names[b->bifs[k].kind], b->bifs[k].lambda,
                           b->bifs[k].contact[0] ? ", " : "", b->bifs[k].contact);
                    return b->bifs[k].lambda;
                }
            return 0.5 * (b->pts[i].lambda + b->pts[i - 1].lambda);
        }
    *inside = b->n - 1;
    return NAN;
}

/* The third orbit followed from 800 r/min in the direction dir (−1 down, +1 up) with at
 * most max_points points, to the first change of its stability (first_end): the orbit at
 * 800 r/min is the attractor's (y_p p2p within 1 %) and stable; `offset` r/min short of
 * the end the integrator from the orbit stays on period 2, `offset` r/min past it not.
 * The end's parameter is returned. */
static inline double third_orbit_end(int dir, int max_points, double offset)
{
    char err[1024];
    double want_p2p, s[MODEL_NSTATE];
    gs_config cfg;
    third_orbit_start(&cfg, s, &want_p2p);
    /* rtol 1e-9 (shoot's default is 1e-10): both ends come out the same to 1e-4 r/min
     * (771.9750 and 842.1220) at 0.69 of the cost */
    const shoot_options so = {.period = 2, .rtol = 1e-9, .tol = 1e-7, .max_iters = 20};
    shoot_problem *sp = NULL;
    assert_int_equal(shoot_create(&sp, &cfg, config_find("model", "speed_rpm"), &so, err, sizeof err), GS_OK);
    double *S = malloc(shoot_unknowns(sp) * sizeof *S);
    assert_non_null(S);
    assert_int_equal(shoot_spread(sp, s, S, err, sizeof err), GS_OK);
    /* the ends are checked `offset` r/min either side (≥ 0.05): located to 0.01 r/min */
    const cont_options co = {.from = 700, .to = 900, .step = 2, .lambda_ref = 200, .max_points = max_points,
                             .locate_tol = 1e-2};
    cont_branch b;
    if (cont_trace(sp, S, 800, dir, NULL, &co, &b, err, sizeof err) != GS_OK) fail_msg("cont_trace: %s", err);
    const double p2p = b.pts[0].meas.obs.stat[OBS_YP].p2p * 1e6;
    printf("  800 r/min, the attractor's orbit: y_p p2p %.4f um (attractors.csv %.4f); %s: %zu points to %.4f r/min, %s\n",
           p2p, want_p2p, dir < 0 ? "down" : "up", b.n, b.pts[b.n - 1].lambda, b.end);
    assert_close(p2p, want_p2p, 0.01, 0, "the orbit's y_p p2p vs the attractor's");
    assert_true(b.pts[0].info.max_multiplier < 1);
    size_t in;
    const double end = first_end(&b, &in);
    if (!isfinite(end)) fail_msg("no change of stability within %zu points (to %.4f r/min)", b.n, b.pts[b.n - 1].lambda);
    /* just short of the end the integrator stays on the period-2 orbit, just past it not */
    double *Sin = malloc(shoot_unknowns(sp) * sizeof *Sin);
    assert_non_null(Sin);
    memcpy(Sin, b.pts[in].S, shoot_unknowns(sp) * sizeof *Sin);
    const double short_of = end - dir * offset, past = end + dir * offset;
    shoot_info info;
    assert_int_equal(shoot_set_param(sp, short_of, err, sizeof err), GS_OK);
    if (shoot_solve(sp, Sin, &info, err, sizeof err) != GS_OK) fail_msg("the orbit short of the end: %s", err);
    const int p_short = settled_period(&cfg, short_of, Sin, 100), p_past = settled_period(&cfg, past, Sin, 100);
    printf("    the integrator from the orbit: period %d at %.4f r/min, %d at %.4f r/min\n", p_short, short_of, p_past,
           past);
    assert_int_equal(p_short, 2);
    assert_true(p_past != 2);
    cont_branch_free(&b);
    free(Sin);
    free(S);
    shoot_free(sp);
    return end;
}

#endif
