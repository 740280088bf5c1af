/* testutil.h — shared helpers of the cmocka tests. */
#ifndef GS_TESTUTIL_H
#define GS_TESTUTIL_H

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

#include "integ.h"
#include "job.h"
#include "params.h"

/* |a − b| ≤ max(rel·|b|, abs), with a message naming what was compared. */
#define assert_close(a, b, rel, abs_tol, what)                                                   \
    do {                                                                                         \
        double a_ = (a), b_ = (b);                                                               \
        double tol_ = fmax((rel) * fabs(b_), (abs_tol));                                         \
        if (!(fabs(a_ - b_) <= tol_))                                                            \
            fail_msg("%s: got %.12g, expected %.12g (|diff| %.3g > tol %.3g)", (what), a_, b_,   \
                     fabs(a_ - b_), tol_);                                                       \
    } while (0)

/* Set one configuration key as a spec line or --set would (any section); fails the test,
 * naming the key, value and message, if config_set refuses it. */
static inline void set(gs_config *c, const char *key, const char *value)
{
    char err[512];
    gs_status st = config_set(c, NULL, key, value, err, sizeof err);
    if (st != GS_OK) fail_msg("config_set %s=%s: %s", key, value, err);
}

/* Run one job of cfg with options jopt on a workspace of its own; fails the test, with the
 * job's message, if it does not succeed.  out is the caller's (job_output_free). */
static inline void run_job_alone(const gs_config *cfg, const job_options *jopt, job_output *out)
{
    char err[512];
    integ_workspace *ws = NULL;
    if (integ_workspace_create(&ws, err, sizeof err) != GS_OK) fail_msg("integ_workspace_create: %s", err);
    const gs_status st = job_run(ws, cfg, NULL, jopt, out);
    integ_workspace_free(ws);
    if (st != GS_OK) fail_msg("job_run: %s", out->message);
}

/* Integrate m from rest at t = 0 to t_end on a workspace of its own; fails the test on any
 * error and checks the integration ended at t_end.  s receives the final state. */
static inline void integrate_from_rest(const gear_model *m, const run_options *run, double t_end, double *s,
                                       integ_stats *stats)
{
    char err[512];
    integ_workspace *ws = NULL;
    assert_int_equal(integ_workspace_create(&ws, err, sizeof err), GS_OK);
    const double rest[MODEL_NSTATE] = {0};
    double t_final = 0;
    gs_status st = integ_run(ws, m, run, 0.0, rest, t_end, NULL, NULL, s, &t_final, stats, err, sizeof err);
    integ_workspace_free(ws);
    if (st != GS_OK) fail_msg("integ_run: %s", err);
    assert_close(t_final, t_end, 1e-14, 0, "end time");
}

#endif
