/* hbm_impl.h — private to the harmonic-balance modules (src/hbm*.c; the interface is
 * hbm.h): the problem's struct, the named products of the model's dimensions, and the few
 * functions one part of the balance lends another.
 *
 * The parts, one prefix (hbm_) for what leaves a file:
 *   hbm.c           set-up, the AFT, the axial centre condition, the residual and its
 *                   Jacobian, the solution's series (state, orbit, observables)
 *   hbm_newton.c    Newton at fixed parameter and the first guesses (linear, e_r
 *                   homotopy, integrator)
 *   hbm_floquet.c   Floquet multipliers of the monodromy matrix, the bifurcation label,
 *                   its location by bisection
 *   hbm_continue.c  pseudo-arc-length continuation (arc_: the bordered system, cont_: the
 *                   stepping, trace_: the points traced)
 */
#ifndef GS_HBM_IMPL_H
#define GS_HBM_IMPL_H

#include <complex.h> /* before fftw3.h: fftw_complex is then C's double complex */
#include <stddef.h>

#include <fftw3.h>

#include "hbm.h"
#include "model.h"
#include "params.h"
#include "status.h"

/* Newton's and the continuation's unit of displacement: coefficients are scaled by 1/μm */
#define UM 1e-6

/* The products of the model's dimensions (model.h) the balance works with. */
enum {
    HBM_DOF_SQ = MODEL_DOF * MODEL_DOF,             /* a local stiffness or damping matrix (model_jacobian) */
    HBM_STATE_SQ = MODEL_NSTATE * MODEL_NSTATE,     /* the state Jacobian A(t), the monodromy matrix */
    HBM_STATE_LOWER = MODEL_DOF * MODEL_NSTATE      /* their velocity rows, the lower half */
};

struct hbm_problem {
    gs_config cfg;              /* working copy: the continuation parameter changes it */
    const config_key *param_key;
    gear_model m;
    int H, N, nc, n;            /* harmonics, samples, 2H + 1, 5 (2H + 1) */
    int mesh_harmonic;          /* ω_m = mesh_harmonic · ω */
    double omega, T;
    double mass[MODEL_DOF];     /* diagonal of M (MODEL.md §6) */
    double F_ref;
    /* FFTW */
    double *tbuf;               /* N */
    fftw_complex *fbuf;         /* N/2 + 1 */
    fftw_plan r2c, c2r;
    /* work */
    double *q, *qd, *qdd, *r;   /* MODEL_DOF × N each */
    double *Kloc, *Cloc;        /* N × HBM_DOF_SQ */
    double *cosT, *sinT;        /* N × (H + 1): cos, sin of 2π k n / N */
    double *Rp, *Rm;            /* n */
};

/* The model of hp->cfg (linearised with hbm.linearize), the base frequency and period, the
 * masses and F_ref: again after any change of hp->cfg.model (hbm.c). */
gs_status hbm_derive_model(hbm_problem *hp, char *err, size_t errlen);

/* X → the samples hp->q, hp->qd, hp->qdd of every coordinate (hbm.c). */
void hbm_synthesize_all(hbm_problem *hp, const double *X);

/* The state at sample j of the last hbm_synthesize_all. */
static inline void hbm_sample_state(const hbm_problem *hp, size_t j, double *s)
{
    const size_t N = (size_t)hp->N;
    for (int i = 0; i < MODEL_DOF; i++) {
        s[i] = hp->q[i * N + j];
        s[MODEL_DOF + i] = hp->qd[i * N + j];
    }
}

/* Unknown j (of n, or n + 1 with the continuation parameter last) is an axial coefficient
 * (z_p, z_g). */
static inline int hbm_is_axial(const hbm_problem *hp, size_t j)
{
    const size_t i = j / (size_t)hp->nc;
    return j < (size_t)hp->n && (i == Q_ZP || i == Q_ZG);
}

/* The unknowns transverse first (and with `bordered` the parameter among them), into perm
 * (n + bordered entries); returns the transverse block's size (hbm_newton.c). */
size_t hbm_transverse_first(const hbm_problem *hp, int bordered, size_t *perm);

/* Newton's scales of n unknowns and residuals (1/μm, 1/F_ref), malloc'd (hbm_newton.c). */
gs_status hbm_scales(const hbm_problem *hp, size_t n, double **us, double **fs);

#endif
