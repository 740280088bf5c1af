/* continuation.c — pseudo-arclength continuation of periodic orbits, their bifurcations
 * located on the arc, branch switching at period doublings (MODEL.md §12). */
#include "continuation.h"
#include "growbuf.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *const bif_kind_names[BIF_KINDS] = {"", "fold", "bp", "pd", "ns", "graze"};

/* Step control: the tangent may turn by at most this much per step (rad); max |μ| near 1
 * may move by at most this much; the step stays within [step/64, 2 step]. */
#define MAX_TURN 0.3
#define MAX_MU_CHANGE 0.1
#define STEP_MIN_FRACTION (1.0 / 64)
#define STEP_MAX_FACTOR 2.0
/* Steps at fixed parameter tried (1, 4, 16, 64 × the smallest's share of the parameter)
 * when the arc's corrector fails at the smallest step. */
#define JUMP_TRIES 3
/* The located points' regula falsi / bisection at most. */
#define LOCATE_ITERS 40
/* A doubled branch meets its period-p parent where its two halves differ by less than this
 * fraction of the most they differed along it. */
#define REJOIN_FRACTION 0.05

typedef struct {
    shoot_problem *sp;
    const cont_options *o;
    cont_branch *b;
    int n;                    /* unknowns 10 m */
    int p;
    int m_half;               /* > 0: a doubled branch of a parent with m_half segments */
    double half_max;          /* the most its halves differed */
    double h, h_min, h_max;   /* the step and its limits (scaled arclength) */
} tracer;

/* ---- points ---- */

static void point_free(cont_point *pt)
{
    free(pt->S);
    pt->S = pt->poincare = pt->tan = NULL;
}

static gs_status point_alloc(cont_point *pt, int n, int p, char *err, size_t errlen)
{
    memset(pt, 0, sizeof *pt);
    /* one block: S, poincare, tan */
    pt->S = malloc(((size_t)n + (size_t)p * SHOOT_N + (size_t)n + 1) * sizeof *pt->S);
    if (!pt->S) return gs_fail(err, errlen, GS_ERR_NOMEM, "continuation: out of memory");
    pt->poincare = pt->S + n;
    pt->tan = pt->poincare + (size_t)p * SHOOT_N;
    pt->bif_at = NAN;
    return GS_OK;
}

static void point_copy(cont_point *dst, const cont_point *src, int n, int p)
{
    double *S = dst->S;
    *dst = *src;
    dst->S = S;
    dst->poincare = S + n;
    dst->tan = dst->poincare + (size_t)p * SHOOT_N;
    memcpy(S, src->S, ((size_t)n + (size_t)p * SHOOT_N + (size_t)n + 1) * sizeof *S);
}

void cont_branch_free(cont_branch *b)
{
    for (size_t i = 0; i < b->n; i++) point_free(&b->pts[i]);
    for (size_t i = 0; i < b->nbif; i++) {
        free(b->bifs[i].S);
        free(b->bifs[i].V);
    }
    free(b->pts);
    free(b->bifs);
    memset(b, 0, sizeof *b);
}

gs_status cont_branch_join(cont_branch *down, cont_branch *up, cont_branch *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof *out);
    const size_t nd = down->n, nu = up->n;
    if (nd == 0 || nu == 0) {
        /* one half only: it is the branch */
        cont_branch *only = nd ? down : up;
        *out = *only;
        memset(only, 0, sizeof *only);
        return GS_OK;
    }
    out->period = up->period;
    out->m = up->m;
    out->cap = nd + nu - 1;
    out->capbif = down->nbif + up->nbif;
    out->pts = malloc(out->cap * sizeof *out->pts);
    out->bifs = malloc((out->capbif ? out->capbif : 1) * sizeof *out->bifs);
    if (!out->pts || !out->bifs) {
        free(out->pts);
        free(out->bifs);
        memset(out, 0, sizeof *out);
        return gs_fail(err, errlen, GS_ERR_NOMEM, "continuation: out of memory");
    }
    /* the down half reversed: its point k's label (between k − 1 and k as traced) now
     * belongs to the point after that pair in the joined order, the old k − 1 */
    for (size_t j = 0; j < nd; j++) {
        const size_t k = nd - 1 - j;
        out->pts[j] = down->pts[k];
        out->pts[j].bif = BIF_NONE;
        out->pts[j].bif_at = NAN;
        out->pts[j].contact[0] = '\0';
        if (k + 1 < nd) {
            const cont_point *lab = &down->pts[k + 1];
            out->pts[j].bif = lab->bif;
            out->pts[j].bif_at = lab->bif_at;
            memcpy(out->pts[j].contact, lab->contact, sizeof lab->contact);
        }
        /* the tangent pointed down the parameter: turn it along the joined order */
        for (int i = 0; i <= out->m * SHOOT_N; i++) out->pts[j].tan[i] = -out->pts[j].tan[i];
    }
    point_free(&up->pts[0]);
    for (size_t j = 1; j < nu; j++) out->pts[nd - 1 + j] = up->pts[j];
    out->n = nd + nu - 1;
    for (size_t i = down->nbif; i-- > 0;) {
        out->bifs[out->nbif] = down->bifs[i];
        out->bifs[out->nbif].after = nd - 2 - down->bifs[i].after;
        out->nbif++;
    }
    for (size_t i = 0; i < up->nbif; i++) {
        out->bifs[out->nbif] = up->bifs[i];
        out->bifs[out->nbif].after = nd - 1 + up->bifs[i].after;
        out->nbif++;
    }
    out->failed = down->failed || up->failed;
    snprintf(out->end, sizeof out->end, "down: %.500s; up: %.500s", down->end, up->end);
    free(down->pts);
    free(down->bifs);
    free(up->pts);
    free(up->bifs);
    memset(down, 0, sizeof *down);
    memset(up, 0, sizeof *up);
    return GS_OK;
}

