/* hbm_continue.c — pseudo-arc-length continuation of a harmonic-balance solution in one
 * [model] parameter (include/hbm.h, hbm_continue): the bordered system and its tangent
 * (arc_), the predictor–corrector stepping with its step control (cont_), and the points
 * traced so far (trace_), so that folds are passed and a branch that turns back onto
 * itself stops.
 */
#include "hbm.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hbm_impl.h"
#include "newton.h"

/* Pseudo-arc-length: unknowns u = (X [m], λ [user unit]); the arc is measured in the
 * scaled coordinates z = D u, D = diag(1/μm, …, 1/λ_scale), so that a unit of arc is a
 * micrometre of any transverse coefficient or a hundredth of the parameter range (the
 * axial coefficients are left out of the arc: see arc_tangent). */
typedef struct {
    hbm_problem *hp;
    size_t n;             /* coefficients; the system has n + 1 unknowns */
    double lambda_scale;
    double *tau;          /* tangent in z (n + 1), unit in its transverse and λ part */
    double *row;          /* τ with its axial entries zeroed: the arc-length row */
    double *zp;           /* predictor in z (n + 1) */
    double *J;            /* n × n scratch */
    double *Rl;           /* ∂R/∂λ (n) */
    int param_fail;       /* an iterate asks for a λ outside the key's range */
} arc_ctx;

static double arc_zscale(const arc_ctx *a, size_t j) { return j < a->n ? 1.0 / UM : 1.0 / a->lambda_scale; }

static int arc_set_lambda(arc_ctx *a, double lambda)
{
    char e[256];
    if (hbm_get_param(a->hp) == lambda) return 0;
    if (hbm_set_param(a->hp, lambda, e, sizeof e) != GS_OK) {
        a->param_fail = 1;
        return -1;
    }
    return 0;
}

static int arc_res(void *ctx, const double *u, double *f)
{
    arc_ctx *a = ctx;
    if (arc_set_lambda(a, u[a->n]) != 0) return -1;
    hbm_residual(a->hp, u, f);
    double g = 0;
    for (size_t j = 0; j <= a->n; j++) g += a->row[j] * (arc_zscale(a, j) * u[j] - a->zp[j]);
    f[a->n] = g;
    return 0;
}

/* ∂R/∂λ by a central difference in the parameter (the parameter enters the model
 * through model_init, not through a formula this module could differentiate). */
static int arc_dR_dlambda(arc_ctx *a, const double *X, double lambda, double *Rl)
{
    const double h = 1e-6 * fmax(fabs(lambda), a->lambda_scale);
    if (arc_set_lambda(a, lambda + h) != 0) return -1;
    hbm_residual(a->hp, X, a->hp->Rp);
    if (arc_set_lambda(a, lambda - h) != 0) return -1;
    hbm_residual(a->hp, X, a->hp->Rm);
    if (arc_set_lambda(a, lambda) != 0) return -1;
    for (size_t i = 0; i < a->n; i++) Rl[i] = (a->hp->Rp[i] - a->hp->Rm[i]) / (2 * h);
    return 0;
}

/* The bordered matrix [∂R/∂X ∂R/∂λ; τᵀD] (column-major, (n+1)²) at u. */
static int arc_matrix(arc_ctx *a, const double *u, double *A)
{
    const size_t n = a->n, n1 = n + 1;
    hbm_problem *hp = a->hp;
    if (arc_set_lambda(a, u[n]) != 0) return -1;
    int rc = hp->cfg.hbm.jacobian == HBM_JAC_FD ? hbm_jacobian_fd(hp, u, a->J) : hbm_jacobian(hp, u, a->J);
    if (rc != 0 || arc_dR_dlambda(a, u, u[n], a->Rl) != 0) return -1;
    for (size_t j = 0; j < n; j++) memcpy(A + j * n1, a->J + j * n, n * sizeof *A);
    memcpy(A + n * n1, a->Rl, n * sizeof *A);
    for (size_t j = 0; j < n1; j++) A[j * n1 + n] = a->row[j] * arc_zscale(a, j);
    return 0;
}

static int arc_jac(void *ctx, const double *u, const double *f, double *A)
{
    (void)f;
    return arc_matrix(ctx, u, A);
}

