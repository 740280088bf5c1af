/* test_static.c — the static case with every clearance open (MODEL.md §4–6):
 * te_um = 0, torque_fluct = 0, mesh_k_var = 0, bearing_clearance_um = 20, backlash_um = 10.
 *
 * The pair must settle, from rest at q = 0, to the exact static deflections derived
 * here from MODEL.md §6 with every derivative zero (F_0 = T_at/r_p, F_a0 from §3):
 *
 *   x equation:         F_y = F_0 → k̄_m cos β f(δ_y; h_y) = F_0 → δ_y = h_y + F_0/(k̄_m cos β)
 *                       (F_0 > 0: the spring sits on the u > h side)
 *   y_p, y_g:           k_y f(y_p; b_b) = −F_0 → y_p = −b_b − F_0/k_y,   y_g = +b_b + F_0/k_y
 *   δ_y definition:     x = δ_y − y_p + y_g   (e = 0)
 *   z_p, z_g:           k_z f(z_p; b_b) = F_a0 − F_z = −k_z f(z_g; b_b).  If both axial
 *                       bearings were in contact, F_z ≈ k̄ sin β · 2 b_b ≫ F_a0 would push
 *                       them back: so both sit inside the clearance, f = 0, F_z = F_a0 and
 *                       δ_z = h_z + F_a0/(k̄_m sin β);  z_p − z_g = δ_z + δ_y tan β.
 *                       Their common position floats (MODEL.md §6); it is fixed by the
 *                       invariant m_p ż_p + m_g ż_g + c_z (z_p + z_g) = 0 (from rest, no
 *                       axial bearing force while inside the clearance): z_p + z_g = 0.
 *
 * All to 1e-9 relative, on the final state and on the window statistics.
 *
 * Both forms of the axial force (MODEL.md §3): at rest F_y = F_0, and the dynamic
 * F_a = F_y cos α_t tan α_n sin δ / cos β is then F_a0 (r_p = R_p cos α_t), so the same
 * deflections hold for axial_force = dynamic; the two final states are also compared
 * with each other, to 1e-9.
 * tier: fast
 */
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "job.h"

typedef struct { double q[MODEL_DOF], delta_y, delta_z; } static_solution;

static void static_config(gs_config *cfg)
{
    char err[256];
    config_defaults(cfg);
    const char *set[][2] = {{"te_um", "0"},          {"torque_fluct", "0"},  {"mesh_k_var", "0"},
                            {"bearing_clearance_um", "20"}, {"backlash_um", "10"}, {"rtol", "1e-10"},
                            {"atol_um", "1e-9"}};
    for (size_t i = 0; i < sizeof set / sizeof set[0]; i++)
        assert_int_equal(config_set(cfg, NULL, set[i][0], set[i][1], err, sizeof err), GS_OK);
}

/* The deflections of the header, from the SI parameters only (MODEL.md §2–4 redone). */
static void exact_static(const gear_params *p, static_solution *x)
{
    const double alpha_t = atan(tan(p->pressure_angle) / cos(p->cone_angle));
    const double beta = atan(tan(p->pressure_angle) * sin(p->cone_angle));
    const double r_p = p->module * p->teeth_pinion / 2.0 * cos(alpha_t);
    const double d_p = p->module * p->teeth_pinion;
    const double F0 = p->torque / r_p;
    const double Fa0 = 2.0 * p->torque / d_p * tan(p->pressure_angle) * sin(p->cone_angle) / cos(beta);
    const double b = p->backlash / 2.0, h_y = b * cos(beta), h_z = b * sin(beta);
    const double b_b = p->bearing_clearance;
    x->delta_y = h_y + F0 / (p->mesh_k * cos(beta));
    x->q[Q_YP] = -b_b - F0 / p->bearing_k_radial;
    x->q[Q_YG] = b_b + F0 / p->bearing_k_radial;
    x->q[Q_X] = x->delta_y - x->q[Q_YP] + x->q[Q_YG];
    x->delta_z = h_z + Fa0 / (p->mesh_k * sin(beta));
    const double dz = x->delta_z + x->delta_y * tan(beta);
    x->q[Q_ZP] = dz / 2.0;
    x->q[Q_ZG] = -dz / 2.0;
    /* the sides assumed above */
    assert_true(x->delta_y > h_y);
    assert_true(x->delta_z > h_z);
    assert_true(x->q[Q_YP] < -b_b && x->q[Q_YG] > b_b);
    assert_true(fabs(x->q[Q_ZP]) < b_b && fabs(x->q[Q_ZG]) < b_b);
}

static void run(gs_config *cfg, double record_from, double t_end, job_output *out)
{
    char err[512];
    cfg->run.record_from = record_from;
    cfg->run.t_end = t_end;
    cfg->run.record_periods = 0;
    assert_int_equal(config_validate(cfg, err, sizeof err), GS_OK);
    integ_workspace *ws = NULL;
    assert_int_equal(integ_workspace_create(&ws, err, sizeof err), GS_OK);
    job_options jopt = {0};
    gs_status st = job_run(ws, cfg, NULL, &jopt, out);
    integ_workspace_free(ws);
    if (st != GS_OK) fail_msg("job_run: %s", out->message);
}

/* Runs the static case and checks it against the exact deflections; q_final receives the
 * final displacements. */
