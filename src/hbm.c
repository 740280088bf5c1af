/* hbm.c — harmonic balance with alternating frequency–time residual (include/hbm.h).
 *
 * Equations: the periodic steady state of MODEL.md §6, M q̈ = M·a(t, q, q̇) with a the
 * acceleration half of model_rhs (MODEL.md §3–6: dead zones §4, mesh forces §5,
 * time-varying stiffness §3), balanced on H harmonics of the base ω.
 * Method: AFT with FFTW (c2r synthesis, r2c Galerkin projection on N samples), Newton
 * by KINSOL through newton.h with the analytic Jacobian, pseudo-arc-length continuation
 * with a bordered tangent (LAPACK dgesv), stability from the Floquet multipliers of the
 * monodromy matrix (fixed-step RK4 of the variational equation, LAPACK dgeev), first
 * guesses from the linear solution, an e_r homotopy or the integrator (job_run).
 * Units: SI throughout; the Newton and continuation norms measure displacements in μm
 * and forces in F_ref = k̄_m · 1 μm.
 */
#include "hbm.h"

#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <fftw3.h>

#include "job.h"
#include "modes.h"
#include "newton.h"

#define UM 1e-6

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
    double *Kloc, *Cloc;        /* N × 25 */
    double *cosT, *sinT;        /* N × (H + 1): cos, sin of 2π k n / N */
    double *Rp, *Rm;            /* n */
};

/* ---------------------------------------------------------------- set-up */

static gs_status derive_model(hbm_problem *hp, char *err, size_t errlen)
{
    gear_params p = hp->cfg.model;
    if (hp->cfg.hbm.linearize) {
        /* the paper's linear curve: each dead zone f(u; h) replaced by its slope outside the
         * clearance (f ≈ u, the closed clearance, MODEL.md §4) and k_m(t) by its mean k̄_m
         * (MODEL.md §3) — the linear system of MODEL.md §9 */
        p.backlash = 0;
        p.bearing_clearance = 0;
        p.mesh_k_var = 0;
        p.mesh_k_shape = MESH_K_HARMONIC;
    }
    gs_status st = model_init(&hp->m, &p, err, errlen);
    if (st != GS_OK) return st;
    const gear_derived *d = &hp->m.d;
    if (hp->cfg.hbm.base == HBM_BASE_SHAFT) {
        hp->omega = d->Omega;
        hp->mesh_harmonic = hp->cfg.model.teeth_pinion;
    } else {
        hp->omega = d->omega_m / hp->cfg.hbm.subharmonic;
        hp->mesh_harmonic = hp->cfg.hbm.subharmonic;
    }
    hp->T = 2.0 * M_PI / hp->omega;
    hp->mass[Q_YP] = hp->mass[Q_ZP] = p.mass_pinion;
    hp->mass[Q_YG] = hp->mass[Q_ZG] = p.mass_gear;
    hp->mass[Q_X] = d->m_e;
    hp->F_ref = p.mesh_k * UM;
    return GS_OK;
}

static int default_samples(int H)
{
    int N = 1;
    while (N < 8 * H) N *= 2;
    return N;
}

/* The [hbm] options against each other and the model: the base frequency must carry the
 * excitation, the AFT must not alias, a range needs both ends.  *N: the AFT samples. */
static gs_status check_options(const gs_config *cfg, int *N, char *err, size_t errlen)
{
    const hbm_options *o = &cfg->hbm;
    if (o->harmonics < 1)
        return gs_fail(err, errlen, GS_ERR_INPUT, "harmonics: %d must be at least 1", o->harmonics);
    if (cfg->model.torque_fluct != 0.0 && o->base != HBM_BASE_SHAFT)
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "torque_fluct: %g makes the response shaft-periodic (%d mesh periods), which harmonics of "
                       "the mesh frequency cannot represent; set base = shaft (with harmonics ≥ %d) or use "
                       "`gearsweep run` (time integration)",
                       cfg->model.torque_fluct, cfg->model.teeth_pinion, cfg->model.teeth_pinion);
    if (o->base == HBM_BASE_SHAFT && o->subharmonic != 1)
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "subharmonic: %d applies to base = mesh; with base = shaft the base frequency is the shaft's",
                       o->subharmonic);
    const int mesh_h = o->base == HBM_BASE_SHAFT ? cfg->model.teeth_pinion : o->subharmonic;
    if (o->harmonics < mesh_h)
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "harmonics: %d is below %d, the harmonic of the base frequency at which the mesh excites",
                       o->harmonics, mesh_h);
    *N = o->samples > 0 ? o->samples : default_samples(o->harmonics);
    if (*N < 2 * o->harmonics + 1)
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "samples: %d is below 2·harmonics + 1 = %d (the AFT would alias)", *N, 2 * o->harmonics + 1);
    const int have_range = isfinite(o->from) || isfinite(o->to);
    if (have_range && !(isfinite(o->from) && isfinite(o->to)))
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: a range needs both from and to",
                       isfinite(o->from) ? "to" : "from");
    if (have_range && o->from == o->to)
        return gs_fail(err, errlen, GS_ERR_INPUT, "to: the range %g to %g has zero length", o->from, o->to);
    if (o->param < 0 || !hbm_param_names[o->param])
        return gs_fail(err, errlen, GS_ERR_INPUT, "param: invalid index %d", o->param);
    return GS_OK;
}

/* The AFT buffers, the per-sample Jacobian work, the cosine and sine tables and the FFTW
 * plans of hp (hbm_free releases what was made). */
static gs_status alloc_work(hbm_problem *hp, char *err, size_t errlen)
{
    const int N = hp->N;
    const size_t Nn = (size_t)N, H1 = (size_t)hp->H + 1;
    hp->tbuf = fftw_malloc(Nn * sizeof *hp->tbuf);
    hp->fbuf = fftw_malloc((Nn / 2 + 1) * sizeof *hp->fbuf);
    hp->q = malloc(4 * MODEL_DOF * Nn * sizeof *hp->q);
    hp->Kloc = malloc(2 * 25 * Nn * sizeof *hp->Kloc);
    hp->cosT = malloc(2 * Nn * H1 * sizeof *hp->cosT);
    hp->Rp = malloc(2 * (size_t)hp->n * sizeof *hp->Rp);
    if (!hp->tbuf || !hp->fbuf || !hp->q || !hp->Kloc || !hp->cosT || !hp->Rp)
        return gs_fail(err, errlen, GS_ERR_NOMEM, "hbm: out of memory (H = %d, N = %d)", hp->H, N);
    hp->qd = hp->q + MODEL_DOF * Nn;
    hp->qdd = hp->qd + MODEL_DOF * Nn;
    hp->r = hp->qdd + MODEL_DOF * Nn;
    hp->Cloc = hp->Kloc + 25 * Nn;
    hp->sinT = hp->cosT + Nn * H1;
    hp->Rm = hp->Rp + hp->n;
    for (size_t j = 0; j < Nn; j++)
        for (size_t k = 0; k < H1; k++) {
            /* reduce k·j mod N in integers so every table entry is accurate to rounding */
            const double ang = 2.0 * M_PI * (double)((k * j) % Nn) / (double)Nn;
            hp->cosT[j * H1 + k] = cos(ang);
            hp->sinT[j * H1 + k] = sin(ang);
        }
    hp->r2c = fftw_plan_dft_r2c_1d(N, hp->tbuf, hp->fbuf, FFTW_ESTIMATE);
    hp->c2r = fftw_plan_dft_c2r_1d(N, hp->fbuf, hp->tbuf, FFTW_ESTIMATE);
    if (!hp->r2c || !hp->c2r) return gs_fail(err, errlen, GS_ERR_NOMEM, "hbm: FFTW plans of size %d failed", N);
    return GS_OK;
}

gs_status hbm_create(hbm_problem **out, const gs_config *cfg, char *err, size_t errlen)
{
    *out = NULL;
    const hbm_options *o = &cfg->hbm;
    int N = 0;
    gs_status st = check_options(cfg, &N, err, errlen);
    if (st != GS_OK) return st;
    hbm_problem *hp = calloc(1, sizeof *hp);
    if (!hp) return gs_fail(err, errlen, GS_ERR_NOMEM, "hbm: out of memory");
    hp->cfg = *cfg;
    hp->param_key = config_find("model", hbm_param_names[o->param]);
    hp->H = o->harmonics;
    hp->N = N;
    hp->nc = 2 * hp->H + 1;
    hp->n = MODEL_DOF * hp->nc;
    st = derive_model(hp, err, errlen);
    if (st != GS_OK || !hp->param_key) {
        if (st == GS_OK) st = gs_fail(err, errlen, GS_ERR_INTERNAL, "param: %s is not a [model] key", hbm_param_names[o->param]);
        hbm_free(hp);
        return st;
    }
    if ((st = alloc_work(hp, err, errlen)) != GS_OK) {
        hbm_free(hp);
        return st;
    }
    *out = hp;
    return GS_OK;
}

void hbm_free(hbm_problem *hp)
{
    if (!hp) return;
    if (hp->r2c) fftw_destroy_plan(hp->r2c);
    if (hp->c2r) fftw_destroy_plan(hp->c2r);
    fftw_free(hp->tbuf);
    fftw_free(hp->fbuf);
    free(hp->q);
    free(hp->Kloc);
    free(hp->cosT);
    free(hp->Rp);
    free(hp);
}

size_t hbm_size(const hbm_problem *hp) { return (size_t)hp->n; }
int hbm_harmonics(const hbm_problem *hp) { return hp->H; }
int hbm_samples(const hbm_problem *hp) { return hp->N; }
double hbm_base_omega(const hbm_problem *hp) { return hp->omega; }
const gear_model *hbm_model(const hbm_problem *hp) { return &hp->m; }

gs_status hbm_set_param(hbm_problem *hp, double value, char *err, size_t errlen)
{
    char buf[64];
    snprintf(buf, sizeof buf, "%.17g", value);
    gs_status st = config_set(&hp->cfg, "model", hp->param_key->name, buf, err, errlen);
    if (st != GS_OK) return st;
    return derive_model(hp, err, errlen);
}

double hbm_get_param(const hbm_problem *hp) { return config_get_user(&hp->cfg, hp->param_key); }

/* ---------------------------------------------------------------- AFT */

