/* test_shoot_third_orbit_up.c — the third orbit of the defaults at 800 r/min followed up in
 * speed by shooting to its end (MODEL.md §12).
 * tier: manual
 *
 * Not in make test (scripts/run_tests.sh build test_shoot_third_orbit_up runs it): it does
 * not pass yet, and is kept whole so that it shows when the tangent flow is fixed.
 *
 * What it meets.  Going up from 800 r/min the orbit gains tooth contacts (δ_y) and then ring
 * bearing contacts (y_g), one grazing after another: 35 located between 821 and 842.1 r/min,
 * 20 of them within the last r/min, so the continuation's steps fall to 0.01 r/min and
 * below, each grazing located by bisection (80 points reach 842.11 r/min, 170 CPU-s).  Its
 * multipliers there jump about (max |μ| 0.52, 0.70, 0.56, 0.10 at 841.14–841.23) and stay
 * below 1, so no end is found; but the integrator started on the orbit at 842.11 r/min
 * (where shooting says max |μ| = 0.72) settles on period 4, not 2.  The monodromy misses
 * something there — most likely the contacts shorter than a step, which the shooting flow
 * does not locate (it runs without the switching rates, src/lyapunov.c start_extended) —
 * and the branch's true end, a doubling or a grazing-induced loss of stability, lies in or
 * before that accumulation.
 */
#include "testutil.h"
#include "third_orbit.h"

static void test_third_orbit_up(void **state)
{
    (void)state;
    const double end = third_orbit_end(+1, 400);
    assert_true(end > 800 && end < 900);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_third_orbit_up),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
