/* model.h — the right-hand side of MODEL.md §3–6: the 6-DOF internal beveloid gear
 * pair integrated as the 5 DOF q = (y_p, z_p, y_g, z_g, x) of MODEL.md §1.
 *
 * State layout (10 first-order equations): s[0..4] = q, s[5..9] = q̇, in the order
 * y_p, z_p, y_g, z_g, x.  Pure functions of (t, state, model); no I/O, no SUNDIALS.
 */
#ifndef GS_MODEL_H
#define GS_MODEL_H

#include <math.h>

#include "params.h"

enum { Q_YP = 0, Q_ZP = 1, Q_YG = 2, Q_ZG = 3, Q_X = 4, MODEL_DOF = 5, MODEL_NSTATE = 10 };

/* Clearance switching functions (MODEL.md §4): u − h and u + h of each dead zone. */
enum { MODEL_MAX_SWITCHES = 12 };

/* Parameters plus everything the right-hand side can compute once (coefficients
 * divided by masses, cos β, …) — keeps the hot path to a sincos and a few products. */
typedef struct {
    gear_params p;
    gear_derived d;
    double cos_beta, sin_beta, tan_beta;
    double kc, ks;          /* k̄_m cos β, k̄_m sin β */
    double cc, cs;          /* c_m cos β, c_m sin β */
    double e_y;             /* e_r cos β: amplitude of the transverse transmission error */
    double e_z;             /* e_r sin β: amplitude of the axial one (MODEL.md §3, §5) */
    double F_a0;            /* axial force per unit (1 + τ sin Ωt): 2 T_at/d_p tan α_n sin δ / cos β */
    double c_a;             /* axial_force = dynamic: F_a = c_a F_y, c_a = cos α_t tan α_n sin δ / cos β */
    int axial_dynamic;      /* axial_force = dynamic (MODEL.md §3) */
    double x_force0;        /* T_at / r_p */
    double x_force_fluct;   /* m_e (r_p/I_p) T_at τ */
    double k_single;        /* rectangular: k_s = k̄_m / ε_α */
    double double_fraction; /* rectangular: ε_α − 1, fraction of a mesh period with two pairs */
} gear_model;

gs_status model_init(gear_model *m, const gear_params *p, char *err, size_t errlen);

/* f(u; h) of MODEL.md §4. */
static inline double model_dead_zone(double u, double h)
{
    return u > h ? u - h : (u < -h ? u + h : 0.0);
}

/* k_m(t) of MODEL.md §3 (right-continuous at the rectangular jumps). */
double model_mesh_stiffness(const gear_model *m, double t);

/* Rectangular shape: the first stiffness jump strictly after t (INFINITY for harmonic). */
double model_next_stiffness_jump(const gear_model *m, double t);

/* ṡ = f(t, s) of MODEL.md §6 with k_m(t) evaluated from t. */
void model_rhs(const gear_model *m, double t, const double *s, double *ds);

/* The same with the mesh stiffness given — for integrators that hold the piecewise
 * constant rectangular stiffness fixed between its jumps; also the harmonic case's core. */
void model_rhs_k(const gear_model *m, double t, double k_m, const double *s, double *ds);

/* Branches of the six dead zones (MODEL.md §4), indexed Q_YP, Q_ZP, Q_YG, Q_ZG (bearings),
 * MODEL_BRANCH_Y and MODEL_BRANCH_Z (mesh): +1 for u > h, 0 inside, −1 for u < −h.  Held
 * fixed between located clearance switches, they give the Jacobian of that piece, also at
 * the switch that starts it, where the state alone cannot tell the side. */
enum { MODEL_BRANCH_Y = 4, MODEL_BRANCH_Z = 5, MODEL_BRANCHES = 6 };

/* The branches from the sides of the switching functions (model_switch_functions order;
 * side[i] > 0: g_i > 0).  A zero clearance has no switch: its branch is +1 (f(u; 0) = u). */
void model_branches_from_sides(const gear_model *m, const signed char *side, signed char br[MODEL_BRANCHES]);

