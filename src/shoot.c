/* shoot.c — periodic orbits by shooting: period map, monodromy, Newton (MODEL.md §12). */
#include "shoot.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "integ.h"
#include "lyapunov.h"
#include "modes.h"
#include "tolerance.h"

void dgesv_(const int *n, const int *nrhs, double *a, const int *lda, int *ipiv, double *b, const int *ldb, int *info);

const char *const shoot_zone_names[SHOOT_ZONES] = {"y_p", "z_p", "y_g", "z_g", "delta_y", "delta_z"};

/* Φ_j e = e within this (scaled max norm): the axial pair floats over segment j. */
#define FLOAT_TOL 1e-9

struct shoot_problem {
    gs_config cfg;               /* as run: the parameter applied, run.rtol = opt.rtol */
    gear_model model;
    const config_key *param;
    shoot_options opt;
    int m, shaft_base;
    double D[SHOOT_N];           /* state scales of the scaled system (fixed at creation) */
    double lambda_ref;
    double W[SHOOT_N];           /* the arclength's weights of the scaled states */
    lyap_gear_flow *tangent;     /* ten tangent columns */
    lyap_gear_flow *state;       /* the state alone (the parameter's differences) */
    integ_workspace *ws;         /* the measurement */
    double *Phi;                 /* m × 100: the last evaluation's segment matrices, column-major, SI */
    double *R;                   /* 10 m: its residual, SI */
    double *F_lambda;            /* 10 m: ∂R/∂λ per user unit of the parameter */
    double *A, *b;               /* the dense system, (10 m + 2)² and 10 m + 2 */
    int *ipiv;
    double *S_try;               /* 10 m */
    double M[SHOOT_N * SHOOT_N]; /* the last solve's monodromy (SI) */
    int floating;                /* the last evaluation's */
    double axial_row[SHOOT_N];   /* ∇ of the axial-centre condition (SI) */
    double axial_col[SHOOT_N];   /* the bordering column: ∇I (SI) */
};

/* ---- set-up ---- */

static gs_status configure(shoot_problem *sp, char *err, size_t errlen)
{
    gs_status st = model_init(&sp->model, &sp->cfg.model, err, errlen);
    if (st == GS_OK) st = lyap_gear_flow_configure(sp->tangent, &sp->cfg, err, errlen);
    if (st == GS_OK) st = lyap_gear_flow_configure(sp->state, &sp->cfg, err, errlen);
    return st;
}

double shoot_common_period(const shoot_problem *sp)
{
    return sp->shaft_base ? sp->model.d.shaft_period : sp->model.d.mesh_period;
}

double shoot_period(const shoot_problem *sp) { return sp->opt.period * shoot_common_period(sp); }

int shoot_segments(const shoot_problem *sp) { return sp->m; }
int shoot_period_count(const shoot_problem *sp) { return sp->opt.period; }
int shoot_shaft_base(const shoot_problem *sp) { return sp->shaft_base; }
size_t shoot_unknowns(const shoot_problem *sp) { return (size_t)sp->m * SHOOT_N; }
const gs_config *shoot_config(const shoot_problem *sp) { return &sp->cfg; }
const gear_model *shoot_model(const shoot_problem *sp) { return &sp->model; }
const double *shoot_scales(const shoot_problem *sp) { return sp->D; }
void shoot_set_lambda_ref(shoot_problem *sp, double ref) { sp->lambda_ref = ref > 0 ? ref : 1.0; }

double shoot_get_param(const shoot_problem *sp) { return sp->param ? config_get_user(&sp->cfg, sp->param) : NAN; }

gs_status shoot_set_param(shoot_problem *sp, double value, char *err, size_t errlen)
{
    if (!sp->param) return gs_fail(err, errlen, GS_ERR_INTERNAL, "shoot: no continuation parameter");
    char buf[64];
    snprintf(buf, sizeof buf, "%.17g", value);
    gs_config c = sp->cfg;
    gs_status st = config_set(&c, sp->param->section, sp->param->name, buf, err, errlen);
    if (st != GS_OK) return st;
    gear_derived d;
    if ((st = params_derive(&c.model, &d, err, errlen)) != GS_OK) return st;
    sp->cfg = c;
    return configure(sp, err, errlen);
}

