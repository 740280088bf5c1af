/* test_model.c — the pieces of MODEL.md that need no integrator:
 *   §4 the dead-zone function, all three branches and h = 0;
 *   §2 the derived quantities against the values MODEL.md prints (to the printed
 *      precision) and against the formulas redone here;
 *   §3 the excitation coefficients, the harmonic and rectangular mesh stiffness (mean
 *      over a period = k̄_m; jump times from model_next_stiffness_jump);
 *   §5–6 the right-hand side against an independent transcription of the equations,
 *      at states on every side of every clearance, with both forms of the axial force
 *      F_a of §3 (axial_force = static and dynamic);
 *   §9 the dynamic F_a's static limit: at the static mesh force F_y = T_at/r_p it is the
 *      static F_a of the mean torque.
 * tier: fast
 */
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "model.h"
#include "params.h"

static void defaults_model(gear_model *m, gs_config *cfg)
{
    char err[256];
    config_defaults(cfg);
    assert_int_equal(model_init(m, &cfg->model, err, sizeof err), GS_OK);
}

static void test_dead_zone(void **state)
{
    (void)state;
    const double h = 2.5e-6;
    /* u > h: u − h */
    assert_close(model_dead_zone(7e-6, h), 7e-6 - h, 1e-15, 0, "u > h");
    assert_close(model_dead_zone(h * (1 + 1e-12), h), h * (1 + 1e-12) - h, 1e-3, 0, "u just above h");
    /* |u| ≤ h: 0, including both edges */
    assert_true(model_dead_zone(0.0, h) == 0.0);
    assert_true(model_dead_zone(1e-6, h) == 0.0);
    assert_true(model_dead_zone(-1e-6, h) == 0.0);
    assert_true(model_dead_zone(h, h) == 0.0);
    assert_true(model_dead_zone(-h, h) == 0.0);
    /* u < −h: u + h */
    assert_close(model_dead_zone(-7e-6, h), -7e-6 + h, 1e-15, 0, "u < -h");
    assert_true(model_dead_zone(-h * (1 + 1e-12), h) < 0.0);
    /* h = 0: the identity (MODEL.md §9: the spring also pulls) */
    const double us[] = {-3e-5, -1e-300, 0.0, 1e-300, 4e-6};
    for (size_t i = 0; i < sizeof us / sizeof us[0]; i++) assert_true(model_dead_zone(us[i], 0.0) == us[i]);
    /* odd and continuous */
    for (int k = -20; k <= 20; k++) {
        const double u = k * 0.37e-6;
        assert_true(model_dead_zone(-u, h) == -model_dead_zone(u, h));
    }
}

/* |got − printed| ≤ half a unit in the printed last digit */
static void assert_printed(double got, double printed, double last_digit, const char *what)
{
    assert_close(got, printed, 0, 0.5 * last_digit, what);
}

