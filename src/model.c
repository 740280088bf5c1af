/* model.c — MODEL.md §3 excitations, §4 clearances, §5 mesh forces, §6 equations of motion. */
#include "model.h"

#include <math.h>
#include <string.h>

gs_status model_init(gear_model *m, const gear_params *p, char *err, size_t errlen)
{
    memset(m, 0, sizeof *m);
    m->p = *p;
    gs_status st = params_derive(p, &m->d, err, errlen);
    if (st != GS_OK) return st;
    const gear_derived *d = &m->d;
    m->cos_beta = cos(d->beta);
    m->sin_beta = sin(d->beta);
    m->tan_beta = tan(d->beta);
    m->kc = p->mesh_k * m->cos_beta;
    m->ks = p->mesh_k * m->sin_beta;
    m->cc = p->mesh_c * m->cos_beta;
    m->cs = p->mesh_c * m->sin_beta;
    m->e_y = p->te * m->cos_beta;
    m->e_z = p->te * m->sin_beta;
    /* MODEL.md §3: F_a = (2 T_p / d_p) tan α_n sin δ / cos β */
    m->F_a0 = 2.0 * p->torque / d->d_p * tan(p->pressure_angle) * sin(p->cone_angle) / m->cos_beta;
    /* MODEL.md §3, axial_force = dynamic: F_a = F_y cos α_t tan α_n sin δ / cos β */
    m->c_a = cos(d->alpha_t) * tan(p->pressure_angle) * sin(p->cone_angle) / m->cos_beta;
    m->axial_dynamic = p->axial_force == AXIAL_FORCE_DYNAMIC;
    /* MODEL.md §6, last line: static mesh force plus the torque fluctuation's share */
    m->x_force0 = p->torque / d->r_p;
    m->x_force_fluct = d->m_e * (d->r_p / p->inertia_pinion) * p->torque * p->torque_fluct;
    m->k_single = p->mesh_k / d->eps_alpha;
    m->double_fraction = d->eps_alpha - 1.0;
    return GS_OK;
}

/* Phase in [0, 1) of the mesh cycle. */
static double mesh_phase(const gear_model *m, double t)
{
    double u = t / m->d.mesh_period;
    return u - floor(u);
}

/* The harmonic mesh stiffness k_m(t) = k̄_m [1 + ε_k cos ω_m t] of MODEL.md §3, from cos ω_m t. */
static inline double harmonic_stiffness(const gear_model *m, double cos_wt)
{
    return m->p.mesh_k * (1.0 + m->p.mesh_k_var * cos_wt);
}

double model_mesh_stiffness(const gear_model *m, double t)
{
    if (m->p.mesh_k_shape == MESH_K_RECTANGULAR)
        /* two pairs in contact during the first (ε_α − 1) of each mesh period (MODEL.md §3) */
        return mesh_phase(m, t) < m->double_fraction ? 2.0 * m->k_single : m->k_single;
    return harmonic_stiffness(m, cos(m->d.omega_m * t));
}

double model_next_stiffness_jump(const gear_model *m, double t)
{
    if (m->p.mesh_k_shape != MESH_K_RECTANGULAR) return INFINITY;
    const double T = m->d.mesh_period;
    double j = floor(t / T);
    /* candidates in this and the next cycle; the tolerance keeps a t sitting on a jump
     * (up to rounding) from returning that same jump again */
    const double eps = 1e-12 * T;
    for (int i = 0; i < 3; i++, j += 1.0) {
        double a = j * T, b = (j + m->double_fraction) * T;
        if (a > t + eps) return a;
        if (b > t + eps) return b;
    }
    return (j + 1.0) * T;
}

/* δ_y and δ̇_y of MODEL.md §5 from sin ω_m t and cos ω_m t (e(t) = e_r sin ω_m t). */
static inline double deflection(const gear_model *m, const double *s, double sin_wt)
{
    return s[Q_YP] - s[Q_YG] + s[Q_X] - m->e_y * sin_wt;
}

