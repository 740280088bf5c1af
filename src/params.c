/* params.c — the key table, value parsing and validation, and MODEL.md §2 geometry.
 *
 * Defaults and sources are those of MODEL.md §7 (paper Tables 1–3, with the page's
 * marked choices for mesh_k, mesh_k_var, mesh_k_shape and axial_force).
 */
#include "params.h"
#include "numtext.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#define DEG (M_PI / 180.0)
#define UM 1e-6
#define MM 1e-3
#define RPM (2.0 * M_PI / 60.0)
#define NO_LIMIT 1e300

static const char *const shape_choices[] = {"harmonic", "rectangular", NULL};
static const char *const axial_force_choices[] = {"static", "dynamic", NULL};
static const char *const method_choices[] = {"erk", "bdf", "rk4", NULL};
static const char *const erk_table_choices[] = {"cash_karp", "dormand_prince", NULL};
static const char *const transient_choices[] = {"fixed", "auto", NULL};
static const char *const poincare_choices[] = {"auto", "mesh", "shaft", NULL};
static const char *const continuation_choices[] = {"none", "up", "down", "both", NULL};
static const char *const hbm_base_choices[] = {"mesh", "shaft", NULL};
static const char *const hbm_jacobian_choices[] = {"analytic", "fd", NULL};
static const char *const hbm_start_choices[] = {"auto", "integrate", NULL};
const char *const hbm_param_names[] = {"speed_rpm", "torque_Nm", "te_um", "mesh_c", "mesh_k", "mesh_k_var",
                                       "backlash_um", "bearing_clearance_um", "bearing_c_radial",
                                       "bearing_c_axial", NULL};

const char *const config_sections[] = {"model", "run", "hbm", "shoot", NULL};

/* every real [model] key, speed first (the default) */
#define SHOOT_MODEL_KEYS "speed_rpm", "torque_Nm", "torque_fluct", "te_um", "backlash_um", "bearing_clearance_um",   \
    "mesh_k", "mesh_k_var", "mesh_c", "bearing_k_radial", "bearing_k_axial", "bearing_c_radial", "bearing_c_axial", \
    "mass_pinion", "mass_gear", "inertia_pinion", "inertia_gear", "module_mm", "pressure_angle_deg",                 \
    "cone_angle_deg", "addendum_coef", "face_width_mm"
const char *const shoot_param_names[] = {SHOOT_MODEL_KEYS, NULL};
const char *const shoot_curve_names[] = {"none", SHOOT_MODEL_KEYS, NULL};
static const char *const shoot_start_choices[] = {"transient", "recurrence", "hbm", NULL};
static const char *const shoot_direction_choices[] = {"both", "up", "down", NULL};

#define MODEL_REAL(name, sym, unit, field, scale, def, lo, lo_open, hi, hi_open, help) \
    {"model", name, sym, unit, KEY_REAL, offsetof(gs_config, model.field), scale, def,  \
     lo, hi, lo_open, hi_open, NULL, help}
#define MODEL_INT(name, sym, field, def, lo, hi, help) \
    {"model", name, sym, "", KEY_INT, offsetof(gs_config, model.field), 1.0, def, lo, hi, 0, 0, NULL, help}
#define RUN_REAL(name, unit, field, scale, def, lo, lo_open, hi, hi_open, help) \
    {"run", name, "", unit, KEY_REAL, offsetof(gs_config, run.field), scale, def,  \
     lo, hi, lo_open, hi_open, NULL, help}
#define RUN_INT(name, field, def, lo, hi, help) \
    {"run", name, "", "", KEY_INT, offsetof(gs_config, run.field), 1.0, def, lo, hi, 0, 0, NULL, help}
#define HBM_INT(name, field, def, lo, hi, help) \
    {"hbm", name, "", "", KEY_INT, offsetof(gs_config, hbm.field), 1.0, def, lo, hi, 0, 0, NULL, help}
#define HBM_REAL(name, field, def, lo, lo_open, hi, hi_open, help) \
    {"hbm", name, "", "", KEY_REAL, offsetof(gs_config, hbm.field), 1.0, def, lo, hi, lo_open, hi_open, NULL, help}
#define HBM_ENUM(name, field, choices, help) \
    {"hbm", name, "", "", KEY_ENUM, offsetof(gs_config, hbm.field), 1.0, 0, 0, 0, 0, 0, choices, help}

#define SHOOT_INT(name, field, def, lo, hi, help) \
    {"shoot", name, "", "", KEY_INT, offsetof(gs_config, shoot.field), 1.0, def, lo, hi, 0, 0, NULL, help}
#define SHOOT_REAL(name, field, def, lo, lo_open, hi, hi_open, help) \
    {"shoot", name, "", "", KEY_REAL, offsetof(gs_config, shoot.field), 1.0, def, lo, hi, lo_open, hi_open, NULL, help}
