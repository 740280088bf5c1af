/* modes.c — linearised modes through LAPACK dgeev. */
#include "modes.h"

#include <math.h>
#include <string.h>

gs_status modes_linear(const gear_model *m, linear_modes *out, char *err, size_t errlen)
{
    double M[25], C[25], K[25];
    model_linear_matrices(m, M, C, K);
    enum { N = 2 * MODEL_DOF };
    /* column-major for LAPACK: A(i, j) = a[i + N j]; M is diagonal */
    double a[N * N];
    memset(a, 0, sizeof a);
    for (int i = 0; i < MODEL_DOF; i++) {
        a[i + N * (MODEL_DOF + i)] = 1.0;
        for (int j = 0; j < MODEL_DOF; j++) {
            a[(MODEL_DOF + i) + N * j] = -K[i * 5 + j] / M[i * 5 + i];
            a[(MODEL_DOF + i) + N * (MODEL_DOF + j)] = -C[i * 5 + j] / M[i * 5 + i];
        }
    }
    double wr[N], wi[N], work[8 * N], dummy[1];
    int n = N, one = 1, lwork = 8 * N, info = 0;
    dgeev_("N", "N", &n, a, &n, wr, wi, dummy, &one, dummy, &one, work, &lwork, &info);
    if (info != 0) return gs_fail(err, errlen, GS_ERR_INTERNAL, "dgeev failed (info = %d)", info);
    memset(out, 0, sizeof *out);
    for (int i = 0; i < N; i++) {
        if (wi[i] < 0) continue; /* one of each conjugate pair */
        double mag = hypot(wr[i], wi[i]);
        out->freq_hz[out->n] = mag / (2.0 * M_PI);
        out->zeta[out->n] = mag > 0 ? -wr[i] / mag : 1.0;
        out->n++;
    }
    /* ascending frequency (insertion sort of ≤ 10) */
    for (int i = 1; i < out->n; i++)
        for (int j = i; j > 0 && out->freq_hz[j] < out->freq_hz[j - 1]; j--) {
            double f = out->freq_hz[j], z = out->zeta[j];
            out->freq_hz[j] = out->freq_hz[j - 1], out->zeta[j] = out->zeta[j - 1];
            out->freq_hz[j - 1] = f, out->zeta[j - 1] = z;
        }
    return GS_OK;
}