/* One coordinate's coefficients c (2H+1) → its d-th time derivative at the N samples. */
static void synthesize(hbm_problem *hp, const double *c, int d, double *y)
{
    const int N = hp->N;
    memset(hp->fbuf, 0, (size_t)(N / 2 + 1) * sizeof *hp->fbuf);
    hp->fbuf[0] = d == 0 ? c[0] : 0.0;
    for (int k = 1; k <= hp->H; k++) {
        double a = c[2 * k - 1], b = c[2 * k];
        const double w = k * hp->omega;
        if (d == 1) {
            const double t = a;
            a = w * b;
            b = -w * t;
        } else if (d == 2) {
            a *= -w * w;
            b *= -w * w;
        }
        /* c2r sums Y_k e^{+i 2π kn/N} over the Hermitian spectrum: Y_k = (a − i b)/2 gives
         * a cos + b sin */
        hp->fbuf[k] = 0.5 * (a - I * b);
    }
    fftw_execute(hp->c2r);
    memcpy(y, hp->tbuf, (size_t)N * sizeof *y);
}

/* N samples y → Galerkin coefficients c (2H+1): mean, (2/N) Σ y cos, (2/N) Σ y sin. */
static void project(hbm_problem *hp, const double *y, double *c)
{
    const int N = hp->N;
    memcpy(hp->tbuf, y, (size_t)N * sizeof *y);
    fftw_execute(hp->r2c);
    c[0] = creal(hp->fbuf[0]) / N;
    for (int k = 1; k <= hp->H; k++) {
        c[2 * k - 1] = 2.0 * creal(hp->fbuf[k]) / N;
        c[2 * k] = -2.0 * cimag(hp->fbuf[k]) / N;
    }
}

static void synthesize_all(hbm_problem *hp, const double *X)
{
    const size_t N = (size_t)hp->N;
    for (int i = 0; i < MODEL_DOF; i++) {
        const double *c = X + (size_t)i * (size_t)hp->nc;
        synthesize(hp, c, 0, hp->q + i * N);
        synthesize(hp, c, 1, hp->qd + i * N);
        synthesize(hp, c, 2, hp->qdd + i * N);
    }
}

static void sample_state(const hbm_problem *hp, size_t j, double *s)
{
    const size_t N = (size_t)hp->N;
    for (int i = 0; i < MODEL_DOF; i++) {
        s[i] = hp->q[i * N + j];
        s[5 + i] = hp->qd[i * N + j];
    }
}

/* ---------------------------------------------------------------- axial centre */

/* MODEL.md §6: with b_b > 0 and the axial pair clear of both axial bearings over the whole
 * period, nothing but damping holds the pair's common axial position: shifting z_p and z_g
 * together by any c that keeps them clear is again a solution, and the two mean balances
 * of the axial equations are then one (their sum is the mean axial bearing force, zero
 * without contact).  The balance therefore replaces the ring's mean axial row R_(z_g, 0)
 * by the axial centre condition
 *     E = k_z · clamp(−⟨z_p + z_g⟩ / 2, −m_lo, m_hi),
 * m_hi = b_b − max_t max(z_p, z_g), m_lo = b_b + min_t min(z_p, z_g) (the room left on
 * each side): the mean of z_p + z_g is zero — where a start from rest at q = 0 leaves it,
 * since the sum of the axial equations integrates to m_p ż_p + m_g ż_g + c_z (z_p + z_g)
 * = 0 while neither bearing touches — or, if that position would touch, the pair sits at
 * the nearest contact-free one.  An iterate that touches an axial bearing keeps the true
 * mean row (the bearing force then determines the position); the rows are computed on the
 * AFT samples, as the residual is. */
typedef struct {
    int active;     /* the iterate is clear of both axial bearings: E replaces R_(z_g, 0) */
    int clamped;    /* 0: the centring term; else E = k_z m_hi or −k_z m_lo at (coord, sample) */
    int coord;      /* Q_ZP or Q_ZG: where the binding extremum lies */
    size_t sample;
    double E;       /* N */
} axial_centre;

static size_t axial_centre_row(const hbm_problem *hp) { return (size_t)Q_ZG * (size_t)hp->nc; }

/* From the samples hp->q of X (synthesize_all done). */
static void axial_centre_eval(const hbm_problem *hp, const double *X, axial_centre *ac)
{
    memset(ac, 0, sizeof *ac);
    const double b_b = hp->m.d.b_b;
    if (!(b_b > 0)) return;
    const size_t N = (size_t)hp->N;
    double zmax = -INFINITY, zmin = INFINITY;
    int cmax = Q_ZP, cmin = Q_ZP;
    size_t jmax = 0, jmin = 0;
    static const int coords[2] = {Q_ZP, Q_ZG};
    for (int k = 0; k < 2; k++)
        for (size_t j = 0; j < N; j++) {
            const double z = hp->q[(size_t)coords[k] * N + j];
            if (z > zmax) zmax = z, cmax = coords[k], jmax = j;
            if (z < zmin) zmin = z, cmin = coords[k], jmin = j;
        }
    if (zmax > b_b || zmin < -b_b) return; /* touching: the bearing force holds the pair */
    const double k_z = hp->m.p.bearing_k_axial, m_hi = b_b - zmax, m_lo = b_b + zmin;
    const size_t nc = (size_t)hp->nc;
    const double shift = -0.5 * (X[Q_ZP * nc] + X[Q_ZG * nc]);
    ac->active = 1;
    if (shift > m_hi) {
        ac->clamped = 1, ac->coord = cmax, ac->sample = jmax, ac->E = k_z * m_hi;
    } else if (shift < -m_lo) {
        ac->clamped = -1, ac->coord = cmin, ac->sample = jmin, ac->E = -k_z * m_lo;
    } else {
        ac->E = k_z * shift;
    }
}

/* The row ∂E/∂X into the column-major Jacobian J (n × n), replacing R_(z_g, 0)'s. */
static void axial_centre_jacobian(const hbm_problem *hp, const axial_centre *ac, double *J)
{
    const size_t n = (size_t)hp->n, nc = (size_t)hp->nc, row = axial_centre_row(hp);
    const double k_z = hp->m.p.bearing_k_axial;
    for (size_t j = 0; j < n; j++) J[j * n + row] = 0.0;
    if (!ac->clamped) {
        J[(Q_ZP * nc) * n + row] = J[(Q_ZG * nc) * n + row] = -0.5 * k_z;
        return;
    }
    /* E = k_z (b_b − z_c(t_j)) or −k_z (b_b + z_c(t_j)): both −k_z times the basis at t_j */
    const size_t H1 = (size_t)hp->H + 1, c0 = (size_t)ac->coord * nc, j = ac->sample;
    J[c0 * n + row] = -k_z;
    for (size_t k = 1; k <= (size_t)hp->H; k++) {
        J[(c0 + 2 * k - 1) * n + row] = -k_z * hp->cosT[j * H1 + k];
        J[(c0 + 2 * k) * n + row] = -k_z * hp->sinT[j * H1 + k];
    }
}

/* ---------------------------------------------------------------- residual */

int hbm_residual(hbm_problem *hp, const double *X, double *R)
{
    const size_t N = (size_t)hp->N;
    synthesize_all(hp, X);
    for (size_t j = 0; j < N; j++) {
        const double t = hp->T * (double)j / (double)N;
        double s[MODEL_NSTATE], ds[MODEL_NSTATE];
        sample_state(hp, j, s);
        /* the integrator's own right-hand side; r = M q̈ − M a (MODEL.md §6 moved left) */
        model_rhs(&hp->m, t, s, ds);
        for (int i = 0; i < MODEL_DOF; i++) hp->r[i * N + j] = hp->mass[i] * (hp->qdd[i * N + j] - ds[5 + i]);
    }
    for (int i = 0; i < MODEL_DOF; i++) project(hp, hp->r + i * N, R + (size_t)i * (size_t)hp->nc);
    axial_centre ac;
    axial_centre_eval(hp, X, &ac);
    if (ac.active) R[axial_centre_row(hp)] = ac.E;
    return 0;
}

/* The discrete cosine and sine sums of N samples y: Cs[m] = (1/N) Σ_j y_j cos(2π m j/N),
 * Sn[m] = (1/N) Σ_j y_j sin(2π m j/N), m = 0 … 2H (any m by the DFT's periodicity). */
static void cos_sin_sums(hbm_problem *hp, const double *y, double *Cs, double *Sn)
{
    const int N = hp->N;
    memcpy(hp->tbuf, y, (size_t)N * sizeof *y);
    fftw_execute(hp->r2c);
    for (int m = 0; m <= 2 * hp->H; m++) {
        const int mm = m % N;
        if (mm <= N / 2) {
            Cs[m] = creal(hp->fbuf[mm]) / N;
            Sn[m] = -cimag(hp->fbuf[mm]) / N;
        } else {
            Cs[m] = creal(hp->fbuf[N - mm]) / N;
            Sn[m] = cimag(hp->fbuf[N - mm]) / N;
        }
    }
}

/* One column (basis function φ_l = cos lθ, or sin lθ when `sine`, θ = ωt) of the Galerkin
 * coefficients (project's normalisation) of f(t)·φ_l, added times `scale` into col[0 … 2H],
 * from the sums of f extended to negative indices (Cx[m] = C[|m|], Sx[m] = sign(m) S[|m|],
 * both centred at m = 0): products of cosines and sines are sums of the harmonics k ± l,
 * and the identities hold exactly for the sampled sums. */
static void product_column(const double *Cx, const double *Sx, int H, int sine, int l, double scale, double *col)
{
    col[0] += scale * (sine ? Sx[l] : Cx[l]);
    for (int k = 1; k <= H; k++) {
        if (sine) {
            col[2 * k - 1] += scale * (Sx[k + l] - Sx[k - l]);
            col[2 * k] += scale * (Cx[k - l] - Cx[k + l]);
        } else {
            col[2 * k - 1] += scale * (Cx[k - l] + Cx[k + l]);
            col[2 * k] += scale * (Sx[k + l] + Sx[k - l]);
        }
    }
}

static void extend_sums(const double *C, const double *S, int H, double *Cx, double *Sx)
{
    for (int m = 0; m <= 2 * H; m++) {
        Cx[2 * H + m] = Cx[2 * H - m] = C[m];
        Sx[2 * H + m] = S[m];
        Sx[2 * H - m] = -S[m];
    }
}