/* New tangent at u: solve [∂R/∂X ∂R/∂λ; ρ_oldᵀD] w = e_{n+1} (ρ: the arc-length row);
 * τ = Dw/|Dw| keeps the orientation of τ_old (ρ_oldᵀ D w = 1 > 0), which is what carries
 * the curve round folds.  The arc is measured in the transverse coefficients and λ only:
 * the axial ones are driven by them (MODEL.md §5) and turn with them, and leaving them out
 * of the row keeps the bordered matrix block lower triangular (newton_blocklu).
 * reuse: bl already holds the corrector's last factorisation — the bordered matrix at its
 * last-but-one iterate with the same row ρ_old — which is good enough for a predictor
 * direction and saves a Jacobian and an LU per point. */
static int arc_tangent(arc_ctx *a, const double *u, double *A, newton_blocklu *bl, double *w, int reuse)
{
    const size_t n1 = a->n + 1;
    if (!reuse) {
        if (arc_matrix(a, u, A) != 0) return -1;
        if (newton_blocklu_factor(bl, A) != 0) return -1;
    }
    memset(w, 0, n1 * sizeof *w);
    w[n1 - 1] = 1.0;
    newton_blocklu_solve(bl, w);
    double norm = 0;
    for (size_t j = 0; j < n1; j++) {
        w[j] *= arc_zscale(a, j);
        if (!hbm_is_axial(a->hp, j)) norm += w[j] * w[j];
    }
    norm = sqrt(norm);
    if (!(norm > 0) || !isfinite(norm)) return -1;
    for (size_t j = 0; j < n1; j++) {
        a->tau[j] = w[j] / norm;
        a->row[j] = hbm_is_axial(a->hp, j) ? 0.0 : a->tau[j];
    }
    return 0;
}

/* The largest change of max |μ| between neighbouring continuation points (above the
 * floor step): larger changes are refined. */
#define HBM_MAX_MULTIPLIER_STEP 0.1

/* The step limit that keeps the continuation from stepping over a change of stability
 * (hbm.h): m0, m1 are the largest multipliers at the last two points u0, u1 (arc distance
 * d apart, measured as the arc is); extrapolating m linearly, a step toward |μ| = 1 is
 * held to half the distance predicted to reach it, one away from it to twice that
 * distance, and neither below floor.  Returns the limited step. */
static double arc_stability_step(const arc_ctx *a, const double *u0, const double *u1, double m0, double m1, double ds,
                             double floor)
{
    double d = 0;
    for (size_t j = 0; j <= a->n; j++)
        if (!hbm_is_axial(a->hp, j)) d += pow(arc_zscale(a, j) * (u1[j] - u0[j]), 2);
    d = sqrt(d);
    const double dm = m1 - m0;
    if (!(d > 0) || dm == 0 || !isfinite(dm)) return ds;
    const double reach = fabs(1.0 - m1) * d / fabs(dm);
    const int toward = (1.0 - m1) * dm > 0;
    const double lim = fmax(floor, toward ? 0.25 * reach : reach);
    return fmin(ds, lim);
}

/* The points traced so far, in the arc's scaled coordinates (transverse coefficients and
 * λ; the axial ones are left out of the arc). */
typedef struct {
    double *z;
    size_t rows, cap, dim;
} trace;

static int trace_push(const arc_ctx *a, trace *tr, const double *u)
{
    if (!tr->dim)
        for (size_t j = 0; j <= a->n; j++) tr->dim += !hbm_is_axial(a->hp, j);
    if (tr->rows == tr->cap) {
        const size_t cap = tr->cap ? 2 * tr->cap : 256;
        double *z = realloc(tr->z, cap * tr->dim * sizeof *z);
        if (!z) return -1;
        tr->z = z, tr->cap = cap;
    }
    double *r = tr->z + tr->rows++ * tr->dim;
    for (size_t j = 0, k = 0; j <= a->n; j++)
        if (!hbm_is_axial(a->hp, j)) r[k++] = arc_zscale(a, j) * u[j];
    return 0;
}

/* The new point u1 (one step from u0) lies closer to a point traced before — not one of
 * the last three — than half that step: at a non-smooth corner the arc-length corrector
 * can turn onto the part of the branch it came along, and would trace it again. */