#define SHOOT_ENUM(name, field, choices, help) \
    {"shoot", name, "", "", KEY_ENUM, offsetof(gs_config, shoot.field), 1.0, 0, 0, 0, 0, 0, choices, help}

static const config_key keys[] = {
    MODEL_INT("teeth_pinion", "z_p", teeth_pinion, 45, 3, 10000, "teeth of the pinion (external, input)"),
    MODEL_INT("teeth_gear", "z_g", teeth_gear, 60, 4, 10000, "teeth of the ring (internal, output); > teeth_pinion"),
    MODEL_REAL("module_mm", "m", "mm", module, MM, 2.5, 0, 1, 1000, 0, "normal module"),
    MODEL_REAL("pressure_angle_deg", "α_n", "deg", pressure_angle, DEG, 20, 0, 1, 45, 1, "normal pressure angle"),
    MODEL_REAL("cone_angle_deg", "δ", "deg", cone_angle, DEG, 5, 0, 0, 45, 1, "cone (machining pitch) angle"),
    MODEL_REAL("addendum_coef", "h_a*", "", addendum_coef, 1.0, 0.55, 0, 0, 2, 0, "addendum coefficient"),
    MODEL_REAL("face_width_mm", "b_w", "mm", face_width, MM, 22.5, 0, 1, 10000, 0, "face width"),
    MODEL_REAL("mass_pinion", "m_p", "kg", mass_pinion, 1.0, 1.345, 0, 1, 1e6, 0, "pinion mass"),
    MODEL_REAL("mass_gear", "m_g", "kg", mass_gear, 1.0, 1.312, 0, 1, 1e6, 0, "ring mass"),
    MODEL_REAL("inertia_pinion", "I_p", "kg m²", inertia_pinion, 1.0, 0.002550, 0, 1, 1e6, 0, "pinion polar moment of inertia"),
    MODEL_REAL("inertia_gear", "I_g", "kg m²", inertia_gear, 1.0, 0.009016, 0, 1, 1e6, 0, "ring polar moment of inertia"),
    MODEL_REAL("bearing_k_radial", "k_y", "N/m", bearing_k_radial, 1.0, 1.364e8, 0, 1, 1e15, 0, "bearing stiffness along the line of action"),
    MODEL_REAL("bearing_k_axial", "k_z", "N/m", bearing_k_axial, 1.0, 7.173e7, 0, 1, 1e15, 0, "bearing axial stiffness"),
    MODEL_REAL("bearing_c_radial", "c_y", "N s/m", bearing_c_radial, 1.0, 2708, 0, 0, 1e12, 0, "bearing damping along the line of action"),
    MODEL_REAL("bearing_c_axial", "c_z", "N s/m", bearing_c_axial, 1.0, 1964, 0, 0, 1e12, 0, "bearing axial damping"),
    MODEL_REAL("bearing_clearance_um", "b_b", "μm", bearing_clearance, UM, 20, 0, 0, 1e5, 0, "bearing clearance, used as the half-clearance of all four bearing springs"),
    MODEL_REAL("mesh_k", "k̄_m", "N/m", mesh_k, 1.0, 3.69e8, 0, 1, 1e15, 0, "mean mesh stiffness"),
    MODEL_REAL("mesh_k_var", "ε_k", "", mesh_k_var, 1.0, 0.15, 0, 0, 1, 1, "relative mesh stiffness variation (harmonic shape)"),
    {"model", "mesh_k_shape", "", "", KEY_ENUM, offsetof(gs_config, model.mesh_k_shape), 1.0, 0, 0, 0, 0, 0,
     shape_choices, "mesh stiffness shape: harmonic or rectangular (1↔2 tooth pairs)"},
    {"model", "axial_force", "", "", KEY_ENUM, offsetof(gs_config, model.axial_force), 1.0, 0, 0, 0, 0, 0,
     axial_force_choices, "cone-angle thrust F_a: static (the paper's formula, from the input torque) or dynamic (from the tooth force F_y)"},
    MODEL_REAL("mesh_c", "c_m", "N s/m", mesh_c, 1.0, 2595.6, 0, 0, 1e12, 0, "mesh damping"),
    MODEL_REAL("backlash_um", "2b", "μm", backlash, UM, 10, 0, 0, 1e5, 0, "total tooth backlash (half is used)"),
    MODEL_REAL("te_um", "e_r", "μm", te, UM, 20, 0, 0, 1e5, 0, "transmission error amplitude"),
    MODEL_REAL("speed_rpm", "n", "r/min", speed, RPM, 1000, 0, 1, 1e6, 0, "pinion speed"),
    MODEL_REAL("torque_Nm", "T_at", "N m", torque, 1.0, 10, 0, 0, 1e7, 0, "mean input torque"),
    MODEL_REAL("torque_fluct", "τ", "", torque_fluct, 1.0, 0.05, 0, 0, 10, 0, "torque fluctuation T_f / T_at"),

    {"run", "method", "", "", KEY_ENUM, offsetof(gs_config, run.method), 1.0, 0, 0, 0, 0, 0,
     method_choices, "integrator: erk (ARKODE ERKStep, adaptive), bdf (CVODE), rk4 (fixed step)"},
    {"run", "erk_table", "", "", KEY_ENUM, offsetof(gs_config, run.erk_table), 1.0, 0, 0, 0, 0, 0,
     erk_table_choices, "Butcher table of method = erk: cash_karp or dormand_prince, both 5(4)"},
    RUN_REAL("rtol", "", rtol, 1.0, 1e-8, 1e-14, 0, 1e-2, 0, "relative tolerance (erk, bdf)"),
    RUN_REAL("atol_um", "μm", atol, UM, 0, 0, 0, 1e3, 0,
             "absolute tolerance of displacements (velocities atol·ω_m); 0: rtol × each coordinate's linear response size"),
    RUN_REAL("t_end", "s", t_end, 1.0, 3.0, 0, 1, 1e6, 0, "end of the integration (from rest at t = 0)"),
    RUN_REAL("record_from", "s", record_from, 1.0, 2.95, 0, 0, 1e6, 0, "start of the recording window"),
    RUN_REAL("transient_periods", "periods", transient_periods, 1.0, 0, 0, 0, 1e9, 0,
             "transient in common periods (used when record_periods > 0)"),
    RUN_REAL("record_periods", "periods", record_periods, 1.0, 0, 0, 0, 1e9, 0,
             "window in common periods; 0 = use t_end and record_from"),
    RUN_INT("samples_per_period", samples_per_period, 64, 4, 100000, "output samples per mesh period in the window"),
    RUN_INT("rk4_steps_per_period", rk4_steps_per_period, 256, 1, 10000000, "steps per mesh period of method = rk4"),
    RUN_REAL("max_steps", "", max_steps, 1.0, 1e8, 1, 0, 1e12, 0, "step limit of one integration"),
    {"run", "switch_roots", "", "", KEY_BOOL, offsetof(gs_config, run.switch_roots), 1.0, 0, 0, 1, 0, 0, NULL,
     "locate each clearance switch and restart the step there (erk, bdf); off: step across, faster"},
    {"run", "transient", "", "", KEY_ENUM, offsetof(gs_config, run.transient), 1.0, 0, 0, 0, 0, 0,
     transient_choices, "fixed: the window given; auto: record as soon as the stroboscopic map repeats"},
    {"run", "poincare", "", "", KEY_ENUM, offsetof(gs_config, run.poincare), 1.0, 0, 0, 0, 0, 0,
     poincare_choices, "stroboscopic period: auto (common period of all excitations), mesh or shaft"},
    {"run", "continuation", "", "", KEY_ENUM, offsetof(gs_config, run.continuation), 1.0, 0, 0, 0, 0, 0,
     continuation_choices, "sweeps: start each job from the previous one's final state along the first axis"},
    RUN_REAL("settle_min_periods", "periods", settle_min_periods, 1.0, 2, 0, 0, 1e9, 0,
             "transient = auto: the window starts no earlier than this many stroboscopic periods"),
    RUN_REAL("settle_tol", "", settle_tol, 1.0, 1e-3, 0, 1, 1, 0,
             "repeat tolerance of the stroboscopic map relative to the response size (transient = auto, period)"),
    RUN_REAL("aperiodic_periods", "periods", aperiodic_periods, 1.0, 32, 0, 0, 1e9, 0,
             "transient = auto: window of a job that does not repeat (the aperiodic verdict or t_end), in common "
             "periods, at least record_periods (0: record_periods)"),
    RUN_REAL("aperiodic_rtol", "", aperiodic_rtol, 1.0, 3e-6, 0, 0, 1e-2, 0,
             "transient = auto: relative tolerance of that window after the aperiodic verdict or the λ₁ test (not "
             "the cap's), at least rtol (0: rtol): its statistics, not one trajectory, are the result"),
    RUN_INT("lyapunov", lyapunov, 0, 0, 10,
            "the k largest Lyapunov exponents, continued from the job's end (or ending a long transient), and the "
            "dynamics verdict (0: none; run's default is 1, sim's 0; MODEL.md §11)"),
    RUN_REAL("lyapunov_periods", "periods", lyapunov_periods, 1.0, 10, 2, 0, 1e9, 0,
             "stroboscopic periods the exponents are averaged over at least (lyapunov > 0)"),
    RUN_REAL("lyapunov_min_s", "s", lyapunov_min_s, 1.0, 0.1, 0, 0, 1e6, 0,
             "the exponents' averaging lasts this long at least, in whole stroboscopic periods"),
    RUN_REAL("lyapunov_max_s", "s", lyapunov_max_s, 1.0, 0.5, 0, 0, 1e6, 0,
             "... and goes on until lambda_1's standard error is within its target, at most this long (or the minimum)"),
    RUN_REAL("lyapunov_err_abs", "1/s", lyapunov_err_abs, 1.0, 1.0, 0, 0, 1e9, 0,
             "the target of lambda_1's standard error: at most max(lyapunov_err_abs, lyapunov_err_rel |lambda_1|)"),
    RUN_REAL("lyapunov_err_rel", "", lyapunov_err_rel, 1.0, 0.1, 0, 0, 1, 0,
             "the relative part of that target (both 0: the minimum length only)"),
    RUN_REAL("lyapunov_rtol", "", lyapunov_rtol, 1.0, 1e-6, 0, 0, 1e-2, 0,
             "relative tolerance of the exponents' integration, at least rtol (0: rtol)"),

    /* [hbm]: harmonic balance (include/hbm.h) */
    HBM_INT("harmonics", harmonics, 16, 1, 10000,
            "harmonics H of the base frequency (16: p2p within a few 1e-4 of long integrations on the mesh base)"),
    HBM_INT("samples", samples, 0, 0, 1 << 24, "AFT time points per period (≥ 2H+1); 0 = smallest power of two ≥ 8H"),
    HBM_INT("subharmonic", subharmonic, 1, 1, 16, "base frequency ω_m / subharmonic (2: period-2 branches)"),
    HBM_ENUM("base", base, hbm_base_choices, "base frequency: mesh (ω_m / subharmonic) or shaft (Ω, needed with torque_fluct ≠ 0)"),
    {"hbm", "param", "", "", KEY_ENUM, offsetof(gs_config, hbm.param), 1.0, 0, 0, 0, 0, 0, hbm_param_names,
     "continuation parameter (a [model] key)"},
    HBM_REAL("from", from, NAN, -1e300, 0, 1e300, 0, "start of the continuation range, user unit of param (nan: one point)"),
    HBM_REAL("to", to, NAN, -1e300, 0, 1e300, 0, "end of the continuation range, user unit of param"),
    HBM_REAL("step", step, 0, 0, 0, 1e300, 0,
             "first continuation step in param (0: 1/100 of the range); steps adapt between 1/64 and 2 times it, "
             "finest where the largest Floquet multiplier nears 1"),
    HBM_INT("max_points", max_points, 2000, 1, 100000000, "continuation points at most"),
    {"hbm", "linearize", "", "", KEY_BOOL, offsetof(gs_config, hbm.linearize), 1.0, 0, 0, 1, 0, 0, NULL,
     "clearances closed and mean mesh stiffness (the study's linear curve)"},
    HBM_ENUM("jacobian", jacobian, hbm_jacobian_choices, "Newton Jacobian: analytic or fd (central differences)"),
    HBM_REAL("tol", tol, 1e-10, 0, 1, 1, 0, "Newton tolerance: residual in units of the force of 1 μm mesh deflection"),
    HBM_ENUM("start", start, hbm_start_choices,
             "first point from: auto (linear solution, then an e_r homotopy, then integration) or integrate ([run] settings)"),

    /* [shoot]: periodic orbits by shooting, their continuation and bifurcations (include/shoot.h) */
    SHOOT_INT("period", period, 1, 1, 64, "the orbit's period p in common periods (mesh at τ = 0, else shaft)"),
    SHOOT_INT("segments", segments, 0, 0, 4096,
              "multiple shooting: segments per period (0: one per ≤ 5 mesh periods, at least one per common period)"),
    SHOOT_ENUM("param", param, shoot_param_names, "continuation parameter: any real [model] key"),
    SHOOT_REAL("from", from, NAN, -1e300, 0, 1e300, 0,
               "lower bound of the continuation, user unit of param (nan: one orbit at the [model] value)"),
    SHOOT_REAL("to", to, NAN, -1e300, 0, 1e300, 0, "upper bound of the continuation, user unit of param"),
    SHOOT_ENUM("direction", direction, shoot_direction_choices,
               "from the [model] value of param: both ways, up or down to the bounds"),
    SHOOT_REAL("step", step, 0, 0, 0, 1e300, 0,
               "first continuation step in param (0: 1/100 of the range); it adapts between 1/64 and 2 times it"),
    SHOOT_INT("max_points", max_points, 2000, 1, 100000000, "points per direction of a branch at most"),
    SHOOT_REAL("locate_tol", locate_tol, 0, 0, 0, 1e300, 0,
               "bifurcations located to this, user unit of param (0: 1e-6 of the range)"),
    SHOOT_REAL("rtol", rtol, 1e-10, 1e-14, 0, 1e-4, 0, "relative tolerance of the period map and its monodromy"),
    SHOOT_REAL("tol", tol, 1e-7, 0, 1, 1, 0, "Newton tolerance: residual over each state's linear response size"),
    SHOOT_INT("max_iters", max_iters, 20, 1, 1000, "Newton iterations per orbit at most"),
    SHOOT_ENUM("start", start, shoot_start_choices,
               "first orbit from: transient ([run] protocol from rest), recurrence (a close return after it) or hbm"),
    SHOOT_INT("recurrence_periods", recurrence_periods, 400, 2, 1000000, "start = recurrence: common periods searched"),
    SHOOT_INT("doublings", doublings, 0, 0, 8, "branch switching: follow the period-2p branch of each doubling, this many levels"),
    SHOOT_ENUM("curve_param", curve_param, shoot_curve_names,
               "bifurcation curves: the second parameter, any real [model] key (none: one continuation)"),
    SHOOT_REAL("curve_from", curve_from, NAN, -1e300, 0, 1e300, 0, "first value of curve_param, its user unit"),
    SHOOT_REAL("curve_to", curve_to, NAN, -1e300, 0, 1e300, 0, "last value of curve_param"),
    SHOOT_REAL("curve_step", curve_step, 0, 0, 0, 1e300, 0, "spacing of curve_param's values (turns are refined between them)"),
    SHOOT_INT("curve_refine", curve_refine, 3, 0, 10, "bisections in curve_param of each place where a curve turns"),
};