int hbm_jacobian(hbm_problem *hp, const double *X, double *J)
{
    const size_t N = (size_t)hp->N, nc = (size_t)hp->nc, n = (size_t)hp->n;
    const size_t nm = 2 * (size_t)hp->H + 1;
    synthesize_all(hp, X);
    for (size_t j = 0; j < N; j++) {
        double s[MODEL_NSTATE];
        sample_state(hp, j, s);
        model_jacobian(&hp->m, hp->T * (double)j / (double)N, s, hp->Kloc + 25 * j, hp->Cloc + 25 * j);
    }
    /* ∂R_(id, r)/∂X_(jd, c) = ⟨K_e φ_c + C_e φ_c' + [id = jd] m_id φ_c'', ψ_r⟩ with the
     * local stiffness K_e(t) and damping C_e(t) of entry e = (id, jd): from the sums of
     * K_e and C_e (two FFTs per entry) instead of one FFT per column */
    const int H = hp->H;
    const size_t nx = 4 * (size_t)H + 1; /* m = −2H … 2H */
    double *sums = malloc((4 * nm + 4 * nx) * sizeof *sums);
    if (!sums) return -1;
    double *Kc = sums, *Ks = sums + nm, *Cc = sums + 2 * nm, *Cs = sums + 3 * nm;
    double *Kcx = sums + 4 * nm, *Ksx = Kcx + nx, *Ccx = Ksx + nx, *Csx = Ccx + nx;
    double *y = hp->r; /* N doubles of scratch */
    memset(J, 0, n * n * sizeof *J);
    for (int id = 0; id < MODEL_DOF; id++)
        for (int jd = 0; jd < MODEL_DOF; jd++) {
            const size_t e = (size_t)id * 5 + (size_t)jd;
            int anyK = 0, anyC = 0;
            for (size_t t = 0; t < N; t++) {
                anyK |= hp->Kloc[25 * t + e] != 0;
                anyC |= hp->Cloc[25 * t + e] != 0;
            }
            if (!anyK && !anyC && id != jd) continue;
            if (anyK) {
                for (size_t t = 0; t < N; t++) y[t] = hp->Kloc[25 * t + e];
                cos_sin_sums(hp, y, Kc, Ks);
                extend_sums(Kc, Ks, H, Kcx, Ksx);
            }
            if (anyC) {
                for (size_t t = 0; t < N; t++) y[t] = hp->Cloc[25 * t + e];
                cos_sin_sums(hp, y, Cc, Cs);
                extend_sums(Cc, Cs, H, Ccx, Csx);
            }
            const double mass = id == jd ? hp->mass[id] : 0.0;
            for (size_t cc = 0; cc < nc; cc++) {
                const int l = (int)(cc + 1) / 2, sine = cc > 0 && cc % 2 == 0;
                const double w = l * hp->omega;
                double *col = J + ((size_t)jd * nc + cc) * n + (size_t)id * nc;
                if (anyK) product_column(Kcx + 2 * H, Ksx + 2 * H, H, sine, l, 1.0, col);
                /* φ' = −w sin lθ for cos lθ, +w cos lθ for sin lθ; φ'' = −w² φ */
                if (l > 0 && anyC) product_column(Ccx + 2 * H, Csx + 2 * H, H, !sine, l, sine ? w : -w, col);
                if (mass != 0) col[cc] -= mass * w * w;
            }
        }
    free(sums);
    axial_centre ac;
    axial_centre_eval(hp, X, &ac); /* hp->q still holds X's samples */
    if (ac.active) axial_centre_jacobian(hp, &ac, J);
    return 0;
}

int hbm_jacobian_fd(hbm_problem *hp, const double *X, double *J)
{
    const size_t n = (size_t)hp->n;
    double *Xp = malloc(n * sizeof *Xp);
    if (!Xp) return -1;
    memcpy(Xp, X, n * sizeof *Xp);
    /* R is piecewise linear in X between contact switches, so a central difference is
     * exact unless a switch crosses a sample inside the step; the step is 1e-4 μm */
    const double h = 1e-4 * UM;
    for (size_t j = 0; j < n; j++) {
        Xp[j] = X[j] + h;
        hbm_residual(hp, Xp, hp->Rp);
        Xp[j] = X[j] - h;
        hbm_residual(hp, Xp, hp->Rm);
        Xp[j] = X[j];
        for (size_t i = 0; i < n; i++) J[j * n + i] = (hp->Rp[i] - hp->Rm[i]) / (2 * h);
    }
    free(Xp);
    return 0;
}

/* ---------------------------------------------------------------- Newton */

static int newton_res(void *ctx, const double *u, double *f) { return hbm_residual(ctx, u, f); }
static int newton_jac(void *ctx, const double *u, const double *f, double *J)
{
    (void)f;
    hbm_problem *hp = ctx;
    return hp->cfg.hbm.jacobian == HBM_JAC_FD ? hbm_jacobian_fd(hp, u, J) : hbm_jacobian(hp, u, J);
}

static gs_status scales(const hbm_problem *hp, size_t n, double **us, double **fs)
{
    *us = malloc(n * sizeof **us);
    *fs = malloc(n * sizeof **fs);
    if (!*us || !*fs) {
        free(*us);
        free(*fs);
        return GS_ERR_NOMEM;
    }
    for (size_t i = 0; i < n; i++) {
        (*us)[i] = 1.0 / UM;
        (*fs)[i] = 1.0 / hp->F_ref;
    }
    return GS_OK;
}

/* The one-way coupling of MODEL.md §5: the transverse residuals (y_p, y_g, x) do not
 * depend on the axial coefficients (z_p, z_g), so with the transverse unknowns first —
 * and, when `bordered`, the continuation parameter and its arc-length row next — the
 * Jacobian is block lower triangular (newton_blocklu).  perm: n + bordered entries. */
static int is_axial(const hbm_problem *hp, size_t j)
{
    const size_t i = j / (size_t)hp->nc;
    return j < (size_t)hp->n && (i == Q_ZP || i == Q_ZG);
}

static size_t transverse_first(const hbm_problem *hp, int bordered, size_t *perm)
{
    const size_t n = (size_t)hp->n + (bordered ? 1 : 0);
    size_t k = 0;
    for (size_t j = 0; j < n; j++)
        if (!is_axial(hp, j)) perm[k++] = j;
    const size_t lead = k;
    for (size_t j = 0; j < n; j++)
        if (is_axial(hp, j)) perm[k++] = j;
    return lead;
}

/* Why the Jacobian at X cannot be factorised, in the user's terms: a coordinate that no
 * spring holds over the whole period (MODEL.md §4, §6) — the teeth inside the backlash
 * leave x free, a radial bearing inside its clearance leaves that gear's y free.  The axial
 * pair inside its bearings is no such case (axial_centre fixes its position). */
/* Where a coordinate is held by no spring over the whole period of X — the teeth inside the
 * backlash, or a gear inside its radial bearing clearance — its mean is undetermined and the
 * balance has no unique solution, whichever way Newton then fails (a singular Jacobian, or
 * no convergence on a nearly singular one).  Returns 1 and says so in the user's terms
 * (which parameter) when that is the case, else 0. */
static int explain_floating(hbm_problem *hp, const double *X, char *err, size_t errlen)
{
    const size_t N = (size_t)hp->N;
    synthesize_all(hp, X);
    int mesh = 0, yp = 0, yg = 0;
    for (size_t j = 0; j < N; j++) {
        double s[MODEL_NSTATE], dy;
        sample_state(hp, j, s);
        model_mesh_deflection(&hp->m, hp->T * (double)j / (double)N, s, &dy, NULL);
        mesh |= model_dead_zone_slope(dy, hp->m.d.h_y) != 0;
        yp |= model_dead_zone_slope(s[Q_YP], hp->m.d.b_b) != 0;
        yg |= model_dead_zone_slope(s[Q_YG], hp->m.d.b_b) != 0;
    }
    if (!mesh) {
        snprintf(err, errlen,
                 "the teeth stay inside the backlash (backlash_um = %g) over the whole period, so nothing fixes the "
                 "mean of x and harmonic balance has no unique solution; raise torque_Nm or lower backlash_um, or use "
                 "`gearsweep run`",
                 hp->cfg.model.backlash * 1e6);
        return 1;
    }
    if (!yp || !yg) {
        snprintf(err, errlen,
                 "the %s stays inside its radial bearing clearance (bearing_clearance_um = %g) over the whole "
                 "period, so nothing fixes its mean position and harmonic balance has no unique solution; raise "
                 "torque_Nm or lower bearing_clearance_um, or use `gearsweep run`",
                 !yp ? "pinion" : "ring", hp->m.d.b_b * 1e6);
        return 1;
    }
    return 0;
}

gs_status hbm_solve(hbm_problem *hp, double *X, hbm_solve_info *info, char *err, size_t errlen)
{
    const size_t n = (size_t)hp->n;
    double *us, *fs;
    if (scales(hp, n, &us, &fs) != GS_OK) return gs_fail(err, errlen, GS_ERR_NOMEM, "hbm: out of memory");
    newton_options o;
    newton_default_options(&o);
    o.fnorm_tol = hp->cfg.hbm.tol;
    o.max_iters = 100;
    /* KINSOL caps a step at 1000·|u0| scaled, i.e. at 1 μm from rest: allow 10 mm */
    o.max_step = 1e4;
    o.u_scale = us;
    o.f_scale = fs;
    o.polish = 1; /* the reported solution converged to rounding (the linear case: exact) */
    size_t *perm = malloc(n * sizeof *perm);
    if (!perm) {
        free(us);
        free(fs);
        return gs_fail(err, errlen, GS_ERR_NOMEM, "hbm: out of memory");
    }
    o.block_lead = transverse_first(hp, 0, perm);
    o.block_perm = perm;
    newton_stats ns;
    gs_status st = newton_solve(n, X, newton_res, newton_jac, hp, &o, &ns, err, errlen);
    int floating = 0;
    if (st == GS_ERR_SOLVER) {
        floating = explain_floating(hp, X, err, errlen);
        if (!floating && ns.singular)
            snprintf(err, errlen, "the balance's Jacobian is singular (no isolated periodic solution here)");
        else if (!floating)
            snprintf(err, errlen, "Newton did not converge (residual %.3g of k̄_m·1 μm after %ld iterations)",
                     ns.fnorm, ns.iters);
    }
    info->iters = ns.iters;
    info->residual = ns.fnorm;
    /* a floating coordinate is reported as the singular case: the sentence stands alone */
    info->singular = ns.singular || floating;
    free(perm);
    free(us);
    free(fs);
    return st;
}

