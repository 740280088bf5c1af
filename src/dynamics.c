/* dynamics.c — the dynamics verdict of a job (dynamics.h). */
#include "dynamics.h"
#include "poincare.h"

#include <math.h>
#include <stdio.h>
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

dynamics_kind dynamics_judge(const dynamics_inputs *in, dynamics_why *why)
{
    dynamics_why dummy;
    if (!why) why = &dummy;
    *why = DYN_WHY_NONE;
    const int have = in->have_lambda && isfinite(in->lambda1);
    if (!have) return in->period > 0 ? DYN_PERIODIC : DYN_UNDETERMINED;
    const double bound = dynamics_lambda_bound(in->err1, in->T);
    if (in->period > 0) {
        if (!(in->lambda1 > bound)) return DYN_PERIODIC;
        *why = in->look_period > 0 ? DYN_WHY_BANDS : DYN_WHY_PASSAGE;
        return in->look_period > 0 ? DYN_CHAOTIC : DYN_UNDETERMINED;
    }
    if (in->n_points == 0) return DYN_UNDETERMINED;
    if (in->lambda1 > bound) return DYN_CHAOTIC;
    if (in->creeping > 0) {
        *why = DYN_WHY_CREEPING;
        return DYN_UNDETERMINED;
    }
    if (fabs(in->lambda1) <= bound && in->closed_curve) return DYN_QUASIPERIODIC;
    if (in->lambda1 < -bound) {
        *why = in->look_period > 0 ? DYN_WHY_SETTLES_LATER : DYN_WHY_CONTRACTING;
        return DYN_UNDETERMINED;
    }
    *why = DYN_WHY_FILLS;
    return DYN_UNDETERMINED;
}

void dynamics_explain(dynamics_kind kind, dynamics_why why, const dynamics_inputs *in, char *buf, size_t len)
{
    if (len == 0) return;
    buf[0] = 0;
    if (why == DYN_WHY_NONE) return;
    const double bound = dynamics_lambda_bound(in->err1, in->T);
    char lam[96];
    snprintf(lam, sizeof lam, "lambda_1 = %+.4g +- %.2g /s %s Lambda = %.3g /s", in->lambda1, in->err1,
             in->lambda1 > bound ? ">" : in->lambda1 < -bound ? "< -" : "within +-", bound);
    switch (why) {
    case DYN_WHY_BANDS:
        snprintf(buf, len,
                 "dynamics: %s: %s, the window repeats with period %d and the %zu stroboscopic samples after it with "
                 "period %d, within settle_tol: bands narrower than the repeat tolerance",
                 dynamics_name(kind), lam, in->period, in->look_points, in->look_period);
        break;
    case DYN_WHY_PASSAGE:
        snprintf(buf, len,
                 "dynamics: %s: %s, the window repeats with period %d but the %zu stroboscopic samples after it do not: "
                 "a passage near an unstable orbit",
                 dynamics_name(kind), lam, in->period, in->look_points);
        break;
    case DYN_WHY_CREEPING:
        snprintf(buf, len,
                 "dynamics: %s: not settled: the window repeats with period %d within settle_tol but has not "
                 "converged (a slow transient near a multiplier of modulus 1); %s",
                 dynamics_name(kind), in->creeping, lam);
        break;
    case DYN_WHY_SETTLES_LATER:
        snprintf(buf, len,
                 "dynamics: %s: %s (contracting) but the window does not repeat; the %zu stroboscopic samples after "
                 "it repeat with period %d: it settles after the window (a longer t_end)",
                 dynamics_name(kind), lam, in->look_points, in->look_period);
        break;
    case DYN_WHY_CONTRACTING:
        snprintf(buf, len,
                 "dynamics: %s: %s (contracting) but neither the window nor the %zu stroboscopic samples after it "
                 "repeat: not settled, or a period above %d",
                 dynamics_name(kind), lam, in->look_points, POINCARE_MAX_PERIOD);
        break;
    case DYN_WHY_FILLS:
        snprintf(buf, len, "dynamics: %s: %s, on Poincare points that lie on no closed curve", dynamics_name(kind),
                 lam);
        break;
    case DYN_WHY_NONE:
        break;
    }
}
