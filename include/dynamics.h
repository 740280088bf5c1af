/* dynamics.h — what the motion of a job is: periodic, quasi-periodic, chaotic or
 * undetermined, from the period test (settle.h), the largest Lyapunov exponent with its
 * uncertainty (lyapunov.h) and the shape of the window's Poincaré points.  Pure: no
 * solver, no I/O (used by job.c; tested on synthetic data in tests/test_dynamics.c).
 *
 * The rules, in this order (sweeps/README.md, "Dynamics"):
 *  1. periodic: the window repeats (period p > 0).
 *  2. undetermined: no λ₁, or no Poincaré points.
 *  3. chaotic: λ₁ > Λ, where Λ = max(DYN_ERR_FACTOR · err(λ₁), DYN_LAMBDA_FLOOR / T) with
 *     T the stroboscopic period: positive beyond its uncertainty, and by more than a
 *     growth of DYN_LAMBDA_FLOOR per stroboscopic period.
 *  4. quasiperiodic: |λ₁| ≤ Λ and the Poincaré points lie on a closed curve
 *     (dynamics_closed_curve).
 *  5. undetermined otherwise (λ₁ < −Λ without a repeat: still converging, or a period
 *     above the test's longest; or λ₁ ≈ 0 on points that fill an area or a segment).
 */
#ifndef GS_DYNAMICS_H
#define GS_DYNAMICS_H

#include <stddef.h>

typedef enum { DYN_PERIODIC, DYN_QUASIPERIODIC, DYN_CHAOTIC, DYN_UNDETERMINED } dynamics_kind;

#define DYN_ERR_FACTOR 3.0
#define DYN_LAMBDA_FLOOR 0.05
/* the closed-curve test's limits (dynamics_closed_curve) */
#define DYN_CURVE_MIN_POINTS 12
#define DYN_CURVE_MAX_GAP 1.5707963267948966 /* π/2 */
#define DYN_CURVE_MAX_JUMP 0.15
#define DYN_CURVE_MIN_RADIUS 0.2

const char *dynamics_name(dynamics_kind k);

/* Whether n points (rows of `stride` doubles, coordinates col0 … col0 + dim − 1, dim ≤ 16)
 * lie on a closed curve.  Each coordinate is scaled by its own standard deviation
 * (coordinates that do not move are left out); the points are projected onto the plane of
 * their two leading principal axes and described by angle θ and radius r about their
 * centroid.  Sorted by θ they form a closed curve when
 *  - there are at least DYN_CURVE_MIN_POINTS points,
 *  - no gap between neighbours in θ (the wrap-around included) exceeds DYN_CURVE_MAX_GAP,
 *  - the radius changes smoothly: the mean |r_{i+1} − r_i| of neighbours is at most
 *    DYN_CURVE_MAX_JUMP times the mean radius, and
 *  - the curve goes round the centroid: the smallest radius is at least
 *    DYN_CURVE_MIN_RADIUS times the mean.
 * A cloud that fills an area fails the third, a segment or an arc the second or fourth. */
int dynamics_closed_curve(const double *rows, size_t n, size_t stride, size_t col0, int dim);

/* Λ of rule 3 for λ₁'s uncertainty err1 at the stroboscopic period T (s). */
double dynamics_lambda_bound(double err1, double T);

/* The verdict by the rules above.  period: the window's (> 0 periodic, ≤ 0 not);
 * have_lambda: λ₁ and err were computed; T: the stroboscopic period (s); closed_curve:
 * dynamics_closed_curve of the window's points (ignored unless needed); n_points: how many. */
dynamics_kind dynamics_classify(int period, int have_lambda, double lambda1, double err1, double T,
                                size_t n_points, int closed_curve);

#endif
