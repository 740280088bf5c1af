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
        if (crossed && sys->sides_changed) sys->sides_changed(sys->user, e->side);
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
    if (k > 0 && !sys->jacobian && !sys->tangent)
        return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov: the system has no Jacobian");
    if (sys->nswitch < 0 || sys->nswitch > LYAP_MAX_SWITCHES || (sys->nswitch > 0 && !sys->switches))
        return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov: %d switching functions (0 … %d, with a function)",
                       sys->nswitch, LYAP_MAX_SWITCHES);
    for (int i = 0; i < n; i++)
        if (sys->scale && !(sys->scale[i] > 0.0))
            return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov: scale %d is not positive", i);
    if (opt->checks < 0 || opt->checks > opt->intervals || (opt->checks > 0 && !(opt->check_factor > 1.0)))
        return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov: %d intervals checked of %ld, %g times tighter (0 … intervals, > 1)",
                       opt->checks, opt->intervals, opt->check_factor);
    if (k > 0 && !(opt->tangent_atol > 0.0))
        return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov: tangent_atol %g is not positive", opt->tangent_atol);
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
 * counts as positive), handed to the system. */
static gs_status start_sides(extended *e, int nswitch, double t0, const double *y, char *err, size_t errlen)
{
    const lyap_system *sys = e->sys;
    if (nswitch == 0) return GS_OK;
    double g[LYAP_MAX_SWITCHES];
    if (sys->switches(sys->user, t0, y, g))
        return gs_fail(err, errlen, GS_ERR_INTERNAL, "lyapunov: the switching functions failed at t = %.9g", t0);
    for (int i = 0; i < nswitch; i++) e->side[i] = g[i] >= 0 ? 1 : -1;
    e->sides = e->side;
    if (sys->sides_changed) sys->sides_changed(sys->user, e->side);
    return GS_OK;
}

/* Block sums of the logarithms of R's diagonal over the averaged intervals. */
typedef struct {
    int k, blocks;
    long intervals;
    double total[LYAP_MAX_DIM];
    double *block_sum;        /* block_sum[b * k + j] */
    long *block_count;
} lyap_accumulator;

static void accumulate(lyap_accumulator *acc, long a, const double *r)
{
    const long b = a * acc->blocks / acc->intervals;
    acc->block_count[b]++;
    for (int j = 0; j < acc->k; j++) {
        const double g = log(r[j]);
        acc->total[j] += g;
        acc->block_sum[b * acc->k + j] += g;
    }
}

/* The tolerance's share of the error, from renormalisation intervals integrated a second
 * time at tighter tolerances from the same start (state and vectors): the differences d of
 * the logarithms of R's diagonal between the two.  Their mean over the intervals checked,
 * per unit time, is the bias the tolerance puts into each exponent; the spread gives the
 * uncertainty of that estimate. */
typedef struct {
    ode_integrator *ode;
    extended e;
    double *Y, *atol;         /* the second integration's vector and absolute tolerances */
    double r[LYAP_MAX_DIM];   /* its R diagonal over the interval being checked */
    long groups, group_len;   /* one interval checked per group of group_len averaged ones */
    long next;                /* the next one (index among the averaged intervals; −1: none) */
    int done;
    ode_stats stats;          /* the cost of the checks so far */
    uint64_t rng;             /* where in its group each falls (fixed seed: runs repeat) */
    double sum[LYAP_MAX_DIM], sum2[LYAP_MAX_DIM];
} tolerance_check;

/* The exponents (time averages), the standard errors of their block means, and the
 * tolerance's share (tc, may be NULL); error combines the two. */
