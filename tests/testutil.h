/* testutil.h — shared helpers of the cmocka tests. */
#ifndef GS_TESTUTIL_H
#define GS_TESTUTIL_H

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

/* |a − b| ≤ max(rel·|b|, abs), with a message naming what was compared. */
#define assert_close(a, b, rel, abs_tol, what)                                                   \
    do {                                                                                         \
        double a_ = (a), b_ = (b);                                                               \
        double tol_ = fmax((rel) * fabs(b_), (abs_tol));                                         \
        if (!(fabs(a_ - b_) <= tol_))                                                            \
            fail_msg("%s: got %.12g, expected %.12g (|diff| %.3g > tol %.3g)", (what), a_, b_,   \
                     fabs(a_ - b_), tol_);                                                       \
    } while (0)

#endif
