/* bifcurves.c — bifurcation curves in two parameters: a continuation per value of the
 * second parameter, the slices' points joined into curves, turns refined by bisection. */
#include "bifcurves.h"

#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "shoot_start.h"

/* The cost of a point of one slice left without a partner in the next, in units of the
 * λ₁ range: a pair is preferred to two such points unless they lie a whole range apart. */
#define UNPAIRED_COST 0.5

enum { MAX_PER_SLICE = 64 };

void bifcurves_free(bif_slice *s, int n_s, bif_curve *c, int n_c)
{
    for (int i = 0; s && i < n_s; i++) branches_free(s[i].r, s[i].n);
    free(s);
    for (int i = 0; c && i < n_c; i++) {
        free(c[i].lambda1);
        free(c[i].lambda2);
        free(c[i].slice);
    }
    free(c);
}

/* ---- the slices ---- */

static void run_slice(const branch_plan *pl, const bif_grid *g, bif_slice *sl)
{
    char err[1024], buf[64];
    branch_plan p = *pl;
    p.threads = 1;
    snprintf(buf, sizeof buf, "%.17g", sl->value);
    gs_status st = config_set(&p.cfg, "model", g->param2->name, buf, err, sizeof err);
    gear_derived d;
    if (st == GS_OK) st = params_derive(&p.cfg.model, &d, err, sizeof err);
    branch_start start = {.lambda = config_get_user(&p.cfg, p.param), .period = p.cfg.shoot.period};
    if (st == GS_OK)
        st = shoot_start_config(&p.cfg, start.period, start.state, start.label, sizeof start.label, err, sizeof err);
    if (st == GS_OK) st = branches_run(&p, &start, 1, &sl->r, &sl->n, err, sizeof err);
    sl->status = st;
    if (st != GS_OK) snprintf(sl->message, sizeof sl->message, "%s = %.10g: %s", g->param2->name, sl->value, err);
}

static void run_slices(const branch_plan *pl, const bif_grid *g, bif_slice *s, int n)
{
    const int threads = pl->threads > 0 ? pl->threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int i = 0; i < n; i++) run_slice(pl, g, &s[i]);
}

static int cmp_slice(const void *x, const void *y)
{
    const double a = ((const bif_slice *)x)->value, b = ((const bif_slice *)y)->value;
    return (a > b) - (a < b);
}

/* ---- the points of one kind ---- */

typedef struct {
    bif_kind kind;
    int period;
    char contact[24];
} curve_key;

static int same_key(const curve_key *a, const cont_bif *f, int period)
{
    return a->kind == f->kind && a->period == period && !strcmp(a->contact, f->contact);
}

/* The located points of key k in slice s, ascending in λ₁, into out (room for cap). */
static int slice_points(const bif_slice *s, const curve_key *k, double *out, int cap)
{
    int n = 0;
    for (int b = 0; b < s->n; b++) {
        const branch_result *r = &s->r[b];
        if (r->duplicate || r->status != GS_OK) continue;
        for (size_t i = 0; i < r->curve.nbif && n < cap; i++)
            if (same_key(k, &r->curve.bifs[i], r->curve.period) && isfinite(r->curve.bifs[i].lambda))
                out[n++] = r->curve.bifs[i].lambda;
    }
    for (int i = 1; i < n; i++)
        for (int j = i; j > 0 && out[j] < out[j - 1]; j--) {
            const double t = out[j];
            out[j] = out[j - 1], out[j - 1] = t;
        }
    return n;
}

/* The graph of one key: a node per point (slice, λ₁) and per turn vertex, each joined to at
 * most two others. */
typedef struct {
    int slice;                /* −1: a turn's vertex */
    double l1, l2;
    int nb[2];
} node;

typedef struct {
    node *v;
    int n, cap;
} graph;

static int add_node(graph *G, int slice, double l1, double l2)
{
    if (G->n == G->cap) {
        const int cap = G->cap ? 2 * G->cap : 64;
        node *q = realloc(G->v, (size_t)cap * sizeof *q);
        if (!q) return -1;
        G->v = q;
        G->cap = cap;
    }
    G->v[G->n] = (node){.slice = slice, .l1 = l1, .l2 = l2, .nb = {-1, -1}};
    return G->n++;
}