gs_status hbm_guess(const hbm_problem *hp, double *X, char *err, size_t errlen)
{
    /* the closed-clearance, mean-stiffness problem is linear: one Newton step solves it */
    gs_config lin = hp->cfg;
    lin.hbm.linearize = 1;
    lin.hbm.samples = hp->N;
    hbm_problem *hl = NULL;
    gs_status st = hbm_create(&hl, &lin, err, errlen);
    if (st != GS_OK) return st;
    memset(X, 0, (size_t)hp->n * sizeof *X);
    hbm_solve_info info;
    st = hbm_solve(hl, X, &info, err, errlen);
    hbm_free(hl);
    if (st != GS_OK) return st;
    /* teeth in drive-side contact: the same mesh force needs δ_y larger by h_y (MODEL.md
     * §4), i.e. x larger by h_y; that also moves δ_z by −h_y tan β = −h_z */
    X[Q_X * (size_t)hp->nc] += hp->m.d.h_y;
    return GS_OK;
}

static gs_status solve_by_te_homotopy(hbm_problem *hp, double *X, hbm_solve_info *info, char *err, size_t errlen);

gs_status hbm_seed_integrate(const hbm_problem *hp, double *X, char *err, size_t errlen)
{
    /* integrate the balanced model itself (linearised if asked) with the [run] solver keys */
    gs_config ic = hp->cfg;
    ic.model = hp->m.p;
    const int mesh_per_base = hp->mesh_harmonic; /* ν, or z_p with base = shaft */
    const double common_per_base = hp->cfg.hbm.base == HBM_BASE_SHAFT ? 1.0 : (double)hp->cfg.hbm.subharmonic;
    if (!(ic.run.transient_periods > 0))
        ic.run.transient_periods = hp->cfg.hbm.base == HBM_BASE_SHAFT ? 60.0 : 2000.0;
    ic.run.record_periods = common_per_base;
    int spp = (4 * hp->nc + mesh_per_base - 1) / mesh_per_base;
    if (spp < 16) spp = 16;
    const size_t M = (size_t)spp * (size_t)mesh_per_base; /* samples over one base period */
    integ_workspace *ws = NULL;
    gs_status st = integ_workspace_create(&ws, err, errlen);
    if (st != GS_OK) return st;
    job_output out;
    const job_options jopt = {.samples_per_period = spp};
    st = job_run(ws, &ic, NULL, &jopt, &out);
    integ_workspace_free(ws);
    if (st == GS_OK && out.observer.n_samples < M)
        st = gs_fail(err, errlen, GS_ERR_INTERNAL, "hbm: the seed integration kept %zu samples, not %zu",
                     out.observer.n_samples, M);
    else if (st != GS_OK)
        gs_fail(err, errlen, st, "hbm: seed integration: %s", out.message);
    if (st == GS_OK) {
        /* DFT of exactly one base period of uniform samples, at their absolute times (the
         * excitation phases are those of t) */
        const size_t nc = (size_t)hp->nc;
        memset(X, 0, (size_t)hp->n * sizeof *X);
        for (size_t j = 0; j < M; j++) {
            const double *row = out.observer.samples + j * OBS_TS_COLS;
            const double th = hp->omega * row[0];
            for (int i = 0; i < MODEL_DOF; i++) {
                double *c = X + (size_t)i * nc;
                const double q = row[1 + i];
                c[0] += q / (double)M;
                for (int k = 1; k <= hp->H && 2 * (size_t)k < M; k++) {
                    c[2 * k - 1] += 2.0 * q * cos(k * th) / (double)M;
                    c[2 * k] += 2.0 * q * sin(k * th) / (double)M;
                }
            }
        }
    }
    job_output_free(&out);
    return st;
}

gs_status hbm_solve_cold(hbm_problem *hp, double *X, hbm_solve_info *info, char *err, size_t errlen)
{
    gs_status st;
    char why[512] = "";
    if (hp->cfg.hbm.start == HBM_START_INTEGRATE) {
        if ((st = hbm_seed_integrate(hp, X, err, errlen)) != GS_OK) return st;
        if ((st = hbm_solve(hp, X, info, why, sizeof why)) != GS_OK)
            gs_fail(err, errlen, st, info->singular ? "%s" : "no periodic solution found from the integrator's state: %s",
                    why);
        return st;
    }
    st = hbm_guess(hp, X, why, sizeof why);
    if (st == GS_OK && (st = hbm_solve(hp, X, info, why, sizeof why)) == GS_OK) return GS_OK;
    if (st == GS_ERR_NOMEM) return gs_fail(err, errlen, st, "%s", why);
    st = solve_by_te_homotopy(hp, X, info, why, sizeof why);
    if (st == GS_OK || st == GS_ERR_NOMEM) return st;
    /* last resort: the integrator's steady state */
    char e2[512];
    if (hbm_seed_integrate(hp, X, e2, sizeof e2) == GS_OK) {
        if ((st = hbm_solve(hp, X, info, why, sizeof why)) == GS_OK) return GS_OK;
    }
    if (info->singular) return gs_fail(err, errlen, st, "%s", why);
    return gs_fail(err, errlen, st,
                   "no periodic solution found from the linear guess, an e_r homotopy or the integrator's state: %s",
                   why);
}

static gs_status solve_by_te_homotopy(hbm_problem *hp, double *X, hbm_solve_info *info, char *err, size_t errlen)
{
    gs_status st = GS_ERR_SOLVER;
    /* homotopy in the transmission error: with a small e_r the teeth stay in contact and
     * the guess is close; then e_r grows back to its value, each solution seeding the next */
    const double te = hp->cfg.model.te;
    if (!(te > 0)) return st;
    double s = 0.05, ds = 0.05;
    memset(X, 0, (size_t)hp->n * sizeof *X);
    int have = 0;
    double *Xs = malloc((size_t)hp->n * sizeof *Xs);
    if (!Xs) return gs_fail(err, errlen, GS_ERR_NOMEM, "hbm: out of memory");
    for (;;) {
        hp->cfg.model.te = te * s;
        if ((st = derive_model(hp, err, errlen)) != GS_OK) break;
        if (!have) st = hbm_guess(hp, X, err, errlen);
        if (st == GS_OK) {
            memcpy(Xs, X, (size_t)hp->n * sizeof *Xs);
            st = hbm_solve(hp, X, info, err, errlen);
        }
        if (st == GS_OK) {
            have = 1;
            if (s >= 1.0) break;
            ds = fmin(ds * 1.5, 0.25);
            s = fmin(1.0, s + ds);
        } else {
            if (!have || ds < 1e-3) break;
            memcpy(X, Xs, (size_t)hp->n * sizeof *X);
            s -= ds;
            ds *= 0.5;
            s += ds;
        }
    }
    free(Xs);
    hp->cfg.model.te = te;
    gs_status dst = derive_model(hp, err, errlen);
    return st != GS_OK ? st : dst;
}

/* ---------------------------------------------------------------- observables */

/* Value and first two derivatives of a series c (2H+1) at t. */
static void series_eval(const hbm_problem *hp, const double *c, double t, double *v, double *dv, double *ddv)
{
    double f = c[0], df = 0, ddf = 0;
    const double th = hp->omega * t;
    const double c1 = cos(th), s1 = sin(th);
    double ck = 1, sk = 0;
    for (int k = 1; k <= hp->H; k++) {
        const double cn = ck * c1 - sk * s1;
        sk = sk * c1 + ck * s1;
        ck = cn;
        const double a = c[2 * k - 1], b = c[2 * k], w = k * hp->omega;
        f += a * ck + b * sk;
        df += w * (b * ck - a * sk);
        ddf -= w * w * (a * ck + b * sk);
    }
    *v = f;
    if (dv) *dv = df;
    if (ddv) *ddv = ddf;
}

void hbm_state(const hbm_problem *hp, const double *X, double t, double *s)
{
    enum { SHARED_MAX_H = 128 };
    if (hp->H > SHARED_MAX_H) {
        for (int i = 0; i < MODEL_DOF; i++)
            series_eval(hp, X + (size_t)i * (size_t)hp->nc, t, &s[i], &s[5 + i], NULL);
        return;
    }
    /* the same recurrence as series_eval, run once for all five coordinates (the Floquet
     * integration evaluates the orbit at every RK4 stage) */
    double ck[SHARED_MAX_H + 1], sk[SHARED_MAX_H + 1];
    const double th = hp->omega * t, c1 = cos(th), s1 = sin(th);
    ck[0] = 1, sk[0] = 0;
    for (int k = 1; k <= hp->H; k++) {
        ck[k] = ck[k - 1] * c1 - sk[k - 1] * s1;
        sk[k] = sk[k - 1] * c1 + ck[k - 1] * s1;
    }
    for (int i = 0; i < MODEL_DOF; i++) {
        const double *c = X + (size_t)i * (size_t)hp->nc;
        double f = c[0], df = 0;
        for (int k = 1; k <= hp->H; k++) {
            const double a = c[2 * k - 1], b = c[2 * k], w = k * hp->omega;
            f += a * ck[k] + b * sk[k];
            df += w * (b * ck[k] - a * sk[k]);
        }
        s[i] = f;
        s[5 + i] = df;
    }
}

void hbm_orbit(const hbm_problem *hp, const double *X, size_t rows, double *out)
{
    const size_t nc = (size_t)hp->nc;
    for (size_t r = 0; r < rows; r++) {
        const double t = hp->T * (double)r / (double)rows;
        double *o = out + r * HBM_ORBIT_COLS;
        o[0] = t;
        for (int i = 0; i < MODEL_DOF; i++)
            series_eval(hp, X + (size_t)i * nc, t, &o[1 + i], &o[1 + MODEL_DOF + i], &o[1 + 2 * MODEL_DOF + i]);
        double s[MODEL_NSTATE];
        for (int i = 0; i < MODEL_DOF; i++) s[i] = o[1 + i], s[5 + i] = o[1 + MODEL_DOF + i];
        model_mesh_deflection(&hp->m, t, s, &o[1 + 3 * MODEL_DOF], NULL);
    }
}

/* A root of the series' derivative in [a, b], where it changes sign (da: its value at a):
 * Newton on the derivative, kept inside the bracket by bisection, to the last
 * representable time; returns the series' value there. */
static double stationary_value(const hbm_problem *hp, const double *c, double a, double b, double da)
{
    double t = 0.5 * (a + b);
    for (int it = 0; it < 100; it++) {
        double v, dv, ddv;
        series_eval(hp, c, t, &v, &dv, &ddv);
        if (dv == 0) break;
        if ((dv < 0) == (da < 0)) a = t, da = dv;
        else b = t;
        double tn = ddv != 0 ? t - dv / ddv : 0.5 * (a + b);
        if (!(tn > a && tn < b)) tn = 0.5 * (a + b);
        if (tn == t || b - a <= 4 * 2.3e-16 * fabs(t) + 1e-300) break;
        t = tn;
    }
    double v;
    series_eval(hp, c, t, &v, NULL, NULL);
    return v;
}

