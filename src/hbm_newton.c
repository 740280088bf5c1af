/* hbm_newton.c — Newton on the balance at fixed parameter and its first guesses
 * (include/hbm.h): hbm_solve (SUNDIALS KINSOL through newton.h, the LU by blocks of the
 * one-way coupling, MODEL.md §5), the linear guess moved into contact, the e_r homotopy and
 * the integrator's orbit (job_run) as a seed.
 */
#include "hbm.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hbm_impl.h"
#include "job.h"
#include "newton.h"

static int newton_res(void *ctx, const double *u, double *f) { return hbm_residual(ctx, u, f); }
static int newton_jac(void *ctx, const double *u, const double *f, double *J)
{
    (void)f;
    hbm_problem *hp = ctx;
    return hp->cfg.hbm.jacobian == HBM_JAC_FD ? hbm_jacobian_fd(hp, u, J) : hbm_jacobian(hp, u, J);
}

gs_status hbm_scales(const hbm_problem *hp, size_t n, double **us, double **fs)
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
size_t hbm_transverse_first(const hbm_problem *hp, int bordered, size_t *perm)
{
    const size_t n = (size_t)hp->n + (bordered ? 1 : 0);
    size_t k = 0;
    for (size_t j = 0; j < n; j++)
        if (!hbm_is_axial(hp, j)) perm[k++] = j;
    const size_t lead = k;
    for (size_t j = 0; j < n; j++)
        if (hbm_is_axial(hp, j)) perm[k++] = j;
    return lead;
}

/* Where a coordinate is held by no spring over the whole period of X — the teeth inside the
 * backlash, or a gear inside its radial bearing clearance — its mean is undetermined and the
 * balance has no unique solution, whichever way Newton then fails (a singular Jacobian, or
 * no convergence on a nearly singular one).  Returns 1 and says so in the user's terms
 * (which parameter) when that is the case, else 0. */
static int explain_floating(hbm_problem *hp, const double *X, char *err, size_t errlen)
{
    const size_t N = (size_t)hp->N;
    hbm_synthesize_all(hp, X);
    int mesh = 0, yp = 0, yg = 0;
    for (size_t j = 0; j < N; j++) {
        double s[MODEL_NSTATE], dy;
        hbm_sample_state(hp, j, s);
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
    if (hbm_scales(hp, n, &us, &fs) != GS_OK) return gs_fail(err, errlen, GS_ERR_NOMEM, "hbm: out of memory");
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
    o.block_lead = hbm_transverse_first(hp, 0, perm);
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
        if ((st = hbm_derive_model(hp, err, errlen)) != GS_OK) break;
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
    gs_status dst = hbm_derive_model(hp, err, errlen);
    return st != GS_OK ? st : dst;
}
