/* settle.h — the settle detector of `transient = auto`: when has the solution become
 * periodic, and with which period?  Pure: it reads the state through a callback ("the
 * state at t"), knows nothing of the integrator, does no I/O (used by job.c;
 * unit-tested on synthetic signals in tests/test_settle_unit.c).
 *
 * The detector samples the state once per mesh period, t_k = k·T_m, and keeps the newest
 * samples with the range of the state between each and the one before.  A stroboscopic
 * period T holds n_sub = T/T_m whole mesh periods (MODEL.md §2), so the samples at lag
 * L = p·n_sub compare the whole orbit of the last p stroboscopic periods with the p before
 * it, not one point per period.  Sample k passes with period p (the smallest p ≤
 * POINCARE_MAX_PERIOD that does) when
 *  - the last poincare_lag_samples_needed(p, n_sub) samples repeat at lag L (poincare_repeats)
 *    within tolerances scaled to the response's size: rel_tol times the peak-to-peak of the
 *    displacements, and separately of the velocities, over the samples' time span, never
 *    below an absolute floor of 100 times the solver's absolute tolerance (differences below
 *    it are the solver's error of one period, not a longer period);
 *  - the orbit is not still collapsing onto a shorter period q | p: the q-differences over
 *    the same samples have stopped shrinking (the slowly dying alternation next to a flip
 *    bifurcation repeats with p = 2q before it repeats with q); and
 *  - the samples have converged: their contraction per lag, measured from successive
 *    differences (poincare_converged), puts the newest within the tolerance of their limit
 *    — near a Floquet multiplier of modulus 1 successive periods differ little while the
 *    orbit is still far from it, or drifts away (MODEL.md §12) — and, unless their
 *    differences are negligible (POINCARE_NEGLIGIBLE), they have held that for a
 *    stroboscopic period and POINCARE_GROUP samples more (a first pass can rest on a fast
 *    transient's decay in the oldest samples compared, below which a slower one hides).
 *    While such a run is under way the sample is `pending`; the pass reports where the span
 *    tested at the run's first pass began (`from`).
 * Samples before k_min are kept but not tested.
 *
 * The aperiodic verdict (settle_sample.stalled) says when a solution that does not repeat
 * is past its transient.  The settle distance of a sample is its smallest lag difference
 * over the periods p ≤ POINCARE_MAX_PERIOD, in units of the tolerances (≤ 1: near).  The
 * samples from t_life on (the start transient's life: past it a linear transient has
 * decayed below the tolerance) are cut into blocks of stall_block samples; at the end of
 * a block the solution has stalled when
 *  - no sample of the block was near (a slowly converging orbit stays near: go on), and
 *  - the block's smallest distance is not below SETTLE_STALL_SHRINK times the smallest of
 *    all earlier blocks since t_life (the distance has stopped shrinking),
 * with at least one earlier block to compare with.  The detector only reports it; the
 * caller decides to stop the transient.
 */
#ifndef GS_SETTLE_H
#define GS_SETTLE_H

#include <stddef.h>

#include "model.h"

/* The state at time t into s[MODEL_NSTATE]; 0 on success, non-zero to stop. */
typedef int (*settle_state_fn)(void *ctx, double t, double *s);

typedef struct {
    double T_m;                 /* sampling interval: the mesh period, s */
    int n_sub;                  /* samples per stroboscopic period (≥ 1) */
    long k_min;                 /* first sample tested */
    double t_last;              /* no samples after this time */
    double rel_tol;             /* repeat tolerance relative to the response's size */
    double atol[MODEL_NSTATE];  /* the solver's absolute tolerance of each state */
    double t_life;              /* the aperiodic verdict: no block before this time */
    long stall_block;           /* samples per block of the verdict (0: no verdict) */
} settle_params;

/* What one sample found. */
typedef struct {
    long k;                     /* sample index: t = k·T_m */
    double t;
    int period;                 /* > 0: the samples up to this one repeat with this period, have
                                 * converged and held it (see above) */
    int pending;                /* a pass awaits the samples that must hold it */
    double from;                /* period > 0: where the span tested at the first pass of the run
                                 * began (s); else t */
    int near;                   /* the newest sample is within tolerance of the one L before
                                 * for some p, or the history is still too short to tell:
                                 * the test may pass soon */
    double distance;            /* the settle distance (tolerance units; INFINITY while
                                 * the history is too short; 0 before k_min) */
    int stalled;                /* the aperiodic verdict at this sample (see above) */
} settle_sample;

/* What fraction of the earlier blocks' smallest distance a block must reach to count as
 * still shrinking. */
#define SETTLE_STALL_SHRINK 0.9

/* The start transient's life for settle_params.t_life: the time a linear transient of the
 * response's own size takes to decay below rel_tol of it, e^(−σ t) = rel_tol, at σ, the
 * slowest decay rate of the linearised modes (1/s, MODEL.md §9). */
double settle_transient_life(double sigma_slowest, double rel_tol);

typedef struct settle_detector settle_detector;

/* A detector with no samples yet; s0 is the state at t = 0 (the start of the first range).
 * NULL when out of memory. */
settle_detector *settle_create(const settle_params *p, const double *s0);
void settle_free(settle_detector *d);

/* Take the next sample if its time is at most t1 (the solution is known up to t1) and
 * at most t_last: state(ctx, t_k, s) gives it.  1: a sample was taken and *out says what
 * it found; 0: the next sample lies after t1 or t_last; −1: state() failed. */
int settle_step(settle_detector *d, double t1, settle_state_fn state, void *ctx, settle_sample *out);

/* A state the solution passes through between samples (e.g. the end of each solver step):
 * it widens the range of the state since the last sample. */
void settle_note(settle_detector *d, const double *s);

/* Period of a recording window's stroboscopic samples, judged as the detector judges:
 * rows of `stride` doubles holding the state in columns col0 … col0 + MODEL_NSTATE − 1;
 * extent[MODEL_NSTATE]: the peak-to-peak of each state over the window's continuous
 * solution.  −1 without samples, 0 aperiodic.  A window too short to show the period
 * `settled` the transient settled on (fewer than poincare_samples_needed(settled)
 * samples) keeps that period as long as its samples go on repeating with it, provided
 * the window's stroboscopic period is the detector's (same_strobe): the detector saw the
 * samples that prove it just before the window.  Otherwise a window that repeats with p
 * and holds enough samples to tell (2p + POINCARE_GROUP) must also have
 * converged (poincare_converged): one that has not — still creeping toward its limit or
 * away from it — gives −1 (not determined) and *creeping = p (may be NULL; 0 otherwise). */
int settle_window_period(const double *rows, size_t n, size_t stride, size_t col0, const double *extent,
                         double rel_tol, const double *atol, int settled, int same_strobe, int *creeping);

#endif