static gs_status push_point(tracer *tr, const cont_point *pt, char *err, size_t errlen)
{
    cont_branch *b = tr->b;
    cont_point *q = grow_array(b->pts, &b->cap, b->n + 1, sizeof *q, 64);
    if (!q) return gs_fail(err, errlen, GS_ERR_NOMEM, "continuation: out of memory");
    b->pts = q;
    cont_point *dst = &b->pts[b->n];
    gs_status st = point_alloc(dst, tr->n, tr->p, err, errlen);
    if (st != GS_OK) return st;
    point_copy(dst, pt, tr->n, tr->p);
    b->n++;
    if (tr->o->on_point) {
        const cont_branch_view v = {.period = b->period, .n = b->n, .lambda = pt->lambda};
        tr->o->on_point(tr->o->ctx, &v);
    }
    return GS_OK;
}

static int stopped(const cont_options *o) { return o->stop && *o->stop; }

/* A branch not begun because the stop came first. */
static gs_status refuse_if_stopped(const cont_options *o, char *err, size_t errlen)
{
    return stopped(o) ? gs_fail(err, errlen, GS_INTERRUPTED, "interrupted (a signal) before its first point") : GS_OK;
}

/* The orbit at the point measured (the observer and the contact gaps) with its Poincaré
 * points. */
static gs_status measure(tracer *tr, cont_point *pt, char *err, size_t errlen)
{
    return shoot_measure_orbit(tr->sp, pt->S, &pt->meas, pt->poincare, err, errlen);
}

/* ---- test functions (the neutral axial multiplier left out) ---- */

static int multiplier_count(const shoot_info *in) { return in->floating ? SHOOT_N - 1 : SHOOT_N; }

static double psi_pd(const shoot_info *in)
{
    double v = 1;
    for (int i = 0; i < multiplier_count(in); i++)
        if (in->mu_im[i] == 0.0) v *= 1.0 + in->mu_re[i];
    return v;
}

static double psi_bp(const shoot_info *in)
{
    double v = 1;
    for (int i = 0; i < multiplier_count(in); i++)
        if (in->mu_im[i] == 0.0) v *= in->mu_re[i] - 1.0;
    return v;
}

static int complex_outside(const shoot_info *in)
{
    int c = 0;
    for (int i = 0; i < multiplier_count(in); i++)
        if (in->mu_im[i] != 0.0 && hypot(in->mu_re[i], in->mu_im[i]) > 1.0) c++;
    return c;
}

/* Graze test q of zone z: the extreme (q / 2: 0 min, 1 max) minus the clearance (q % 2:
 * 0 at +h, 1 at −h); NaN for a zone without clearance. */
enum { GRAZE_TESTS = 4 * SHOOT_ZONES };

static double graze_value(const shoot_measure *ms, int t)
{
    const int z = t / 4, q = t % 4;
    if (!(ms->h[z] > 0)) return NAN;
    const double u = q / 2 ? ms->u_max[z] : ms->u_min[z];
    return u - (q % 2 ? -ms->h[z] : ms->h[z]);
}

static void graze_name(int t, char *out, size_t n)
{
    const int z = t / 4, q = t % 4;
    snprintf(out, n, "%s_%s=%sh", shoot_zone_names[z], q / 2 ? "max" : "min", q % 2 ? "-" : "+");
}

static int same_crossings(const shoot_measure *a, const shoot_measure *b)
{
    return !memcmp(a->crossings, b->crossings, sizeof a->crossings);
}

/* The parameter's rate along the arc, dλ/dσ. */
static double lambda_rate(const tracer *tr, const cont_point *pt) { return pt->tan[tr->n] * tr->o->lambda_ref; }

/* ---- the arc between two points ---- */

