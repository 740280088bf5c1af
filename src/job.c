/* job.c — one integration with its observer, and the stroboscopic analysis of issue 3.
 *
 * Every job integrates from t = 0 (rest, MODEL.md §6, or a given state) through a
 * transient into a recording window and folds the window into an observer (observe.h).
 * Around the observer sits one segment callback (job_segment) that also
 *  - samples y_p uniformly over the window, only to find the dominant spectral line
 *    (f_dom_order; resolution 1/window, i.e. mesh_period/window in mesh orders);
 *  - with `transient = auto`, samples the state once per mesh period during the
 *    transient and ends it as soon as the orbit repeats: the last
 *    poincare_lag_samples_needed(p, n_sub) samples (n_sub = T/T_mesh mesh periods per
 *    stroboscopic period T = run_poincare_period) agree with the ones p·n_sub samples
 *    before, i.e. the whole orbit of the last p stroboscopic periods repeats the p before
 *    it, not one point per period, for some p ≤ 32, within settle_tol of the response's
 *    size and no longer converging (the test of poincare.h; sizes are the peak-to-peak
 *    of the displacements, and separately of the velocities, over the samples' time
 *    span, the floor 100 times the solver's absolute tolerance).  Meanwhile a candidate
 *    window follows the solution from the latest whole common period; when the test
 *    passes, the candidate becomes the window if it started inside the span the test
 *    has just found to repeat (otherwise the window starts at the next common period),
 *    so every excitation is at phase zero at the window's start and at the job's end
 *    (MODEL.md §6: continuation hands the final state on).  The window lasts
 *    record_periods common periods and never starts before settle_min_periods
 *    stroboscopic periods.  Without a repeat by t_end it starts at the first whole
 *    common period at or after t_end (the cap).
 * The window's own Poincaré samples give `period` with the stroboscopic test of
 * poincare.h and the same tolerance; a window too short to show the period the transient
 * settled on keeps that period if its samples go on repeating with it.  So a job that
 * settled is (to rounding) reported with the period it settled on, and one that hit the
 * cap is reported aperiodic unless it repeats in the window.
 *
 * `transient = fixed` integrates exactly as before (same solver calls, same window); the
 * callback only reads the dense solution, which does not change the integration.
 */
#include "job.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "poincare.h"
#include "spectrum.h"
#include "tolerance.h"

/* settle history: the last mesh-period samples, each with the range of the state since
 * the one before; enough for poincare_lag_samples_needed(p, n_sub) up to p = 11 with a
 * 45-tooth pinion's shaft period (n_sub = 45), up to 32 with the mesh period */
enum { SETTLE_KEEP = 1024, SETTLE_COLS = 3 * MODEL_NSTATE };
/* q-differences shrinking to below this fraction over the history: still collapsing */
#define SETTLE_SHRINK 0.9

typedef struct {
    const gear_model *m;
    const job_options *opt;
    observer *obs;
    int auto_mode;
    int recording;              /* the window has been placed (always, for fixed) */
    int candidate;              /* before that: a candidate window is following the solution */
    double win_from, win_to;
    /* y_p samples of the window for the spectrum */
    double yp_dt;
    size_t yp_cap, yp_n;
    double *yp;
    /* transient = auto */
    double T_s, T_c, T_m;       /* stroboscopic, common and mesh period */
    int n_sub;                  /* mesh periods per stroboscopic period */
    long n_common;              /* mesh periods per common period */
    double win_len;             /* record_periods · T_c */
    double cap_from;            /* window start if the map never repeats */
    long k_next, k_min;         /* next mesh-period sample; first one tested */
    double rel_tol, abs_floor[MODEL_NSTATE];
    size_t n_hist;
    double hist[2 * SETTLE_KEEP][SETTLE_COLS];
    double cur_lo[MODEL_NSTATE], cur_hi[MODEL_NSTATE];
    double hist_lo[MODEL_NSTATE], hist_hi[MODEL_NSTATE]; /* range of the state over the history */
    int settled_period;         /* 0 while not settled */
    /* where the job ends (auto: the window's end, on the dense solution) */
    int have_end;
    double s_end[MODEL_NSTATE];
    char err[256];
} job_ctx;