int config_is_section(const char *section)
{
    for (int i = 0; config_sections[i]; i++)
        if (!strcmp(section, config_sections[i])) return 1;
    return 0;
}

size_t config_key_count(void) { return sizeof keys / sizeof keys[0]; }

const config_key *config_key_at(size_t i) { return i < config_key_count() ? &keys[i] : NULL; }

const config_key *config_find(const char *section, const char *name)
{
    for (size_t i = 0; i < config_key_count(); i++)
        if (strcmp(keys[i].name, name) == 0 && (!section || strcmp(keys[i].section, section) == 0))
            return &keys[i];
    return NULL;
}

/* Optimal-string-alignment distance of a and b (case-insensitive), capped at 99. */
static int edit_distance(const char *a, const char *b)
{
    const size_t na = strlen(a), nb = strlen(b);
    if (na > 62 || nb > 62) return 99;
    int d[64][64];
    for (size_t i = 0; i <= na; i++) d[i][0] = (int)i;
    for (size_t j = 0; j <= nb; j++) d[0][j] = (int)j;
    for (size_t i = 1; i <= na; i++)
        for (size_t j = 1; j <= nb; j++) {
            const int same = tolower((unsigned char)a[i - 1]) == tolower((unsigned char)b[j - 1]);
            int v = d[i - 1][j - 1] + !same;
            if (d[i - 1][j] + 1 < v) v = d[i - 1][j] + 1;
            if (d[i][j - 1] + 1 < v) v = d[i][j - 1] + 1;
            if (i > 1 && j > 1 && tolower((unsigned char)a[i - 1]) == tolower((unsigned char)b[j - 2]) &&
                tolower((unsigned char)a[i - 2]) == tolower((unsigned char)b[j - 1]) && d[i - 2][j - 2] + 1 < v)
                v = d[i - 2][j - 2] + 1;
            d[i][j] = v;
        }
    return d[na][nb];
}

