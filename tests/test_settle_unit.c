/* test_settle_unit.c — the settle detector of settle.h on synthetic signals (no solver).
 *
 * A signal is a state vector of MODEL_NSTATE coordinates (displacements of size 1e-5,
 * velocities of size 0.1, as MODEL.md §1 groups them): a fixed-seed random orbit of
 * p stroboscopic periods, each of n_sub mesh-period samples, plus a transient that decays
 * geometrically, plus optional deterministic noise.  The detector must
 *  1. report the orbit's period p, and only once the transient is within tolerance of
 *     the orbit, never before k_min, for several p and n_sub;
 *  2. report nothing for a sequence that never repeats (also after the history slides)
 *     and say it is near passing while its history is too short to tell;
 *  3. refuse period 2 for an alternation that is still dying onto period 1, although
 *     poincare_repeats at lag 2 on the same samples accepts it, and report period 1 once
 *     the alternation has died;
 *  4. take no sample after t_last or after the time the solution is known to, and stop
 *     when the state callback fails;
 *  5. hold tiny responses to the absolute floor (100 × the solver's atol): noise below
 *     it is not a longer period;
 *  6. take the response's size from the noted states between samples as well;
 *  7. give the aperiodic verdict to a sequence that never repeats at the end of its second
 *     block after t_life and not before, but never to an orbit whose settle distance
 *     still shrinks (a transient dying slowly onto period 7, far outside the tolerance)
 *     nor to one that converges within the tolerance without settling (near), and stay
 *     silent without blocks (stall_block = 0);
 *  8. report no period for an alternation that grows by a multiplier just beyond −1 below a
 *     fast decay (its lag-2 differences repeat within a hundredth of the tolerance), nor
 *     settle_window_period for a window of it (−1, creeping with period 2), and period 1
 *     for the same alternation dying, once it is within tolerance;
 * and settle_window_period must keep a settled period in a window too short to show it
 * only while the window repeats with it and the stroboscopic period is the same.
 * tier: fast
 */
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "poincare.h"
#include "settle.h"

enum { NS = MODEL_NSTATE, MAX_ORBIT = 128 };

static unsigned long long rng_state;
static double uniform(void) /* [0, 1), 53 bits of a 64-bit LCG */
{
    rng_state = rng_state * 6364136223846793005ULL + 1442695040888963407ULL;
    return (double)(rng_state >> 11) * (1.0 / 9007199254740992.0);
}