/* Displacements (group 0) share one size, velocities (group 1) another. */
static const int state_group[MODEL_NSTATE] = {0, 0, 0, 0, 0, 1, 1, 1, 1, 1};

/* The absolute floor of the repeat tolerances: 100 times the solver's absolute
 * tolerance of each state (tolerance.h, the one the integrator uses).  Successive
 * stroboscopic samples of a periodic response differ by the solver's error of one period,
 * so differences below this are noise, not a longer period; it only matters for
 * responses smaller than 100·atol/settle_tol. */
static void tolerance_floor(const gear_model *m, const run_options *r, double *floor_)
{
    tolerance_absolute(m, r, floor_);
    for (int i = 0; i < MODEL_NSTATE; i++) floor_[i] *= 100.0;
}

/* The first whole common period at or after t (1e-9 periods of slack for rounding). */
static double next_common(double t, double T_c)
{
    return ceil(t / T_c - 1e-9) * T_c;
}

static void widen(double *lo, double *hi, const double *s)
{
    for (int i = 0; i < MODEL_NSTATE; i++) {
        if (s[i] < lo[i]) lo[i] = s[i];
        if (s[i] > hi[i]) hi[i] = s[i];
    }
}

/* Tolerances for the last n history rows: sizes from the state's range over their span
 * (the ranges stored with rows 1 … n−1 cover the time from the first to the last). */
static void settle_tolerances(const job_ctx *c, size_t n, double *tol)
{
    const double(*rows)[SETTLE_COLS] = c->hist + (c->n_hist - n);
    double ext[MODEL_NSTATE];
    for (int i = 0; i < MODEL_NSTATE; i++) {
        double lo = INFINITY, hi = -INFINITY;
        for (size_t k = 1; k < n; k++) {
            const double a = rows[k][MODEL_NSTATE + i], b = rows[k][2 * MODEL_NSTATE + i];
            lo = a < lo ? a : lo;
            hi = b > hi ? b : hi;
        }
        ext[i] = hi - lo;
    }
    poincare_tolerances(&rows[0][0], n, SETTLE_COLS, 0, MODEL_NSTATE, ext, state_group, c->rel_tol,
                        c->abs_floor, tol);
}

/* The smallest p ≤ 32 with which the newest samples repeat (0: none): the mesh-period
 * samples at lag L = p·n_sub, i.e. the whole orbit of the last p stroboscopic periods
 * against the one before, not one point per period (poincare.h).  *near: the newest
 * sample is within tolerance of the one L before for some p (or the history is still too
 * short to tell) — the test may pass soon, so a candidate window is worth keeping. */
