/* hbm.h — harmonic balance for the periodic steady states of MODEL.md §6.
 *
 * Unknowns: the Fourier coefficients of the 5 coordinates q = (y_p, z_p, y_g, z_g, x) of
 * MODEL.md §1 over the base frequency ω (ω_m / subharmonic, or Ω with base = shaft):
 *     q_i(t) = a_i0 + Σ_{k=1..H} [a_ik cos kωt + b_ik sin kωt]
 * stored per coordinate, X[i·(2H+1) + c] with c = 0 → a_i0, c = 2k−1 → a_ik, c = 2k → b_ik
 * (SI: metres).
 *
 * Residual by alternating frequency–time (AFT): X → q, q̇, q̈ at N equally spaced times of
 * one period (FFTW c2r) → the time residual r(t) = M q̈ − M·a(t, q, q̇), where a is the
 * acceleration half of model_rhs (the very function the integrator calls: no second copy
 * of the physics) → its Galerkin projection on the same harmonics (FFTW r2c):
 *     R_i0 = ⟨r_i⟩,  R_ik = (2/T)∫ r_i cos kωt,  R_ik' = (2/T)∫ r_i sin kωt   (newtons).
 * The analytic Jacobian ∂R/∂X projects, sample by sample, the local stiffness and
 * damping of MODEL.md §5–6 — the dead zone's derivative is a step (1 outside the
 * clearance, 0 inside), the stiffness is k_m(t) — onto the basis; hbm_jacobian_fd is
 * its central-difference check.
 *
 * Newton: SUNDIALS KINSOL through newton.h (this module includes no SUNDIALS header).
 * The one-way coupling of MODEL.md §5 (the transverse residuals hold no axial
 * coefficient) makes the Jacobian block lower triangular once the transverse unknowns are
 * put first: the LU is done by blocks (newton_blocklu, checked at every factorisation).
 * Continuation: pseudo-arc-length in one [model] parameter (hbm_continue), so that folds
 * are passed; the arc length is measured in the transverse coefficients and the parameter
 * (the axial ones follow them), and the next tangent reuses the corrector's last
 * factorisation.  The step adapts to the Newton iteration count and to stability, so that
 * no change of stability is stepped over: each point's Floquet multipliers are computed,
 * a step toward max |μ| = 1 is held to a quarter of the distance a linear extrapolation
 * of max |μ| predicts, a point whose max |μ| differs from the last one's by more than 0.1
 * or that lies far from its predictor is refined, down to 1/64 of the first step.
 * Stability: Floquet multipliers of the monodromy matrix (hbm_floquet), bifurcations
 * between neighbouring points from them (hbm_classify), located by bisection (hbm_locate).
 *
 * Limits (tests/test_hbm.c meets them): with impacts a few harmonics may admit no
 * balanced solution; a cold Newton start can stall where
 * contact is just being lost (hbm_solve_cold then falls back to an e_r homotopy and to
 * the integrator); the continuation can stall at such a grazing corner (it then tries
 * larger steps, else stops and says where).
 *
 * Floating axial pair (MODEL.md §6): with b_b > 0 and neither axial bearing touching, the
 * common axial position is undetermined by the equations; the balance then replaces the
 * ring's mean axial row by the axial centre condition — mean of z_p + z_g zero, where a
 * start from rest leaves it, or the nearest contact-free position (hbm.c, axial_centre) —
 * and hbm_floquet sets the common shift's neutral multiplier apart.  A coordinate that no
 * spring holds at all (the teeth inside the backlash, a radial bearing inside its
 * clearance, over the whole period) makes the Jacobian singular: hbm_solve then says which.
 *
 * FFTW plans are made in hbm_create with FFTW_ESTIMATE; FFTW's planner is not
 * thread-safe unless spectrum_global_init() ran first.
 */
#ifndef GS_HBM_H
#define GS_HBM_H

#include <stddef.h>

#include "model.h"
#include "params.h"
#include "status.h"

typedef struct hbm_problem hbm_problem;

/* Observables of one solution (MODEL.md §8 over one period of the HB solution). */
enum { HBM_OBS = 6, HBM_MAX_REPORT_HARMONICS = 4 };  /* y_p z_p y_g z_g x δ_y */
typedef struct {
    double mean[HBM_OBS], p2p[HBM_OBS];        /* m */
    double delta_y_amp[HBM_MAX_REPORT_HARMONICS]; /* |δ_y| at harmonics 1..4 of the base, m (NaN above H) */
} hbm_observables;

typedef struct {
    long iters;         /* Newton iterations */
    double residual;    /* final max |R| / F_ref, F_ref = k̄_m · 1 μm */
    int singular;       /* Newton stopped on a singular Jacobian (the message says which coordinate is free) */
    /* hbm_continue's points: the Floquet multipliers (hbm_floquet) and their largest |μ| */
    double mu_re[MODEL_NSTATE], mu_im[MODEL_NSTATE], max_multiplier;
} hbm_solve_info;

/* Check cfg->hbm against cfg->model and build the problem (model, FFT plans, work
 * arrays).  Bad settings → GS_ERR_INPUT with "hbm.KEY: what is wrong":
 * harmonics < subharmonic (the mesh excitation would not be represented), samples
 * < 2H + 1, torque_fluct ≠ 0 without base = shaft, only one of from/to, from = to. */
gs_status hbm_create(hbm_problem **hp, const gs_config *cfg, char *err, size_t errlen);
void hbm_free(hbm_problem *hp);

