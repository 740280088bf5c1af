/* settle.c — the settle detector of `transient = auto` (settle.h).
 *
 * The history holds up to 2·SETTLE_KEEP rows of 3·MODEL_NSTATE doubles: the sample, then
 * the lowest and the highest value of each state since the sample before (samples and
 * noted states alike).  When it is full it slides to its newest SETTLE_KEEP rows, one
 * copy per SETTLE_KEEP samples.  SETTLE_KEEP covers poincare_lag_samples_needed(p, n_sub)
 * up to p = 11 with a 45-tooth pinion's shaft period (n_sub = 45) and up to p = 32 with
 * the mesh period (n_sub = 1).
 */
#include "settle.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "poincare.h"

enum { SETTLE_KEEP = 1024, SETTLE_COLS = 3 * MODEL_NSTATE };
/* q-differences shrinking to below this fraction over the samples tested: still collapsing */
#define SETTLE_SHRINK 0.9
/* ... or, phase by phase over the last p periods, to below this one (a period-p orbit's
 * q-differences are its own spread, constant to the solver's error: a shrink of 1 % is a
 * collapse, even a slow one near a multiplier of −1) */
#define SETTLE_PHASE_SHRINK 0.99
/* the absolute floor of the tolerances, in units of the solver's absolute tolerance */
#define SETTLE_FLOOR_ATOL 100.0

/* Displacements (group 0) share one size, velocities (group 1) another (MODEL.md §1). */
static const int state_group[MODEL_NSTATE] = {0, 0, 0, 0, 0, 1, 1, 1, 1, 1};

struct settle_detector {
    settle_params p;
    double floor_[MODEL_NSTATE];                                /* SETTLE_FLOOR_ATOL · atol */
    long k_next;                                                /* index of the next sample */
    size_t n_hist;
    double cur_lo[MODEL_NSTATE], cur_hi[MODEL_NSTATE];          /* range since the last sample */
    double hist_lo[MODEL_NSTATE], hist_hi[MODEL_NSTATE];        /* range over the whole history */
    /* the aperiodic verdict */
    long block_n;                                               /* samples in the current block */
    int block_near;                                             /* one of them was near */
    double block_min;                                           /* their smallest distance */
    double earlier_min;                                         /* of all earlier blocks */
    long blocks;                                                /* blocks completed */
    /* per p, the current run of samples that passed (settle.h): its first and last sample,
     * and the start of the span tested at the first (−1: none) */
    long run_first[POINCARE_MAX_PERIOD + 1], run_last[POINCARE_MAX_PERIOD + 1];
    double run_from[POINCARE_MAX_PERIOD + 1];
    double hist[2 * SETTLE_KEEP][SETTLE_COLS];
};

static void absolute_floor(const double *atol, double *floor_)
{
    for (int i = 0; i < MODEL_NSTATE; i++) floor_[i] = atol[i] * SETTLE_FLOOR_ATOL;
}

static void widen(double *lo, double *hi, const double *s)
{
    for (int i = 0; i < MODEL_NSTATE; i++) {
        if (s[i] < lo[i]) lo[i] = s[i];
        if (s[i] > hi[i]) hi[i] = s[i];
    }
}

settle_detector *settle_create(const settle_params *p, const double *s0)
{
    settle_detector *d = malloc(sizeof *d);
    if (!d) return NULL;
    d->p = *p;
    absolute_floor(p->atol, d->floor_);
    d->k_next = 0;
    d->n_hist = 0;
    memcpy(d->cur_lo, s0, sizeof d->cur_lo);
    memcpy(d->cur_hi, s0, sizeof d->cur_hi);
    for (int i = 0; i < MODEL_NSTATE; i++) d->hist_lo[i] = INFINITY, d->hist_hi[i] = -INFINITY;
    d->block_n = 0;
    d->block_near = 0;
    d->block_min = INFINITY;
    d->earlier_min = INFINITY;
    d->blocks = 0;
    for (int q = 0; q <= POINCARE_MAX_PERIOD; q++) d->run_first[q] = d->run_last[q] = -1, d->run_from[q] = 0.0;
    return d;
}

