/* test_attractors.c — the grouping of attractors.h on synthetic sets built from known orbits:
 * a period-2 orbit given with both phases (one attractor), two distinct period-1 orbits
 * (two), two samples of one chaotic set (the Hénon map from two starts: one) against a
 * chaotic set of another size (two), periodic against chaotic (never one), a sequence
 * still converging (unsettled, not grouped), and ids matched along an axis.
 * tier: fast
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "attractors.h"

enum { DIM = 2, NPTS = 400 };

static unsigned long long rng_state;
static double uniform(void) /* [0, 1), 53 bits of a 64-bit LCG */
{
    rng_state = rng_state * 6364136223846793005ULL + 1442695040888963407ULL;
    return (double)(rng_state >> 11) * (1.0 / 9007199254740992.0);
}

/* A job over n points (DIM columns) with features min, max, mean of each coordinate taken
 * from the points themselves and scale/size their spread (floor: `floor`). */
static attr_job make_job(const double *pts, size_t n, int period, double floor_)
{
    attr_job j = {.settled = 1, .period = period, .n = n, .pts = pts, .stride = DIM, .col0 = 0};
    j.size = floor_;
    for (int c = 0; c < DIM; c++) {
        double lo = INFINITY, hi = -INFINITY, sum = 0;
        for (size_t k = 0; k < n; k++) {
            lo = fmin(lo, pts[k * DIM + c]);
            hi = fmax(hi, pts[k * DIM + c]);
            sum += pts[k * DIM + c];
        }
        j.feat[3 * c] = lo;
        j.feat[3 * c + 1] = hi;
        j.feat[3 * c + 2] = sum / (double)n;
        j.scale[c] = fmax(hi - lo, floor_);
        j.size = fmax(j.size, hi - lo);
    }
    return j;
}

/* n points cycling through the p points orbit (DIM each) from phase `phase`, with
 * relative noise. */
static double *cycle(const double *orbit, int p, int phase, size_t n, double noise)
{
    double *pts = malloc(n * DIM * sizeof *pts);
    assert_non_null(pts);
    for (size_t k = 0; k < n; k++)
        for (int c = 0; c < DIM; c++)
            pts[k * DIM + c] = orbit[((k + (size_t)phase) % (size_t)p) * DIM + c] * (1.0 + noise * (2 * uniform() - 1));
    return pts;
}

/* n points of the Hénon attractor (a = 1.4, b = 0.3) scaled by s, after 1000 iterations from
 * (x0, 0). */
static double *henon(double x0, double s, size_t n)
{
    double *pts = malloc(n * DIM * sizeof *pts), x = x0, y = 0.0;
    assert_non_null(pts);
    for (size_t k = 0; k < 1000 + n; k++) {
        const double xn = 1.0 - 1.4 * x * x + y;
        y = 0.3 * x;
        x = xn;
        if (k >= 1000) {
            pts[(k - 1000) * DIM] = s * x;
            pts[(k - 1000) * DIM + 1] = s * y;
        }
    }
    return pts;
}

static const attr_options *opts(void)
{
    static attr_options o;
    o = attractors_default_options(DIM, 3 * DIM);
    return &o;
}

static void test_period2_both_phases_one_attractor(void **state)
{
    (void)state;
    rng_state = 11;
    const double orbit[2 * DIM] = {1.0, -0.5, 0.2, 0.7};
    double *a = cycle(orbit, 2, 0, 17, 1e-5), *b = cycle(orbit, 2, 1, 17, 1e-5);
    attr_job ja = make_job(a, 17, 2, 1e-9), jb = make_job(b, 17, 2, 1e-9);
    /* the sequences differ point by point by the whole orbit's size, the sets do not */
    assert_true(fabs(a[0] - b[0]) > 0.5);
    assert_true(attractors_set_distance(&ja, &jb, DIM) < 1e-3);
    assert_true(attractors_same(&ja, &jb, opts()));
    free(a);
    free(b);
}

static void test_two_period1_orbits_two_attractors(void **state)
{
    (void)state;
    rng_state = 12;
    /* two fixed points 10 % of the response apart, a third sample of the first */
    const double p1[DIM] = {1.0, 0.5}, p2[DIM] = {1.1, 0.5};
    double *a = cycle(p1, 1, 0, 17, 1e-5), *b = cycle(p2, 1, 0, 17, 1e-5), *c = cycle(p1, 1, 0, 17, 1e-5);
    attr_job jobs[3] = {make_job(a, 17, 1, 1.0), make_job(b, 17, 1, 1.0), make_job(c, 17, 1, 1.0)};
    int label[3];
    size_t rep[3];
    assert_int_equal(attractors_group(jobs, 3, opts(), label, rep), 2);
    assert_int_equal(label[0], 0);
    assert_int_equal(label[1], 1);
    assert_int_equal(label[2], 0);
    assert_int_equal(rep[0], 0);
    assert_int_equal(rep[1], 1);
    /* and a period-1 orbit is not a period-2 one, however close */
    jobs[2].period = 2;
    assert_false(attractors_same(&jobs[0], &jobs[2], opts()));
    free(a);
    free(b);
    free(c);
}

