/* attractors.h — which attractor each job of a sweep point ends on, and which attractors of
 * neighbouring points are the same one.  Pure: no files, no solver (unit-tested on
 * synthetic sets in tests/test_attractors.c; `gearsweep attractors` feeds it a run's
 * jobs, src/basinmap.c).
 *
 * What a job brings (attr_job): its Poincaré points over the recording window (rows of dim
 * coordinates), its period (settle.h's verdict on the window: p ≥ 1, or 0 aperiodic), a
 * per-coordinate scale of its response, a few envelope features (min, max and mean of
 * displacements over the window, on the continuous solution, MODEL.md §8) with the
 * response's size they are measured against, and whether it settled at all.
 *
 * The criterion.
 *  - Periodic ends (period ≥ 1) are compared as sets: the symmetric set distance
 *        d(A, B) = max( max_a min_b |a − b|, max_b min_a |a − b| ),
 *        |a − b| = max_c |a_c − b_c| / scale_c    (scale: the larger of the two jobs')
 *    with the window's points taken as a set, so a period-p orbit entered at another
 *    phase (its points in a cyclic shift) is the same set, while two orbits of one period
 *    whose points lie apart are not.  Same attractor: equal period and d ≤ tol_periodic
 *    (a small fraction of the response: two jobs on one orbit differ by the settle
 *    tolerance, far less, and the coexisting orbits of this gear pair differ by a good
 *    part of their size).
 *  - Aperiodic ends (period 0) are samples of a chaotic (or quasi-periodic) set: the few
 *    dozen Poincaré points of one window are different points of it each time, so a set
 *    distance between two windows is of the order of the gaps between samples, not of
 *    the difference between attractors.  They are compared by their envelope instead —
 *    min, max and mean over a window of many forcing periods, which converge to the
 *    attractor's own — with a looser tolerance: same attractor when every feature differs
 *    by at most tol_chaotic times the larger response size.
 *  - A periodic and an aperiodic end are never the same attractor.
 *  - Not grouped, but counted as unsettled: a failed job, a job whose period was not
 *    determined, and an aperiodic job whose Poincaré sequence is still converging (the
 *    p-differences shrink, poincare_shrink_ratio < ATTR_CONVERGING for some p ≤ 4: a
 *    transient not over by the window's end, not an attractor).
 * Grouping is greedy in job order against each group's first job (its representative),
 * never by chains of near neighbours, so a group cannot drift.
 *
 * Across a sweep axis (attractors_match): an attractor of one point takes the id of the
 * nearest attractor of the ids seen before (by features relative to the larger size,
 * pairs taken nearest first, each id once), if it is within max_dist; else a new id.
 */
#ifndef GS_ATTRACTORS_H
#define GS_ATTRACTORS_H

#include <stddef.h>

enum { ATTR_MAX_DIM = 16, ATTR_MAX_FEAT = 16 };

/* A Poincaré sequence whose p-differences shrink below this ratio from its first to its
 * second half is still converging (poincare.h). */
#define ATTR_CONVERGING 0.1

typedef struct {
    int settled;                    /* 0: not grouped (failed, undetermined, converging) */
    int period;                     /* ≥ 1 periodic, 0 aperiodic */
    size_t n;                       /* Poincaré points */
    const double *pts;              /* n rows of `stride` doubles; coordinates col0 … col0+dim−1 */
    size_t stride, col0;
    double scale[ATTR_MAX_DIM];     /* per coordinate: the size of the job's response there (> 0) */
    double feat[ATTR_MAX_FEAT];     /* envelope features */
    double size;                    /* the response's size the features are measured against (> 0) */
} attr_job;

typedef struct {
    int dim;                        /* Poincaré coordinates compared, ≤ ATTR_MAX_DIM */
    int n_feat;                     /* features compared, ≤ ATTR_MAX_FEAT */
    double tol_periodic;            /* set distance, in units of scale */
    double tol_chaotic;             /* feature difference, in units of size */
} attr_options;

/* The defaults: 2 % for periodic sets, 10 % for chaotic envelopes. */
attr_options attractors_default_options(int dim, int n_feat);

/* The symmetric set distance above between the points of a and b (scale: the larger). */
double attractors_set_distance(const attr_job *a, const attr_job *b, int dim);

/* The largest feature difference of a and b over the larger size. */
double attractors_feature_distance(const attr_job *a, const attr_job *b, int n_feat);

/* 1 when a and b end on the same attractor (both settled), by the criterion above. */
int attractors_same(const attr_job *a, const attr_job *b, const attr_options *o);

/* 1 when the aperiodic sequence rows (n × stride, coordinates col0 …, tolerances scale) is
 * still converging to an orbit of period ≤ 4. */
int attractors_converging(const double *rows, size_t n, size_t stride, size_t col0, size_t ncols,
                          const double *scale);

/* Group n jobs: label[i] = group 0, 1, … numbered in order of first appearance, −1 for an
 * unsettled job; rep[g] = the first job of group g (rep has room for n).  Returns the
 * number of groups. */
size_t attractors_group(const attr_job *jobs, size_t n, const attr_options *o, int *label, size_t *rep);

/* Ids along an axis.  known: n_known attractors already named, known_feat their features
 * (n_known × n_feat), known_size their sizes, known_id their ids; cur: n_cur attractors of
 * the next point (cur_feat, cur_size).  id[j] receives the id of attractor j: a known id
 * (each at most once) when within max_dist, else next_id++ in order of j.  Returns the
 * new next_id. */
int attractors_match(const double *known_feat, const double *known_size, const int *known_id, size_t n_known,
                     const double *cur_feat, const double *cur_size, size_t n_cur, int n_feat, double max_dist,
                     int next_id, int *id);

#endif