static int trace_retraced(const arc_ctx *a, const trace *tr, const double *u0, const double *u1)
{
    double step = 0;
    for (size_t j = 0; j <= a->n; j++)
        if (!hbm_is_axial(a->hp, j)) step += pow(arc_zscale(a, j) * (u1[j] - u0[j]), 2);
    const double lim = 0.25 * step; /* (half the step)² */
    for (size_t r = 0; r + 3 < tr->rows; r++) {
        const double *z = tr->z + r * tr->dim;
        double d = 0;
        for (size_t j = 0, k = 0; j <= a->n && d < lim; j++)
            if (!hbm_is_axial(a->hp, j)) d += pow(arc_zscale(a, j) * u1[j] - z[k++], 2);
        if (d < lim) return 1;
    }
    return 0;
}

/* The continuation's workspace and step control (hbm_continue).  Arc steps ds are in
 * z-units: the parameter alone spans 100 of them over the range. */
typedef struct {
    hbm_problem *hp;
    arc_ctx a;
    double *u, *u0;         /* the point being solved and the last accepted one (n + 1) */
    double *A, *w;          /* bordered matrix ((n + 1)²) and the tangent's solution (n + 1) */
    size_t *perm;           /* unknowns, transverse ones first (newton_blocklu) */
    size_t lead;            /* the transverse block's size */
    newton_blocklu bl;
    int bl_ok;
    double *us, *fs;        /* Newton's unknown and residual scales */
    trace hist;
    newton_options no;      /* the corrector's */
    double dir;             /* +1 or −1: the direction from `from` to `to` */
    double ds, ds_init, ds_min, ds_max, ds_floor;
    double m_prev;          /* largest multiplier of the last accepted point */
    int jumps;              /* jumps over a stalled corner since the last accepted point */
    double *failed_param, *failed_residual;
} continuation;

/* One predictor–corrector step. */
typedef struct {
    gs_status st;           /* the corrector's */
    double lam_pred;        /* the predictor's parameter */
    int past_end;           /* the point is the last one, on `to` */
    int fresh_lu;           /* the corrector factorised the bordered matrix (arc_tangent reuses it) */
    newton_stats ns;
} arc_step;

static void cont_free(continuation *c)
{
    free(c->hist.z);
    free(c->u);
    free(c->u0);
    free(c->A);
    free(c->w);
    if (c->bl_ok) newton_blocklu_free(&c->bl);
    free(c->perm);
    free(c->a.tau);
    free(c->a.row);
    free(c->a.zp);
    free(c->a.J);
    free(c->a.Rl);
    free(c->us);
    free(c->fs);
}

static gs_status cont_alloc(continuation *c, hbm_problem *hp, char *err, size_t errlen)
{
    const size_t n = (size_t)hp->n, n1 = n + 1;
    c->hp = hp;
    c->u = calloc(n1, sizeof *c->u);
    c->u0 = calloc(n1, sizeof *c->u0);
    c->A = malloc(n1 * n1 * sizeof *c->A);
    c->w = malloc(n1 * sizeof *c->w);
    c->perm = malloc(n1 * sizeof *c->perm);
    c->lead = c->perm ? hbm_transverse_first(hp, 1, c->perm) : 0;
    c->bl_ok = c->perm && newton_blocklu_init(&c->bl, n1, c->lead, c->perm) == 0;
    c->a = (arc_ctx){.hp = hp, .n = n};
    c->a.tau = calloc(n1, sizeof *c->a.tau);
    c->a.row = calloc(n1, sizeof *c->a.row);
    c->a.zp = calloc(n1, sizeof *c->a.zp);
    c->a.J = malloc(n * n * sizeof *c->a.J);
    c->a.Rl = malloc(n * sizeof *c->a.Rl);
    if (!c->u || !c->u0 || !c->A || !c->w || !c->bl_ok || !c->a.tau || !c->a.row || !c->a.zp || !c->a.J ||
        !c->a.Rl || hbm_scales(hp, n1, &c->us, &c->fs) != GS_OK)
        return gs_fail(err, errlen, GS_ERR_NOMEM, "hbm: out of memory (continuation of %zu unknowns)", n1);
    return GS_OK;
}

/* The first point: Newton at fixed parameter from the linear solution moved into contact,
 * with a homotopy in e_r if that fails (hbm_solve_cold), and its multipliers. */