static inline double deflection_rate(const gear_model *m, const double *s, double cos_wt)
{
    return s[5 + Q_YP] - s[5 + Q_YG] + s[5 + Q_X] - m->e_y * m->d.omega_m * cos_wt;
}

/* δ_z and δ̇_z of MODEL.md §5: δ_z = (z_p − z_g) − (y_p − y_g + x) tan β − e_z(t), each
 * deflection with its own projection of e(t) subtracted (e_z = e_r sin β sin ω_m t). */
static inline double axial_deflection(const gear_model *m, const double *s, double sin_wt)
{
    return (s[Q_ZP] - s[Q_ZG]) - (s[Q_YP] - s[Q_YG] + s[Q_X]) * m->tan_beta - m->e_z * sin_wt;
}

static inline double axial_deflection_rate(const gear_model *m, const double *s, double cos_wt)
{
    return (s[5 + Q_ZP] - s[5 + Q_ZG]) - (s[5 + Q_YP] - s[5 + Q_YG] + s[5 + Q_X]) * m->tan_beta -
           m->e_z * m->d.omega_m * cos_wt;
}

/* The right-hand side given the excitation phases: sin ω_m t, cos ω_m t (MODEL.md §3,
 * e(t) and ė(t)) and sin Ω t (torque fluctuation).  Split out so that the harmonic
 * stiffness can share cos ω_m t instead of computing it a second time. */
static inline void rhs_core(const gear_model *m, double k_m, double sin_wt, double cos_wt, double sin_Ot,
                            const double *s, double *ds)
{
    const gear_params *p = &m->p;

    /* MODEL.md §5: transverse and axial mesh deflections and forces */
    const double delta_y = deflection(m, s, sin_wt), delta_y_rate = deflection_rate(m, s, cos_wt);
    const double delta_z = axial_deflection(m, s, sin_wt), delta_z_rate = axial_deflection_rate(m, s, cos_wt);
    const double F_y = k_m * m->cos_beta * model_dead_zone(delta_y, m->d.h_y) + m->cc * delta_y_rate;
    const double F_z = k_m * m->sin_beta * model_dead_zone(delta_z, m->d.h_z) + m->cs * delta_z_rate;
    /* MODEL.md §3: axial force of the cone angle, +F_a on the pinion, −F_a on the ring */
    const double F_a = model_axial_force(m, F_y, sin_Ot);
    const double b_b = m->d.b_b;

    for (int i = 0; i < MODEL_DOF; i++) ds[i] = s[5 + i];
    /* MODEL.md §6 */
    ds[5 + Q_YP] = (-F_y - p->bearing_c_radial * s[5 + Q_YP] - p->bearing_k_radial * model_dead_zone(s[Q_YP], b_b)) / p->mass_pinion;
    ds[5 + Q_YG] = (F_y - p->bearing_c_radial * s[5 + Q_YG] - p->bearing_k_radial * model_dead_zone(s[Q_YG], b_b)) / p->mass_gear;
    ds[5 + Q_ZP] = (-F_z + F_a - p->bearing_c_axial * s[5 + Q_ZP] - p->bearing_k_axial * model_dead_zone(s[Q_ZP], b_b)) / p->mass_pinion;
    ds[5 + Q_ZG] = (F_z - F_a - p->bearing_c_axial * s[5 + Q_ZG] - p->bearing_k_axial * model_dead_zone(s[Q_ZG], b_b)) / p->mass_gear;
    ds[5 + Q_X] = (m->x_force0 + m->x_force_fluct * sin_Ot - F_y) / m->d.m_e;
}

void model_rhs_k(const gear_model *m, double t, double k_m, const double *s, double *ds)
{
    const double wt = m->d.omega_m * t;
    rhs_core(m, k_m, sin(wt), cos(wt), sin(m->d.Omega * t), s, ds);
}