/* The point at arclength sigma from a along a's tangent: predictor and corrector. */
static gs_status arc_point(tracer *tr, const cont_point *a, double sigma, cont_point *out, char *err, size_t errlen)
{
    const int n = tr->n;
    const double *D = shoot_scales(tr->sp);
    for (int i = 0; i < n; i++) out->S[i] = a->S[i] + sigma * a->tan[i] * D[i % SHOOT_N];
    double lam = a->lambda + sigma * a->tan[n] * tr->o->lambda_ref;
    gs_status st = shoot_correct(tr->sp, out->S, &lam, a->tan, &out->info, out->tan, err, errlen);
    if (st != GS_OK) return st;
    out->lambda = lam;
    out->bif = BIF_NONE;
    out->bif_at = NAN;
    out->contact[0] = '\0';
    return measure(tr, out, err, errlen);
}

typedef double (*test_fn)(const tracer *tr, const cont_point *pt, int arg);

static double test_fold(const tracer *tr, const cont_point *pt, int arg)
{
    (void)arg;
    return lambda_rate(tr, pt);
}
static double test_bp(const tracer *tr, const cont_point *pt, int arg)
{
    (void)tr, (void)arg;
    return psi_bp(&pt->info);
}
static double test_pd(const tracer *tr, const cont_point *pt, int arg)
{
    (void)tr, (void)arg;
    return psi_pd(&pt->info);
}
static double test_graze(const tracer *tr, const cont_point *pt, int arg)
{
    (void)tr;
    return graze_value(&pt->meas, arg);
}

/* The point at parameter lam between a and b by Newton at fixed parameter from the
 * straight line between them (not across a fold); its tangent a's, not recomputed. */
static gs_status lambda_point(tracer *tr, const cont_point *a, const cont_point *b, double lam, cont_point *out,
                              char *err, size_t errlen)
{
    const int n = tr->n;
    const double w = b->lambda != a->lambda ? (lam - a->lambda) / (b->lambda - a->lambda) : 0.5;
    for (int i = 0; i < n; i++) out->S[i] = a->S[i] + w * (b->S[i] - a->S[i]);
    gs_status st = shoot_set_param(tr->sp, lam, err, errlen);
    if (st == GS_OK) st = shoot_solve(tr->sp, out->S, &out->info, err, errlen);
    if (st != GS_OK) return st;
    memcpy(out->tan, a->tan, ((size_t)n + 1) * sizeof *out->tan);
    out->lambda = lam;
    out->bif = BIF_NONE;
    out->bif_at = NAN;
    out->contact[0] = '\0';
    return measure(tr, out, err, errlen);
}

/* The stretch between two neighbouring points where a test changes: trial points along
 * a's arc (coordinate σ from 0 at a to h at b) or, where the parameter is monotone and not
 * about to turn, at fixed parameter (coordinate λ) — the sturdier where the orbit has a
 * corner (a grazing), since no arc direction is then needed. */
typedef struct {
    const cont_point *a, *b;
    int by_lambda;
    double xa, xb;
} bracket;

static bracket make_bracket(const cont_point *a, const cont_point *b, double h, int by_lambda)
{
    by_lambda = by_lambda && a->lambda != b->lambda;
    return (bracket){.a = a, .b = b, .by_lambda = by_lambda, .xa = by_lambda ? a->lambda : 0,
                     .xb = by_lambda ? b->lambda : h};
}

static gs_status trial_point(tracer *tr, const bracket *br, double x, cont_point *out, char *err, size_t errlen)
{
    return br->by_lambda ? lambda_point(tr, br->a, br->b, x, out, err, errlen)
                         : arc_point(tr, br->a, x, out, err, errlen);
}

/* Regula falsi (Illinois) on f over the bracket, where f changes sign, into out: the
 * bracket end nearer the root.  For a fold (along the arc) the located parameter is the
 * parabola's vertex through the bracket's ends (λ and dλ/dσ); else out's parameter. */
static gs_status locate_root(tracer *tr, const bracket *br, test_fn f, int arg, int fold, cont_point *out, double *at,
                             char *err, size_t errlen)
{
    cont_point lo, hi;
    gs_status st = point_alloc(&lo, tr->n, tr->p, err, errlen);
    if (st == GS_OK) st = point_alloc(&hi, tr->n, tr->p, err, errlen);
    if (st != GS_OK) {
        point_free(&lo);
        return st;
    }
    point_copy(&lo, br->a, tr->n, tr->p);
    point_copy(&hi, br->b, tr->n, tr->p);
    const double span = fabs(br->xb - br->xa);
    double sa = br->xa, sb = br->xb, fa = f(tr, br->a, arg), fb = f(tr, br->b, arg);
    int side = 0, have = 0;
    for (int it = 0; it < LOCATE_ITERS; it++) {
        const double w = fabs(sb - sa);
        if (fabs(hi.lambda - lo.lambda) <= tr->o->locate_tol && (!fold || w < 1e-3 * span) && have) break;
        if (w < 1e-9 * span) break;
        double s = sb - fb * (sb - sa) / (fb - fa);
        if (!(fabs(s - sa) > 1e-3 * w && fabs(sb - s) > 1e-3 * w && (s - sa) * (sb - s) > 0)) s = 0.5 * (sa + sb);
        char terr[256];
        if (trial_point(tr, br, s, out, terr, sizeof terr) != GS_OK) {
            /* a trial the corrector cannot reach: bisect instead */
            s = 0.5 * (sa + sb);
            if ((st = trial_point(tr, br, s, out, err, errlen)) != GS_OK) goto done;
        }
        have = 1;
        const double fs = f(tr, out, arg);
        if ((fs >= 0) == (fb >= 0)) {
            sb = s, fb = fs;
            point_copy(&hi, out, tr->n, tr->p);
            if (side == 1) fa *= 0.5;
            side = 1;
        } else {
            sa = s, fa = fs;
            point_copy(&lo, out, tr->n, tr->p);
            if (side == -1) fb *= 0.5;
            side = -1;
        }
    }
    point_copy(out, fabs(fa) < fabs(fb) ? &lo : &hi, tr->n, tr->p);
    if (fold && !br->by_lambda) {
        const double ra = lambda_rate(tr, &lo), rb = lambda_rate(tr, &hi);
        const double s_star = ra != rb ? sa - ra * (sb - sa) / (rb - ra) : 0.5 * (sa + sb);
        *at = lo.lambda + 0.5 * ra * (s_star - sa);
    } else {
        *at = out->lambda;
    }
done:
    point_free(&lo);
    point_free(&hi);
    return st;
}

