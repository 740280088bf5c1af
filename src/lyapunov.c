/* lyapunov.c — Lyapunov exponents by tangent integration and QR (MODEL.md §11). */
#include "lyapunov.h"
#include "tolerance.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

/* The extended system: the state y (n) followed by k tangent vectors u_j (n each, in the
 * scaled units u = v / scale), u̇_j = diag(scale)⁻¹ J diag(scale) u_j. */
typedef struct {
    const lyap_system *sys;
    int n, k;
    double scale[LYAP_MAX_DIM], inv_scale[LYAP_MAX_DIM];
    double J[LYAP_MAX_DIM * LYAP_MAX_DIM];
    double V[LYAP_MAX_DIM * LYAP_MAX_DIM];       /* tangent: the vectors unscaled */
    double scale_k[LYAP_MAX_DIM * LYAP_MAX_DIM]; /* scale and 1/scale repeated for the k vectors */
    double inv_scale_k[LYAP_MAX_DIM * LYAP_MAX_DIM];
    signed char side[LYAP_MAX_SWITCHES]; /* sign of each switching function on this piece */
    const signed char *sides;            /* side, or NULL without switches */
    long located;                        /* switches located */
    /* the neutral direction (lyap_system.neutral) */
    int project;                         /* kept out of the vectors: they span the quotient */
    int broken;                          /* a piece without it came since it was kept out */
    double e_hat[LYAP_MAX_DIM];          /* its unit vector in the scaled units */
} extended;

static int extended_rhs(void *user, double t, const double *y, double *dy)
{
    extended *e = user;
    const lyap_system *sys = e->sys;
    const int n = e->n;
    if (sys->rhs(sys->user, t, y, e->sides, dy)) return -1;
    if (e->k == 0) return 0;
    if (sys->tangent) {
        /* v = diag(scale) u, w = J v, u̇ = w / scale */
        const int nk = n * e->k;
        double *V = e->V, *W = dy + n;
        for (int i = 0; i < nk; i++) V[i] = e->scale_k[i] * y[n + i];
        if (sys->tangent(sys->user, t, y, e->sides, e->k, V, W)) return -1;
        for (int i = 0; i < nk; i++) W[i] *= e->inv_scale_k[i];
        return 0;
    }
    if (sys->jacobian(sys->user, t, y, e->sides, e->J)) return -1;
    for (int j = 0; j < e->k; j++) {
        const double *u = y + n + (size_t)j * n;
        double *w = dy + n + (size_t)j * n;
        double v[LYAP_MAX_DIM];
        for (int l = 0; l < n; l++) v[l] = e->scale[l] * u[l];
        for (int i = 0; i < n; i++) {
            const double *row = e->J + (size_t)i * n;
            double acc = 0.0;
            for (int l = 0; l < n; l++) acc += row[l] * v[l];
            w[i] = acc * e->inv_scale[i];
        }
    }
    return 0;
}

/* The system's switching functions of the state part of the extended vector, and their
 * rates. */
static int switch_functions(void *user, double t, const double *y, double *g)
{
    const extended *e = user;
    return e->sys->switches(e->sys->user, t, y, g);
}

static int switch_rates(void *user, double t, const double *y, double *dg)
{
    const extended *e = user;
    return e->sys->switch_rates(e->sys->user, t, y, dg);
}

/* Modified Gram–Schmidt on the k columns U (n each, contiguous): U becomes Q, r the
 * diagonal of R.  Returns the first column that lost its length (or −1: none). */
static int orthonormalise(int n, int k, double *U, double *r)
{
    for (int j = 0; j < k; j++) {
        double *u = U + (size_t)j * n;
        for (int i = 0; i < j; i++) {
            const double *q = U + (size_t)i * n;
            double d = 0.0;
            for (int l = 0; l < n; l++) d += q[l] * u[l];
            for (int l = 0; l < n; l++) u[l] -= d * q[l];
        }
        double s = 0.0;
        for (int l = 0; l < n; l++) s += u[l] * u[l];
        const double len = sqrt(s);
        if (!(len > 0.0) || !isfinite(len)) return j;
        for (int l = 0; l < n; l++) u[l] /= len;
        r[j] = len;
    }
    return -1;
}

/* The renormalisation: the k columns U made orthonormal, r the growth of each.  Where the
 * neutral direction ê is kept out (project), it is the first column of the QR: each of the
 * first min(k, n − 1) columns loses its ê component first, and with k = n the last column
 * is ê itself, its growth 1 (exponent 0) by construction. */
static int renormalise(const extended *e, double *U, double *r)
{
    const int n = e->n, k = e->k;
    if (!e->project) return orthonormalise(n, k, U, r);
    const int km = k < n ? k : n - 1;
    for (int j = 0; j < km; j++) {
        double *u = U + (size_t)j * n, d = 0.0;
        for (int l = 0; l < n; l++) d += e->e_hat[l] * u[l];
        for (int l = 0; l < n; l++) u[l] -= d * e->e_hat[l];
    }
    const int lost = orthonormalise(n, km, U, r);
    if (km < k) {
        memcpy(U + (size_t)km * n, e->e_hat, (size_t)n * sizeof *U);
        r[km] = 1.0;
    }
    return lost;
}

