/* bench_lyapunov.c — what the Lyapunov exponents cost (src/lyapunov.c).
 *
 * For one case (the defaults, with --set overrides) the state is first brought onto its
 * attractor (`--settle` stroboscopic periods from rest, not measured); then the same span
 * of `--periods` stroboscopic periods is integrated by
 *   job      — integ_run, the gear job's integrator, without observers (the baseline);
 *   state    — lyapunov_gear with k = 0: the generic integrator, state alone;
 *   k=1      — λ₁: state + one tangent vector, switches located;
 *   k=10     — the full spectrum;
 * and for each the wall time (median of --reps), steps, rejected steps and RHS
 * evaluations are printed, one CSV row per variant.  Under valgrind --tool=callgrind
 * (--collect-atstart=no) only the measured integrations are counted: each is wrapped in
 * CALLGRIND_TOGGLE_COLLECT; `--only VARIANT` runs just one of them (one callgrind run each).
 *
 * Usage: bench_lyapunov [--reps N] [--periods P] [--settle P] [--only job|state|k=1|k=10]
 *                       [--tangent-atol A] [--case NAME] [--set KEY=VALUE]...
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <valgrind/callgrind.h>

#include "integ.h"
#include "lyapunov.h"
#include "model.h"
#include "params.h"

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

typedef struct {
    long steps, rejected, rhs_evals, switches;
    double lambda1, lambda1_err;
} run_info;

/* One measured integration of the span; returns 0 on success. */
static double tangent_atol = 0; /* --tangent-atol; 0: lyapunov_gear's default */

static int run_variant(const char *variant, const gs_config *cfg, double t0, const double *s0, double periods,
                       run_info *info, char *err, size_t errlen)
{
    memset(info, 0, sizeof *info);
    info->lambda1 = NAN;
    info->lambda1_err = NAN;
    if (!strcmp(variant, "job")) {
        gear_model m;
        if (model_init(&m, &cfg->model, err, errlen) != GS_OK) return -1;
        integ_workspace *ws = NULL;
        if (integ_workspace_create(&ws, err, errlen) != GS_OK) return -1;
        /* the span of lyapunov_gear: one discarded stroboscopic period plus the average */
        const double t_end = t0 + (periods + 1.0) * run_poincare_period(&cfg->run, &m.d);
        integ_stats st;
        CALLGRIND_TOGGLE_COLLECT;
        gs_status rc = integ_run(ws, &m, &cfg->run, t0, s0, t_end, NULL, NULL, NULL, NULL, &st, err, errlen);
        CALLGRIND_TOGGLE_COLLECT;
        integ_workspace_free(ws);
        info->steps = st.steps;
        info->rejected = st.rejected;
        info->rhs_evals = st.rhs_evals;
        info->switches = st.switch_restarts;
        return rc == GS_OK ? 0 : -1;
    }
    int k = -1;
    if (!strcmp(variant, "state")) k = 0;
    if (!strcmp(variant, "k=1")) k = 1;
    if (!strcmp(variant, "k=10")) k = 10;
    if (k < 0) {
        snprintf(err, errlen, "unknown variant %s", variant);
        return -1;
    }
    const lyap_gear_options g = {.k = k, .periods = periods, .tangent_atol = tangent_atol};
    lyap_result r;
    CALLGRIND_TOGGLE_COLLECT;
    gs_status rc = lyapunov_gear(cfg, &g, t0, s0, NULL, &r, err, errlen);
    CALLGRIND_TOGGLE_COLLECT;
    info->steps = r.stats.steps;
    info->rejected = r.stats.rejected;
    info->rhs_evals = r.stats.rhs_evals;
    info->switches = r.switches;
    if (k > 0) {
        info->lambda1 = r.lambda[0];
        info->lambda1_err = r.error[0];
    }
    return rc == GS_OK ? 0 : -1;
}

int main(int argc, char **argv)
{
    gs_config cfg;
    config_defaults(&cfg);
    int reps = 5;
    double periods = 10, settle = 8;
    const char *only = NULL, *name = "defaults";
    char err[1024];
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--reps") && i + 1 < argc)
            reps = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--periods") && i + 1 < argc)
            periods = atof(argv[++i]);
        else if (!strcmp(argv[i], "--settle") && i + 1 < argc)
            settle = atof(argv[++i]);
        else if (!strcmp(argv[i], "--only") && i + 1 < argc)
            only = argv[++i];
        else if (!strcmp(argv[i], "--tangent-atol") && i + 1 < argc)
            tangent_atol = atof(argv[++i]);
        else if (!strcmp(argv[i], "--case") && i + 1 < argc)
            name = argv[++i];
        else if (!strcmp(argv[i], "--set") && i + 1 < argc) {
            char *kv = argv[++i], *eq = strchr(kv, '=');
            if (!eq) {
                fprintf(stderr, "bench_lyapunov: --set %s: want KEY=VALUE\n", kv);
                return 2;
            }
            *eq = '\0';
            if (config_set(&cfg, NULL, kv, eq + 1, err, sizeof err) != GS_OK) {
                fprintf(stderr, "bench_lyapunov: --set %s\n", err);
                return 2;
            }
        } else {
            fprintf(stderr, "usage: bench_lyapunov [--reps N] [--periods P] [--settle P] [--only VARIANT] [--case NAME] "
                            "[--set KEY=VALUE]...\n");
            return 2;
        }
    }
    if (reps < 1) reps = 1;
    /* onto the attractor, unmeasured */
    double s0[MODEL_NSTATE];
    lyap_result r;
    const lyap_gear_options g0 = {.k = 0, .periods = settle};
    if (lyapunov_gear(&cfg, &g0, 0.0, NULL, s0, &r, err, sizeof err) != GS_OK) {
        fprintf(stderr, "bench_lyapunov: settle: %s\n", err);
        return 1;
    }
    const double t0 = r.t_end;
    const char *variants[4] = {"job", "state", "k=1", "k=10"};
    double base_wall = NAN, base_rhs = NAN;
    printf("case,variant,periods,wall_median_s,wall_over_job,steps,rejected,rhs_evals,rhs_over_job,switches,lambda_1,"
           "lambda_1_err\n");
    for (int v = 0; v < 4; v++) {
        if (only && strcmp(only, variants[v])) continue;
        double *wall = calloc((size_t)reps, sizeof *wall);
        run_info info;
        for (int i = 0; i < reps; i++) {
            const double w = now();
            if (run_variant(variants[v], &cfg, t0, s0, periods, &info, err, sizeof err) != 0) {
                fprintf(stderr, "bench_lyapunov: %s: %s\n", variants[v], err);
                return 1;
            }
            wall[i] = now() - w;
        }
        qsort(wall, (size_t)reps, sizeof *wall, cmp_double);
        const double med = reps % 2 ? wall[reps / 2] : 0.5 * (wall[reps / 2 - 1] + wall[reps / 2]);
        if (v == 0) {
            base_wall = med;
            base_rhs = (double)info.rhs_evals;
        }
        printf("%s,%s,%g,%.6f,%.3f,%ld,%ld,%ld,%.3f,%ld,%.3f,%.3f\n", name, variants[v], periods, med, med / base_wall,
               info.steps, info.rejected, info.rhs_evals, (double)info.rhs_evals / base_rhs, info.switches, info.lambda1,
               info.lambda1_err);
        fflush(stdout);
        free(wall);
    }
    return 0;
}
