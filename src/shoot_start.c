/* shoot_start.c — starting states for shooting: a transient, a close return, harmonic
 * balance. */
#include "shoot_start.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hbm.h"
#include "integ.h"
#include "job.h"
#include "tolerance.h"

/* From (t0, s) on to the next whole common period at or after t0 (s in and out). */
static gs_status to_phase_zero(integ_workspace *ws, const gear_model *m, const run_options *r, double t0, double *s,
                               char *err, size_t errlen)
{
    const double Tc = m->d.common_period;
    const double k = ceil(t0 / Tc - 1e-9);
    if (fabs(k * Tc - t0) <= 1e-9 * Tc) return GS_OK;
    return integ_run(ws, m, r, t0, s, k * Tc, NULL, NULL, s, NULL, NULL, err, errlen);
}

gs_status shoot_start_transient(const gs_config *cfg, const double *s0, double *s, char *err, size_t errlen)
{
    integ_workspace *ws = NULL;
    gs_status st = integ_workspace_create(&ws, err, errlen);
    if (st != GS_OK) return st;
    gs_config c = *cfg;
    c.run.lyapunov = 0;
    job_output job;
    const job_options jo = {0};
    st = job_run(ws, &c, s0, &jo, &job);
    if (st != GS_OK) {
        gs_fail(err, errlen, st, "the start's transient: %s", job.message);
    } else {
        memcpy(s, job.s_final, MODEL_NSTATE * sizeof *s);
        st = to_phase_zero(ws, &job.model, &c.run, job.t_final, s, err, errlen);
    }
    job_output_free(&job);
    integ_workspace_free(ws);
    return st;
}

gs_status shoot_start_advance(const gs_config *cfg, double t0, double *s, char *err, size_t errlen)
{
    gear_model m;
    gs_status st = model_init(&m, &cfg->model, err, errlen);
    integ_workspace *ws = NULL;
    if (st == GS_OK) st = integ_workspace_create(&ws, err, errlen);
    if (st == GS_OK) st = to_phase_zero(ws, &m, &cfg->run, t0, s, err, errlen);
    integ_workspace_free(ws);
    return st;
}

gs_status shoot_start_recurrence(const gs_config *cfg, int p, int periods, double *s, double *distance, char *err,
                                 size_t errlen)
{
    if (p < 1 || periods < p + 1)
        return gs_fail(err, errlen, GS_ERR_INPUT, "recurrence: %d periods for period %d", periods, p);
    double *pts = malloc((size_t)(periods + 1) * MODEL_NSTATE * sizeof *pts);
    integ_workspace *ws = NULL;
    if (!pts) return gs_fail(err, errlen, GS_ERR_NOMEM, "recurrence: out of memory");
    gs_status st = shoot_start_transient(cfg, NULL, pts, err, errlen);
    gear_model m;
    if (st == GS_OK) st = model_init(&m, &cfg->model, err, errlen);
    if (st == GS_OK) st = integ_workspace_create(&ws, err, errlen);
    const double Tc = st == GS_OK ? m.d.common_period : 0;
    for (int k = 1; k <= periods && st == GS_OK; k++) {
        double *y = pts + (size_t)k * MODEL_NSTATE;
        memcpy(y, y - MODEL_NSTATE, MODEL_NSTATE * sizeof *y);
        /* each period from t = 0: the model is T_c-periodic (MODEL.md §6) */
        st = integ_run(ws, &m, &cfg->run, 0.0, y, Tc, NULL, NULL, y, NULL, NULL, err, errlen);
    }
    if (st == GS_OK) {
        double scale[MODEL_NSTATE], best = INFINITY;
        int kbest = 0;
        tolerance_scales(&m, scale);
        for (int k = 0; k + p <= periods; k++) {
            double d = 0;
            for (int i = 0; i < MODEL_NSTATE; i++) {
                const int q = i % MODEL_DOF;
                if (q == Q_ZP || q == Q_ZG) continue;
                d = fmax(d, fabs(pts[(size_t)(k + p) * MODEL_NSTATE + i] - pts[(size_t)k * MODEL_NSTATE + i]) / scale[i]);
            }
            if (d < best) best = d, kbest = k;
        }
        memcpy(s, pts + (size_t)kbest * MODEL_NSTATE, MODEL_NSTATE * sizeof *s);
        if (distance) *distance = best;
    }
    integ_workspace_free(ws);
    free(pts);
    return st;
}

gs_status shoot_start_hbm(const gs_config *cfg, int p, double *s, char *err, size_t errlen)
{
    gs_config c = *cfg;
    if (c.model.torque_fluct != 0.0) {
        c.hbm.base = HBM_BASE_SHAFT;
    } else {
        c.hbm.base = HBM_BASE_MESH;
        c.hbm.subharmonic = p;
        if (c.hbm.harmonics < p) c.hbm.harmonics = p;
    }
    c.hbm.from = c.hbm.to = NAN;
    hbm_problem *hp = NULL;
    gs_status st = hbm_create(&hp, &c, err, errlen);
    double *X = NULL;
    if (st == GS_OK && !(X = calloc(hbm_size(hp), sizeof *X))) st = gs_fail(err, errlen, GS_ERR_NOMEM, "hbm: out of memory");
    hbm_solve_info info;
    if (st == GS_OK) st = hbm_solve_cold(hp, X, &info, err, errlen);
    if (st == GS_OK) hbm_state(hp, X, 0.0, s);
    free(X);
    hbm_free(hp);
    return st;
}

gs_status shoot_start_config(const gs_config *cfg, int p, double *s, char *label, size_t n, char *err, size_t errlen)
{
    switch (cfg->shoot.start) {
    case SHOOT_START_RECURRENCE: {
        double dist = NAN;
        const gs_status st = shoot_start_recurrence(cfg, p, cfg->shoot.recurrence_periods, s, &dist, err, errlen);
        snprintf(label, n, "close return (%.3g)", dist);
        return st;
    }
    case SHOOT_START_HBM:
        snprintf(label, n, "harmonic balance");
        return shoot_start_hbm(cfg, p, s, err, errlen);
    default:
        snprintf(label, n, "transient from rest");
        return shoot_start_transient(cfg, NULL, s, err, errlen);
    }
}