static gs_status cont_first_point(continuation *c, hbm_solve_info *info, char *msg, size_t msglen, char *err,
                                  size_t errlen)
{
    hbm_problem *hp = c->hp;
    gs_status st = hbm_solve_cold(hp, c->u, info, msg, msglen);
    if (st != GS_OK) {
        if (c->failed_param) *c->failed_param = hbm_get_param(hp);
        if (c->failed_residual) *c->failed_residual = info->residual;
        if (info->singular)
            return gs_fail(err, errlen, st, "hbm: at %s = %g %s", hp->param_key->name, hbm_get_param(hp), msg);
        return gs_fail(err, errlen, st,
                       "hbm: at %s = %g %s; the response there may not be periodic (`gearsweep sim` shows it) or "
                       "be reached only by a continuation (from, to) from a periodic point",
                       hp->param_key->name, hbm_get_param(hp), msg);
    }
    c->u[c->a.n] = hbm_get_param(hp);
    if ((st = hbm_floquet(hp, c->u, 0, info->mu_re, info->mu_im, &info->max_multiplier, err, errlen)) != GS_OK)
        return st;
    if (trace_push(&c->a, &c->hist, c->u) != 0)
        return gs_fail(err, errlen, GS_ERR_NOMEM, "hbm: out of memory (continuation history)");
    return GS_OK;
}

/* The corrector's Newton options: scaled like the arc, block LU on the bordered matrix. */
static void cont_newton_options(continuation *c)
{
    const size_t n = c->a.n, n1 = n + 1;
    for (size_t j = 0; j < n1; j++) c->fs[j] = j < n ? 1.0 / c->hp->F_ref : 1.0;
    for (size_t j = 0; j < n1; j++) c->us[j] = arc_zscale(&c->a, j);
    newton_options *no = &c->no;
    newton_default_options(no);
    no->fnorm_tol = c->hp->cfg.hbm.tol;
    no->max_iters = 40;
    no->max_step = 1e4;
    no->u_scale = c->us;
    no->f_scale = c->fs;
    no->block_lead = c->lead;
    no->block_perm = c->perm;
    no->lu = &c->bl;
    no->polish = 1; /* each point converged to rounding; the tangent reuses the polishing LU */
}

/* Step sizes, the first tangent (pointing from `from` to `to`) and the corrector's options;
 * m_first: the first point's largest multiplier. */
static gs_status cont_start(continuation *c, double m_first, char *err, size_t errlen)
{
    const hbm_options *o = &c->hp->cfg.hbm;
    const size_t n = c->a.n;
    c->dir = o->to > o->from ? 1.0 : -1.0;
    const double range = fabs(o->to - o->from);
    c->a.lambda_scale = range / 100.0;
    c->ds = (o->step > 0 ? o->step : range / 100.0) / c->a.lambda_scale;
    c->ds_init = c->ds, c->ds_min = c->ds / 1024.0, c->ds_max = c->ds * 2.0, c->ds_floor = c->ds / 64.0;
    c->m_prev = m_first;
    c->jumps = 0;
    memset(c->a.tau, 0, (n + 1) * sizeof *c->a.tau);
    c->a.tau[n] = c->dir;
    c->a.row[n] = c->dir;
    if (arc_tangent(&c->a, c->u, c->A, &c->bl, c->w, 0) != 0)
        return gs_fail(err, errlen, GS_ERR_SOLVER, "hbm: singular tangent at %s = %g", c->hp->param_key->name,
                       c->u[n]);
    cont_newton_options(c);
    return GS_OK;
}

/* Back to the last accepted point. */
static void cont_restore(continuation *c)
{
    memcpy(c->u, c->u0, (c->a.n + 1) * sizeof *c->u);
    arc_set_lambda(&c->a, c->u[c->a.n]);
}

/* Predictor: ds along the tangent from the last accepted point (a.zp, in z). */
static void cont_predict(continuation *c, arc_step *s)
{
    const size_t n = c->a.n;
    memcpy(c->u0, c->u, (n + 1) * sizeof *c->u);
    for (size_t j = 0; j <= n; j++) c->a.zp[j] = arc_zscale(&c->a, j) * c->u0[j] + c->ds * c->a.tau[j];
    s->lam_pred = c->a.zp[n] * c->a.lambda_scale;
    s->past_end = (s->lam_pred - c->hp->cfg.hbm.to) * c->dir >= 0;
    s->ns = (newton_stats){.fnorm = NAN};
    s->fresh_lu = 0;
    c->a.param_fail = 0;
}

/* Newton at the fixed parameter `to` from u: the last point lies on `to` exactly. */
static gs_status cont_solve_at_end(continuation *c, hbm_solve_info *info, char *msg, size_t msglen)
{
    const double to = c->hp->cfg.hbm.to;
    c->u[c->a.n] = to;
    return arc_set_lambda(&c->a, to) != 0 ? GS_ERR_INPUT : hbm_solve(c->hp, c->u, info, msg, msglen);
}