static void test_derived_against_model_md(void **state)
{
    (void)state;
    gear_model m;
    gs_config cfg;
    defaults_model(&m, &cfg);
    const gear_derived *d = &m.d;
    const double deg = 180.0 / M_PI;
    /* the values printed in MODEL.md §2 for the defaults at 1000 r/min */
    assert_printed(d->alpha_t * deg, 20.0703, 1e-4, "alpha_t (deg)");
    assert_printed(d->beta * deg, 1.8169, 1e-4, "beta (deg)");
    assert_printed(d->r_p * 1e3, 52.834, 1e-3, "r_p (mm)");
    assert_printed(d->r_g * 1e3, 70.445, 1e-3, "r_g (mm)");
    assert_printed(d->m_e, 0.60787, 1e-5, "m_e (kg)");
    assert_printed(d->eps_alpha, 1.0893, 1e-4, "eps_alpha");
    assert_printed(d->omega_m, 4712.4, 0.1, "omega_m (rad/s)");
    assert_printed(d->omega_m / (2 * M_PI), 750, 1, "f_mesh (Hz)");

    /* the same from the formulas of MODEL.md §2, redone from the SI parameters */
    const gear_params *p = &cfg.model;
    const double at = atan(tan(p->pressure_angle) / cos(p->cone_angle));
    const double be = atan(tan(p->pressure_angle) * sin(p->cone_angle));
    const double Rp = p->module * p->teeth_pinion / 2, Rg = p->module * p->teeth_gear / 2;
    const double rp = Rp * cos(at), rg = Rg * cos(at);
    const double me = 1.0 / (rp * rp / p->inertia_pinion + rg * rg / p->inertia_gear);
    const double a = p->module * (p->teeth_gear - p->teeth_pinion) / 2;
    const double rap = Rp + p->addendum_coef * p->module, rag = Rg - p->addendum_coef * p->module;
    const double ea = (sqrt(rap * rap - rp * rp) - sqrt(rag * rag - rg * rg) + a * sin(at)) /
                      (M_PI * p->module * cos(at));
    const double Om = 2 * M_PI * 1000 / 60;
    assert_close(d->alpha_t, at, 1e-14, 0, "alpha_t");
    assert_close(d->beta, be, 1e-14, 0, "beta");
    assert_close(d->r_p, rp, 1e-14, 0, "r_p");
    assert_close(d->r_g, rg, 1e-14, 0, "r_g");
    assert_close(d->d_p, 2 * Rp, 1e-14, 0, "d_p");
    assert_close(d->m_e, me, 1e-14, 0, "m_e");
    assert_close(d->eps_alpha, ea, 1e-13, 0, "eps_alpha");
    assert_close(d->Omega, Om, 1e-14, 0, "Omega");
    assert_close(d->omega_m, 45 * Om, 1e-14, 0, "omega_m");
    assert_close(d->mesh_period, 2 * M_PI / (45 * Om), 1e-14, 0, "mesh period");
    assert_close(d->shaft_period, 0.06, 1e-14, 0, "shaft period at 1000 r/min");
    /* τ ≠ 0 by default: the common period is the shaft period */
    assert_close(d->common_period, d->shaft_period, 1e-15, 0, "common period (tau != 0)");
    /* MODEL.md §4: half the total backlash, split by β */
    assert_close(d->h_y, p->backlash / 2 * cos(be), 1e-14, 0, "h_y");
    assert_close(d->h_z, p->backlash / 2 * sin(be), 1e-14, 0, "h_z");
    assert_close(d->b_b, p->bearing_clearance, 1e-15, 0, "b_b");
    assert_close(d->F0, p->torque / rp, 1e-14, 0, "F0");

    /* MODEL.md §3 coefficients held by the model */
    assert_close(m.e_y, p->te * cos(be), 1e-14, 0, "e_y");
    assert_close(m.F_a0, 2 * p->torque / (2 * Rp) * tan(p->pressure_angle) * sin(p->cone_angle) / cos(be), 1e-14, 0,
                 "F_a0");
    assert_close(m.x_force0, p->torque / rp, 1e-14, 0, "T_at/r_p");
    assert_close(m.x_force_fluct, me * (rp / p->inertia_pinion) * p->torque * p->torque_fluct, 1e-14, 0,
                 "torque fluctuation share");
    assert_close(m.k_single, p->mesh_k / ea, 1e-13, 0, "k_s");

    /* τ = 0: the common period falls back to the mesh period */
    char err[256];
    assert_int_equal(config_set(&cfg, NULL, "torque_fluct", "0", err, sizeof err), GS_OK);
    gear_derived d0;
    assert_int_equal(params_derive(&cfg.model, &d0, err, sizeof err), GS_OK);
    assert_close(d0.common_period, d0.mesh_period, 1e-15, 0, "common period (tau = 0)");
}

static void test_harmonic_stiffness(void **state)
{
    (void)state;
    gear_model m;
    gs_config cfg;
    defaults_model(&m, &cfg);
    const double T = m.d.mesh_period, k = cfg.model.mesh_k, e = cfg.model.mesh_k_var;
    assert_true(isinf(model_next_stiffness_jump(&m, 0.0)));
    assert_close(model_mesh_stiffness(&m, 0.0), k * (1 + e), 1e-14, 0, "k_m(0)");
    assert_close(model_mesh_stiffness(&m, T / 2), k * (1 - e), 1e-12, 0, "k_m(T/2)");
    /* N-point rule on a period: exact for cos */
    double sum = 0;
    const int N = 64;
    for (int i = 0; i < N; i++) sum += model_mesh_stiffness(&m, 3 * T + (i + 0.3) * T / N);
    assert_close(sum / N, k, 1e-12, 0, "mean of the harmonic stiffness");
}