const char *config_suggest(const char *name, const char *const *words)
{
    const char *best = NULL;
    int best_d = 99;
    const size_t n = words ? 0 : config_key_count();
    for (size_t i = 0; words ? words[i] != NULL : i < n; i++) {
        const char *w = words ? words[i] : keys[i].name;
        const int dist = edit_distance(name, w);
        if (dist < best_d) best_d = dist, best = w;
    }
    const int limit = (int)strlen(name) / 3 > 2 ? (int)strlen(name) / 3 : 2;
    return best && best_d > 0 && best_d <= limit ? best : NULL;
}

static void *field_ptr(gs_config *c, const config_key *k) { return (char *)c + k->offset; }
static const void *field_cptr(const gs_config *c, const config_key *k) { return (const char *)c + k->offset; }

static void store_user_value(gs_config *c, const config_key *k, double v)
{
    if (k->type == KEY_REAL)
        *(double *)field_ptr(c, k) = v * k->scale;
    else
        *(int *)field_ptr(c, k) = (int)v;
}

void config_defaults_sweep(gs_config *c)
{
    config_defaults(c);
    c->run.lyapunov = 1;
}

void config_defaults(gs_config *c)
{
    memset(c, 0, sizeof *c);
    for (size_t i = 0; i < config_key_count(); i++)
        store_user_value(c, &keys[i], keys[i].def);
}