gs_status shoot_create(shoot_problem **out, const gs_config *cfg, const config_key *param, const shoot_options *opt,
                       char *err, size_t errlen)
{
    *out = NULL;
    if (opt->period < 1) return gs_fail(err, errlen, GS_ERR_INPUT, "period: %d common periods (p ≥ 1)", opt->period);
    if (opt->segments < 0) return gs_fail(err, errlen, GS_ERR_INPUT, "segments: %d is negative", opt->segments);
    if (!(opt->rtol > 0) || !(opt->tol > 0) || opt->max_iters < 1)
        return gs_fail(err, errlen, GS_ERR_INPUT, "shoot: rtol, tol and max_iters must be positive");
    if (param && (strcmp(param->section, "model") || param->type != KEY_REAL))
        return gs_fail(err, errlen, GS_ERR_INPUT, "param: %s is not a real [model] key", param->name);
    shoot_problem *sp = calloc(1, sizeof *sp);
    if (!sp) return gs_fail(err, errlen, GS_ERR_NOMEM, "shoot: out of memory");
    sp->cfg = *cfg;
    sp->cfg.run.rtol = opt->rtol;
    sp->cfg.run.method = METHOD_ERK;
    sp->param = param;
    sp->opt = *opt;
    sp->lambda_ref = 1.0;
    /* the base of the common period (MODEL.md §12): one for the whole problem, so that a
     * continuation in τ does not change the period under the orbit */
    sp->shaft_base = cfg->model.torque_fluct != 0.0 || (param && !strcmp(param->name, "torque_fluct"));
    gs_status st = lyap_gear_flow_create(&sp->tangent, SHOOT_N, err, errlen);
    if (st == GS_OK) st = lyap_gear_flow_create(&sp->state, 0, err, errlen);
    if (st == GS_OK) st = integ_workspace_create(&sp->ws, err, errlen);
    if (st == GS_OK) st = configure(sp, err, errlen);
    if (st != GS_OK) {
        shoot_free(sp);
        return st;
    }
    /* segments: at most 5 mesh periods each, at least one per common period */
    const int per_tc = sp->shaft_base ? sp->model.p.teeth_pinion : 1;
    sp->m = opt->segments > 0 ? opt->segments : opt->period * ((per_tc + 4) / 5);
    if (sp->m > 4096) {
        shoot_free(sp);
        return gs_fail(err, errlen, GS_ERR_INPUT, "segments: %d segments per period is more than 4096", sp->m);
    }
    tolerance_scales(&sp->model, sp->D);
    /* the arclength: the axial states, driven one way by the transverse ones (MODEL.md §5),
     * follow them, so they weigh little (as harmonic balance measures its arc in the
     * transverse coefficients) — not nothing, so that an axial-only turn stays regular */
    for (int i = 0; i < SHOOT_N; i++) {
        const int q = i % MODEL_DOF;
        sp->W[i] = (q == Q_ZP || q == Q_ZG) ? SHOOT_AXIAL_ARC_WEIGHT : 1.0;
    }
    const size_t n = shoot_unknowns(sp), N = n + 2;
    sp->Phi = malloc((size_t)sp->m * SHOOT_N * SHOOT_N * sizeof *sp->Phi);
    sp->R = malloc(n * sizeof *sp->R);
    sp->F_lambda = malloc(n * sizeof *sp->F_lambda);
    sp->A = malloc(N * N * sizeof *sp->A);
    sp->b = malloc(N * sizeof *sp->b);
    sp->ipiv = malloc(N * sizeof *sp->ipiv);
    sp->S_try = malloc(n * sizeof *sp->S_try);
    if (!sp->Phi || !sp->R || !sp->F_lambda || !sp->A || !sp->b || !sp->ipiv || !sp->S_try) {
        shoot_free(sp);
        return gs_fail(err, errlen, GS_ERR_NOMEM, "shoot: out of memory for %d segments", opt->segments);
    }
    /* the axial invariant I = m_p ż_p + m_g ż_g + c_z (z_p + z_g) (MODEL.md §12) */
    const gear_params *p = &sp->model.p;
    sp->axial_col[Q_ZP] = sp->axial_col[Q_ZG] = p->bearing_c_axial;
    sp->axial_col[MODEL_DOF + Q_ZP] = p->mass_pinion;
    sp->axial_col[MODEL_DOF + Q_ZG] = p->mass_gear;
    if (p->bearing_c_axial > 0)
        memcpy(sp->axial_row, sp->axial_col, sizeof sp->axial_row);
    else
        sp->axial_row[Q_ZP] = sp->axial_row[Q_ZG] = 1.0;
    *out = sp;
    return GS_OK;
}

void shoot_free(shoot_problem *sp)
{
    if (!sp) return;
    lyap_gear_flow_free(sp->tangent);
    lyap_gear_flow_free(sp->state);
    integ_workspace_free(sp->ws);
    free(sp->Phi);
    free(sp->R);
    free(sp->F_lambda);
    free(sp->A);
    free(sp->b);
    free(sp->ipiv);
    free(sp->S_try);
    free(sp);
}

double shoot_arc_dot(const shoot_problem *sp, const double *a, const double *b)
{
    const size_t n = shoot_unknowns(sp);
    double v = a[n] * b[n];
    for (size_t i = 0; i < n; i++) v += sp->W[i % SHOOT_N] * a[i] * b[i];
    return v;
}

/* ---- the period map ---- */

static double segment_time(const shoot_problem *sp, int j) { return shoot_period(sp) * j / sp->m; }