static void test_rectangular_stiffness(void **state)
{
    (void)state;
    gear_model m;
    gs_config cfg;
    char err[256];
    config_defaults(&cfg);
    assert_int_equal(config_set(&cfg, NULL, "mesh_k_shape", "rectangular", err, sizeof err), GS_OK);
    assert_int_equal(model_init(&m, &cfg.model, err, sizeof err), GS_OK);
    const double T = m.d.mesh_period, ea = m.d.eps_alpha, ks = cfg.model.mesh_k / ea;

    /* MODEL.md §3: two pairs (2 k_s) during the first (ε_α − 1) T of each period from
     * t = 0, one pair (k_s) for the rest.  Walk the jumps from t = 0. */
    double t = 0.0, integral = 0.0;
    const int periods = 50;
    assert_close(model_mesh_stiffness(&m, 0.0), 2 * ks, 1e-14, 0, "k_m(0): two pairs at t = 0");
    for (int j = 0; j < periods; j++) {
        const double want[2] = {(j + ea - 1) * T, (j + 1) * T};
        for (int h = 0; h < 2; h++) {
            const double next = model_next_stiffness_jump(&m, t);
            assert_close(next, want[h], 1e-12, 0, "stiffness jump time");
            /* the stiffness is constant on the piece: check at both ends (inside) and the middle */
            const double k_expect = h == 0 ? 2 * ks : ks;
            const double len = next - t;
            for (int q = 0; q < 3; q++) {
                const double tq = t + len * (q == 0 ? 1e-6 : q == 1 ? 0.5 : 1 - 1e-6);
                assert_close(model_mesh_stiffness(&m, tq), k_expect, 1e-14, 0, "stiffness on a piece");
            }
            integral += k_expect * len;
            /* from exactly the jump time it must return the following jump, not itself */
            t = next;
        }
    }
    assert_close(integral / (periods * T), cfg.model.mesh_k, 1e-12, 0, "mean of the rectangular stiffness");
    /* from inside a piece the next jump is the end of that piece */
    assert_close(model_next_stiffness_jump(&m, 7.5 * T), 8 * T, 1e-12, 0, "next jump from mid-period");
    assert_close(model_next_stiffness_jump(&m, 7.01 * T), (7 + ea - 1) * T, 1e-12, 0, "next jump from early");

    /* a contact ratio outside [1, 2) is refused for the rectangular shape */
    assert_int_equal(config_set(&cfg, NULL, "addendum_coef", "0.3", err, sizeof err), GS_OK);
    gear_derived d;
    /* (ε_α = 0.59 for h_a* = 0.3) */
    assert_int_equal(params_derive(&cfg.model, &d, err, sizeof err), GS_ERR_INPUT);
    assert_non_null(strstr(err, "mesh_k_shape"));
}

