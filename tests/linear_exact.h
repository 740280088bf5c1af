/* linear_exact.h — the exact steady state of MODEL.md §9 (backlash_um = 0,
 * bearing_clearance_um = 0, mesh_k_var = 0), built here from MODEL.md §2–6 and NOT from
 * model.c, so that the tests compare the engine against an independent derivation.
 *
 * With f(u; 0) = u the equations of MODEL.md §6 are linear:
 *
 *     M q̈ + C q̇ + K q = f_0 + Im(F_m e^{iω_m t}) + Im(F_Ω e^{iΩ t}),
 *
 * and the steady state is q(t) = q_s + Im(Q_m e^{iω_m t}) + Im(Q_Ω e^{iΩ t}) with
 * K q_s = f_0 and Q = (K − ω² M + iω C)⁻¹ F (own complex Gaussian elimination).
 * A forcing a sin ωt + b cos ωt is written Im((a + i b) e^{iωt}).
 *
 * With axial_force = dynamic (MODEL.md §3) F_a = c_a F_y, c_a = cos α_t tan α_n sin δ / cos β:
 * the axial rows gain −/+ c_a times F_y's stiffness and damping terms, the e(t) terms of
 * c_a F_y join the mesh-frequency forcing, and the torque-driven F_a terms of the static and
 * shaft-frequency forcing drop out (the mean and the torque fluctuation then reach the axial
 * rows only through F_y).
 *
 * Header-only (static functions): each test program is one translation unit.
 */
#ifndef GS_LINEAR_EXACT_H
#define GS_LINEAR_EXACT_H

#include <complex.h>
#include <math.h>
#include <string.h>

#include "params.h"

/* each test uses only some of these helpers */
#define LX_FN static __attribute__((unused))

enum { LX_N = 5, LX_CH = 6 }; /* y_p z_p y_g z_g x, and δ_y as channel 5 */

typedef struct {
    /* MODEL.md §2, computed here */
    double alpha_t, beta, r_p, r_g, d_p, m_e, omega_m, Omega;
    /* the linear system, row-major 5×5 */
    double M[25], C[25], K[25];
    double f0[LX_N];
    double complex Fm[LX_N], FO[LX_N];
    /* solution */
    double qs[LX_N];
    double complex Qm[LX_N], QO[LX_N];
    /* per channel c(t) = s + Im(A e^{iω_m t}) + Im(B e^{iΩ t}) */
    double s[LX_CH];
    double complex A[LX_CH], B[LX_CH];
} lx_system;

/* Solve the n×n complex system a x = b in place (partial pivoting); 0 on success. */
LX_FN int lx_csolve(int n, double complex *a, double complex *b)
{
    for (int k = 0; k < n; k++) {
        int p = k;
        for (int i = k + 1; i < n; i++)
            if (cabs(a[i * n + k]) > cabs(a[p * n + k])) p = i;
        if (cabs(a[p * n + k]) == 0.0) return -1;
        if (p != k) {
            for (int j = 0; j < n; j++) {
                double complex t = a[k * n + j];
                a[k * n + j] = a[p * n + j];
                a[p * n + j] = t;
            }
            double complex t = b[k];
            b[k] = b[p];
            b[p] = t;
        }
        for (int i = k + 1; i < n; i++) {
            double complex f = a[i * n + k] / a[k * n + k];
            for (int j = k; j < n; j++) a[i * n + j] -= f * a[k * n + j];
            b[i] -= f * b[k];
        }
    }
    for (int i = n - 1; i >= 0; i--) {
        double complex s = b[i];
        for (int j = i + 1; j < n; j++) s -= a[i * n + j] * b[j];
        b[i] = s / a[i * n + i];
    }
    return 0;
}

/* Q = (K − ω² M + iω C)⁻¹ F */
LX_FN int lx_response(const lx_system *L, double w, const double complex *F, double complex *Q)
{
    double complex a[25];
    for (int i = 0; i < 25; i++) a[i] = L->K[i] - w * w * L->M[i] + I * w * L->C[i];
    memcpy(Q, F, LX_N * sizeof *Q);
    return lx_csolve(LX_N, a, Q);
}

