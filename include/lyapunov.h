/* lyapunov.h — Lyapunov exponents of a flow ẏ = f(t, y) (MODEL.md §11).
 *
 * The tangent (variational) equations u̇ = J(t, y(t)) u of k vectors are integrated with
 * the state as one system (ode.h's generic integrator, error-controlled as a whole) and
 * kept orthonormal by a QR factorisation (modified Gram–Schmidt) at the end of every
 * renormalisation interval: the logarithms of R's diagonal are the growth of the volumes
 * the vectors span (Benettin; Shimada–Nagashima), and their time averages the k largest
 * exponents.  Each exponent's uncertainty is the standard error of its block averages; the
 * averaging goes on, block by block, until that of the first is within a target or a cap is
 * reached (lyap_options).
 *
 * A neutral direction (a tangent direction e the flow leaves exactly unchanged, J e = 0 on
 * every piece: MODEL.md §12, the floating axial pair) has exponent 0 whatever the motion
 * does, and would stand in for the largest exponent of a stable orbit.  Where the system
 * names one (lyap_system.neutral), it is kept out by construction: e is the first column of
 * every QR (it stays e, with R's entry 1), so the k vectors span the quotient by e and their
 * exponents are the motion's; with k = n the last is e's own, exactly 0.  Should the
 * direction stop being neutral on some piece (an axial bearing touches), the run drops the
 * projection and starts its average again in the whole tangent space.
 *
 * Generic over the system (function pointers and user data) so that it can be checked on
 * other systems; lyapunov_gear is the gear model of model.h through it.  The forces of the
 * gear model are continuous in the state, so the tangent vectors need no jump (saltation)
 * where a clearance opens or closes (MODEL.md §11) — but J jumps there, and an error-
 * controlled step across a jump of the tangent's derivative shrinks without end; so each
 * switch is located (ERKStep's rootfinding on the system's switching functions), the
 * integration restarts on it, and J is held on the piece's side of every switch.  Jumps in
 * time (the rectangular mesh stiffness) are stops of the integration: the system names them
 * (next_break) and is told when a smooth piece starts (enter_piece), as integ.c does for
 * the gear job.  With k = 0 (the state alone, a baseline) no switch is located.
 */
#ifndef GS_LYAPUNOV_H
#define GS_LYAPUNOV_H

#include <stddef.h>

#include "model.h"
#include "ode.h"
#include "params.h"
#include "status.h"

enum { LYAP_MAX_DIM = 16 };

enum { LYAP_MAX_SWITCHES = 32 };

typedef struct {
    int n;                    /* state dimension, 1 … LYAP_MAX_DIM */
    /* Switching functions (optional: nswitch = 0): where one changes sign the Jacobian
     * jumps (a kink of f).  Each is located and the integration restarted there, and the
     * sides of all (side[i] = ±1, the sign of g_i on the current piece, NULL without
     * switches) are handed to rhs and jacobian, which may hold their piece's branch: the
     * tangent equations then see no jump inside a step. */
    int nswitch;              /* 0 … LYAP_MAX_SWITCHES */
    ode_root_fn switches;
    /* optional: the sides changed (at the start and at every located switch) — where a
     * system derives what it holds per piece from them */
    void (*sides_changed)(void *user, const signed char *side);
    /* ẏ = f(t, y); return non-zero for a failure */
    int (*rhs)(void *user, double t, const double *y, const signed char *side, double *dy);
    /* ∂f/∂y at (t, y), row-major n×n; return non-zero for a failure */
    int (*jacobian)(void *user, double t, const double *y, const signed char *side, double *J);
    /* optional, preferred to jacobian where given: W = ∂f/∂y V for k vectors (column j at
     * V + n j), the product without the matrix */
    int (*tangent)(void *user, double t, const double *y, const signed char *side, int k, const double *V, double *W);
    /* optional: the first time strictly after t at which f jumps in t (INFINITY: none) */
    double (*next_break)(void *user, double t);
    /* optional: a smooth piece [t0, t1] of f starts (t1 may be INFINITY); called before f
     * is evaluated on it */
    void (*enter_piece)(void *user, double t0, double t1);
    /* optional: whether the piece of these sides (NULL without switches) has the system's
     * neutral direction, J e = 0 (returns 1 and fills e, n entries in the units of the
     * state; the same e on every piece that has it), or not (returns 0) */
    int (*neutral)(void *user, const signed char *side, double *e);
    void *user;
    const double *atol;       /* n: absolute tolerance of the state */
    /* n, or NULL for ones: units of the tangent space, v = diag(scale) u.  The exponents do
     * not depend on them; the QR's inner product and the tangent error weights do. */
    const double *scale;
} lyap_system;