/* MODEL.md §5–6 transcribed a second time, independently of model.c. */
static void reference_rhs(const gs_config *cfg, double t, double k_m, const double *s, double *ds)
{
    const gear_params *p = &cfg->model;
    const double at = atan(tan(p->pressure_angle) / cos(p->cone_angle));
    const double be = atan(tan(p->pressure_angle) * sin(p->cone_angle));
    const double rp = p->module * p->teeth_pinion / 2 * cos(at), rg = p->module * p->teeth_gear / 2 * cos(at);
    const double me = 1.0 / (rp * rp / p->inertia_pinion + rg * rg / p->inertia_gear);
    const double wm = p->teeth_pinion * p->speed, W = p->speed;
    const double b = p->backlash / 2, hy = b * cos(be), hz = b * sin(be), bb = p->bearing_clearance;
    const double e = p->te * sin(wm * t), edot = p->te * wm * cos(wm * t);
    const double yp = s[0], zp = s[1], yg = s[2], zg = s[3], x = s[4];
    const double vyp = s[5], vzp = s[6], vyg = s[7], vzg = s[8], vx = s[9];
    const double dy = yp - yg + x - e * cos(be), dyd = vyp - vyg + vx - edot * cos(be);
    /* each deflection with its own projection of e(t): −e cos β in δ_y, −e sin β in δ_z */
    const double dz = (zp - zg) - (yp - yg + x) * tan(be) - e * sin(be);
    const double dzd = (vzp - vzg) - (vyp - vyg + vx) * tan(be) - edot * sin(be);
    const double Fy = k_m * cos(be) * model_dead_zone(dy, hy) + p->mesh_c * cos(be) * dyd;
    const double Fz = k_m * sin(be) * model_dead_zone(dz, hz) + p->mesh_c * sin(be) * dzd;
    const double Tp = p->torque * (1 + p->torque_fluct * sin(W * t));
    /* MODEL.md §3: from the input torque, or the axial share of the dynamic tooth force */
    const double Fa = p->axial_force == AXIAL_FORCE_DYNAMIC
                          ? Fy * cos(at) * tan(p->pressure_angle) * sin(p->cone_angle) / cos(be)
                          : 2 * Tp / (p->module * p->teeth_pinion) * tan(p->pressure_angle) * sin(p->cone_angle) / cos(be);
    ds[0] = vyp;
    ds[1] = vzp;
    ds[2] = vyg;
    ds[3] = vzg;
    ds[4] = vx;
    ds[5] = (-Fy - p->bearing_c_radial * vyp - p->bearing_k_radial * model_dead_zone(yp, bb)) / p->mass_pinion;
    ds[7] = (Fy - p->bearing_c_radial * vyg - p->bearing_k_radial * model_dead_zone(yg, bb)) / p->mass_gear;
    ds[6] = (-Fz + Fa - p->bearing_c_axial * vzp - p->bearing_k_axial * model_dead_zone(zp, bb)) / p->mass_pinion;
    ds[8] = (Fz - Fa - p->bearing_c_axial * vzg - p->bearing_k_axial * model_dead_zone(zg, bb)) / p->mass_gear;
    /* the two torsional equations of MODEL.md §6 combined through x = r_p θ_p + r_g θ_g:
     * ẍ = r_p θ̈_p + r_g θ̈_g = r_p (T_p − r_p F_y)/I_p + r_g (T_g − r_g F_y)/I_g, T_g = T_at r_g/r_p
     * — written this way (not as the page's last line) to check that line too */
    const double Tg = p->torque * rg / rp;
    ds[9] = rp * (Tp - rp * Fy) / p->inertia_pinion + rg * (Tg - rg * Fy) / p->inertia_gear;
    (void)me;
}

static void test_rhs_against_reference(void **state)
{
    (void)state;
    for (int variant = 0; variant < 4; variant++) {
        const int shape = variant & 1, dynamic = variant >> 1;
        gs_config cfg;
        char err[256];
        config_defaults(&cfg);
        if (shape) assert_int_equal(config_set(&cfg, NULL, "mesh_k_shape", "rectangular", err, sizeof err), GS_OK);
        if (dynamic) assert_int_equal(config_set(&cfg, NULL, "axial_force", "dynamic", err, sizeof err), GS_OK);
        /* a clearance wide enough that random states land on every side of it */
        assert_int_equal(config_set(&cfg, NULL, "backlash_um", "30", err, sizeof err), GS_OK);
        gear_model m;
        assert_int_equal(model_init(&m, &cfg.model, err, sizeof err), GS_OK);
        srand(12345);
        int sides[4][3] = {{0}};
        for (int n = 0; n < 2000; n++) {
            double s[MODEL_NSTATE], ds[MODEL_NSTATE], ref[MODEL_NSTATE];
            for (int i = 0; i < MODEL_DOF; i++) {
                s[i] = (rand() / (double)RAND_MAX - 0.5) * 80e-6;
                s[MODEL_DOF + i] = (rand() / (double)RAND_MAX - 0.5) * 0.4;
            }
            const double t = rand() / (double)RAND_MAX * 0.1;
            const double k = model_mesh_stiffness(&m, t);
            model_rhs(&m, t, s, ds);
            reference_rhs(&cfg, t, k, s, ref);
            for (int i = 0; i < MODEL_NSTATE; i++) {
                /* scale: the largest term of the equation (bearing and mesh forces / mass) */
                const double scale = i < MODEL_DOF ? 1.0 : 1e4;
                assert_close(ds[i], ref[i], 1e-9, 1e-9 * scale, "model_rhs vs MODEL.md §6");
            }
            /* which side of each clearance the samples covered */
            const double bb = m.d.b_b;
            for (int c = 0; c < 4; c++) {
                const double u = s[c];
                sides[c][u > bb ? 0 : u < -bb ? 2 : 1]++;
            }
        }
        for (int c = 0; c < 4; c++)
            for (int k = 0; k < 3; k++) assert_true(sides[c][k] > 0);
    }
}

