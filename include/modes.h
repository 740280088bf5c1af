/* modes.h — natural frequencies and damping ratios of the linearised gear pair
 * (clearances closed, mean mesh stiffness): eigenvalues of the 10×10 first-order
 * system [0 I; −M⁻¹K −M⁻¹C] by LAPACK's dgeev. */
#ifndef GS_MODES_H
#define GS_MODES_H

#include "model.h"

typedef struct {
    int n;              /* modes found (≤ 5 oscillatory, plus any overdamped pairs) */
    double freq_hz[10]; /* |λ| / 2π, ascending */
    double zeta[10];    /* −Re λ / |λ| */
} linear_modes;

/* LAPACK's eigenvalues (and eigenvectors) of a general real matrix, Fortran calling
 * convention; modes_linear and the Floquet multipliers of hbm.h use it. */
void dgeev_(const char *jobvl, const char *jobvr, const int *n, double *a, const int *lda, double *wr, double *wi,
            double *vl, const int *ldvl, double *vr, const int *ldvr, double *work, const int *lwork, int *info);

gs_status modes_linear(const gear_model *m, linear_modes *out, char *err, size_t errlen);

#endif