/* R (and with jac the segment matrices Φ_j) at S; *steps counts the integration. */
static gs_status evaluate(shoot_problem *sp, const double *S, int jac, long *steps, char *err, size_t errlen)
{
    const int m = sp->m;
    for (int j = 0; j < m; j++) {
        double s[SHOOT_N];
        memcpy(s, S + (size_t)j * SHOOT_N, sizeof s);
        lyap_flow_stats fs = {0};
        gs_status st;
        const double t0 = segment_time(sp, j), t1 = segment_time(sp, j + 1);
        if (jac) {
            double *P = sp->Phi + (size_t)j * SHOOT_N * SHOOT_N;
            memset(P, 0, SHOOT_N * SHOOT_N * sizeof *P);
            for (int i = 0; i < SHOOT_N; i++) P[i * SHOOT_N + i] = 1.0;
            st = lyap_gear_flow_run(sp->tangent, t0, t1, s, P, &fs, err, errlen);
        } else {
            st = lyap_gear_flow_run(sp->state, t0, t1, s, NULL, &fs, err, errlen);
        }
        if (steps) *steps += fs.stats.steps;
        if (st != GS_OK) return st;
        const double *next = S + (size_t)((j + 1) % m) * SHOOT_N;
        for (int i = 0; i < SHOOT_N; i++) sp->R[(size_t)j * SHOOT_N + i] = s[i] - next[i];
    }
    if (jac) {
        /* floating: every Φ_j keeps e = (z_p, z_g) = (1, 1) (MODEL.md §12) */
        sp->floating = sp->model.d.b_b > 0;
        for (int j = 0; j < m && sp->floating; j++) {
            const double *P = sp->Phi + (size_t)j * SHOOT_N * SHOOT_N;
            for (int i = 0; i < SHOOT_N; i++) {
                const double ei = (i == Q_ZP || i == Q_ZG) ? 1.0 : 0.0;
                const double pe = P[Q_ZP * SHOOT_N + i] + P[Q_ZG * SHOOT_N + i];
                /* in scaled units: (D⁻¹ Φ D)(D⁻¹ e) − D⁻¹ e */
                if (fabs(pe - ei) / sp->D[i] > FLOAT_TOL * (1.0 / sp->D[Q_ZP] + 1.0 / sp->D[Q_ZG])) sp->floating = 0;
            }
        }
    }
    return GS_OK;
}

/* ∂R/∂λ by central differences of the state's flow (the parameter moves the period too,
 * so the segment ends move with it); the parameter is restored. */
static gs_status lambda_column(shoot_problem *sp, const double *S, long *steps, char *err, size_t errlen)
{
    const size_t n = shoot_unknowns(sp);
    const double lam = shoot_get_param(sp);
    const double h = 1e-4 * sp->lambda_ref;
    double *keep = malloc(n * sizeof *keep);
    if (!keep) return gs_fail(err, errlen, GS_ERR_NOMEM, "shoot: out of memory");
    memcpy(keep, sp->R, n * sizeof *keep);
    gs_status st = shoot_set_param(sp, lam + h, err, errlen);
    if (st == GS_OK) st = evaluate(sp, S, 0, steps, err, errlen);
    if (st == GS_OK) memcpy(sp->F_lambda, sp->R, n * sizeof *sp->R);
    if (st == GS_OK) st = shoot_set_param(sp, lam - h, err, errlen);
    if (st == GS_OK) st = evaluate(sp, S, 0, steps, err, errlen);
    if (st == GS_OK)
        for (size_t i = 0; i < n; i++) sp->F_lambda[i] = (sp->F_lambda[i] - sp->R[i]) / (2 * h);
    const gs_status rs = shoot_set_param(sp, lam, err, st == GS_OK ? errlen : 0);
    memcpy(sp->R, keep, n * sizeof *keep);
    free(keep);
    return st != GS_OK ? st : rs;
}

/* ---- the linear system ---- */

static double axial_value(const shoot_problem *sp, const double *s)
{
    double v = 0;
    for (int i = 0; i < SHOOT_N; i++) v += sp->axial_row[i] * s[i];
    return v;
}

/* The norm that scales the axial-centre row: |D ∇g|. */
static double axial_norm(const shoot_problem *sp)
{
    double v = 0;
    for (int i = 0; i < SHOOT_N; i++) v += pow(sp->D[i] * sp->axial_row[i], 2);
    return sqrt(v);
}

/* The scaled Jacobian into sp->A (column-major, order N): rows 0 … 10m−1 the orbit
 * equations, then the axial-centre row when floating, then the arclength row when tan;
 * columns the scaled states, then λ (when tan), then ν (when floating).  Returns N. */
static int assemble(shoot_problem *sp, const double *tan)
{
    const int m = sp->m, n = m * SHOOT_N;
    const int with_lambda = tan != NULL, fl = sp->floating;
    const int N = n + with_lambda + fl;
    const int col_lambda = n, col_nu = n + with_lambda;
    const int row_axial = n, row_arc = n + fl;
    double *A = sp->A;
    memset(A, 0, (size_t)N * (size_t)N * sizeof *A);
#define AT(r, c) A[(size_t)(c) * (size_t)N + (size_t)(r)]
    for (int j = 0; j < m; j++) {
        const double *P = sp->Phi + (size_t)j * SHOOT_N * SHOOT_N;
        const int r0 = j * SHOOT_N, c0 = j * SHOOT_N, c1 = ((j + 1) % m) * SHOOT_N;
        for (int c = 0; c < SHOOT_N; c++)
            for (int r = 0; r < SHOOT_N; r++) AT(r0 + r, c0 + c) += P[c * SHOOT_N + r] * sp->D[c] / sp->D[r];
        for (int i = 0; i < SHOOT_N; i++) AT(r0 + i, c1 + i) -= 1.0;
        if (with_lambda)
            for (int r = 0; r < SHOOT_N; r++) AT(r0 + r, col_lambda) = sp->F_lambda[r0 + r] * sp->lambda_ref / sp->D[r];
        if (fl)
            for (int r = 0; r < SHOOT_N; r++) AT(r0 + r, col_nu) = sp->axial_col[r] * sp->D[r];
    }
    if (fl) {
        const double an = axial_norm(sp);
        for (int c = 0; c < SHOOT_N; c++) AT(row_axial, c) = sp->axial_row[c] * sp->D[c] / an;
    }
    if (with_lambda) {
        for (int c = 0; c < n; c++) AT(row_arc, c) = sp->W[c % SHOOT_N] * tan[c];
        AT(row_arc, n) = tan[n];
    }
#undef AT
    return N;
}

