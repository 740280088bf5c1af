/* nvector_kernels.c — nvector_kernels.h: serial vector operations with nvector_serial's
 * arithmetic, compiled with the project's flags.
 *
 * Each kernel computes what its nvector_serial.c counterpart computes, element by element
 * in the same order, including the special cases of LinearSum (a = b → a(x + y),
 * a = −b → a(x − y)); a linear combination sums its terms in the order i = 0, 1, … as
 * nvector_serial does.  Where two elements are taken at a time (SSE2 lanes, lanes.h), or
 * four (AVX, where the processor has it), the arithmetic per lane is the scalar IEEE
 * arithmetic, never contracted, so the results do not change. */
#include "nvector_kernels.h"

#include <float.h>
#include <math.h>
#include <string.h>

#include <nvector/nvector_serial.h>

#include "lanes.h"
#include "model.h"

#define VDATA(v) NV_DATA_S(v)
#define VLEN(v) NV_LENGTH_S(v)

#ifdef LANES
/* The gear state's length MODEL_NSTATE has loops of its own, in pairs of lanes (lanes.h),
 * unrolled, as the hot case. */
#define VK_LANES 1
/* loops over the state's five lane pairs unrolled: the loop's own instructions are a third
 * of those of so short a body */
#define VK_UNROLL _Pragma("GCC unroll 8")
#endif

static void vk_linear_sum(realtype a, N_Vector x, realtype b, N_Vector y, N_Vector z)
{
    const realtype *xd = VDATA(x), *yd = VDATA(y);
    realtype *zd = VDATA(z);
    const sunindextype n = VLEN(z);
#ifdef VK_LANES
    if (n == MODEL_NSTATE) {
        const v2d aa = {a, a}, bb = {b, b};
        if (a == b) {
            VK_UNROLL
            for (int j = 0; j < MODEL_NSTATE; j += 2) st2(zd + j, aa * (ld2(xd + j) + ld2(yd + j)));
        } else if (a == -b) {
            VK_UNROLL
            for (int j = 0; j < MODEL_NSTATE; j += 2) st2(zd + j, aa * (ld2(xd + j) - ld2(yd + j)));
        } else {
            VK_UNROLL
            for (int j = 0; j < MODEL_NSTATE; j += 2) st2(zd + j, aa * ld2(xd + j) + bb * ld2(yd + j));
        }
        return;
    }
#endif
    if (a == b)
        for (sunindextype i = 0; i < n; i++) zd[i] = a * (xd[i] + yd[i]);
    else if (a == -b)
        for (sunindextype i = 0; i < n; i++) zd[i] = a * (xd[i] - yd[i]);
    else
        for (sunindextype i = 0; i < n; i++) zd[i] = a * xd[i] + b * yd[i];
}

static void vk_scale(realtype c, N_Vector x, N_Vector z)
{
    const realtype *xd = VDATA(x);
    realtype *zd = VDATA(z);
    const sunindextype n = VLEN(z);
#ifdef VK_LANES
    if (n == MODEL_NSTATE) {
        /* most calls are copies, N_VScale(1, x, z): 1·x is x to the bit */
        if (c == 1.0) {
            if (zd != xd) memcpy(zd, xd, MODEL_NSTATE * sizeof *zd);
            return;
        }
        const v2d cc = {c, c};
        VK_UNROLL
        for (int j = 0; j < MODEL_NSTATE; j += 2) st2(zd + j, cc * ld2(xd + j));
        return;
    }
#endif
    for (sunindextype i = 0; i < n; i++) zd[i] = c * xd[i];
}

static void vk_const(realtype c, N_Vector z)
{
    realtype *zd = VDATA(z);
    const sunindextype n = VLEN(z);
    for (sunindextype i = 0; i < n; i++) zd[i] = c;
}

static void vk_abs(N_Vector x, N_Vector z)
{
    const realtype *xd = VDATA(x);
    realtype *zd = VDATA(z);
    const sunindextype n = VLEN(z);
    for (sunindextype i = 0; i < n; i++) zd[i] = fabs(xd[i]);
}

static void vk_inv(N_Vector x, N_Vector z)
{
    const realtype *xd = VDATA(x);
    realtype *zd = VDATA(z);
    const sunindextype n = VLEN(z);
    for (sunindextype i = 0; i < n; i++) zd[i] = 1.0 / xd[i];
}

static void vk_add_const(N_Vector x, realtype b, N_Vector z)
{
    const realtype *xd = VDATA(x);
    realtype *zd = VDATA(z);
    const sunindextype n = VLEN(z);
    for (sunindextype i = 0; i < n; i++) zd[i] = xd[i] + b;
}