static int settle_test(const job_ctx *c, int *near)
{
    const size_t n_all = c->n_hist < SETTLE_KEEP ? c->n_hist : SETTLE_KEEP;
    *near = 1;
    if (n_all < poincare_lag_samples_needed(1, c->n_sub)) return 0;
    *near = 0;
    double tol_all[MODEL_NSTATE], tol[MODEL_NSTATE];
    /* the whole history's tolerances are the loosest (its range, kept as it grows): a
     * cheap necessary test on the newest pair first, the full test only for the p that
     * pass it */
    double ext[MODEL_NSTATE];
    for (int i = 0; i < MODEL_NSTATE; i++) ext[i] = c->hist_hi[i] - c->hist_lo[i];
    poincare_tolerances(c->hist[0], 0, SETTLE_COLS, 0, MODEL_NSTATE, ext, state_group, c->rel_tol, c->abs_floor,
                        tol_all);
    const double *last = c->hist[c->n_hist - 1];
    for (int p = 1; p <= POINCARE_MAX_PERIOD; p++) {
        const size_t need = poincare_lag_samples_needed(p, c->n_sub);
        const int L = p * c->n_sub;
        if ((size_t)L >= n_all) break;
        const double *back = c->hist[c->n_hist - 1 - (size_t)L];
        int ok = 1;
        for (int i = 0; i < MODEL_NSTATE && ok; i++) ok = fabs(last[i] - back[i]) <= tol_all[i];
        if (!ok) continue;
        *near = 1;
        if (need > n_all) continue;
        settle_tolerances(c, need, tol);
        if (!poincare_settled(c->hist[c->n_hist - need], need, SETTLE_COLS, 0, MODEL_NSTATE, tol, L)) continue;
        /* an orbit still collapsing onto a shorter period q | p (e.g. the slowly dying
         * alternation next to a flip bifurcation) repeats with p before it does with q:
         * over the samples just tested, the q-differences must have stopped shrinking
         * (over the whole history they always shrink: it starts in the transient) */
        int collapsing = 0;
        for (int q = 1; q < p && !collapsing; q++)
            if (p % q == 0)
                collapsing = poincare_shrink_ratio(c->hist[c->n_hist - need], need, SETTLE_COLS, 0, MODEL_NSTATE, tol,
                                                   q * c->n_sub) < SETTLE_SHRINK;
        if (!collapsing) return p;
    }
    return 0;
}

/* Follow the solution from t_from with a fresh observer and fresh spectrum samples: the
 * window's candidate start, until the settle test accepts it (see settle_segment). */
static int start_candidate(job_ctx *c, double t_from)
{
    c->win_from = t_from;
    c->win_to = t_from + c->win_len;
    c->yp_n = 0;
    c->candidate = 1;
    observe_free(c->obs);
    if (observe_init(c->obs, c->m, c->win_from, c->win_to, c->opt->samples_per_period, c->opt->poincare_period,
                     c->err, sizeof c->err) != GS_OK)
        return -1;
    return 0;
}

/* Place the window at t_from for good. */
static int start_window(job_ctx *c, double t_from)
{
    if (start_candidate(c, t_from)) return -1;
    c->recording = 1;
    return 0;
}

/* Append the sample s to the settle history with the state's range since the last one
 * (and keep the range of the whole history). */
static void history_push(job_ctx *c, const double *s)
{
    widen(c->cur_lo, c->cur_hi, s);
    if (c->n_hist == 2 * SETTLE_KEEP) {
        /* slide: keep the newest SETTLE_KEEP rows (amortised, one copy per SETTLE_KEEP
         * samples), and their range */
        memmove(c->hist, c->hist + SETTLE_KEEP, SETTLE_KEEP * sizeof c->hist[0]);
        c->n_hist = SETTLE_KEEP;
        for (int i = 0; i < MODEL_NSTATE; i++) c->hist_lo[i] = INFINITY, c->hist_hi[i] = -INFINITY;
        for (size_t r = 0; r < c->n_hist; r++) {
            widen(c->hist_lo, c->hist_hi, c->hist[r] + MODEL_NSTATE);
            widen(c->hist_lo, c->hist_hi, c->hist[r] + 2 * MODEL_NSTATE);
        }
    }
    double *row = c->hist[c->n_hist++];
    memcpy(row, s, MODEL_NSTATE * sizeof *s);
    memcpy(row + MODEL_NSTATE, c->cur_lo, sizeof c->cur_lo);
    memcpy(row + 2 * MODEL_NSTATE, c->cur_hi, sizeof c->cur_hi);
    widen(c->hist_lo, c->hist_hi, c->cur_lo);
    widen(c->hist_lo, c->hist_hi, c->cur_hi);
    memcpy(c->cur_lo, s, sizeof c->cur_lo);
    memcpy(c->cur_hi, s, sizeof c->cur_hi);
}

