/* third_orbit.h — the start of the defaults' "third orbit" at 800 r/min for the shooting
 * tests: the period-2 attractor of results/basins/basin_fractions with the largest y_p
 * p2p, its representative job run again from its own start, then on to phase 0
 * (shoot_start_transient).  Read from the source tree. */
#ifndef GS_THIRD_ORBIT_H
#define GS_THIRD_ORBIT_H

#include <stdio.h>

#include "testutil.h"

#include "plan.h"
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

#endif
