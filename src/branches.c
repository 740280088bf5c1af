/* branches.c — the branches of a shoot run: starts, both directions, branch switching at
 * period doublings, in parallel; the cascades' Feigenbaum ratios. */
#include "branches.h"
#include "growbuf.h"

#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

gs_status branches_plan(const gs_config *cfg, branch_plan *pl, char *err, size_t errlen)
{
    memset(pl, 0, sizeof *pl);
    pl->cfg = *cfg;
    const shoot_settings *k = &cfg->shoot;
    pl->param = config_find("model", shoot_param_names[k->param]);
    if (!pl->param) return gs_fail(err, errlen, GS_ERR_INTERNAL, "param: no key %s", shoot_param_names[k->param]);
    const double lambda0 = config_get_user(cfg, pl->param);
    double from = k->from, to = k->to;
    if (isnan(from) != isnan(to))
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: give both from and to (a continuation) or neither (one orbit)",
                       isnan(from) ? "from" : "to");
    const int single = isnan(from);
    if (single) {
        from = -INFINITY, to = INFINITY;
    } else if (!(from < to)) {
        return gs_fail(err, errlen, GS_ERR_INPUT, "to: %.10g is not above from = %.10g", to, from);
    }
    const double range = single ? fmax(fabs(lambda0), 1.0) : to - from;
    pl->cont = (cont_options){.from = from, .to = to, .step = k->step > 0 ? k->step : 0.01 * range,
                              .lambda_ref = range, .max_points = single ? 1 : k->max_points,
                              .locate_tol = k->locate_tol > 0 ? k->locate_tol : 1e-6 * range};
    pl->shoot = (shoot_options){.period = k->period, .segments = k->segments, .rtol = k->rtol, .tol = k->tol,
                                .max_iters = k->max_iters};
    pl->direction = single ? SHOOT_DIR_UP : k->direction;
    pl->single = single;
    pl->doublings = k->doublings;
    return GS_OK;
}

gs_status branches_check_start(const branch_plan *pl, double lambda, char *err, size_t errlen)
{
    if (pl->single || (lambda >= pl->cont.from && lambda <= pl->cont.to)) return GS_OK;
    return gs_fail(err, errlen, GS_ERR_INPUT,
                   "from: the branch starts at %s = %.10g, outside from … to = %.10g … %.10g; set %s inside the range",
                   pl->param->name, lambda, pl->cont.from, pl->cont.to, pl->param->name);
}

void branches_free(branch_result *r, int n)
{
    if (!r) return;
    for (int i = 0; i < n; i++) cont_branch_free(&r[i].curve);
    free(r);
}

/* One task: a start's branch in one direction, or the switch at a parent's doubling. */
typedef struct {
    int start, dir;           /* dir: +1 up, −1 down */
    int parent, bif;          /* switching: the parent branch and its doubling; parent −1: a start */
    cont_branch curve;
    gs_status status;
    char message[1536];
} task;

static void run_task(const branch_plan *pl, const branch_start *starts, const branch_result *res, task *t)
{
    char err[1024];
    const branch_result *par = t->parent >= 0 ? &res[t->parent] : NULL;
    const cont_bif *pd = par ? &par->curve.bifs[t->bif] : NULL;
    shoot_options so = pl->shoot;
    so.period = par ? 2 * par->curve.period : starts[t->start].period;
    so.segments = par ? 2 * par->curve.m : pl->shoot.segments;
    /* the problem made at the branch's first parameter value: the period and the state
     * scales are those of its first orbit */
    gs_config cfg = pl->cfg;
    char value[64];
    snprintf(value, sizeof value, "%.17g", par ? pd->lambda : starts[t->start].lambda);
    shoot_problem *sp = NULL;
    gs_status st = config_set(&cfg, "model", pl->param->name, value, err, sizeof err);
    if (st == GS_OK) st = shoot_create(&sp, &cfg, pl->param, &so, err, sizeof err);
    if (st == GS_OK && !par) {
        double *S = malloc(shoot_unknowns(sp) * sizeof *S);
        if (!S) st = gs_fail(err, sizeof err, GS_ERR_NOMEM, "out of memory");
        if (st == GS_OK) st = shoot_spread(sp, starts[t->start].state, S, err, sizeof err);
        if (st == GS_OK)
            st = cont_trace(sp, S, starts[t->start].lambda, t->dir, NULL, &pl->cont, &t->curve, err, sizeof err);
        free(S);
    } else if (st == GS_OK) {
        st = cont_switch_pd(sp, pd, par->curve.m, &pl->cont, &t->curve, err, sizeof err);
    }
    shoot_free(sp);
    t->status = st;
    if (st != GS_OK) snprintf(t->message, sizeof t->message, "%s", err);
}