/* Pseudo-random numbers from fixed seeds (Marsaglia's xorshift64): runs repeat. */
static uint64_t xorshift64(uint64_t *x)
{
    *x ^= *x << 13;
    *x ^= *x >> 7;
    *x ^= *x << 17;
    return *x;
}

/* The tangent vectors' start: k orthonormal vectors of fixed pseudo-random entries.  Unit
 * vectors e_1 … e_k would be a poor start: a direction of the dominant subspace nearly
 * orthogonal to all of them is reached only after a long alignment, which biases the
 * average. */
static void start_vectors(int n, int k, double *U)
{
    uint64_t x = 0x9e3779b97f4a7c15u;
    for (int i = 0; i < n * k; i++)
        U[i] = (double)(xorshift64(&x) >> 11) / 9007199254740992.0 - 0.5; /* uniform in [−0.5, 0.5) */
    double r[LYAP_MAX_DIM];
    (void)orthonormalise(n, k, U, r); /* independent with probability one */
}

/* The sides changed: the system is told, and a piece without the neutral direction ends
 * its projection (at the next renormalisation). */
static void sides_now(extended *e)
{
    const lyap_system *sys = e->sys;
    if (sys->sides_changed) sys->sides_changed(sys->user, e->side);
    double dummy[LYAP_MAX_DIM];
    if (e->project && !sys->neutral(sys->user, e->sides, dummy)) e->broken = 1;
}

/* Integrate the extended system from the current time to t_to, stopping at the system's
 * breaks in time and restarting after each with the next piece entered. */
static gs_status advance_to(ode_integrator *ode, extended *e, double t_to, double *y, char *err, size_t errlen)
{
    const lyap_system *sys = e->sys;
    for (;;) {
        const double t = ode_time(ode);
        const double brk = sys->next_break ? sys->next_break(sys->user, t) : INFINITY;
        const double stop = brk < t_to ? brk : t_to;
        int dirs[LYAP_MAX_SWITCHES] = {0};
        gs_status st = ode_advance(ode, stop, y, dirs, err, errlen);
        if (st != GS_OK) return st;
        int crossed = 0;
        for (int i = 0; i < LYAP_MAX_SWITCHES; i++)
            if (dirs[i]) {
                /* the crossing functions change side (also at a stop, for a crossing
                 * nothing located), a new piece starts */
                e->side[i] = dirs[i] > 0 ? 1 : -1;
                crossed = 1;
            }
        if (crossed) sides_now(e);
        if (ode_time(ode) < stop) {
            /* a located switch */
            e->located++;
            if ((st = ode_reset(ode, y, err, errlen)) != GS_OK) return st;
            continue;
        }
        if (stop < t_to || brk == t_to) {
            /* a jump of f in t: the next piece starts here */
            if (sys->enter_piece) sys->enter_piece(sys->user, stop, sys->next_break(sys->user, stop));
            if ((st = ode_reset(ode, y, err, errlen)) != GS_OK) return st;
        }
        if (stop >= t_to) return GS_OK;
    }
}

/* The options and the system checked before anything is allocated. */
static gs_status check_run(const lyap_system *sys, const lyap_options *opt, char *err, size_t errlen)
{
    const int n = sys->n, k = opt->k;
    if (n < 1 || n > LYAP_MAX_DIM)
        return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov: dimension %d is not in 1 … %d", n, LYAP_MAX_DIM);
    if (k < 0 || k > n) return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov: %d exponents of a %d-dimensional system", k, n);
    if (!(opt->interval > 0.0) || !isfinite(opt->interval))
        return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov: renormalisation interval %g is not positive", opt->interval);
    if (opt->intervals < 2 || opt->discard < 0)
        return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov: %ld intervals averaged (at least 2), %ld discarded",
                       opt->intervals, opt->discard);
    if (opt->blocks < 2 || opt->blocks > opt->intervals)
        return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov: %d blocks for %ld intervals (2 … intervals)", opt->blocks,
                       opt->intervals);
    if (!(opt->err_abs >= 0.0) || !(opt->err_rel >= 0.0))
        return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov: error target %g + %g |lambda_1| is not positive",
                       opt->err_abs, opt->err_rel);
    if (k > 0 && !sys->jacobian && !sys->tangent)
        return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov: the system has no Jacobian");
    if (sys->nswitch < 0 || sys->nswitch > LYAP_MAX_SWITCHES || (sys->nswitch > 0 && !sys->switches))
        return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov: %d switching functions (0 … %d, with a function)",
                       sys->nswitch, LYAP_MAX_SWITCHES);
    for (int i = 0; i < n; i++)
        if (sys->scale && !(sys->scale[i] > 0.0))
            return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov: scale %d is not positive", i);
    if (k > 0 && !(opt->tangent_atol > 0.0))
        return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov: tangent_atol %g is not positive", opt->tangent_atol);
    if (opt->check_every < 0 || opt->check_every > opt->intervals || (opt->check_every > 0 && !(opt->check_factor > 1.0)))
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "lyapunov: one interval checked in %ld of %ld, %g times tighter (0 … intervals, > 1)",
                       opt->check_every, opt->intervals, opt->check_factor);
    return GS_OK;
}