void model_rhs(const gear_model *m, double t, const double *s, double *ds)
{
    if (m->p.mesh_k_shape == MESH_K_RECTANGULAR) {
        model_rhs_k(m, t, model_mesh_stiffness(m, t), s, ds);
        return;
    }
    /* the harmonic k_m(t) from the cos ω_m t the mesh deflection needs anyway */
    const double wt = m->d.omega_m * t;
    const double sin_wt = sin(wt), cos_wt = cos(wt);
    rhs_core(m, harmonic_stiffness(m, cos_wt), sin_wt, cos_wt, sin(m->d.Omega * t), s, ds);
}

void model_branches_from_sides(const gear_model *m, const signed char *side, signed char br[MODEL_BRANCHES])
{
    /* the order of model_switch_functions; a zero clearance has no switch and one branch */
    int n = 0;
    for (int i = 0; i < MODEL_BRANCHES; i++) br[i] = 1;
    if (m->d.b_b > 0) {
        static const int coord[4] = {Q_YP, Q_ZP, Q_YG, Q_ZG};
        for (int i = 0; i < 4; i++, n += 2) br[coord[i]] = side[n] > 0 ? 1 : (side[n + 1] < 0 ? -1 : 0);
    }
    if (m->d.h_y > 0) {
        br[MODEL_BRANCH_Y] = side[n] > 0 ? 1 : (side[n + 1] < 0 ? -1 : 0);
        n += 2;
    }
    if (m->d.h_z > 0) br[MODEL_BRANCH_Z] = side[n] > 0 ? 1 : (side[n + 1] < 0 ? -1 : 0);
}

void model_mesh_deflection(const gear_model *m, double t, const double *s, double *delta_y,
                           double *delta_y_rate)
{
    const double wt = m->d.omega_m * t;
    *delta_y = deflection(m, s, sin(wt));
    if (delta_y_rate) *delta_y_rate = deflection_rate(m, s, cos(wt));
}

double model_mesh_force_trig(const gear_model *m, double t, double sin_wt, double cos_wt, const double *s,
                             double *delta_y, double *delta_y_rate)
{
    /* from one given sin/cos pair of ω_m t (observers evaluate this several times per
     * step); k_m(t) as model_mesh_stiffness */
    const double dy = deflection(m, s, sin_wt), dyr = deflection_rate(m, s, cos_wt);
    const double k_m =
        m->p.mesh_k_shape == MESH_K_RECTANGULAR ? model_mesh_stiffness(m, t) : harmonic_stiffness(m, cos_wt);
    if (delta_y) *delta_y = dy;
    if (delta_y_rate) *delta_y_rate = dyr;
    return k_m * m->cos_beta * model_dead_zone(dy, m->d.h_y) + m->cc * dyr;
}

double model_mesh_force(const gear_model *m, double t, const double *s, double *delta_y, double *delta_y_rate)
{
    const double wt = m->d.omega_m * t;
    return model_mesh_force_trig(m, t, sin(wt), cos(wt), s, delta_y, delta_y_rate);
}

int model_switch_count(const gear_model *m)
{
    int n = 0;
    if (m->d.b_b > 0) n += 8;
    if (m->d.h_y > 0) n += 2;
    if (m->d.h_z > 0) n += 2;
    return n;
}

void model_switch_functions(const gear_model *m, double t, const double *s, double *g)
{
    int n = 0;
    const double b_b = m->d.b_b;
    if (b_b > 0) {
        static const int coord[4] = {Q_YP, Q_ZP, Q_YG, Q_ZG};
        for (int i = 0; i < 4; i++) {
            g[n++] = s[coord[i]] - b_b;
            g[n++] = s[coord[i]] + b_b;
        }
    }
    if (m->d.h_y > 0 || m->d.h_z > 0) {
        const double sin_wt = sin(m->d.omega_m * t);
        if (m->d.h_y > 0) {
            const double dy = deflection(m, s, sin_wt);
            g[n++] = dy - m->d.h_y;
            g[n++] = dy + m->d.h_y;
        }
        if (m->d.h_z > 0) {
            const double dz = axial_deflection(m, s, sin_wt);
            g[n++] = dz - m->d.h_z;
            g[n++] = dz + m->d.h_z;
        }
    }
}