double config_get_stored(const gs_config *c, const config_key *k)
{
    if (k->type == KEY_REAL) return *(const double *)field_cptr(c, k);
    return *(const int *)field_cptr(c, k);
}

double config_get_user(const gs_config *c, const config_key *k)
{
    if (k->type == KEY_REAL)
        return *(const double *)field_cptr(c, k) / k->scale;
    return *(const int *)field_cptr(c, k);
}

void config_format(const gs_config *c, const config_key *k, char *buf, size_t n)
{
    double v = config_get_user(c, k);
    if (k->type == KEY_ENUM)
        snprintf(buf, n, "%s", k->choices[(int)v]);
    else if (k->type == KEY_BOOL)
        snprintf(buf, n, "%s", v != 0 ? "true" : "false");
    else {
        /* the shortest text from 10 digits on that configures the value held: a value given
         * with more digits (an axis, --set) is shown as it runs */
        const double held = config_get_stored(c, k);
        for (int p = 10; p <= 17; p++) {
            snprintf(buf, n, "%.*g", p, v);
            if (k->type != KEY_REAL || strtod(buf, NULL) * k->scale == held) break;
        }
    }
}

/* Strict number parse: the whole string (modulo surrounding blanks) must be one finite number. */
static int parse_number(const char *s, double *out)
{
    char *end;
    while (*s == ' ' || *s == '\t') s++;
    if (*s == '\0') return -1;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s) return -1;
    while (*end == ' ' || *end == '\t' || *end == '\r' || *end == '\n') end++;
    if (*end != '\0') return -1;
    if (!isfinite(v) || errno == ERANGE) return -2;
    *out = v;
    return 0;
}