static void link_nodes(graph *G, int a, int b)
{
    for (int s = 0; s < 2; s++)
        if (G->v[a].nb[s] < 0) {
            G->v[a].nb[s] = b;
            break;
        }
    for (int s = 0; s < 2; s++)
        if (G->v[b].nb[s] < 0) {
            G->v[b].nb[s] = a;
            break;
        }
}

/* A turn between slices: a pair of neighbouring points of one slice with no partner on
 * the other side.  lo/hi: the λ₂ bracket (the pair's slice, the other). */
typedef struct {
    double l1a, l1b, lo, hi;
} turn;

/* The pairing of A (na, ascending) with B (nb, ascending) that keeps their order (curves
 * of one kind do not cross) at the least cost: |A_i − B_j| / range per pair, UNPAIRED_COST
 * per point left over (edit-distance dynamic programme).  ma[i] = j or −1, mb[j] = i or −1. */
static void pair_in_order(const double *A, int na, const double *B, int nb, double range, int *ma, int *mb)
{
    double cost[MAX_PER_SLICE + 1][MAX_PER_SLICE + 1];
    signed char how[MAX_PER_SLICE + 1][MAX_PER_SLICE + 1];
    for (int i = 0; i <= na; i++)
        for (int j = 0; j <= nb; j++) {
            if (i == 0 || j == 0) {
                cost[i][j] = UNPAIRED_COST * (i + j);
                how[i][j] = i ? 1 : 2;
                continue;
            }
            const double pair = cost[i - 1][j - 1] + fabs(A[i - 1] - B[j - 1]) / range;
            const double skip_a = cost[i - 1][j] + UNPAIRED_COST, skip_b = cost[i][j - 1] + UNPAIRED_COST;
            cost[i][j] = pair, how[i][j] = 0;
            if (skip_a < cost[i][j]) cost[i][j] = skip_a, how[i][j] = 1;
            if (skip_b < cost[i][j]) cost[i][j] = skip_b, how[i][j] = 2;
        }
    for (int i = 0; i < na; i++) ma[i] = -1;
    for (int j = 0; j < nb; j++) mb[j] = -1;
    for (int i = na, j = nb; i > 0 || j > 0;) {
        if (i > 0 && j > 0 && how[i][j] == 0) {
            ma[i - 1] = j - 1, mb[j - 1] = i - 1;
            i--, j--;
        } else if (i > 0 && (j == 0 || how[i][j] == 1)) {
            i--;
        } else {
            j--;
        }
    }
}

/* Leftovers of one side that are neighbours in λ₁ (no matched point between them) become
 * turn pairs: joined through a vertex between the slices, and reported in turns (may be
 * NULL).  Returns 0, or −1 when out of memory. */
static int pair_leftovers(graph *G, const int *id, const double *L, int n, const int *match, double here,
                          double there, turn *turns, int *n_turns, int cap_turns)
{
    for (int i = 0; i + 1 < n; i++) {
        if (match[i] >= 0 || match[i + 1] >= 0) continue;
        if (G->v[id[i]].nb[1] >= 0 || G->v[id[i + 1]].nb[1] >= 0) continue; /* already used twice */
        const int v = add_node(G, -1, 0.5 * (L[i] + L[i + 1]), 0.5 * (here + there));
        if (v < 0) return -1;
        link_nodes(G, id[i], v);
        link_nodes(G, v, id[i + 1]);
        if (turns && *n_turns < cap_turns) turns[(*n_turns)++] = (turn){L[i], L[i + 1], here, there};
        i++;
    }
    return 0;
}