/* The tasks in parallel, each into its own slot. */
static void run_tasks(const branch_plan *pl, const branch_start *starts, const branch_result *res, task *tasks, int n)
{
    const int threads = pl->threads > 0 ? pl->threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int i = 0; i < n; i++) run_task(pl, starts, res, &tasks[i]);
}

static gs_status grow(branch_result **res, int *cap, int need, char *err, size_t errlen)
{
    size_t old = (size_t)*cap, c = old;
    branch_result *r = grow_array(*res, &c, (size_t)need, sizeof *r, 8);
    if (!r) return gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
    memset(r + old, 0, (c - old) * sizeof *r);
    *res = r;
    *cap = (int)c;
    return GS_OK;
}

/* The parameter where a doubled branch met its parent again, or NaN. */
static double rejoin_at(const cont_branch *c)
{
    if (!c->nbif || !strstr(c->end, "met the period-")) return NAN;
    return c->bifs[c->nbif - 1].lambda;
}

/* The start's branches: down and up (as the direction says) joined. */
static gs_status level_zero(const branch_plan *pl, const branch_start *starts, int n_starts, branch_result **res,
                            int *n, int *cap, char *err, size_t errlen)
{
    const int both = pl->direction == SHOOT_DIR_BOTH;
    const int per = both ? 2 : 1;
    task *tasks = calloc((size_t)n_starts * per + 1, sizeof *tasks);
    if (!tasks) return gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
    for (int s = 0; s < n_starts; s++)
        for (int d = 0; d < per; d++)
            tasks[s * per + d] = (task){.start = s, .parent = -1,
                                        .dir = both ? (d ? 1 : -1) : (pl->direction == SHOOT_DIR_DOWN ? -1 : 1)};
    run_tasks(pl, starts, *res, tasks, n_starts * per);
    gs_status st = grow(res, cap, n_starts, err, errlen);
    for (int s = 0; s < n_starts && st == GS_OK; s++) {
        branch_result *r = &(*res)[s];
        *r = (branch_result){.start = s, .parent = -1, .parent_bif = -1, .origin = starts[s].lambda};
        task *a = &tasks[s * per], *b = both ? &tasks[s * per + 1] : NULL;
        /* a half that a signal stopped before its first point is an empty half: the other
         * half's points are kept */
        if (b && a->status == GS_INTERRUPTED && b->status == GS_OK) a->status = GS_OK;
        if (b && b->status == GS_INTERRUPTED && a->status == GS_OK) b->status = GS_OK;
        r->status = a->status != GS_OK ? a->status : (b ? b->status : GS_OK);
        snprintf(r->message, sizeof r->message, "%s", a->status != GS_OK ? a->message : b ? b->message : "");
        if (r->status == GS_OK && b)
            st = cont_branch_join(&a->curve, &b->curve, &r->curve, err, errlen);
        else if (r->status == GS_OK) {
            r->curve = a->curve;
            memset(&a->curve, 0, sizeof a->curve);
        }
        *n = s + 1;
    }
    for (int i = 0; i < n_starts * per; i++) cont_branch_free(&tasks[i].curve);
    free(tasks);
    return st;
}

/* A doubling of r that a period-2p branch is switched onto: located (its parameter finite:
 * a doubling whose location failed has none to start from) and with its critical vector. */
static int switchable(const branch_result *r, size_t k)
{
    const cont_bif *f = &r->curve.bifs[k];
    return !r->duplicate && r->status == GS_OK && f->kind == BIF_PD && f->V != NULL && isfinite(f->lambda);
}

