/* test_poincare.c — the period detector of poincare.h on synthetic stroboscopic sequences.
 *
 * Sequences are built from p random points in R^10 (a fixed-seed generator), repeated
 * cyclically, with optional noise; the detector must return p, and 0 for random points.
 * Tolerances come from poincare_tolerances with an explicit response size, as settle.c
 * uses them.  Also: the sample-count rule, a period-3 orbit whose points are closer than
 * a coarse tolerance (period 1 there, 3 at a fine one), NaN, grouping and the floor, and
 * the convergence test's refusal of a slow geometric convergence; poincare_converged on
 * sequences whose distance to their limit is known in closed form: a steady decay (its
 * extrapolated distance), an alternation that grows by a multiplier just beyond −1, one
 * that dies, a fast decay over a growing alternation, and noise.
 * tier: fast
 */
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "poincare.h"

enum { NC = 10, STRIDE = 12, COL0 = 1 }; /* rows like the observer's: t, 10 states, δ_y */

static unsigned long long rng_state;
static double uniform(void) /* [0, 1), 53 bits of a 64-bit LCG */
{
    rng_state = rng_state * 6364136223846793005ULL + 1442695040888963407ULL;
    return (double)(rng_state >> 11) * (1.0 / 9007199254740992.0);
}

/* n rows of period p: point k is orbit[k mod p] plus noise of relative size `noise`. */
static double *make_sequence(size_t n, int p, double noise, unsigned long long seed)
{
    rng_state = seed;
    double orbit[POINCARE_MAX_PERIOD + 8][NC];
    for (int j = 0; j < p; j++)
        for (int c = 0; c < NC; c++) orbit[j][c] = (c < 5 ? 1e-5 : 0.1) * (2.0 * uniform() - 1.0);
    double *rows = calloc(n * STRIDE, sizeof *rows);
    assert_non_null(rows);
    for (size_t k = 0; k < n; k++) {
        rows[k * STRIDE] = (double)k; /* the time column must be ignored */
        for (int c = 0; c < NC; c++)
            rows[k * STRIDE + COL0 + c] = orbit[k % (size_t)p][c] * (1.0 + noise * (2.0 * uniform() - 1.0));
        rows[k * STRIDE + COL0 + NC] = 1e9 * uniform(); /* δ_y column: not a coordinate here */
    }
    return rows;
}

static const int groups[NC] = {0, 0, 0, 0, 0, 1, 1, 1, 1, 1};

/* the response's size, as settle.c takes it from the continuous solution (the spread of
 * the samples alone is zero for period 1) */
static const double extent[NC] = {2e-5, 2e-5, 2e-5, 2e-5, 2e-5, 0.2, 0.2, 0.2, 0.2, 0.2};

static int detect(const double *rows, size_t n, double rel)
{
    double tol[NC];
    poincare_tolerances(rows, n, STRIDE, COL0, NC, extent, groups, rel, NULL, tol);
    return poincare_period(rows, n, STRIDE, COL0, NC, tol, POINCARE_MAX_PERIOD);
}

static void test_samples_needed(void **state)
{
    (void)state;
    for (int p = 1; p <= POINCARE_MAX_PERIOD; p++) {
        const size_t need = poincare_samples_needed(p);
        /* every point seen three times, and at least 7 repeats behind a claim */
        assert_true(need >= 3 * (size_t)p);
        assert_true(need - (size_t)p >= 7);
        assert_true(need == 3 * (size_t)p || need == (size_t)p + 7);
    }
    assert_int_equal(poincare_samples_needed(1), 8);
    assert_int_equal(poincare_samples_needed(POINCARE_MAX_PERIOD), 96);
}

/* The whole-orbit rule: one sample per stroboscopic period is the stroboscopic rule; with
 * n_sub samples per period, two whole orbits of p periods and two samples more. */