static gs_status solve_dense(shoot_problem *sp, int N, char *err, size_t errlen)
{
    int one = 1, info = 0;
    dgesv_(&N, &one, sp->A, &N, sp->ipiv, sp->b, &N, &info);
    if (info != 0)
        return gs_fail(err, errlen, GS_ERR_SOLVER,
                       "the shooting Jacobian is singular (LAPACK dgesv info %d: column %d%s)", info, info,
                       info <= (int)shoot_unknowns(sp) ? ", a state no spring holds over the orbit?" : "");
    return GS_OK;
}

/* ---- Floquet multipliers ---- */

/* Eigenvalues of the n×n column-major a (destroyed), sorted by |μ| descending. */
static gs_status eigenvalues(int n, double *a, double *wr, double *wi, double *vr, char *err, size_t errlen)
{
    double work[64 * SHOOT_N], vl[1];
    int lwork = (int)(sizeof work / sizeof work[0]), info = 0, one = 1;
    dgeev_("N", vr ? "V" : "N", &n, a, &n, wr, wi, vl, &one, vr ? vr : vl, vr ? &n : &one, work, &lwork, &info);
    if (info != 0) return gs_fail(err, errlen, GS_ERR_SOLVER, "Floquet multipliers: LAPACK dgeev info %d", info);
    return GS_OK;
}

static void sort_by_modulus(int n, double *wr, double *wi)
{
    for (int i = 1; i < n; i++)
        for (int j = i; j > 0 && hypot(wr[j], wi[j]) > hypot(wr[j - 1], wi[j - 1]); j--) {
            double t = wr[j];
            wr[j] = wr[j - 1], wr[j - 1] = t;
            t = wi[j];
            wi[j] = wi[j - 1], wi[j - 1] = t;
        }
}

/* C = A B for n×n column-major matrices (C distinct from both). */
static void matmul(int n, const double *A, const double *B, double *C)
{
    for (int c = 0; c < n; c++)
        for (int r = 0; r < n; r++) {
            double acc = 0;
            for (int k = 0; k < n; k++) acc += A[k * n + r] * B[c * n + k];
            C[c * n + r] = acc;
        }
}

/* The quotient of Φ by e = (z_p, z_g): with B an orthonormal basis of e⊥ (the eight other
 * unit vectors and (e_zp − e_zg)/√2), the induced map B^T Φ B (9×9) — Φ e = e makes
 * span(e) invariant, so the quotient of a product is the product of the quotients. */
static void axial_quotient(const double *P, double *Q)
{
    int idx[SHOOT_N - 2], k = 0;
    for (int i = 0; i < SHOOT_N; i++)
        if (i != Q_ZP && i != Q_ZG) idx[k++] = i;
    const int n = SHOOT_N - 1;
    /* basis vector c: e_idx[c] for c < 8, (e_zp − e_zg)/√2 for c = 8 */
    for (int c = 0; c < n; c++) {
        double v[SHOOT_N] = {0}, Pv[SHOOT_N];
        if (c < n - 1)
            v[idx[c]] = 1.0;
        else
            v[Q_ZP] = M_SQRT1_2, v[Q_ZG] = -M_SQRT1_2;
        for (int r = 0; r < SHOOT_N; r++) {
            double acc = 0;
            for (int l = 0; l < SHOOT_N; l++) acc += P[l * SHOOT_N + r] * v[l];
            Pv[r] = acc;
        }
        for (int r = 0; r < n - 1; r++) Q[c * n + r] = Pv[idx[r]];
        Q[c * n + n - 1] = M_SQRT1_2 * (Pv[Q_ZP] - Pv[Q_ZG]);
    }
}

/* The monodromy Φ_{m−1} ⋯ Φ_0 into sp->M, the multipliers into info: when floating those
 * of the product of the segments' quotients (so that the neutral direction's O(1) entries
 * never meet the orbit's small multipliers in one product). */