void model_linear_matrices(const gear_model *m, double M[25], double C[25], double K[25])
{
    const gear_params *p = &m->p;
    memset(M, 0, 25 * sizeof *M);
    memset(C, 0, 25 * sizeof *C);
    memset(K, 0, 25 * sizeof *K);
    M[Q_YP * 5 + Q_YP] = M[Q_ZP * 5 + Q_ZP] = p->mass_pinion;
    M[Q_YG * 5 + Q_YG] = M[Q_ZG * 5 + Q_ZG] = p->mass_gear;
    M[Q_X * 5 + Q_X] = m->d.m_e;

    /* ∂δ_y/∂q and ∂δ_z/∂q (MODEL.md §5) */
    const double dy[5] = {1, 0, -1, 0, 1};
    double dz[5];
    for (int j = 0; j < 5; j++) dz[j] = -m->tan_beta * dy[j];
    dz[Q_ZP] += 1;
    dz[Q_ZG] -= 1;
    /* sign with which F_y and F_z enter each equation's left side (MODEL.md §6) */
    const double sy[5] = {1, 0, -1, 0, 1};
    const double sz[5] = {0, 1, 0, -1, 0};
    for (int i = 0; i < 5; i++)
        for (int j = 0; j < 5; j++) {
            K[i * 5 + j] = sy[i] * m->kc * dy[j] + sz[i] * m->ks * dz[j];
            C[i * 5 + j] = sy[i] * m->cc * dy[j] + sz[i] * m->cs * dz[j];
        }
    /* axial_force = dynamic: F_a = c_a F_y enters the z_p row's right side with +, the
     * z_g row's with − (MODEL.md §11) */
    if (m->axial_dynamic)
        for (int j = 0; j < 5; j++) {
            K[Q_ZP * 5 + j] -= m->c_a * m->kc * dy[j];
            K[Q_ZG * 5 + j] += m->c_a * m->kc * dy[j];
            C[Q_ZP * 5 + j] -= m->c_a * m->cc * dy[j];
            C[Q_ZG * 5 + j] += m->c_a * m->cc * dy[j];
        }
    K[Q_YP * 5 + Q_YP] += p->bearing_k_radial;
    K[Q_YG * 5 + Q_YG] += p->bearing_k_radial;
    K[Q_ZP * 5 + Q_ZP] += p->bearing_k_axial;
    K[Q_ZG * 5 + Q_ZG] += p->bearing_k_axial;
    C[Q_YP * 5 + Q_YP] += p->bearing_c_radial;
    C[Q_YG * 5 + Q_YG] += p->bearing_c_radial;
    C[Q_ZP * 5 + Q_ZP] += p->bearing_c_axial;
    C[Q_ZG * 5 + Q_ZG] += p->bearing_c_axial;
}

/* K and C of MODEL.md §11 given the six dead-zone slopes a (1.0 or 0.0, in the branch
 * slots of model.h). */
