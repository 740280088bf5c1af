/* dynamics.c — the dynamics verdict of a job (dynamics.h). */
#include "dynamics.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

enum { DYN_MAX_DIM = 16 };

const char *dynamics_name(dynamics_kind k)
{
    switch (k) {
    case DYN_PERIODIC: return "periodic";
    case DYN_QUASIPERIODIC: return "quasiperiodic";
    case DYN_CHAOTIC: return "chaotic";
    case DYN_UNDETERMINED: break;
    }
    return "undetermined";
}

/* The leading eigenvector of the symmetric m×m matrix A by power iteration from a fixed
 * start (the matrix is small and its two leading eigenvalues are what the test needs,
 * to a few digits). */
static void leading_vector(const double *A, int m, double *v)
{
    for (int i = 0; i < m; i++) v[i] = 1.0 + 0.1 * i;
    for (int it = 0; it < 500; it++) {
        double w[DYN_MAX_DIM] = {0}, norm = 0.0;
        for (int i = 0; i < m; i++) {
            for (int j = 0; j < m; j++) w[i] += A[i * m + j] * v[j];
            norm += w[i] * w[i];
        }
        norm = sqrt(norm);
        if (!(norm > 0.0)) return;
        for (int i = 0; i < m; i++) v[i] = w[i] / norm;
    }
}

typedef struct {
    double theta, r;
} polar;

static int by_angle(const void *a, const void *b)
{
    const double x = ((const polar *)a)->theta, y = ((const polar *)b)->theta;
    return (x > y) - (x < y);
}

/* Centred, scaled coordinates of the points that move: z (n × *m, row-major). */
static void standardise(const double *rows, size_t n, size_t stride, size_t col0, int dim, double *z, int *m)
{
    *m = 0;
    for (int c = 0; c < dim; c++) {
        double mean = 0.0, ss = 0.0;
        for (size_t i = 0; i < n; i++) mean += rows[i * stride + col0 + c];
        mean /= (double)n;
        for (size_t i = 0; i < n; i++) {
            const double d = rows[i * stride + col0 + c] - mean;
            ss += d * d;
        }
        const double sd = sqrt(ss / (double)n);
        if (!(sd > 1e-12 * fabs(mean)) || !(sd > 0.0)) continue;
        for (size_t i = 0; i < n; i++) z[i * (size_t)dim + *m] = (rows[i * stride + col0 + c] - mean) / sd;
        (*m)++;
    }
}

int dynamics_closed_curve(const double *rows, size_t n, size_t stride, size_t col0, int dim)
{
    if (n < DYN_CURVE_MIN_POINTS || dim < 2 || dim > DYN_MAX_DIM) return 0;
    double *z = malloc(n * (size_t)dim * sizeof *z);
    polar *p = malloc(n * sizeof *p);
    int ok = 0;
    if (!z || !p) goto done;
    int m;
    standardise(rows, n, stride, col0, dim, z, &m);
    if (m < 2) goto done;
    /* covariance, its two leading axes (the second after deflating the first) */
    double A[DYN_MAX_DIM * DYN_MAX_DIM] = {0}, e1[DYN_MAX_DIM], e2[DYN_MAX_DIM];
    for (size_t i = 0; i < n; i++)
        for (int a = 0; a < m; a++)
            for (int b = 0; b < m; b++) A[a * m + b] += z[i * (size_t)dim + a] * z[i * (size_t)dim + b] / (double)n;
    leading_vector(A, m, e1);
    double l1 = 0.0;
    for (int a = 0; a < m; a++)
        for (int b = 0; b < m; b++) l1 += e1[a] * A[a * m + b] * e1[b];
    for (int a = 0; a < m; a++)
        for (int b = 0; b < m; b++) A[a * m + b] -= l1 * e1[a] * e1[b];
    leading_vector(A, m, e2);
    /* polar coordinates in that plane, about the centroid (the origin: z is centred) */
    double r_mean = 0.0, r_min = INFINITY;
    for (size_t i = 0; i < n; i++) {
        double x = 0.0, y = 0.0;
        for (int a = 0; a < m; a++) {
            x += z[i * (size_t)dim + a] * e1[a];
            y += z[i * (size_t)dim + a] * e2[a];
        }
        p[i].theta = atan2(y, x);
        p[i].r = hypot(x, y);
        r_mean += p[i].r / (double)n;
        if (p[i].r < r_min) r_min = p[i].r;
    }
    if (!(r_mean > 0.0)) goto done;
    qsort(p, n, sizeof *p, by_angle);
    double gap = p[0].theta + 2.0 * M_PI - p[n - 1].theta, jump = fabs(p[0].r - p[n - 1].r);
    for (size_t i = 1; i < n; i++) {
        const double g = p[i].theta - p[i - 1].theta;
        if (g > gap) gap = g;
        jump += fabs(p[i].r - p[i - 1].r);
    }
    jump /= (double)n;
    ok = gap <= DYN_CURVE_MAX_GAP && jump <= DYN_CURVE_MAX_JUMP * r_mean && r_min >= DYN_CURVE_MIN_RADIUS * r_mean;
done:
    free(z);
    free(p);
    return ok;
}

double dynamics_lambda_bound(double err1, double T)
{
    return fmax(DYN_ERR_FACTOR * (isfinite(err1) ? err1 : INFINITY), DYN_LAMBDA_FLOOR / T);
}

dynamics_kind dynamics_classify(int period, int have_lambda, double lambda1, double err1, double T,
                                size_t n_points, int closed_curve)
{
    if (period > 0) return DYN_PERIODIC;
    if (!have_lambda || !isfinite(lambda1) || n_points == 0) return DYN_UNDETERMINED;
    const double bound = dynamics_lambda_bound(err1, T);
    if (lambda1 > bound) return DYN_CHAOTIC;
    if (fabs(lambda1) <= bound && closed_curve) return DYN_QUASIPERIODIC;
    return DYN_UNDETERMINED;
}
