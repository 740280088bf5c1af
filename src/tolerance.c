/* tolerance.c — absolute tolerances from the linearised problem's response (tolerance.h).
 *
 * Why the linearised response: the scale has to be known before the integration starts
 * (from rest, or from a continuation state), be the same for every job of the same
 * parameters (sweeps are deterministic whatever the schedule), and be of the size of
 * what the observers report — p2p and means of each coordinate.  The nonlinear response
 * differs from the linear one by the impacts, by a factor of a few, not by orders of
 * magnitude, and a coordinate whose motion is larger than its scale is held to rtol|y_i|
 * anyway.  The scale is computed through the model's own right-hand side (the forcing is
 * what model_rhs returns at the static state), so it follows MODEL.md §3–6 without a
 * second derivation of the excitations.
 */
#include "tolerance.h"

#include <complex.h>
#include <math.h>
#include <string.h>

/* LAPACK (Fortran calling convention) */
void zgesv_(const int *n, const int *nrhs, double complex *a, const int *lda, int *ipiv, double complex *b,
            const int *ldb, int *info);

enum { N = MODEL_DOF, SAMPLES_PER_MESH_PERIOD = 32 };

/* Q = (K − ω² M + iω C)⁻¹ F (row-major 5×5 matrices); Q = 0 if the matrix is singular. */
static void linear_response(const double *M, const double *C, const double *K, double w, const double complex *F,
                            double complex *Q)
{
    double complex a[N * N]; /* column-major for LAPACK */
    for (int i = 0; i < N; i++)
        for (int j = 0; j < N; j++) a[i + N * j] = K[i * N + j] - w * w * M[i * N + j] + I * w * C[i * N + j];
    memcpy(Q, F, N * sizeof *Q);
    int n = N, one = 1, ipiv[N], info = 0;
    zgesv_(&n, &one, a, &n, ipiv, Q, &n, &info);
    if (info != 0) memset(Q, 0, N * sizeof *Q);
}

/* The forces (M × acceleration) that model_rhs gives at displacement q, at rest. */
static void forces_at(const gear_model *lm, const double *M, double t, const double *q, double *f)
{
    double s[MODEL_NSTATE] = {0}, ds[MODEL_NSTATE];
    memcpy(s, q, N * sizeof *q);
    model_rhs(lm, t, s, ds);
    for (int i = 0; i < N; i++) f[i] = M[i * N + i] * ds[MODEL_DOF + i];
}

/* The scales of the linearised model lm (MODEL.md §9): each coordinate's static
 * deflection plus the amplitudes of its response to the forcing at ω_m and Ω, each
 * velocity the same amplitudes times their frequencies. */
static void linear_scales(const gear_model *lm, double scale[MODEL_NSTATE])
{
    double M[N * N], C[N * N], K[N * N];
    model_linear_matrices(lm, M, C, K);
    const gear_derived *d = &lm->d;
    /* one common period of the excitations (MODEL.md §6), sampled on mesh-period grids */
    const long periods = lround(d->common_period / d->mesh_period);
    const long ns = SAMPLES_PER_MESH_PERIOD * (periods > 0 ? periods : 1);
    const double T = d->mesh_period * (double)(periods > 0 ? periods : 1);
    const double zero[N] = {0};
    /* static deflection: K q_s = the mean force at rest */
    double f[N], qs[N];
    double complex f0[N] = {0}, q0[N];
    for (long k = 0; k < ns; k++) {
        forces_at(lm, M, T * (double)k / (double)ns, zero, f);
        for (int i = 0; i < N; i++) f0[i] += f[i] / (double)ns;
    }
    linear_response(M, C, K, 0.0, f0, q0);
    for (int i = 0; i < N; i++) qs[i] = creal(q0[i]);
    /* the forcing about the static state at ω_m and Ω (Fourier coefficients over T),
     * and the linear response to each */
    double complex Fm[N] = {0}, FO[N] = {0}, Qm[N] = {0}, QO[N] = {0};
    for (long k = 0; k < ns; k++) {
        const double t = T * (double)k / (double)ns;
        forces_at(lm, M, t, qs, f);
        const double complex em = cexp(-I * d->omega_m * t), eO = cexp(-I * d->Omega * t);
        for (int i = 0; i < N; i++) {
            Fm[i] += 2.0 / (double)ns * f[i] * em;
            FO[i] += 2.0 / (double)ns * f[i] * eO;
        }
    }
    linear_response(M, C, K, d->omega_m, Fm, Qm);
    if (periods > 1) linear_response(M, C, K, d->Omega, FO, QO);
    for (int i = 0; i < N; i++) {
        scale[i] = fabs(qs[i]) + cabs(Qm[i]) + cabs(QO[i]);
        scale[MODEL_DOF + i] = d->omega_m * cabs(Qm[i]) + d->Omega * cabs(QO[i]);
    }
}

/* Floors, so that every weight is finite.  A problem with no excitation at all stays at
 * rest, and any positive scale serves: 1 μm.  A coordinate the linear problem barely moves
 * is held relative to a millionth of the largest displacement — the axial ones can be four
 * orders of magnitude below it (no torque, no cone force) and keep their own scale.  A
 * velocity is held relative to at least a thousandth of ω_m times its coordinate's scale. */
static void floor_scales(const gear_model *m, double scale[MODEL_NSTATE])
{
    double largest = 0.0;
    for (int i = 0; i < N; i++) largest = fmax(largest, scale[i]);
    if (!(largest > 0.0) || !isfinite(largest)) {
        largest = 1e-6;
        for (int i = 0; i < N; i++) scale[i] = largest;
    }
    for (int i = 0; i < N; i++) {
        if (!(scale[i] >= 1e-6 * largest) || !isfinite(scale[i])) scale[i] = 1e-6 * largest;
        const double v_floor = 1e-3 * m->d.omega_m * scale[i];
        double *v = &scale[MODEL_DOF + i];
        if (!(*v >= v_floor) || !isfinite(*v)) *v = v_floor;
    }
}

void tolerance_scales(const gear_model *m, double scale[MODEL_NSTATE])
{
    /* the linearised problem: clearances closed (MODEL.md §9) */
    gear_params lp = m->p;
    lp.backlash = 0.0;
    lp.bearing_clearance = 0.0;
    gear_model lm;
    char err[128];
    if (model_init(&lm, &lp, err, sizeof err) == GS_OK)
        linear_scales(&lm, scale);
    else
        memset(scale, 0, MODEL_NSTATE * sizeof *scale);
    floor_scales(m, scale);
}

void tolerance_absolute(const gear_model *m, const run_options *r, double atol[MODEL_NSTATE])
{
    if (r->atol > 0.0) {
        for (int i = 0; i < N; i++) {
            atol[i] = r->atol;
            atol[MODEL_DOF + i] = r->atol * m->d.omega_m;
        }
        return;
    }
    tolerance_scales(m, atol);
    for (int i = 0; i < MODEL_NSTATE; i++) atol[i] *= r->rtol;
}
