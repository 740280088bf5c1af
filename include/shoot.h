/* shoot.h — periodic orbits of the gear model by shooting (MODEL.md §12).
 *
 * Period map.  T = p·T_c (p the orbit's period in common periods; T_c the mesh period at
 * τ = 0, else the shaft period — fixed per problem, see shoot_create).  The period is cut
 * into m segments t_j = j T / m; the unknowns are the segment starts S = (s⁽⁰⁾ … s⁽ᵐ⁻¹⁾),
 * s⁽⁰⁾ the state at phase 0 (t = 0), and the equations
 *     R_j = φ(t_{j+1}; t_j, s⁽ʲ⁾) − s⁽ʲ⁺¹⁾ = 0   (indices mod m).
 * m = 1 is single shooting; more segments bound each block's condition by e^{λ₁ T/m}
 * instead of e^{λ₁ T}, which is what makes unstable orbits inside chaotic ranges solvable.
 *
 * Monodromy.  Each segment's ∂φ/∂s = Φ_j comes from lyapunov.h's tangent integration with
 * ten columns (lyap_gear_flow_run): the clearance switches are located and J is held on
 * each piece; the forces are continuous, so Φ needs no jump (MODEL.md §11).  The Floquet
 * multipliers are the eigenvalues of Φ_{m−1} ⋯ Φ_0 (LAPACK dgeev).
 *
 * Newton.  The block-cyclic system (Φ_j blocks on the diagonal, −I beside them, the last
 * row's −I in the first column) is solved densely with LAPACK (dgesv), in scaled units:
 * each state divided by its linear response size (tolerance.h), the parameter by a
 * reference (shoot_set_lambda_ref).  Converged when every scaled residual is ≤ tol.
 *
 * The floating axial pair (MODEL.md §6, §12).  With b_b > 0 and neither axial bearing
 * touching over the orbit, the common axial shift e = (z_p, z_g) = (1, 1) is neutral:
 * Φ_j e = e, and Φ − I is singular.  The invariant I(s) = m_p ż_p + m_g ż_g + c_z (z_p + z_g)
 * is then conserved by the flow, and ∇I is the left null vector.  The system is bordered:
 * one more unknown ν with the column (∇I, …, ∇I) and one more equation, the axial-centre
 * condition I(s⁽⁰⁾) = I of the starting guess — the orbit an integration from the guess
 * settles to (for c_z = 0: z_p + z_g of the guess).  The neutral multiplier is set apart
 * as harmonic balance does: the other nine are the eigenvalues of the monodromy on the
 * quotient by e, entry 9 is exactly 1 + 0i, and it is left out of max |μ|.  Floating is
 * decided on every evaluation from Φ_j e = e.
 *
 * One problem per thread: it owns its integrators (a SUNContext each).
 */
#ifndef GS_SHOOT_H
#define GS_SHOOT_H

#include <stddef.h>

#include "model.h"
#include "observe.h"
#include "params.h"
#include "status.h"

enum { SHOOT_N = MODEL_NSTATE, SHOOT_ZONES = MODEL_BRANCHES };

typedef struct {
    int period;           /* p ≥ 1, in common periods */
    int segments;         /* m per period; 0: auto (one per ≤ 5 mesh periods, at least one per common period) */
    double rtol;          /* the flows' and the measurement's relative tolerance */
    double tol;           /* Newton: every scaled residual ≤ tol */
    int max_iters;        /* Newton iterations at most */
} shoot_options;

typedef struct shoot_problem shoot_problem;

/* The problem of cfg (its [model]; of [run]: atol_um, erk_table, max_steps, switch_roots)
 * with opt.  param: the key a continuation varies (NULL: none); the common period's base
 * (mesh or shaft) is fixed here: shaft when τ ≠ 0 or param is torque_fluct.  GS_ERR_INPUT
 * for a bad option (p ≤ 0, …). */
gs_status shoot_create(shoot_problem **sp, const gs_config *cfg, const config_key *param, const shoot_options *opt,
                       char *err, size_t errlen);
void shoot_free(shoot_problem *sp);

int shoot_segments(const shoot_problem *sp);
int shoot_period_count(const shoot_problem *sp);   /* p */
int shoot_shaft_base(const shoot_problem *sp);     /* T_c is the shaft period */
size_t shoot_unknowns(const shoot_problem *sp);    /* 10 m */
double shoot_period(const shoot_problem *sp);      /* T = p T_c at the current parameter, s */
double shoot_common_period(const shoot_problem *sp);
const gs_config *shoot_config(const shoot_problem *sp);
const gear_model *shoot_model(const shoot_problem *sp);
/* The state scales of the Newton system (tolerance.h at the model shoot_create saw). */
const double *shoot_scales(const shoot_problem *sp);

