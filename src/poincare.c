/* poincare.c — period of a stroboscopic sequence (contract in poincare.h). */
#include "poincare.h"

#include <math.h>
#include <stdlib.h>

size_t poincare_samples_needed(int p)
{
    if (p < 1) p = 1;
    const size_t a = 3 * (size_t)p, b = (size_t)p + 7;
    return a > b ? a : b;
}

size_t poincare_lag_samples_needed(int p, int n_sub)
{
    if (p < 1) p = 1;
    if (n_sub < 1) n_sub = 1;
    const size_t L = (size_t)p * (size_t)n_sub;
    size_t m = L + 2;
    if (2 * (size_t)p > m) m = 2 * (size_t)p;
    if (m < 7) m = 7;
    return L + m;
}

int poincare_repeats(const double *rows, size_t n, size_t stride, size_t col0, size_t ncols,
                     const double *tol, int p)
{
    if (p < 1 || n <= (size_t)p) return 0;
    for (size_t k = 0; k + (size_t)p < n; k++) {
        const double *a = rows + k * stride + col0, *b = rows + (k + (size_t)p) * stride + col0;
        for (size_t c = 0; c < ncols; c++)
            /* written so that a NaN never passes */
            if (!(fabs(b[c] - a[c]) <= tol[c])) return 0;
    }
    return 1;
}

/* Largest normalised p-difference over the first (A) and the second half (B) of the
 * comparisons; returns the number of comparisons m = n − p. */
static size_t half_maxima(const double *rows, size_t n, size_t stride, size_t col0, size_t ncols,
                          const double *tol, int p, double *A, double *B)
{
    const size_t m = n - (size_t)p, half = m / 2;
    *A = *B = 0.0;
    for (size_t k = 0; k < m; k++) {
        const double *a = rows + k * stride + col0, *b = rows + (k + (size_t)p) * stride + col0;
        double D = 0.0;
        for (size_t c = 0; c < ncols; c++) {
            const double d = tol[c] > 0 ? fabs(b[c] - a[c]) / tol[c] : 0.0;
            if (d > D) D = d;
        }
        if (k < half) *A = fmax(*A, D);
        else *B = fmax(*B, D);
    }
    return m;
}

double poincare_shrink_ratio(const double *rows, size_t n, size_t stride, size_t col0, size_t ncols,
                             const double *tol, int p)
{
    if (p < 1 || n < 2 * (size_t)p + 2) return 1.0;
    double A, B;
    half_maxima(rows, n, stride, col0, ncols, tol, p, &A, &B);
    return A > 0 ? B / A : 1.0;
}

/* max_c |b_c − a_c| / tol_c for two rows (a NaN gives INFINITY). */
static double row_distance(const double *a, const double *b, size_t ncols, const double *tol)
{
    double D = 0.0;
    for (size_t c = 0; c < ncols; c++) {
        const double diff = fabs(b[c] - a[c]);
        const double d = tol[c] > 0 ? diff / tol[c] : (diff > 0 ? INFINITY : 0.0);
        if (!(d <= D)) D = isnan(d) ? INFINITY : d;
    }
    return D;
}