/* The averaging: at least `intervals` intervals, in `blocks` blocks of ⌊intervals/blocks⌋
 * intervals; then block by block — merged pairwise into blocks twice as long whenever there
 * are 2·blocks of them, so that they stay long and nearly independent — until the standard
 * error of the first exponent is at most max(err_abs, err_rel·|λ₁|), or max_intervals are
 * averaged.  Without a target (both 0) or a cap above `intervals` the length is fixed. */
typedef struct {
    int k;                    /* exponents wanted, 0 … n (0: the state alone, a baseline) */
    double interval;          /* renormalisation interval (time unit of the system) */
    long discard;             /* intervals integrated before averaging: the vectors align */
    long intervals;           /* intervals averaged at least */
    int blocks;               /* blocks for the uncertainty, 2 … intervals */
    long max_intervals;       /* intervals averaged at most (≤ intervals: exactly intervals) */
    double err_abs, err_rel;  /* the target of λ₁'s standard error (1/time unit, relative) */
    /* optional: called at the end of every interval with the state (n entries) */
    void (*on_interval)(void *ctx, double t, const double *y);
    /* optional: past the minimum, at the end of each block, whether λ₁ and its standard
     * error already say enough (1: stop there, whatever the target) */
    int (*enough)(void *ctx, double lambda1, double err1);
    void *ctx;
    double rtol;              /* relative tolerance of state and tangent vectors */
    double tangent_atol;      /* absolute tolerance of the (scaled, unit) tangent vectors */
    int erk_table;            /* erk_table of params.h */
    double max_steps;         /* steps per renormalisation interval at most */
} lyap_options;

typedef struct {
    int k;
    double lambda[LYAP_MAX_DIM]; /* exponents in 1/(time unit), in the order of the vectors (largest first);
                                  * with neutral, those of the motion, then (k = n) the neutral 0 */
    double error[LYAP_MAX_DIM];  /* standard error of each from its block averages */
    double sum;                  /* Σ of the k exponents (for k = n: the mean of tr J) */
    int blocks;                  /* block averages behind the errors */
    long intervals;              /* intervals averaged */
    int neutral;                 /* the neutral direction was kept out (the exponents are the motion's) */
    int restarted;               /* the average started again when the neutral direction broke */
    double t_start, t_end;       /* the averaging span */
    ode_stats stats;             /* the whole integration's cost (discarded intervals included) */
    long switches;               /* located switches (restarts among stats.restarts) */
} lyap_result;

/* From (t0, y) integrate discard + intervals renormalisation intervals; y (n entries)
 * receives the final state.  The tangent vectors start as k fixed pseudo-random orthonormal
 * vectors.
 * Owns its integrator (and SUNContext) for the call: one call per thread at a time. */
gs_status lyapunov_run(const lyap_system *sys, const lyap_options *opt, double t0, double *y,
                       lyap_result *res, char *err, size_t errlen);

/* Options of the gear model's exponents: k, and the averaging length — at least `periods`
 * stroboscopic periods (run_poincare_period) and min_s seconds, then on to the error target
 * (err_abs 1/s, err_rel) or to max_s seconds, in whole stroboscopic periods (lyap_options;
 * max_s = 0 and no target: exactly the minimum); the renormalisation interval is the mesh
 * period (a whole fraction of every stroboscopic period), one stroboscopic period is
 * discarded; rtol, atol_um and erk_table from the run options (method = erk whatever
 * `method` says); the tangent vectors' absolute tolerance rtol unless tangent_atol is given.
 * With b_b > 0 the common axial shift of the floating pair, z_p = z_g = 1 (MODEL.md §12), is
 * the neutral direction while both axial bearings are inside their clearance: kept out
 * unless full_space. */
