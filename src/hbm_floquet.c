/* hbm_floquet.c — stability of a harmonic-balance solution (include/hbm.h): the Floquet
 * multipliers of its monodromy matrix (fixed-step RK4 of the variational equation of
 * MODEL.md §6, steps ending on the orbit's coefficient jumps; eigenvalues by LAPACK dgeev),
 * the bifurcation between two neighbouring solutions, and its location by bisection.
 */
#include "hbm.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "hbm_impl.h"
#include "modes.h" /* dgeev_ */

/* ṡ-Jacobian A(t) (10×10 row-major) of MODEL.md §6 about the HB solution at t:
 * [0 I; −M⁻¹K(t) −M⁻¹C(t)] with K, C the local stiffness and damping of model_jacobian. */
static void state_jacobian(const hbm_problem *hp, const double *X, double t, double *A)
{
    enum { D = MODEL_DOF, S = MODEL_NSTATE };
    double s[MODEL_NSTATE], K[HBM_DOF_SQ], C[HBM_DOF_SQ];
    hbm_state(hp, X, t, s);
    model_jacobian(&hp->m, t, s, K, C);
    memset(A, 0, HBM_STATE_SQ * sizeof *A);
    for (int i = 0; i < D; i++) {
        A[i * S + D + i] = 1.0;
        for (int j = 0; j < D; j++) {
            A[(D + i) * S + j] = -K[i * D + j] / hp->mass[i];
            A[(D + i) * S + D + j] = -C[i * D + j] / hp->mass[i];
        }
    }
}

/* out = A P for A = [0 I; −M⁻¹K −M⁻¹C] (state_jacobian): the upper half is P's lower half
 * (the terms skipped are exact zeros, so the sums are the full product's) */
static void mat_apply(const double *A, const double *P, double *out)
{
    enum { S = MODEL_NSTATE };
    memcpy(out, P + HBM_STATE_LOWER, HBM_STATE_LOWER * sizeof *out);
    for (int i = MODEL_DOF; i < S; i++)
        for (int j = 0; j < S; j++) {
            double v = 0;
            for (int k = 0; k < S; k++) v += A[i * S + k] * P[k * S + j];
            out[i * S + j] = v;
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
    double k1[HBM_STATE_SQ], k2[HBM_STATE_SQ], k3[HBM_STATE_SQ], k4[HBM_STATE_SQ], tmp[HBM_STATE_SQ], A[HBM_STATE_SQ];
    const double eps = 1e-9 * (hi - lo);
    const double t0 = fmax(t, lo + eps), t1 = fmin(t + 0.5 * h, hi - eps), t2 = fmin(t + h, hi - eps);
    state_jacobian(hp, X, t0, A);
    mat_apply(A, P, k1);
    for (int i = 0; i < HBM_STATE_SQ; i++) tmp[i] = P[i] + 0.5 * h * k1[i];
    state_jacobian(hp, X, t1, A);
    mat_apply(A, tmp, k2);
    for (int i = 0; i < HBM_STATE_SQ; i++) tmp[i] = P[i] + 0.5 * h * k2[i];
    mat_apply(A, tmp, k3);
    for (int i = 0; i < HBM_STATE_SQ; i++) tmp[i] = P[i] + h * k3[i];
    state_jacobian(hp, X, t2, A);
    mat_apply(A, tmp, k4);
    for (int i = 0; i < HBM_STATE_SQ; i++) P[i] += h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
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
    enum { S = MODEL_NSTATE };
    double pmax = 0, dmax = 0;
    for (int i = 0; i < HBM_STATE_SQ; i++) pmax = fmax(pmax, fabs(P[i]));
    for (int i = 0; i < S; i++)
        dmax = fmax(dmax, fabs(P[i * S + Q_ZP] + P[i * S + Q_ZG] - (i == Q_ZP || i == Q_ZG ? 1.0 : 0.0)));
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
    memset(P, 0, HBM_STATE_SQ * sizeof *P);
    for (int i = 0; i < MODEL_NSTATE; i++) P[i * (MODEL_NSTATE + 1)] = 1.0;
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
    enum { S = MODEL_NSTATE, LWORK = 4 * HBM_STATE_SQ };
    const int neutral = neutral_axial_shift(P);
    int idx[S], nk = 0;
    for (int i = 0; i < S; i++)
        if (!neutral || i != Q_ZG) idx[nk++] = i;
    /* LAPACK is column-major */
    double a[HBM_STATE_SQ], work[LWORK], dummy[1];
    for (int i = 0; i < nk; i++)
        for (int j = 0; j < nk; j++)
            a[j * nk + i] = P[idx[i] * S + idx[j]] - (neutral && idx[i] == Q_ZP ? P[Q_ZG * S + idx[j]] : 0.0);
    const int one = 1, lwork = LWORK;
    int info = 0;
    dgeev_("N", "N", &nk, a, &nk, mu_re, mu_im, dummy, &one, dummy, &one, work, &lwork, &info);
    if (info != 0)
        return gs_fail(err, errlen, GS_ERR_INTERNAL, "hbm: dgeev of the monodromy matrix failed (info %d)", info);
    if (neutral) mu_re[S - 1] = 1.0, mu_im[S - 1] = 0.0;
    double m = 0;
    for (int i = 0; i < nk; i++) m = fmax(m, hypot(mu_re[i], mu_im[i]));
    *max_abs = m;
    return GS_OK;
}

gs_status hbm_floquet(const hbm_problem *hp, const double *X, int steps, double *mu_re, double *mu_im,
                      double *max_abs, char *err, size_t errlen)
{
    if (steps < 1) steps = 200 * hp->mesh_harmonic;
    double *bp = NULL, P[HBM_STATE_SQ];
    size_t nb = 0;
    if (coefficient_jumps(hp, X, steps, &bp, &nb) != 0)
        return gs_fail(err, errlen, GS_ERR_NOMEM, "hbm: out of memory");
    monodromy(hp, X, bp, nb, hp->T / steps, P);
    free(bp);
    return multipliers(P, mu_re, mu_im, max_abs, err, errlen);
}

const char *hbm_classify(const double *mr0, const double *mi0, const double *mr1, const double *mi1)
{
    enum { L = MODEL_NSTATE - 1 }; /* the neutral axial shift's entry (hbm_floquet) */
    double m0 = 0, m1 = 0;
    int k0 = 0, k1 = 0;
    for (int i = 0; i < MODEL_NSTATE; i++) {
        /* the neutral axial shift judges nothing */
        const double a = i == L && mr0[L] == 1.0 && mi0[L] == 0.0 ? 0.0 : hypot(mr0[i], mi0[i]);
        const double b = i == L && mr1[L] == 1.0 && mi1[L] == 0.0 ? 0.0 : hypot(mr1[i], mi1[i]);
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
    double mr[MODEL_NSTATE], mi[MODEL_NSTATE], m;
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
