/* hbm.c — harmonic balance with alternating frequency–time residual (include/hbm.h): the
 * problem's set-up, the AFT, the residual and its Jacobian, and the solution's series.
 *
 * Equations: the periodic steady state of MODEL.md §6, M q̈ = M·a(t, q, q̇) with a the
 * acceleration half of model_rhs (MODEL.md §3–6: dead zones §4, mesh forces §5,
 * time-varying stiffness §3), balanced on H harmonics of the base ω.
 * Method: AFT with FFTW (c2r synthesis, r2c Galerkin projection on N samples) and the
 * analytic Jacobian; Newton (hbm_newton.c), Floquet multipliers (hbm_floquet.c) and the
 * continuation (hbm_continue.c) build on them (hbm_impl.h).
 * Units: SI throughout; the Newton and continuation norms measure displacements in μm
 * and forces in F_ref = k̄_m · 1 μm.
 */
#include "hbm.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hbm_impl.h"

/* ---------------------------------------------------------------- set-up */

gs_status hbm_derive_model(hbm_problem *hp, char *err, size_t errlen)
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
    hp->Kloc = malloc(2 * HBM_DOF_SQ * Nn * sizeof *hp->Kloc);
    hp->cosT = malloc(2 * Nn * H1 * sizeof *hp->cosT);
    hp->Rp = malloc(2 * (size_t)hp->n * sizeof *hp->Rp);
    if (!hp->tbuf || !hp->fbuf || !hp->q || !hp->Kloc || !hp->cosT || !hp->Rp)
        return gs_fail(err, errlen, GS_ERR_NOMEM, "hbm: out of memory (H = %d, N = %d)", hp->H, N);
    hp->qd = hp->q + MODEL_DOF * Nn;
    hp->qdd = hp->qd + MODEL_DOF * Nn;
    hp->r = hp->qdd + MODEL_DOF * Nn;
    hp->Cloc = hp->Kloc + HBM_DOF_SQ * Nn;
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
    st = hbm_derive_model(hp, err, errlen);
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
    return hbm_derive_model(hp, err, errlen);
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

void hbm_synthesize_all(hbm_problem *hp, const double *X)
{
    const size_t N = (size_t)hp->N;
    for (int i = 0; i < MODEL_DOF; i++) {
        const double *c = X + (size_t)i * (size_t)hp->nc;
        synthesize(hp, c, 0, hp->q + i * N);
        synthesize(hp, c, 1, hp->qd + i * N);
        synthesize(hp, c, 2, hp->qdd + i * N);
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

/* From the samples hp->q of X (hbm_synthesize_all done). */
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
    hbm_synthesize_all(hp, X);
    for (size_t j = 0; j < N; j++) {
        const double t = hp->T * (double)j / (double)N;
        double s[MODEL_NSTATE], ds[MODEL_NSTATE];
        hbm_sample_state(hp, j, s);
        /* the integrator's own right-hand side; r = M q̈ − M a (MODEL.md §6 moved left) */
        model_rhs(&hp->m, t, s, ds);
        for (int i = 0; i < MODEL_DOF; i++) hp->r[i * N + j] = hp->mass[i] * (hp->qdd[i * N + j] - ds[MODEL_DOF + i]);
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
    hbm_synthesize_all(hp, X);
    for (size_t j = 0; j < N; j++) {
        double s[MODEL_NSTATE];
        hbm_sample_state(hp, j, s);
        model_jacobian(&hp->m, hp->T * (double)j / (double)N, s, hp->Kloc + HBM_DOF_SQ * j, hp->Cloc + HBM_DOF_SQ * j);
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
            const size_t e = (size_t)id * MODEL_DOF + (size_t)jd;
            int anyK = 0, anyC = 0;
            for (size_t t = 0; t < N; t++) {
                anyK |= hp->Kloc[HBM_DOF_SQ * t + e] != 0;
                anyC |= hp->Cloc[HBM_DOF_SQ * t + e] != 0;
            }
            if (!anyK && !anyC && id != jd) continue;
            if (anyK) {
                for (size_t t = 0; t < N; t++) y[t] = hp->Kloc[HBM_DOF_SQ * t + e];
                cos_sin_sums(hp, y, Kc, Ks);
                extend_sums(Kc, Ks, H, Kcx, Ksx);
            }
            if (anyC) {
                for (size_t t = 0; t < N; t++) y[t] = hp->Cloc[HBM_DOF_SQ * t + e];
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
            series_eval(hp, X + (size_t)i * (size_t)hp->nc, t, &s[i], &s[MODEL_DOF + i], NULL);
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
        s[MODEL_DOF + i] = df;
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
        for (int i = 0; i < MODEL_DOF; i++) s[i] = o[1 + i], s[MODEL_DOF + i] = o[1 + MODEL_DOF + i];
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
    enum { DY = MODEL_DOF }; /* the observable after the five coordinates: δ_y */
    double c[HBM_OBS][nc > 0 ? nc : 1];
    for (int i = 0; i < MODEL_DOF; i++) memcpy(c[i], X + i * nc, nc * sizeof(double));
    /* δ_y = y_p − y_g + x − e_y sin ω_m t (MODEL.md §5), ω_m = mesh_harmonic · ω */
    for (size_t j = 0; j < nc; j++) c[DY][j] = X[Q_YP * nc + j] - X[Q_YG * nc + j] + X[Q_X * nc + j];
    c[DY][2 * (size_t)hp->mesh_harmonic] -= hp->m.e_y;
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
        o->delta_y_amp[k - 1] = k <= hp->H ? hypot(c[DY][2 * k - 1], c[DY][2 * k]) : NAN;
}