/* The extended system's scales, repeated for the k vectors. */
static void extended_init(extended *e, const lyap_system *sys, int k)
{
    const int n = sys->n;
    *e = (extended){.sys = sys, .n = n, .k = k};
    for (int i = 0; i < n; i++) {
        e->scale[i] = sys->scale ? sys->scale[i] : 1.0;
        e->inv_scale[i] = 1.0 / e->scale[i];
    }
    for (int j = 0; j < k; j++)
        for (int i = 0; i < n; i++) {
            e->scale_k[j * n + i] = e->scale[i];
            e->inv_scale_k[j * n + i] = e->inv_scale[i];
        }
}

/* The sides of the nswitch switching functions at the start (a function exactly at zero
 * counts as positive), handed to the system; and whether the start's piece has the neutral
 * direction — then it is kept out (e->project) with its unit vector in the scaled units. */
static gs_status start_sides(extended *e, int nswitch, double t0, const double *y, char *err, size_t errlen)
{
    const lyap_system *sys = e->sys;
    if (nswitch > 0) {
        double g[LYAP_MAX_SWITCHES];
        if (sys->switches(sys->user, t0, y, g))
            return gs_fail(err, errlen, GS_ERR_INTERNAL, "lyapunov: the switching functions failed at t = %.9g", t0);
        for (int i = 0; i < nswitch; i++) e->side[i] = g[i] >= 0 ? 1 : -1;
        e->sides = e->side;
        if (sys->sides_changed) sys->sides_changed(sys->user, e->side);
    }
    double v[LYAP_MAX_DIM], len = 0.0;
    if (e->k == 0 || !sys->neutral || !sys->neutral(sys->user, e->sides, v)) return GS_OK;
    for (int i = 0; i < e->n; i++) {
        e->e_hat[i] = v[i] * e->inv_scale[i];
        len += e->e_hat[i] * e->e_hat[i];
    }
    len = sqrt(len);
    if (!(len > 0.0) || !isfinite(len))
        return gs_fail(err, errlen, GS_ERR_INTERNAL, "lyapunov: the neutral direction has no length");
    for (int i = 0; i < e->n; i++) e->e_hat[i] /= len;
    e->project = 1;
    return GS_OK;
}

/* The growth of the averaged intervals in blocks of b intervals (lyap_options): the sums of
 * the logarithms of R's diagonal per complete block, and of the block being filled. */
typedef struct {
    int k, nb_min;
    long b0, b;               /* intervals per block: at the start, now */
    long filling;             /* intervals in the block being filled */
    int nb;                   /* complete blocks, < 2 nb_min */
    long averaged;            /* intervals in the complete blocks */
    double cur[LYAP_MAX_DIM];
    double *block_sum;        /* block_sum[b * k + j], 2 nb_min rows */
} lyap_accumulator;

static void accumulator_reset(lyap_accumulator *acc)
{
    acc->b = acc->b0;
    acc->filling = 0;
    acc->nb = 0;
    acc->averaged = 0;
    memset(acc->cur, 0, sizeof acc->cur);
}

/* One averaged interval; 1 when it completes a block. */
static int accumulate(lyap_accumulator *acc, const double *r)
{
    const int k = acc->k;
    for (int j = 0; j < k; j++) acc->cur[j] += log(r[j]);
    if (++acc->filling < acc->b) return 0;
    memcpy(acc->block_sum + (size_t)acc->nb * k, acc->cur, (size_t)k * sizeof *acc->cur);
    memset(acc->cur, 0, sizeof acc->cur);
    acc->filling = 0;
    acc->averaged += acc->b;
    if (++acc->nb == 2 * acc->nb_min) {
        /* pairs into blocks twice as long: fewer, longer, nearly independent blocks */
        for (int i = 0; i < acc->nb_min; i++)
            for (int j = 0; j < k; j++)
                acc->block_sum[(size_t)i * k + j] =
                    acc->block_sum[(size_t)(2 * i) * k + j] + acc->block_sum[(size_t)(2 * i + 1) * k + j];
        acc->nb = acc->nb_min;
        acc->b *= 2;
    }
    return 1;
}

/* Exponent j (the time average over the complete blocks) and the standard error of its
 * block means. */
static void exponent(const lyap_accumulator *acc, double interval, int j, double *lambda, double *error)
{
    const int k = acc->k, nb = acc->nb;
    const double block_t = (double)acc->b * interval;
    double mean = 0.0, ss = 0.0;
    for (int i = 0; i < nb; i++) mean += acc->block_sum[(size_t)i * k + j] / block_t;
    mean /= nb;
    for (int i = 0; i < nb; i++) {
        const double d = acc->block_sum[(size_t)i * k + j] / block_t - mean;
        ss += d * d;
    }
    *lambda = mean;
    *error = nb > 1 ? sqrt(ss / (nb - 1) / nb) : INFINITY;
}

/* Whether the averaging is done after a completed block (lyap_options): the minimum
 * reached, and the first exponent's error within its target, or the cap. */
static int averaged_enough(const lyap_accumulator *acc, const lyap_options *opt)
{
    if (acc->averaged < opt->intervals) return 0;
    if (acc->averaged >= opt->max_intervals || (opt->err_abs <= 0.0 && opt->err_rel <= 0.0)) return 1;
    if (acc->nb < 2) return 0;
    double lambda, error;
    exponent(acc, opt->interval, 0, &lambda, &error);
    if (opt->enough && opt->enough(opt->ctx, lambda, error)) return 1;
    return error <= fmax(opt->err_abs, opt->err_rel * fabs(lambda));
}