static void finish(const lyap_accumulator *acc, const tolerance_check *tc, const lyap_options *opt, double t0,
                   lyap_result *res)
{
    const int k = acc->k;
    res->k = k;
    res->blocks = opt->blocks;
    res->checks = tc ? tc->done : 0;
    res->t_start = t0 + (double)opt->discard * opt->interval;
    res->t_end = t0 + (double)(opt->discard + opt->intervals) * opt->interval;
    const double span = (double)opt->intervals * opt->interval;
    for (int j = 0; j < k; j++) {
        res->lambda[j] = acc->total[j] / span;
        res->sum += res->lambda[j];
        double mean = 0.0, ss = 0.0;
        for (int b = 0; b < opt->blocks; b++)
            mean += acc->block_sum[b * k + j] / ((double)acc->block_count[b] * opt->interval);
        mean /= opt->blocks;
        for (int b = 0; b < opt->blocks; b++) {
            const double d = acc->block_sum[b * k + j] / ((double)acc->block_count[b] * opt->interval) - mean;
            ss += d * d;
        }
        res->stat_error[j] = sqrt(ss / (opt->blocks - 1) / opt->blocks);
        if (res->checks > 0) {
            const double m = res->checks, bias = tc->sum[j] / m;
            const double var = m > 1 ? fmax(tc->sum2[j] - m * bias * bias, 0.0) / (m - 1) : bias * bias;
            res->tol_error[j] = sqrt(bias * bias + var / m) / opt->interval;
        }
        res->error[j] = hypot(res->stat_error[j], res->tol_error[j]);
    }
}

/* Start ode on the extended system e at (t0, Y) with every tolerance divided by tighter
 * (1: the run's own): the sides, the root functions and their rates, the first smooth
 * piece. */
static gs_status start_extended(ode_integrator *ode, extended *e, const lyap_options *opt, double tighter, double t0,
                                const double *Y, double *atol, char *err, size_t errlen)
{
    const lyap_system *sys = e->sys;
    const int n = e->n, N = n * (e->k + 1);
    for (int i = 0; i < n; i++) atol[i] = sys->atol[i] / tighter;
    for (int i = n; i < N; i++) atol[i] = opt->tangent_atol / tighter;
    /* the switches matter to the tangent vectors only: the state alone (k = 0) steps across */
    const int nswitch = e->k > 0 ? sys->nswitch : 0;
    gs_status st = start_sides(e, nswitch, t0, Y, err, errlen);
    if (st == GS_OK)
        st = ode_start(ode, extended_rhs, e, opt->erk_table, opt->rtol / tighter, atol, opt->max_steps, nswitch,
                       nswitch ? switch_functions : NULL, t0, Y, err, errlen);
    if (st == GS_OK && nswitch && sys->switch_rates) st = ode_set_root_rates(ode, switch_rates, err, errlen);
    if (st == GS_OK && sys->enter_piece)
        sys->enter_piece(sys->user, t0, sys->next_break ? sys->next_break(sys->user, t0) : INFINITY);
    return st;
}

/* The averaged interval that group g checks. */
static long check_pick(tolerance_check *tc, long g)
{
    if (g >= tc->groups) return -1;
    return g * tc->group_len + (long)(xorshift64(&tc->rng) % (uint64_t)tc->group_len);
}

static void add_stats(ode_stats *sum, const ode_stats *s)
{
    sum->steps += s->steps;
    sum->rejected += s->rejected;
    sum->rhs_evals += s->rhs_evals;
    sum->restarts += s->restarts;
}

/* The interval [t_a, t_b] integrated a second time, at the tighter tolerances, from the
 * main integration's start Y (state and orthonormal vectors): its R diagonal into tc->r.
 * The system's per-piece state (sides, the piece in time) is the main integration's again
 * afterwards. */
static gs_status check_interval(tolerance_check *tc, const extended *main_e, const lyap_options *opt, double t_a,
                                double t_b, const double *Y, char *err, size_t errlen)
{
    const lyap_system *sys = main_e->sys;
    const int n = main_e->n, k = main_e->k;
    memcpy(tc->Y, Y, (size_t)n * (k + 1) * sizeof *Y);
    extended_init(&tc->e, sys, k);
    gs_status st = start_extended(tc->ode, &tc->e, opt, opt->check_factor, t_a, tc->Y, tc->atol, err, errlen);
    if (st == GS_OK) st = advance_to(tc->ode, &tc->e, t_b, tc->Y, err, errlen);
    ode_stats cs;
    ode_get_stats(tc->ode, &cs); /* each start counts from zero */
    add_stats(&tc->stats, &cs);
    if (st == GS_OK && orthonormalise(n, k, tc->Y + n, tc->r) >= 0)
        st = gs_fail(err, errlen, GS_ERR_NAN, "lyapunov: a tangent vector collapsed at t = %.9g (tolerance check)", t_b);
    if (main_e->sides && sys->sides_changed) sys->sides_changed(sys->user, main_e->side);
    if (sys->enter_piece) sys->enter_piece(sys->user, t_a, sys->next_break ? sys->next_break(sys->user, t_a) : INFINITY);
    return st;
}