static gs_status multipliers(shoot_problem *sp, shoot_info *info, char *err, size_t errlen)
{
    double *M = sp->M, T[SHOOT_N * SHOOT_N];
    memcpy(M, sp->Phi, sizeof T);
    for (int j = 1; j < sp->m; j++) {
        matmul(SHOOT_N, sp->Phi + (size_t)j * SHOOT_N * SHOOT_N, M, T);
        memcpy(M, T, sizeof T);
    }
    double a[SHOOT_N * SHOOT_N];
    int n = SHOOT_N;
    if (sp->floating) {
        n = SHOOT_N - 1;
        double Qj[SHOOT_N * SHOOT_N], Qt[SHOOT_N * SHOOT_N];
        axial_quotient(sp->Phi, a);
        for (int j = 1; j < sp->m; j++) {
            axial_quotient(sp->Phi + (size_t)j * SHOOT_N * SHOOT_N, Qj);
            matmul(n, Qj, a, Qt);
            memcpy(a, Qt, (size_t)(n * n) * sizeof *a);
        }
    } else {
        memcpy(a, M, sizeof a);
    }
    gs_status st = eigenvalues(n, a, info->mu_re, info->mu_im, NULL, err, errlen);
    if (st != GS_OK) return st;
    sort_by_modulus(n, info->mu_re, info->mu_im);
    info->max_multiplier = hypot(info->mu_re[0], info->mu_im[0]);
    if (sp->floating) {
        info->mu_re[SHOOT_N - 1] = 1.0;
        info->mu_im[SHOOT_N - 1] = 0.0;
    }
    info->floating = sp->floating;
    return GS_OK;
}

/* ---- Newton ---- */

/* Newton's state: the axial-centre target, the predictor of the arclength condition. */
typedef struct {
    const double *tan;        /* NULL: the parameter is fixed */
    double *u_pred;           /* 10 m + 1 scaled */
    double axial_target;
} newton_ctx;

/* The arclength condition tan · (u − u_pred) at (S, λ). */
static double arc_value(const shoot_problem *sp, const newton_ctx *c, const double *S, double lambda)
{
    const int n = (int)shoot_unknowns(sp);
    double v = c->tan[n] * (lambda / sp->lambda_ref - c->u_pred[n]);
    for (int i = 0; i < n; i++) v += sp->W[i % SHOOT_N] * c->tan[i] * (S[i] / sp->D[i % SHOOT_N] - c->u_pred[i]);
    return v;
}

/* The scaled residuals of the last evaluation at (S, λ): their max norm (the convergence
 * test) and the sum of their squares (the line search's merit). */
static void residual_norms(const shoot_problem *sp, const newton_ctx *c, const double *S, double lambda, double *max,
                           double *merit)
{
    const size_t n = shoot_unknowns(sp);
    double mx = 0, ss = 0;
    for (size_t i = 0; i < n; i++) {
        const double v = sp->R[i] / sp->D[i % SHOOT_N];
        ss += v * v;
        if (!(fabs(v) <= mx)) mx = fabs(v);
    }
    if (sp->floating) {
        const double v = (axial_value(sp, S) - c->axial_target) / axial_norm(sp);
        ss += v * v;
        if (!(fabs(v) <= mx)) mx = fabs(v);
    }
    if (c->tan) {
        const double v = arc_value(sp, c, S, lambda);
        ss += v * v;
    }
    *max = mx;
    *merit = ss;
}

/* The Newton step at (S, λ) from the last evaluation's Φ_j into sp->b. */
static gs_status newton_step(shoot_problem *sp, const newton_ctx *c, const double *S, double lambda, long *steps,
                             char *err, size_t errlen)
{
    const int n = (int)shoot_unknowns(sp);
    gs_status st;
    if (c->tan && (st = lambda_column(sp, S, steps, err, errlen)) != GS_OK) return st;
    const int N = assemble(sp, c->tan);
    for (int i = 0; i < n; i++) sp->b[i] = -sp->R[i] / sp->D[i % SHOOT_N];
    int row = n;
    if (sp->floating) sp->b[row++] = -(axial_value(sp, S) - c->axial_target) / axial_norm(sp);
    if (c->tan) sp->b[row++] = -arc_value(sp, c, S, lambda);
    return solve_dense(sp, N, err, errlen);
}

/* The largest scaled step a Newton iteration takes (a longer one is shortened): a guess far
 * from the orbit must not throw the integration into states of no physical meaning. */
#define NEWTON_MAX_STEP 4.0
/* A residual within this factor of tol that no step along Newton's direction lowers is
 * accepted as converged. */
#define NEWTON_NOISE_FACTOR 10.0

/* Newton from S (and *lambda when tan): the orbit equations, the axial-centre condition
 * when floating (target: the guess's value), the arclength condition when tan; a line
 * search on the sum of squares halves a step that does not lower it (at most 8 times). */