static void vk_prod(N_Vector x, N_Vector y, N_Vector z)
{
    const realtype *xd = VDATA(x), *yd = VDATA(y);
    realtype *zd = VDATA(z);
    const sunindextype n = VLEN(z);
    for (sunindextype i = 0; i < n; i++) zd[i] = xd[i] * yd[i];
}

static realtype vk_wsqrsum(N_Vector x, N_Vector w)
{
    const realtype *xd = VDATA(x), *wd = VDATA(w);
    const sunindextype n = VLEN(x);
    realtype sum = 0.0;
#ifdef VK_LANES
    if (n == MODEL_NSTATE) {
        /* the squares two at a time, their sum in the order i = 0, 1, … */
        VK_UNROLL
        for (int j = 0; j < MODEL_NSTATE; j += 2) {
            const v2d p = ld2(xd + j) * ld2(wd + j), q = p * p;
            sum += q[0];
            sum += q[1];
        }
        return sum;
    }
#endif
    for (sunindextype i = 0; i < n; i++) {
        const realtype p = xd[i] * wd[i];
        sum += p * p;
    }
    return sum;
}

static realtype vk_wrms_norm(N_Vector x, N_Vector w)
{
    const realtype q = vk_wsqrsum(x, w) / (realtype)VLEN(x);
    return q <= 0.0 ? 0.0 : sqrt(q);
}

static realtype vk_max_norm(N_Vector x)
{
    const realtype *xd = VDATA(x);
    const sunindextype n = VLEN(x);
    realtype m = 0.0;
    for (sunindextype i = 0; i < n; i++)
        if (fabs(xd[i]) > m) m = fabs(xd[i]);
    return m;
}

#ifdef VK_LANES
/* z[i0 … i0+9] = Σ c_k X_k over the same elements, the ten sums held in registers: the
 * gear state's length, and the extended systems of the Lyapunov module are multiples of
 * it.  The block is read whole before it is written, so z may alias any X_k. */
_Static_assert(MODEL_NSTATE == 10, "the unrolled linear combination is written for 10 states");
static inline __attribute__((always_inline)) void combine_block_of_10(int nvec, const realtype *c, N_Vector *X, realtype *zd, sunindextype i0)
{
    const v2d c0 = {c[0], c[0]};
    const realtype *x0 = VDATA(X[0]) + i0;
    v2d a0 = c0 * ld2(x0), a1 = c0 * ld2(x0 + 2), a2 = c0 * ld2(x0 + 4), a3 = c0 * ld2(x0 + 6), a4 = c0 * ld2(x0 + 8);
    for (int k = 1; k < nvec; k++) {
        const v2d ck = {c[k], c[k]};
        const realtype *xk = VDATA(X[k]) + i0;
        a0 += ck * ld2(xk);
        a1 += ck * ld2(xk + 2);
        a2 += ck * ld2(xk + 4);
        a3 += ck * ld2(xk + 6);
        a4 += ck * ld2(xk + 8);
    }
    st2(zd + i0, a0);
    st2(zd + i0 + 2, a1);
    st2(zd + i0 + 4, a2);
    st2(zd + i0 + 6, a3);
    st2(zd + i0 + 8, a4);
}
#endif

/* z = Σ c_k X_k (k ≥ 3 terms) for any length: blocks of ten in registers, the rest vector
 * by vector into a local accumulator (the inner loop vectorises).  Apart from the hot
 * case of the gear state's length, so that its call stays lean. */
static __attribute__((noinline)) void combine_any_length(int nvec, const realtype *c, N_Vector *X, N_Vector z)
{
    realtype *zd = VDATA(z);
    const sunindextype n = VLEN(z);
    sunindextype i0 = 0;
#ifdef VK_LANES
    for (; i0 + 10 <= n; i0 += 10) combine_block_of_10(nvec, c, X, zd, i0);
#endif
    enum { BLOCK = 16 };
    for (; i0 < n; i0 += BLOCK) {
        const sunindextype m = n - i0 < BLOCK ? n - i0 : BLOCK;
        realtype acc[BLOCK];
        const realtype *x0 = VDATA(X[0]) + i0;
        for (sunindextype i = 0; i < m; i++) acc[i] = c[0] * x0[i];
        for (int k = 1; k < nvec; k++) {
            const realtype ck = c[k], *xk = VDATA(X[k]) + i0;
            for (sunindextype i = 0; i < m; i++) acc[i] += ck * xk[i];
        }
        for (sunindextype i = 0; i < m; i++) zd[i0 + i] = acc[i];
    }
}