/* The graph of key k over the sorted slices; its turns (brackets) into turns. */
static int build_graph(const bif_slice *s, int n_s, const curve_key *k, double range, graph *G, turn *turns,
                       int *n_turns, int cap_turns)
{
    double L[2][MAX_PER_SLICE];
    int id[2][MAX_PER_SLICE], cnt[2] = {0, 0};
    *n_turns = 0;
    for (int i = 0; i < n_s; i++) {
        const int cur = i % 2, prev = 1 - cur;
        cnt[cur] = s[i].status == GS_OK ? slice_points(&s[i], k, L[cur], MAX_PER_SLICE) : 0;
        for (int j = 0; j < cnt[cur]; j++)
            if ((id[cur][j] = add_node(G, i, L[cur][j], s[i].value)) < 0) return -1;
        if (i == 0) continue;
        int ma[MAX_PER_SLICE], mb[MAX_PER_SLICE];
        pair_in_order(L[prev], cnt[prev], L[cur], cnt[cur], range, ma, mb);
        for (int j = 0; j < cnt[prev]; j++)
            if (ma[j] >= 0) link_nodes(G, id[prev][j], id[cur][ma[j]]);
        if (pair_leftovers(G, id[prev], L[prev], cnt[prev], ma, s[i - 1].value, s[i].value, turns, n_turns, cap_turns) ||
            pair_leftovers(G, id[cur], L[cur], cnt[cur], mb, s[i].value, s[i - 1].value, turns, n_turns, cap_turns))
            return -1;
    }
    return 0;
}

/* The chains of the graph as curves. */
static gs_status extract_curves(graph *G, const curve_key *k, bif_curve **curves, int *n_curves, int *cap,
                                char *err, size_t errlen)
{
    char *seen = calloc((size_t)G->n + 1, 1);
    if (!seen) return gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
    gs_status st = GS_OK;
    for (int pass = 0; pass < 2 && st == GS_OK; pass++)
        for (int start = 0; start < G->n && st == GS_OK; start++) {
            /* pass 0 from the ends (fewer than two neighbours), pass 1 the closed ones */
            const node *v0 = &G->v[start];
            if (seen[start] || (pass == 0 && v0->nb[1] >= 0)) continue;
            if (*n_curves == *cap) {
                const int c = *cap ? 2 * *cap : 16;
                bif_curve *q = realloc(*curves, (size_t)c * sizeof *q);
                if (!q) {
                    st = gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
                    break;
                }
                *curves = q;
                *cap = c;
            }
            bif_curve *cv = &(*curves)[*n_curves];
            memset(cv, 0, sizeof *cv);
            cv->kind = k->kind;
            cv->period = k->period;
            snprintf(cv->contact, sizeof cv->contact, "%s", k->contact);
            cv->lambda1 = malloc((size_t)G->n * sizeof(double));
            cv->lambda2 = malloc((size_t)G->n * sizeof(double));
            cv->slice = malloc((size_t)G->n * sizeof(int));
            if (!cv->lambda1 || !cv->lambda2 || !cv->slice) {
                free(cv->lambda1), free(cv->lambda2), free(cv->slice);
                st = gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
                break;
            }
            int prev = -1, cur = start;
            while (cur >= 0 && !seen[cur]) {
                seen[cur] = 1;
                const node *v = &G->v[cur];
                cv->lambda1[cv->n] = v->l1;
                cv->lambda2[cv->n] = v->l2;
                cv->slice[cv->n] = v->slice;
                cv->n++;
                const int next = v->nb[0] != prev && v->nb[0] >= 0 ? v->nb[0] : v->nb[1] != prev ? v->nb[1] : -1;
                prev = cur;
                cur = next;
            }
            cv->closed = pass == 1;
            (*n_curves)++;
        }
    free(seen);
    return st;
}

/* The keys present in the slices. */
static int collect_keys(const bif_slice *s, int n_s, curve_key *keys, int cap)
{
    int n = 0;
    for (int i = 0; i < n_s; i++)
        for (int b = 0; b < s[i].n; b++) {
            const branch_result *r = &s[i].r[b];
            for (size_t j = 0; j < r->curve.nbif; j++) {
                const cont_bif *f = &r->curve.bifs[j];
                if (f->kind == BIF_BP || !isfinite(f->lambda)) continue;
                int have = 0;
                for (int q = 0; q < n && !have; q++) have = same_key(&keys[q], f, r->curve.period);
                if (!have && n < cap) {
                    keys[n] = (curve_key){.kind = f->kind, .period = r->curve.period};
                    snprintf(keys[n].contact, sizeof keys[n].contact, "%s", f->contact);
                    n++;
                }
            }
        }
    return n;
}

