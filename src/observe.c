/* observe.c — MODEL.md §8 observables on the continuous solution. */
#include "observe.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "lanes.h"

/* The names of the five coordinates and of their velocities in state order (MODEL.md §2):
 * the one list that every column header, the manifest and the plots take their names from. */
#define POSITION_NAMES "y_p", "z_p", "y_g", "z_g", "x"
#define VELOCITY_NAMES "v_y_p", "v_z_p", "v_y_g", "v_z_g", "v_x"

const char *const observe_channel_names[OBS_COUNT] = {POSITION_NAMES, "delta_y", VELOCITY_NAMES, "v_delta_y"};
const char *const observe_ts_names[OBS_TS_COLS] = {"t", POSITION_NAMES, VELOCITY_NAMES, "delta_y", "F_y"};

static const char *const regime_names[] = {"no_backlash", "no_impact", "single_sided", "double_sided"};

const char *observe_regime_name(contact_regime r) { return regime_names[r]; }

/* The channels at one state, with sin ω_m t and cos ω_m t given (F_y may be NULL). */
static void channels_trig(const gear_model *m, double t, double sin_wt, double cos_wt, const double *s, double *ch,
                          double *F_y)
{
    double dy, dyr;
    const double F = model_mesh_force_trig(m, t, sin_wt, cos_wt, s, &dy, &dyr);
    if (F_y) *F_y = F;
    for (int i = 0; i < MODEL_DOF; i++) {
        ch[OBS_YP + i] = s[i];
        ch[OBS_V_YP + i] = s[MODEL_DOF + i];
    }
    ch[OBS_DELTA_Y] = dy;
    ch[OBS_V_DELTA_Y] = dyr;
}

/* sin and cos of a small angle d (|d| ≤ 0.5: Taylor series to the 15th/16th power,
 * below 1e-16 of the result; larger angles by the library). */
static void small_angle(double d, double *sin_d, double *cos_d)
{
    if (!(fabs(d) <= 0.5)) {
        *sin_d = sin(d);
        *cos_d = cos(d);
        return;
    }
    const double q = d * d;
    /* nested: 1 − q/(2·3) (1 − q/(4·5) (…)), the reciprocals folded at compile time */
    *sin_d = d * (1 - q * (1.0 / 6) *
                          (1 - q * (1.0 / 20) *
                                   (1 - q * (1.0 / 42) * (1 - q * (1.0 / 72) * (1 - q * (1.0 / 110) * (1 - q * (1.0 / 156)))))));
    *cos_d = 1 - q * 0.5 *
                     (1 - q * (1.0 / 12) *
                              (1 - q * (1.0 / 30) *
                                       (1 - q * (1.0 / 56) *
                                                (1 - q * (1.0 / 90) * (1 - q * (1.0 / 132) * (1 - q * (1.0 / 182)))))));
}