static void test_lag_samples_needed(void **state)
{
    (void)state;
    for (int p = 1; p <= POINCARE_MAX_PERIOD; p++)
        assert_int_equal(poincare_lag_samples_needed(p, 1), poincare_samples_needed(p));
    assert_int_equal(poincare_lag_samples_needed(1, 45), 92);   /* 45-tooth pinion, shaft period */
    assert_int_equal(poincare_lag_samples_needed(2, 45), 182);
    assert_int_equal(poincare_lag_samples_needed(1, 3), 10);    /* 3 + max(5, 2, 7) */
    for (int n_sub = 2; n_sub <= 60; n_sub++)
        for (int p = 1; p <= 4; p++) {
            const size_t L = (size_t)p * (size_t)n_sub, need = poincare_lag_samples_needed(p, n_sub);
            assert_true(need >= 2 * L + 2);        /* a whole orbit compared with the one before, and the shrink test */
            assert_true(need - L >= 7);            /* never fewer comparisons than the stroboscopic rule */
        }
}

static void test_periods_exact_and_noisy(void **state)
{
    (void)state;
    const int periods[] = {1, 2, 3, 4, 5, 7, 12, 17, 32};
    for (size_t i = 0; i < sizeof periods / sizeof periods[0]; i++) {
        const int p = periods[i];
        const size_t n = poincare_samples_needed(p) + 5;
        double *exact = make_sequence(n, p, 0.0, 1000 + (unsigned long long)p);
        double *noisy = make_sequence(n, p, 1e-8, 2000 + (unsigned long long)p);
        if (detect(exact, n, 1e-6) != p) fail_msg("exact period %d: detected %d", p, detect(exact, n, 1e-6));
        if (detect(noisy, n, 1e-6) != p) fail_msg("noisy period %d: detected %d", p, detect(noisy, n, 1e-6));
        /* noise well above the tolerance: no period */
        if (detect(noisy, n, 1e-10) != 0) fail_msg("period %d at a tolerance below the noise: %d", p, detect(noisy, n, 1e-10));
        free(exact);
        free(noisy);
    }
}

static void test_random_is_aperiodic(void **state)
{
    (void)state;
    for (unsigned long long seed = 1; seed <= 20; seed++) {
        /* random points repeating only after 40 > POINCARE_MAX_PERIOD samples */
        double *rows = make_sequence(200, POINCARE_MAX_PERIOD + 8, 0.0, seed);
        assert_int_equal(detect(rows, 200, 1e-3), 0);
        free(rows);
    }
    /* fully random, even at a coarse 5 % tolerance */
    rng_state = 77;
    double *rows = calloc(300 * STRIDE, sizeof *rows);
    assert_non_null(rows);
    for (size_t i = 0; i < 300 * STRIDE; i++) rows[i] = uniform();
    assert_int_equal(detect(rows, 300, 0.05), 0);
    free(rows);
}

static void test_too_few_samples(void **state)
{
    (void)state;
    double *rows = make_sequence(40, 3, 0.0, 5);
    assert_int_equal(detect(rows, poincare_samples_needed(1) - 1, 1e-6), -1);  /* too short for anything */
    assert_int_equal(detect(rows, poincare_samples_needed(3) - 1, 1e-6), 0);   /* period 3 not yet provable */
    assert_int_equal(detect(rows, poincare_samples_needed(3), 1e-6), 3);
    free(rows);
    /* period 33 > POINCARE_MAX_PERIOD: aperiodic as far as the detector is concerned */
    double *long_period = make_sequence(200, POINCARE_MAX_PERIOD + 1, 0.0, 6);
    assert_int_equal(detect(long_period, 200, 1e-6), 0);
    free(long_period);
}

/* A period-3 orbit whose three points lie 1e-4 of the response's size apart: period 1
 * at a tolerance of 1e-3, period 3 at 1e-6. */
static void test_period3_hidden_at_coarse_tolerance(void **state)
{
    (void)state;
    const size_t n = 30;
    double *rows = calloc(n * STRIDE, sizeof *rows);
    assert_non_null(rows);
    const double size[NC] = {2e-5, 2e-5, 2e-5, 2e-5, 2e-5, 0.3, 0.3, 0.3, 0.3, 0.3};
    for (size_t k = 0; k < n; k++)
        for (int c = 0; c < NC; c++)
            rows[k * STRIDE + COL0 + c] = 0.5 * size[c] + 1e-4 * size[c] * sin(2.0 * M_PI * (double)(k % 3) / 3.0 + c);
    double tol[NC];
    poincare_tolerances(rows, n, STRIDE, COL0, NC, size, groups, 1e-3, NULL, tol);
    assert_int_equal(poincare_period(rows, n, STRIDE, COL0, NC, tol, POINCARE_MAX_PERIOD), 1);
    poincare_tolerances(rows, n, STRIDE, COL0, NC, size, groups, 1e-6, NULL, tol);
    assert_int_equal(poincare_period(rows, n, STRIDE, COL0, NC, tol, POINCARE_MAX_PERIOD), 3);
    /* p_max below the true period: not found */
    assert_int_equal(poincare_period(rows, n, STRIDE, COL0, NC, tol, 2), 0);
    free(rows);
}