/* Corrector: Newton on the bordered system from the predictor; a predictor past `to` is cut
 * back to `to`, and a corrector that slides past `to` finishes there, both at fixed
 * parameter. */
static void cont_correct(continuation *c, arc_step *s, hbm_solve_info *info, char *msg, size_t msglen)
{
    const size_t n = c->a.n;
    const double to = c->hp->cfg.hbm.to;
    if (s->past_end) {
        const double shrink = (to - c->u0[n]) / (s->lam_pred - c->u0[n]);
        for (size_t j = 0; j < n; j++) c->u[j] = c->u0[j] + shrink * c->ds * c->a.tau[j] / arc_zscale(&c->a, j);
        s->st = cont_solve_at_end(c, info, msg, msglen);
        s->ns.iters = info->iters;
        s->ns.fnorm = info->residual;
        return;
    }
    for (size_t j = 0; j <= n; j++) c->u[j] = c->a.zp[j] / arc_zscale(&c->a, j);
    const long f0 = c->bl.factorizations;
    s->st = newton_solve(n + 1, c->u, arc_res, arc_jac, &c->a, &c->no, &s->ns, msg, msglen);
    s->fresh_lu = s->st == GS_OK && c->bl.factorizations > f0;
    info->iters = s->ns.iters;
    info->residual = s->ns.fnorm;
    if (s->st == GS_OK && (c->u[n] - to) * c->dir > 0) {
        s->past_end = 1;
        s->st = cont_solve_at_end(c, info, msg, msglen);
        s->ns.fnorm = info->residual;
    }
}

/* A converged point is accepted only near its predictor and without a jump in stability
 * that a smaller step could resolve (hbm.h); otherwise *refine is set, u goes back to the
 * last accepted point and the step is halved (not below ds_floor). */
static gs_status cont_refine(continuation *c, const arc_step *s, hbm_solve_info *info, int *refine, char *err,
                             size_t errlen)
{
    hbm_problem *hp = c->hp;
    const size_t n = c->a.n;
    *refine = 0;
    arc_set_lambda(&c->a, c->u[n]);
    gs_status st = hbm_floquet(hp, c->u, 0, info->mu_re, info->mu_im, &info->max_multiplier, err, errlen);
    if (st != GS_OK) return st;
    double off = 0;
    for (size_t j = 0; j <= n; j++)
        if (!hbm_is_axial(hp, j)) off += pow(arc_zscale(&c->a, j) * c->u[j] - c->a.zp[j], 2);
    const int far = !s->past_end && sqrt(off) > 0.3 * c->ds;
    const int jump = fabs(info->max_multiplier - c->m_prev) > HBM_MAX_MULTIPLIER_STEP;
    if ((far || jump) && c->ds > c->ds_floor) {
        cont_restore(c);
        c->ds = fmax(0.5 * c->ds, c->ds_floor);
        *refine = 1;
    }
    return GS_OK;
}

/* The corrector failed: back to the last accepted point and halve the step; below ds_min
 * jump over the trouble instead, with steps of 1, 2 and 4 times the initial one (a grazing
 * contact makes the branch non-smooth: small steps stall at the corner, a step of the
 * initial size or more may land on the smooth part beyond it).  Returns 1 when the
 * continuation stops here, with err saying where and why (the curve so far stands). */
static int cont_step_failed(continuation *c, const arc_step *s, const char *msg, char *err, size_t errlen)
{
    cont_restore(c);
    if (c->jumps == 0) c->ds *= 0.5;
    const int may_jump = c->jumps < 3 && !c->a.param_fail;
    if (may_jump && (c->ds < c->ds_min || c->jumps > 0)) {
        c->ds = c->ds_init * (double)(1 << c->jumps);
        c->jumps++;
        return 0;
    }
    if (!(c->ds < c->ds_min || c->jumps > 0 || c->a.param_fail)) return 0;
    if (c->failed_param) *c->failed_param = s->lam_pred;
    if (c->failed_residual) *c->failed_residual = s->ns.fnorm;
    snprintf(err, errlen, "hbm: continuation stopped near %s = %g (residual %.3g): %s", c->hp->param_key->name,
             s->lam_pred, s->ns.fnorm,
             c->a.param_fail ? "the corrector diverged (an iterate asked for the parameter outside its range)" : msg);
    return 1;
}