static void settles_to_static_deflection(int switch_roots, const char *axial_force, double *q_final)
{
    gs_config cfg;
    static_config(&cfg);
    cfg.run.switch_roots = switch_roots;
    assert_int_equal(config_set(&cfg, NULL, "axial_force", axial_force, NULL, 0), GS_OK);
    printf("  switch_roots = %d, axial_force = %s\n", switch_roots, axial_force);
    static_solution ex;
    exact_static(&cfg.model, &ex);

    /* 1: the whole run from rest — the axial bearings must never have touched, which
     * the invariant z_p + z_g = 0 relies on */
    job_output out;
    run(&cfg, 0.0, 0.2, &out);
    const double b_b = cfg.model.bearing_clearance;
    for (int c = OBS_ZP; c <= OBS_ZG; c += 2) {
        printf("  %s over the whole run: %.4g .. %.4g um (clearance %.4g um)\n", observe_channel_names[c],
               out.obs.stat[c].min * 1e6, out.obs.stat[c].max * 1e6, b_b * 1e6);
        assert_true(out.obs.stat[c].max < b_b && out.obs.stat[c].min > -b_b);
    }
    printf("  %ld steps, %ld switch restarts\n", out.stats.steps, out.stats.switch_restarts);
    /* from q = 0 the transient crosses the bearing clearance (y_p ends beyond −b_b) and
     * closes the backlash; with switch_roots each crossing is a located restart */
    if (switch_roots) assert_true(out.stats.switch_restarts >= 3);
    double err_max = 0;
    for (int i = 0; i < MODEL_DOF; i++) {
        err_max = fmax(err_max, fabs(out.s_final[i] - ex.q[i]) / fabs(ex.q[i]));
        assert_close(out.s_final[i], ex.q[i], 1e-9, 0, observe_channel_names[i]);
        /* at rest: velocities below 1e-9 of the largest deflection per 1/ω_m */
        assert_close(out.s_final[MODEL_DOF + i], 0.0, 0, 1e-9 * fabs(ex.q[Q_X]) * out.model.d.omega_m,
                     "final velocity");
    }
    for (int i = 0; i < MODEL_DOF; i++) q_final[i] = out.s_final[i];
    double dy;
    model_mesh_deflection(&out.model, out.t_final, out.s_final, &dy, NULL);
    assert_close(dy, ex.delta_y, 1e-9, 0, "delta_y");
    job_output_free(&out);

    /* 2: a window at the end: mean = min = max = the static value */
    run(&cfg, 0.15, 0.2, &out);
    for (int c = 0; c < OBS_DISPLACEMENTS; c++) {
        const double v = c == OBS_DELTA_Y ? ex.delta_y : ex.q[c];
        const obs_stat *s = &out.obs.stat[c];
        printf("  %-8s exact %+.9e m  mean %+.3e min %+.3e max %+.3e (rel. error)\n", observe_channel_names[c], v, (s->mean - v) / v, (s->min - v) / v, (s->max - v) / v);
        assert_close(s->mean, v, 1e-9, 0, observe_channel_names[c]);
        /* at rest an explicit adaptive method lets its step grow to the stability limit,
         * so the solution keeps a jitter at the tolerance level (≈ 1e-14 m here): the
         * extrema are held to 1e-9 of the largest deflection, which is also the scale of
         * δ_y's error (δ_y = y_p − y_g + x is a difference of ~40 μm terms) */
        const double scale = fabs(ex.q[Q_X]);
        assert_close(s->min, v, 1e-9, 1e-9 * scale, observe_channel_names[c]);
        assert_close(s->max, v, 1e-9, 1e-9 * scale, observe_channel_names[c]);
        assert_close(s->rms, fabs(v), 1e-9, 0, observe_channel_names[c]);
        err_max = fmax(err_max, fabs(s->mean - v) / fabs(v));
    }
    assert_int_equal(out.obs.regime, REGIME_NO_IMPACT);
    /* max F_y also holds c_m δ̇_y of that jitter (≈ 5e-8 of F_0) */
    assert_close(out.obs.force_ratio, 1.0, 1e-6, 0, "force ratio");
    printf("  STATIC CASE: largest relative error %.3g\n", err_max);
    job_output_free(&out);
}

/* Both forms of F_a settle to the same deflections, to 1e-9 of each other. */
static void both_axial_forces(int switch_roots)
{
    double qs[MODEL_DOF], qd[MODEL_DOF];
    settles_to_static_deflection(switch_roots, "static", qs);
    settles_to_static_deflection(switch_roots, "dynamic", qd);
    double worst = 0;
    for (int i = 0; i < MODEL_DOF; i++) {
        worst = fmax(worst, fabs(qd[i] - qs[i]) / fabs(qs[i]));
        assert_close(qd[i], qs[i], 1e-9, 0, observe_channel_names[i]);
    }
    printf("  STATIC CASE: axial_force = dynamic vs static, largest relative difference %.3g\n", worst);
}

/* both ways of treating the kinks: stepping across them under error control, and
 * locating each switch and restarting there */
static void test_static_stepping_across(void **state) { (void)state; both_axial_forces(0); }
static void test_static_switch_roots(void **state) { (void)state; both_axial_forces(1); }

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_static_stepping_across),
        cmocka_unit_test(test_static_switch_roots),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
