/* test_integ_workspace.c — one integrator workspace reused across methods and tables
 * must give exactly what a fresh workspace gives (integ.h: "created once and
 * re-initialised for every job").
 *
 * Why this can fail: SUNDIALS 6.4.1 sizes ERKStep's stage storage for the table of the
 * first step after ERKStepCreate and never grows it, so a job with a table of more
 * stages (rk4 in FSAL form: 5, cash_karp: 6, dormand_prince: 7) after one with fewer
 * wrote past it (heap corruption; under ASan, make check-sanitize, an immediate error).
 * The sequence below goes up and down in stage count and between erk, bdf and rk4, with
 * and without switch location; every job's final state, steps and rejected steps are
 * compared bit for bit with the same job on a workspace of its own, RHS count included
 * (the summary reports it). A sequence erk → rk4 → erk once differed in the last digits.
 * tier: fast
 */
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "integ.h"
#include "model.h"
#include "params.h"

typedef struct {
    const char *method, *table, *roots;
} job_kind;

static void config_for(const job_kind *k, gs_config *cfg)
{
    char err[512];
    config_defaults(cfg);
    assert_int_equal(config_set(cfg, "run", "method", k->method, err, sizeof err), GS_OK);
    assert_int_equal(config_set(cfg, "run", "erk_table", k->table, err, sizeof err), GS_OK);
    assert_int_equal(config_set(cfg, "run", "switch_roots", k->roots, err, sizeof err), GS_OK);
}

static void run_job(integ_workspace *ws, const job_kind *k, double *s_final, integ_stats *stats)
{
    char err[512];
    gs_config cfg;
    config_for(k, &cfg);
    gear_model m;
    assert_int_equal(model_init(&m, &cfg.model, err, sizeof err), GS_OK);
    const double s0[MODEL_NSTATE] = {0};
    double t_final = 0;
    /* 20 mesh periods from rest: through the first clearance switches */
    const double t_end = 20 * m.d.mesh_period;
    gs_status st = integ_run(ws, &m, &cfg.run, 0.0, s0, t_end, NULL, NULL, s_final, &t_final, stats, err, sizeof err);
    if (st != GS_OK) fail_msg("%s/%s/%s: %s", k->method, k->table, k->roots, err);
    assert_close(t_final, t_end, 1e-14, 0, "end time");
}

static void test_reuse_equals_fresh(void **state)
{
    (void)state;
    static const job_kind seq[] = {
        {"rk4", "cash_karp", "false"},      {"erk", "cash_karp", "false"},      {"erk", "dormand_prince", "true"},
        {"erk", "cash_karp", "true"},       {"rk4", "cash_karp", "false"},      {"bdf", "cash_karp", "false"},
        {"erk", "dormand_prince", "false"}, {"erk", "cash_karp", "false"},  {"rk4", "cash_karp", "false"},
        {"erk", "cash_karp", "false"},      {"erk", "cash_karp", "false"},      {"bdf", "cash_karp", "true"},
        {"erk", "cash_karp", "false"},
    };
    char err[512];
    integ_workspace *shared = NULL;
    assert_int_equal(integ_workspace_create(&shared, err, sizeof err), GS_OK);
    for (size_t i = 0; i < sizeof seq / sizeof seq[0]; i++) {
        double a[MODEL_NSTATE], b[MODEL_NSTATE];
        integ_stats sa, sb;
        run_job(shared, &seq[i], a, &sa);
        integ_workspace *fresh = NULL;
        assert_int_equal(integ_workspace_create(&fresh, err, sizeof err), GS_OK);
        run_job(fresh, &seq[i], b, &sb);
        integ_workspace_free(fresh);
        printf("  job %zu %s/%s/switch_roots=%s: %ld steps, %ld RHS evaluations\n", i, seq[i].method, seq[i].table,
               seq[i].roots, sa.steps, sa.rhs_evals);
        printf("    fresh: %ld steps, %ld RHS, %ld rejected; shared: %ld, %ld, %ld\n", sb.steps, sb.rhs_evals, sb.rejected,
               sa.steps, sa.rhs_evals, sa.rejected);
        assert_memory_equal(a, b, sizeof a);
        assert_int_equal(sa.steps, sb.steps);
        /* the RHS count is a summary column: it must not depend on the jobs before */
        assert_int_equal(sa.rhs_evals, sb.rhs_evals);
        assert_int_equal(sa.rejected, sb.rejected);
    }
    integ_workspace_free(shared);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_reuse_equals_fresh),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