typedef struct {
    int k;
    double periods;           /* stroboscopic periods averaged at least */
    int blocks;               /* 0: min(5, periods) for a fixed length (fewer, longer blocks,
                               * whose averages are nearly independent: short ones are
                               * correlated, and their spread understates the uncertainty),
                               * LYAP_GEAR_BLOCKS when the length adapts */
    double tangent_atol;      /* 0: the default (see lyapunov_gear) */
    double min_s, max_s;      /* averaged at least min_s, at most max(max_s, the minimum) seconds */
    double err_abs, err_rel;  /* λ₁'s error target */
    int full_space;           /* keep the neutral direction in (the whole tangent space) */
    /* optional: the state at the end of every stroboscopic period of the integration, the
     * discarded one included */
    void (*strobe)(void *ctx, double t, const double *s);
    void *strobe_ctx;
    /* optional: lyap_options.enough (λ₁ in 1/s) */
    int (*enough)(void *ctx, double lambda1, double err1);
    void *enough_ctx;
} lyap_gear_options;

enum { LYAP_GEAR_BLOCKS = 8 };

/* The k largest exponents (1/s) of the gear model of cfg continued from (t0, s0): s0 and
 * t0 are where a job ended (or rest at t = 0 for a cold start: the start transient is then
 * inside the average).  s_final (may be NULL) receives the state at the end. */
gs_status lyapunov_gear(const gs_config *cfg, const lyap_gear_options *gopt, double t0,
                        const double *s0, double *s_final, lyap_result *res, char *err, size_t errlen);

/* ---- the flow without renormalisation (MODEL.md §12: the monodromy matrix) ---- */

/* A thread's integrator for lyap_flow_run: a system of n states and k tangent vectors. */
typedef struct lyap_flow lyap_flow;

/* What a flow cost; lyap_flow_run adds to it. */
typedef struct {
    ode_stats stats;
    long switches;            /* located switches */
} lyap_flow_stats;

gs_status lyap_flow_create(lyap_flow **f, int n, int k, char *err, size_t errlen);
void lyap_flow_free(lyap_flow *f);

/* From (t0, y) to t1 > t0: the state y (n entries, in and out) and the flow's k tangent
 * vectors V (column j at V + n j, in the system's own units: in, the start vectors; out,
 * their images ∂φ/∂y₀ V — with V = I the monodromy-type matrix of the span), integrated as
 * lyapunov_run integrates them (one error control for both, every switch located and J
 * held on its piece, every break in time stopped at) but never renormalised.  Of opt only
 * rtol, tangent_atol (on the vectors in the units of sys->scale), erk_table and max_steps
 * are used; k and n are the flow's.  With k = 0 no switch is located (the state alone).
 * stats (may be NULL) is added to. */
gs_status lyap_flow_run(lyap_flow *f, const lyap_system *sys, const lyap_options *opt, double t0, double t1,
                        double *y, double *V, lyap_flow_stats *stats, char *err, size_t errlen);

/* The gear model through lyap_flow_run: a thread's workspace for k tangent vectors of the
 * 10 states (k = 10 and V = I: the monodromy matrix, MODEL.md §12). */
typedef struct lyap_gear_flow lyap_gear_flow;

gs_status lyap_gear_flow_create(lyap_gear_flow **f, int k, char *err, size_t errlen);
void lyap_gear_flow_free(lyap_gear_flow *f);

/* The model of cfg->model, with cfg->run's rtol, atol_um, erk_table and max_steps (the
 * tangent vectors' absolute tolerance rtol, in the tangent space of lyapunov_gear:
 * displacements, velocities / ω_m); called again whenever cfg changes. */
gs_status lyap_gear_flow_configure(lyap_gear_flow *f, const gs_config *cfg, char *err, size_t errlen);
const gear_model *lyap_gear_flow_model(const lyap_gear_flow *f);

/* The gear model's flow from (t0, s) to t1: s (10, in and out) and Phi (10 × k, column j
 * at Phi + 10 j, in the state's units) as lyap_flow_run. */
gs_status lyap_gear_flow_run(lyap_gear_flow *f, double t0, double t1, double *s, double *Phi,
                             lyap_flow_stats *stats, char *err, size_t errlen);

#endif
