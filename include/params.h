/* params.h — the model's parameters (MODEL.md §7), the run keys, and the derived
 * geometry of MODEL.md §2.
 *
 * Every user-facing key lives in one table (name, section, unit, default, range, help).
 * Values are held in SI inside gs_config; the table's `scale` converts the user's unit
 * (μm, mm, deg, r/min) to SI.  The table drives INI parsing, --set, validation, the
 * `params` listing and sweeps/README.md's parameter table, so none of them can drift.
 */
#ifndef GS_PARAMS_H
#define GS_PARAMS_H

#include <stddef.h>
#include <stdio.h>

#include "status.h"

typedef enum { MESH_K_HARMONIC = 0, MESH_K_RECTANGULAR = 1 } mesh_k_shape;
/* MODEL.md §3: the cone-angle thrust from the input torque or from the dynamic F_y */
typedef enum { AXIAL_FORCE_STATIC = 0, AXIAL_FORCE_DYNAMIC = 1 } axial_force_mode;
typedef enum { METHOD_ERK = 0, METHOD_BDF = 1, METHOD_RK4 = 2 } integ_method;
typedef enum { ERK_TABLE_CASH_KARP = 0, ERK_TABLE_DORMAND_PRINCE = 1 } erk_table;
typedef enum { TRANSIENT_FIXED = 0, TRANSIENT_AUTO = 1 } transient_mode;
typedef enum { POINCARE_AUTO = 0, POINCARE_MESH = 1, POINCARE_SHAFT = 2 } poincare_mode;
typedef enum { CONTINUATION_NONE = 0, CONTINUATION_UP = 1, CONTINUATION_DOWN = 2, CONTINUATION_BOTH = 3 } continuation_mode;

/* Model parameters, SI (m, kg, s, N, rad). Names follow MODEL.md §7. */
typedef struct {
    int teeth_pinion;          /* z_p */
    int teeth_gear;            /* z_g (internal ring) */
    double module;             /* m, metres */
    double pressure_angle;     /* α_n, rad */
    double cone_angle;         /* δ, rad */
    double addendum_coef;      /* h_a* */
    double face_width;         /* b_w, m */
    double mass_pinion;        /* m_p, kg */
    double mass_gear;          /* m_g, kg */
    double inertia_pinion;     /* I_p, kg m² */
    double inertia_gear;       /* I_g, kg m² */
    double bearing_k_radial;   /* k_y, N/m */
    double bearing_k_axial;    /* k_z, N/m */
    double bearing_c_radial;   /* c_y, N s/m */
    double bearing_c_axial;    /* c_z, N s/m */
    double bearing_clearance;  /* b_b, m (half-clearance of each bearing spring) */
    double mesh_k;             /* k̄_m, N/m */
    double mesh_k_var;         /* ε_k */
    int mesh_k_shape;          /* mesh_k_shape */
    int axial_force;           /* axial_force_mode */
    double mesh_c;             /* c_m, N s/m */
    double backlash;           /* 2b, m (total) */
    double te;                 /* e_r, m */
    double speed;              /* Ω = 2π n/60, rad/s */
    double torque;             /* T_at, N m */
    double torque_fluct;       /* τ */
} gear_params;

/* Protocol and solver keys of the [run] section. */
typedef struct {
    int method;                /* integ_method */
    double rtol;
    double atol;               /* m; > 0: every displacement's (velocities atol·ω_m), 0: per state (tolerance.h) */
    double t_end;              /* s */
    double record_from;        /* s */
    double transient_periods;  /* common periods before the window (used if record_periods > 0) */
    double record_periods;     /* common periods in the window; 0 = use t_end/record_from */
    int samples_per_period;    /* output samples per mesh period in the window */
    int rk4_steps_per_period;  /* fixed RK4 steps per mesh period */
    double max_steps;          /* integrator step limit per job */
    int switch_roots;          /* locate clearance switches and restart there (0/1) */
    /* the sweep engine: where the window starts (job.h, settle.h), the stroboscope, and
     * continuation, which hands each job's final state on (MODEL.md §6) */
    int transient;             /* transient_mode */
    int poincare;              /* poincare_mode: stroboscopic period */
    int continuation;          /* continuation_mode along the first sweep axis */
    double settle_min_periods; /* transient = auto: earliest window start, in stroboscopic periods */
    double settle_tol;         /* transient = auto: repeat tolerance, relative to the response size */
    int erk_table;             /* erk_table: Butcher table of method = erk (integ.h) */
    double aperiodic_periods;  /* transient = auto: window of a job that does not repeat, common periods */
    double aperiodic_rtol;     /* its relative tolerance (at least rtol; 0: rtol) */
    int lyapunov;              /* k largest Lyapunov exponents after the job (0: none) */
    double lyapunov_periods;   /* their averaging length at least, stroboscopic periods */
    double lyapunov_min_s, lyapunov_max_s; /* ... at least, at most (s) */
    double lyapunov_err_abs, lyapunov_err_rel; /* the target of λ₁'s standard error (1/s, relative) */
    double lyapunov_rtol;      /* their integration's relative tolerance (at least rtol; 0: rtol) */
} run_options;

