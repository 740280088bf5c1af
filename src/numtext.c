/* numtext.c — whole numbers read without wrapping, doubles written so that they read back
 * (include/numtext.h). */
#include "numtext.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

/* Digits only: their value exactly into *v; 0 when it does not fit 64 bits. */
static int digits_value(const char *s, size_t n, uint64_t *v)
{
    *v = 0;
    for (size_t i = 0; i < n; i++) {
        const unsigned d = (unsigned)(s[i] - '0');
        if (*v > (UINT64_MAX - d) / 10) return 0;
        *v = *v * 10 + d;
    }
    return 1;
}

numtext_result numtext_whole(const char *text, uint64_t lo, uint64_t hi, uint64_t *out)
{
    char buf[128];
    while (is_blank(*text)) text++;
    size_t n = strlen(text);
    while (n > 0 && is_blank(text[n - 1])) n--;
    if (n == 0) return NUMTEXT_NOT_NUMBER;
    if (n >= sizeof buf) {
        /* too long for a number's form: only digits (a huge count, out of range) qualify */
        size_t d = text[0] == '+' ? 1 : 0;
        while (d < n && text[d] >= '0' && text[d] <= '9') d++;
        return d == n ? NUMTEXT_ABOVE : NUMTEXT_NOT_NUMBER;
    }
    memcpy(buf, text, n);
    buf[n] = '\0';
    const char *p = buf[0] == '+' ? buf + 1 : buf;
    const size_t nd = strspn(p, "0123456789");
    uint64_t v;
    if (nd > 0 && p[nd] == '\0') {
        if (!digits_value(p, nd, &v)) return NUMTEXT_ABOVE;
    } else {
        /* the form of a number: decimal only (strtod would take hex, inf and nan too) */
        if (strspn(buf, "+-0123456789.eE") != n) return NUMTEXT_NOT_NUMBER;
        char *end;
        errno = 0;
        const double x = strtod(buf, &end);
        if (end == buf || *end != '\0') return NUMTEXT_NOT_NUMBER;
        if (errno == ERANGE && isinf(x)) return x > 0 ? NUMTEXT_ABOVE : NUMTEXT_BELOW;
        if (errno == ERANGE || x != floor(x)) return NUMTEXT_NOT_WHOLE; /* 1e-400: a fraction */
        if (x < 0) return NUMTEXT_BELOW;
        if (x > (double)NUMTEXT_EXACT_MAX) return NUMTEXT_ABOVE;
        v = (uint64_t)x;
    }
    if (v < lo) return NUMTEXT_BELOW;
    if (v > hi) return NUMTEXT_ABOVE;
    *out = v;
    return NUMTEXT_OK;
}

gs_status numtext_count(const char *key, const char *text, uint64_t lo, uint64_t hi, const char *what, uint64_t *out,
                        char *err, size_t errlen)
{
    const numtext_result r = numtext_whole(text, lo, hi, out);
    if (r == NUMTEXT_OK) return GS_OK;
    while (is_blank(*text)) text++;
    int n = (int)strlen(text);
    while (n > 0 && is_blank(text[n - 1])) n--;
    return gs_fail(err, errlen, GS_ERR_INPUT, "%s: '%.*s' is %s (%s: %llu … %llu)", key, n > 60 ? 60 : n, text,
                   r == NUMTEXT_BELOW || r == NUMTEXT_ABOVE ? "out of range" : "not a whole number", what,
                   (unsigned long long)lo, (unsigned long long)hi);
}

/* The first of %.12g … %.17g of v within tol of it (tol 0: exactly v). */
static void shortest_within(double v, double tol, char buf[NUMTEXT_MAX])
{
    for (int p = 12; p <= 17; p++) {
        snprintf(buf, NUMTEXT_MAX, "%.*g", p, v);
        if (fabs(strtod(buf, NULL) - v) <= tol) return;
    }
}

void numtext_exact(double v, char buf[NUMTEXT_MAX]) { shortest_within(v, 0.0, buf); }

void numtext_near(double v, double tol, char buf[NUMTEXT_MAX])
{
    shortest_within(v, tol > 0 ? tol : 0.0, buf);
    /* the value chosen, in its own exact text (the same digits but where 16 or 17 of them
     * read back as a double whose shortest text differs) */
    numtext_exact(strtod(buf, NULL), buf);
}