static void test_two_samples_of_one_chaotic_set(void **state)
{
    (void)state;
    double *a = henon(0.1, 1.0, NPTS), *b = henon(-0.3, 1.0, NPTS), *c = henon(0.1, 1.5, NPTS);
    attr_job ja = make_job(a, NPTS, 0, 1e-9), jb = make_job(b, NPTS, 0, 1e-9), jc = make_job(c, NPTS, 0, 1e-9);
    /* different points of one set: no point of a is a point of b */
    assert_true(fabs(a[0] - b[0]) + fabs(a[1] - b[1]) > 1e-6);
    assert_true(attractors_same(&ja, &jb, opts()));
    assert_false(attractors_same(&ja, &jc, opts()));
    /* chaotic sets are not taken for still converging sequences */
    const double sc[DIM] = {ja.scale[0], ja.scale[1]};
    assert_false(attractors_converging(a, NPTS, DIM, 0, DIM, sc));
    assert_false(attractors_converging(a, 17, DIM, 0, DIM, sc));
    /* nor for a periodic attractor of the same envelope */
    attr_job jp = ja;
    jp.period = 3;
    assert_false(attractors_same(&ja, &jp, opts()));
    free(a);
    free(b);
    free(c);
}

static void test_converging_and_failed_are_not_grouped(void **state)
{
    (void)state;
    /* a period-2 orbit approached at 0.6 per sample: still converging */
    double pts[17 * DIM];
    for (int k = 0; k < 17; k++) {
        const double e = pow(0.6, k), sgn = k % 2 ? 1.0 : -1.0;
        pts[k * DIM] = sgn * 1.0 + e;
        pts[k * DIM + 1] = 0.5 - 0.3 * e;
    }
    const double scale[DIM] = {2.0, 1.0};
    assert_true(attractors_converging(pts, 17, DIM, 0, DIM, scale));
    attr_job jobs[3];
    rng_state = 13;
    const double p1[DIM] = {1.0, 0.5};
    double *a = cycle(p1, 1, 0, 17, 1e-5);
    jobs[0] = make_job(a, 17, 1, 1.0);
    jobs[1] = jobs[0];
    jobs[1].settled = 0;
    jobs[2] = jobs[0];
    int label[3];
    size_t rep[3];
    assert_int_equal(attractors_group(jobs, 3, opts(), label, rep), 1);
    assert_int_equal(label[0], 0);
    assert_int_equal(label[1], -1);
    assert_int_equal(label[2], 0);
    free(a);
}

static void test_match_along_axis(void **state)
{
    (void)state;
    /* known: ids 4 and 7; the next point holds 7's attractor slightly moved, 4's, and a new one */
    const double known[2 * 2] = {-20.0, 4.5, -11.0, 37.0};
    const double ksize[2] = {4.5, 37.0};
    const int kid[2] = {4, 7};
    const double cur[3 * 2] = {-11.5, 35.0, -19.5, 5.0, 60.0, 80.0};
    const double csize[3] = {35.0, 5.0, 80.0};
    int id[3];
    const int next = attractors_match(known, ksize, kid, 2, cur, csize, 3, 2, 0.5, 8, id);
    assert_int_equal(id[0], 7);
    assert_int_equal(id[1], 4);
    assert_int_equal(id[2], 8);
    assert_int_equal(next, 9);
    /* each known id once: two candidates for one id, the nearer wins */
    const double cur2[2 * 2] = {-20.0, 4.6, -20.0, 4.4};
    const double csize2[2] = {4.6, 4.4};
    attractors_match(known, ksize, kid, 1, cur2, csize2, 2, 2, 0.5, 8, id);
    assert_true((id[0] == 4) != (id[1] == 4));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_period2_both_phases_one_attractor),
        cmocka_unit_test(test_two_period1_orbits_two_attractors),
        cmocka_unit_test(test_two_samples_of_one_chaotic_set),
        cmocka_unit_test(test_converging_and_failed_are_not_grouped),
        cmocka_unit_test(test_match_along_axis),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