/* The tolerance's share of the error, from renormalisation intervals integrated a second
 * time at tighter tolerances from the same start (state and vectors): the differences d of
 * the logarithms of R's diagonal between the two.  Their mean over the intervals checked,
 * per unit time, is the bias the tolerance puts into each exponent; the spread gives the
 * uncertainty of that estimate.  One interval is checked in each group of check_every
 * averaged ones, at a pseudo-random place in it; the groups count from the average's start,
 * so that a run of any length has its checks spread over the whole of it. */
typedef struct {
    ode_integrator *ode;
    extended e;
    double *Y, *atol;         /* the second integration's vector and absolute tolerances */
    double r[LYAP_MAX_DIM];   /* its R diagonal over the interval being checked */
    long every;               /* averaged intervals per group */
    long next;                /* the next one checked (index among the averaged intervals) */
    int done;
    ode_stats stats;          /* the cost of the checks so far */
    uint64_t rng;             /* where in its group each falls (fixed seed: runs repeat) */
    double sum[LYAP_MAX_DIM], sum2[LYAP_MAX_DIM];
} tolerance_check;

/* The averaged interval that group g checks. */
static long check_pick(tolerance_check *tc, long g)
{
    return g * tc->every + (long)(xorshift64(&tc->rng) % (uint64_t)tc->every);
}

/* No checks yet (the average starts, or starts again). */
static void check_reset(tolerance_check *tc)
{
    tc->done = 0;
    memset(tc->sum, 0, sizeof tc->sum);
    memset(tc->sum2, 0, sizeof tc->sum2);
    tc->next = check_pick(tc, 0);
}

/* The exponents (time averages), the standard errors of their block means, and the
 * tolerance's share (tc, may be NULL); error combines the two. */
static void finish(const lyap_accumulator *acc, const tolerance_check *tc, const lyap_options *opt, double t_start,
                   double t_end, lyap_result *res)
{
    res->k = acc->k;
    res->blocks = acc->nb;
    res->intervals = acc->averaged;
    res->checks = tc ? tc->done : 0;
    res->t_start = t_start;
    res->t_end = t_end;
    for (int j = 0; j < acc->k; j++) {
        exponent(acc, opt->interval, j, &res->lambda[j], &res->stat_error[j]);
        res->sum += res->lambda[j];
        if (res->checks > 0) {
            const double m = res->checks, bias = tc->sum[j] / m;
            const double var = m > 1 ? fmax(tc->sum2[j] - m * bias * bias, 0.0) / (m - 1) : bias * bias;
            res->tol_error[j] = sqrt(bias * bias + var / m) / opt->interval;
        }
        res->error[j] = hypot(res->stat_error[j], res->tol_error[j]);
    }
}

/* Start ode on the extended system e at (t0, Y), its sides already set (start_sides), with
 * every tolerance divided by tighter (1: the run's own): the root functions, with rates
 * their rates (contacts shorter than a step found), the first smooth piece.  The flow
 * without renormalisation (lyap_flow_run, shooting's monodromy) starts without the rates:
 * with them the continuation of the b_b = 0, τ = 0 period-1 branch turned back at the
 * grazing at 893.22 r/min and never reached its doublings (test_shoot_slow). */
static gs_status start_extended(ode_integrator *ode, extended *e, const lyap_options *opt, double tighter, int rates,
                                double t0, const double *Y, double *atol, char *err, size_t errlen)
{
    const lyap_system *sys = e->sys;
    const int n = e->n, N = n * (e->k + 1);
    for (int i = 0; i < n; i++) atol[i] = sys->atol[i] / tighter;
    for (int i = n; i < N; i++) atol[i] = opt->tangent_atol / tighter;
    const int nswitch = e->sides ? sys->nswitch : 0;
    gs_status st = ode_start(ode, extended_rhs, e, opt->erk_table, opt->rtol / tighter, atol, opt->max_steps, nswitch,
                             nswitch ? switch_functions : NULL, t0, Y, err, errlen);
    if (st == GS_OK && nswitch && rates && sys->switch_rates) st = ode_set_root_rates(ode, switch_rates, err, errlen);
    if (st == GS_OK && sys->enter_piece)
        sys->enter_piece(sys->user, t0, sys->next_break ? sys->next_break(sys->user, t0) : INFINITY);
    return st;
}

static void add_stats(ode_stats *sum, const ode_stats *s)
{
    sum->steps += s->steps;
    sum->rejected += s->rejected;
    sum->rhs_evals += s->rhs_evals;
    sum->restarts += s->restarts;
    sum->brief += s->brief;
    sum->unlocated += s->unlocated;
}

/* The interval [t_a, t_b] integrated a second time, at the tighter tolerances, from the
 * main integration's start Y (state and orthonormal vectors), with the main integration's
 * neutral direction kept out as it is there: its R diagonal into tc->r.  The system's
 * per-piece state (sides, the piece in time) is the main integration's again afterwards. */
