/* observe.c — MODEL.md §8 observables on the continuous solution. */
#include "observe.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

const char *const observe_channel_names[OBS_COUNT] = {
    "y_p", "z_p", "y_g", "z_g", "x", "delta_y",
    "v_y_p", "v_z_p", "v_y_g", "v_z_g", "v_x", "v_delta_y",
};

static const char *const regime_names[] = {"no_backlash", "no_impact", "single_sided", "double_sided"};

const char *observe_regime_name(contact_regime r) { return regime_names[r]; }

void observe_channels(const gear_model *m, double t, const double *s, double *ch, double *F_y)
{
    double dy, dyr;
    model_mesh_deflection(m, t, s, &dy, &dyr);
    for (int i = 0; i < MODEL_DOF; i++) {
        ch[OBS_YP + i] = s[i];
        ch[OBS_V_YP + i] = s[MODEL_DOF + i];
    }
    ch[OBS_DELTA_Y] = dy;
    ch[OBS_V_DELTA_Y] = dyr;
    if (F_y) *F_y = model_mesh_stiffness(m, t) * m->cos_beta * model_dead_zone(dy, m->d.h_y) + m->cc * dyr;
}

gs_status observe_init(observer *o, const gear_model *m, double t_from, double t_to,
                       int samples_per_period, double poincare_period, char *err, size_t errlen)
{
    memset(o, 0, sizeof *o);
    o->m = m;
    o->t_from = t_from;
    o->t_to = t_to;
    for (int c = 0; c < OBS_COUNT; c++) {
        o->min[c] = INFINITY;
        o->max[c] = -INFINITY;
    }
    o->F_y_max = -INFINITY;
    const double span = t_to - t_from;
    if (samples_per_period > 0) {
        o->sample_dt = m->d.mesh_period / samples_per_period;
        /* samples at t_from + k dt, k = 0 … N−1: the window's end is left out so that a
         * window of whole periods is exactly periodic for the spectrum */
        o->cap_samples = (size_t)floor(span / o->sample_dt + 1e-9);
        if (o->cap_samples == 0) o->cap_samples = 1;
        if (o->cap_samples > 50000000)
            return gs_fail(err, errlen, GS_ERR_INPUT, "samples_per_period: the window would hold %zu samples", o->cap_samples);
        o->samples = malloc(o->cap_samples * OBS_TS_COLS * sizeof *o->samples);
        if (!o->samples) return gs_fail(err, errlen, GS_ERR_NOMEM, "time-history buffer: out of memory");
    }
    if (poincare_period > 0) {
        o->poincare_period = poincare_period;
        /* both ends of a window of whole periods are stroboscopic points */
        o->cap_poincare = (size_t)floor(span / poincare_period + 1e-9) + 1;
        o->poincare = malloc(o->cap_poincare * OBS_PC_COLS * sizeof *o->poincare);
        if (!o->poincare) {
            observe_free(o);
            return gs_fail(err, errlen, GS_ERR_NOMEM, "Poincaré buffer: out of memory");
        }
    }
    return GS_OK;
}

void observe_free(observer *o)
{
    free(o->samples);
    free(o->poincare);
    o->samples = o->poincare = NULL;
}

static void take_extremes(observer *o, const double *ch, double F_y)
{
    for (int c = 0; c < OBS_COUNT; c++) {
        if (ch[c] < o->min[c]) o->min[c] = ch[c];
        if (ch[c] > o->max[c]) o->max[c] = ch[c];
    }
    if (F_y > o->F_y_max) o->F_y_max = F_y;
}

/* Channel values at t on the dense solution. */
static int eval_at(const observer *o, const integ_workspace *ws, double t, double *s, double *ch, double *F_y)
{
    if (integ_dense_state(ws, t, s) != GS_OK) return -1;
    observe_channels(o->m, t, s, ch, F_y);
    return 0;
}

/* The velocity of displacement channel c changes sign on [ta, tb] (va, vb): locate its
 * root by the Illinois variant of regula falsi and fold the extremum in. */
static int refine_extremum(observer *o, const integ_workspace *ws, int c, double ta, double va, double tb, double vb)
{
    double s[MODEL_NSTATE], ch[OBS_COUNT], F_y;
    double t = ta;
    int side = 0;
    for (int it = 0; it < 60 && tb - ta > 1e-15 * fabs(tb); it++) {
        t = (ta * vb - tb * va) / (vb - va);
        if (!(t > ta && t < tb)) t = 0.5 * (ta + tb);
        if (eval_at(o, ws, t, s, ch, &F_y)) return -1;
        const double v = ch[c + OBS_V_YP];
        if (v == 0.0) break;
        if ((v > 0) == (va > 0)) {
            ta = t, va = v;
            if (side == -1) vb *= 0.5;
            side = -1;
        } else {
            tb = t, vb = v;
            if (side == 1) va *= 0.5;
            side = 1;
        }
    }
    if (eval_at(o, ws, t, s, ch, &F_y)) return -1;
    take_extremes(o, ch, F_y);
    return 0;
}