static int by_value(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

poincare_convergence poincare_converged(const double *rows, size_t n, size_t stride, size_t col0, size_t ncols,
                                        const double *tol, int p, int group, double *distance)
{
    double dummy;
    if (!distance) distance = &dummy;
    *distance = INFINITY;
    if (p < 1 || group < 1 || group > POINCARE_MAX_GROUP || n < 2 * (size_t)p + (size_t)group) return POINCARE_CREEPING;
    const size_t P = (size_t)p, G = (size_t)group;
    double ratio[POINCARE_MAX_GROUP], D = 0.0;
    size_t m = 0;
    for (size_t i = 0; i < G; i++) {
        const size_t j = n - 2 * P - G + i; /* the newest starting samples */
        const double *x0 = rows + j * stride + col0, *x1 = x0 + P * stride, *x2 = x1 + P * stride;
        const double a = row_distance(x0, x1, ncols, tol), b = row_distance(x0, x2, ncols, tol);
        if (!isfinite(a) || !isfinite(b)) return POINCARE_CREEPING;
        if (a > 0.0) ratio[m++] = b / a;
        const double *y0 = rows + (n - P - G + i) * stride + col0; /* the newest comparisons */
        D = fmax(D, row_distance(y0, y0 + P * stride, ncols, tol));
    }
    if (!isfinite(D)) return POINCARE_CREEPING;
    if (D <= POINCARE_NEGLIGIBLE || m == 0) {
        *distance = D;
        return POINCARE_NEGLIGIBLE_DIFFERENCES;
    }
    qsort(ratio, m, sizeof *ratio, by_value);
    const double R = m % 2 ? ratio[m / 2] : 0.5 * (ratio[m / 2 - 1] + ratio[m / 2]);
    const double rho = fmax(R - 1.0, 0.0);
    if (!(rho < 1.0)) return POINCARE_CREEPING;
    *distance = D * rho / (1.0 - rho);
    return *distance <= 1.0 ? POINCARE_EXTRAPOLATED : POINCARE_CREEPING;
}

double poincare_phase_shrink(const double *rows, size_t n, size_t stride, size_t col0, size_t ncols,
                             const double *tol, int q, int p, int group)
{
    if (q < 1 || p < 1 || group < 1 || n < (size_t)q + (size_t)p + (size_t)group) return 1.0;
    double before = 0.0, now = 0.0;
    for (size_t i = 0; i < (size_t)group; i++) {
        const size_t j = n - (size_t)q - (size_t)group + i;
        const double *x = rows + j * stride + col0, *w = x - (size_t)p * stride;
        now = fmax(now, row_distance(x, x + (size_t)q * stride, ncols, tol));
        before = fmax(before, row_distance(w, w + (size_t)q * stride, ncols, tol));
    }
    return before > 0.0 && isfinite(before) && isfinite(now) ? now / before : 1.0;
}

int poincare_period(const double *rows, size_t n, size_t stride, size_t col0, size_t ncols,
                    const double *tol, int p_max)
{
    if (p_max > POINCARE_MAX_PERIOD) p_max = POINCARE_MAX_PERIOD;
    if (n < poincare_samples_needed(1)) return -1;
    for (int p = 1; p <= p_max && n >= poincare_samples_needed(p); p++)
        if (poincare_repeats(rows, n, stride, col0, ncols, tol, p)) return p;
    return 0;
}

void poincare_tolerances(const double *rows, size_t n, size_t stride, size_t col0, size_t ncols,
                         const double *extent, const int *group, double rel_tol,
                         const double *abs_floor, double *tol)
{
    /* tol[] first holds each coordinate's size */
    for (size_t c = 0; c < ncols; c++) {
        double lo = INFINITY, hi = -INFINITY;
        for (size_t k = 0; k < n; k++) {
            const double v = rows[k * stride + col0 + c];
            if (v < lo) lo = v;
            if (v > hi) hi = v;
        }
        double size = n > 0 ? hi - lo : 0.0;
        if (extent && extent[c] > size) size = extent[c];
        if (!isfinite(size)) size = 0.0; /* a NaN sample then fails the repeat test itself */
        tol[c] = size;
    }
    if (group) {
        /* each coordinate takes the largest size of its group; computed on a copy so the
         * order of the coordinates does not matter */
        double size[64];
        const size_t m = ncols < 64 ? ncols : 64;
        for (size_t c = 0; c < m; c++) size[c] = tol[c];
        for (size_t c = 0; c < m; c++)
            for (size_t j = 0; j < m; j++)
                if (group[j] == group[c] && size[j] > tol[c]) tol[c] = size[j];
    }
    for (size_t c = 0; c < ncols; c++) {
        tol[c] *= rel_tol;
        if (abs_floor && abs_floor[c] > tol[c]) tol[c] = abs_floor[c];
    }
}