static void format_range(const config_key *k, char *buf, size_t n)
{
    if (k->type == KEY_ENUM || k->type == KEY_BOOL) {
        snprintf(buf, n, "-");
        return;
    }
    snprintf(buf, n, "%s%.6g, %.6g%s", k->min_open ? "(" : "[", k->min, k->max, k->max_open ? ")" : "]");
}

gs_status config_set(gs_config *c, const char *section, const char *name,
                     const char *value, char *err, size_t errlen)
{
    const config_key *k = config_find(section, name);
    if (!k) {
        if (section && config_find(NULL, name))
            return gs_fail(err, errlen, GS_ERR_INPUT, "%s: belongs to section [%s], not [%s]",
                           name, config_find(NULL, name)->section, section);
    {
        const char *near = config_suggest(name, NULL);
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: unknown parameter%s%s%s", name, near ? "; did you mean " : "",
                       near ? near : "", near ? "?" : "");
    }
    }
    if (k->type == KEY_ENUM || k->type == KEY_BOOL) {
        char word[64];
        size_t len = 0;
        while (*value == ' ' || *value == '\t') value++;
        while (value[len] && value[len] != ' ' && value[len] != '\t' && value[len] != '\r' && len + 1 < sizeof word) {
            word[len] = value[len];
            len++;
        }
        word[len] = '\0';
        if (k->type == KEY_BOOL) {
            if (!strcasecmp(word, "true") || !strcmp(word, "1") || !strcasecmp(word, "yes") || !strcasecmp(word, "on"))
                store_user_value(c, k, 1);
            else if (!strcasecmp(word, "false") || !strcmp(word, "0") || !strcasecmp(word, "no") || !strcasecmp(word, "off"))
                store_user_value(c, k, 0);
            else
                return gs_fail(err, errlen, GS_ERR_INPUT, "%s: '%s' is not true or false", name, value);
            return GS_OK;
        }
        for (int i = 0; k->choices[i]; i++)
            if (strcmp(word, k->choices[i]) == 0) {
                store_user_value(c, k, i);
                return GS_OK;
            }
        char list[256] = "";
        for (int i = 0; k->choices[i]; i++) {
            strncat(list, i ? ", " : "", sizeof list - strlen(list) - 1);
            strncat(list, k->choices[i], sizeof list - strlen(list) - 1);
        }
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: '%s' is not one of %s", name, value, list);
    }

    double v;
    if (k->type == KEY_INT) {
        /* a count: read by the one parser of whole numbers, refused as written past its range */
        uint64_t n;
        const numtext_result r = numtext_whole(value, (uint64_t)k->min, (uint64_t)k->max, &n);
        char range[80];
        format_range(k, range, sizeof range);
        if (r == NUMTEXT_NOT_NUMBER)
            return gs_fail(err, errlen, GS_ERR_INPUT, "%s: '%s' is not a number", name, value);
        if (r == NUMTEXT_NOT_WHOLE) return gs_fail(err, errlen, GS_ERR_INPUT, "%s: %s is not a whole number", name, value);
        if (r != NUMTEXT_OK) return gs_fail(err, errlen, GS_ERR_INPUT, "%s: %s is out of range %s", name, value, range);
        store_user_value(c, k, (double)n);
        return GS_OK;
    }
    int rc = parse_number(value, &v);
    if (rc == -1)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: '%s' is not a number%s%s%s", name, value,
                       k->unit[0] ? " (unit: " : "", k->unit, k->unit[0] ? ")" : "");
    if (rc == -2)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: '%s' is not finite", name, value);
    char range[80];
    format_range(k, range, sizeof range);
    if ((k->min_open ? v <= k->min : v < k->min) || (k->max_open ? v >= k->max : v > k->max))
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: %.10g%s%s is out of range %s", name, v,
                       k->unit[0] ? " " : "", k->unit, range);
    store_user_value(c, k, v);
    return GS_OK;
}