static gs_status newton(shoot_problem *sp, double *S, double *lambda, const double *tan, shoot_info *info, char *err,
                        size_t errlen)
{
    memset(info, 0, sizeof *info);
    const int n = (int)shoot_unknowns(sp);
    newton_ctx c = {.tan = tan, .axial_target = axial_value(sp, S)};
    double *work = malloc((size_t)(2 * n + 2) * sizeof *work);
    if (!work) return gs_fail(err, errlen, GS_ERR_NOMEM, "shoot: out of memory");
    double *delta = work + n + 1;
    if (tan) {
        c.u_pred = work;
        for (int i = 0; i < n; i++) c.u_pred[i] = S[i] / sp->D[i % SHOOT_N];
        c.u_pred[n] = *lambda / sp->lambda_ref;
    }
    double lam = tan ? *lambda : NAN;
    gs_status st = GS_OK;
    if (tan && (st = shoot_set_param(sp, lam, err, errlen)) != GS_OK) goto done;
    info->evaluations++;
    if ((st = evaluate(sp, S, 1, &info->steps, err, errlen)) != GS_OK) goto done;
    double res, merit;
    residual_norms(sp, &c, S, lam, &res, &merit);
    for (int it = 0;; it++) {
        info->residual = res;
        info->iters = it;
        if (!isfinite(res)) {
            st = gs_fail(err, errlen, GS_ERR_SOLVER, "Newton: the residual is not finite");
            goto done;
        }
        if (res <= sp->opt.tol) break;
        if (it >= sp->opt.max_iters) {
            st = gs_fail(err, errlen, GS_ERR_SOLVER, "Newton did not converge in %d iterations (scaled residual %.3g)",
                         it, res);
            goto done;
        }
        if ((st = newton_step(sp, &c, S, lam, &info->steps, err, errlen)) != GS_OK) goto done;
        double big = 0;
        for (int i = 0; i < n + (tan ? 1 : 0); i++) {
            delta[i] = sp->b[i];
            if (fabs(delta[i]) > big) big = fabs(delta[i]);
        }
        double alpha = big > NEWTON_MAX_STEP ? NEWTON_MAX_STEP / big : 1.0;
        /* the full step with its monodromy; shorter ones with the state alone, until the
         * merit falls, then the monodromy there */
        int accepted = 0;
        for (int k = 0; k < 9 && !accepted; k++, alpha *= 0.5) {
            for (int i = 0; i < n; i++) sp->S_try[i] = S[i] + alpha * delta[i] * sp->D[i % SHOOT_N];
            const double lam_try = tan ? lam + alpha * delta[n] * sp->lambda_ref : lam;
            if (tan && shoot_set_param(sp, lam_try, err, errlen) != GS_OK) continue;
            char terr[256];
            info->evaluations += k == 0;
            if (evaluate(sp, sp->S_try, k == 0, &info->steps, terr, sizeof terr) != GS_OK) continue;
            double res_try, merit_try;
            residual_norms(sp, &c, sp->S_try, lam_try, &res_try, &merit_try);
            if (!(merit_try <= (1.0 - 1e-4 * alpha) * merit) && res_try > sp->opt.tol) continue;
            memcpy(S, sp->S_try, (size_t)n * sizeof *S);
            lam = lam_try;
            res = res_try, merit = merit_try;
            if (k > 0) {
                info->evaluations++;
                if ((st = evaluate(sp, S, 1, &info->steps, err, errlen)) != GS_OK) goto done;
            }
            accepted = 1;
        }
        if (!accepted && res <= NEWTON_NOISE_FACTOR * sp->opt.tol) {
            /* no step lowers a residual this small: it is the integration's noise (the
             * period map of an adaptive integrator is smooth only down to its tolerance) */
            break;
        }
        if (!accepted) {
            st = gs_fail(err, errlen, GS_ERR_SOLVER,
                         "Newton: no step along its direction lowers the residual (scaled residual %.3g after %d "
                         "iterations)", res, it);
            goto done;
        }
    }
    if (tan) *lambda = lam;
    st = multipliers(sp, info, err, errlen);
done:
    if (tan && st != GS_OK) {
        *lambda = lam;
        char rerr[64];
        (void)shoot_set_param(sp, lam, rerr, sizeof rerr);
    }
    free(work);
    return st;
}

gs_status shoot_solve(shoot_problem *sp, double *S, shoot_info *info, char *err, size_t errlen)
{
    return newton(sp, S, NULL, NULL, info, err, errlen);
}

/* The unit tangent at the point of the last evaluation (its Φ_j): the null vector of the
 * orbit equations (with the axial row when floating) fixed by the row `ref` · t = 1. */
static gs_status tangent_here(shoot_problem *sp, const double *S, const double *ref, double *tan, long *steps,
                              char *err, size_t errlen)
{
    const int n = (int)shoot_unknowns(sp);
    gs_status st = lambda_column(sp, S, steps, err, errlen);
    if (st != GS_OK) return st;
    const int N = assemble(sp, ref);
    /* the last row is the reference row: t · ref = 1 */
    memset(sp->b, 0, (size_t)N * sizeof *sp->b);
    sp->b[n + sp->floating] = 1.0;
    if ((st = solve_dense(sp, N, err, errlen)) != GS_OK) return st;
    const double norm = sqrt(shoot_arc_dot(sp, sp->b, sp->b));
    if (!(norm > 0) || !isfinite(norm)) return gs_fail(err, errlen, GS_ERR_SOLVER, "shoot: no tangent");
    for (int i = 0; i <= n; i++) tan[i] = sp->b[i] / norm;
    return GS_OK;
}

gs_status shoot_correct(shoot_problem *sp, double *S, double *lambda, const double *tan, shoot_info *info,
                        double *tan_out, char *err, size_t errlen)
{
    if (!sp->param) return gs_fail(err, errlen, GS_ERR_INTERNAL, "shoot: no continuation parameter");
    gs_status st = newton(sp, S, lambda, tan, info, err, errlen);
    if (st == GS_OK && tan_out) st = tangent_here(sp, S, tan, tan_out, &info->steps, err, errlen);
    return st;
}