gs_status branches_run(const branch_plan *pl, const branch_start *starts, int n_starts, branch_result **out,
                       int *n_out, char *err, size_t errlen)
{
    *out = NULL;
    *n_out = 0;
    branch_result *res = NULL;
    int n = 0, cap = 0;
    gs_status st = level_zero(pl, starts, n_starts, &res, &n, &cap, err, errlen);
    int level_from = 0;
    for (int level = 1; level <= pl->doublings && st == GS_OK; level++) {
        const int level_to = n;
        /* the doublings of the level before, in order of branch and doubling */
        int nt = 0;
        for (int b = level_from; b < level_to; b++)
            for (size_t k = 0; k < res[b].curve.nbif; k++) nt += switchable(&res[b], k);
        if (nt == 0) break;
        task *tasks = calloc((size_t)nt, sizeof *tasks);
        if (!tasks) {
            st = gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
            break;
        }
        int t = 0;
        for (int b = level_from; b < level_to; b++)
            for (size_t k = 0; k < res[b].curve.nbif; k++)
                if (switchable(&res[b], k)) tasks[t++] = (task){.start = res[b].start, .parent = b, .bif = (int)k};
        run_tasks(pl, starts, res, tasks, nt);
        if ((st = grow(&res, &cap, n + nt, err, errlen)) != GS_OK) {
            for (int i = 0; i < nt; i++) cont_branch_free(&tasks[i].curve);
            free(tasks);
            break;
        }
        for (int i = 0; i < nt; i++) {
            branch_result *r = &res[n];
            const cont_bif *pd = &res[tasks[i].parent].curve.bifs[tasks[i].bif];
            *r = (branch_result){.start = tasks[i].start, .parent = tasks[i].parent, .parent_bif = tasks[i].bif,
                                 .level = level, .origin = pd->lambda, .curve = tasks[i].curve,
                                 .status = tasks[i].status};
            snprintf(r->message, sizeof r->message, "%s", tasks[i].message);
            /* a bubble already traced from its other end */
            const double tol = fmax(100 * pl->cont.locate_tol, 1e-9 * fabs(pd->lambda));
            for (int j = level_to; j < n && !r->duplicate; j++)
                if (res[j].parent == r->parent && !res[j].duplicate && fabs(rejoin_at(&res[j].curve) - pd->lambda) <= tol)
                    r->duplicate = 1;
            n++;
        }
        free(tasks);
        level_from = level_to;
    }
    if (st != GS_OK) {
        branches_free(res, n);
        return st;
    }
    *out = res;
    *n_out = n;
    return GS_OK;
}

gs_status branches_cascades(const branch_result *r, int n, branch_cascade **out, int *n_out, char *err,
                            size_t errlen)
{
    *out = NULL;
    *n_out = 0;
    int count = 0;
    for (int i = 0; i < n; i++) count += r[i].level == 1 && !r[i].duplicate && r[i].status == GS_OK;
    if (count == 0) return GS_OK;
    branch_cascade *c = calloc((size_t)count, sizeof *c);
    if (!c) return gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
    int k = 0;
    for (int i = 0; i < n; i++) {
        if (r[i].level != 1 || r[i].duplicate || r[i].status != GS_OK) continue;
        branch_cascade *q = &c[k++];
        q->start = r[i].start;
        q->branch = r[i].parent;
        int cur = i;
        while (cur >= 0 && q->n < 16) {
            q->at[q->n] = r[cur].origin;
            q->period[q->n] = r[cur].curve.period;
            q->child[q->n] = cur;
            q->n++;
            /* the next level: the child switched at cur's doubling nearest cur's origin */
            int next = -1;
            double best = INFINITY;
            for (int j = 0; j < n; j++)
                if (r[j].parent == cur && !r[j].duplicate && r[j].status == GS_OK &&
                    fabs(r[j].origin - r[cur].origin) < best)
                    best = fabs(r[j].origin - r[cur].origin), next = j;
            cur = next;
        }
    }
    *out = c;
    *n_out = k;
    return GS_OK;
}