/* The renormalisation intervals: advance, orthonormalise, restart, and average the growth
 * of those after the discarded ones; the intervals tc picks are also checked. */
static gs_status integrate_intervals(ode_integrator *ode, extended *e, const lyap_options *opt, double t0, double *Y,
                                     lyap_accumulator *acc, tolerance_check *tc, char *err, size_t errlen)
{
    const int n = e->n, k = e->k;
    const long n_all = opt->discard + opt->intervals;
    for (long i = 1; i <= n_all; i++) {
        /* interval ends from their index: no drift of the renormalisation times */
        const double t_i = t0 + (double)i * opt->interval;
        const long a = i - opt->discard - 1; /* index among the averaged intervals */
        const int checked = tc && a == tc->next;
        gs_status st = GS_OK;
        if (checked && (st = check_interval(tc, e, opt, t_i - opt->interval, t_i, Y, err, errlen)) != GS_OK) return st;
        if ((st = advance_to(ode, e, t_i, Y, err, errlen)) != GS_OK) return st;
        if (k == 0) continue;
        double r[LYAP_MAX_DIM];
        const int lost = orthonormalise(n, k, Y + n, r);
        if (lost >= 0)
            return gs_fail(err, errlen, GS_ERR_NAN, "lyapunov: tangent vector %d collapsed at t = %.9g", lost + 1, t_i);
        if ((st = ode_reset(ode, Y, err, errlen)) != GS_OK) return st;
        if (i > opt->discard) accumulate(acc, a, r);
        if (checked) {
            for (int j = 0; j < k; j++) {
                const double d = log(r[j]) - log(tc->r[j]);
                tc->sum[j] += d;
                tc->sum2[j] += d * d;
            }
            tc->next = check_pick(tc, ++tc->done);
        }
    }
    return GS_OK;
}


gs_status lyapunov_run(const lyap_system *sys, const lyap_options *opt, double t0, double *y, lyap_result *res,
                       char *err, size_t errlen)
{
    memset(res, 0, sizeof *res);
    gs_status st = check_run(sys, opt, err, errlen);
    if (st != GS_OK) return st;
    const int n = sys->n, k = opt->k;
    const int checks = k > 0 ? opt->checks : 0;
    extended e;
    extended_init(&e, sys, k);
    const int N = n * (k + 1);
    /* Y, atol, the block sums with one spare row; then the check's Y and atol */
    double *Y = calloc((size_t)N * 4 + (size_t)opt->blocks * (size_t)(k + 1), sizeof *Y);
    long *block_count = calloc((size_t)opt->blocks, sizeof *block_count);
    if (!Y || !block_count) {
        free(Y);
        free(block_count);
        return gs_fail(err, errlen, GS_ERR_NOMEM, "lyapunov: out of memory");
    }
    double *atol = Y + N;
    lyap_accumulator acc = {.k = k, .blocks = opt->blocks, .intervals = opt->intervals, .block_sum = atol + N,
                            .block_count = block_count};
    tolerance_check tc = {.Y = acc.block_sum + (size_t)opt->blocks * (size_t)(k + 1), .rng = 0x2545f4914f6cdd1du};
    tc.atol = tc.Y + N;
    tc.groups = checks;
    tc.group_len = checks > 0 ? opt->intervals / checks : 0;
    memcpy(Y, y, (size_t)n * sizeof *y);
    start_vectors(n, k, Y + n);

    ode_integrator *ode = NULL;
    if ((st = ode_create(&ode, N, err, errlen)) != GS_OK) goto done;
    if (checks > 0) {
        if ((st = ode_create(&tc.ode, N, err, errlen)) != GS_OK) goto done;
        tc.next = check_pick(&tc, 0);
    }
    if ((st = start_extended(ode, &e, opt, 1.0, t0, Y, atol, err, errlen)) != GS_OK) goto done;
    if ((st = integrate_intervals(ode, &e, opt, t0, Y, &acc, checks > 0 ? &tc : NULL, err, errlen)) != GS_OK) goto done;
    finish(&acc, checks > 0 ? &tc : NULL, opt, t0, res);
    memcpy(y, Y, (size_t)n * sizeof *y);
done:
    if (ode) ode_get_stats(ode, &res->stats);
    res->switches = e.located;
    res->brief = res->stats.brief;
    res->unlocated = res->stats.unlocated;
    add_stats(&res->stats, &tc.stats);
    ode_free(tc.ode);
    ode_free(ode);
    free(block_count);
    free(Y);
    return st;
}

