/* test_shoot_third_orbit_up.c — the third orbit of the defaults at 800 r/min followed up in
 * speed by shooting to its end (MODEL.md §12).
 * tier: slow
 *
 * The orbit of tests/test_shoot_third_orbit.c (the basins' period-2 attractor of 34.6 μm
 * y_p p2p), followed up.  It gains tooth contacts (δ_y) and then ring bearing contacts
 * (y_g), one grazing after another: some 40 located between 821 and 842.1 r/min, half of
 * them within the last r/min, where its critical multiplier sweeps from −0.22 to −1 in 0.13
 * r/min and the continuation's steps fall to a few thousandths of a r/min.  It loses its
 * stability at a period doubling near 842.12 r/min and regains it at a second one near
 * 842.52 (a bubble of period 4 and beyond between them), so the end is checked by the
 * integrator 0.05 r/min either side: period 2 below, not period 2 above.  About 100 CPU-s:
 * the doubling comes after some 80 points of 18 segments each.
 */
#include "testutil.h"
#include "third_orbit.h"

static void test_third_orbit_up(void **state)
{
    (void)state;
    const double end = third_orbit_end(+1, 100, 0.05);
    assert_true(end > 800 && end < 900);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_third_orbit_up),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