static gs_status check_lengths(const run_options *r, const gear_derived *d, char *err, size_t errlen);

gs_status config_validate(const gs_config *c, char *err, size_t errlen)
{
    const gear_params *p = &c->model;
    const run_options *r = &c->run;
    if (p->teeth_gear <= p->teeth_pinion)
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "teeth_gear: %d must exceed teeth_pinion = %d for an internal pair",
                       p->teeth_gear, p->teeth_pinion);
    if (r->transient == TRANSIENT_AUTO && !(r->record_periods > 0))
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "record_periods: transient = auto needs the window in common periods (record_periods > 0)");
    if (r->aperiodic_periods != floor(r->aperiodic_periods))
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "aperiodic_periods: %.10g is not a whole number of common periods", r->aperiodic_periods);
    if (r->record_periods > 0) {
        /* the window is given in periods; t_end and record_from are ignored */
    } else if (r->record_from >= r->t_end) {
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "record_from: %.10g s must be before t_end = %.10g s", r->record_from, r->t_end);
    }
    gear_derived d;
    gs_status st = params_derive(p, &d, err, errlen);
    return st == GS_OK ? check_lengths(r, &d, err, errlen) : st;
}

/* The windows a job may record and the least it integrates (job.h's plan, MODEL.md §8):
 * transient = fixed, the window of run_window; auto, a window of record_periods from the
 * first common period after settle_min_periods stroboscopic periods at the earliest, or of
 * aperiodic_periods after the verdict.  *key: the key that makes the longest window. */
typedef struct {
    double window;          /* s: the longest window */
    const char *window_key;
    double least_end;       /* s: the integration runs at least to here */
    const char *end_key;
} run_extent;

static run_extent extent_of(const run_options *r, const gear_derived *d)
{
    run_extent e;
    const double T_c = d->common_period;
    if (r->transient == TRANSIENT_AUTO) {
        const double W_rec = r->record_periods * T_c, W_ap = fmax(r->record_periods, r->aperiodic_periods) * T_c;
        const double start = ceil(r->settle_min_periods * run_poincare_period(r, d) / T_c - 1e-9) * T_c;
        e.window = fmax(W_rec, W_ap);
        e.window_key = W_ap > W_rec ? "aperiodic_periods" : "record_periods";
        e.least_end = start + W_rec;
        e.end_key = start > W_rec ? "settle_min_periods" : "record_periods";
        return e;
    }
    double t_from, t_to;
    run_window(r, d, &t_from, &t_to);
    e.window = t_to - t_from;
    e.least_end = t_to;
    if (r->record_periods > 0) {
        e.window_key = "record_periods";
        e.end_key = r->transient_periods > r->record_periods ? "transient_periods" : "record_periods";
    } else {
        e.window_key = e.end_key = "t_end"; /* the window is record_from … t_end */
    }
    return e;
}

/* What a job allocates and runs, against its limits, before anything runs: the window's
 * stroboscopic points (kept in memory and in the journal record), the integration (one step
 * per mesh period at the least, whatever the method, against max_steps) and the Lyapunov
 * exponents' renormalisation intervals (one step each at the least). */
static gs_status check_lengths(const run_options *r, const gear_derived *d, char *err, size_t errlen)
{
    const run_extent e = extent_of(r, d);
    const double T_s = run_poincare_period(r, d), T_m = d->mesh_period;
    const double points = floor(e.window / T_s + 1e-9) + 1;
    if (points > RUN_MAX_POINCARE)
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "%s: a window of %.6g s holds %.0f stroboscopic points (one per %.6g s), more than the %d a job "
                       "keeps: shorten the window", e.window_key, e.window, points, T_s, RUN_MAX_POINCARE);
    const double periods = e.least_end / T_m;
    if (periods > r->max_steps)
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "%s: the integration runs to t = %.6g s at least, %.0f mesh periods of at least one step each: "
                       "more than max_steps = %.10g (shorten it, or raise max_steps)", e.end_key, e.least_end, periods,
                       r->max_steps);
    if (r->lyapunov > 0) {
        /* lyapunov.c renormalises every mesh period, over one stroboscopic period to align
         * and at most max(lyapunov_periods, lyapunov_min_s, lyapunov_max_s) of them */
        const double longest = fmax(r->lyapunov_periods, ceil(fmax(r->lyapunov_min_s, r->lyapunov_max_s) / T_s - 1e-9));
        const double intervals = (longest + 1) * round(T_s / T_m);
        if (intervals > r->max_steps)
            return gs_fail(err, errlen, GS_ERR_INPUT,
                           "lyapunov_periods: up to %.10g stroboscopic periods (lyapunov_periods, lyapunov_min_s, "
                           "lyapunov_max_s) are %.0f mesh periods renormalised one by one, of at least one step each: "
                           "more than max_steps = %.10g (shorten them, or raise max_steps)",
                           longest, intervals, r->max_steps);
    }
    return GS_OK;
}