static void jacobian_core(const gear_model *m, double k_m, const double a[MODEL_BRANCHES], double K[25], double C[25])
{
    const gear_params *p = &m->p;
    const double ky = k_m * m->cos_beta * a[MODEL_BRANCH_Y];
    const double kz = k_m * m->sin_beta * a[MODEL_BRANCH_Z];
    /* e_y(t) and e_z(t) do not depend on the state: they leave no trace in K or C */
    static const double ddy[5] = {1, 0, -1, 0, 1};   /* ∂δ_y/∂q = g_y */
    static const double sy[5] = {1, 0, -1, 0, 1};    /* sign of F_y on each left side */
    static const double sz[5] = {0, 1, 0, -1, 0};    /* sign of F_z */
    double ddz[5];
    for (int j = 0; j < 5; j++) ddz[j] = -m->tan_beta * ddy[j];
    ddz[Q_ZP] += 1;
    ddz[Q_ZG] -= 1;
    for (int i = 0; i < 5; i++)
        for (int j = 0; j < 5; j++) {
            K[i * 5 + j] = sy[i] * ky * ddy[j] + sz[i] * kz * ddz[j];
            C[i * 5 + j] = sy[i] * m->cc * ddy[j] + sz[i] * m->cs * ddz[j];
        }
    /* axial_force = dynamic: F_a = c_a F_y on the right of the z_p row (+) and the z_g row
     * (−), so those rows gain −/+ c_a times F_y's derivatives (MODEL.md §11); the
     * transverse rows keep no axial entries */
    if (m->axial_dynamic)
        for (int j = 0; j < 5; j++) {
            K[Q_ZP * 5 + j] -= m->c_a * ky * ddy[j];
            K[Q_ZG * 5 + j] += m->c_a * ky * ddy[j];
            C[Q_ZP * 5 + j] -= m->c_a * m->cc * ddy[j];
            C[Q_ZG * 5 + j] += m->c_a * m->cc * ddy[j];
        }
    K[Q_YP * 6] += p->bearing_k_radial * a[Q_YP];
    K[Q_YG * 6] += p->bearing_k_radial * a[Q_YG];
    K[Q_ZP * 6] += p->bearing_k_axial * a[Q_ZP];
    K[Q_ZG * 6] += p->bearing_k_axial * a[Q_ZG];
    C[Q_YP * 6] += p->bearing_c_radial;
    C[Q_YG * 6] += p->bearing_c_radial;
    C[Q_ZP * 6] += p->bearing_c_axial;
    C[Q_ZG * 6] += p->bearing_c_axial;
}

/* The slopes of the dead zones at the state s. */
static void slopes_at(const gear_model *m, double t, const double *s, double a[MODEL_BRANCHES])
{
    const double sin_wt = sin(m->d.omega_m * t);
    const double dy_val = deflection(m, s, sin_wt), dz_val = axial_deflection(m, s, sin_wt);
    const double b_b = m->d.b_b;
    a[MODEL_BRANCH_Y] = model_dead_zone_slope(dy_val, m->d.h_y);
    a[MODEL_BRANCH_Z] = model_dead_zone_slope(dz_val, m->d.h_z);
    a[Q_YP] = model_dead_zone_slope(s[Q_YP], b_b);
    a[Q_YG] = model_dead_zone_slope(s[Q_YG], b_b);
    a[Q_ZP] = model_dead_zone_slope(s[Q_ZP], b_b);
    a[Q_ZG] = model_dead_zone_slope(s[Q_ZG], b_b);
}

void model_jacobian_k(const gear_model *m, double t, double k_m, const double *s, double K[25], double C[25])
{
    double a[MODEL_BRANCHES];
    slopes_at(m, t, s, a);
    jacobian_core(m, k_m, a, K, C);
}

void model_jacobian(const gear_model *m, double t, const double *s, double K[25], double C[25])
{
    model_jacobian_k(m, t, model_mesh_stiffness(m, t), s, K, C);
}

/* Diagonal of M (MODEL.md §11): m_p, m_p, m_g, m_g, m_e. */
static void mass_diagonal(const gear_model *m, double mass[MODEL_DOF])
{
    mass[Q_YP] = mass[Q_ZP] = m->p.mass_pinion;
    mass[Q_YG] = mass[Q_ZG] = m->p.mass_gear;
    mass[Q_X] = m->d.m_e;
}