/* Keys of the [hbm] section (harmonic balance, include/hbm.h). */
typedef enum { HBM_BASE_MESH = 0, HBM_BASE_SHAFT = 1 } hbm_base_mode;
typedef enum { HBM_JAC_ANALYTIC = 0, HBM_JAC_FD = 1 } hbm_jacobian_mode;
typedef enum { HBM_START_AUTO = 0, HBM_START_INTEGRATE = 1 } hbm_start_mode;
typedef struct {
    int harmonics;             /* H */
    int samples;               /* AFT time points per period; 0 = smallest power of two ≥ 8H */
    int subharmonic;           /* base = ω_m / subharmonic (base = mesh) */
    int base;                  /* hbm_base_mode */
    int param;                 /* continuation parameter: index into hbm_param_names */
    double from, to;           /* range of param, its user unit; NaN = no range (one point) */
    double step;               /* first arc-length step, user units of param */
    int max_points;            /* continuation points at most */
    int linearize;             /* clearances closed, mean stiffness (the study's Section 4 variant) */
    int jacobian;              /* hbm_jacobian_mode */
    double tol;                /* Newton tolerance on the scaled residual */
    int start;                 /* hbm_start_mode: the first point's starting guess */
} hbm_options;
/* The [model] keys `param` can name (NULL-terminated). */
extern const char *const hbm_param_names[];

/* Keys of the [shoot] section (periodic orbits by shooting and their continuation:
 * include/shoot.h, continuation.h, branches.h, bifcurves.h). */
typedef enum { SHOOT_START_TRANSIENT = 0, SHOOT_START_RECURRENCE = 1, SHOOT_START_HBM = 2 } shoot_start_mode;
typedef enum { SHOOT_DIR_BOTH = 0, SHOOT_DIR_UP = 1, SHOOT_DIR_DOWN = 2 } shoot_direction;
typedef struct {
    int period;                /* p, common periods */
    int segments;              /* per period; 0: auto */
    int param;                 /* continuation parameter: index into shoot_param_names */
    double from, to;           /* its bounds, user unit; NaN: one point at the [model] value */
    int direction;             /* shoot_direction from the [model] value */
    double step;               /* first step, user units (0: 1/100 of the range) */
    int max_points;            /* points per direction of a branch at most */
    double locate_tol;         /* bifurcations located to this, user units (0: 1e-6 of the range) */
    double rtol;               /* the flows' relative tolerance */
    double tol;                /* Newton tolerance on the scaled residual */
    int max_iters;             /* Newton iterations at most */
    int start;                 /* shoot_start_mode */
    int recurrence_periods;    /* start = recurrence: common periods searched */
    int doublings;             /* branch switching at period doublings, levels */
    int curve_param;           /* second parameter of the bifurcation curves: index into shoot_curve_names (0: none) */
    double curve_from, curve_to, curve_step; /* its values, user unit */
    int curve_refine;          /* bisections of each turn of a curve in curve_param */
} shoot_settings;
/* The [model] keys shoot.param can name (every real one; NULL-terminated), and those of
 * shoot.curve_param: "none", then the same. */
extern const char *const shoot_param_names[];
extern const char *const shoot_curve_names[];

typedef struct {
    gear_params model;
    run_options run;
    hbm_options hbm;
    shoot_settings shoot;
} gs_config;

/* The sections of gs_config's keys, in table order (NULL-terminated). */
extern const char *const config_sections[];
/* 1 when section holds keys of the table. */
int config_is_section(const char *section);

typedef enum { KEY_REAL, KEY_INT, KEY_ENUM, KEY_BOOL } key_type;

