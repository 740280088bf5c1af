/* test_numtext.c — numtext.h: whole numbers read exactly and refused past their limit, never
 * wrapped (the values that wrapped a 32-bit or 64-bit parse among them), and doubles
 * written so that they read back as themselves.
 * tier: fast
 */
#include <float.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "numtext.h"

static void expect_whole(const char *text, uint64_t lo, uint64_t hi, numtext_result want, uint64_t want_v)
{
    uint64_t v = 12345;
    const numtext_result got = numtext_whole(text, lo, hi, &v);
    if (got != want) fail_msg("numtext_whole('%s', %llu, %llu) = %d, expected %d", text, (unsigned long long)lo,
                              (unsigned long long)hi, (int)got, (int)want);
    if (want == NUMTEXT_OK && v != want_v)
        fail_msg("numtext_whole('%s') = %llu, expected %llu", text, (unsigned long long)v, (unsigned long long)want_v);
    if (want != NUMTEXT_OK && v != 12345) fail_msg("numtext_whole('%s') wrote %llu on failure", text, (unsigned long long)v);
}

static void test_whole_digits(void **state)
{
    (void)state;
    expect_whole("0", 0, 10, NUMTEXT_OK, 0);
    expect_whole("  42\t", 0, 100, NUMTEXT_OK, 42);
    expect_whole("+7", 1, 10, NUMTEXT_OK, 7);
    expect_whole("18446744073709551615", 0, UINT64_MAX, NUMTEXT_OK, UINT64_MAX);
    /* the wraps of a 32-bit int, of a 64-bit one, and of a long: out of range, never small */
    expect_whole("4294967297", 1, 2147483647, NUMTEXT_ABOVE, 0);
    expect_whole("4294967298", 1, 2147483647, NUMTEXT_ABOVE, 0);
    expect_whole("99999999999", 1, 2147483647, NUMTEXT_ABOVE, 0);
    expect_whole("18446744073709551617", 0, UINT64_MAX, NUMTEXT_ABOVE, 0);
    expect_whole("99999999999999999999999999999999999999999999", 0, UINT64_MAX, NUMTEXT_ABOVE, 0);
    char longest[300];
    memset(longest, '9', sizeof longest - 1);
    longest[sizeof longest - 1] = '\0';
    expect_whole(longest, 0, UINT64_MAX, NUMTEXT_ABOVE, 0);
    expect_whole("0", 1, 10, NUMTEXT_BELOW, 0);
    expect_whole("11", 1, 10, NUMTEXT_ABOVE, 0);
}

static void test_whole_number_forms(void **state)
{
    (void)state;
    expect_whole("1e3", 0, 10000, NUMTEXT_OK, 1000);
    expect_whole("64.0", 0, 100, NUMTEXT_OK, 64);
    expect_whole("1e12", 1, 1000000000, NUMTEXT_ABOVE, 0);
    expect_whole("9007199254740992.0", 0, UINT64_MAX, NUMTEXT_OK, NUMTEXT_EXACT_MAX);
    expect_whole("1e16", 0, UINT64_MAX, NUMTEXT_ABOVE, 0);
    expect_whole("1e400", 0, UINT64_MAX, NUMTEXT_ABOVE, 0);
    expect_whole("-1", 0, 10, NUMTEXT_BELOW, 0);
    expect_whole("-1e3", 0, 10, NUMTEXT_BELOW, 0);
    expect_whole("-0", 0, 10, NUMTEXT_OK, 0);
    expect_whole("1.5", 0, 10, NUMTEXT_NOT_WHOLE, 0);
    expect_whole("1e-400", 0, 10, NUMTEXT_NOT_WHOLE, 0);
    expect_whole("", 0, 10, NUMTEXT_NOT_NUMBER, 0);
    expect_whole("   ", 0, 10, NUMTEXT_NOT_NUMBER, 0);
    expect_whole("abc", 0, 10, NUMTEXT_NOT_NUMBER, 0);
    expect_whole("0x10", 0, 100, NUMTEXT_NOT_NUMBER, 0);
    expect_whole("inf", 0, 10, NUMTEXT_NOT_NUMBER, 0);
    expect_whole("nan", 0, 10, NUMTEXT_NOT_NUMBER, 0);
    expect_whole("3 4", 0, 100, NUMTEXT_NOT_NUMBER, 0);
    expect_whole("1/2", 0, 100, NUMTEXT_NOT_NUMBER, 0);
}

/* The text reads back as v (exact) or within tol (near), and no shorter precision from 12
 * on would do. */
static void expect_text(double v, double tol, const char *want)
{
    char buf[NUMTEXT_MAX];
    if (tol == 0)
        numtext_exact(v, buf);
    else
        numtext_near(v, tol, buf);
    if (strcmp(buf, want)) fail_msg("text of %.17g (tol %g): '%s', expected '%s'", v, tol, buf, want);
    if (!(fabs(strtod(buf, NULL) - v) <= tol)) fail_msg("'%s' does not read back as %.17g", buf, v);
}

static void test_exact(void **state)
{
    (void)state;
    /* short decimals: %.12g's own text */
    expect_text(1000, 0, "1000");
    expect_text(0.1, 0, "0.1");
    expect_text(1297.8, 0, "1297.8");
    expect_text(1e-7, 0, "1e-07");
    expect_text(0, 0, "0");
    /* values that %.12g merged keep every digit they need */
    expect_text(1000.1234567890123, 0, "1000.1234567890123");
    expect_text(1000.1234567890124, 0, "1000.1234567890124");
    expect_text(123456789012345.0, 0, "123456789012345");
    expect_text(123456789012349.0, 0, "123456789012349");
    expect_text(0.1 + 0.2, 0, "0.30000000000000004");
    /* every value reads back exactly, however it was made */
    for (int i = 0; i < 2000; i++) {
        const double v = (i % 2 ? -1 : 1) * exp(0.037 * i - 40) * (1 + DBL_EPSILON * i);
        char buf[NUMTEXT_MAX];
        numtext_exact(v, buf);
        if (strtod(buf, NULL) != v) fail_msg("'%s' does not read back as %.17g", buf, v);
    }
}

static void test_near(void **state)
{
    (void)state;
    /* a range's points as the plan computes them, a + i·h: the decimal meant */
    expect_text(0.1 + 2 * 0.1, 2 * DBL_EPSILON * 0.3, "0.3");
    expect_text(-1 + 11 * 0.1, 2 * DBL_EPSILON * 2.1, "0.1");
    /* a point of 16 significant digits keeps them */
    expect_text(1000.123456789012 + 3 * 1e-3, 2 * DBL_EPSILON * 1000.2, "1000.126456789012");
    /* tol 0 is numtext_exact */
    expect_text(0.1 + 0.2, 0, "0.30000000000000004");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_whole_digits),
        cmocka_unit_test(test_whole_number_forms),
        cmocka_unit_test(test_exact),
        cmocka_unit_test(test_near),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