double settle_transient_life(double sigma_slowest, double rel_tol)
{
    if (!(sigma_slowest > 0.0) || !(rel_tol > 0.0) || rel_tol >= 1.0) return INFINITY;
    return log(1.0 / rel_tol) / sigma_slowest;
}

void settle_free(settle_detector *d)
{
    free(d);
}

void settle_note(settle_detector *d, const double *s)
{
    widen(d->cur_lo, d->cur_hi, s);
}

/* Keep the newest SETTLE_KEEP rows, and the range over them. */
static void history_slide(settle_detector *d)
{
    memmove(d->hist, d->hist + SETTLE_KEEP, SETTLE_KEEP * sizeof d->hist[0]);
    d->n_hist = SETTLE_KEEP;
    for (int i = 0; i < MODEL_NSTATE; i++) d->hist_lo[i] = INFINITY, d->hist_hi[i] = -INFINITY;
    for (size_t r = 0; r < d->n_hist; r++) {
        widen(d->hist_lo, d->hist_hi, d->hist[r] + MODEL_NSTATE);
        widen(d->hist_lo, d->hist_hi, d->hist[r] + 2 * MODEL_NSTATE);
    }
}

/* Append the sample s with the state's range since the last one (and keep the range of
 * the whole history). */
static void history_push(settle_detector *d, const double *s)
{
    widen(d->cur_lo, d->cur_hi, s);
    if (d->n_hist == 2 * SETTLE_KEEP) history_slide(d);
    double *row = d->hist[d->n_hist++];
    memcpy(row, s, MODEL_NSTATE * sizeof *s);
    memcpy(row + MODEL_NSTATE, d->cur_lo, sizeof d->cur_lo);
    memcpy(row + 2 * MODEL_NSTATE, d->cur_hi, sizeof d->cur_hi);
    widen(d->hist_lo, d->hist_hi, d->cur_lo);
    widen(d->hist_lo, d->hist_hi, d->cur_hi);
    memcpy(d->cur_lo, s, sizeof d->cur_lo);
    memcpy(d->cur_hi, s, sizeof d->cur_hi);
}

/* Tolerances for the last n history rows: sizes from the state's range over their span
 * (the ranges stored with rows 1 … n−1 cover the time from the first to the last). */
static void span_tolerances(const settle_detector *d, size_t n, double *tol)
{
    const double(*rows)[SETTLE_COLS] = d->hist + (d->n_hist - n);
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
    poincare_tolerances(&rows[0][0], n, SETTLE_COLS, 0, MODEL_NSTATE, ext, state_group, d->p.rel_tol, d->floor_,
                        tol);
}

/* The whole history's tolerances: the loosest of all (its range, kept as it grows). */
static void history_tolerances(const settle_detector *d, double *tol)
{
    double ext[MODEL_NSTATE];
    for (int i = 0; i < MODEL_NSTATE; i++) ext[i] = d->hist_hi[i] - d->hist_lo[i];
    poincare_tolerances(d->hist[0], 0, SETTLE_COLS, 0, MODEL_NSTATE, ext, state_group, d->p.rel_tol, d->floor_, tol);
}

/* The starting samples poincare_converged compares at lag L: a stroboscopic period's worth
 * (every phase of it, at most L), at least POINCARE_GROUP. */
static int converged_group(const settle_detector *d, int L)
{
    const int g = L < d->p.n_sub ? L : d->p.n_sub;
    return g > POINCARE_GROUP ? g : POINCARE_GROUP;
}

/* Whether the last `need` samples, which repeat at lag p·n_sub, are still collapsing onto
 * a period q | p, q < p: their q-differences still shrink, from the first half of the
 * samples to the second by SETTLE_SHRINK, or phase by phase over the last p periods by
 * SETTLE_PHASE_SHRINK (poincare_phase_shrink, where the history holds the samples).  Over
 * the whole history they always shrink, as it starts in the transient. */
