/* test_dynamics.c — the dynamics verdict of dynamics.h on synthetic data (no solver).
 *
 *  1. dynamics_closed_curve accepts the section of a torus — points x_j = c + a cos θ_j +
 *     b sin θ_j + d cos 2θ_j in ten coordinates of different sizes, θ_j = 2πρj for an
 *     irrational ρ, and the same near the resonance ρ ≈ 1/8 (eight clusters round the
 *     curve) — and refuses a cloud that fills a volume, points on a segment, points on a
 *     half circle, too few points, and points that do not move;
 *  2. dynamics_classify gives each rule's label, on either side of each bound.
 * tier: fast
 */
#include <stdlib.h>

#include "testutil.h"

#include "dynamics.h"

enum { DIM = 10, STRIDE = 12, COL0 = 1, NPTS = 33 };

static unsigned long long rng = 1;
static double uniform(void)
{
    rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
    return (double)(rng >> 11) * (1.0 / 9007199254740992.0);
}

/* Rows of STRIDE doubles, the state in columns COL0 …, the first column a time. */
static void torus_section(double *rows, size_t n, double rho, double harmonic)
{
    double a[DIM], b[DIM], c[DIM], d[DIM];
    rng = 7;
    for (int i = 0; i < DIM; i++) {
        const double size = i < 5 ? 1e-5 : 0.3;
        a[i] = size * (2 * uniform() - 1);
        b[i] = size * (2 * uniform() - 1);
        d[i] = harmonic * size * (2 * uniform() - 1);
        c[i] = size * 10 * uniform();
    }
    for (size_t j = 0; j < n; j++) {
        const double th = 2 * M_PI * rho * (double)j;
        rows[j * STRIDE] = (double)j;
        for (int i = 0; i < DIM; i++)
            rows[j * STRIDE + COL0 + i] = c[i] + a[i] * cos(th) + b[i] * sin(th) + d[i] * cos(2 * th);
    }
}

static void test_closed_curve(void **state)
{
    (void)state;
    double rows[NPTS * STRIDE];
    const double golden = (sqrt(5.0) - 1) / 2;
    torus_section(rows, NPTS, golden, 0.1);
    assert_true(dynamics_closed_curve(rows, NPTS, STRIDE, COL0, DIM));
    torus_section(rows, NPTS, 1.0 / 8 + 0.003, 0.1);
    assert_true(dynamics_closed_curve(rows, NPTS, STRIDE, COL0, DIM));
    /* too few points of the same curve */
    assert_false(dynamics_closed_curve(rows, DYN_CURVE_MIN_POINTS - 1, STRIDE, COL0, DIM));
    /* half the circle: a gap of π */
    torus_section(rows, NPTS, 0.5 / NPTS, 0.0);
    assert_false(dynamics_closed_curve(rows, NPTS, STRIDE, COL0, DIM));
    /* a cloud filling the volume */
    rng = 3;
    for (size_t j = 0; j < NPTS; j++)
        for (int i = 0; i < DIM; i++) rows[j * STRIDE + COL0 + i] = (i < 5 ? 1e-5 : 0.3) * uniform();
    assert_false(dynamics_closed_curve(rows, NPTS, STRIDE, COL0, DIM));
    /* a segment: every coordinate an affine function of one random parameter */
    for (size_t j = 0; j < NPTS; j++) {
        const double s = uniform();
        for (int i = 0; i < DIM; i++) rows[j * STRIDE + COL0 + i] = (1.0 + i) * s + i;
    }
    assert_false(dynamics_closed_curve(rows, NPTS, STRIDE, COL0, DIM));
    /* a fixed point */
    for (size_t j = 0; j < NPTS; j++)
        for (int i = 0; i < DIM; i++) rows[j * STRIDE + COL0 + i] = 1.0 + i;
    assert_false(dynamics_closed_curve(rows, NPTS, STRIDE, COL0, DIM));
}

static void test_classify(void **state)
{
    (void)state;
    const double T = 0.06; /* floor: DYN_LAMBDA_FLOOR / T ≈ 0.83 /s */
    const double floor_ = DYN_LAMBDA_FLOOR / T;
    /* rule 1: a repeat wins whatever λ₁ says */
    assert_int_equal(dynamics_classify(3, 1, 500.0, 1.0, T, NPTS, 0), DYN_PERIODIC);
    assert_int_equal(dynamics_classify(1, 0, NAN, NAN, T, 0, 0), DYN_PERIODIC);
    /* rule 2 */
    assert_int_equal(dynamics_classify(0, 0, NAN, NAN, T, NPTS, 1), DYN_UNDETERMINED);
    assert_int_equal(dynamics_classify(0, 1, 100.0, 1.0, T, 0, 1), DYN_UNDETERMINED);
    /* rule 3 on either side of 3 err and of the floor */
    const double err = 10.0;
    assert_int_equal(dynamics_classify(0, 1, DYN_ERR_FACTOR * err * 1.01, err, T, NPTS, 0), DYN_CHAOTIC);
    assert_int_equal(dynamics_classify(0, 1, DYN_ERR_FACTOR * err * 0.99, err, T, NPTS, 0), DYN_UNDETERMINED);
    assert_int_equal(dynamics_classify(0, 1, DYN_ERR_FACTOR * err * 0.99, err, T, NPTS, 1), DYN_QUASIPERIODIC);
    assert_int_equal(dynamics_classify(0, 1, floor_ * 1.01, 1e-3, T, NPTS, 1), DYN_CHAOTIC);
    assert_int_equal(dynamics_classify(0, 1, floor_ * 0.99, 1e-3, T, NPTS, 1), DYN_QUASIPERIODIC);
    /* rule 4's lower side, rule 5 */
    assert_int_equal(dynamics_classify(0, 1, -DYN_ERR_FACTOR * err * 0.99, err, T, NPTS, 1), DYN_QUASIPERIODIC);
    assert_int_equal(dynamics_classify(0, 1, -DYN_ERR_FACTOR * err * 1.01, err, T, NPTS, 1), DYN_UNDETERMINED);
    assert_int_equal(dynamics_classify(0, 1, 0.0, NAN, T, NPTS, 0), DYN_UNDETERMINED);
    assert_string_equal(dynamics_name(DYN_PERIODIC), "periodic");
    assert_string_equal(dynamics_name(DYN_QUASIPERIODIC), "quasiperiodic");
    assert_string_equal(dynamics_name(DYN_CHAOTIC), "chaotic");
    assert_string_equal(dynamics_name(DYN_UNDETERMINED), "undetermined");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_closed_curve),
        cmocka_unit_test(test_classify),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