/* Build and solve the system of MODEL.md §9 for the parameters p (SI). 0 on success. */
LX_FN int lx_build(lx_system *L, const gear_params *p)
{
    memset(L, 0, sizeof *L);
    /* MODEL.md §2 */
    L->alpha_t = atan(tan(p->pressure_angle) / cos(p->cone_angle));
    L->beta = atan(tan(p->pressure_angle) * sin(p->cone_angle));
    const double R_p = p->module * p->teeth_pinion / 2.0, R_g = p->module * p->teeth_gear / 2.0;
    L->d_p = 2.0 * R_p;
    L->r_p = R_p * cos(L->alpha_t);
    L->r_g = R_g * cos(L->alpha_t);
    L->m_e = 1.0 / (L->r_p * L->r_p / p->inertia_pinion + L->r_g * L->r_g / p->inertia_gear);
    L->Omega = p->speed;
    L->omega_m = p->teeth_pinion * p->speed;

    const double cb = cos(L->beta), sb = sin(L->beta), tb = tan(L->beta);
    const double kc = p->mesh_k * cb, ks = p->mesh_k * sb; /* MODEL.md §5, k_m = k̄_m */
    const double cc = p->mesh_c * cb, cs = p->mesh_c * sb;
    const double ky = p->bearing_k_radial, kz = p->bearing_k_axial;
    const double cy = p->bearing_c_radial, cz = p->bearing_c_axial;
    const double ey = p->te * cb, ez = p->te * sb;        /* MODEL.md §3 */
    const double w = L->omega_m;
    /* MODEL.md §3: F_a = (2 T_p / d_p) tan α_n sin δ / cos β, T_p = T_at (1 + τ sin Ωt) */
    const double Fa0 = 2.0 * p->torque / L->d_p * tan(p->pressure_angle) * sin(p->cone_angle) / cb;
    const double F0 = p->torque / L->r_p;
    const double xfl = L->m_e * (L->r_p / p->inertia_pinion) * p->torque * p->torque_fluct;

    /* Rows written out from MODEL.md §5–6 with δ_y = y_p − y_g + x − e_y sin ω_m t and
     * δ_z = z_p − z_g − tan β (y_p − y_g + x) − e_z sin ω_m t, e_z = e_r sin β:
     *   F_y = kc (y_p − y_g + x) + cc (ẏ_p − ẏ_g + ẋ) − kc e_y sin − cc e_y ω cos
     *   F_z = ks (z_p − z_g − tb (y_p − y_g + x)) + cs (…)˙ − ks e_z sin − cs e_z ω cos */
    const double Krows[25] = {
        ky + kc,  0,       -kc,      0,       kc,       /* m_p ÿ_p + c_y ẏ_p + k_y y_p + F_y = 0 */
        -ks * tb, kz + ks, ks * tb,  -ks,     -ks * tb, /* m_p z̈_p + … + k_z z_p + F_z = F_a */
        -kc,      0,       ky + kc,  0,       -kc,      /* m_g ÿ_g + … + k_y y_g − F_y = 0 */
        ks * tb,  -ks,     -ks * tb, kz + ks, ks * tb,  /* m_g z̈_g + … + k_z z_g − F_z = −F_a */
        kc,       0,       -kc,      0,       kc,       /* m_e ẍ + F_y = T_at/r_p + … */
    };
    const double Crows[25] = {
        cy + cc,  0,       -cc,      0,       cc,
        -cs * tb, cz + cs, cs * tb,  -cs,     -cs * tb,
        -cc,      0,       cy + cc,  0,       -cc,
        cs * tb,  -cs,     -cs * tb, cz + cs, cs * tb,
        cc,       0,       -cc,      0,       cc,
    };
    memcpy(L->K, Krows, sizeof Krows);
    memcpy(L->C, Crows, sizeof Crows);
    /* axial_force = dynamic: F_a = c_a F_y moved to the left of the z_p (−) and z_g (+) rows,
     * c_a F_y = c_a [kc (y_p − y_g + x) + cc (ẏ_p − ẏ_g + ẋ) − kc e_y sin − cc e_y ω cos] */
    const int dynamic = p->axial_force == AXIAL_FORCE_DYNAMIC;
    const double c_a = cos(L->alpha_t) * tan(p->pressure_angle) * sin(p->cone_angle) / cb;
    if (dynamic) {
        const double g[LX_N] = {1, 0, -1, 0, 1}; /* ∂δ_y/∂q */
        for (int j = 0; j < LX_N; j++) {
            L->K[1 * LX_N + j] -= c_a * kc * g[j];
            L->K[3 * LX_N + j] += c_a * kc * g[j];
            L->C[1 * LX_N + j] -= c_a * cc * g[j];
            L->C[3 * LX_N + j] += c_a * cc * g[j];
        }
    }
    /* the F_a of the input torque: static only */
    const double Fa_torque = dynamic ? 0.0 : Fa0;
    L->M[0 * 6] = p->mass_pinion;
    L->M[1 * 6] = p->mass_pinion;
    L->M[2 * 6] = p->mass_gear;
    L->M[3 * 6] = p->mass_gear;
    L->M[4 * 6] = L->m_e;

    /* static forcing: T_at/r_p on x, +F_a0 on z_p, −F_a0 on z_g (static F_a) */
    const double f0[LX_N] = {0, Fa_torque, 0, -Fa_torque, F0};
    memcpy(L->f0, f0, sizeof f0);
    /* mesh-frequency forcing: the e(t) terms moved to the right side (sin → real, cos → imag) */
    const double complex gy = ey * (kc + I * w * cc); /* from −F_y's e terms */
    const double complex gz = ez * (ks + I * w * cs); /* from −F_z's e terms */
    /* dynamic F_a: the e terms of +c_a F_y on the z_p row's right side, i.e. −c_a gy */
    const double complex ga = dynamic ? c_a * gy : 0.0;
    const double complex Fm[LX_N] = {gy, gz - ga, -gy, -gz + ga, gy};
    memcpy(L->Fm, Fm, sizeof Fm);
    /* shaft-frequency forcing: torque fluctuation on x and (static F_a) on z_p, z_g */
    const double complex FO[LX_N] = {0, Fa_torque * p->torque_fluct, 0, -Fa_torque * p->torque_fluct, xfl};
    memcpy(L->FO, FO, sizeof FO);

    /* K q_s = f_0 (ω = 0 of the same solver) */
    double complex f0c[LX_N], qs[LX_N];
    for (int i = 0; i < LX_N; i++) f0c[i] = f0[i];
    if (lx_response(L, 0.0, f0c, qs)) return -1;
    if (lx_response(L, L->omega_m, L->Fm, L->Qm)) return -1;
    if (lx_response(L, L->Omega, L->FO, L->QO)) return -1;
    for (int i = 0; i < LX_N; i++) {
        L->qs[i] = creal(qs[i]);
        L->s[i] = L->qs[i];
        L->A[i] = L->Qm[i];
        L->B[i] = L->QO[i];
    }
    /* δ_y = y_p − y_g + x − e_y sin ω_m t */
    L->s[5] = L->qs[0] - L->qs[2] + L->qs[4];
    L->A[5] = L->Qm[0] - L->Qm[2] + L->Qm[4] - ey;
    L->B[5] = L->QO[0] - L->QO[2] + L->QO[4];
    return 0;
}