/* One user-facing key. Ranges are in user units; `min_open`/`max_open` make a bound strict. */
typedef struct {
    const char *section;       /* "model", "run" or "hbm" */
    const char *name;          /* as written in INI files and --set */
    const char *symbol;        /* MODEL.md symbol, "" if none */
    const char *unit;          /* user-facing unit, "" if dimensionless */
    key_type type;
    size_t offset;             /* into gs_config */
    double scale;              /* SI value = user value × scale (REAL only) */
    double def;                /* default, user units (ENUM/BOOL: index) */
    double min, max;
    int min_open, max_open;
    const char *const *choices;/* ENUM: NULL-terminated names */
    const char *help;
} config_key;

size_t config_key_count(void);
const config_key *config_key_at(size_t i);
/* Find a key; section may be NULL (any section). NULL if unknown. */
const config_key *config_find(const char *section, const char *name);

/* The known word nearest to `name` in edit distance (transpositions count as one edit), if
 * it is close enough to be a misspelling of it (at most 2 edits, or a third of the word):
 * the key of any section (words NULL), or one of the NULL-terminated words; else NULL. */
const char *config_suggest(const char *name, const char *const *words);

/* The defaults of a sweep (`run`): config_defaults with lyapunov = 1 (λ₁ and the
 * dynamics verdict of every job). */
void config_defaults_sweep(gs_config *c);
void config_defaults(gs_config *c);

/* Parse `value` for key `name` (in `section`, or any if NULL) and store it.
 * On failure err gets "KEY: what is wrong" (the caller prefixes FILE:LINE or the option). */
gs_status config_set(gs_config *c, const char *section, const char *name,
                     const char *value, char *err, size_t errlen);

/* The key's current value in user units, formatted: the enum's name, or the shortest of
 * %.10g … %.17g that config_set would turn into the value held (%.10g for any value given
 * with at most 10 digits). */
void config_format(const gs_config *c, const config_key *k, char *buf, size_t n);
/* The key's current value in user units (ENUM/BOOL: index). */
double config_get_user(const gs_config *c, const config_key *k);
/* The key's value as held (SI; ENUM/BOOL: index): equal for two texts exactly when they
 * configure the same. */
double config_get_stored(const gs_config *c, const config_key *k);

/* What one job may keep: stroboscopic points of its window (each a row of poincare.npy and
 * of its journal record), and time-history samples (sim, keep_timeseries). */
enum { RUN_MAX_POINCARE = 10000000, RUN_MAX_SAMPLES = 50000000 };

/* Checks that involve more than one key (teeth, window, contact ratio for the
 * rectangular stiffness), and every length against what it allocates or runs: the
 * window's stroboscopic points (RUN_MAX_POINCARE), the integration's mesh periods and the
 * Lyapunov exponents' intervals (at least one step each, against max_steps).
 * err: "KEY: what is wrong". */
gs_status config_validate(const gs_config *c, char *err, size_t errlen);

/* The time history of a job's window (sim, a kept job of a sweep): at most RUN_MAX_SAMPLES
 * samples at samples_per_period. */
gs_status config_check_timeseries(const gs_config *c, char *err, size_t errlen);

/* Derived quantities of MODEL.md §2 and §4. */
typedef struct {
    double alpha_t;      /* transverse pressure angle, rad */
    double beta;         /* helix angle at the reference circle, rad */
    double R_p, R_g;     /* reference radii, m */
    double d_p;          /* pinion reference diameter, m */
    double r_p, r_g;     /* base radii = mesh lever arms, m */
    double m_e;          /* equivalent torsional mass, kg */
    double eps_alpha;    /* transverse contact ratio */
    double omega_m;      /* mesh frequency, rad/s */
    double Omega;        /* shaft frequency, rad/s */
    double mesh_period;  /* 2π/ω_m, s */
    double shaft_period; /* 2π/Ω, s */
    double common_period;/* shaft period if τ ≠ 0, else mesh period */
    double h_y, h_z;     /* mesh half-clearances b cos β, b sin β, m */
    double b_b;          /* bearing half-clearance, m */
    double F0;           /* static mesh force T_at / r_p, N */
} gear_derived;

gs_status params_derive(const gear_params *p, gear_derived *d, char *err, size_t errlen);

/* The stroboscopic period chosen by `poincare` (auto: the common period). */
double run_poincare_period(const run_options *r, const gear_derived *d);

/* The recording window [t_from, t_to] of a run (times or common periods). */
void run_window(const run_options *r, const gear_derived *d, double *t_from, double *t_to);

#endif