gs_status shoot_tangent(shoot_problem *sp, const double *S, int dir, const double *prev, double *tan, char *err,
                        size_t errlen)
{
    if (!sp->param) return gs_fail(err, errlen, GS_ERR_INTERNAL, "shoot: no continuation parameter");
    const int n = (int)shoot_unknowns(sp);
    long steps = 0;
    gs_status st = evaluate(sp, S, 1, &steps, err, errlen);
    if (st != GS_OK) return st;
    double *ref = calloc((size_t)n + 1, sizeof *ref);
    if (!ref) return gs_fail(err, errlen, GS_ERR_NOMEM, "shoot: out of memory");
    if (dir)
        ref[n] = dir > 0 ? 1.0 : -1.0;
    else
        memcpy(ref, prev, ((size_t)n + 1) * sizeof *ref);
    st = tangent_here(sp, S, ref, tan, &steps, err, errlen);
    free(ref);
    return st;
}

gs_status shoot_critical_vector(const shoot_problem *sp, double target, double *V, double *mu, char *err,
                                size_t errlen)
{
    double a[SHOOT_N * SHOOT_N], wr[SHOOT_N], wi[SHOOT_N], vr[SHOOT_N * SHOOT_N];
    memcpy(a, sp->M, sizeof a);
    gs_status st = eigenvalues(SHOOT_N, a, wr, wi, vr, err, errlen);
    if (st != GS_OK) return st;
    int best = -1;
    for (int i = 0; i < SHOOT_N; i++)
        if (wi[i] == 0.0 && (best < 0 || fabs(wr[i] - target) < fabs(wr[best] - target))) best = i;
    if (best < 0) return gs_fail(err, errlen, GS_ERR_SOLVER, "shoot: no real multiplier near %g", target);
    *mu = wr[best];
    memcpy(V, vr + best * SHOOT_N, SHOOT_N * sizeof *V);
    for (int j = 1; j < sp->m; j++) {
        const double *P = sp->Phi + (size_t)(j - 1) * SHOOT_N * SHOOT_N;
        const double *v = V + (size_t)(j - 1) * SHOOT_N;
        double *w = V + (size_t)j * SHOOT_N;
        for (int r = 0; r < SHOOT_N; r++) {
            double acc = 0;
            for (int k = 0; k < SHOOT_N; k++) acc += P[k * SHOOT_N + r] * v[k];
            w[r] = acc;
        }
    }
    double norm = 0;
    const size_t n = shoot_unknowns(sp);
    for (size_t i = 0; i < n; i++) norm += sp->W[i % SHOOT_N] * pow(V[i] / sp->D[i % SHOOT_N], 2);
    norm = sqrt(norm);
    for (size_t i = 0; i < n; i++) V[i] /= norm;
    return GS_OK;
}

gs_status shoot_spread(shoot_problem *sp, const double *s0, double *S, char *err, size_t errlen)
{
    double s[SHOOT_N];
    memcpy(s, s0, sizeof s);
    memcpy(S, s0, sizeof s);
    for (int j = 0; j + 1 < sp->m; j++) {
        gs_status st = lyap_gear_flow_run(sp->state, segment_time(sp, j), segment_time(sp, j + 1), s, NULL, NULL, err, errlen);
        if (st != GS_OK) return st;
        memcpy(S + (size_t)(j + 1) * SHOOT_N, s, sizeof s);
    }
    return GS_OK;
}

/* ---- the measurement ---- */

/* Samples of the switching functions per integration step (plus both ends). */
enum { MEASURE_SAMPLES = 4 };

typedef struct {
    observer obs;
    const gear_model *m;
    int nswitch;
    int zone_of[2 * SHOOT_ZONES];  /* switching function → zone */
    double h_of[2 * SHOOT_ZONES];  /* its offset: g = u ∓ h */
    double lo[2 * SHOOT_ZONES], hi[2 * SHOOT_ZONES]; /* extremes of each g */
    double g_last[2 * SHOOT_ZONES];
    int have_last;
    int crossings[2 * SHOOT_ZONES];
} measure_ctx;

static void switch_values(const measure_ctx *c, const integ_workspace *ws, double t, double *g)
{
    double s[SHOOT_N];
    integ_dense_state(ws, t, s);
    model_switch_functions(c->m, t, s, g);
}

/* The extreme (sign +1: max, −1: min) of switching function i on [a, b] by golden-section
 * search on the continuous solution. */
static double golden(const measure_ctx *c, const integ_workspace *ws, int i, double a, double b, double sign)
{
    const double r = 0.5 * (sqrt(5.0) - 1.0);
    double g[2 * SHOOT_ZONES];
    double x1 = b - r * (b - a), x2 = a + r * (b - a);
    switch_values(c, ws, x1, g);
    double f1 = sign * g[i];
    switch_values(c, ws, x2, g);
    double f2 = sign * g[i];
    for (int k = 0; k < 40 && b - a > 1e-12 * fabs(b); k++) {
        if (f1 > f2) {
            b = x2, x2 = x1, f2 = f1;
            x1 = b - r * (b - a);
            switch_values(c, ws, x1, g);
            f1 = sign * g[i];
        } else {
            a = x1, x1 = x2, f1 = f2;
            x2 = a + r * (b - a);
            switch_values(c, ws, x2, g);
            f2 = sign * g[i];
        }
    }
    return sign * (f1 > f2 ? f1 : f2);
}