void model_state_jacobian_k(const gear_model *m, double t, double k_m, const signed char *br, const double *s,
                            double J[100])
{
    double K[25], C[25], mass[MODEL_DOF], a[MODEL_BRANCHES];
    if (br)
        for (int i = 0; i < MODEL_BRANCHES; i++) a[i] = br[i] != 0 ? 1.0 : 0.0;
    else
        slopes_at(m, t, s, a);
    jacobian_core(m, k_m, a, K, C);
    mass_diagonal(m, mass);
    memset(J, 0, 100 * sizeof *J);
    for (int i = 0; i < MODEL_DOF; i++) {
        J[i * 10 + 5 + i] = 1.0;
        for (int j = 0; j < MODEL_DOF; j++) {
            J[(5 + i) * 10 + j] = -K[i * 5 + j] / mass[i];
            J[(5 + i) * 10 + 5 + j] = -C[i * 5 + j] / mass[i];
        }
    }
}

void model_tangent_k(const gear_model *m, double t, double k_m, const signed char *br, const double *s, int k,
                     const double *V, double *W)
{
    const gear_params *p = &m->p;
    double a[MODEL_BRANCHES];
    if (br)
        for (int i = 0; i < MODEL_BRANCHES; i++) a[i] = br[i] != 0 ? 1.0 : 0.0;
    else
        slopes_at(m, t, s, a);
    const double ky = k_m * m->cos_beta * a[MODEL_BRANCH_Y], kz = k_m * m->sin_beta * a[MODEL_BRANCH_Z];
    const double kyp = p->bearing_k_radial * a[Q_YP], kyg = p->bearing_k_radial * a[Q_YG];
    const double kzp = p->bearing_k_axial * a[Q_ZP], kzg = p->bearing_k_axial * a[Q_ZG];
    const double c_y = p->bearing_c_radial, c_z = p->bearing_c_axial;
    const double inv_mp = 1.0 / p->mass_pinion, inv_mg = 1.0 / p->mass_gear, inv_me = 1.0 / m->d.m_e;
    for (int j = 0; j < k; j++) {
        const double *v = V + (size_t)j * MODEL_NSTATE;
        double *w = W + (size_t)j * MODEL_NSTATE;
        const double *dq = v, *dv = v + MODEL_DOF;
        /* MODEL.md §5 for the tangent: e(t) drops out, the dead zones become their slopes */
        const double dy = dq[Q_YP] - dq[Q_YG] + dq[Q_X], dy_rate = dv[Q_YP] - dv[Q_YG] + dv[Q_X];
        const double dz = (dq[Q_ZP] - dq[Q_ZG]) - dy * m->tan_beta, dz_rate = (dv[Q_ZP] - dv[Q_ZG]) - dy_rate * m->tan_beta;
        const double F_y = ky * dy + m->cc * dy_rate;
        const double F_z = kz * dz + m->cs * dz_rate;
        const double F_a = m->axial_dynamic ? m->c_a * F_y : 0.0; /* static F_a has no state part */
        for (int i = 0; i < MODEL_DOF; i++) w[i] = dv[i];
        /* MODEL.md §6 */
        w[5 + Q_YP] = (-F_y - c_y * dv[Q_YP] - kyp * dq[Q_YP]) * inv_mp;
        w[5 + Q_YG] = (F_y - c_y * dv[Q_YG] - kyg * dq[Q_YG]) * inv_mg;
        w[5 + Q_ZP] = (-F_z + F_a - c_z * dv[Q_ZP] - kzp * dq[Q_ZP]) * inv_mp;
        w[5 + Q_ZG] = (F_z - F_a - c_z * dv[Q_ZG] - kzg * dq[Q_ZG]) * inv_mg;
        w[5 + Q_X] = -F_y * inv_me;
    }
}

double model_damping_trace(const gear_model *m)
{
    double M[25], C[25], K[25], mass[MODEL_DOF];
    model_linear_matrices(m, M, C, K);
    mass_diagonal(m, mass);
    double tr = 0.0;
    for (int i = 0; i < MODEL_DOF; i++) tr += C[i * 6] / mass[i];
    return tr;
}