size_t hbm_size(const hbm_problem *hp);          /* 5 (2H + 1) */
int hbm_harmonics(const hbm_problem *hp);
int hbm_samples(const hbm_problem *hp);
double hbm_base_omega(const hbm_problem *hp);    /* ω, rad/s */
const gear_model *hbm_model(const hbm_problem *hp);

/* The continuation parameter (cfg->hbm.param) in its user unit: set (re-derives the
 * model; GS_ERR_INPUT outside the key's range) and get. */
gs_status hbm_set_param(hbm_problem *hp, double value, char *err, size_t errlen);
double hbm_get_param(const hbm_problem *hp);

/* R(X) in newtons; J = ∂R/∂X column-major (J[j·n + i] = ∂R_i/∂X_j).  Return 0. */
int hbm_residual(hbm_problem *hp, const double *X, double *R);
int hbm_jacobian(hbm_problem *hp, const double *X, double *J);
int hbm_jacobian_fd(hbm_problem *hp, const double *X, double *J);

/* Newton from the guess in X (overwritten).  GS_ERR_SOLVER if it does not converge. */
gs_status hbm_solve(hbm_problem *hp, double *X, hbm_solve_info *info, char *err, size_t errlen);

/* A starting guess for hbm_solve: the linear (closed-clearance, mean-stiffness) solution,
 * shifted into drive-side tooth contact (x mean + h_y). */
gs_status hbm_guess(const hbm_problem *hp, double *X, char *err, size_t errlen);

/* A starting guess from the integrator: job_run of the balanced model (its [run] solver
 * keys; transient_periods, if 0, becomes 2000 mesh or 60 shaft periods) and the DFT of
 * exactly one base period of its samples.  Needed for a period-2 branch (subharmonic = 2),
 * which the linear guess — itself period 1 — does not lead to. */
gs_status hbm_seed_integrate(const hbm_problem *hp, double *X, char *err, size_t errlen);

/* The first point.  start = integrate: hbm_solve from hbm_seed_integrate.  start = auto:
 * from hbm_guess; if that fails, by a homotopy in the transmission error e_r (small e_r:
 * the teeth stay in contact) back up to its value; if that fails too, from the integrator. */
gs_status hbm_solve_cold(hbm_problem *hp, double *X, hbm_solve_info *info, char *err, size_t errlen);

/* The 10-state s = (q, q̇) of the HB solution at time t. */
void hbm_state(const hbm_problem *hp, const double *X, double t, double *s);
/* One base period of the HB solution at `rows` equally spaced times from t = 0, row-major
 * HBM_ORBIT_COLS columns: t, q (5), q̇ (5), q̈ (5), δ_y — SI. */
enum { HBM_ORBIT_COLS = 1 + 3 * MODEL_DOF + 1 };
void hbm_orbit(const hbm_problem *hp, const double *X, size_t rows, double *out);

/* Means, peak-to-peaks (extrema refined on the continuous series) and δ_y harmonics. */
void hbm_observe(const hbm_problem *hp, const double *X, hbm_observables *o);

/* Floquet multipliers of the HB solution X: the monodromy matrix of the linearised
 * equations (10 states, MODEL.md §6 with the dead zones' slopes and k_m(t)) over one base
 * period by fixed-step RK4 with `steps` steps (≤ 0: 200 per mesh period; the steps also
 * end on the orbit's contact switches and stiffness jumps, located first), then its
 * eigenvalues (LAPACK dgeev).  mu_re, mu_im: 10 entries; *max_abs = max |μ| (stable < 1).
 * When the axial pair floats along the orbit (MODEL.md §6) the common axial shift is
 * neutral: its multiplier is reported as exactly 1 + 0i in entry 9, the other nine are
 * those of the quotient, and entry 9 is left out of *max_abs and of hbm_classify. */
gs_status hbm_floquet(const hbm_problem *hp, const double *X, int steps, double *mu_re, double *mu_im,
                      double *max_abs, char *err, size_t errlen);

/* The bifurcation between two neighbouring solutions from their multipliers: "" when the
 * stability (max |μ| < 1) is the same, else by the multiplier outside the unit circle on
 * the unstable side: "fold" (real > 0, through +1), "pd" (real < 0, through −1), "ns"
 * (a complex pair). */
const char *hbm_classify(const double *mr0, const double *mi0, const double *mr1, const double *mi1);

/* Where the stability changes between two solutions (Xa at parameter la, Xb at lb, on a
 * stretch of curve where the parameter is monotone — not across a fold): `iters`
 * bisections in the parameter, each midpoint solved at fixed parameter and judged by its
 * Floquet multipliers.  *l_star: the midpoint of the final bracket.  The problem's
 * parameter is restored. */
gs_status hbm_locate(hbm_problem *hp, const double *Xa, double la, const double *Xb, double lb, int iters,
                     double *l_star, char *err, size_t errlen);

/* Pseudo-arc-length continuation of cfg->hbm.param from cfg->hbm.from to .to (a single
 * point at the [model] value when from/to are NaN).  Each converged point is handed to
 * on_point (return non-zero to stop) with its Floquet multipliers in info; the first
 * Newton failure, or a turn back onto the part already traced, ends the curve cleanly:
 * *failed_param and *failed_residual (may be NULL) say where, and the status is GS_OK
 * if at least one point was found.  lambda: parameter in user units. */
typedef int (*hbm_point_fn)(void *ctx, const hbm_problem *hp, double lambda, const double *X,
                            const hbm_solve_info *info);
gs_status hbm_continue(hbm_problem *hp, hbm_point_fn on_point, void *ctx, long *n_points,
                       double *failed_param, double *failed_residual, char *err, size_t errlen);

#endif