static gs_status check_interval(tolerance_check *tc, const extended *main_e, const lyap_options *opt, double t_a,
                                double t_b, const double *Y, char *err, size_t errlen)
{
    const lyap_system *sys = main_e->sys;
    const int n = main_e->n, k = main_e->k;
    memcpy(tc->Y, Y, (size_t)n * (k + 1) * sizeof *Y);
    extended_init(&tc->e, sys, k);
    gs_status st = start_sides(&tc->e, sys->nswitch, t_a, tc->Y, err, errlen);
    tc->e.project = main_e->project;
    memcpy(tc->e.e_hat, main_e->e_hat, sizeof tc->e.e_hat);
    if (st == GS_OK) st = start_extended(tc->ode, &tc->e, opt, opt->check_factor, 1, t_a, tc->Y, tc->atol, err, errlen);
    if (st == GS_OK) st = advance_to(tc->ode, &tc->e, t_b, tc->Y, err, errlen);
    ode_stats cs;
    ode_get_stats(tc->ode, &cs); /* each start counts from zero */
    cs.brief = cs.unlocated = 0; /* the main integration's switches are the ones reported */
    add_stats(&tc->stats, &cs);
    if (st == GS_OK && renormalise(&tc->e, tc->Y + n, tc->r) >= 0)
        st = gs_fail(err, errlen, GS_ERR_NAN, "lyapunov: a tangent vector collapsed at t = %.9g (tolerance check)", t_b);
    if (main_e->sides && sys->sides_changed) sys->sides_changed(sys->user, main_e->side);
    if (sys->enter_piece) sys->enter_piece(sys->user, t_a, sys->next_break ? sys->next_break(sys->user, t_a) : INFINITY);
    return st;
}

/* The renormalisation intervals: advance, orthonormalise, restart; average the growth of
 * those after the discarded ones, until averaged_enough; the intervals tc picks (may be
 * NULL) are also checked.  Should the neutral direction break on a piece, its projection
 * ends and the average (and its checks) starts again (with a discard: the vectors align in
 * the whole space). */
static gs_status integrate_intervals(ode_integrator *ode, extended *e, const lyap_options *opt, double t0, double *Y,
                                     lyap_accumulator *acc, tolerance_check *tc, lyap_result *res, char *err,
                                     size_t errlen)
{
    const int n = e->n, k = e->k;
    long discard_left = opt->discard;
    double t_start = t0 + (double)opt->discard * opt->interval;
    for (long i = 1;; i++) {
        /* interval ends from their index: no drift of the renormalisation times */
        const double t_i = t0 + (double)i * opt->interval;
        /* checked: to be averaged, and tc's pick */
        const int checked = tc && discard_left == 0 && acc->averaged + acc->filling == tc->next;
        gs_status st = GS_OK;
        if (checked && (st = check_interval(tc, e, opt, t_i - opt->interval, t_i, Y, err, errlen)) != GS_OK) return st;
        if ((st = advance_to(ode, e, t_i, Y, err, errlen)) != GS_OK) return st;
        if (opt->on_interval) opt->on_interval(opt->ctx, t_i, Y);
        if (k == 0) {
            if (i >= opt->discard + opt->intervals) {
                finish(acc, NULL, opt, t_start, t_i, res);
                return GS_OK;
            }
            continue;
        }
        if (e->project && e->broken) {
            e->project = 0;
            res->restarted = 1;
            accumulator_reset(acc);
            if (tc) check_reset(tc);
            discard_left = opt->discard + 1; /* this interval too */
            t_start = t_i + (double)opt->discard * opt->interval;
        }
        double r[LYAP_MAX_DIM];
        const int lost = renormalise(e, Y + n, r);
        if (lost >= 0)
            return gs_fail(err, errlen, GS_ERR_NAN, "lyapunov: tangent vector %d collapsed at t = %.9g", lost + 1, t_i);
        if ((st = ode_reset(ode, Y, err, errlen)) != GS_OK) return st;
        if (discard_left > 0) {
            discard_left--;
            continue;
        }
        if (checked) {
            for (int j = 0; j < k; j++) {
                const double d = log(r[j]) - log(tc->r[j]);
                tc->sum[j] += d;
                tc->sum2[j] += d * d;
            }
            tc->done++;
            tc->next = check_pick(tc, tc->next / tc->every + 1);
        }
        if (accumulate(acc, r) && averaged_enough(acc, opt)) {
            finish(acc, tc, opt, t_start, t_i, res);
            return GS_OK;
        }
    }
}

