/* test_nvector_kernels.c — the project's vector kernels (nvector_kernels.h) compute what
 * SUNDIALS' own nvector_serial computes, to the bit.
 *
 * Why this can fail: the solvers' results are promised unchanged by the kernels (and by
 * an optimised SUNDIALS, `make sundials`): a kernel that sums in another order, contracts
 * a multiply and an add, takes a shortcut that changes a zero's sign or a NaN, or
 * mishandles a length that is not the state's, or a combination whose output is one of
 * its inputs, changes the last bits of every trajectory.  Each operation is run on the
 * same inputs — random values mixed with zeros of both signs, subnormals, huge values —
 * on vectors with SUNDIALS' serial operations (fused operations on, as integ.c enables
 * them) and on vectors with the kernels, in both widths where the processor has AVX, for
 * the state's length, its multiples (the Lyapunov systems) and other lengths; the outputs
 * are compared with memcmp.  The error weights and the finiteness test, which have no
 * single SUNDIALS counterpart, are compared with SUNDIALS' own sequence of operations
 * and with the C expression they stand for.
 * tier: fast
 */
#include <float.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include "model.h"
#include "nvector_kernels.h"

enum { NV = 9 };  /* vectors per set: up to eight terms and an output */

static SUNContext ctx;

typedef struct {
    N_Vector v[NV];
} vec_set;

static uint64_t rng = 0x9e3779b97f4a7c15ULL;

static double draw(void)
{
    rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
    const uint64_t r = rng >> 11;
    switch (r % 16) {
    case 0: return 0.0;
    case 1: return -0.0;
    case 2: return 4.9e-320 * (double)(r % 7);          /* subnormal */
    case 3: return -1e300;
    case 4: return 1.0;
    default: return ((double)(r % 2000001) - 1e6) * 1e-3 * (r % 3 ? 1.0 : 1e-9);
    }
}

/* Three sets of n-element vectors with the same contents: SUNDIALS' operations, the
 * two-lane kernels, the wide kernels. */
static void make_sets(sunindextype n, vec_set *ref, vec_set *base, vec_set *wide)
{
    for (int k = 0; k < NV; k++) {
        ref->v[k] = N_VNew_Serial(n, ctx);
        base->v[k] = N_VNew_Serial(n, ctx);
        wide->v[k] = N_VNew_Serial(n, ctx);
        assert_non_null(ref->v[k]);
        assert_non_null(base->v[k]);
        assert_non_null(wide->v[k]);
        assert_int_equal(N_VEnableFusedOps_Serial(ref->v[k], SUNTRUE), 0);
        nvector_kernels_install_width(base->v[k], 0);
        nvector_kernels_install_width(wide->v[k], nvector_kernels_wide());
        for (sunindextype i = 0; i < n; i++)
            NV_Ith_S(ref->v[k], i) = NV_Ith_S(base->v[k], i) = NV_Ith_S(wide->v[k], i) = draw();
    }
}

static void free_sets(vec_set *a, vec_set *b, vec_set *c)
{
    for (int k = 0; k < NV; k++) {
        N_VDestroy(a->v[k]);
        N_VDestroy(b->v[k]);
        N_VDestroy(c->v[k]);
    }
}

static void same_vector(N_Vector want, N_Vector got, const char *what, sunindextype n, int width)
{
    if (memcmp(NV_DATA_S(want), NV_DATA_S(got), (size_t)n * sizeof(realtype)) != 0) {
        for (sunindextype i = 0; i < n; i++)
            if (memcmp(&NV_Ith_S(want, i), &NV_Ith_S(got, i), sizeof(realtype)))
                fail_msg("%s, length %ld, %s kernels: element %ld is %.17g, SUNDIALS gives %.17g", what, (long)n,
                         width ? "wide" : "two-lane", (long)i, NV_Ith_S(got, i), NV_Ith_S(want, i));
    }
}

