/* lanes.h — pairs of doubles for the hot loops over the state and the observer's channels.
 *
 * GNU C vector extensions (gcc, clang); on x86-64 these are SSE2 registers, the baseline, so
 * nothing depends on the processor.  Each lane does the scalar IEEE operation — nothing is
 * contracted or reassociated — so a loop written with them gives results identical to the
 * bit to the same loop written element by element.  LANES is defined where they exist;
 * code that uses them keeps an element-by-element form for other compilers.
 */
#ifndef GS_LANES_H
#define GS_LANES_H

#include <string.h>

#if defined(__GNUC__)
#define LANES 1
#ifdef __SSE2__
#include <emmintrin.h>
#endif

typedef double v2d __attribute__((vector_size(16)));
typedef long long v2l __attribute__((vector_size(16))); /* a lane mask: all ones or zero */

static inline v2d ld2(const double *p)
{
    v2d v;
    memcpy(&v, p, sizeof v);
    return v;
}

static inline void st2(double *p, v2d v) { memcpy(p, &v, sizeof v); }

static inline v2d splat2(double x) { return (v2d){x, x}; }

/* lane by lane mask ? a : b */
static inline v2d select2(v2l mask, v2d a, v2d b)
{
    v2l ia, ib;
    memcpy(&ia, &a, sizeof ia);
    memcpy(&ib, &b, sizeof ib);
    const v2l r = (mask & ia) | (~mask & ib);
    v2d out;
    memcpy(&out, &r, sizeof out);
    return out;
}

/* lane by lane a < b ? a : b, and a > b ? a : b, exactly as the C conditionals (NaNs and
 * zeros of either sign included): SSE2's minpd and maxpd return their second operand
 * unless the first is smaller (larger), in one instruction */
static inline v2d min2(v2d a, v2d b)
{
#ifdef __SSE2__
    return _mm_min_pd(a, b);
#else
    return select2(a < b, a, b);
#endif
}

static inline v2d max2(v2d a, v2d b)
{
#ifdef __SSE2__
    return _mm_max_pd(a, b);
#else
    return select2(a > b, a, b);
#endif
}

/* |v|: the sign bit cleared, as fabs does */
static inline v2d abs2(v2d v)
{
    const v2l no_sign = {0x7fffffffffffffffLL, 0x7fffffffffffffffLL};
    return select2(no_sign, v, splat2(0.0));
}
#endif

#endif