/* Step adaptation on the corrector's effort and on the multipliers (stability_step), then
 * the tangent at the new point u. */
static gs_status cont_next_step(continuation *c, const arc_step *s, double m, char *err, size_t errlen)
{
    if (s->ns.iters <= 3) c->ds = fmin(c->ds * 1.5, c->ds_max);
    else if (s->ns.iters > 6) c->ds *= 0.7;
    c->ds = arc_stability_step(&c->a, c->u0, c->u, c->m_prev, m, c->ds, c->ds_floor);
    c->m_prev = m;
    if (arc_tangent(&c->a, c->u, c->A, &c->bl, c->w, s->fresh_lu) != 0)
        return gs_fail(err, errlen, GS_ERR_SOLVER, "hbm: singular tangent at %s = %g", c->hp->param_key->name,
                       c->u[c->a.n]);
    return GS_OK;
}

/* The accepted point u goes to on_point, unless the branch turns back onto the part
 * already traced; *stop is set when the continuation ends here. */
static gs_status cont_accept(continuation *c, const arc_step *s, const hbm_solve_info *info, hbm_point_fn on_point,
                             void *ctx, long *n_points, int *stop, char *err, size_t errlen)
{
    hbm_problem *hp = c->hp;
    const size_t n = c->a.n;
    c->jumps = 0;
    *stop = 1;
    if (trace_retraced(&c->a, &c->hist, c->u0, c->u)) {
        if (c->failed_param) *c->failed_param = c->u0[n];
        snprintf(err, errlen,
                 "hbm: continuation stopped near %s = %g: the branch turned back onto the part already traced "
                 "(a non-smooth corner where a contact grazes); a continuation started beyond it may go on",
                 hp->param_key->name, c->u0[n]);
        return GS_OK; /* the curve so far stands; the caller reports where it stopped */
    }
    if (trace_push(&c->a, &c->hist, c->u) != 0)
        return gs_fail(err, errlen, GS_ERR_NOMEM, "hbm: out of memory (continuation history)");
    (*n_points)++;
    if (on_point(ctx, hp, c->u[n], c->u, info) != 0 || s->past_end) return GS_OK;
    gs_status st = cont_next_step(c, s, info->max_multiplier, err, errlen);
    /* going on unless it left the range on the far side of `from` (the branch turned back
     * past it) */
    *stop = st != GS_OK || (c->u[n] - c->hp->cfg.hbm.from) * c->dir < 0;
    return st;
}

gs_status hbm_continue(hbm_problem *hp, hbm_point_fn on_point, void *ctx, long *n_points,
                       double *failed_param, double *failed_residual, char *err, size_t errlen)
{
    const hbm_options *o = &hp->cfg.hbm;
    *n_points = 0;
    if (failed_param) *failed_param = NAN;
    if (failed_residual) *failed_residual = NAN;
    const int have_range = isfinite(o->from) && isfinite(o->to); /* checked in hbm_create */
    gs_status st;
    if (have_range && (st = hbm_set_param(hp, o->from, err, errlen)) != GS_OK) return st;

    continuation c = {.failed_param = failed_param, .failed_residual = failed_residual};
    hbm_solve_info info = {.iters = 0, .residual = NAN};
    char msg[512];
    if ((st = cont_alloc(&c, hp, err, errlen)) != GS_OK ||
        (st = cont_first_point(&c, &info, msg, sizeof msg, err, errlen)) != GS_OK)
        goto done;
    (*n_points)++;
    if (on_point(ctx, hp, c.u[hp->n], c.u, &info) != 0 || !have_range) goto done;
    if ((st = cont_start(&c, info.max_multiplier, err, errlen)) != GS_OK) goto done;
    for (int stop = 0; !stop && *n_points < o->max_points;) {
        arc_step s;
        cont_predict(&c, &s);
        cont_correct(&c, &s, &info, msg, sizeof msg);
        int refine = 0;
        if (s.st == GS_OK && (st = cont_refine(&c, &s, &info, &refine, err, errlen)) != GS_OK) goto done;
        if (s.st != GS_OK) stop = cont_step_failed(&c, &s, msg, err, errlen);
        else if (!refine && (st = cont_accept(&c, &s, &info, on_point, ctx, n_points, &stop, err, errlen)) != GS_OK)
            goto done;
    }
    st = GS_OK;
done:
    cont_free(&c);
    return st;
}