/* Bisection over the bracket on a predicate that holds at a and not at b (counts of
 * complex multipliers outside the circle, or of a switching function's sign changes). */
typedef int (*pred_fn)(const cont_point *ref, const cont_point *pt);

static int pred_ns(const cont_point *ref, const cont_point *pt)
{
    return complex_outside(&ref->info) == complex_outside(&pt->info);
}
static int pred_crossings(const cont_point *ref, const cont_point *pt) { return same_crossings(&ref->meas, &pt->meas); }

static gs_status locate_change(tracer *tr, const bracket *br, pred_fn same, cont_point *out, double *at, char *err,
                               size_t errlen)
{
    double sa = br->xa, sb = br->xb, la = br->a->lambda, lb = br->b->lambda;
    const double span = fabs(sb - sa);
    gs_status st = GS_OK;
    cont_point best;
    if ((st = point_alloc(&best, tr->n, tr->p, err, errlen)) != GS_OK) return st;
    point_copy(&best, br->b, tr->n, tr->p);
    for (int it = 0; it < LOCATE_ITERS && fabs(lb - la) > tr->o->locate_tol && fabs(sb - sa) > 1e-9 * span; it++) {
        const double s = 0.5 * (sa + sb);
        if ((st = trial_point(tr, br, s, out, err, errlen)) != GS_OK) break;
        if (same(br->a, out))
            sa = s, la = out->lambda;
        else {
            sb = s, lb = out->lambda;
            point_copy(&best, out, tr->n, tr->p);
        }
    }
    point_copy(out, &best, tr->n, tr->p);
    *at = 0.5 * (la + lb);
    point_free(&best);
    return st;
}

/* ---- bifurcations ---- */

static gs_status push_bif(tracer *tr, bif_kind kind, double at, const cont_point *pt, const char *contact,
                          int rejoin, char *err, size_t errlen)
{
    cont_branch *b = tr->b;
    cont_bif *q = grow_array(b->bifs, &b->capbif, b->nbif + 1, sizeof *q, 16);
    if (!q) return gs_fail(err, errlen, GS_ERR_NOMEM, "continuation: out of memory");
    b->bifs = q;
    cont_bif *f = &b->bifs[b->nbif];
    memset(f, 0, sizeof *f);
    f->kind = kind;
    f->lambda = at;
    f->after = b->n - 1;
    f->info = pt->info;
    f->mu = NAN;
    f->rejoin = rejoin;
    if (rejoin)
        snprintf(f->contact, sizeof f->contact, "meets period %d", (tr->p / 2) % 1000);
    else
        snprintf(f->contact, sizeof f->contact, "%s", contact ? contact : "");
    const size_t n = (size_t)tr->n, np = (size_t)tr->p * SHOOT_N;
    if (!(f->S = malloc((n + np) * sizeof *f->S))) return gs_fail(err, errlen, GS_ERR_NOMEM, "continuation: out of memory");
    memcpy(f->S, pt->S, n * sizeof *f->S);
    f->poincare = f->S + n;
    memcpy(f->poincare, pt->poincare, np * sizeof *f->S);
    if (kind == BIF_PD && !rejoin) {
        /* the critical vector of the located orbit's monodromy: shoot's last solve was the
         * located point's only when it was the last trial, so solve there once more */
        double *S = malloc(n * sizeof *S);
        if (!S) return gs_fail(err, errlen, GS_ERR_NOMEM, "continuation: out of memory");
        memcpy(S, pt->S, n * sizeof *S);
        shoot_info info;
        gs_status st = shoot_set_param(tr->sp, pt->lambda, err, errlen);
        if (st == GS_OK) st = shoot_solve(tr->sp, S, &info, err, errlen);
        free(S);
        if (st != GS_OK) return st;
        if (!(f->V = malloc(n * sizeof *f->V))) return gs_fail(err, errlen, GS_ERR_NOMEM, "continuation: out of memory");
        if ((st = shoot_critical_vector(tr->sp, -1.0, f->V, &f->mu, err, errlen)) != GS_OK) {
            free(f->V);
            f->V = NULL;
            return st;
        }
    }
    b->nbif++;
    return GS_OK;
}