static int collapsing(const settle_detector *d, size_t need, const double *tol, int p)
{
    const int n_sub = d->p.n_sub, L = p * n_sub, group = converged_group(d, L);
    const double *rows = d->hist[d->n_hist - need];
    for (int q = 1; q < p; q++) {
        if (p % q != 0) continue;
        const int Lq = q * n_sub;
        if (poincare_shrink_ratio(rows, need, SETTLE_COLS, 0, MODEL_NSTATE, tol, Lq) < SETTLE_SHRINK) return 1;
        const size_t span = (size_t)(Lq + L + group);
        if (span <= d->n_hist && span <= SETTLE_KEEP &&
            poincare_phase_shrink(d->hist[d->n_hist - span], span, SETTLE_COLS, 0, MODEL_NSTATE, tol, Lq, L, group) <
                SETTLE_PHASE_SHRINK)
            return 1;
    }
    return 0;
}

/* Whether the newest samples, which repeat at lag L = p·n_sub, have converged
 * (poincare_converged, on the newest 2L + group samples of the history), and whether that
 * has held for a stroboscopic period (at most L samples) and POINCARE_GROUP samples more:
 * the first pass after a transient may rest on the transient's own fast decay in the oldest
 * samples compared, which hides a slower approach (or departure) below it; by then those
 * samples are past it (tests/test_poincare.c: a fast decay over an alternation growing at
 * −1.0015 passes for 6 windows in a row before the growth shows).  Differences below
 * POINCARE_NEGLIGIBLE pass at once: whatever hides below them cannot reach the tolerance
 * within a window.  The first pass of a run records where its tested span began. */
static int converged(settle_detector *d, size_t need, const double *tol, int p, long k, int *pending)
{
    const int L = p * d->p.n_sub, group = converged_group(d, L);
    const size_t span = 2 * (size_t)L + (size_t)group;
    if (span > d->n_hist || span > SETTLE_KEEP) return 0;
    const poincare_convergence conv =
        poincare_converged(d->hist[d->n_hist - span], span, SETTLE_COLS, 0, MODEL_NSTATE, tol, L, group, NULL);
    if (conv == POINCARE_CREEPING) return 0;
    if (d->run_last[p] != k - 1) {
        d->run_first[p] = k;
        d->run_from[p] = (double)(k + 1 - (long)need) * d->p.T_m;
    }
    d->run_last[p] = k;
    /* differences at the solver's error hide nothing that could grow into the tolerance */
    if (conv == POINCARE_NEGLIGIBLE_DIFFERENCES) return 1;
    const long persist = (L < d->p.n_sub ? L : d->p.n_sub) + POINCARE_GROUP;
    if (k - d->run_first[p] >= persist) return 1;
    *pending = 1;
    return 0;
}

/* The smallest p ≤ POINCARE_MAX_PERIOD with which the newest samples repeat, have converged
 * and have held it long enough (0: none), *near, *distance and *pending (settle.h).  A cheap
 * necessary test on the newest pair at the history's tolerances comes first; the full test
 * runs only for the p that pass it. */