/* Channel c (0–5) and its first two derivatives at t. */
LX_FN double lx_value(const lx_system *L, int c, double t)
{
    return L->s[c] + cimag(L->A[c] * cexp(I * L->omega_m * t)) + cimag(L->B[c] * cexp(I * L->Omega * t));
}

LX_FN double lx_rate(const lx_system *L, int c, double t)
{
    return cimag(I * L->omega_m * L->A[c] * cexp(I * L->omega_m * t)) +
           cimag(I * L->Omega * L->B[c] * cexp(I * L->Omega * t));
}

LX_FN double lx_accel(const lx_system *L, int c, double t)
{
    const double w = L->omega_m, W = L->Omega;
    return -cimag(w * w * L->A[c] * cexp(I * w * t)) - cimag(W * W * L->B[c] * cexp(I * W * t));
}

/* The exact state s(t) (10 entries: q, q̇) of the steady state. */
LX_FN void lx_state(const lx_system *L, double t, double *s)
{
    for (int i = 0; i < LX_N; i++) {
        s[i] = lx_value(L, i, t);
        s[LX_N + i] = lx_rate(L, i, t);
    }
}

/* The homogeneous part, for transients: s(t) = s_p(t) + e^{A t} (s(0) − s_p(0)) with
 * A = [0 I; −M⁻¹K −M⁻¹C] and s_p the periodic solution above.  e^{At} by scaling and
 * squaring of a Taylor series, on velocities scaled by w0 to balance the blocks. */
