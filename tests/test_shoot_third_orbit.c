/* test_shoot_third_orbit.c — the third orbit of the defaults at 800 r/min followed down in
 * speed by shooting to its end (MODEL.md §12).
 * tier: slow
 *
 * The period-2 attractor of results/basins/basin_fractions with the largest y_p p2p (its
 * representative job run again from its own start) is the stable orbit at 800 r/min; going
 * down it gains one bearing contact after another (the ring's y_g: a dozen grazings between
 * 792 and 772 r/min) and loses its stability at a period doubling near 772 r/min.  0.5 r/min
 * above the end the integrator from the orbit stays on period 2, 0.5 r/min below it does
 * not.  About 45 CPU-s: the branch reaches the doubling in
 * some 30 points of 18 segments each.
 *
 * The other end, going up, is tests/test_shoot_third_orbit_up.c.
 */
#include "testutil.h"
#include "third_orbit.h"

static void test_third_orbit_down(void **state)
{
    (void)state;
    const double end = third_orbit_end(-1, 40, 0.5);
    assert_true(end > 700 && end < 800);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_third_orbit_down),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