/* z = Σ c_k X_k, element by element, so z may alias any X_k. */
static int vk_linear_combination(int nvec, realtype *c, N_Vector *X, N_Vector z)
{
    if (nvec < 1) return -1;
    if (nvec == 1) {
        vk_scale(c[0], X[0], z);
        return 0;
    }
    if (nvec == 2) {
        vk_linear_sum(c[0], X[0], c[1], X[1], z);
        return 0;
    }
#ifdef VK_LANES
    if (VLEN(z) == MODEL_NSTATE) {
        combine_block_of_10(nvec, c, X, VDATA(z), 0);
        return 0;
    }
#endif
    combine_any_length(nvec, c, X, z);
    return 0;
}

#if defined(VK_LANES) && defined(__x86_64__)
/* The same ten sums in lanes of four (AVX: 4 + 4 + 2), on processors that have it: each
 * lane is the same IEEE multiply and add in the same order as above — AVX without FMA,
 * so nothing is contracted — and the results are the same to the bit, in about half the
 * instructions.  vk_linear_combination stays for every other case. */
#define VK_AVX 1
typedef double v4d __attribute__((vector_size(32)));
__attribute__((target("avx"))) static inline v4d ld4(const double *p)
{
    v4d v;
    memcpy(&v, p, sizeof v);
    return v;
}
__attribute__((target("avx"))) static inline void combine_10_avx(int nvec, const realtype *c, N_Vector *X, realtype *zd,
                                                                   sunindextype i0)
{
    const v4d c0 = {c[0], c[0], c[0], c[0]};
    const v2d c0h = {c[0], c[0]};
    const realtype *x0 = VDATA(X[0]) + i0;
    v4d a0 = c0 * ld4(x0), a1 = c0 * ld4(x0 + 4);
    v2d a2 = c0h * ld2(x0 + 8);
    for (int k = 1; k < nvec; k++) {
        const v4d ck = {c[k], c[k], c[k], c[k]};
        const v2d ckh = {c[k], c[k]};
        const realtype *xk = VDATA(X[k]) + i0;
        a0 += ck * ld4(xk);
        a1 += ck * ld4(xk + 4);
        a2 += ckh * ld2(xk + 8);
    }
    memcpy(zd + i0, &a0, sizeof a0);
    memcpy(zd + i0 + 4, &a1, sizeof a1);
    st2(zd + i0 + 8, a2);
}

/* Twenty elements at once from i0: the state with one tangent vector (λ₁), each
 * coefficient and vector read once for both blocks of ten. */
__attribute__((target("avx"))) static inline void combine_20_avx(int nvec, const realtype *c, N_Vector *X, realtype *zd,
                                                                   sunindextype i0)
{
    const v4d c0 = {c[0], c[0], c[0], c[0]};
    const realtype *x0 = VDATA(X[0]) + i0;
    v4d a0 = c0 * ld4(x0), a1 = c0 * ld4(x0 + 4), a2 = c0 * ld4(x0 + 8), a3 = c0 * ld4(x0 + 12),
        a4 = c0 * ld4(x0 + 16);
    for (int k = 1; k < nvec; k++) {
        const v4d ck = {c[k], c[k], c[k], c[k]};
        const realtype *xk = VDATA(X[k]) + i0;
        a0 += ck * ld4(xk);
        a1 += ck * ld4(xk + 4);
        a2 += ck * ld4(xk + 8);
        a3 += ck * ld4(xk + 12);
        a4 += ck * ld4(xk + 16);
    }
    memcpy(zd + i0, &a0, sizeof a0);
    memcpy(zd + i0 + 4, &a1, sizeof a1);
    memcpy(zd + i0 + 8, &a2, sizeof a2);
    memcpy(zd + i0 + 12, &a3, sizeof a3);
    memcpy(zd + i0 + 16, &a4, sizeof a4);
}

/* The Lyapunov module's extended systems (multiples of the state's length) in blocks of
 * twenty and ten; apart, so that the call for the state itself stays lean. */
__attribute__((target("avx"), noinline)) static void combine_blocks_avx(int nvec, const realtype *c, N_Vector *X,
                                                                        realtype *zd, sunindextype n)
{
    sunindextype i0 = 0;
    for (; i0 + 2 * MODEL_NSTATE <= n; i0 += 2 * MODEL_NSTATE) combine_20_avx(nvec, c, X, zd, i0);
    if (i0 < n) combine_10_avx(nvec, c, X, zd, i0);
}