/* The largest scaled difference of a doubled branch's two halves. */
static double half_difference(const tracer *tr, const cont_point *pt)
{
    const double *D = shoot_scales(tr->sp);
    const int half = tr->m_half * SHOOT_N;
    double d = 0;
    for (int i = 0; i < half; i++) d = fmax(d, fabs(pt->S[i] - pt->S[i + half]) / D[i % SHOOT_N]);
    return d;
}

/* A bifurcation the arc's corrector could not locate: recorded at b, its parameter unknown. */
static void unlocated(const tracer *tr, const cont_point *b, cont_point *trial, double *at)
{
    point_copy(trial, b, tr->n, tr->p);
    *at = NAN;
}

/* Every bifurcation between a and b (σ = h apart) located and recorded; b is labelled with
 * the first.  *rejoin: a doubled branch met its parent (the branch ends at b). */
static gs_status detect(tracer *tr, const cont_point *a, cont_point *b, double h, int *rejoin, char *err,
                        size_t errlen)
{
    *rejoin = 0;
    cont_point trial;
    gs_status st = point_alloc(&trial, tr->n, tr->p, err, errlen);
    if (st != GS_OK) return st;
    const int fold = (lambda_rate(tr, a) > 0) != (lambda_rate(tr, b) > 0);
    const bracket along_arc = make_bracket(a, b, h, 0), along_lambda = make_bracket(a, b, h, !fold);
    struct {
        bif_kind kind;
        int found;
    } kinds[4] = {{BIF_FOLD, fold},
                  {BIF_BP, !fold && (psi_bp(&a->info) > 0) != (psi_bp(&b->info) > 0)},
                  {BIF_PD, (psi_pd(&a->info) > 0) != (psi_pd(&b->info) > 0)},
                  {BIF_NS, complex_outside(&a->info) != complex_outside(&b->info)}};
    /* a change in the count outside the circle that the real crossings do not explain is
     * a complex pair's */
    if (kinds[3].found && (kinds[0].found || kinds[1].found || kinds[2].found)) {
        int out_a = 0, out_b = 0;
        for (int i = 0; i < multiplier_count(&a->info); i++) out_a += hypot(a->info.mu_re[i], a->info.mu_im[i]) > 1;
        for (int i = 0; i < multiplier_count(&b->info); i++) out_b += hypot(b->info.mu_re[i], b->info.mu_im[i]) > 1;
        if (abs(out_a - out_b) <= 1) kinds[3].found = 0;
    }
    for (int k = 0; k < 4 && st == GS_OK; k++) {
        if (!kinds[k].found) continue;
        double at = NAN;
        char lerr[512];
        gs_status ls;
        if (kinds[k].kind == BIF_NS)
            ls = locate_change(tr, &along_lambda, pred_ns, &trial, &at, lerr, sizeof lerr);
        else if (kinds[k].kind == BIF_FOLD)
            ls = locate_root(tr, &along_arc, test_fold, 0, 1, &trial, &at, lerr, sizeof lerr);
        else
            ls = locate_root(tr, &along_lambda, kinds[k].kind == BIF_BP ? test_bp : test_pd, 0, 0, &trial, &at, lerr,
                             sizeof lerr);
        if (ls != GS_OK) unlocated(tr, b, &trial, &at);
        bif_kind kind = kinds[k].kind;
        /* the doubled branch meets its parent at the parent's doubling: a pitchfork of the
         * period-2p problem, whose branch turns there (λ − λ* ∝ amplitude²) */
        if ((kind == BIF_BP || kind == BIF_FOLD) && tr->m_half > 0 &&
            half_difference(tr, &trial) < REJOIN_FRACTION * tr->half_max) {
            kind = BIF_PD;
            *rejoin = 1;
        }
        if ((st = push_bif(tr, kind, at, &trial, NULL, kind == BIF_PD && *rejoin, err, errlen)) != GS_OK) break;
        if (b->bif == BIF_NONE) b->bif = kind, b->bif_at = at;
    }
    /* grazings: an extreme crossing a clearance, or a change in the count of crossings */
    int grazed = 0;
    for (int t = 0; t < GRAZE_TESTS && st == GS_OK; t++) {
        const double ga = graze_value(&a->meas, t), gb = graze_value(&b->meas, t);
        if (!isfinite(ga) || !isfinite(gb) || (ga > 0) == (gb > 0)) continue;
        double at;
        char name[24];
        graze_name(t, name, sizeof name);
        char lerr[512];
        if (locate_root(tr, &along_lambda, test_graze, t, 0, &trial, &at, lerr, sizeof lerr) != GS_OK)
            unlocated(tr, b, &trial, &at);
        if ((st = push_bif(tr, BIF_GRAZE, at, &trial, name, 0, err, errlen)) != GS_OK) break;
        if (b->bif == BIF_NONE) b->bif = BIF_GRAZE, b->bif_at = at, snprintf(b->contact, sizeof b->contact, "%s", name);
        grazed = 1;
    }
    if (st == GS_OK && !grazed && !same_crossings(&a->meas, &b->meas)) {
        double at;
        /* which switching function changed its count */
        int i = 0;
        while (i < 2 * SHOOT_ZONES && a->meas.crossings[i] == b->meas.crossings[i]) i++;
        char name[24];
        snprintf(name, sizeof name, "%s_crossings%s", shoot_zone_names[i / 2], i % 2 ? "-h" : "+h");
        char lerr[512];
        if (locate_change(tr, &along_lambda, pred_crossings, &trial, &at, lerr, sizeof lerr) != GS_OK)
            unlocated(tr, b, &trial, &at);
        if ((st = push_bif(tr, BIF_GRAZE, at, &trial, name, 0, err, errlen)) == GS_OK && b->bif == BIF_NONE)
            b->bif = BIF_GRAZE, b->bif_at = at, snprintf(b->contact, sizeof b->contact, "%s", name);
    }
    point_free(&trial);
    return st;
}