/* δ_y and δ̇_y of MODEL.md §5. */
void model_mesh_deflection(const gear_model *m, double t, const double *s, double *delta_y,
                           double *delta_y_rate);
/* F_y of MODEL.md §5; δ_y and δ̇_y too where the pointers are not NULL. */
double model_mesh_force(const gear_model *m, double t, const double *s, double *delta_y, double *delta_y_rate);
/* The same with sin ω_m t and cos ω_m t given. */
double model_mesh_force_trig(const gear_model *m, double t, double sin_wt, double cos_wt, const double *s,
                             double *delta_y, double *delta_y_rate);

/* The active clearance switching functions at (t, s); returns their number (≤ 12).
 * A clearance of zero has no kink and contributes none. */
int model_switch_count(const gear_model *m);
void model_switch_functions(const gear_model *m, double t, const double *s, double *g);

/* F_a of MODEL.md §3 given F_y and sin Ω t: from the input torque (static) or c_a F_y
 * (dynamic); +F_a acts on the pinion, −F_a on the ring. */
static inline double model_axial_force(const gear_model *m, double F_y, double sin_Ot)
{
    return m->axial_dynamic ? m->c_a * F_y : m->F_a0 * (1.0 + m->p.torque_fluct * sin_Ot);
}

/* Linearised system (clearances closed, mean stiffness), M q̈ + C q̇ + K q = …, row-major 5×5;
 * with axial_force = dynamic the axial rows hold −/+ c_a times F_y's stiffness and damping. */
void model_linear_matrices(const gear_model *m, double M[25], double C[25], double K[25]);

/* Slope of the dead zone f(u; h) of MODEL.md §4: 1 outside the clearance, 0 inside;
 * with h = 0 the function is u itself (slope 1). */
static inline double model_dead_zone_slope(double u, double h)
{
    return (h <= 0.0 || fabs(u) > h) ? 1.0 : 0.0;
}

/* The local stiffness K(t, s) = ∂G/∂q and the damping C of MODEL.md §11 (row-major
 * 5×5, in the sign of the equations' left side, M q̈ + C q̇ + G = P): the mesh terms of
 * §5 with k_m(t) and the dead zones' slopes, the bearings of §6, and with
 * axial_force = dynamic the F_a = c_a F_y rows.  model_linear_matrices is the special
 * case of closed clearances and mean stiffness.  This is the model's one Jacobian:
 * harmonic balance, its Floquet multipliers and the Lyapunov exponents all use it. */
void model_jacobian(const gear_model *m, double t, const double *s, double K[25], double C[25]);

/* The same with the mesh stiffness given (the piece's k_m of a rectangular shape held
 * between its jumps, as model_rhs_k). */
void model_jacobian_k(const gear_model *m, double t, double k_m, const double *s, double K[25], double C[25]);

/* The state Jacobian ∂ṡ/∂s = [0 I; −M⁻¹K −M⁻¹C] of MODEL.md §11, row-major 10×10, with
 * k_m given (model_mesh_stiffness(m, t) for the right-continuous value) and the dead
 * zones' slopes from the held branches br (slope 0 on branch 0), or from the state s where
 * br is NULL. */
void model_state_jacobian_k(const gear_model *m, double t, double k_m, const signed char *br, const double *s,
                            double J[100]);

/* The same Jacobian applied to k tangent vectors: W = J V (column j at V + 10 j), written
 * as the linearisation of the equations of §6 — δ_y, δ_z and F_y, F_z of the tangent —
 * at O(10) operations per vector instead of a 10×10 product.  Slopes as
 * model_state_jacobian_k (br or the state).  tests/test_lyapunov.c checks it against the
 * matrix. */
void model_tangent_k(const gear_model *m, double t, double k_m, const signed char *br, const double *s, int k,
                     const double *V, double *W);

/* tr(M⁻¹C): constant, so −tr(M⁻¹C) = tr J is the sum of all ten Lyapunov exponents of
 * any orbit (MODEL.md §11). */
double model_damping_trace(const gear_model *m);

#endif
