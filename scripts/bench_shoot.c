/* bench_shoot.c — what one Newton iteration of shooting costs (src/shoot.c) against one
 * period's integration.
 *
 * For one case (the defaults with --set overrides) the orbit is first found (a transient
 * from rest, then Newton; not measured); then
 *   period   — integ_run, the gear job's integrator, over one period T = p T_c of the
 *              orbit from its state at phase 0, without observers (the baseline);
 *   newton   — shoot_solve from the orbit displaced by 1e-6 of each state's size: one
 *              Newton step, its monodromy and the line search's check (the count of period
 *              maps with their monodromy is printed: the cost per iteration is the
 *              measurement over it);
 * each the median wall time of --reps runs and the integration steps.  Under valgrind
 * --tool=callgrind --collect-atstart=no only the measured part is counted (each wrapped in
 * CALLGRIND_TOGGLE_COLLECT); `--only period|newton` runs just one of them.
 * One CSV row per variant: case, variant, wall_s, evaluations, steps.
 *
 * Usage: bench_shoot [--reps N] [--only VARIANT] [--case NAME] [--set KEY=VALUE]...
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <valgrind/callgrind.h>

#include "integ.h"
#include "params.h"
#include "shoot.h"
#include "shoot_start.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void die(const char *what, const char *err)
{
    fprintf(stderr, "bench_shoot: %s: %s\n", what, err);
    exit(1);
}

int main(int argc, char **argv)
{
    int reps = 5;
    const char *only = NULL, *name = "case";
    gs_config cfg;
    config_defaults(&cfg);
    char err[1024];
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--reps") && i + 1 < argc) reps = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--only") && i + 1 < argc) only = argv[++i];
        else if (!strcmp(argv[i], "--case") && i + 1 < argc) name = argv[++i];
        else if (!strcmp(argv[i], "--set") && i + 1 < argc) {
            char key[128];
            const char *v = argv[++i], *eq = strchr(v, '=');
            if (!eq || eq - v >= (long)sizeof key) die("--set", "needs KEY=VALUE");
            snprintf(key, sizeof key, "%.*s", (int)(eq - v), v);
            if (config_set(&cfg, config_find("shoot", key) ? "shoot" : NULL, key, eq + 1, err, sizeof err) != GS_OK)
                die("--set", err);
        } else {
            fprintf(stderr, "usage: bench_shoot [--reps N] [--only period|newton] [--case NAME] [--set KEY=VALUE]...\n");
            return 2;
        }
    }
    if (reps < 1) reps = 1;
    const shoot_options so = {.period = cfg.shoot.period, .segments = cfg.shoot.segments, .rtol = cfg.shoot.rtol,
                              .tol = cfg.shoot.tol, .max_iters = cfg.shoot.max_iters};
    shoot_problem *sp = NULL;
    if (shoot_create(&sp, &cfg, NULL, &so, err, sizeof err) != GS_OK) die("shoot_create", err);
    const size_t n = shoot_unknowns(sp);
    double *S = malloc(n * sizeof *S), *S0 = malloc(n * sizeof *S0), s0[SHOOT_N];
    if (!S || !S0) die("memory", "out of memory");
    shoot_info info;
    if (shoot_start_transient(&cfg, NULL, s0, err, sizeof err) != GS_OK) die("transient", err);
    if (shoot_spread(sp, s0, S0, err, sizeof err) != GS_OK) die("spread", err);
    if (shoot_solve(sp, S0, &info, err, sizeof err) != GS_OK) die("the orbit", err);
    const double *D = shoot_scales(sp);
    printf("case,variant,wall_s,evaluations,steps,segments,max_multiplier\n");
    double *t = malloc((size_t)reps * sizeof *t);
    if (!t) die("memory", "out of memory");
    /* period: the job's integrator over one period from the orbit's start */
    if (!only || !strcmp(only, "period")) {
        integ_workspace *ws = NULL;
        if (integ_workspace_create(&ws, err, sizeof err) != GS_OK) die("workspace", err);
        run_options r = cfg.run;
        r.rtol = cfg.shoot.rtol;
        integ_stats st = {0};
        for (int k = 0; k < reps; k++) {
            double y[SHOOT_N];
            memcpy(y, S0, sizeof y);
            const double t0 = now();
            CALLGRIND_TOGGLE_COLLECT;
            const gs_status gs = integ_run(ws, shoot_model(sp), &r, 0.0, y, shoot_period(sp), NULL, NULL, y, NULL,
                                           &st, err, sizeof err);
            CALLGRIND_TOGGLE_COLLECT;
            t[k] = now() - t0;
            if (gs != GS_OK) die("integ_run", err);
        }
        qsort(t, (size_t)reps, sizeof *t, cmp_double);
        printf("%s,period,%.6g,0,%ld,%d,%.6g\n", name, t[reps / 2], st.steps, shoot_segments(sp), info.max_multiplier);
        integ_workspace_free(ws);
    }
    /* newton: from the orbit displaced by 1e-6 of the sizes */
    if (!only || !strcmp(only, "newton")) {
        shoot_info ni = {0};
        for (int k = 0; k < reps; k++) {
            for (size_t i = 0; i < n; i++) S[i] = S0[i] + 1e-6 * D[i % SHOOT_N];
            const double t0 = now();
            CALLGRIND_TOGGLE_COLLECT;
            const gs_status gs = shoot_solve(sp, S, &ni, err, sizeof err);
            CALLGRIND_TOGGLE_COLLECT;
            t[k] = now() - t0;
            if (gs != GS_OK) die("shoot_solve", err);
        }
        qsort(t, (size_t)reps, sizeof *t, cmp_double);
        printf("%s,newton,%.6g,%d,%ld,%d,%.6g\n", name, t[reps / 2], ni.evaluations, ni.steps, shoot_segments(sp),
               ni.max_multiplier);
    }
    free(t);
    free(S);
    free(S0);
    shoot_free(sp);
    return 0;
}