/* ---- the branch ---- */

static double fmt_lambda(double v) { return fabs(v) < 1e-300 ? 0 : v; }

/* The arclength between two points (the chord). */
static double arc_distance(const tracer *tr, const cont_point *a, const cont_point *b)
{
    const int n = tr->n;
    const double *D = shoot_scales(tr->sp);
    double *d = malloc(((size_t)n + 1) * sizeof *d);
    if (!d) return 0;
    for (int i = 0; i < n; i++) d[i] = (b->S[i] - a->S[i]) / D[i % SHOOT_N];
    d[n] = (b->lambda - a->lambda) / tr->o->lambda_ref;
    const double v = sqrt(shoot_arc_dot(tr->sp, d, d));
    free(d);
    return v;
}

/* When the arc's corrector fails at the smallest step (a grazing corner, where the orbit's
 * derivative in the parameter jumps and no single direction leads on): a step at fixed
 * parameter, k × the smallest step's share of the parameter on, from a's tangent
 * predictor; its tangent computed there. */
static gs_status parameter_step(tracer *tr, const cont_point *a, int k, cont_point *out, char *err, size_t errlen)
{
    const int n = tr->n;
    const double *D = shoot_scales(tr->sp);
    const double dir = a->tan[n] >= 0 ? 1.0 : -1.0;
    const double dl = dir * k * tr->h_min * tr->o->lambda_ref;
    const double ds = fabs(a->tan[n]) > 1e-3 ? dl / (a->tan[n] * tr->o->lambda_ref) : 0;
    for (int i = 0; i < n; i++) out->S[i] = a->S[i] + ds * a->tan[i] * D[i % SHOOT_N];
    const double lam = a->lambda + dl;
    gs_status st = shoot_set_param(tr->sp, lam, err, errlen);
    if (st == GS_OK) st = shoot_solve(tr->sp, out->S, &out->info, err, errlen);
    /* oriented by the direction of travel: across a corner sharper than a right angle the
     * old tangent would point back */
    if (st == GS_OK) st = shoot_tangent(tr->sp, out->S, (int)dir, NULL, out->tan, err, errlen);
    if (st != GS_OK) return st;
    out->lambda = lam;
    out->bif = BIF_NONE;
    out->bif_at = NAN;
    out->contact[0] = '\0';
    return measure(tr, out, err, errlen);
}