static int measure_segment(void *ctx, const integ_workspace *ws, double t0, double t1, const double *s1)
{
    measure_ctx *c = ctx;
    const int rc = observe_segment(&c->obs, ws, t0, t1, s1);
    if (rc != 0 || c->nswitch == 0 || !(t1 > t0)) return rc;
    double g[MEASURE_SAMPLES + 1][2 * SHOOT_ZONES], t[MEASURE_SAMPLES + 1];
    for (int k = 0; k <= MEASURE_SAMPLES; k++) {
        t[k] = t0 + (t1 - t0) * k / MEASURE_SAMPLES;
        switch_values(c, ws, t[k], g[k]);
    }
    for (int i = 0; i < c->nswitch; i++) {
        double lo = g[0][i], hi = g[0][i], jump = 0;
        int klo = 0, khi = 0;
        for (int k = 0; k <= MEASURE_SAMPLES; k++) {
            if (g[k][i] < lo) lo = g[k][i], klo = k;
            if (g[k][i] > hi) hi = g[k][i], khi = k;
            if (k > 0) {
                jump = fmax(jump, fabs(g[k][i] - g[k - 1][i]));
                if ((g[k][i] >= 0) != (g[k - 1][i] >= 0)) c->crossings[i]++;
            }
        }
        if (c->have_last && (g[0][i] >= 0) != (c->g_last[i] >= 0)) c->crossings[i]++;
        /* refine where the samples could beat the extremes so far */
        if (lo - jump < c->lo[i])
            lo = fmin(lo, golden(c, ws, i, t[klo > 0 ? klo - 1 : 0], t[klo < MEASURE_SAMPLES ? klo + 1 : klo], -1));
        if (hi + jump > c->hi[i])
            hi = fmax(hi, golden(c, ws, i, t[khi > 0 ? khi - 1 : 0], t[khi < MEASURE_SAMPLES ? khi + 1 : khi], 1));
        if (lo < c->lo[i]) c->lo[i] = lo;
        if (hi > c->hi[i]) c->hi[i] = hi;
    }
    memcpy(c->g_last, g[MEASURE_SAMPLES], sizeof c->g_last);
    c->have_last = 1;
    return 0;
}

gs_status shoot_measure_orbit(shoot_problem *sp, const double *s0, shoot_measure *out, double *poincare, char *err,
                              size_t errlen)
{
    memset(out, 0, sizeof *out);
    const gear_model *m = &sp->model;
    const double T = shoot_period(sp), Tc = shoot_common_period(sp);
    measure_ctx *c = calloc(1, sizeof *c);
    if (!c) return gs_fail(err, errlen, GS_ERR_NOMEM, "shoot: out of memory");
    c->m = m;
    c->nswitch = model_switch_count(m);
    /* the switching functions' zones, in model_switch_functions' order */
    const double h[SHOOT_ZONES] = {m->d.b_b, m->d.b_b, m->d.b_b, m->d.b_b, m->d.h_y, m->d.h_z};
    int nz = 0;
    for (int z = 0; z < SHOOT_ZONES; z++) {
        out->h[z] = h[z];
        out->u_min[z] = out->u_max[z] = NAN;
        if (h[z] > 0) {
            c->zone_of[nz] = z, c->h_of[nz] = -h[z], nz++;
            c->zone_of[nz] = z, c->h_of[nz] = h[z], nz++;
        }
    }
    for (int i = 0; i < c->nswitch; i++) c->lo[i] = INFINITY, c->hi[i] = -INFINITY;
    gs_status st = observe_init(&c->obs, m, 0.0, T, 0, Tc, err, errlen);
    if (st == GS_OK) {
        run_options r = sp->cfg.run;
        r.method = METHOD_ERK;
        st = integ_run(sp->ws, m, &r, 0.0, s0, T, measure_segment, c, NULL, NULL, NULL, err, errlen);
    }
    if (st == GS_OK) {
        observe_result(&c->obs, &out->obs);
        for (int i = 0; i < c->nswitch; i++) {
            const int z = c->zone_of[i];
            /* g = u − h (even i) or u + h (odd): u's extremes from either */
            if (i % 2 == 0) {
                out->u_min[z] = c->lo[i] - c->h_of[i];
                out->u_max[z] = c->hi[i] - c->h_of[i];
            }
            out->crossings[2 * z + i % 2] = c->crossings[i];
        }
        if (poincare) {
            const int p = sp->opt.period;
            for (int k = 0; k < p; k++) {
                const size_t row = (size_t)k < c->obs.n_poincare ? (size_t)k : c->obs.n_poincare - 1;
                memcpy(poincare + (size_t)k * SHOOT_N, c->obs.poincare + row * OBS_PC_COLS + 1, SHOOT_N * sizeof(double));
            }
        }
    }
    observe_free(&c->obs);
    free(c);
    return st;
}