static void same_number(realtype want, realtype got, const char *what, sunindextype n, int width)
{
    if (memcmp(&want, &got, sizeof want) != 0)
        fail_msg("%s, length %ld, %s kernels: %.17g, SUNDIALS gives %.17g", what, (long)n, width ? "wide" : "two-lane",
                 got, want);
}

/* A set's vectors to the reference set's contents (operations write some). */
static void resync(const vec_set *ref, vec_set *s, sunindextype n)
{
    for (int k = 0; k < NV; k++) memcpy(NV_DATA_S(s->v[k]), NV_DATA_S(ref->v[k]), (size_t)n * sizeof(realtype));
}

static void check_length(sunindextype n)
{
    vec_set ref, base, wide;
    make_sets(n, &ref, &base, &wide);
    vec_set *sets[2] = {&base, &wide};
    char what[96];
    static const double pairs[][2] = {{1.5, -0.25}, {2.0, 2.0}, {-3.0, 3.0}, {1.0, 1e-300}, {1e-8, 1.0}};
    for (int w = 0; w < 2; w++) {
        vec_set *s = sets[w];
        resync(&ref, s, n); /* the reference's contents as they are now */
        N_Vector *R = ref.v, *S = s->v;
        for (size_t p = 0; p < sizeof pairs / sizeof pairs[0]; p++) {
            N_VLinearSum(pairs[p][0], R[0], pairs[p][1], R[1], R[8]);
            N_VLinearSum(pairs[p][0], S[0], pairs[p][1], S[1], S[8]);
            snprintf(what, sizeof what, "LinearSum(%g, x, %g, y)", pairs[p][0], pairs[p][1]);
            same_vector(R[8], S[8], what, n, w);
        }
        static const double scales[] = {1.0, -2.5, 0.0};
        for (size_t c = 0; c < sizeof scales / sizeof scales[0]; c++) {
            N_VScale(scales[c], R[2], R[8]);
            N_VScale(scales[c], S[2], S[8]);
            snprintf(what, sizeof what, "Scale(%g)", scales[c]);
            same_vector(R[8], S[8], what, n, w);
        }
        N_VScale(1.0, R[3], R[3]);
        N_VScale(1.0, S[3], S[3]);
        same_vector(R[3], S[3], "Scale(1) in place", n, w);
        N_VConst(-0.0, R[8]);
        N_VConst(-0.0, S[8]);
        same_vector(R[8], S[8], "Const(-0)", n, w);
        N_VAbs(R[4], R[8]);
        N_VAbs(S[4], S[8]);
        same_vector(R[8], S[8], "Abs", n, w);
        N_VInv(R[4], R[8]);
        N_VInv(S[4], S[8]);
        same_vector(R[8], S[8], "Inv", n, w);
        N_VAddConst(R[4], 0.125, R[8]);
        N_VAddConst(S[4], 0.125, S[8]);
        same_vector(R[8], S[8], "AddConst", n, w);
        N_VProd(R[4], R[5], R[8]);
        N_VProd(S[4], S[5], S[8]);
        same_vector(R[8], S[8], "Prod", n, w);
        same_number(N_VWrmsNorm(R[6], R[7]), N_VWrmsNorm(S[6], S[7]), "WrmsNorm", n, w);
        same_number(N_VWSqrSumLocal(R[6], R[7]), N_VWSqrSumLocal(S[6], S[7]), "WSqrSumLocal", n, w);
        same_number(N_VMaxNorm(R[6]), N_VMaxNorm(S[6]), "MaxNorm", n, w);
        realtype c[8] = {0.7, -1.25, 3e-3, 1.0, -0.0, 2.5e10, -7.0, 1e-12};
        for (int nvec = 1; nvec <= 8; nvec++) {
            assert_int_equal(N_VLinearCombination(nvec, c, R, R[8]), 0);
            assert_int_equal(N_VLinearCombination(nvec, c, S, S[8]), 0);
            snprintf(what, sizeof what, "LinearCombination of %d", nvec);
            same_vector(R[8], S[8], what, n, w);
            /* the output one of the inputs, as ERKStep's stages have it */
            assert_int_equal(N_VLinearCombination(nvec, c, R, R[0]), 0);
            assert_int_equal(N_VLinearCombination(nvec, c, S, S[0]), 0);
            snprintf(what, sizeof what, "LinearCombination of %d into its first term", nvec);
            same_vector(R[0], S[0], what, n, w);
        }
        realtype a[3] = {0.5, -2.0, 1e-3};
        assert_int_equal(N_VScaleAddMulti(3, a, R[1], R + 2, R + 5), 0);
        assert_int_equal(N_VScaleAddMulti(3, a, S[1], S + 2, S + 5), 0);
        for (int k = 5; k < 8; k++) same_vector(R[k], S[k], "ScaleAddMulti", n, w);
    }

    /* the error weights: SUNDIALS' sequence for scalar rtol and vector atol (arkEwtSetSV,
     * cvEwtSetSV) on the reference vectors, against the kernel on each width */
    const realtype rtol = 1e-8;
    N_VAbs(ref.v[4], ref.v[8]);
    for (sunindextype i = 0; i < n; i++) NV_Ith_S(ref.v[5], i) = fabs(NV_Ith_S(ref.v[5], i)) + 1e-12;
    N_VLinearSum(rtol, ref.v[8], 1.0, ref.v[5], ref.v[8]);
    N_VInv(ref.v[8], ref.v[8]);
    for (int w = 0; w < 2; w++) {
        resync(&ref, sets[w], n);
        assert_int_equal(nvector_kernels_error_weights(rtol, sets[w]->v[4], sets[w]->v[5], sets[w]->v[7]), 0);
        same_vector(ref.v[8], sets[w]->v[7], "error weights", n, w);
    }
    NV_Ith_S(base.v[5], n - 1) = -1.0; /* a denominator below zero is refused */
    assert_int_equal(nvector_kernels_error_weights(0.0, base.v[4], base.v[5], base.v[7]), -1);
    free_sets(&ref, &base, &wide);
}