/* transient = auto, before the window: mesh-period samples on [t0, t1], the settle test
 * on each, and a candidate window restarted at every common period.  When the test passes
 * with period p at t_k, the last p stroboscopic periods [t_k − p·T, t_k] have just been
 * found to repeat the p before them: the candidate started at the last common period
 * boundary inside that span becomes the window (it has observed the solution since);
 * a boundary outside it (a common period longer than p·T) waits for the next one. */
static int settle_segment(job_ctx *c, const integ_workspace *ws, double t0, double t1, const double *s1)
{
    double s[MODEL_NSTATE];
    for (;;) {
        const long k = c->k_next;
        const double tk = (double)k * c->T_m;
        if (tk > t1 || tk > c->cap_from) break;
        if (integ_dense_state(ws, fmax(tk, t0), s) != GS_OK) {
            snprintf(c->err, sizeof c->err, "dense output failed at t = %.9g s", tk);
            return -1;
        }
        history_push(c, s);
        c->k_next++;
        int near = 1;
        if (k >= c->k_min && (c->settled_period = settle_test(c, &near)) > 0) {
            const double verified_from = tk - c->settled_period * c->T_s;
            /* (a window shorter than the span may have ended already: then the next) */
            if (c->candidate && c->win_from >= verified_from - 1e-9 * c->T_m && c->win_to >= tk) {
                c->recording = 1;
                return 0;
            }
            return start_window(c, next_common(tk, c->T_c));
        }
        /* a new candidate at each common period while the test is near passing (none
         * through a long aperiodic transient: the observer would cost a third more) */
        if (k > 0 && k % c->n_common == 0) {
            c->candidate = 0;
            if (near && start_candidate(c, (double)(k / c->n_common) * c->T_c)) return -1;
        }
    }
    widen(c->cur_lo, c->cur_hi, s1);
    if (t1 >= c->cap_from) return start_window(c, c->cap_from);
    return 0;
}

static int take_yp(job_ctx *c, const integ_workspace *ws, double t0, double t1)
{
    double s[MODEL_NSTATE];
    while (c->yp_n < c->yp_cap) {
        const double ts = c->win_from + (double)c->yp_n * c->yp_dt;
        if (ts > t1) break;
        if (integ_dense_state(ws, fmax(ts, t0), s) != GS_OK) {
            snprintf(c->err, sizeof c->err, "dense output failed at t = %.9g s", ts);
            return -1;
        }
        c->yp[c->yp_n++] = s[Q_YP];
    }
    return 0;
}

static int job_segment(void *ctx, const integ_workspace *ws, double t0, double t1, const double *s1)
{
    job_ctx *c = ctx;
    if (!c->recording && settle_segment(c, ws, t0, t1, s1)) return -1;
    /* the window, or before it is placed the candidate (clipped to its own start) */
    if (!c->recording && !c->candidate) return 0;
    int rc = observe_segment(c->obs, ws, t0, t1, s1);
    if (rc) {
        if (!c->err[0]) snprintf(c->err, sizeof c->err, "observer failed on [%.9g, %.9g] s", t0, t1);
        return rc;
    }
    if (c->yp && t1 >= c->win_from && take_yp(c, ws, t0, t1)) return -1;
    if (c->auto_mode && c->recording && t1 >= c->win_to) {
        /* end exactly at the window's end (a whole common period), not at the step's */
        if (integ_dense_state(ws, c->win_to, c->s_end) != GS_OK) {
            snprintf(c->err, sizeof c->err, "dense output failed at t = %.9g s", c->win_to);
            return -1;
        }
        c->have_end = 1;
        return 1;
    }
    return 0;
}

/* Dominant line of y_p over the window, in mesh orders (NaN without samples): from the
 * observer's time history when it keeps one, else from job_segment's own y_p samples. */
