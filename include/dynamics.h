/* dynamics.h — what the motion of a job is: periodic, quasi-periodic, chaotic or
 * undetermined, from the period test (settle.h), the largest Lyapunov exponent with its
 * uncertainty (lyapunov.h), the shape of the window's Poincaré points and a longer look:
 * the stroboscopic samples of the exponents' integration, which follows the window.  Pure:
 * no solver, no I/O (used by job.c; tested on synthetic data in tests/test_dynamics.c).
 *
 * The rules, in this order (sweeps/README.md, "Dynamics"), with Λ = max(DYN_ERR_FACTOR ·
 * err(λ₁), DYN_LAMBDA_FLOOR / T) and T the stroboscopic period — λ₁ > Λ is positive beyond
 * its uncertainty, and by more than a growth of DYN_LAMBDA_FLOOR per stroboscopic period:
 *  1. no λ₁: periodic where the window repeats (period p > 0), else undetermined;
 *  2. the window repeats (p > 0):
 *     a. periodic where λ₁ ≤ Λ;
 *     b. λ₁ > Λ — the two measurements disagree, and the longer look decides: chaotic where
 *        the samples after the window repeat too (bands narrower than the repeat tolerance:
 *        a banded chaotic attractor), undetermined where they do not (the window's repeat
 *        was a passage near an unstable orbit);
 *  3. undetermined: no Poincaré points;
 *  4. chaotic: λ₁ > Λ (a window that repeats without converging, settle.h's creeping, too);
 *  5. the window repeats but has not converged (creeping), λ₁ ≤ Λ: undetermined (not
 *     settled: a slow transient near a multiplier of modulus 1);
 *  6. quasiperiodic: |λ₁| ≤ Λ and the Poincaré points lie on a closed curve
 *     (dynamics_closed_curve);
 *  7. λ₁ < −Λ without a repeat — contracting, yet aperiodic: undetermined, also where the
 *     samples after the window repeat (the orbit settles after the window: a longer t_end)
 *     or neither does (not settled, or a period above the test's longest);
 *  8. undetermined otherwise (λ₁ ≈ 0 on points that fill an area or a segment).
 * Each label that resolves a disagreement or stays undetermined with λ₁ known comes with
 * its reason (dynamics_why, dynamics_explain).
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

/* Λ of the rules for λ₁'s uncertainty err1 at the stroboscopic period T (s). */
double dynamics_lambda_bound(double err1, double T);

/* What the verdict is judged from. */
typedef struct {
    int period;           /* the window's: > 0 repeats, 0 aperiodic, −1 not determined */
    int creeping;         /* > 0: the window repeats with this period but has not converged */
    int have_lambda;      /* λ₁ and err1 were computed */
    double lambda1, err1; /* 1/s */
    double T;             /* the stroboscopic period, s */
    size_t n_points;      /* the window's Poincaré points */
    int closed_curve;     /* dynamics_closed_curve of them (ignored unless needed) */
    int look_period;      /* the samples after the window: > 0 they repeat with it, 0 they do
                           * not, −1 not looked at (too few) */
    size_t look_points;   /* how many there were */
} dynamics_inputs;

/* Why the verdict is what it is, where the rules had to settle something. */
typedef enum {
    DYN_WHY_NONE,            /* a plain case of its rule */
    DYN_WHY_BANDS,           /* 2b, chaotic: the window and the samples after it repeat */
    DYN_WHY_PASSAGE,         /* 2b, undetermined: the samples after the window do not repeat */
    DYN_WHY_CREEPING,        /* 5 */
    DYN_WHY_SETTLES_LATER,   /* 7, the samples after the window repeat */
    DYN_WHY_CONTRACTING,     /* 7, neither repeats */
    DYN_WHY_FILLS            /* 8 */
} dynamics_why;

/* The verdict by the rules above; *why (may be NULL) receives its reason. */
dynamics_kind dynamics_judge(const dynamics_inputs *in, dynamics_why *why);

/* One sentence on the verdict for a job's message ("" for DYN_WHY_NONE): the reason with
 * the numbers it rests on. */
void dynamics_explain(dynamics_kind kind, dynamics_why why, const dynamics_inputs *in, char *buf, size_t len);

#endif