static int settle_test(settle_detector *d, int *near, double *distance, int *pending)
{
    const int n_sub = d->p.n_sub;
    const size_t n_all = d->n_hist < SETTLE_KEEP ? d->n_hist : SETTLE_KEEP;
    const long k = d->k_next - 1;
    *near = 1;
    *distance = INFINITY;
    if (n_all < poincare_lag_samples_needed(1, n_sub)) return 0;
    *near = 0;
    double tol_all[MODEL_NSTATE], tol[MODEL_NSTATE];
    history_tolerances(d, tol_all);
    const double *last = d->hist[d->n_hist - 1];
    for (int p = 1; p <= POINCARE_MAX_PERIOD; p++) {
        const size_t need = poincare_lag_samples_needed(p, n_sub);
        const int L = p * n_sub;
        if ((size_t)L >= n_all) break;
        const double *back = d->hist[d->n_hist - 1 - (size_t)L];
        double dist = 0.0;
        for (int i = 0; i < MODEL_NSTATE; i++) {
            const double diff = fabs(last[i] - back[i]);
            const double r = tol_all[i] > 0.0 ? diff / tol_all[i] : (diff > 0.0 ? INFINITY : 0.0);
            dist = r > dist ? r : dist;
        }
        if (dist < *distance) *distance = dist;
        if (!(dist <= 1.0)) continue;
        *near = 1;
        if (need > n_all) continue;
        span_tolerances(d, need, tol);
        if (!poincare_repeats(d->hist[d->n_hist - need], need, SETTLE_COLS, 0, MODEL_NSTATE, tol, L)) continue;
        if (collapsing(d, need, tol, p)) continue;
        if (converged(d, need, tol, p, k, pending)) return p;
    }
    return 0;
}

/* Fold one tested sample into the aperiodic verdict's blocks (settle.h); 1 at the end of
 * a block that has stalled. */
static int stall_verdict(settle_detector *d, double t, int near, double distance)
{
    if (d->p.stall_block <= 0 || t < d->p.t_life) return 0;
    if (near) d->block_near = 1;
    if (distance < d->block_min) d->block_min = distance;
    if (++d->block_n < d->p.stall_block) return 0;
    const int stalled = d->blocks > 0 && !d->block_near && !(d->block_min < SETTLE_STALL_SHRINK * d->earlier_min);
    if (d->block_min < d->earlier_min) d->earlier_min = d->block_min;
    d->blocks++;
    d->block_n = 0;
    d->block_near = 0;
    d->block_min = INFINITY;
    return stalled;
}

int settle_step(settle_detector *d, double t1, settle_state_fn state, void *ctx, settle_sample *out)
{
    const long k = d->k_next;
    const double tk = (double)k * d->p.T_m;
    if (tk > t1 || tk > d->p.t_last) return 0;
    double s[MODEL_NSTATE];
    if (state(ctx, tk, s) != 0) return -1;
    history_push(d, s);
    d->k_next++;
    out->k = k;
    out->t = tk;
    out->near = 1;
    out->distance = 0.0;
    out->pending = 0;
    out->period = k >= d->p.k_min ? settle_test(d, &out->near, &out->distance, &out->pending) : 0;
    out->from = out->period > 0 ? d->run_from[out->period] : tk;
    out->stalled = k >= d->p.k_min && out->period == 0 && stall_verdict(d, tk, out->near, out->distance);
    return 1;
}

int settle_window_period(const double *rows, size_t n, size_t stride, size_t col0, const double *extent,
                         double rel_tol, const double *atol, int settled, int same_strobe, int *creeping)
{
    if (creeping) *creeping = 0;
    if (n == 0) return -1;
    double floor_[MODEL_NSTATE], tol[MODEL_NSTATE];
    absolute_floor(atol, floor_);
    poincare_tolerances(rows, n, stride, col0, MODEL_NSTATE, extent, state_group, rel_tol, floor_, tol);
    const int p = poincare_period(rows, n, stride, col0, MODEL_NSTATE, tol, POINCARE_MAX_PERIOD);
    if (p <= 0 && settled > 0 && n < poincare_samples_needed(settled) && same_strobe &&
        (n <= (size_t)settled || poincare_repeats(rows, n, stride, col0, MODEL_NSTATE, tol, settled)))
        return settled;
    if (p > 0 && n >= 2 * (size_t)p + POINCARE_GROUP &&
        poincare_converged(rows, n, stride, col0, MODEL_NSTATE, tol, p, POINCARE_GROUP, NULL) == POINCARE_CREEPING) {
        if (creeping) *creeping = p;
        return -1;
    }
    return p;
}