static int take_samples(observer *o, const integ_workspace *ws, double t0, double t1)
{
    double s[MODEL_NSTATE], ch[OBS_COUNT], F_y;
    while (o->next_sample < o->cap_samples) {
        const double ts = o->t_from + (double)o->next_sample * o->sample_dt;
        if (ts > t1) break;
        if (eval_at(o, ws, fmax(ts, t0), s, ch, &F_y)) return -1;
        double *row = o->samples + o->n_samples * OBS_TS_COLS;
        row[0] = ts;
        memcpy(row + 1, s, MODEL_NSTATE * sizeof *s);
        row[1 + MODEL_NSTATE] = ch[OBS_DELTA_Y];
        row[2 + MODEL_NSTATE] = F_y;
        o->n_samples++;
        o->next_sample++;
    }
    while (o->next_poincare < o->cap_poincare) {
        const double tp = o->t_from + (double)o->next_poincare * o->poincare_period;
        if (tp > t1) break;
        if (eval_at(o, ws, fmax(tp, t0), s, ch, NULL)) return -1;
        double *row = o->poincare + o->n_poincare * OBS_PC_COLS;
        row[0] = tp;
        memcpy(row + 1, s, MODEL_NSTATE * sizeof *s);
        row[1 + MODEL_NSTATE] = ch[OBS_DELTA_Y];
        o->n_poincare++;
        o->next_poincare++;
    }
    return 0;
}

int observe_segment(void *ctx, const integ_workspace *ws, double t0, double t1, const double *s1)
{
    observer *o = ctx;
    (void)s1;
    if (t1 < o->t_from || t0 >= o->t_to) return 0;
    if (take_samples(o, ws, t0, t1)) return -1;
    const double a = fmax(t0, o->t_from), b = fmin(t1, o->t_to);
    if (!(b > a)) return 0;

    /* 3-point Gauss–Legendre on [a, b], plus both ends for the extrema */
    static const double gx[3] = {-0.7745966692414834, 0.0, 0.7745966692414834};
    static const double gw[3] = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};
    const double half = 0.5 * (b - a), mid = 0.5 * (a + b);
    double tp[5] = {a, mid + half * gx[0], mid, mid + half * gx[2], b};
    double ch[5][OBS_COUNT], F[5], s[MODEL_NSTATE];
    for (int k = 0; k < 5; k++) {
        if (eval_at(o, ws, tp[k], s, ch[k], &F[k])) return -1;
        take_extremes(o, ch[k], F[k]);
    }
    for (int g = 0; g < 3; g++)
        for (int c = 0; c < OBS_COUNT; c++) {
            o->sum[c] += half * gw[g] * ch[g + 1][c];
            o->sumsq[c] += half * gw[g] * ch[g + 1][c] * ch[g + 1][c];
        }
    o->covered += b - a;
    /* extrema of the displacements between the evaluation points */
    for (int k = 0; k < 4; k++)
        for (int c = 0; c < OBS_DISPLACEMENTS; c++) {
            const double va = ch[k][c + OBS_V_YP], vb = ch[k + 1][c + OBS_V_YP];
            if ((va > 0 && vb < 0) || (va < 0 && vb > 0))
                if (refine_extremum(o, ws, c, tp[k], va, tp[k + 1], vb)) return -1;
        }
    return 0;
}

void observe_result(const observer *o, obs_result *r)
{
    memset(r, 0, sizeof *r);
    r->t_from = o->t_from;
    r->t_to = o->t_to;
    const double T = o->covered > 0 ? o->covered : NAN;
    for (int c = 0; c < OBS_COUNT; c++) {
        obs_stat *st = &r->stat[c];
        st->mean = o->sum[c] / T;
        st->rms = sqrt(o->sumsq[c] / T);
        st->min = o->min[c];
        st->max = o->max[c];
        st->p2p = o->max[c] - o->min[c];
    }
    r->F_y_max = o->F_y_max;
    r->force_ratio = o->m->d.F0 > 0 ? o->F_y_max / o->m->d.F0 : NAN;
    const double h_y = o->m->d.h_y, dmin = o->min[OBS_DELTA_Y];
    if (h_y == 0.0)
        r->regime = REGIME_NO_BACKLASH;
    else if (dmin > h_y)
        r->regime = REGIME_NO_IMPACT;
    else if (dmin >= -h_y)
        r->regime = REGIME_SINGLE_SIDED;
    else
        r->regime = REGIME_DOUBLE_SIDED;
}