gs_status lyapunov_run(const lyap_system *sys, const lyap_options *opt, double t0, double *y, lyap_result *res,
                       char *err, size_t errlen)
{
    memset(res, 0, sizeof *res);
    gs_status st = check_run(sys, opt, err, errlen);
    if (st != GS_OK) return st;
    const int n = sys->n, k = opt->k;
    const int checking = k > 0 && opt->check_every > 0;
    extended e;
    extended_init(&e, sys, k);
    const int N = n * (k + 1);
    /* Y, atol, the block sums; then the check's Y and atol */
    double *Y = calloc((size_t)N * 4 + (size_t)opt->blocks * 2 * (size_t)(k + 1), sizeof *Y);
    if (!Y) return gs_fail(err, errlen, GS_ERR_NOMEM, "lyapunov: out of memory");
    double *atol = Y + N;
    const long b0 = opt->intervals / opt->blocks;
    lyap_accumulator acc = {.k = k, .nb_min = opt->blocks, .b0 = b0 > 0 ? b0 : 1, .block_sum = atol + N};
    accumulator_reset(&acc);
    tolerance_check tc = {.Y = acc.block_sum + (size_t)opt->blocks * 2 * (size_t)(k + 1), .every = opt->check_every,
                          .rng = 0x2545f4914f6cdd1du};
    tc.atol = tc.Y + N;
    memcpy(Y, y, (size_t)n * sizeof *y);

    ode_integrator *ode = NULL;
    /* the switches matter to the tangent vectors only: the state alone (k = 0) steps across */
    if ((st = start_sides(&e, k > 0 ? sys->nswitch : 0, t0, Y, err, errlen)) != GS_OK) goto done;
    start_vectors(n, k, Y + n);
    if (e.project) {
        double r[LYAP_MAX_DIM];
        (void)renormalise(&e, Y + n, r); /* the start in the quotient, independent with probability one */
    }
    res->neutral = e.project;
    if ((st = ode_create(&ode, N, err, errlen)) != GS_OK) goto done;
    if (checking) {
        if ((st = ode_create(&tc.ode, N, err, errlen)) != GS_OK) goto done;
        check_reset(&tc);
    }
    if ((st = start_extended(ode, &e, opt, 1.0, 1, t0, Y, atol, err, errlen)) != GS_OK) goto done;
    if ((st = integrate_intervals(ode, &e, opt, t0, Y, &acc, checking ? &tc : NULL, res, err, errlen)) != GS_OK)
        goto done;
    res->neutral = e.project;
    memcpy(y, Y, (size_t)n * sizeof *y);
done:
    if (ode) ode_get_stats(ode, &res->stats);
    res->switches = e.located;
    res->brief = res->stats.brief;
    res->unlocated = res->stats.unlocated;
    add_stats(&res->stats, &tc.stats);
    ode_free(tc.ode);
    ode_free(ode);
    free(Y);
    return st;
}

/* ---- the flow without renormalisation ---- */

struct lyap_flow {
    int n, k;
    ode_integrator *ode;     /* of n (k + 1) */
    double *Y, *atol;        /* n (k + 1) each */
};

gs_status lyap_flow_create(lyap_flow **out, int n, int k, char *err, size_t errlen)
{
    *out = NULL;
    if (n < 1 || n > LYAP_MAX_DIM || k < 0 || k > n)
        return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov flow: %d vectors of a %d-dimensional system", k, n);
    lyap_flow *f = calloc(1, sizeof *f);
    const size_t N = (size_t)n * (size_t)(k + 1);
    if (!f || !(f->Y = calloc(2 * N, sizeof *f->Y))) {
        free(f);
        return gs_fail(err, errlen, GS_ERR_NOMEM, "lyapunov flow: out of memory");
    }
    f->n = n;
    f->k = k;
    f->atol = f->Y + N;
    gs_status st = ode_create(&f->ode, (int)N, err, errlen);
    if (st != GS_OK) {
        lyap_flow_free(f);
        return st;
    }
    *out = f;
    return GS_OK;
}

void lyap_flow_free(lyap_flow *f)
{
    if (!f) return;
    ode_free(f->ode);
    free(f->Y);
    free(f);
}

gs_status lyap_flow_run(lyap_flow *f, const lyap_system *sys, const lyap_options *opt, double t0, double t1,
                        double *y, double *V, lyap_flow_stats *stats, char *err, size_t errlen)
{
    const int n = f->n, k = f->k;
    if (sys->n != n) return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov flow: a %d-state system on a flow of %d", sys->n, n);
    if (!(t1 > t0)) return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov flow: the end %.17g is not after the start %.17g", t1, t0);
    const lyap_options o = {.k = k, .interval = t1 - t0, .intervals = 2, .blocks = 2, .rtol = opt->rtol,
                            .tangent_atol = k > 0 ? opt->tangent_atol : 1.0, .erk_table = opt->erk_table,
                            .max_steps = opt->max_steps};
    gs_status st = check_run(sys, &o, err, errlen);
    if (st != GS_OK) return st;
    extended e;
    extended_init(&e, sys, k);
    double *Y = f->Y, *atol = f->atol;
    memcpy(Y, y, (size_t)n * sizeof *y);
    for (int i = 0; i < n * k; i++) Y[n + i] = V[i] * e.inv_scale_k[i];
    /* as lyapunov_run: the switches matter to the tangent vectors only */
    if ((st = start_sides(&e, k > 0 ? sys->nswitch : 0, t0, Y, err, errlen)) != GS_OK) return st;
    if ((st = start_extended(f->ode, &e, &o, 1.0, 0, t0, Y, atol, err, errlen)) != GS_OK) return st;
    st = advance_to(f->ode, &e, t1, Y, err, errlen);
    if (stats) {
        ode_stats s1;
        ode_get_stats(f->ode, &s1);
        add_stats(&stats->stats, &s1);
        stats->switches += e.located;
    }
    if (st != GS_OK) return st;
    memcpy(y, Y, (size_t)n * sizeof *y);
    for (int i = 0; i < n * k; i++) V[i] = Y[n + i] * e.scale_k[i];
    return GS_OK;
}

/* ---- the gear model through it ---- */

typedef struct {
    gear_model m;
    int hold;        /* rectangular shape: k_m held per piece, as integ.c holds it */
    double k_piece;  /* the current piece's k_m */
    signed char br[MODEL_BRANCHES]; /* the dead zones' branches on the current piece */
    /* the stroboscope of lyap_gear_options.strobe: every `per` intervals */
    const lyap_gear_options *gopt;
    long per, ends;
} gear_system;