static gs_status dominant_order(const job_ctx *c, double *order, char *err, size_t errlen)
{
    *order = NAN;
    const observer *o = c->obs;
    const int own = o->n_samples == 0;
    const size_t n = own ? c->yp_n : o->n_samples;
    if (n < 4) return GS_OK;
    const int col = own ? 0 : 1 + Q_YP;
    spectrum sp;
    gs_status st = own ? spectrum_compute(c->yp, n, 1, &col, 1, c->yp_dt, &sp, err, errlen)
                       : spectrum_compute(o->samples, n, OBS_TS_COLS, &col, 1, o->sample_dt, &sp, err, errlen);
    if (st != GS_OK) return st;
    const size_t line = spectrum_dominant(&sp, 0);
    if (line > 0) *order = (double)line * sp.df / (c->m->d.omega_m / (2.0 * M_PI));
    spectrum_free(&sp);
    return GS_OK;
}

/* Period of the window's Poincaré samples, judged as the settle test judges (−1 without).
 * A window too short to show the period the transient settled on (fewer than
 * max(3p, p+7) samples, e.g. p = 20 in a window of 40) keeps that period as long as the
 * window's samples go on repeating with it: the settle test saw its 3p samples just
 * before, with the same stroboscopic period.  floor_: the absolute floor of the repeat
 * tolerances (tolerance_floor). */
static int window_period(const gs_config *cfg, const double *floor_, const observer *o, int settled, double T_s)
{
    if (o->n_poincare == 0) return -1;
    double ext[MODEL_NSTATE], tol[MODEL_NSTATE];
    for (int i = 0; i < MODEL_DOF; i++) {
        ext[i] = o->max[OBS_YP + i] - o->min[OBS_YP + i];
        ext[MODEL_DOF + i] = o->max[OBS_V_YP + i] - o->min[OBS_V_YP + i];
    }
    poincare_tolerances(o->poincare, o->n_poincare, OBS_PC_COLS, 1, MODEL_NSTATE, ext, state_group,
                        cfg->run.settle_tol, floor_, tol);
    const int p = poincare_period(o->poincare, o->n_poincare, OBS_PC_COLS, 1, MODEL_NSTATE, tol, POINCARE_MAX_PERIOD);
    if (p <= 0 && settled > 0 && o->n_poincare < poincare_samples_needed(settled) &&
        fabs(o->poincare_period - T_s) <= 1e-12 * T_s &&
        (o->n_poincare <= (size_t)settled ||
         poincare_repeats(o->poincare, o->n_poincare, OBS_PC_COLS, 1, MODEL_NSTATE, tol, settled)))
        return settled;
    return p;
}

