/* continuation.h — a branch of periodic orbits in one [model] parameter, its Floquet
 * multipliers and its bifurcations (MODEL.md §12), on shoot.h's orbit equations.
 *
 * Pseudo-arclength continuation in u = (S / scale, λ / λ_ref): predictor u + h t along the
 * unit tangent t, corrector shoot_correct (the orbit equations and t · (u − u_pred) = 0), so
 * that folds are passed.  The step h adapts: longer after an easy corrector (≤ 2 Newton
 * iterations), shorter after a hard one, halved and retried when the corrector fails, when
 * the tangent turns by more than 0.3 rad, or when max |μ| moves by more than 0.1 while
 * near 1, down to step / 64; a corrector failing there ends the branch with a message
 * naming the parameter and the last good point.
 *
 * Between each pair of neighbouring points the test functions are compared (the neutral
 * axial multiplier left out):
 *   fold   the tangent's parameter component changes sign (a real μ through +1);
 *   bp     Π(μ_i − 1) changes sign without a fold (a branch point);
 *   pd     Π(1 + μ_i) changes sign (a real μ through −1);
 *   ns     the count of complex multipliers outside the unit circle changes;
 *   graze  an extreme of a dead zone's argument over the orbit crosses one of the zone's
 *          clearances ±h (shoot_measure), or a switching function's count of sign changes
 *          over the orbit changes (a contact's smallest gap reaching zero: MODEL.md §12).
 * Each is located on the arc between the two points — every trial point a corrector from
 * the first along its tangent, at arclength σ — by regula falsi (Illinois) on its test
 * function (the tangent's parameter component, Π(1 + μ), the extreme minus the clearance)
 * or by bisection on a count, until the parameter is known to locate_tol.
 */
#ifndef GS_CONTINUATION_H
#define GS_CONTINUATION_H

#include <signal.h>
#include <stddef.h>

#include "shoot.h"
#include "status.h"

/* What a progress report sees of a branch being traced. */
typedef struct {
    int period;               /* p */
    size_t n;                 /* points so far */
    double lambda;            /* the newest point's parameter, user units */
} cont_branch_view;

typedef struct {
    double from, to;          /* bounds of the parameter, user units (from < to) */
    double step;              /* first step, user units of the parameter (in the scaled arclength: step / λ_ref) */
    double lambda_ref;        /* the parameter's scale in the arclength (> 0) */
    int max_points;           /* points of the branch at most (in this direction) */
    double locate_tol;        /* a bifurcation's parameter to this, user units */
    /* May be NULL.  stop: while *stop is nonzero (a signal came) a branch ends at its next
     * point, keeping what it has (b->end says "interrupted").  on_point: called with the branch after
     * each point it gains (from the thread that traces it; progress reports). */
    volatile sig_atomic_t *stop;
    void (*on_point)(void *ctx, const cont_branch_view *b);
    void *ctx;
} cont_options;

typedef enum { BIF_NONE = 0, BIF_FOLD, BIF_BP, BIF_PD, BIF_NS, BIF_GRAZE, BIF_KINDS } bif_kind;
extern const char *const bif_kind_names[BIF_KINDS];

/* One point of a branch. */
typedef struct {
    double lambda;            /* user units */
    double *S;                /* 10 m segment starts (S[0..9]: the state at phase 0) */
    double *poincare;         /* p × 10: the states at k T_c */
    double *tan;              /* 10 m + 1: the unit tangent (scaled) */
    shoot_info info;
    shoot_measure meas;
    bif_kind bif;             /* a bifurcation between the previous point and this one (the first) */
    double bif_at;            /* its located parameter (NaN: not located) */
    char contact[24];         /* graze: which clearance ("delta_y_min=-h") */
} cont_point;

/* A located bifurcation. */
typedef struct {
    bif_kind kind;
    double lambda;
    size_t after;             /* it lies between points after and after + 1 */
    double *S;                /* the orbit there (10 m) */
    double *poincare;         /* p × 10 */
    shoot_info info;
    double mu;                /* pd: the critical multiplier; fold: the parameter's turn */
    double *V;                /* pd: the critical vector along the segments (10 m, scaled unit), else NULL */
    int rejoin;               /* pd: a doubled branch meeting its parent at the parent's doubling (no V) */
    char contact[24];
} cont_bif;

typedef struct {
    int period, m;            /* p, segments */
    size_t n, cap;
    cont_point *pts;
    size_t nbif, capbif;
    cont_bif *bifs;
    int failed;               /* ended by a failure of the corrector */
    char end[1024];           /* why it ended */
} cont_branch;

void cont_branch_free(cont_branch *b);

/* One branch from the two halves traced from a common first point (cont_trace down and
 * up): the down half reversed, then the up half without its first point, the labels and
 * bifurcations moved to the joined order.  down and up are emptied (their points move). */
gs_status cont_branch_join(cont_branch *down, cont_branch *up, cont_branch *out, char *err, size_t errlen);

/* Continue from (S0, λ0) — solved here at fixed λ0 first; GS_ERR_SOLVER with "no periodic
 * orbit …" when that fails — in the direction dir (+1: the parameter grows, −1: falls),
 * or along tan0 when given (10 m + 1 scaled values: branch switching), until a bound, the
 * point budget, a failure (b->failed, b->end) or o->stop (b->end); the status stays
 * GS_OK when at least the first point was found, and is GS_INTERRUPTED when o->stop came
 * before it.  sp's parameter is the branch's. */
gs_status cont_trace(shoot_problem *sp, const double *S0, double lambda0, int dir, const double *tan0,
                     const cont_options *o, cont_branch *b, char *err, size_t errlen);

/* Branch switching at a period doubling (MODEL.md §12): sp2, the problem of period 2p with
 * 2m segments, gets the period-2p orbit started at the doubling point ± ε along its
 * critical vector and continued away from it.  The doubling point of a doubled branch's
 * own end (it meets the period-p branch again) ends it with kind pd. */
gs_status cont_switch_pd(shoot_problem *sp2, const cont_bif *pd, int m_parent, const cont_options *o,
                         cont_branch *b, char *err, size_t errlen);

#endif