void hbm_observe(const hbm_problem *hp, const double *X, hbm_observables *o)
{
    const size_t nc = (size_t)hp->nc;
    double c[HBM_OBS][nc > 0 ? nc : 1];
    for (int i = 0; i < MODEL_DOF; i++) memcpy(c[i], X + i * nc, nc * sizeof(double));
    /* δ_y = y_p − y_g + x − e_y sin ω_m t (MODEL.md §5), ω_m = mesh_harmonic · ω */
    for (size_t j = 0; j < nc; j++) c[5][j] = X[Q_YP * nc + j] - X[Q_YG * nc + j] + X[Q_X * nc + j];
    c[5][2 * (size_t)hp->mesh_harmonic] -= hp->m.e_y;
    /* Extrema of the truncated series itself (MODEL.md §8: on the continuous solution): the
     * derivative, a trigonometric polynomial with at most 2H roots a period, is sampled on
     * a grid of at least 32 points per period of the highest harmonic; each sign change
     * brackets a stationary point, found by stationary_value.  The grid values themselves
     * are candidates too (a pair of roots closer than the grid spacing is a bump smaller
     * than the grid's own error). */
    int G = hp->N * 8 > 2048 ? hp->N * 8 : 2048;
    if (G < 32 * hp->H) G = 32 * hp->H;
    const double dt = hp->T / G;
    double vmax[HBM_OBS], vmin[HBM_OBS], d0[HBM_OBS], dprev[HBM_OBS];
    for (int ch = 0; ch < HBM_OBS; ch++) vmax[ch] = -INFINITY, vmin[ch] = INFINITY;
    for (int g = 0; g <= G; g++) {
        /* g = G is t = T again: its derivative closes the last bracket */
        const double th = hp->omega * (g % G) * dt, c1 = cos(th), s1 = sin(th);
        double v[HBM_OBS], dv[HBM_OBS], ck = 1, sk = 0;
        for (int ch = 0; ch < HBM_OBS; ch++) v[ch] = c[ch][0], dv[ch] = 0;
        for (int k = 1; k <= hp->H; k++) {
            const double cn = ck * c1 - sk * s1;
            sk = sk * c1 + ck * s1;
            ck = cn;
            const double w = k * hp->omega;
            for (int ch = 0; ch < HBM_OBS; ch++) {
                const double a = c[ch][2 * k - 1], b = c[ch][2 * k];
                v[ch] += a * ck + b * sk;
                dv[ch] += w * (b * ck - a * sk);
            }
        }
        for (int ch = 0; ch < HBM_OBS; ch++) {
            if (g == G) dv[ch] = d0[ch];
            if (g == 0) d0[ch] = dv[ch];
            vmax[ch] = fmax(vmax[ch], v[ch]);
            vmin[ch] = fmin(vmin[ch], v[ch]);
            if (g > 0 && (dprev[ch] < 0) != (dv[ch] < 0) && dprev[ch] != 0) {
                const double e = stationary_value(hp, c[ch], (g - 1) * dt, g * dt, dprev[ch]);
                vmax[ch] = fmax(vmax[ch], e);
                vmin[ch] = fmin(vmin[ch], e);
            }
            dprev[ch] = dv[ch];
        }
    }
    for (int ch = 0; ch < HBM_OBS; ch++) {
        o->mean[ch] = c[ch][0];
        o->p2p[ch] = vmax[ch] - vmin[ch];
    }
    for (int k = 1; k <= HBM_MAX_REPORT_HARMONICS; k++)
        o->delta_y_amp[k - 1] = k <= hp->H ? hypot(c[5][2 * k - 1], c[5][2 * k]) : NAN;
}

/* ---------------------------------------------------------------- Floquet */

/* ṡ-Jacobian A(t) (10×10 row-major) of MODEL.md §6 about the HB solution at t:
 * [0 I; −M⁻¹K(t) −M⁻¹C(t)] with K, C the local stiffness and damping of model_jacobian. */
static void state_jacobian(const hbm_problem *hp, const double *X, double t, double *A)
{
    double s[MODEL_NSTATE], K[25], C[25];
    hbm_state(hp, X, t, s);
    model_jacobian(&hp->m, t, s, K, C);
    memset(A, 0, 100 * sizeof *A);
    for (int i = 0; i < 5; i++) {
        A[i * 10 + 5 + i] = 1.0;
        for (int j = 0; j < 5; j++) {
            A[(5 + i) * 10 + j] = -K[i * 5 + j] / hp->mass[i];
            A[(5 + i) * 10 + 5 + j] = -C[i * 5 + j] / hp->mass[i];
        }
    }
}

/* out = A P for A = [0 I; −M⁻¹K −M⁻¹C] (state_jacobian): the upper half is P's lower half
 * (the terms skipped are exact zeros, so the sums are the full product's) */
static void mat_apply(const double *A, const double *P, double *out)
{
    memcpy(out, P + 50, 50 * sizeof *out);
    for (int i = 5; i < 10; i++)
        for (int j = 0; j < 10; j++) {
            double v = 0;
            for (int k = 0; k < 10; k++) v += A[i * 10 + k] * P[k * 10 + j];
            out[i * 10 + j] = v;
        }
}

/* Switching function k of the HB orbit at t (MODEL.md §4 clearances, model_switch_functions). */
static double orbit_switch(const hbm_problem *hp, const double *X, double t, int k)
{
    double s[MODEL_NSTATE], g[MODEL_MAX_SWITCHES];
    hbm_state(hp, X, t, s);
    model_switch_functions(&hp->m, t, s, g);
    return g[k];
}

