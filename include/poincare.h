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
 * before it (the shrink estimate of poincare_shrink_ratio), and never fewer than the
 * stroboscopic rule's.  With n_sub = 1 this is poincare_samples_needed(p). */
size_t poincare_lag_samples_needed(int p, int n_sub);

/* 1 if all n samples agree with the one p later within tol (n > p required, else 0).
 * rows: n rows of `stride` doubles; the coordinates are columns col0 … col0+ncols−1. */
int poincare_repeats(const double *rows, size_t n, size_t stride, size_t col0, size_t ncols,
                     const double *tol, int p);

/* How far the newest samples of a sequence that repeats at lag p still are from its limit,
 * measured by the contraction per lag from successive differences (MODEL.md §12: near a
 * Floquet multiplier of modulus 1 samples a lag apart differ little while the orbit is far
 * from its limit).  For the newest `group` starting samples j (the last 2p + group rows
 * are used), with a_j = |x_{j+p} − x_j| and b_j = |x_{j+2p} − x_j| in tolerances (largest
 * coordinate), R is the median of b_j / a_j (robust to noise, and to a transient in a few
 * of the oldest starts).  Under a steady geometric approach with contraction
 * ρ per lag, b_j = (1 + ρ) a_j, so ρ = R − 1; where the differences are noise (the solver's
 * error, uncorrelated from lag to lag) R ≈ 1 and ρ ≈ 0; an alternation within the
 * differences (a multiplier near −1 at this lag) gives R < 1, ρ = 0; an orbit drifting
 * away, or a pattern still growing (a multiplier of modulus ≥ 1), R ≥ 2.  The newest
 * samples' distance to the limit is then D·ρ/(1 − ρ), D the largest difference of the
 * newest `group` comparisons at lag p: POINCARE_EXTRAPOLATED when ρ < 1 and that distance
 * is within the tolerance, POINCARE_NEGLIGIBLE_DIFFERENCES when D itself is at most
 * POINCARE_NEGLIGIBLE (differences that small are the solver's error, whose drift from lag
 * to lag can mimic a growth: at the defaults, 400–4000 r/min, it sits at 1e-6–1e-3 of the
 * tolerance), else POINCARE_CREEPING (0); *distance (may be NULL) receives the distance (D
 * when negligible, INFINITY for ρ ≥ 1).  POINCARE_CREEPING with
 * fewer than 2p + group rows, or group outside 1 … POINCARE_MAX_GROUP.  A fast transient in the oldest samples hides a
 * slower one below it (R ≈ 1 while the fast one dominates a_j and b_j): a caller that
 * starts from a transient asks again once those samples are past it (settle.c). */
#define POINCARE_NEGLIGIBLE 1e-3
/* the starting samples compared: at least POINCARE_GROUP (enough for their median to
 * measure noise stably), at most POINCARE_MAX_GROUP */
enum { POINCARE_GROUP = 8, POINCARE_MAX_GROUP = 1024 };
typedef enum { POINCARE_CREEPING, POINCARE_EXTRAPOLATED, POINCARE_NEGLIGIBLE_DIFFERENCES } poincare_convergence;
poincare_convergence poincare_converged(const double *rows, size_t n, size_t stride, size_t col0, size_t ncols,
                                        const double *tol, int p, int group, double *distance);


/* B/A for the p-differences as above (1 when A = 0 or n < 2p + 2): well below 1 while
 * the sequence is still converging toward something of period p (or a divisor of p). */
double poincare_shrink_ratio(const double *rows, size_t n, size_t stride, size_t col0, size_t ncols,
                             const double *tol, int p);

/* How much the q-differences of a sequence of period p (q | p, lags in samples) shrank over
 * the last p samples, phase by phase: the largest |x_{j+q} − x_j| / tol (largest coordinate)
 * over the newest `group` starting samples j, divided by the same over the `group` starts
 * p samples earlier (the same phases of the orbit).  A period-p orbit's q-differences are
 * its own spread and do not change; an orbit still collapsing onto period q shrinks them,
 * by |μ|^p near a multiplier μ of the q-orbit.  1 with fewer than q + p + group rows or a
 * zero denominator. */
double poincare_phase_shrink(const double *rows, size_t n, size_t stride, size_t col0, size_t ncols,
                             const double *tol, int q, int p, int group);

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