enum { MAX_KEYS = 64, MAX_TURNS = 256 };

/* The turns of every key: λ₂ midpoints of their brackets, at most cap. */
static int turn_midpoints(const bif_slice *s, int n_s, double range, double *mid, int cap, double min_width,
                          char *err, size_t errlen, gs_status *st)
{
    curve_key keys[MAX_KEYS];
    const int nk = collect_keys(s, n_s, keys, MAX_KEYS);
    int n = 0;
    for (int k = 0; k < nk && *st == GS_OK; k++) {
        graph G = {0};
        turn t[MAX_TURNS];
        int nt = 0;
        if (build_graph(s, n_s, &keys[k], range, &G, t, &nt, MAX_TURNS))
            *st = gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
        for (int i = 0; i < nt && n < cap; i++) {
            if (fabs(t[i].hi - t[i].lo) < min_width) continue;
            const double m = 0.5 * (t[i].lo + t[i].hi);
            int dup = 0;
            for (int j = 0; j < n && !dup; j++) dup = fabs(mid[j] - m) < 1e-9 * fmax(1.0, fabs(m));
            if (!dup) mid[n++] = m;
        }
        free(G.v);
    }
    return n;
}

gs_status bifcurves_run(const branch_plan *pl, const bif_grid *g, bif_slice **slices, int *n_slices,
                        bif_curve **curves, int *n_curves, char *err, size_t errlen)
{
    *slices = NULL;
    *curves = NULL;
    *n_slices = *n_curves = 0;
    if (!(g->step > 0) || !(g->to > g->from))
        return gs_fail(err, errlen, GS_ERR_INPUT, "curve_step: the curves need curve_from < curve_to and curve_step > 0");
    if (pl->single) return gs_fail(err, errlen, GS_ERR_INPUT, "from: the curves need a continuation range (from, to)");
    const double cnt = (g->to - g->from) / g->step;
    const int n0 = (int)(fabs(cnt - round(cnt)) < 1e-9 ? round(cnt) : floor(cnt)) + 1;
    if (n0 < 2 || n0 > 100000) return gs_fail(err, errlen, GS_ERR_INPUT, "curve_step: %d values of curve_param", n0);
    int cap = n0 + MAX_TURNS * (g->refine + 1);
    bif_slice *s = calloc((size_t)cap, sizeof *s);
    if (!s) return gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
    for (int i = 0; i < n0; i++) s[i].value = g->from + i * g->step;
    run_slices(pl, g, s, n0);
    int n = n0;
    gs_status st = GS_OK;
    const double range = pl->cont.to - pl->cont.from;
    /* each turn bisected `refine` times: a slice at its bracket's middle */
    for (int level = 0; level < g->refine && st == GS_OK; level++) {
        double mid[MAX_TURNS];
        const int nm = turn_midpoints(s, n, range, mid, cap - n < MAX_TURNS ? cap - n : MAX_TURNS,
                                      g->step / (double)(1 << g->refine) * 1.5, err, errlen, &st);
        if (nm == 0) break;
        for (int i = 0; i < nm; i++) s[n + i] = (bif_slice){.value = mid[i], .refinement = level + 1};
        run_slices(pl, g, s + n, nm);
        n += nm;
        qsort(s, (size_t)n, sizeof *s, cmp_slice);
    }
    curve_key keys[MAX_KEYS];
    const int nk = st == GS_OK ? collect_keys(s, n, keys, MAX_KEYS) : 0;
    int ccap = 0;
    for (int k = 0; k < nk && st == GS_OK; k++) {
        graph G = {0};
        int nt = 0;
        if (build_graph(s, n, &keys[k], range, &G, NULL, &nt, 0))
            st = gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
        if (st == GS_OK) st = extract_curves(&G, &keys[k], curves, n_curves, &ccap, err, errlen);
        free(G.v);
    }
    *slices = s;
    *n_slices = n;
    if (st != GS_OK) {
        bifcurves_free(s, n, *curves, *n_curves);
        *slices = NULL;
        *curves = NULL;
        *n_slices = *n_curves = 0;
    }
    return st;
}