/* From the branch's last point, step by step until a bound, the budget or a failure. */
static gs_status trace(tracer *tr, cont_point *a, char *err, size_t errlen)
{
    cont_branch *b = tr->b;
    const cont_options *o = tr->o;
    cont_point next;
    gs_status st = point_alloc(&next, tr->n, tr->p, err, errlen);
    if (st != GS_OK) return st;
    for (;;) {
        if (stopped(o)) {
            snprintf(b->end, sizeof b->end, "interrupted (a signal) at %.10g after %zu points",
                     fmt_lambda(a->lambda), b->n);
            break;
        }
        if ((int)b->n >= o->max_points) {
            snprintf(b->end, sizeof b->end, "the point budget (max_points = %d) is used up", o->max_points);
            break;
        }
        char cerr[512];
        gs_status cs = arc_point(tr, a, tr->h, &next, cerr, sizeof cerr);
        int retry = 0;
        if (cs == GS_OK) {
            const double turn = acos(fmax(-1.0, fmin(1.0, shoot_arc_dot(tr->sp, a->tan, next.tan))));
            const double mu_a = a->info.max_multiplier, mu_b = next.info.max_multiplier;
            const int near_one = fmin(mu_a, mu_b) < 2.0 && fmax(mu_a, mu_b) > 0.5;
            retry = turn > MAX_TURN || (near_one && fabs(mu_b - mu_a) > MAX_MU_CHANGE);
        }
        if ((cs != GS_OK || retry) && tr->h > tr->h_min * 1.0001) {
            tr->h = fmax(tr->h_min, 0.5 * tr->h);
            continue;
        }
        /* the corrector fails at the smallest step: at a grazing corner the orbit's
         * derivative jumps, so try steps at fixed parameter over it */
        int by_parameter = 0;
        for (int k = 1; cs != GS_OK && k <= 1 << (2 * JUMP_TRIES); k *= 4) {
            char perr[512];
            if (parameter_step(tr, a, k, &next, perr, sizeof perr) == GS_OK) cs = GS_OK, by_parameter = 1;
        }
        if (cs != GS_OK) {
            b->failed = 1;
            snprintf(b->end, sizeof b->end, "Newton failed near %.10g (the last good point is at %.10g): %s",
                     fmt_lambda(a->lambda + tr->h * a->tan[tr->n] * o->lambda_ref), a->lambda, cerr);
            break;
        }
        /* the bounds: the last point exactly on the one crossed */
        int bound = -1;
        if (next.lambda > o->to && a->lambda <= o->to) bound = 1;
        if (next.lambda < o->from && a->lambda >= o->from) bound = 0;
        int rejoin = 0;
        double h_next = by_parameter ? arc_distance(tr, a, &next) : tr->h;
        if (bound >= 0) {
            /* the last point on the bound, at fixed parameter from the line to the one beyond */
            cont_point beyond;
            if ((st = point_alloc(&beyond, tr->n, tr->p, err, errlen)) != GS_OK) break;
            point_copy(&beyond, &next, tr->n, tr->p);
            st = lambda_point(tr, a, &beyond, bound ? o->to : o->from, &next, err, errlen);
            point_free(&beyond);
            if (st != GS_OK) break;
            h_next = arc_distance(tr, a, &next);
        }
        if ((st = detect(tr, a, &next, h_next, &rejoin, err, errlen)) != GS_OK) break;
        if (tr->m_half > 0) tr->half_max = fmax(tr->half_max, half_difference(tr, &next));
        if ((st = push_point(tr, &next, err, errlen)) != GS_OK) break;
        point_copy(a, &next, tr->n, tr->p);
        if (bound >= 0) {
            snprintf(b->end, sizeof b->end, "reached the bound %.10g", bound ? o->to : o->from);
            break;
        }
        if (rejoin) {
            snprintf(b->end, sizeof b->end, "met the period-%d orbit at its period doubling (%.10g)", tr->p / 2,
                     b->bifs[b->nbif - 1].lambda);
            break;
        }
        if (b->n > 20 && arc_distance(tr, &b->pts[0], &next) < 0.5 * tr->h) {
            snprintf(b->end, sizeof b->end, "closed on itself (back at its first point)");
            break;
        }
        if (tr->m_half > 0 && half_difference(tr, &next) < 1e-7) {
            /* on the parent itself: the parent's doubling, not located further */
            if ((st = push_bif(tr, BIF_PD, next.lambda, &next, NULL, 1, err, errlen)) != GS_OK) break;
            snprintf(b->end, sizeof b->end, "collapsed onto the period-%d orbit near %.10g", tr->p / 2, next.lambda);
            break;
        }
        /* the step for the next one: up to STEP_MAX_FACTOR first steps in the parameter
         * itself (the arc's states, changing steadily, are not to hold the parameter
         * back), its share of the arc taken as at least 0.1 */
        const double share = fmax(fabs(next.tan[tr->n]), 0.1);
        const double h_max = tr->h_max / share;
        if (next.info.iters <= 2) tr->h = fmin(h_max, 1.5 * tr->h);
        else if (next.info.iters >= 5) tr->h = fmax(tr->h_min, 0.7 * tr->h);
        if (tr->h > h_max) tr->h = h_max;
    }
    point_free(&next);
    return st;
}

static void tracer_init(tracer *tr, shoot_problem *sp, const cont_options *o, cont_branch *b)
{
    memset(b, 0, sizeof *b);
    *tr = (tracer){.sp = sp, .o = o, .b = b, .n = (int)shoot_unknowns(sp), .p = shoot_period_count(sp)};
    b->period = tr->p;
    b->m = shoot_segments(sp);
    /* an even period over an even number of segments: where its two halves meet, the
     * branch reaches the doubling of the period-p/2 orbit it came from (or merges into) */
    if (tr->p % 2 == 0 && b->m % 2 == 0) tr->m_half = b->m / 2;
    const double h0 = (o->step > 0 ? o->step : 0.01 * (o->to - o->from)) / o->lambda_ref;
    tr->h = h0;
    tr->h_min = h0 * STEP_MIN_FRACTION;
    tr->h_max = h0 * STEP_MAX_FACTOR;
    shoot_set_lambda_ref(sp, o->lambda_ref);
}