/* ---- the gear model through it ---- */

typedef struct {
    gear_model m;
    int hold;        /* rectangular shape: k_m held per piece, as integ.c holds it */
    double k_piece;  /* the current piece's k_m */
    signed char br[MODEL_BRANCHES]; /* the dead zones' branches on the current piece */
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
 * stroboscopic period discarded to align, then lyapunov_periods of them averaged. */
static gs_status gear_schedule(const gs_config *cfg, const gear_derived *d, const lyap_gear_options *gopt,
                               lyap_options *opt, char *err, size_t errlen)
{
    const double P = run_poincare_period(&cfg->run, d);
    const long per = lround(P / d->mesh_period);
    if (per < 1 || fabs((double)per * d->mesh_period - P) > 1e-9 * P)
        return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov: the stroboscopic period %.9g s is not a whole number of mesh periods", P);
    const long periods = lround(gopt->periods);
    if (periods < 2) return gs_fail(err, errlen, GS_ERR_INPUT, "lyapunov_periods: %g is below 2", gopt->periods);
    *opt = (lyap_options){
        .k = gopt->k,
        .interval = d->mesh_period,
        .discard = per,
        .intervals = periods * per,
        .blocks = gopt->blocks > 0 ? gopt->blocks : (periods < 5 ? (int)periods : 5),
        .rtol = cfg->run.rtol,
        .tangent_atol = gopt->tangent_atol > 0 ? gopt->tangent_atol : cfg->run.rtol,
        .erk_table = cfg->run.erk_table,
        .max_steps = cfg->run.max_steps,
    };
    if (gopt->checks >= 0 && opt->k > 0) {
        const long every = (opt->intervals + LYAP_GEAR_CHECK_EVERY - 1) / LYAP_GEAR_CHECK_EVERY;
        opt->checks = gopt->checks > 0 ? gopt->checks : (int)every;
        opt->check_factor = LYAP_GEAR_CHECK_FACTOR;
    }
    return GS_OK;
}

gs_status lyapunov_gear(const gs_config *cfg, const lyap_gear_options *gopt, double t0, const double *s0,
                        double *s_final, lyap_result *res, char *err, size_t errlen)
{
    gear_system *g = calloc(1, sizeof *g);
    if (!g) return gs_fail(err, errlen, GS_ERR_NOMEM, "lyapunov: out of memory");
    gs_status st = model_init(&g->m, &cfg->model, err, errlen);
    lyap_options opt;
    if (st == GS_OK) st = gear_schedule(cfg, &g->m.d, gopt, &opt, err, errlen);
    if (st != GS_OK) {
        free(g);
        return st;
    }
    g->hold = cfg->model.mesh_k_shape == MESH_K_RECTANGULAR;
    double atol[MODEL_NSTATE], scale[MODEL_NSTATE];
    gear_tolerances(g, cfg, atol, scale);
    const lyap_system sys = {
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
        .user = g,
        .atol = atol,
        .scale = scale,
    };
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