static void test_kernels_equal_sundials(void **state)
{
    (void)state;
    static const sunindextype lengths[] = {MODEL_NSTATE, 2 * MODEL_NSTATE, 3 * MODEL_NSTATE, 11 * MODEL_NSTATE,
                                           7, 16, 1};
    for (size_t i = 0; i < sizeof lengths / sizeof lengths[0]; i++)
        for (int rep = 0; rep < 20; rep++) check_length(lengths[i]);
}

static void test_all_finite(void **state)
{
    (void)state;
    const double specials[] = {0.0, -0.0, INFINITY, -INFINITY, NAN, DBL_MAX, -DBL_MAX, DBL_TRUE_MIN, 1.0};
    for (int rep = 0; rep < 200; rep++) {
        double x[MODEL_NSTATE];
        for (int i = 0; i < MODEL_NSTATE; i++)
            x[i] = (rep + i) % 5 ? draw() : specials[(size_t)(rep * 7 + i) % (sizeof specials / sizeof specials[0])];
        int finite = 1, plain = 1;
        for (int i = 0; i < MODEL_NSTATE; i++) {
            finite &= isfinite(x[i]) != 0;
            plain &= isfinite(x[i]) && x[i] != 0.0;
        }
        assert_int_equal(nvector_kernels_all_finite(x, 0), finite);
        assert_int_equal(nvector_kernels_all_finite(x, 1), plain);
    }
}

static int setup(void **state)
{
    (void)state;
    return SUNContext_Create(NULL, &ctx);
}

static int teardown(void **state)
{
    (void)state;
    return SUNContext_Free(&ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_kernels_equal_sundials),
        cmocka_unit_test(test_all_finite),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
