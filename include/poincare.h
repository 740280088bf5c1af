/* poincare.h — the period of a stroboscopic (Poincaré) sequence, and the tolerances it
 * is judged by.  Pure functions: no solver, no I/O (used by the settle detector of
 * `transient = auto`, settle.h, and for a job's `period`; unit-tested on synthetic
 * sequences).
 *
 * A sequence x_0 … x_{n−1} of state vectors (rows of a matrix; the coordinates are a
 * contiguous block of columns) has period p when every sample agrees with the one p
 * later, coordinate by coordinate:
 *
 *     |x_{k+p,c} − x_{k,c}| ≤ tol_c    for all k = 0 … n−p−1 and every coordinate c.
 *
 * The period of the sequence is the smallest such p (multiples of a period pass too).
 * A claim of period p needs n ≥ poincare_samples_needed(p) = max(3p, p + 7) samples:
 * every distinct point is seen at least three times (two repeats each), and even a
 * period-1 claim rests on at least 7 consecutive repeats, so a sequence that is still
 * converging, or a chaotic one that happens to come back once, is not taken for periodic.
 * Thus period 1 needs 8 samples, 2 needs 9, 3 needs 10, 32 needs 96.
 */
#ifndef GS_POINCARE_H
#define GS_POINCARE_H

#include <stddef.h>

enum { POINCARE_MAX_PERIOD = 32 };

/* max(3p, p + 7): samples needed to claim period p (see above). */
size_t poincare_samples_needed(int p);

/* The same for samples taken n_sub times per stroboscopic period (the settle test of
 * `transient = auto` samples every mesh period, n_sub = T / T_mesh, and compares at lag
 * L = p·n_sub, i.e. whole orbits rather than one point per period):
 *     L + max(L + 2, 2p, 7)
 * — at least L + 2 comparisons, so that the last period compared has a full period
 * before it (the shrink estimate of poincare_settled), and never fewer than the
 * stroboscopic rule's.  With n_sub = 1 this is poincare_samples_needed(p). */
size_t poincare_lag_samples_needed(int p, int n_sub);

/* 1 if all n samples agree with the one p later within tol (n > p required, else 0).
 * rows: n rows of `stride` doubles; the coordinates are columns col0 … col0+ncols−1. */
int poincare_repeats(const double *rows, size_t n, size_t stride, size_t col0, size_t ncols,
                     const double *tol, int p);

/* The settle test of `transient = auto`: poincare_repeats(…, p) and, besides, the
 * sequence is not still creeping toward its limit.  Repeats alone can hide a slow
 * convergence: with differences D_k = max_c |x_{k+p,c} − x_{k,c}| / tol_c that shrink by
 * a factor λ per sample, the last sample is still D_last·λ^p/(1 − λ^p) tolerances from
 * the limit.  λ is estimated from the largest D of the first and of the second half of
 * the comparisons (λ = (B/A)^(1/⌊m/2⌋) over m comparisons); when B ≥ A the differences no
 * longer shrink (solver noise) and the repeat test alone decides.  Needs n ≥ 2p + 2. */
int poincare_settled(const double *rows, size_t n, size_t stride, size_t col0, size_t ncols,
                     const double *tol, int p);

/* B/A for the p-differences as above (1 when A = 0 or n < 2p + 2): well below 1 while
 * the sequence is still converging toward something of period p (or a divisor of p). */
double poincare_shrink_ratio(const double *rows, size_t n, size_t stride, size_t col0, size_t ncols,
                             const double *tol, int p);

/* The smallest p in 1 … p_max (p_max ≤ POINCARE_MAX_PERIOD) with
 * n ≥ poincare_samples_needed(p) and poincare_repeats(…, p); 0 when there is none
 * (aperiodic, or of a period longer than the n samples can show); −1 when n is too short
 * to test even p = 1 (fewer than 8 samples). */
int poincare_period(const double *rows, size_t n, size_t stride, size_t col0, size_t ncols,
                    const double *tol, int p_max);

/* Per-coordinate tolerances scaled to the response's size:
 *
 *     size_c = max(extent_c, spread_c)      extent_c: the caller's measure of the
 *                                           response (e.g. its peak-to-peak on the
 *                                           continuous solution; NULL: none), spread_c:
 *                                           max − min of coordinate c over the samples
 *     size_g = max of size_c over the coordinates of group g (group: NULL = every
 *              coordinate its own group)
 *     tol_c  = max(rel_tol · size_{group(c)}, abs_floor_c)   (abs_floor NULL: 0)
 *
 * Grouping lets coordinates of one kind (all displacements, all velocities) share the
 * response's size, so a coordinate that barely moves is not held to a fraction of its
 * own tiny motion, which would be below the solver's noise.  Grouping looks at the
 * first 64 coordinates only. */
void poincare_tolerances(const double *rows, size_t n, size_t stride, size_t col0, size_t ncols,
                         const double *extent, const int *group, double rel_tol,
                         const double *abs_floor, double *tol);

#endif