static void test_nan_never_repeats(void **state)
{
    (void)state;
    double *rows = make_sequence(20, 1, 0.0, 9);
    rows[7 * STRIDE + COL0 + 4] = NAN;
    double tol[NC];
    for (int c = 0; c < NC; c++) tol[c] = 1.0;
    assert_int_equal(poincare_period(rows, 20, STRIDE, COL0, NC, tol, POINCARE_MAX_PERIOD), 0);
    free(rows);
}

static void test_tolerances(void **state)
{
    (void)state;
    /* two rows; coordinate c spreads by s[c] */
    const double s[4] = {1.0, 3.0, 0.0, 5.0};
    double rows[2][4] = {{0, 0, 7, 0}, {s[0], s[1], 7 + s[2], s[3]}};
    double tol[4];
    poincare_tolerances(&rows[0][0], 2, 4, 0, 4, NULL, NULL, 0.1, NULL, tol);
    for (int c = 0; c < 4; c++) assert_close(tol[c], 0.1 * s[c], 1e-15, 0, "own spread");
    /* extent beats a smaller spread; the floor beats both */
    const double ext[4] = {10, 1, 0, 0}, fl[4] = {0, 0, 0.25, 0};
    poincare_tolerances(&rows[0][0], 2, 4, 0, 4, ext, NULL, 0.1, fl, tol);
    assert_close(tol[0], 1.0, 1e-15, 0, "extent");
    assert_close(tol[1], 0.3, 1e-15, 0, "spread over extent");
    assert_close(tol[2], 0.25, 1e-15, 0, "floor");
    /* groups {0,1} and {2,3} take the largest size of their group */
    const int g[4] = {0, 0, 1, 1};
    poincare_tolerances(&rows[0][0], 2, 4, 0, 4, NULL, g, 0.1, NULL, tol);
    assert_close(tol[0], 0.3, 1e-15, 0, "group 0");
    assert_close(tol[1], 0.3, 1e-15, 0, "group 0");
    assert_close(tol[2], 0.5, 1e-15, 0, "group 1");
    assert_close(tol[3], 0.5, 1e-15, 0, "group 1");
}

/* x_k = L + a λ^k: with λ = 0.99 successive samples agree to tolerance long before the
 * sequence is near its limit; the convergence test must wait, the repeat test does not. */
static void test_converged_refuses_slow_convergence(void **state)
{
    (void)state;
    const size_t n = 24;
    double rows[24][NC], tol[NC];
    for (int c = 0; c < NC; c++) tol[c] = 1e-3;
    const double lambdas[2] = {0.99, 0.3};
    for (int i = 0; i < 2; i++) {
        const double lambda = lambdas[i];
        /* scale so that the largest difference is 0.9 tolerances */
        const double a = 0.9e-3 / (1.0 - lambda);
        for (size_t k = 0; k < n; k++)
            for (int c = 0; c < NC; c++) rows[k][c] = 1.0 + a * pow(lambda, (double)k);
        assert_int_equal(poincare_repeats(&rows[0][0], n, NC, 0, NC, tol, 1), 1);
        /* remainder of the newest samples: about a λ^(n−8) — 70 tolerances for 0.99, 1e-6 for 0.3 */
        const int expect = a * pow(lambda, (double)(n - 8)) <= tol[0];
        assert_int_equal(poincare_converged(&rows[0][0], n, NC, 0, NC, tol, 1, 8, NULL) != POINCARE_CREEPING, expect);
        assert_int_equal(expect, i == 1);
    }
    /* a dying alternation x_k = L + a (−0.95)^k: p = 2 differences are small, and the
     * p = 1 differences shrink — what settle.c reads as "collapsing onto period 1" */
    const size_t m = 40;
    double alt[40][NC];
    for (size_t k = 0; k < m; k++)
        for (int c = 0; c < NC; c++) alt[k][c] = 1.0 + 1e-2 * pow(-0.95, (double)k);
    assert_true(poincare_shrink_ratio(&alt[0][0], m, NC, 0, NC, tol, 1) < 0.9);
    /* a steady period-2 orbit does not shrink, and has converged at lag 2, not at lag 1 */
    for (size_t k = 0; k < m; k++)
        for (int c = 0; c < NC; c++) alt[k][c] = 1.0 + 1e-2 * ((k % 2) ? 1.0 : -1.0);
    assert_close(poincare_shrink_ratio(&alt[0][0], m, NC, 0, NC, tol, 1), 1.0, 1e-12, 0, "steady orbit");
    assert_int_equal(poincare_converged(&alt[0][0], m, NC, 0, NC, tol, 2, 8, NULL), POINCARE_NEGLIGIBLE_DIFFERENCES);
    assert_int_equal(poincare_repeats(&alt[0][0], m, NC, 0, NC, tol, 1), 0);
}

