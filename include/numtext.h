/* numtext.h — numbers as text (src/numtext.c): the one parser of whole numbers — every
 * count, id, seed and shard of a command line or a spec — and the text of a double that
 * reads back as the value it stands for (the values of a sweep's axes).
 *
 * Whole numbers.  numtext_whole reads decimal digits exactly, however many there are: a
 * value past the limit is out of range, never wrapped (4294967297 is not 1).  As a spec may
 * write a count in the form of a number ("1e3", "64.0"), such text is taken when its value
 * is whole and at most 2^53 (where every whole double is exact).  Blanks around the text
 * are ignored; a sign '+' is taken, '−' makes a number below any limit here (all ≥ 0).
 *
 * Exact text.  A double's text for a table and for config_set (params.h) alike: the
 * shortest of %.12g … %.17g that reads back as the value (numtext_exact), which is %.12g's
 * own text for every value of at most 12 significant digits; or, for a value computed from
 * others (a range's i-th point), the shortest of them within the computation's rounding of
 * it (numtext_near), so that 0.1:0.3:0.1 ends at "0.3", not at 0.30000000000000004.
 */
#ifndef GS_NUMTEXT_H
#define GS_NUMTEXT_H

#include <stddef.h>
#include <stdint.h>

#include "status.h"

typedef enum {
    NUMTEXT_OK = 0,
    NUMTEXT_NOT_NUMBER,     /* empty, or not a number at all */
    NUMTEXT_NOT_WHOLE,      /* a number with a fraction, or not finite */
    NUMTEXT_BELOW,          /* a whole number below lo (a negative one too) */
    NUMTEXT_ABOVE           /* a whole number above hi */
} numtext_result;

/* 2^53: the largest whole number given in the form of a number ("9e15") that is taken. */
#define NUMTEXT_EXACT_MAX 9007199254740992ULL

/* The whole number in text, in [lo, hi], into *out (left alone unless NUMTEXT_OK). */
numtext_result numtext_whole(const char *text, uint64_t lo, uint64_t hi, uint64_t *out);

/* numtext_whole as a spec key's check: GS_ERR_INPUT with err = "KEY: 'TEXT' is not a whole
 * number (WHAT: LO … HI)" or "KEY: 'TEXT' is out of range (WHAT: LO … HI)". */
gs_status numtext_count(const char *key, const char *text, uint64_t lo, uint64_t hi, const char *what, uint64_t *out,
                        char *err, size_t errlen);

/* Room for every text below: "-1.2345678901234567e-308" and its terminator. */
enum { NUMTEXT_MAX = 32 };

/* The shortest of %.12g … %.17g of v that reads back as v. */
void numtext_exact(double v, char buf[NUMTEXT_MAX]);

/* The exact text (numtext_exact) of the value of the shortest of %.12g … %.17g of v that is
 * within tol of v (tol ≥ 0). */
void numtext_near(double v, double tol, char buf[NUMTEXT_MAX]);

#endif