static int cmp_time(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* One RK4 step of Φ' = A(t) Φ on [t, t + h] inside a piece [lo, hi] on which the local
 * Jacobian is smooth: A is evaluated at times kept a hair inside the piece, so that at a
 * breakpoint the slope of the dead zone is that of the piece being integrated. */
static void rk4_step(const hbm_problem *hp, const double *X, double t, double h, double lo, double hi, double *P)
{
    double k1[100], k2[100], k3[100], k4[100], tmp[100], A[100];
    const double eps = 1e-9 * (hi - lo);
    const double t0 = fmax(t, lo + eps), t1 = fmin(t + 0.5 * h, hi - eps), t2 = fmin(t + h, hi - eps);
    state_jacobian(hp, X, t0, A);
    mat_apply(A, P, k1);
    for (int i = 0; i < 100; i++) tmp[i] = P[i] + 0.5 * h * k1[i];
    state_jacobian(hp, X, t1, A);
    mat_apply(A, tmp, k2);
    for (int i = 0; i < 100; i++) tmp[i] = P[i] + 0.5 * h * k2[i];
    mat_apply(A, tmp, k3);
    for (int i = 0; i < 100; i++) tmp[i] = P[i] + h * k3[i];
    state_jacobian(hp, X, t2, A);
    mat_apply(A, tmp, k4);
    for (int i = 0; i < 100; i++) P[i] += h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
}

/* Append t to the growing array *bp (doubling it when full); on failure *bp is freed. */
static int push_time(double **bp, size_t *nb, size_t *cap, double t)
{
    if (*nb == *cap) {
        double *q = realloc(*bp, 2 * *cap * sizeof *q);
        if (!q) {
            free(*bp);
            *bp = NULL;
            return -1;
        }
        *bp = q;
        *cap *= 2;
    }
    (*bp)[(*nb)++] = t;
    return 0;
}

/* MODEL.md §6, floating axial pair: the common axial shift u = e_zp + e_zg (positions) is
 * a fixed vector of the monodromy matrix, P u = u, whenever neither axial bearing touches
 * along the orbit (the linearised equations then do not see it: A u = 0).  In the basis
 * with e_zg replaced by u, P's column for u is e_zg; deleting that row and column leaves
 * the other nine multipliers.  The test allows for the rounding of the RK4 products. */
static int neutral_axial_shift(const double *P)
{
    double pmax = 0, dmax = 0;
    for (int i = 0; i < 100; i++) pmax = fmax(pmax, fabs(P[i]));
    for (int i = 0; i < 10; i++)
        dmax = fmax(dmax, fabs(P[i * 10 + Q_ZP] + P[i * 10 + Q_ZG] - (i == Q_ZP || i == Q_ZG ? 1.0 : 0.0)));
    return dmax <= 1e-10 * pmax;
}

/* The times in [0, T) at which the variational equation's coefficient jumps, sorted, 0
 * first (*times from malloc).  The dead-zone forces are continuous in the state, so the
 * variational equation needs no saltation at contact switches, but its coefficient jumps
 * there (the dead zone's slope, MODEL.md §4) and at the rectangular stiffness's jumps.  The
 * switches are sign changes of the orbit's switching functions on the grid of T / steps,
 * refined by bisection; the RK4 steps end on all of these times, which keeps the method's
 * fourth order.  Returns −1 when out of memory. */
static int coefficient_jumps(const hbm_problem *hp, const double *X, int steps, double **times, size_t *count)
{
    const double T = hp->T, h = T / steps;
    const int nsw = model_switch_count(&hp->m);
    size_t nb = 0, cap = 64;
    double *bp = malloc(cap * sizeof *bp);
    if (!bp) return -1;
    bp[nb++] = 0.0;
    double gprev[MODEL_MAX_SWITCHES], gcur[MODEL_MAX_SWITCHES];
    {
        double s0[MODEL_NSTATE];
        hbm_state(hp, X, 0.0, s0);
        model_switch_functions(&hp->m, 0.0, s0, gprev);
    }
    for (int n = 1; n <= steps && nsw > 0; n++) {
        const double tb = n * h;
        double sb[MODEL_NSTATE];
        hbm_state(hp, X, tb, sb);
        model_switch_functions(&hp->m, tb, sb, gcur);
        for (int k = 0; k < nsw; k++) {
            const double ga = gprev[k], gb = gcur[k];
            if ((ga < 0) != (gb < 0)) {
                double lo = tb - h, hi = tb, glo = ga;
                for (int it = 0; it < 50 && hi - lo > 1e-14 * T; it++) {
                    const double mid = 0.5 * (lo + hi), gm = orbit_switch(hp, X, mid, k);
                    if ((gm < 0) == (glo < 0)) lo = mid, glo = gm;
                    else hi = mid;
                }
                if (push_time(&bp, &nb, &cap, 0.5 * (lo + hi)) != 0) goto fail;
            }
        }
        memcpy(gprev, gcur, sizeof gprev);
    }
    for (double tj = model_next_stiffness_jump(&hp->m, 0.0); tj < T; tj = model_next_stiffness_jump(&hp->m, tj)) {
        if (push_time(&bp, &nb, &cap, tj) != 0) goto fail;
    }
    qsort(bp, nb, sizeof *bp, cmp_time);
    *times = bp;
    *count = nb;
    return 0;
fail:
    free(bp);
    return -1;
}

/* The monodromy matrix P (10×10 row-major) by RK4 on the step grid of h, each stretch
 * between two coefficient jumps bp[b], bp[b + 1] in whole steps of its own. */
static void monodromy(const hbm_problem *hp, const double *X, const double *bp, size_t nb, double h, double *P)
{
    const double T = hp->T;
    memset(P, 0, 100 * sizeof *P);
    for (int i = 0; i < 10; i++) P[i * 11] = 1.0;
    for (size_t b = 0; b < nb; b++) {
        const double lo = bp[b], hi = b + 1 < nb ? bp[b + 1] : T;
        if (!(hi - lo > 1e-13 * T)) continue;
        const int m = (int)ceil((hi - lo) / h);
        const double hs = (hi - lo) / m;
        for (int n = 0; n < m; n++) rk4_step(hp, X, lo + n * hs, hs, lo, hi, P);
    }
}

/* The Floquet multipliers: the eigenvalues of P, and the largest modulus. */
static gs_status multipliers(const double *P, double *mu_re, double *mu_im, double *max_abs, char *err,
                             size_t errlen)
{
    /* the floating axial pair's neutral shift: its multiplier is 1 by symmetry; the other
     * nine are P's eigenvalues on the quotient by u (neutral_axial_shift) */
    const int neutral = neutral_axial_shift(P);
    int idx[10], nk = 0;
    for (int i = 0; i < 10; i++)
        if (!neutral || i != Q_ZG) idx[nk++] = i;
    /* LAPACK is column-major */
    double a[100], work[400], dummy[1];
    for (int i = 0; i < nk; i++)
        for (int j = 0; j < nk; j++)
            a[j * nk + i] = P[idx[i] * 10 + idx[j]] - (neutral && idx[i] == Q_ZP ? P[Q_ZG * 10 + idx[j]] : 0.0);
    const int one = 1, lwork = 400;
    int info = 0;
    dgeev_("N", "N", &nk, a, &nk, mu_re, mu_im, dummy, &one, dummy, &one, work, &lwork, &info);
    if (info != 0)
        return gs_fail(err, errlen, GS_ERR_INTERNAL, "hbm: dgeev of the monodromy matrix failed (info %d)", info);
    if (neutral) mu_re[9] = 1.0, mu_im[9] = 0.0;
    double m = 0;
    for (int i = 0; i < nk; i++) m = fmax(m, hypot(mu_re[i], mu_im[i]));
    *max_abs = m;
    return GS_OK;
}

gs_status hbm_floquet(const hbm_problem *hp, const double *X, int steps, double *mu_re, double *mu_im,
                      double *max_abs, char *err, size_t errlen)
{
    if (steps < 1) steps = 200 * hp->mesh_harmonic;
    double *bp = NULL, P[100];
    size_t nb = 0;
    if (coefficient_jumps(hp, X, steps, &bp, &nb) != 0)
        return gs_fail(err, errlen, GS_ERR_NOMEM, "hbm: out of memory");
    monodromy(hp, X, bp, nb, hp->T / steps, P);
    free(bp);
    return multipliers(P, mu_re, mu_im, max_abs, err, errlen);
}

const char *hbm_classify(const double *mr0, const double *mi0, const double *mr1, const double *mi1)
{
    double m0 = 0, m1 = 0;
    int k0 = 0, k1 = 0;
    for (int i = 0; i < 10; i++) {
        /* the neutral axial shift (hbm_floquet) judges nothing */
        const double a = i == 9 && mr0[9] == 1.0 && mi0[9] == 0.0 ? 0.0 : hypot(mr0[i], mi0[i]);
        const double b = i == 9 && mr1[9] == 1.0 && mi1[9] == 0.0 ? 0.0 : hypot(mr1[i], mi1[i]);
        if (a > m0) m0 = a, k0 = i;
        if (b > m1) m1 = b, k1 = i;
    }
    if ((m0 < 1.0) == (m1 < 1.0)) return "";
    /* the multiplier that is outside the unit circle on the unstable side */
    const double re = m0 >= 1.0 ? mr0[k0] : mr1[k1], im = m0 >= 1.0 ? mi0[k0] : mi1[k1];
    if (fabs(im) > 1e-6 * hypot(re, im)) return "ns";
    return re > 0 ? "fold" : "pd";
}

gs_status hbm_locate(hbm_problem *hp, const double *Xa, double la, const double *Xb, double lb, int iters,
                     double *l_star, char *err, size_t errlen)
{
    const size_t n = (size_t)hp->n;
    const double p0 = hbm_get_param(hp);
    double *A = malloc(3 * n * sizeof *A);
    if (!A) return gs_fail(err, errlen, GS_ERR_NOMEM, "hbm: out of memory");
    double *B = A + n, *Xm = B + n;
    memcpy(A, Xa, n * sizeof *A);
    memcpy(B, Xb, n * sizeof *B);
    double mr[10], mi[10], m;
    gs_status st = hbm_set_param(hp, la, err, errlen);
    if (st == GS_OK) st = hbm_floquet(hp, A, 0, mr, mi, &m, err, errlen);
    const int stable_a = m < 1.0;
    for (int it = 0; st == GS_OK && it < iters; it++) {
        /* bisection in the parameter, each midpoint solved at fixed parameter from the
         * interpolated coefficients */
        const double lm = 0.5 * (la + lb);
        for (size_t j = 0; j < n; j++) Xm[j] = 0.5 * (A[j] + B[j]);
        hbm_solve_info info;
        if ((st = hbm_set_param(hp, lm, err, errlen)) != GS_OK) break;
        if ((st = hbm_solve(hp, Xm, &info, err, errlen)) != GS_OK) break;
        if ((st = hbm_floquet(hp, Xm, 0, mr, mi, &m, err, errlen)) != GS_OK) break;
        if ((m < 1.0) == stable_a) {
            la = lm;
            memcpy(A, Xm, n * sizeof *A);
        } else {
            lb = lm;
            memcpy(B, Xm, n * sizeof *B);
        }
    }
    free(A);
    *l_star = 0.5 * (la + lb);
    char e2[256];
    gs_status rst = hbm_set_param(hp, p0, e2, sizeof e2);
    return st != GS_OK ? st : rst;
}

/* ---------------------------------------------------------------- continuation */

/* Pseudo-arc-length: unknowns u = (X [m], λ [user unit]); the arc is measured in the
 * scaled coordinates z = D u, D = diag(1/μm, …, 1/λ_scale), so that a unit of arc is a
 * micrometre of any transverse coefficient or a hundredth of the parameter range (the
 * axial coefficients are left out of the arc: see arc_tangent). */
typedef struct {
    hbm_problem *hp;
    size_t n;             /* coefficients; the system has n + 1 unknowns */
    double lambda_scale;
    double *tau;          /* tangent in z (n + 1), unit in its transverse and λ part */
    double *row;          /* τ with its axial entries zeroed: the arc-length row */
    double *zp;           /* predictor in z (n + 1) */
    double *J;            /* n × n scratch */
    double *Rl;           /* ∂R/∂λ (n) */
    int param_fail;       /* an iterate asks for a λ outside the key's range */
} arc_ctx;

static double zscale(const arc_ctx *a, size_t j) { return j < a->n ? 1.0 / UM : 1.0 / a->lambda_scale; }

static int arc_set_lambda(arc_ctx *a, double lambda)
{
    char e[256];
    if (hbm_get_param(a->hp) == lambda) return 0;
    if (hbm_set_param(a->hp, lambda, e, sizeof e) != GS_OK) {
        a->param_fail = 1;
        return -1;
    }
    return 0;
}

static int arc_res(void *ctx, const double *u, double *f)
{
    arc_ctx *a = ctx;
    if (arc_set_lambda(a, u[a->n]) != 0) return -1;
    hbm_residual(a->hp, u, f);
    double g = 0;
    for (size_t j = 0; j <= a->n; j++) g += a->row[j] * (zscale(a, j) * u[j] - a->zp[j]);
    f[a->n] = g;
    return 0;
}

/* ∂R/∂λ by a central difference in the parameter (the parameter enters the model
 * through model_init, not through a formula this module could differentiate). */
static int dR_dlambda(arc_ctx *a, const double *X, double lambda, double *Rl)
{
    const double h = 1e-6 * fmax(fabs(lambda), a->lambda_scale);
    if (arc_set_lambda(a, lambda + h) != 0) return -1;
    hbm_residual(a->hp, X, a->hp->Rp);
    if (arc_set_lambda(a, lambda - h) != 0) return -1;
    hbm_residual(a->hp, X, a->hp->Rm);
    if (arc_set_lambda(a, lambda) != 0) return -1;
    for (size_t i = 0; i < a->n; i++) Rl[i] = (a->hp->Rp[i] - a->hp->Rm[i]) / (2 * h);
    return 0;
}

/* The bordered matrix [∂R/∂X ∂R/∂λ; τᵀD] (column-major, (n+1)²) at u. */
static int arc_matrix(arc_ctx *a, const double *u, double *A)
{
    const size_t n = a->n, n1 = n + 1;
    hbm_problem *hp = a->hp;
    if (arc_set_lambda(a, u[n]) != 0) return -1;
    int rc = hp->cfg.hbm.jacobian == HBM_JAC_FD ? hbm_jacobian_fd(hp, u, a->J) : hbm_jacobian(hp, u, a->J);
    if (rc != 0 || dR_dlambda(a, u, u[n], a->Rl) != 0) return -1;
    for (size_t j = 0; j < n; j++) memcpy(A + j * n1, a->J + j * n, n * sizeof *A);
    memcpy(A + n * n1, a->Rl, n * sizeof *A);
    for (size_t j = 0; j < n1; j++) A[j * n1 + n] = a->row[j] * zscale(a, j);
    return 0;
}

static int arc_jac(void *ctx, const double *u, const double *f, double *A)
{
    (void)f;
    return arc_matrix(ctx, u, A);
}

/* New tangent at u: solve [∂R/∂X ∂R/∂λ; ρ_oldᵀD] w = e_{n+1} (ρ: the arc-length row);
 * τ = Dw/|Dw| keeps the orientation of τ_old (ρ_oldᵀ D w = 1 > 0), which is what carries
 * the curve round folds.  The arc is measured in the transverse coefficients and λ only:
 * the axial ones are driven by them (MODEL.md §5) and turn with them, and leaving them out
 * of the row keeps the bordered matrix block lower triangular (newton_blocklu).
 * reuse: bl already holds the corrector's last factorisation — the bordered matrix at its
 * last-but-one iterate with the same row ρ_old — which is good enough for a predictor
 * direction and saves a Jacobian and an LU per point. */
static int arc_tangent(arc_ctx *a, const double *u, double *A, newton_blocklu *bl, double *w, int reuse)
{
    const size_t n1 = a->n + 1;
    if (!reuse) {
        if (arc_matrix(a, u, A) != 0) return -1;
        if (newton_blocklu_factor(bl, A) != 0) return -1;
    }
    memset(w, 0, n1 * sizeof *w);
    w[n1 - 1] = 1.0;
    newton_blocklu_solve(bl, w);
    double norm = 0;
    for (size_t j = 0; j < n1; j++) {
        w[j] *= zscale(a, j);
        if (!is_axial(a->hp, j)) norm += w[j] * w[j];
    }
    norm = sqrt(norm);
    if (!(norm > 0) || !isfinite(norm)) return -1;
    for (size_t j = 0; j < n1; j++) {
        a->tau[j] = w[j] / norm;
        a->row[j] = is_axial(a->hp, j) ? 0.0 : a->tau[j];
    }
    return 0;
}

/* The largest change of max |μ| between neighbouring continuation points (above the
 * floor step): larger changes are refined. */
#define HBM_MAX_MULTIPLIER_STEP 0.1

/* The step limit that keeps the continuation from stepping over a change of stability
 * (hbm.h): m0, m1 are the largest multipliers at the last two points u0, u1 (arc distance
 * d apart, measured as the arc is); extrapolating m linearly, a step toward |μ| = 1 is
 * held to half the distance predicted to reach it, one away from it to twice that
 * distance, and neither below floor.  Returns the limited step. */
static double stability_step(const arc_ctx *a, const double *u0, const double *u1, double m0, double m1, double ds,
                             double floor)
{
    double d = 0;
    for (size_t j = 0; j <= a->n; j++)
        if (!is_axial(a->hp, j)) d += pow(zscale(a, j) * (u1[j] - u0[j]), 2);
    d = sqrt(d);
    const double dm = m1 - m0;
    if (!(d > 0) || dm == 0 || !isfinite(dm)) return ds;
    const double reach = fabs(1.0 - m1) * d / fabs(dm);
    const int toward = (1.0 - m1) * dm > 0;
    const double lim = fmax(floor, toward ? 0.25 * reach : reach);
    return fmin(ds, lim);
}

/* The points traced so far, in the arc's scaled coordinates (transverse coefficients and
 * λ; the axial ones are left out of the arc). */
typedef struct {
    double *z;
    size_t rows, cap, dim;
} trace;

static int trace_push(const arc_ctx *a, trace *tr, const double *u)
{
    if (!tr->dim)
        for (size_t j = 0; j <= a->n; j++) tr->dim += !is_axial(a->hp, j);
    if (tr->rows == tr->cap) {
        const size_t cap = tr->cap ? 2 * tr->cap : 256;
        double *z = realloc(tr->z, cap * tr->dim * sizeof *z);
        if (!z) return -1;
        tr->z = z, tr->cap = cap;
    }
    double *r = tr->z + tr->rows++ * tr->dim;
    for (size_t j = 0, k = 0; j <= a->n; j++)
        if (!is_axial(a->hp, j)) r[k++] = zscale(a, j) * u[j];
    return 0;
}

/* The new point u1 (one step from u0) lies closer to a point traced before — not one of
 * the last three — than half that step: at a non-smooth corner the arc-length corrector
 * can turn onto the part of the branch it came along, and would trace it again. */
static int retraced(const arc_ctx *a, const trace *tr, const double *u0, const double *u1)
{
    double step = 0;
    for (size_t j = 0; j <= a->n; j++)
        if (!is_axial(a->hp, j)) step += pow(zscale(a, j) * (u1[j] - u0[j]), 2);
    const double lim = 0.25 * step; /* (half the step)² */
    for (size_t r = 0; r + 3 < tr->rows; r++) {
        const double *z = tr->z + r * tr->dim;
        double d = 0;
        for (size_t j = 0, k = 0; j <= a->n && d < lim; j++)
            if (!is_axial(a->hp, j)) d += pow(zscale(a, j) * u1[j] - z[k++], 2);
        if (d < lim) return 1;
    }
    return 0;
}

/* The continuation's workspace and step control (hbm_continue).  Arc steps ds are in
 * z-units: the parameter alone spans 100 of them over the range. */
typedef struct {
    hbm_problem *hp;
    arc_ctx a;
    double *u, *u0;         /* the point being solved and the last accepted one (n + 1) */
    double *A, *w;          /* bordered matrix ((n + 1)²) and the tangent's solution (n + 1) */
    size_t *perm;           /* unknowns, transverse ones first (newton_blocklu) */
    size_t lead;            /* the transverse block's size */
    newton_blocklu bl;
    int bl_ok;
    double *us, *fs;        /* Newton's unknown and residual scales */
    trace hist;
    newton_options no;      /* the corrector's */
    double dir;             /* +1 or −1: the direction from `from` to `to` */
    double ds, ds_init, ds_min, ds_max, ds_floor;
    double m_prev;          /* largest multiplier of the last accepted point */
    int jumps;              /* jumps over a stalled corner since the last accepted point */
    double *failed_param, *failed_residual;
} continuation;

/* One predictor–corrector step. */
typedef struct {
    gs_status st;           /* the corrector's */
    double lam_pred;        /* the predictor's parameter */
    int past_end;           /* the point is the last one, on `to` */
    int fresh_lu;           /* the corrector factorised the bordered matrix (arc_tangent reuses it) */
    newton_stats ns;
} arc_step;

static void cont_free(continuation *c)
{
    free(c->hist.z);
    free(c->u);
    free(c->u0);
    free(c->A);
    free(c->w);
    if (c->bl_ok) newton_blocklu_free(&c->bl);
    free(c->perm);
    free(c->a.tau);
    free(c->a.row);
    free(c->a.zp);
    free(c->a.J);
    free(c->a.Rl);
    free(c->us);
    free(c->fs);
}

static gs_status cont_alloc(continuation *c, hbm_problem *hp, char *err, size_t errlen)
{
    const size_t n = (size_t)hp->n, n1 = n + 1;
    c->hp = hp;
    c->u = calloc(n1, sizeof *c->u);
    c->u0 = calloc(n1, sizeof *c->u0);
    c->A = malloc(n1 * n1 * sizeof *c->A);
    c->w = malloc(n1 * sizeof *c->w);
    c->perm = malloc(n1 * sizeof *c->perm);
    c->lead = c->perm ? transverse_first(hp, 1, c->perm) : 0;
    c->bl_ok = c->perm && newton_blocklu_init(&c->bl, n1, c->lead, c->perm) == 0;
    c->a = (arc_ctx){.hp = hp, .n = n};
    c->a.tau = calloc(n1, sizeof *c->a.tau);
    c->a.row = calloc(n1, sizeof *c->a.row);
    c->a.zp = calloc(n1, sizeof *c->a.zp);
    c->a.J = malloc(n * n * sizeof *c->a.J);
    c->a.Rl = malloc(n * sizeof *c->a.Rl);
    if (!c->u || !c->u0 || !c->A || !c->w || !c->bl_ok || !c->a.tau || !c->a.row || !c->a.zp || !c->a.J ||
        !c->a.Rl || scales(hp, n1, &c->us, &c->fs) != GS_OK)
        return gs_fail(err, errlen, GS_ERR_NOMEM, "hbm: out of memory (continuation of %zu unknowns)", n1);
    return GS_OK;
}

/* The first point: Newton at fixed parameter from the linear solution moved into contact,
 * with a homotopy in e_r if that fails (hbm_solve_cold), and its multipliers. */
static gs_status cont_first_point(continuation *c, hbm_solve_info *info, char *msg, size_t msglen, char *err,
                                  size_t errlen)
{
    hbm_problem *hp = c->hp;
    gs_status st = hbm_solve_cold(hp, c->u, info, msg, msglen);
    if (st != GS_OK) {
        if (c->failed_param) *c->failed_param = hbm_get_param(hp);
        if (c->failed_residual) *c->failed_residual = info->residual;
        if (info->singular)
            return gs_fail(err, errlen, st, "hbm: at %s = %g %s", hp->param_key->name, hbm_get_param(hp), msg);
        return gs_fail(err, errlen, st,
                       "hbm: at %s = %g %s; the response there may not be periodic (`gearsweep sim` shows it) or "
                       "be reached only by a continuation (from, to) from a periodic point",
                       hp->param_key->name, hbm_get_param(hp), msg);
    }
    c->u[c->a.n] = hbm_get_param(hp);
    if ((st = hbm_floquet(hp, c->u, 0, info->mu_re, info->mu_im, &info->max_multiplier, err, errlen)) != GS_OK)
        return st;
    if (trace_push(&c->a, &c->hist, c->u) != 0)
        return gs_fail(err, errlen, GS_ERR_NOMEM, "hbm: out of memory (continuation history)");
    return GS_OK;
}

/* The corrector's Newton options: scaled like the arc, block LU on the bordered matrix. */
static void cont_newton_options(continuation *c)
{
    const size_t n = c->a.n, n1 = n + 1;
    for (size_t j = 0; j < n1; j++) c->fs[j] = j < n ? 1.0 / c->hp->F_ref : 1.0;
    for (size_t j = 0; j < n1; j++) c->us[j] = zscale(&c->a, j);
    newton_options *no = &c->no;
    newton_default_options(no);
    no->fnorm_tol = c->hp->cfg.hbm.tol;
    no->max_iters = 40;
    no->max_step = 1e4;
    no->u_scale = c->us;
    no->f_scale = c->fs;
    no->block_lead = c->lead;
    no->block_perm = c->perm;
    no->lu = &c->bl;
    no->polish = 1; /* each point converged to rounding; the tangent reuses the polishing LU */
}

/* Step sizes, the first tangent (pointing from `from` to `to`) and the corrector's options;
 * m_first: the first point's largest multiplier. */
static gs_status cont_start(continuation *c, double m_first, char *err, size_t errlen)
{
    const hbm_options *o = &c->hp->cfg.hbm;
    const size_t n = c->a.n;
    c->dir = o->to > o->from ? 1.0 : -1.0;
    const double range = fabs(o->to - o->from);
    c->a.lambda_scale = range / 100.0;
    c->ds = (o->step > 0 ? o->step : range / 100.0) / c->a.lambda_scale;
    c->ds_init = c->ds, c->ds_min = c->ds / 1024.0, c->ds_max = c->ds * 2.0, c->ds_floor = c->ds / 64.0;
    c->m_prev = m_first;
    c->jumps = 0;
    memset(c->a.tau, 0, (n + 1) * sizeof *c->a.tau);
    c->a.tau[n] = c->dir;
    c->a.row[n] = c->dir;
    if (arc_tangent(&c->a, c->u, c->A, &c->bl, c->w, 0) != 0)
        return gs_fail(err, errlen, GS_ERR_SOLVER, "hbm: singular tangent at %s = %g", c->hp->param_key->name,
                       c->u[n]);
    cont_newton_options(c);
    return GS_OK;
}

/* Back to the last accepted point. */
static void cont_restore(continuation *c)
{
    memcpy(c->u, c->u0, (c->a.n + 1) * sizeof *c->u);
    arc_set_lambda(&c->a, c->u[c->a.n]);
}

/* Predictor: ds along the tangent from the last accepted point (a.zp, in z). */
static void arc_predict(continuation *c, arc_step *s)
{
    const size_t n = c->a.n;
    memcpy(c->u0, c->u, (n + 1) * sizeof *c->u);
    for (size_t j = 0; j <= n; j++) c->a.zp[j] = zscale(&c->a, j) * c->u0[j] + c->ds * c->a.tau[j];
    s->lam_pred = c->a.zp[n] * c->a.lambda_scale;
    s->past_end = (s->lam_pred - c->hp->cfg.hbm.to) * c->dir >= 0;
    s->ns = (newton_stats){.fnorm = NAN};
    s->fresh_lu = 0;
    c->a.param_fail = 0;
}

/* Newton at the fixed parameter `to` from u: the last point lies on `to` exactly. */
static gs_status solve_at_end(continuation *c, hbm_solve_info *info, char *msg, size_t msglen)
{
    const double to = c->hp->cfg.hbm.to;
    c->u[c->a.n] = to;
    return arc_set_lambda(&c->a, to) != 0 ? GS_ERR_INPUT : hbm_solve(c->hp, c->u, info, msg, msglen);
}

/* Corrector: Newton on the bordered system from the predictor; a predictor past `to` is cut
 * back to `to`, and a corrector that slides past `to` finishes there, both at fixed
 * parameter. */
static void arc_correct(continuation *c, arc_step *s, hbm_solve_info *info, char *msg, size_t msglen)
{
    const size_t n = c->a.n;
    const double to = c->hp->cfg.hbm.to;
    if (s->past_end) {
        const double shrink = (to - c->u0[n]) / (s->lam_pred - c->u0[n]);
        for (size_t j = 0; j < n; j++) c->u[j] = c->u0[j] + shrink * c->ds * c->a.tau[j] / zscale(&c->a, j);
        s->st = solve_at_end(c, info, msg, msglen);
        s->ns.iters = info->iters;
        s->ns.fnorm = info->residual;
        return;
    }
    for (size_t j = 0; j <= n; j++) c->u[j] = c->a.zp[j] / zscale(&c->a, j);
    const long f0 = c->bl.factorizations;
    s->st = newton_solve(n + 1, c->u, arc_res, arc_jac, &c->a, &c->no, &s->ns, msg, msglen);
    s->fresh_lu = s->st == GS_OK && c->bl.factorizations > f0;
    info->iters = s->ns.iters;
    info->residual = s->ns.fnorm;
    if (s->st == GS_OK && (c->u[n] - to) * c->dir > 0) {
        s->past_end = 1;
        s->st = solve_at_end(c, info, msg, msglen);
        s->ns.fnorm = info->residual;
    }
}

/* A converged point is accepted only near its predictor and without a jump in stability
 * that a smaller step could resolve (hbm.h); otherwise *refine is set, u goes back to the
 * last accepted point and the step is halved (not below ds_floor). */
static gs_status cont_refine(continuation *c, const arc_step *s, hbm_solve_info *info, int *refine, char *err,
                             size_t errlen)
{
    hbm_problem *hp = c->hp;
    const size_t n = c->a.n;
    *refine = 0;
    arc_set_lambda(&c->a, c->u[n]);
    gs_status st = hbm_floquet(hp, c->u, 0, info->mu_re, info->mu_im, &info->max_multiplier, err, errlen);
    if (st != GS_OK) return st;
    double off = 0;
    for (size_t j = 0; j <= n; j++)
        if (!is_axial(hp, j)) off += pow(zscale(&c->a, j) * c->u[j] - c->a.zp[j], 2);
    const int far = !s->past_end && sqrt(off) > 0.3 * c->ds;
    const int jump = fabs(info->max_multiplier - c->m_prev) > HBM_MAX_MULTIPLIER_STEP;
    if ((far || jump) && c->ds > c->ds_floor) {
        cont_restore(c);
        c->ds = fmax(0.5 * c->ds, c->ds_floor);
        *refine = 1;
    }
    return GS_OK;
}

/* The corrector failed: back to the last accepted point and halve the step; below ds_min
 * jump over the trouble instead, with steps of 1, 2 and 4 times the initial one (a grazing
 * contact makes the branch non-smooth: small steps stall at the corner, a step of the
 * initial size or more may land on the smooth part beyond it).  Returns 1 when the
 * continuation stops here, with err saying where and why (the curve so far stands). */
static int cont_step_failed(continuation *c, const arc_step *s, const char *msg, char *err, size_t errlen)
{
    cont_restore(c);
    if (c->jumps == 0) c->ds *= 0.5;
    const int may_jump = c->jumps < 3 && !c->a.param_fail;
    if (may_jump && (c->ds < c->ds_min || c->jumps > 0)) {
        c->ds = c->ds_init * (double)(1 << c->jumps);
        c->jumps++;
        return 0;
    }
    if (!(c->ds < c->ds_min || c->jumps > 0 || c->a.param_fail)) return 0;
    if (c->failed_param) *c->failed_param = s->lam_pred;
    if (c->failed_residual) *c->failed_residual = s->ns.fnorm;
    snprintf(err, errlen, "hbm: continuation stopped near %s = %g (residual %.3g): %s", c->hp->param_key->name,
             s->lam_pred, s->ns.fnorm,
             c->a.param_fail ? "the corrector diverged (an iterate asked for the parameter outside its range)" : msg);
    return 1;
}

/* Step adaptation on the corrector's effort and on the multipliers (stability_step), then
 * the tangent at the new point u. */
static gs_status cont_next_step(continuation *c, const arc_step *s, double m, char *err, size_t errlen)
{
    if (s->ns.iters <= 3) c->ds = fmin(c->ds * 1.5, c->ds_max);
    else if (s->ns.iters > 6) c->ds *= 0.7;
    c->ds = stability_step(&c->a, c->u0, c->u, c->m_prev, m, c->ds, c->ds_floor);
    c->m_prev = m;
    if (arc_tangent(&c->a, c->u, c->A, &c->bl, c->w, s->fresh_lu) != 0)
        return gs_fail(err, errlen, GS_ERR_SOLVER, "hbm: singular tangent at %s = %g", c->hp->param_key->name,
                       c->u[c->a.n]);
    return GS_OK;
}

/* The accepted point u goes to on_point, unless the branch turns back onto the part
 * already traced; *stop is set when the continuation ends here. */
static gs_status cont_accept(continuation *c, const arc_step *s, const hbm_solve_info *info, hbm_point_fn on_point,
                             void *ctx, long *n_points, int *stop, char *err, size_t errlen)
{
    hbm_problem *hp = c->hp;
    const size_t n = c->a.n;
    c->jumps = 0;
    *stop = 1;
    if (retraced(&c->a, &c->hist, c->u0, c->u)) {
        if (c->failed_param) *c->failed_param = c->u0[n];
        snprintf(err, errlen,
                 "hbm: continuation stopped near %s = %g: the branch turned back onto the part already traced "
                 "(a non-smooth corner where a contact grazes); a continuation started beyond it may go on",
                 hp->param_key->name, c->u0[n]);
        return GS_OK; /* the curve so far stands; the caller reports where it stopped */
    }
    if (trace_push(&c->a, &c->hist, c->u) != 0)
        return gs_fail(err, errlen, GS_ERR_NOMEM, "hbm: out of memory (continuation history)");
    (*n_points)++;
    if (on_point(ctx, hp, c->u[n], c->u, info) != 0 || s->past_end) return GS_OK;
    gs_status st = cont_next_step(c, s, info->max_multiplier, err, errlen);
    /* going on unless it left the range on the far side of `from` (the branch turned back
     * past it) */
    *stop = st != GS_OK || (c->u[n] - c->hp->cfg.hbm.from) * c->dir < 0;
    return st;
}

gs_status hbm_continue(hbm_problem *hp, hbm_point_fn on_point, void *ctx, long *n_points,
                       double *failed_param, double *failed_residual, char *err, size_t errlen)
{
    const hbm_options *o = &hp->cfg.hbm;
    *n_points = 0;
    if (failed_param) *failed_param = NAN;
    if (failed_residual) *failed_residual = NAN;
    const int have_range = isfinite(o->from) && isfinite(o->to); /* checked in hbm_create */
    gs_status st;
    if (have_range && (st = hbm_set_param(hp, o->from, err, errlen)) != GS_OK) return st;

    continuation c = {.failed_param = failed_param, .failed_residual = failed_residual};
    hbm_solve_info info = {.iters = 0, .residual = NAN};
    char msg[512];
    if ((st = cont_alloc(&c, hp, err, errlen)) != GS_OK ||
        (st = cont_first_point(&c, &info, msg, sizeof msg, err, errlen)) != GS_OK)
        goto done;
    (*n_points)++;
    if (on_point(ctx, hp, c.u[hp->n], c.u, &info) != 0 || !have_range) goto done;
    if ((st = cont_start(&c, info.max_multiplier, err, errlen)) != GS_OK) goto done;
    for (int stop = 0; !stop && *n_points < o->max_points;) {
        arc_step s;
        arc_predict(&c, &s);
        arc_correct(&c, &s, &info, msg, sizeof msg);
        int refine = 0;
        if (s.st == GS_OK && (st = cont_refine(&c, &s, &info, &refine, err, errlen)) != GS_OK) goto done;
        if (s.st != GS_OK) stop = cont_step_failed(&c, &s, msg, err, errlen);
        else if (!refine && (st = cont_accept(&c, &s, &info, on_point, ctx, n_points, &stop, err, errlen)) != GS_OK)
            goto done;
    }
    st = GS_OK;
done:
    cont_free(&c);
    return st;
}