/* A deterministic value in [−1, 1) for sample k and coordinate c. */
static double hash_noise(long k, int c)
{
    unsigned long long h = (unsigned long long)k * 0x9E3779B97F4A7C15ULL + (unsigned long long)c * 0xBF58476D1CE4E5B9ULL;
    h ^= h >> 31;
    h *= 0x94D049BB133111EBULL;
    h ^= h >> 29;
    return (double)(h >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

static double coord_size(int c)
{
    return c < MODEL_DOF ? 1e-5 : 0.1;
}

/* orbit[j] (j < len) repeated, + transient·λ^k·sign^k·dir, + noise·hash, per coordinate
 * times coord_size. */
typedef struct {
    double T_m;
    size_t len;                 /* samples per orbit: p · n_sub */
    double orbit[MAX_ORBIT][NS];
    double transient, lambda, sign;
    double transient2, lambda2, sign2; /* a second mode along the same direction (0: none) */
    double dir[NS];
    double noise;
    double swing;               /* > 0: between samples the solution swings ±swing × the size */
    long fail_at;               /* the callback fails at this sample (−1: never) */
    long calls;
    double t_max_asked;
} signal;

static void make_signal(signal *g, int p, int n_sub, unsigned long long seed)
{
    memset(g, 0, sizeof *g);
    g->T_m = 1e-3;
    g->len = (size_t)p * (size_t)n_sub;
    assert_true(g->len <= MAX_ORBIT);
    rng_state = seed;
    for (size_t j = 0; j < g->len; j++)
        for (int c = 0; c < NS; c++) g->orbit[j][c] = coord_size(c) * (2.0 * uniform() - 1.0);
    for (int c = 0; c < NS; c++) g->dir[c] = coord_size(c) * (2.0 * uniform() - 1.0);
    g->lambda = 1.0;
    g->sign = 1.0;
    g->fail_at = -1;
    g->t_max_asked = -INFINITY;
}

/* make_signal on a signal of its own (free it). */
static signal *new_signal(int p, int n_sub, unsigned long long seed)
{
    signal *g = malloc(sizeof *g);
    assert_non_null(g);
    make_signal(g, p, n_sub, seed);
    return g;
}

static long sample_index(const signal *g, double t)
{
    return lround(t / g->T_m);
}

/* The transient's part of coordinate c at sample k. */
static double transient_at(const signal *g, long k, int c)
{
    double v = g->transient * pow(g->sign * g->lambda, (double)k);
    if (g->transient2 != 0) v += g->transient2 * pow(g->sign2 * g->lambda2, (double)k);
    return v * g->dir[c];
}

static int signal_state(void *ctx, double t, double *s)
{
    signal *g = ctx;
    const long k = sample_index(g, t);
    g->calls++;
    if (t > g->t_max_asked) g->t_max_asked = t;
    if (k == g->fail_at) return 1;
    for (int c = 0; c < NS; c++)
        s[c] = g->orbit[(size_t)k % g->len][c] + transient_at(g, k, c) + g->noise * coord_size(c) * hash_noise(k, c);
    return 0;
}

static settle_params params(const signal *g, int n_sub, long k_min, double rel_tol)
{
    settle_params sp = {.T_m = g->T_m, .n_sub = n_sub, .k_min = k_min, .t_last = INFINITY, .rel_tol = rel_tol};
    for (int c = 0; c < NS; c++) sp.atol[c] = 1e-12 * coord_size(c);
    return sp;
}

/* A state between sample k and the next, for settle_note: the orbit ± swing × the size
 * (the continuous solution's excursion the samples do not see). */
static void swing_state(const signal *g, long k, double *s)
{
    for (int c = 0; c < NS; c++)
        s[c] = g->orbit[(size_t)k % g->len][c] + (k % 2 ? 1.0 : -1.0) * g->swing * coord_size(c);
}

/* Feed samples k0 … k0 + n − 1 (all of them known), noting the swing after each when
 * there is one; the first sample that passes, or −1.  *period: its period; near_short:
 * whether every sample before the history could tell said near. */
static long run_until_settled(settle_detector *d, signal *g, long k0, long n, int *period, int *near_short,
                              int n_sub)
{
    *period = 0;
    if (near_short) *near_short = 1;
    for (long k = k0; k < k0 + n; k++) {
        settle_sample x;
        const int rc = settle_step(d, (double)(k0 + n) * g->T_m, signal_state, g, &x);
        assert_int_equal(rc, 1);
        assert_int_equal(x.k, k);
        if (near_short && (size_t)(k - k0) + 1 < poincare_lag_samples_needed(1, n_sub) && !x.near) *near_short = 0;
        if (x.period > 0) {
            *period = x.period;
            return k;
        }
        if (g->swing > 0) {
            double s[NS];
            swing_state(g, k, s);
            settle_note(d, s);
        }
    }
    return -1;
}

static void test_periods_found(void **state)
{
    (void)state;
    const int n_subs[] = {1, 3, 9};
    const int periods[] = {1, 2, 3, 5, 8};
    for (size_t a = 0; a < sizeof n_subs / sizeof n_subs[0]; a++)
        for (size_t b = 0; b < sizeof periods / sizeof periods[0]; b++) {
            const int n_sub = n_subs[a], p = periods[b];
            signal *g = new_signal(p, n_sub, 100 + 7 * (unsigned long long)(n_sub * 40 + p));
            g->transient = 0.5;
            g->lambda = 0.97;
            g->swing = 1.0;
            const double rel_tol = 1e-4;
            const long k_min = 3 * (long)n_sub;
            settle_params sp = params(g, n_sub, k_min, rel_tol);
            double s0[NS] = {0};
            settle_detector *d = settle_create(&sp, s0);
            assert_non_null(d);
            int found = 0;
            const long k = run_until_settled(d, g, 0, 4000, &found, NULL, n_sub);
            if (found != p) fail_msg("n_sub %d, period %d: detected %d at sample %ld", n_sub, p, found, k);
            assert_true(k >= k_min);
            /* the transient left at the pass is within the tolerance (rel_tol × the group's
             * size, at most 4 coord_size: orbit and swing, ±1 each): the detector waited */
            for (int c = 0; c < NS; c++)
                if (!(fabs(transient_at(g, k, c)) <= rel_tol * 4.0 * coord_size(c)))
                    fail_msg("n_sub %d, period %d: settled at sample %ld with a transient of %g (coordinate %d)", n_sub,
                             p, k, transient_at(g, k, c), c);
            settle_free(d);
            free(g);
        }
}

/* No repeat within POINCARE_MAX_PERIOD: nothing, even over more samples than the history
 * keeps; near while the history is too short to tell. */
static void test_aperiodic_never_settles(void **state)
{
    (void)state;
    signal *g = new_signal(40, 1, 5); /* repeats only after 40 > POINCARE_MAX_PERIOD samples */
    settle_params sp = params(g, 1, 0, 1e-3);
    double s0[NS] = {0};
    settle_detector *d = settle_create(&sp, s0);
    assert_non_null(d);
    int found = 0, near_short = 0;
    assert_int_equal(run_until_settled(d, g, 0, 5000, &found, &near_short, 1), -1);
    assert_int_equal(found, 0);
    assert_true(near_short);
    settle_free(d);
    /* the same orbit with period 7 after 3000 aperiodic samples (the history slides
     * twice): found, with the right period */
    d = settle_create(&sp, s0);
    assert_non_null(d);
    assert_int_equal(run_until_settled(d, g, 0, 3000, &found, NULL, 1), -1);
    signal *h = new_signal(7, 1, 6);
    assert_true(run_until_settled(d, h, 3000, 4000, &found, NULL, 1) >= 3000);
    assert_int_equal(found, 7);
    settle_free(d);
    free(h);
    free(g);
}

/* An alternation dying onto period 1: x_k = orbit + a (−λ)^k + noise, n_sub = 1.  While
 * a λ^k is about one tolerance, the lag-2 differences a λ^k (1 − λ²) are small enough for
 * poincare_repeats(…, 2) and the lag-1 ones 2 a λ^k too large: period 2 by the repeat
 * test, but the q = 1 differences still shrink (by λ per sample), so not period 2. */
static void test_collapsing_alternation(void **state)
{
    (void)state;
    signal *g = new_signal(1, 1, 9);
    g->transient = 2e-3;
    g->lambda = 0.9;
    g->sign = -1.0;
    g->noise = 2e-6;
    g->swing = 1.0;
    const double rel_tol = 1e-4;
    settle_params sp = params(g, 1, 0, rel_tol);
    double s0[NS] = {0};
    settle_detector *d = settle_create(&sp, s0);
    assert_non_null(d);
    int found = 0;
    const long k = run_until_settled(d, g, 0, 2000, &found, NULL, 1);
    assert_int_equal(found, 1);
    /* the lag-2 test alone accepts period 2 somewhere before k: the check that refused it
     * is the collapse check */
    const size_t need = poincare_lag_samples_needed(2, 1);
    int lag2_accepts = 0;
    for (long e = (long)need; e <= k && !lag2_accepts; e++) {
        double rows[64][NS], tol[NS], lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
        for (size_t r = 0; r < need; r++) signal_state(g, (double)(e - (long)need + (long)r) * g->T_m, rows[r]);
        /* the size as the detector takes it: the samples and the swings between them */
        for (size_t r = 0; r < need; r++) {
            double between[NS];
            swing_state(g, e - (long)need + (long)r, between);
            for (int c = 0; c < NS; c++) {
                const int grp = c >= MODEL_DOF;
                lo[grp] = fmin(lo[grp], rows[r][c]);
                hi[grp] = fmax(hi[grp], rows[r][c]);
                if (r + 1 < need) lo[grp] = fmin(lo[grp], between[c]), hi[grp] = fmax(hi[grp], between[c]);
            }
        }
        double ext[NS];
        for (int c = 0; c < NS; c++) ext[c] = hi[c >= MODEL_DOF] - lo[c >= MODEL_DOF];
        poincare_tolerances(&rows[0][0], need, NS, 0, NS, ext, NULL, rel_tol, NULL, tol);
        lag2_accepts = poincare_repeats(&rows[0][0], need, NS, 0, NS, tol, 2) &&
                       !poincare_repeats(&rows[0][0], need, NS, 0, NS, tol, 1);
    }
    assert_true(lag2_accepts);
    settle_free(d);
    free(g);
}

/* A period-1 orbit just past its period doubling (multiplier −1.0015) with a fast decay on
 * top, n_sub = 1: the alternation grows so slowly that its lag-2 differences stay a few
 * hundredths of a tolerance for a thousand samples, while the lag-1 ones are tolerances
 * apart — a "period 2" by the repeat test alone, and a transient (the orbit leaves for
 * wherever the alternation ends).  The detector reports no period; the same signal with the
 * alternation dying (multiplier −0.99, still within tolerance at lag 2) settles with
 * period 1 once it is within tolerance of the orbit, not before. */
static void test_growing_alternation(void **state)
{
    (void)state;
    const double multipliers[2] = {1.0015, 0.99};
    for (int i = 0; i < 2; i++) {
        signal *g = new_signal(1, 1, 21);
        g->transient = 0.05;
        g->lambda = 0.3;
        g->transient2 = 5e-3;
        g->lambda2 = multipliers[i];
        g->sign2 = -1.0;
        g->swing = 1.0;
        const double rel_tol = 1e-3;
        settle_params sp = params(g, 1, 2, rel_tol);
        /* the start transient's life as job.c takes it, from the fast decay's rate */
        sp.t_life = settle_transient_life(-log(g->lambda) / g->T_m, rel_tol);
        double s0[NS] = {0};
        settle_detector *d = settle_create(&sp, s0);
        assert_non_null(d);
        int found = 0;
        const long k = run_until_settled(d, g, 0, 1000, &found, NULL, 1);
        printf("  alternation multiplier -%g: period %d at sample %ld\n", multipliers[i], found, k);
        if (i == 0) {
            assert_int_equal(k, -1);
            /* a window of its last 40 samples: repeats with period 2, has not converged */
            double rows[40][NS], ext[NS];
            for (int r = 0; r < 40; r++) signal_state(g, (double)(960 + r) * g->T_m, rows[r]);
            for (int c = 0; c < NS; c++) ext[c] = 2.0 * coord_size(c);
            int creeping = -5;
            assert_int_equal(settle_window_period(&rows[0][0], 40, NS, 0, ext, rel_tol, sp.atol, 0, 1, &creeping), -1);
            assert_int_equal(creeping, 2);
        } else {
            assert_int_equal(found, 1);
            for (int c = 0; c < NS; c++) assert_true(fabs(transient_at(g, k, c)) <= rel_tol * 4.0 * coord_size(c));
        }
        settle_free(d);
        free(g);
    }
}

/* Samples stop at t_last and at the time the solution is known to; a failing state
 * callback stops the detector. */
static void test_limits_and_failure(void **state)
{
    (void)state;
    signal *g = new_signal(1, 1, 11);
    settle_params sp = params(g, 1, 0, 1e-3);
    sp.t_last = 10.5 * g->T_m;
    double s0[NS] = {0};
    settle_detector *d = settle_create(&sp, s0);
    assert_non_null(d);
    settle_sample x;
    /* known up to 4.5 mesh periods: samples 0 … 4 */
    int taken = 0;
    while (settle_step(d, 4.5 * g->T_m, signal_state, g, &x) == 1) taken++;
    assert_int_equal(taken, 5);
    assert_true(g->t_max_asked <= 4.5 * g->T_m);
    /* then up to 100: stops after sample 10 (t_last) */
    while (settle_step(d, 100.0 * g->T_m, signal_state, g, &x) == 1) taken++;
    assert_int_equal(taken, 11);
    assert_true(g->t_max_asked <= sp.t_last);
    settle_free(d);
    /* the callback fails at sample 3 */
    sp.t_last = INFINITY;
    d = settle_create(&sp, s0);
    assert_non_null(d);
    g->fail_at = 3;
    int rc;
    taken = 0;
    while ((rc = settle_step(d, 100.0 * g->T_m, signal_state, g, &x)) == 1) taken++;
    assert_int_equal(rc, -1);
    assert_int_equal(taken, 3);
    settle_free(d);
    free(g);
}

/* A fixed point with noise of 2e-11 of the usual size: below the absolute floor (100 ×
 * atol, atol 1e-12 of the usual size), so period 1; with atol a thousand times finer the
 * noise is a real difference and nothing settles. */
static void test_absolute_floor(void **state)
{
    (void)state;
    signal *g = new_signal(1, 1, 13);
    g->noise = 2e-11;
    double s0[NS] = {0};
    for (int fine = 0; fine < 2; fine++) {
        settle_params sp = params(g, 1, 0, 1e-6);
        if (fine)
            for (int c = 0; c < NS; c++) sp.atol[c] *= 1e-3;
        settle_detector *d = settle_create(&sp, s0);
        assert_non_null(d);
        int found = 0;
        run_until_settled(d, g, 0, 500, &found, NULL, 1);
        assert_int_equal(found, fine ? 0 : 1);
        settle_free(d);
    }
    free(g);
}

/* The ranges between samples enter the size: states noted between samples that reach
 * far beyond them loosen the tolerance enough to accept noisy samples. */
static void test_noted_states_widen_the_size(void **state)
{
    (void)state;
    signal *g = new_signal(1, 1, 17);
    g->noise = 1e-3; /* noise of 1e-3 of the size; rel_tol 1e-4 of the samples' spread fails */
    double s0[NS] = {0};
    for (int noted = 0; noted < 2; noted++) {
        settle_params sp = params(g, 1, 0, 1e-4);
        settle_detector *d = settle_create(&sp, s0);
        assert_non_null(d);
        int found = 0;
        for (long k = 0; k < 500 && !found; k++) {
            settle_sample x;
            assert_int_equal(settle_step(d, (double)k * g->T_m, signal_state, g, &x), 1);
            found = x.period;
            if (noted) { /* the continuous solution swings ±100 × the size between samples */
                double far[NS];
                for (int c = 0; c < NS; c++) far[c] = (k % 2 ? 100.0 : -100.0) * coord_size(c);
                settle_note(d, far);
            }
        }
        assert_int_equal(found, noted ? 1 : 0);
        settle_free(d);
    }
    free(g);
}

/* settle_window_period: a period-20 orbit in a window of 40 samples (period 20 needs 60). */
/* Feed samples 0 … n − 1; the first with the aperiodic verdict (−1: none), and *period the
 * first period reported (0: none) — a period ends the run, as it ends a transient. */
static long run_until_stalled(settle_detector *d, signal *g, long n, int *period)
{
    *period = 0;
    for (long k = 0; k < n; k++) {
        settle_sample x;
        assert_int_equal(settle_step(d, (double)n * g->T_m, signal_state, g, &x), 1);
        if (x.period > 0) {
            *period = x.period;
            return -1;
        }
        if (x.stalled) return k;
    }
    return -1;
}

static void test_aperiodic_verdict(void **state)
{
    (void)state;
    const long block = 50, life = 100;
    double s0[NS] = {0};
    int found;
    /* never repeats within POINCARE_MAX_PERIOD: its distances repeat every 40 samples, so
     * the second block after t_life shrinks by nothing */
    signal *g = new_signal(40, 1, 11);
    settle_params sp = params(g, 1, 0, 1e-3);
    sp.t_life = (double)life * g->T_m;
    sp.stall_block = block;
    settle_detector *d = settle_create(&sp, s0);
    assert_non_null(d);
    assert_int_equal(run_until_stalled(d, g, 5000, &found), life + 2 * block - 1);
    assert_int_equal(found, 0);
    settle_free(d);
    /* without blocks: no verdict */
    sp.stall_block = 0;
    d = settle_create(&sp, s0);
    assert_int_equal(run_until_stalled(d, g, 2000, &found), -1);
    settle_free(d);
    free(g);

    /* a transient dying onto period 7 by 0.99 per sample (0.61 per block) from 100 times
     * the orbit's size: it shrinks through every block and is found as period 7 */
    g = new_signal(7, 1, 12);
    g->transient = 100.0;
    g->lambda = 0.99;
    sp = params(g, 1, 0, 1e-3);
    sp.t_life = (double)life * g->T_m;
    sp.stall_block = block;
    d = settle_create(&sp, s0);
    assert_int_equal(run_until_stalled(d, g, 20000, &found), -1);
    assert_int_equal(found, 7);
    settle_free(d);

    /* converging within the tolerance so slowly (0.99995 per sample: it shrinks by less
     * than SETTLE_STALL_SHRINK per block) that the repeat test never accepts it within
     * the run: near, so no verdict */
    g->transient = 2.0; /* lag-7 differences 7e-4 of the size: near */
    g->lambda = 0.99995;
    d = settle_create(&sp, s0);
    assert_int_equal(run_until_stalled(d, g, 3000, &found), -1);
    assert_int_equal(found, 0);
    settle_free(d);
    /* the same far outside the tolerance has stopped shrinking by the rule: the verdict,
     * once the history's range (the tolerances' size) has slid past the start */
    g->transient = 100.0;
    d = settle_create(&sp, s0);
    const long k = run_until_stalled(d, g, 3000, &found);
    assert_true(k >= life + 2 * block - 1);
    assert_int_equal(found, 0);
    settle_free(d);
    free(g);
}

static void test_window_period(void **state)
{
    (void)state;
    enum { STRIDE = NS + 2, COL0 = 1, N = 40, P = 20 };
    signal *g = new_signal(P, 1, 19);
    double rows[N][STRIDE], ext[NS], atol[NS];
    for (int c = 0; c < NS; c++) ext[c] = 2.0 * coord_size(c), atol[c] = 1e-12 * coord_size(c);
    for (int k = 0; k < N; k++) {
        rows[k][0] = (double)k;
        signal_state(g, (double)k * g->T_m, &rows[k][COL0]);
        rows[k][COL0 + NS] = 1e9;
    }
    assert_int_equal(settle_window_period(&rows[0][0], N, STRIDE, COL0, ext, 1e-4, atol, 0, 1, NULL), 0);
    assert_int_equal(settle_window_period(&rows[0][0], N, STRIDE, COL0, ext, 1e-4, atol, P, 1, NULL), P);
    assert_int_equal(settle_window_period(&rows[0][0], N, STRIDE, COL0, ext, 1e-4, atol, P, 0, NULL), 0);
    assert_int_equal(settle_window_period(&rows[0][0], 0, STRIDE, COL0, ext, 1e-4, atol, P, 1, NULL), -1);
    /* one sample of the second round off: no longer repeating with 20 */
    rows[N - 3][COL0 + 2] += 1e-3 * coord_size(2);
    assert_int_equal(settle_window_period(&rows[0][0], N, STRIDE, COL0, ext, 1e-4, atol, P, 1, NULL), 0);
    /* a period the window shows by itself wins over the settled one */
    make_signal(g, 2, 1, 21);
    for (int k = 0; k < N; k++) signal_state(g, (double)k * g->T_m, &rows[k][COL0]);
    assert_int_equal(settle_window_period(&rows[0][0], N, STRIDE, COL0, ext, 1e-4, atol, P, 1, NULL), 2);
    free(g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_periods_found),
        cmocka_unit_test(test_aperiodic_never_settles),
        cmocka_unit_test(test_collapsing_alternation),
        cmocka_unit_test(test_growing_alternation),
        cmocka_unit_test(test_limits_and_failure),
        cmocka_unit_test(test_absolute_floor),
        cmocka_unit_test(test_noted_states_widen_the_size),
        cmocka_unit_test(test_aperiodic_verdict),
        cmocka_unit_test(test_window_period),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