gs_status cont_trace(shoot_problem *sp, const double *S0, double lambda0, int dir, const double *tan0,
                     const cont_options *o, cont_branch *b, char *err, size_t errlen)
{
    tracer tr;
    tracer_init(&tr, sp, o, b);
    cont_point a;
    gs_status st = point_alloc(&a, tr.n, tr.p, err, errlen);
    if (st != GS_OK) return st;
    memcpy(a.S, S0, (size_t)tr.n * sizeof *a.S);
    a.lambda = lambda0;
    char serr[512];
    if ((st = refuse_if_stopped(o, err, errlen)) != GS_OK) goto done;
    if ((st = shoot_set_param(sp, lambda0, err, errlen)) != GS_OK) goto done;
    if (shoot_solve(sp, a.S, &a.info, serr, sizeof serr) != GS_OK) {
        st = gs_fail(err, errlen, GS_ERR_SOLVER, "no periodic orbit of period %d found at %.10g: %s", tr.p, lambda0,
                     serr);
        goto done;
    }
    if ((st = shoot_tangent(sp, a.S, tan0 ? 0 : dir, tan0, a.tan, err, errlen)) != GS_OK) goto done;
    if ((st = measure(&tr, &a, err, errlen)) != GS_OK) goto done;
    if (tr.m_half > 0) tr.half_max = half_difference(&tr, &a);
    if ((st = push_point(&tr, &a, err, errlen)) != GS_OK) goto done;
    if (o->max_points <= 1)
        snprintf(b->end, sizeof b->end, "one orbit");
    else if ((dir > 0 && lambda0 >= o->to) || (dir < 0 && lambda0 <= o->from))
        snprintf(b->end, sizeof b->end, "started on the bound %.10g", lambda0);
    else
        st = trace(&tr, &a, err, errlen);
done:
    point_free(&a);
    return st;
}

gs_status cont_switch_pd(shoot_problem *sp2, const cont_bif *pd, int m_parent, const cont_options *o,
                         cont_branch *b, char *err, size_t errlen)
{
    tracer tr;
    tracer_init(&tr, sp2, o, b);
    tr.m_half = m_parent;
    tr.half_max = 0;
    if (!pd->V || tr.n != 2 * m_parent * SHOOT_N)
        return gs_fail(err, errlen, GS_ERR_INTERNAL, "branch switching: not a doubling of this problem");
    const int half = m_parent * SHOOT_N;
    cont_point a, start;
    gs_status st = point_alloc(&a, tr.n, tr.p, err, errlen);
    if (st == GS_OK) st = point_alloc(&start, tr.n, tr.p, err, errlen);
    if (st != GS_OK) {
        point_free(&a);
        return st;
    }
    /* the doubling point as an orbit of period 2p, the tangent along (V, −V) (MODEL.md §12:
     * the period-2p orbit leaves at s ± ε v, v the μ = −1 eigenvector) */
    const double *D = shoot_scales(sp2);
    for (int i = 0; i < half; i++) {
        start.S[i] = start.S[i + half] = pd->S[i];
        start.tan[i] = pd->V[i] / D[i % SHOOT_N] / M_SQRT2;
        start.tan[i + half] = -start.tan[i];
    }
    start.tan[tr.n] = 0;
    start.lambda = pd->lambda;
    const double first_step = o->step > 0 ? o->step : 0.01 * (o->to - o->from);
    start.info = pd->info;
    char cerr[512];
    if ((st = refuse_if_stopped(o, err, errlen)) != GS_OK) goto done;
    if ((st = shoot_set_param(sp2, pd->lambda, err, errlen)) != GS_OK) goto done;
    /* the first point: the corrector from the doubling along the critical direction, the
     * step halved until it lands on an orbit whose halves differ */
    for (;;) {
        const gs_status cs = arc_point(&tr, &start, tr.h, &a, cerr, sizeof cerr);
        /* close enough to the doubling that the branch's own first bifurcation is not
         * stepped over: the parameter moves as the amplitude squared */
        if (cs == GS_OK && half_difference(&tr, &a) > 1e-6 &&
            (fabs(a.lambda - pd->lambda) <= 0.02 * first_step || tr.h <= tr.h_min * 1.0001))
            break;
        if (tr.h <= tr.h_min * 1.0001) {
            st = gs_fail(err, errlen, GS_ERR_SOLVER,
                         "branch switching at the period doubling %.10g found no period-%d orbit%s%s", pd->lambda, tr.p,
                         cs != GS_OK ? ": " : " (the corrector fell back onto the period-p orbit)",
                         cs != GS_OK ? cerr : "");
            goto done;
        }
        tr.h = fmax(tr.h_min, 0.5 * tr.h);
    }
    tr.half_max = half_difference(&tr, &a);
    a.bif = BIF_NONE;
    if ((st = push_point(&tr, &a, err, errlen)) != GS_OK) goto done;
    st = trace(&tr, &a, err, errlen);
done:
    point_free(&a);
    point_free(&start);
    return st;
}