gs_status job_run(integ_workspace *ws, const gs_config *cfg, const double *s0,
                  const job_options *opt, job_output *out)
{
    memset(out, 0, sizeof *out);
    out->period = -1;
    out->f_dom_order = NAN;
    gs_status st = model_init(&out->model, &cfg->model, out->message, sizeof out->message);
    if (st != GS_OK) return out->status = st;
    const gear_derived *d = &out->model.d;
    const run_options *r = &cfg->run;
    job_ctx *c = calloc(1, sizeof *c);
    if (!c) return out->status = gs_fail(out->message, sizeof out->message, GS_ERR_NOMEM, "job: out of memory");
    c->m = &out->model;
    c->opt = opt;
    c->obs = &out->observer;
    c->auto_mode = r->transient == TRANSIENT_AUTO;
    tolerance_floor(c->m, r, c->abs_floor);

    double t_from, t_to, t_stop;
    if (c->auto_mode) {
        if (!(r->record_periods > 0)) {
            st = gs_fail(out->message, sizeof out->message, GS_ERR_INPUT,
                         "record_periods: transient = auto needs the window in common periods (record_periods > 0)");
            goto done;
        }
        c->T_s = run_poincare_period(r, d);
        c->T_c = d->common_period;
        c->T_m = d->mesh_period;
        /* every stroboscopic period is a whole number of mesh periods (MODEL.md §2) */
        c->n_sub = (int)lround(c->T_s / c->T_m);
        if (c->n_sub < 1) c->n_sub = 1;
        c->n_common = lround(c->T_c / c->T_m);
        if (c->n_common < 1) c->n_common = 1;
        c->win_len = r->record_periods * c->T_c;
        c->cap_from = next_common(r->t_end, c->T_c);
        /* no test before the first common period at or after settle_min_periods
         * stroboscopic periods: then every candidate the test can accept starts there or
         * later */
        c->k_min = lround(next_common(r->settle_min_periods * c->T_s, c->T_c) / c->T_m);
        c->rel_tol = r->settle_tol;
        const double *start = s0 ? s0 : (const double[MODEL_NSTATE]){0};
        memcpy(c->cur_lo, start, sizeof c->cur_lo);
        memcpy(c->cur_hi, start, sizeof c->cur_hi);
        for (int i = 0; i < MODEL_NSTATE; i++) c->hist_lo[i] = INFINITY, c->hist_hi[i] = -INFINITY;
        /* the window's start is not known yet: the first candidate starts at t = 0 */
        t_from = 0.0;
        t_to = c->win_len;
        t_stop = c->cap_from + c->win_len;
        c->win_from = t_from;
        c->win_to = t_to;
        c->candidate = 1;
    } else {
        run_window(r, d, &t_from, &t_to);
        t_stop = t_to;
        c->recording = 1;
        c->win_from = t_from;
        c->win_to = t_to;
    }
    out->transient_s = t_from;
    st = observe_init(&out->observer, &out->model, t_from, t_to, opt->samples_per_period, opt->poincare_period,
                      out->message, sizeof out->message);
    if (st != GS_OK) goto done;

    /* y_p at the run's samples_per_period per mesh period, for f_dom_order only, unless
     * the observer keeps a time history anyway (then its samples serve); the window's
     * end is left out so that a window of whole periods is exactly periodic */
    c->yp_dt = d->mesh_period / (r->samples_per_period > 0 ? r->samples_per_period : 64);
    const double span = t_to - t_from;
    double n_yp = floor(span / c->yp_dt + 1e-9);
    /* keep it cheap: at most 2^20 samples (coarser sampling on very long windows) */
    if (n_yp > 1048576.0) {
        c->yp_dt *= ceil(n_yp / 1048576.0);
        n_yp = floor(span / c->yp_dt + 1e-9);
    }
    c->yp_cap = (n_yp > 0 && opt->samples_per_period <= 0) ? (size_t)n_yp : 0;
    if (c->yp_cap > 0 && !(c->yp = malloc(c->yp_cap * sizeof *c->yp))) {
        st = gs_fail(out->message, sizeof out->message, GS_ERR_NOMEM, "y_p samples: out of memory");
        goto done;
    }

    const double rest[MODEL_NSTATE] = {0};
    st = integ_run(ws, &out->model, r, 0.0, s0 ? s0 : rest, t_stop, job_segment, c, out->s_final, &out->t_final,
                   &out->stats, out->message, sizeof out->message);
    if (st != GS_OK && c->err[0]) {
        /* the callback's own reason is more useful than "observer failed" */
        size_t len = strlen(out->message);
        snprintf(out->message + len, sizeof out->message - len, " (%s)", c->err);
    }
    if (c->have_end) {
        memcpy(out->s_final, c->s_end, sizeof c->s_end);
        out->t_final = c->win_to;
    }
    out->transient_s = c->win_from;
    observe_result(&out->observer, &out->obs);
    if (st == GS_OK) {
        out->period = window_period(cfg, c->abs_floor, &out->observer, c->settled_period, c->T_s);
        st = dominant_order(c, &out->f_dom_order, out->message, sizeof out->message);
    }
done:
    free(c->yp);
    free(c);
    return out->status = st;
}

void job_output_free(job_output *out)
{
    observe_free(&out->observer);
}

void job_thread_release(void)
{
    spectrum_thread_release();
}
