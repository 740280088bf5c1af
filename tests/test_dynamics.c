/* test_dynamics.c — the dynamics verdict of dynamics.h on synthetic data (no solver).
 *
 *  1. dynamics_closed_curve accepts the section of a torus — points x_j = c + a cos θ_j +
 *     b sin θ_j + d cos 2θ_j in ten coordinates of different sizes, θ_j = 2πρj for an
 *     irrational ρ, and the same near the resonance ρ ≈ 1/8 (eight clusters round the
 *     curve) — and refuses a cloud that fills a volume, points on a segment, points on a
 *     half circle, too few points, and points that do not move;
 *  2. dynamics_judge gives each rule's label, on either side of each bound, with its reason
 *     where the rules settle a disagreement (a repeat with λ₁ > Λ: bands or a passage, by
 *     the look after the window) or stay undetermined with λ₁ known — and dynamics_explain
 *     a sentence for exactly those.
 * tier: fast
 */
#include <stdlib.h>
#include <string.h>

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

/* The inputs of a job with the window's period p, λ₁ ± err, n points (closed curve or not)
 * and the look's period. */
static dynamics_inputs job(int p, int creeping, double lambda1, double err, size_t n, int curve, int look)
{
    return (dynamics_inputs){.period = p, .creeping = creeping, .have_lambda = isfinite(lambda1), .lambda1 = lambda1,
                             .err1 = err, .T = 0.06, .n_points = n, .closed_curve = curve, .look_period = look,
                             .look_points = 40};
}

static dynamics_kind judge(dynamics_inputs in, dynamics_why want_why)
{
    dynamics_why why;
    const dynamics_kind k = dynamics_judge(&in, &why);
    assert_int_equal(why, want_why);
    char text[400];
    dynamics_explain(k, why, &in, text, sizeof text);
    /* a reason where there is one, none where the rules needed none */
    assert_int_equal(text[0] != 0, want_why != DYN_WHY_NONE);
    return k;
}

static void test_judge(void **state)
{
    (void)state;
    const double T = 0.06; /* floor: DYN_LAMBDA_FLOOR / T ≈ 0.83 /s */
    const double floor_ = DYN_LAMBDA_FLOOR / T;
    const double err = 10.0, above = DYN_ERR_FACTOR * err * 1.01, below = DYN_ERR_FACTOR * err * 0.99;
    /* rule 1: without λ₁ a repeat is periodic, else undetermined */
    assert_int_equal(judge(job(1, 0, NAN, NAN, 0, 0, -1), DYN_WHY_NONE), DYN_PERIODIC);
    assert_int_equal(judge(job(0, 0, NAN, NAN, NPTS, 1, -1), DYN_WHY_NONE), DYN_UNDETERMINED);
    /* rule 2: a repeat is periodic while λ₁ ≤ Λ, whatever its sign ... */
    assert_int_equal(judge(job(3, 0, below, err, NPTS, 0, -1), DYN_WHY_NONE), DYN_PERIODIC);
    assert_int_equal(judge(job(3, 0, -500.0, 1.0, NPTS, 0, -1), DYN_WHY_NONE), DYN_PERIODIC);
    /* ... and with λ₁ > Λ never periodic: chaotic bands when the look repeats too, else a passage */
    assert_int_equal(judge(job(2, 0, above, err, NPTS, 0, 2), DYN_WHY_BANDS), DYN_CHAOTIC);
    assert_int_equal(judge(job(2, 0, above, err, NPTS, 0, 4), DYN_WHY_BANDS), DYN_CHAOTIC);
    assert_int_equal(judge(job(2, 0, above, err, NPTS, 0, 0), DYN_WHY_PASSAGE), DYN_UNDETERMINED);
    assert_int_equal(judge(job(2, 0, above, err, NPTS, 0, -1), DYN_WHY_PASSAGE), DYN_UNDETERMINED);
    assert_int_equal(judge(job(3, 0, 500.0, 1.0, NPTS, 0, 0), DYN_WHY_PASSAGE), DYN_UNDETERMINED);
    /* rule 3 */
    assert_int_equal(judge(job(0, 0, 100.0, 1.0, 0, 1, -1), DYN_WHY_NONE), DYN_UNDETERMINED);
    /* rule 4 on either side of 3 err and of the floor; a creeping window too */
    assert_int_equal(judge(job(0, 0, above, err, NPTS, 0, -1), DYN_WHY_NONE), DYN_CHAOTIC);
    assert_int_equal(judge(job(-1, 2, above, err, NPTS, 0, -1), DYN_WHY_NONE), DYN_CHAOTIC);
    assert_int_equal(judge(job(0, 0, below, err, NPTS, 0, -1), DYN_WHY_FILLS), DYN_UNDETERMINED);
    assert_int_equal(judge(job(0, 0, floor_ * 1.01, 1e-3, NPTS, 1, -1), DYN_WHY_NONE), DYN_CHAOTIC);
    /* rule 5: a creeping window is not settled, whatever the shape */
    assert_int_equal(judge(job(-1, 2, 0.0, err, NPTS, 1, -1), DYN_WHY_CREEPING), DYN_UNDETERMINED);
    assert_int_equal(judge(job(-1, 2, -above, err, NPTS, 0, 2), DYN_WHY_CREEPING), DYN_UNDETERMINED);
    /* rule 6 */
    assert_int_equal(judge(job(0, 0, below, err, NPTS, 1, -1), DYN_WHY_NONE), DYN_QUASIPERIODIC);
    assert_int_equal(judge(job(0, 0, floor_ * 0.99, 1e-3, NPTS, 1, -1), DYN_WHY_NONE), DYN_QUASIPERIODIC);
    assert_int_equal(judge(job(0, 0, -below, err, NPTS, 1, -1), DYN_WHY_NONE), DYN_QUASIPERIODIC);
    /* rule 7: contracting without a repeat — the look tells whether it settles later */
    assert_int_equal(judge(job(0, 0, -above, err, NPTS, 1, 3), DYN_WHY_SETTLES_LATER), DYN_UNDETERMINED);
    assert_int_equal(judge(job(0, 0, -above, err, NPTS, 1, 0), DYN_WHY_CONTRACTING), DYN_UNDETERMINED);
    assert_int_equal(judge(job(0, 0, -above, err, NPTS, 1, -1), DYN_WHY_CONTRACTING), DYN_UNDETERMINED);
    /* rule 8, and an error that is not a number */
    assert_int_equal(judge(job(0, 0, 0.0, NAN, NPTS, 0, -1), DYN_WHY_FILLS), DYN_UNDETERMINED);
    /* the reasons name the numbers they rest on */
    char text[400];
    const dynamics_inputs bands = job(2, 0, 109.3, 10.3, NPTS, 0, 2);
    dynamics_explain(DYN_CHAOTIC, DYN_WHY_BANDS, &bands, text, sizeof text);
    assert_non_null(strstr(text, "+109.3"));
    assert_non_null(strstr(text, "period 2"));
    assert_string_equal(dynamics_name(DYN_PERIODIC), "periodic");
    assert_string_equal(dynamics_name(DYN_QUASIPERIODIC), "quasiperiodic");
    assert_string_equal(dynamics_name(DYN_CHAOTIC), "chaotic");
    assert_string_equal(dynamics_name(DYN_UNDETERMINED), "undetermined");
    (void)T;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_closed_curve),
        cmocka_unit_test(test_judge),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