static int gear_rhs(void *user, double t, const double *y, const signed char *side, double *dy)
{
    (void)side; /* the state sees the true dead zones: f is continuous across every switch */
    const gear_system *g = user;
    if (g->hold)
        model_rhs_k(&g->m, t, g->k_piece, y, dy);
    else
        model_rhs(&g->m, t, y, dy);
    return 0;
}

static int gear_jacobian(void *user, double t, const double *y, const signed char *side, double *J)
{
    const gear_system *g = user;
    model_state_jacobian_k(&g->m, t, g->hold ? g->k_piece : model_mesh_stiffness(&g->m, t), side ? g->br : NULL, y, J);
    return 0;
}

static int gear_tangent(void *user, double t, const double *y, const signed char *side, int k, const double *V,
                        double *W)
{
    const gear_system *g = user;
    model_tangent_k(&g->m, t, g->hold ? g->k_piece : model_mesh_stiffness(&g->m, t), side ? g->br : NULL, y, k, V, W);
    return 0;
}

static void gear_sides_changed(void *user, const signed char *side)
{
    gear_system *g = user;
    model_branches_from_sides(&g->m, side, g->br);
}

/* MODEL.md §12: while both axial bearings are inside their clearance (b_b > 0, branch 0),
 * no spring holds the pair's common axial position — shifting z_p and z_g alike changes no
 * deflection and no force (δ_z holds z_p − z_g), so J (1 on z_p and z_g, 0 elsewhere) = 0. */
static int gear_neutral(void *user, const signed char *side, double *e)
{
    const gear_system *g = user;
    if (!side || !(g->m.p.bearing_clearance > 0.0) || g->br[Q_ZP] != 0 || g->br[Q_ZG] != 0) return 0;
    for (int i = 0; i < MODEL_NSTATE; i++) e[i] = 0.0;
    e[Q_ZP] = e[Q_ZG] = 1.0;
    return 1;
}

static void gear_interval(void *ctx, double t, const double *y)
{
    gear_system *g = ctx;
    if (++g->ends % g->per == 0) g->gopt->strobe(g->gopt->strobe_ctx, t, y);
}

static int gear_enough(void *ctx, double lambda1, double err1)
{
    const gear_system *g = ctx;
    return g->gopt->enough(g->gopt->enough_ctx, lambda1, err1);
}

static int gear_switches(void *user, double t, const double *y, double *g)
{
    const gear_system *gs = user;
    model_switch_functions(&gs->m, t, y, g);
    return 0;
}

static int gear_switch_rates(void *user, double t, const double *y, double *dg)
{
    const gear_system *gs = user;
    model_switch_rates(&gs->m, t, y, dg);
    return 0;
}

static double gear_next_break(void *user, double t)
{
    const gear_system *g = user;
    return model_next_stiffness_jump(&g->m, t);
}

static void gear_enter_piece(void *user, double t0, double t1)
{
    gear_system *g = user;
    /* the middle of the piece is safely away from rounding at either jump */
    g->k_piece = model_mesh_stiffness(&g->m, 0.5 * (t0 + t1));
}

/* The job's tolerances (tolerance.h: scaled per state, or the user's atol_um); the tangent
 * space in the units of the state, so that unit tangent vectors weigh displacements and
 * velocities alike. */
static void gear_tolerances(const gear_system *g, const gs_config *cfg, double *atol, double *scale)
{
    tolerance_absolute(&g->m, &cfg->run, atol);
    for (int i = 0; i < MODEL_DOF; i++) {
        scale[i] = 1.0;
        scale[MODEL_DOF + i] = g->m.d.omega_m;
    }
}

/* The schedule: renormalised every mesh period (the spread of the exponents times the
 * interval stays a few units, far from what Gram–Schmidt would lose to rounding), one
 * stroboscopic period discarded to align, then whole stroboscopic periods averaged: at least
 * max(periods, min_s / P), on to the error target up to max(max_s / P, that). */
static gs_status gear_schedule(const gs_config *cfg, const gear_derived *d, const lyap_gear_options *gopt,
                               lyap_options *opt, long *per_out, char *err, size_t errlen)
{
    const double P = run_poincare_period(&cfg->run, d);
    const long per = lround(P / d->mesh_period);
    if (per < 1 || fabs((double)per * d->mesh_period - P) > 1e-9 * P)
        return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov: the stroboscopic period %.9g s is not a whole number of mesh periods", P);
    if (lround(gopt->periods) < 2) return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov_periods: %g is below 2", gopt->periods);
    const long periods = (long)fmax((double)lround(gopt->periods), ceil(gopt->min_s / P - 1e-9));
    const long max_periods = (long)fmax((double)periods, ceil(gopt->max_s / P - 1e-9));
    const int adapts = max_periods > periods && (gopt->err_abs > 0 || gopt->err_rel > 0);
    const int blocks = gopt->blocks > 0 ? gopt->blocks : adapts ? LYAP_GEAR_BLOCKS : (periods < 5 ? (int)periods : 5);
    *per_out = per;
    *opt = (lyap_options){
        .k = gopt->k,
        .interval = d->mesh_period,
        .discard = per,
        .intervals = periods * per,
        .blocks = blocks,
        .max_intervals = max_periods * per,
        .err_abs = gopt->err_abs,
        .err_rel = gopt->err_rel,
        .rtol = cfg->run.rtol,
        .tangent_atol = gopt->tangent_atol > 0 ? gopt->tangent_atol : cfg->run.rtol,
        .erk_table = cfg->run.erk_table,
        .max_steps = cfg->run.max_steps,
    };
    if (gopt->check_every >= 0 && opt->k > 0) {
        const long every = gopt->check_every > 0 ? gopt->check_every : LYAP_GEAR_CHECK_EVERY;
        opt->check_every = every < opt->intervals ? every : opt->intervals;
        opt->check_factor = LYAP_GEAR_CHECK_FACTOR;
    }
    return GS_OK;
}