/* The gear state and multiples of its length with AVX; any other length, and one or two
 * terms, as vk_linear_combination does them. */
__attribute__((target("avx"))) static int vk_linear_combination_avx(int nvec, realtype *c, N_Vector *X, N_Vector z)
{
    if (nvec >= 3 && VLEN(z) == MODEL_NSTATE) {
        combine_10_avx(nvec, c, X, VDATA(z), 0);
        return 0;
    }
    if (nvec < 3 || VLEN(z) % MODEL_NSTATE != 0) return vk_linear_combination(nvec, c, X, z);
    combine_blocks_avx(nvec, c, X, VDATA(z), VLEN(z));
    return 0;
}
#endif

/* Z_k = a_k x + Y_k */
static int vk_scale_add_multi(int nvec, realtype *a, N_Vector x, N_Vector *Y, N_Vector *Z)
{
    if (nvec < 1) return -1;
    const realtype *xd = VDATA(x);
    const sunindextype n = VLEN(x);
    for (int k = 0; k < nvec; k++) {
        const realtype *yd = VDATA(Y[k]);
        realtype *zd = VDATA(Z[k]);
        for (sunindextype i = 0; i < n; i++) zd[i] = a[k] * xd[i] + yd[i];
    }
    return 0;
}

int nvector_kernels_error_weights(realtype rtol, N_Vector y, N_Vector atol, N_Vector w)
{
    const realtype *yd = VDATA(y), *ad = VDATA(atol);
    realtype *wd = VDATA(w);
    const sunindextype n = VLEN(y);
#ifdef VK_LANES
    if (n == MODEL_NSTATE) {
        const v2d r = {rtol, rtol}, one = {1.0, 1.0}, zero = {0.0, 0.0};
        v2l positive = {-1, -1};
        VK_UNROLL
        for (int j = 0; j < MODEL_NSTATE; j += 2) {
            const v2d d = r * abs2(ld2(yd + j)) + one * ld2(ad + j);
            positive &= d > zero;
            st2(wd + j, one / d);
        }
        return positive[0] && positive[1] ? 0 : -1;
    }
#endif
    int positive = 1;
    for (sunindextype i = 0; i < n; i++) {
        const realtype d = rtol * fabs(yd[i]) + 1.0 * ad[i];
        positive &= d > 0.0;
        wd[i] = 1.0 / d;
    }
    return positive ? 0 : -1;
}

int nvector_kernels_all_finite(const realtype *x, int nonzero)
{
#ifdef VK_LANES
    const v2d big = {DBL_MAX, DBL_MAX}, zero = {0.0, 0.0};
    v2l finite = {-1, -1}, nonzero_ = {-1, -1};
    VK_UNROLL
    for (int j = 0; j < MODEL_NSTATE; j += 2) {
        const v2d a = abs2(ld2(x + j));
        finite &= a <= big; /* false for inf and NaN */
        nonzero_ &= a != zero;
    }
    if (nonzero) finite &= nonzero_;
    return (finite[0] & finite[1]) != 0;
#else
    int ok = 1;
    for (int i = 0; i < MODEL_NSTATE; i++) ok &= (fabs(x[i]) <= DBL_MAX) & (!nonzero | (x[i] != 0.0));
    return ok;
#endif
}

void nvector_kernels_install_width(N_Vector v, int wide)
{
    v->ops->nvlinearsum = vk_linear_sum;
    v->ops->nvscale = vk_scale;
    v->ops->nvconst = vk_const;
    v->ops->nvabs = vk_abs;
    v->ops->nvinv = vk_inv;
    v->ops->nvaddconst = vk_add_const;
    v->ops->nvprod = vk_prod;
    v->ops->nvwsqrsumlocal = vk_wsqrsum;
    v->ops->nvwrmsnorm = vk_wrms_norm;
    v->ops->nvmaxnorm = vk_max_norm;
    v->ops->nvlinearcombination = vk_linear_combination;
#ifdef VK_AVX
    if (wide) v->ops->nvlinearcombination = vk_linear_combination_avx;
#else
    (void)wide;
#endif
    v->ops->nvscaleaddmulti = vk_scale_add_multi;
}

int nvector_kernels_wide(void)
{
#ifdef VK_AVX
    return __builtin_cpu_supports("avx") != 0;
#else
    return 0;
#endif
}

void nvector_kernels_install(N_Vector v) { nvector_kernels_install_width(v, nvector_kernels_wide()); }