/* x_k = 1 + Σ a_i μ_i^k in every coordinate (tolerance 1e-3, floor fl), n samples. */
static void modes(double (*rows)[NC], size_t n, const double *a, const double *mu, int nmodes)
{
    for (size_t k = 0; k < n; k++)
        for (int c = 0; c < NC; c++) {
            double v = 1.0;
            for (int i = 0; i < nmodes; i++) v += a[i] * pow(mu[i], (double)k);
            rows[k][c] = v;
        }
}

static void test_converged(void **state)
{
    (void)state;
    enum { N = 40, G = 8 };
    double rows[N][NC], tol[NC], dist;
    for (int c = 0; c < NC; c++) tol[c] = 1e-3;
    /* a steady decay μ = 0.8 at lag 1 over 20 samples: R = 1 + μ, and the distance is, for a
     * pure geometric sequence exactly, the remainder a μ^(j+1) (in tolerances) of the sample
     * that closes the oldest of the newest G comparisons, j = 20 − 1 − G; over 40 samples its
     * differences have fallen below POINCARE_NEGLIGIBLE, and the distance is them */
    const double a1[1] = {2e-4}, mu1[1] = {0.8};
    modes(rows, 20, a1, mu1, 1);
    assert_int_equal(poincare_converged(&rows[0][0], 20, NC, 0, NC, tol, 1, G, &dist), POINCARE_EXTRAPOLATED);
    assert_close(dist, a1[0] * pow(0.8, 20 - G) / tol[0], 1e-6, 0, "distance of a steady decay");
    modes(rows, N, a1, mu1, 1);
    assert_int_equal(poincare_converged(&rows[0][0], N, NC, 0, NC, tol, 1, G, &dist), POINCARE_NEGLIGIBLE_DIFFERENCES);
    assert_close(dist, a1[0] * pow(0.8, N - 1 - G) * 0.2 / tol[0], 1e-6, 0, "negligible differences");
    assert_true(dist <= POINCARE_NEGLIGIBLE);
    /* the same at μ = 0.999 from a larger start: its differences are within tolerance
     * (repeats) long before its remainder is: not converged, the remainder as distance */
    const double a2[1] = {0.9e-3 / 0.001 * 1e-2}, mu2[1] = {0.999};
    modes(rows, N, a2, mu2, 1);
    assert_int_equal(poincare_repeats(&rows[0][0], N, NC, 0, NC, tol, 1), 1);
    assert_int_equal(poincare_converged(&rows[0][0], N, NC, 0, NC, tol, 1, G, &dist), POINCARE_CREEPING);
    assert_close(dist, a2[0] * pow(0.999, N - G) / tol[0], 1e-6, 0, "distance of a slow decay");
    /* an alternation growing by a multiplier −1.0015 (a period-1 orbit just past its period
     * doubling): the lag-2 differences are a few thousandths of a tolerance and repeat,
     * but R = 1 + μ² > 2: never converged */
    const double a3[1] = {5e-3}, mu3[1] = {-1.0015};
    modes(rows, N, a3, mu3, 1);
    assert_int_equal(poincare_repeats(&rows[0][0], N, NC, 0, NC, tol, 2), 1);
    assert_int_equal(poincare_converged(&rows[0][0], N, NC, 0, NC, tol, 2, G, &dist), POINCARE_CREEPING);
    assert_true(isinf(dist));
    /* the same alternation dying (−0.9) at lag 1: it alternates within the differences
     * (R < 1), so the remainder is within them: converged once they repeat */
    const double a4[1] = {4e-4}, mu4[1] = {-0.9};
    modes(rows, N, a4, mu4, 1);
    assert_int_equal(poincare_repeats(&rows[0][0], N, NC, 0, NC, tol, 1), 1);
    assert_int_equal(poincare_converged(&rows[0][0], N, NC, 0, NC, tol, 1, G, NULL), POINCARE_EXTRAPOLATED);
    /* a fast decay (0.3) on top of the growing alternation, seen as settle.c sees it,
     * through the newest 2p + G samples: while the decay fills the oldest samples compared
     * it passes for the sequence's (the trap settle.c waits out), and once it has died the
     * test refuses every window */
    const double a5[2] = {0.05, 5e-3}, mu5[2] = {0.3, -1.0015};
    double seq[80][NC];
    modes(seq, 80, a5, mu5, 2);
    int passes = 0;
    long last_pass = -1;
    for (size_t e = 2 * 2 + G; e <= 80; e++)
        if (poincare_converged(&seq[e - (2 * 2 + G)][0], 2 * 2 + G, NC, 0, NC, tol, 2, G, NULL) != POINCARE_CREEPING) {
            passes++;
            last_pass = (long)e;
        }
    printf("  fast decay over a growing alternation: %d windows pass, the last ending at sample %ld\n", passes,
           last_pass);
    assert_true(passes > 0);
    assert_true(last_pass < 40);
    /* noise (uncorrelated from sample to sample) of a thousandth of a tolerance and more,
     * on a constant: R ≈ 1, converged whatever its size below the tolerance */
    const double noise[3] = {1e-9, 1e-7, 3e-4};
    for (int i = 0; i < 3; i++) {
        unsigned long long h = 12345;
        for (size_t k = 0; k < N; k++)
            for (int c = 0; c < NC; c++) {
                h = h * 6364136223846793005ULL + 1442695040888963407ULL;
                rows[k][c] = 1.0 + noise[i] * ((double)(h >> 11) / 9007199254740992.0 - 0.5);
            }
        assert_int_equal(poincare_repeats(&rows[0][0], N, NC, 0, NC, tol, 1), 1);
        assert_int_equal(poincare_converged(&rows[0][0], N, NC, 0, NC, tol, 1, G, NULL),
                         i < 2 ? POINCARE_NEGLIGIBLE_DIFFERENCES : POINCARE_EXTRAPOLATED);
    }
    /* the q-differences phase by phase: a steady period-2 orbit keeps them (1), an
     * alternation dying onto period 1 at −0.99 shrinks them by μ² per 2 samples */
    double alt2[N][NC];
    for (size_t k = 0; k < N; k++)
        for (int c = 0; c < NC; c++) alt2[k][c] = 1.0 + 1e-2 * ((k % 2) ? 1.0 : -1.0);
    assert_close(poincare_phase_shrink(&alt2[0][0], N, NC, 0, NC, tol, 1, 2, G), 1.0, 1e-12, 0, "steady period 2");
    const double a6[1] = {1e-2}, mu6[1] = {-0.99};
    modes(alt2, N, a6, mu6, 1);
    assert_close(poincare_phase_shrink(&alt2[0][0], N, NC, 0, NC, tol, 1, 2, G), 0.99 * 0.99, 1e-9, 0, "dying alternation");
    assert_close(poincare_phase_shrink(&alt2[0][0], 1 + 2 + G - 1, NC, 0, NC, tol, 1, 2, G), 1.0, 0, 0, "too few");
    /* too few samples */
    assert_int_equal(poincare_converged(&rows[0][0], 2 + G - 1, NC, 0, NC, tol, 1, G, NULL), POINCARE_CREEPING);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_samples_needed),
        cmocka_unit_test(test_lag_samples_needed),
        cmocka_unit_test(test_periods_exact_and_noisy),
        cmocka_unit_test(test_random_is_aperiodic),
        cmocka_unit_test(test_too_few_samples),
        cmocka_unit_test(test_period3_hidden_at_coarse_tolerance),
        cmocka_unit_test(test_nan_never_repeats),
        cmocka_unit_test(test_tolerances),
        cmocka_unit_test(test_converged_refuses_slow_convergence),
        cmocka_unit_test(test_converged),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