/* The gear model as a lyap_system (the neutral direction named unless full_space). */
static lyap_system gear_lyap_system(gear_system *g, const double *atol, const double *scale, int full_space)
{
    return (lyap_system){
        .n = MODEL_NSTATE,
        .nswitch = model_switch_count(&g->m),
        .switches = gear_switches,
        .switch_rates = gear_switch_rates,
        .sides_changed = gear_sides_changed,
        .rhs = gear_rhs,
        .jacobian = gear_jacobian,
        .tangent = gear_tangent,
        .next_break = g->hold ? gear_next_break : NULL,
        .enter_piece = g->hold ? gear_enter_piece : NULL,
        .neutral = full_space ? NULL : gear_neutral,
        .user = g,
        .atol = atol,
        .scale = scale,
    };
}

gs_status lyapunov_gear(const gs_config *cfg, const lyap_gear_options *gopt, double t0, const double *s0,
                        double *s_final, lyap_result *res, char *err, size_t errlen)
{
    gear_system *g = calloc(1, sizeof *g);
    if (!g) return gs_fail(err, errlen, GS_ERR_NOMEM, "lyapunov: out of memory");
    gs_status st = model_init(&g->m, &cfg->model, err, errlen);
    lyap_options opt;
    if (st == GS_OK) st = gear_schedule(cfg, &g->m.d, gopt, &opt, &g->per, err, errlen);
    if (st != GS_OK) {
        free(g);
        return st;
    }
    g->hold = cfg->model.mesh_k_shape == MESH_K_RECTANGULAR;
    double atol[MODEL_NSTATE], scale[MODEL_NSTATE];
    gear_tolerances(g, cfg, atol, scale);
    const lyap_system sys = gear_lyap_system(g, atol, scale, gopt->full_space);
    g->gopt = gopt;
    opt.ctx = g;
    if (gopt->strobe) opt.on_interval = gear_interval;
    if (gopt->enough) opt.enough = gear_enough;
    double y[MODEL_NSTATE];
    if (s0)
        memcpy(y, s0, sizeof y);
    else
        memset(y, 0, sizeof y);
    st = lyapunov_run(&sys, &opt, t0, y, res, err, errlen);
    if (st == GS_OK && s_final) memcpy(s_final, y, sizeof y);
    free(g);
    return st;
}

/* ---- the gear model's flow ---- */

struct lyap_gear_flow {
    gear_system g;
    lyap_flow *flow;
    lyap_system sys;
    lyap_options opt;
    double atol[MODEL_NSTATE], scale[MODEL_NSTATE];
    int configured;
};

gs_status lyap_gear_flow_create(lyap_gear_flow **out, int k, char *err, size_t errlen)
{
    *out = NULL;
    lyap_gear_flow *f = calloc(1, sizeof *f);
    if (!f) return gs_fail(err, errlen, GS_ERR_NOMEM, "lyapunov flow: out of memory");
    gs_status st = lyap_flow_create(&f->flow, MODEL_NSTATE, k, err, errlen);
    if (st != GS_OK) {
        free(f);
        return st;
    }
    *out = f;
    return GS_OK;
}

void lyap_gear_flow_free(lyap_gear_flow *f)
{
    if (!f) return;
    lyap_flow_free(f->flow);
    free(f);
}

gs_status lyap_gear_flow_configure(lyap_gear_flow *f, const gs_config *cfg, char *err, size_t errlen)
{
    f->configured = 0;
    gear_system *g = &f->g;
    gs_status st = model_init(&g->m, &cfg->model, err, errlen);
    if (st != GS_OK) return st;
    g->hold = cfg->model.mesh_k_shape == MESH_K_RECTANGULAR;
    gear_tolerances(g, cfg, f->atol, f->scale);
    /* the whole tangent space: the monodromy matrix (shoot borders the neutral pair itself) */
    f->sys = gear_lyap_system(g, f->atol, f->scale, 1);
    f->opt = (lyap_options){.rtol = cfg->run.rtol, .tangent_atol = cfg->run.rtol, .erk_table = cfg->run.erk_table,
                            .max_steps = cfg->run.max_steps};
    f->configured = 1;
    return GS_OK;
}

const gear_model *lyap_gear_flow_model(const lyap_gear_flow *f) { return &f->g.m; }

gs_status lyap_gear_flow_run(lyap_gear_flow *f, double t0, double t1, double *s, double *Phi, lyap_flow_stats *stats,
                             char *err, size_t errlen)
{
    if (!f->configured) return gs_fail(err, errlen, GS_ERR_INTERNAL, "lyapunov flow: no model configured");
    return lyap_flow_run(f->flow, &f->sys, &f->opt, t0, t1, s, Phi, stats, err, errlen);
}