gs_status config_check_timeseries(const gs_config *c, char *err, size_t errlen)
{
    gear_derived d;
    gs_status st = params_derive(&c->model, &d, err, errlen);
    if (st != GS_OK) return st;
    const run_extent e = extent_of(&c->run, &d);
    const double samples = floor(e.window / (d.mesh_period / c->run.samples_per_period) + 1e-9);
    if (samples > RUN_MAX_SAMPLES)
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "%s: a window of %.6g s at samples_per_period = %d holds %.0f time-history samples, more than "
                       "the %d a job keeps: shorten the window or lower samples_per_period", e.window_key, e.window,
                       c->run.samples_per_period, samples, RUN_MAX_SAMPLES);
    return GS_OK;
}

/* MODEL.md §2 (geometry), §3 (periods), §4 (clearances). */
gs_status params_derive(const gear_params *p, gear_derived *d, char *err, size_t errlen)
{
    memset(d, 0, sizeof *d);
    const double m = p->module;
    d->alpha_t = atan(tan(p->pressure_angle) / cos(p->cone_angle));
    d->beta = atan(tan(p->pressure_angle) * sin(p->cone_angle));
    d->R_p = m * p->teeth_pinion / 2.0;
    d->R_g = m * p->teeth_gear / 2.0;
    d->d_p = 2.0 * d->R_p;
    /* choice of MODEL.md §2: the lever arms are the base radii (line of action tangent to them) */
    d->r_p = d->R_p * cos(d->alpha_t);
    d->r_g = d->R_g * cos(d->alpha_t);
    d->m_e = 1.0 / (d->r_p * d->r_p / p->inertia_pinion + d->r_g * d->r_g / p->inertia_gear);

    /* contact ratio of the internal pair at the standard centre distance */
    const double a = m * (p->teeth_gear - p->teeth_pinion) / 2.0;
    const double r_ap = d->R_p + p->addendum_coef * m;
    const double r_ag = d->R_g - p->addendum_coef * m;
    if (r_ag <= d->r_g)
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "addendum_coef: the ring's tip circle (%.6g mm) lies inside its base circle (%.6g mm)",
                       r_ag * 1e3, d->r_g * 1e3);
    d->eps_alpha = (sqrt(r_ap * r_ap - d->r_p * d->r_p) - sqrt(r_ag * r_ag - d->r_g * d->r_g) +
                    a * sin(d->alpha_t)) / (M_PI * m * cos(d->alpha_t));
    if (!(d->eps_alpha > 0))
        return gs_fail(err, errlen, GS_ERR_INPUT, "addendum_coef: the contact ratio %.6g is not positive",
                       d->eps_alpha);
    if (p->mesh_k_shape == MESH_K_RECTANGULAR && (d->eps_alpha < 1.0 || d->eps_alpha >= 2.0))
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "mesh_k_shape: rectangular needs a contact ratio in [1, 2), this pair has %.6g",
                       d->eps_alpha);

    d->Omega = p->speed;
    d->omega_m = p->teeth_pinion * p->speed;
    d->mesh_period = 2.0 * M_PI / d->omega_m;
    d->shaft_period = 2.0 * M_PI / d->Omega;
    /* ω_m = z_p Ω exactly, so the shaft period is a whole number of mesh periods */
    d->common_period = p->torque_fluct != 0.0 ? d->shaft_period : d->mesh_period;
    const double b = p->backlash / 2.0;
    d->h_y = b * cos(d->beta);
    d->h_z = b * sin(d->beta);
    d->b_b = p->bearing_clearance;
    d->F0 = p->torque / d->r_p;
    return GS_OK;
}

double run_poincare_period(const run_options *r, const gear_derived *d)
{
    switch (r->poincare) {
    case POINCARE_MESH: return d->mesh_period;
    case POINCARE_SHAFT: return d->shaft_period;
    default: return d->common_period;
    }
}

void run_window(const run_options *r, const gear_derived *d, double *t_from, double *t_to)
{
    if (r->record_periods > 0) {
        *t_from = r->transient_periods * d->common_period;
        *t_to = *t_from + r->record_periods * d->common_period;
    } else {
        *t_from = r->record_from;
        *t_to = r->t_end;
    }
}