LX_FN void lx_expm_apply(const lx_system *L, double t, const double *x0, double *x)
{
    enum { N = 2 * LX_N };
    const double w0 = L->omega_m;
    double A[N * N] = {0};
    for (int i = 0; i < LX_N; i++) {
        A[i * N + LX_N + i] = w0; /* q̇ = w0 ṽ */
        for (int j = 0; j < LX_N; j++) {
            A[(LX_N + i) * N + j] = -L->K[i * LX_N + j] / L->M[i * 6] / w0;
            A[(LX_N + i) * N + LX_N + j] = -L->C[i * LX_N + j] / L->M[i * 6];
        }
    }
    double norm = 0;
    for (int i = 0; i < N; i++) {
        double r = 0;
        for (int j = 0; j < N; j++) r += fabs(A[i * N + j]) * t;
        norm = fmax(norm, r);
    }
    int sq = 0;
    while (norm / ldexp(1.0, sq) > 0.25) sq++;
    const double sc = t / ldexp(1.0, sq);
    /* E = Σ (A sc)^k / k!, k ≤ 20 */
    double E[N * N] = {0}, T[N * N] = {0}, U[N * N];
    for (int i = 0; i < N; i++) E[i * N + i] = T[i * N + i] = 1.0;
    for (int k = 1; k <= 20; k++) {
        for (int i = 0; i < N; i++)
            for (int j = 0; j < N; j++) {
                double a = 0;
                for (int l = 0; l < N; l++) a += T[i * N + l] * A[l * N + j] * sc;
                U[i * N + j] = a / k;
            }
        memcpy(T, U, sizeof T);
        for (int i = 0; i < N * N; i++) E[i] += T[i];
    }
    for (int s = 0; s < sq; s++) {
        for (int i = 0; i < N; i++)
            for (int j = 0; j < N; j++) {
                double a = 0;
                for (int l = 0; l < N; l++) a += E[i * N + l] * E[l * N + j];
                U[i * N + j] = a;
            }
        memcpy(E, U, sizeof E);
    }
    double y0[N];
    for (int i = 0; i < N; i++) y0[i] = i < LX_N ? x0[i] : x0[i] / w0;
    for (int i = 0; i < N; i++) {
        double a = 0;
        for (int j = 0; j < N; j++) a += E[i * N + j] * y0[j];
        x[i] = i < LX_N ? a : a * w0;
    }
}

/* The exact solution at t from the state s0 at t = 0 (transient included). */
LX_FN void lx_solution(const lx_system *L, const double *s0, double t, double *s)
{
    double p0[2 * LX_N], d0[2 * LX_N], h[2 * LX_N];
    lx_state(L, 0.0, p0);
    for (int i = 0; i < 2 * LX_N; i++) d0[i] = s0[i] - p0[i];
    lx_expm_apply(L, t, d0, h);
    lx_state(L, t, s);
    for (int i = 0; i < 2 * LX_N; i++) s[i] += h[i];
}

typedef struct { double mean, min, max, p2p, rms, rate_rms; } lx_stat;

/* Exact statistics of channel c over any whole number of periods `period` (the common
 * period of the excitations present: the window must hold whole periods of both lines).
 * Mean and RMS in closed form (cross terms of distinct lines average to zero); extrema by
 * a dense scan over one period and Newton's method on the derivative. */
LX_FN void lx_stats(const lx_system *L, int c, double period, lx_stat *st)
{
    const double a = cabs(L->A[c]), b = cabs(L->B[c]);
    st->mean = L->s[c];
    st->rms = sqrt(L->s[c] * L->s[c] + 0.5 * a * a + 0.5 * b * b);
    st->rate_rms = sqrt(0.5 * pow(L->omega_m * a, 2) + 0.5 * pow(L->Omega * b, 2));
    const double Tm = 2.0 * M_PI / L->omega_m;
    const int n = (int)ceil(period / Tm * 200.0);
    const double dt = period / n;
    double lo = INFINITY, hi = -INFINITY;
    double prev = lx_value(L, c, -dt), cur = lx_value(L, c, 0.0);
    for (int k = 0; k < n; k++) {
        const double next = lx_value(L, c, (k + 1) * dt);
        lo = fmin(lo, cur);
        hi = fmax(hi, cur);
        /* a local extremum of the samples: refine the root of the derivative */
        if ((cur >= prev && cur >= next) || (cur <= prev && cur <= next)) {
            double t = k * dt;
            for (int it = 0; it < 30; it++) {
                const double d2 = lx_accel(L, c, t);
                if (d2 == 0.0) break;
                const double step = lx_rate(L, c, t) / d2;
                t -= step;
                if (fabs(step) < 1e-16 * period) break;
            }
            if (fabs(t - k * dt) < 2.0 * dt) {
                const double v = lx_value(L, c, t);
                lo = fmin(lo, v);
                hi = fmax(hi, v);
            }
        }
        prev = cur;
        cur = next;
    }
    st->min = lo;
    st->max = hi;
    st->p2p = hi - lo;
}

#endif