/* MODEL.md §3: at the static mesh force F_y = T_at/r_p the dynamic F_a = c_a F_y is the
 * static F_a of the mean torque (r_p = R_p cos α_t); with F_y elsewhere it scales with F_y. */
static void test_axial_force_static_limit(void **state)
{
    (void)state;
    gs_config cfg;
    char err[256];
    config_defaults(&cfg);
    gear_model ms, md;
    assert_int_equal(model_init(&ms, &cfg.model, err, sizeof err), GS_OK);
    assert_int_equal(config_set(&cfg, NULL, "axial_force", "dynamic", err, sizeof err), GS_OK);
    assert_int_equal(model_init(&md, &cfg.model, err, sizeof err), GS_OK);
    assert_false(ms.axial_dynamic);
    assert_true(md.axial_dynamic);
    const double F0 = cfg.model.torque / md.d.r_p;
    printf("  static F_a %.12g N, dynamic F_a at F_y = T_at/r_p %.12g N\n", model_axial_force(&ms, F0, 0.0),
           model_axial_force(&md, F0, 0.0));
    assert_close(model_axial_force(&md, F0, 0.0), ms.F_a0, 1e-14, 0, "dynamic F_a at the static mesh force");
    assert_close(model_axial_force(&ms, F0, 0.0), ms.F_a0, 1e-15, 0, "static F_a at sin Ωt = 0");
    /* the dynamic form ignores the torque phase and follows F_y; the static one the reverse */
    assert_close(model_axial_force(&md, 3 * F0, 1.0), 3 * ms.F_a0, 1e-14, 0, "dynamic F_a ∝ F_y");
    assert_close(model_axial_force(&ms, 3 * F0, 1.0), ms.F_a0 * (1 + cfg.model.torque_fluct), 1e-14, 0,
                 "static F_a from T_p(t)");
}

static void test_switch_functions(void **state)
{
    (void)state;
    gs_config cfg;
    gear_model m;
    defaults_model(&m, &cfg);
    assert_int_equal(model_switch_count(&m), 12);
    double s[MODEL_NSTATE] = {3e-6, -25e-6, 21e-6, 0, 9e-6}, g[MODEL_MAX_SWITCHES];
    model_switch_functions(&m, 0.0, s, g);
    const double bb = m.d.b_b;
    assert_close(g[0], 3e-6 - bb, 1e-14, 0, "y_p - b_b");
    assert_close(g[1], 3e-6 + bb, 1e-14, 0, "y_p + b_b");
    assert_close(g[2], -25e-6 - bb, 1e-14, 0, "z_p - b_b");
    double dy;
    model_mesh_deflection(&m, 0.0, s, &dy, NULL);
    assert_close(dy, 3e-6 - 21e-6 + 9e-6, 1e-14, 0, "delta_y at t = 0");
    assert_close(g[8], dy - m.d.h_y, 1e-14, 0, "delta_y - h_y");
    assert_close(g[9], dy + m.d.h_y, 1e-14, 0, "delta_y + h_y");
    /* no clearances: no switches */
    char err[256];
    assert_int_equal(config_set(&cfg, NULL, "backlash_um", "0", err, sizeof err), GS_OK);
    assert_int_equal(config_set(&cfg, NULL, "bearing_clearance_um", "0", err, sizeof err), GS_OK);
    assert_int_equal(model_init(&m, &cfg.model, err, sizeof err), GS_OK);
    assert_int_equal(model_switch_count(&m), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_dead_zone),
        cmocka_unit_test(test_derived_against_model_md),
        cmocka_unit_test(test_harmonic_stiffness),
        cmocka_unit_test(test_rectangular_stiffness),
        cmocka_unit_test(test_rhs_against_reference),
        cmocka_unit_test(test_axial_force_static_limit),
        cmocka_unit_test(test_switch_functions),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