/* The arclength's inner product of two scaled vectors (10 m + 1): the axial states weigh
 * SHOOT_AXIAL_ARC_WEIGHT (they follow the transverse ones, MODEL.md §5), the rest 1. */
#define SHOOT_AXIAL_ARC_WEIGHT 1e-3
double shoot_arc_dot(const shoot_problem *sp, const double *a, const double *b);

/* The continuation parameter in its user unit (GS_ERR_INPUT outside the key's range). */
gs_status shoot_set_param(shoot_problem *sp, double value, char *err, size_t errlen);
double shoot_get_param(const shoot_problem *sp);
/* The parameter's unit in the scaled system (default 1). */
void shoot_set_lambda_ref(shoot_problem *sp, double ref);

/* The segment starts of the solution through s0 (at phase 0): one period integrated. */
gs_status shoot_spread(shoot_problem *sp, const double *s0, double *S, char *err, size_t errlen);

/* What a Newton solve found. */
typedef struct {
    int iters;                /* linear solves */
    int evaluations;          /* period maps with their monodromy */
    double residual;          /* max scaled |R| at the answer */
    int floating;             /* the neutral axial direction was bordered */
    double mu_re[SHOOT_N], mu_im[SHOOT_N]; /* Floquet multipliers, |μ| descending; floating: entry 9 is 1 */
    double max_multiplier;    /* largest |μ| without the neutral one */
    long steps;               /* integration steps of all flows */
} shoot_info;

/* Newton at the current parameter from the guess S (10 m values, overwritten with the
 * orbit).  GS_ERR_SOLVER when it does not converge within max_iters (S: the last iterate). */
gs_status shoot_solve(shoot_problem *sp, double *S, shoot_info *info, char *err, size_t errlen);

/* Pseudo-arclength corrector: from the predictor (S, *lambda), Newton on the orbit
 * equations and tan · (u − u_pred) = 0, u = (S / scale, λ / λ_ref) and tan (10 m + 1
 * scaled values, unit length).  On success S and *lambda hold the point and tan_out
 * (may be NULL) the unit tangent there, oriented along tan. */
gs_status shoot_correct(shoot_problem *sp, double *S, double *lambda, const double *tan, shoot_info *info,
                        double *tan_out, char *err, size_t errlen);

/* The unit tangent (10 m + 1 scaled values) at a converged point (S, current parameter),
 * oriented so that its parameter component has the sign of dir (or, when that is 0, so
 * that it points along prev, which may then not be NULL). */
gs_status shoot_tangent(shoot_problem *sp, const double *S, int dir, const double *prev, double *tan, char *err,
                        size_t errlen);

/* The eigenvector of the last solve's monodromy for the real multiplier nearest target
 * (PD: −1), carried along the segments: V (10 m) with V_{j+1} = Φ_j V_j, V_0 the
 * eigenvector; unit length in shoot_arc_dot's norm of V / scale.  *mu receives its multiplier. */
gs_status shoot_critical_vector(const shoot_problem *sp, double target, double *V, double *mu, char *err,
                                size_t errlen);

/* The orbit measured: one period from s0 at phase 0 integrated by integ.h and observed by
 * observe.h (the same observer as `sim`: the same numbers for the same orbit), the p
 * Poincaré points at k T_c, and for every dead zone (MODEL.md §4; model.h's branch order:
 * bearings y_p z_p y_g z_g, mesh δ_y δ_z) its argument's extremes over the orbit — the
 * contact gaps whose reaching zero along a branch is a grazing (MODEL.md §12) — and the
 * sign changes of each switching function. */
typedef struct {
    obs_result obs;
    double u_min[SHOOT_ZONES], u_max[SHOOT_ZONES]; /* SI; NaN for a zone without clearance */
    double h[SHOOT_ZONES];                         /* its half-clearance (0: none) */
    int crossings[2 * SHOOT_ZONES];                /* per switching function u − h, u + h of each zone */
} shoot_measure;

/* poincare: p × 10 values (may be NULL). */
gs_status shoot_measure_orbit(shoot_problem *sp, const double *s0, shoot_measure *out, double *poincare, char *err,
                              size_t errlen);

/* The zone names ("y_p", …, "delta_y", "delta_z"). */
extern const char *const shoot_zone_names[SHOOT_ZONES];

#endif