void observe_channels(const gear_model *m, double t, const double *s, double *ch, double *F_y)
{
    const double wt = m->d.omega_m * t;
    channels_trig(m, t, sin(wt), cos(wt), s, ch, F_y);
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
        if (o->cap_samples > RUN_MAX_SAMPLES)
            return gs_fail(err, errlen, GS_ERR_INPUT, "samples_per_period: the window would hold %zu samples", o->cap_samples);
        o->samples = malloc(o->cap_samples * OBS_TS_COLS * sizeof *o->samples);
        if (!o->samples) return gs_fail(err, errlen, GS_ERR_NOMEM, "time-history buffer: out of memory");
    }
    if (poincare_period > 0) {
        o->poincare_period = poincare_period;
        /* both ends of a window of whole periods are stroboscopic points */
        o->cap_poincare = (size_t)floor(span / poincare_period + 1e-9) + 1;
        if (o->cap_poincare > RUN_MAX_POINCARE) {
            observe_free(o);
            return gs_fail(err, errlen, GS_ERR_INPUT, "the window would hold %zu stroboscopic points (at most %d)",
                           o->cap_poincare, RUN_MAX_POINCARE);
        }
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

/* Channel values at t on the dense solution. */
static int eval_at(const observer *o, const integ_workspace *ws, double t, double *s, double *ch, double *F_y)
{
    if (integ_dense_state(ws, t, s) != GS_OK) return -1;
    observe_channels(o->m, t, s, ch, F_y);
    return 0;
}

/* Displacement channel c (a coordinate or δ_y) and its rate at t: all a root search
 * needs, from the coordinates it involves only. */
static void channel_at(const observer *o, const integ_workspace *ws, int c, double t, double *value, double *rate)
{
    if (c < MODEL_DOF) {
        integ_dense_coordinate(ws, c, t, value, rate);
        return;
    }
    double s[MODEL_NSTATE] = {0};
    static const int used[3] = {Q_YP, Q_YG, Q_X}; /* δ_y of MODEL.md §5 */
    for (int k = 0; k < 3; k++) integ_dense_coordinate(ws, used[k], t, &s[used[k]], &s[MODEL_DOF + used[k]]);
    model_mesh_deflection(o->m, t, s, value, rate);
}

/* The velocity of displacement channel c changes sign on [ta, tb] (va, vb): locate its
 * root by the Illinois variant of regula falsi and fold the extremum of c in.  The root
 * is wanted to 1e-9 of the step: the value's error is of the square of that. */
static int refine_extremum(observer *o, const integ_workspace *ws, int c, double ta, double va, double tb, double vb)
{
    const double t_tol = 1e-9 * integ_segment_length(ws);
    double t = ta, x, v;
    int side = 0;
    for (int it = 0; it < 60 && tb - ta > t_tol; it++) {
        t = (ta * vb - tb * va) / (vb - va);
        if (!(t > ta && t < tb)) t = 0.5 * (ta + tb);
        channel_at(o, ws, c, t, &x, &v);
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
    channel_at(o, ws, c, t, &x, &v);
    if (x < o->min[c]) o->min[c] = x;
    if (x > o->max[c]) o->max[c] = x;
    return 0;
}

/* The mesh force at t on the dense solution. */
static int force_at(const observer *o, const integ_workspace *ws, double t, double *F_y)
{
    double s[MODEL_NSTATE];
    if (integ_dense_state(ws, t, s) != GS_OK) return -1;
    *F_y = model_mesh_force(o->m, t, s, NULL, NULL);
    return 0;
}

/* F_y's largest value on [ta, tb] by golden-section search (to 1e-9 of the step), folded
 * into F_y_max.  Called only where a sampled value has just raised F_y_max: after the
 * first periods of a window the samples no longer beat the refined maximum, so this is
 * rare. */
static int refine_force_max(observer *o, const integ_workspace *ws, double ta, double tb)
{
    static const double g = 0.6180339887498949; /* (√5 − 1)/2 */
    const double t_tol = 1e-9 * integ_segment_length(ws);
    double x1 = tb - g * (tb - ta), x2 = ta + g * (tb - ta), f1, f2;
    if (force_at(o, ws, x1, &f1) || force_at(o, ws, x2, &f2)) return -1;
    for (int it = 0; it < 80 && tb - ta > t_tol; it++) {
        if (f1 >= f2) {
            tb = x2, x2 = x1, f2 = f1;
            x1 = tb - g * (tb - ta);
            if (force_at(o, ws, x1, &f1)) return -1;
        } else {
            ta = x1, x1 = x2, f1 = f2;
            x2 = ta + g * (tb - ta);
            if (force_at(o, ws, x2, &f2)) return -1;
        }
    }
    const double f = f1 > f2 ? f1 : f2;
    if (f > o->F_y_max) o->F_y_max = f;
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

/* The five evaluation points of a segment [a, b]: both ends and the 3-point Gauss–Legendre
 * nodes.  A segment's start is the last one's end: those values (folded in then) are kept
 * (*have_start), and sin/cos ω_m t come from the library at the ends and are rotated from
 * the start inside, so the observer's trigonometry is one pair per step. */
typedef struct {
    double t[5];
    double ch[5][OBS_COUNT];
    double F[5];
    double half;      /* (b − a)/2 */
    int have_start;   /* point 0 is the previous segment's end */
} segment_points;

static const double gauss_x[3] = {-0.7745966692414834, 0.0, 0.7745966692414834};
static const double gauss_w[3] = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};

static int evaluate_points(observer *o, const integ_workspace *ws, double a, double b, segment_points *p)
{
    const double half = 0.5 * (b - a), mid = 0.5 * (a + b);
    p->half = half;
    p->t[0] = a, p->t[1] = mid + half * gauss_x[0], p->t[2] = mid, p->t[3] = mid + half * gauss_x[2], p->t[4] = b;
    double s[MODEL_NSTATE];
    const double w = o->m->d.omega_m;
    double sin_a, cos_a;
    p->have_start = o->have_end && o->end_t == a;
    if (p->have_start) {
        memcpy(p->ch[0], o->end_ch, sizeof p->ch[0]);
        p->F[0] = o->end_F_y;
        sin_a = o->end_sin;
        cos_a = o->end_cos;
    } else {
        sin_a = sin(w * a);
        cos_a = cos(w * a);
    }
    for (int k = p->have_start; k < 5; k++) {
        double sin_t, cos_t;
        if (k == 0) {
            sin_t = sin_a, cos_t = cos_a;
        } else if (k == 4) {
            sin_t = sin(w * b), cos_t = cos(w * b);
        } else {
            double sd, cd;
            small_angle(w * (p->t[k] - a), &sd, &cd);
            sin_t = sin_a * cd + cos_a * sd;
            cos_t = cos_a * cd - sin_a * sd;
        }
        if (integ_dense_state(ws, p->t[k], s) != GS_OK) return -1;
        channels_trig(o->m, p->t[k], sin_t, cos_t, s, p->ch[k], &p->F[k]);
        if (k == 4) o->end_sin = sin_t, o->end_cos = cos_t;
    }
    return 0;
}

/* The force's maximum: the largest sample, refined around it when it beats the window's
 * so far (the maximum of F_y is not at an extremum of δ_y: k_m(t) and the damping term
 * move it). */
static int fold_force_max(observer *o, const integ_workspace *ws, const segment_points *p)
{
    int k_max = 0;
    for (int k = 1; k < 5; k++)
        if (p->F[k] > p->F[k_max]) k_max = k;
    const int pending = p->have_start && o->force_max_at_end;
    o->force_max_at_end = 0;
    if (p->F[k_max] > o->F_y_max || (pending && k_max == 0)) {
        /* a largest sample at the segment's end may sit beside a maximum in the next
         * segment: that one searches its own side too */
        if (p->F[k_max] > o->F_y_max) o->F_y_max = p->F[k_max];
        o->force_max_at_end = k_max == 4;
        if (refine_force_max(o, ws, p->t[k_max > 0 ? k_max - 1 : 0], p->t[k_max < 4 ? k_max + 1 : 4])) return -1;
    }
    return 0;
}

/* One pass over the channels: the new points' extrema, and the quadrature of the mean and
 * the mean square.  With lanes (lanes.h) two channels at a time: each sees the same
 * operations in the same order as below. */
static void fold_channels(observer *o, const segment_points *p)
{
    const double half = p->half;
#ifdef LANES
    _Static_assert(OBS_COUNT % 2 == 0, "channels in pairs of lanes");
    const v2d h = splat2(half), w0 = splat2(gauss_w[0]), w1 = splat2(gauss_w[1]), w2 = splat2(gauss_w[2]);
    for (int c = 0; c < OBS_COUNT; c += 2) {
        v2d lo = ld2(o->min + c), hi = ld2(o->max + c);
        for (int k = p->have_start; k < 5; k++) {
            const v2d v = ld2(p->ch[k] + c);
            lo = min2(v, lo);
            hi = max2(v, hi);
        }
        st2(o->min + c, lo);
        st2(o->max + c, hi);
        const v2d y1 = ld2(p->ch[1] + c), y2 = ld2(p->ch[2] + c), y3 = ld2(p->ch[3] + c);
        st2(o->sum + c, ld2(o->sum + c) + h * (w0 * y1 + w1 * y2 + w2 * y3));
        st2(o->sumsq + c, ld2(o->sumsq + c) + h * (w0 * y1 * y1 + w1 * y2 * y2 + w2 * y3 * y3));
    }
#else
    for (int c = 0; c < OBS_COUNT; c++) {
        double lo = o->min[c], hi = o->max[c];
        for (int k = p->have_start; k < 5; k++) {
            const double v = p->ch[k][c];
            lo = v < lo ? v : lo;
            hi = v > hi ? v : hi;
        }
        o->min[c] = lo;
        o->max[c] = hi;
        const double y1 = p->ch[1][c], y2 = p->ch[2][c], y3 = p->ch[3][c];
        o->sum[c] += half * (gauss_w[0] * y1 + gauss_w[1] * y2 + gauss_w[2] * y3);
        o->sumsq[c] += half * (gauss_w[0] * y1 * y1 + gauss_w[1] * y2 * y2 + gauss_w[2] * y3 * y3);
    }
#endif
}

/* Extrema of the displacements between the evaluation points: where a velocity changes
 * sign (an end at exactly 0 is an extremum there, folded in already). */
static int fold_inner_extrema(observer *o, const integ_workspace *ws, const segment_points *p)
{
#ifdef LANES
    /* most segments have none: all products at once, two channels a lane pair */
    _Static_assert(OBS_DISPLACEMENTS % 2 == 0, "channels in pairs of lanes");
    v2l change = {0, 0};
    for (int k = 0; k < 4; k++)
        for (int c = 0; c < OBS_DISPLACEMENTS; c += 2)
            change |= ld2(p->ch[k] + c + OBS_V_YP) * ld2(p->ch[k + 1] + c + OBS_V_YP) < splat2(0.0);
    if (!(change[0] | change[1])) return 0;
#endif
    for (int k = 0; k < 4; k++)
        for (int c = 0; c < OBS_DISPLACEMENTS; c++) {
            const double va = p->ch[k][c + OBS_V_YP], vb = p->ch[k + 1][c + OBS_V_YP];
            if (va * vb < 0.0)
                if (refine_extremum(o, ws, c, p->t[k], va, p->t[k + 1], vb)) return -1;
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

    segment_points p;
    if (evaluate_points(o, ws, a, b, &p) || fold_force_max(o, ws, &p)) return -1;
    o->have_end = 1;
    o->end_t = b;
    memcpy(o->end_ch, p.ch[4], sizeof o->end_ch);
    o->end_F_y = p.F[4];
    fold_channels(o, &p);
    o->covered += b - a;
    return fold_inner_extrema(o, ws, &p);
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
