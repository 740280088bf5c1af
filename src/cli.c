/* cli.c — subcommands `params` and `sim` (and the dispatch for the others). */
#include "cli.h"
#include "cli_hbm.h"
#include "cli_attractors.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include "integ.h"
#include "job.h"
#include "lyapunov.h"
#include "modes.h"
#include "params.h"
#include "spec.h"
#include "spectrum.h"
#include "status.h"
#include "store.h"
#include "sundials_info.h"
#include "summary.h"
#include "plan.h"
#include "sweep.h"
#include "wallclock.h"
#include "merge.h"
#include "manifest.h"
#include "sweepdir.h"

/* One entry per command: its synopsis and what it does (the usage text and `CMD --help`). */
static const struct {
    const char *name, *synopsis, *what;
} commands[] = {
    {"params", "params [SPEC] [--set KEY=VALUE ...] [--markdown]",
     "print every parameter (inputs and derived) and the linearised modes\n"},
    {"sim", "sim [SPEC|RUNDIR] [--set KEY=VALUE ...] -o DIR [--force] [--csv] [--job N [--direction up|down] [--from RUNDIR]]",
     "integrate one operating point; write DIR/summary.csv, timeseries.npy, spectrum.csv, manifest.json;\n"
     "      --job N: job N of the sweep SPEC (of RUNDIR/spec.ini), from the state its chain handed it\n"
     "      in RUNDIR's journal (continuation)\n"},
    {"hbm", "hbm [SPEC] [--set KEY=VALUE ...] -o DIR [--force]",
     "harmonic balance ([hbm] keys): periodic solution, continued over hbm.from..to in\n"
     "      hbm.param; write DIR/frf.csv (one row per point), coeffs.npy, manifest.json\n"},
    {"expand", "expand SPEC [--max-jobs N]",
     "print the sweep's job table (CSV: job + one column per axis); the count on stderr\n"},
    {"run", "run SPEC -o DIR [-j N] [--resume] [--shard K/N] [--quiet] [--max-jobs N]",
     "run every job of the sweep; write DIR/summary.csv, poincare.npy, manifest.json, timing.csv\n"},
    {"merge", "merge DIR... -o DIR [--max-jobs N]",
     "join the shard directories of one sweep into what a single run would have written\n"},
    {"attractors", "attractors DIR [--max-jobs N]",
     "group a [basins] run's jobs (DIR: a run or merged shards) by the attractor they end on;\n"
     "      write DIR/attractors.csv and basins.npy\n"},
};
enum { N_COMMANDS = sizeof commands / sizeof commands[0] };

static const char usage_tail[] =
    "\n"
    "SPEC is an INI file with [model] and [run] sections; --set KEY=VALUE (or\n"
    "SECTION.KEY=VALUE) overrides it.  Exit codes: 0 ok, 1 run failed, 2 bad input,\n"
    "3 a sweep finished but some of its jobs failed (see summary.csv), 130 interrupted.\n";

static void print_usage(FILE *fp)
{
    fputs("usage: gearsweep COMMAND [options]\n\ncommands:\n", fp);
    for (int i = 0; i < N_COMMANDS; i++) fprintf(fp, "  %s\n      %s", commands[i].synopsis, commands[i].what);
    fputs(usage_tail, fp);
}

/* `gearsweep CMD --help`: that command's synopsis and description on stdout. */
static int print_command_usage(int c)
{
    printf("usage: gearsweep %s\n\n  %s", commands[c].synopsis, commands[c].what);
    fputs(usage_tail, stdout);
    return 0;
}

/* `run` and `merge` when every job ran but some failed: the files are complete, yet a
 * batch script should notice (a failure of the run itself is 1). */
enum { EXIT_JOBS_FAILED = 3 };

/* Options shared by the commands that read a configuration. */
typedef struct {
    const char *spec;
    const char *out_dir;
    int markdown, force, csv;
    const char *sets[256];
    int n_sets;
    long job;                   /* sim --job N; −1: none */
    const char *direction;      /* sim --direction up|down */
    const char *from;           /* sim --from RUNDIR */
    int argc;
    char **argv;
} cli_args;

static int parse_args(int argc, char **argv, cli_args *a, char *err, size_t errlen)
{
    memset(a, 0, sizeof *a);
    a->job = -1;
    a->argc = argc;
    a->argv = argv;
    const int is_sim = !strcmp(argv[1], "sim");
    for (int i = 2; i < argc; i++) {
        const char *s = argv[i];
        if (is_sim && !strcmp(s, "--job")) {
            char *end;
            const char *v = i + 1 < argc ? argv[++i] : "";
            const long n = strtol(v, &end, 10);
            if (!*v || *end || n < 0) return snprintf(err, errlen, "--job needs a job id (0, 1, …: expand lists them)"), -1;
            a->job = n;
        } else if (is_sim && !strcmp(s, "--direction")) {
            a->direction = i + 1 < argc ? argv[++i] : "";
            if (strcmp(a->direction, "up") && strcmp(a->direction, "down"))
                return snprintf(err, errlen, "--direction needs up or down"), -1;
        } else if (is_sim && !strcmp(s, "--from")) {
            if (i + 1 >= argc) return snprintf(err, errlen, "--from needs a run directory"), -1;
            a->from = argv[++i];
        } else if (!strcmp(s, "--set")) {
            if (i + 1 >= argc) return snprintf(err, errlen, "--set needs KEY=VALUE"), -1;
            if (a->n_sets >= 256) return snprintf(err, errlen, "too many --set options"), -1;
            a->sets[a->n_sets++] = argv[++i];
        } else if (!strncmp(s, "--set=", 6)) {
            if (a->n_sets >= 256) return snprintf(err, errlen, "too many --set options"), -1;
            a->sets[a->n_sets++] = s + 6;
        } else if (!strcmp(s, "-o") || !strcmp(s, "--output")) {
            if (i + 1 >= argc) return snprintf(err, errlen, "%s needs a directory", s), -1;
            a->out_dir = argv[++i];
        } else if (!strcmp(s, "--markdown")) {
            a->markdown = 1;
        } else if (!strcmp(s, "--force")) {
            a->force = 1;
        } else if (!strcmp(s, "--csv")) {
            a->csv = 1;
        } else if (s[0] == '-' && s[1] != '\0') {
            return snprintf(err, errlen, "unknown option '%s'", s), -1;
        } else if (!a->spec) {
            a->spec = s;
        } else {
            return snprintf(err, errlen, "unexpected argument '%s' (one SPEC file at most)", s), -1;
        }
    }
    if ((a->direction || a->from) && a->job < 0)
        return snprintf(err, errlen, "%s needs --job N", a->direction ? "--direction" : "--from"), -1;
    return 0;
}

/* A configuration as loaded: the spec's text (NULL: none; owned), where each key came from,
 * and for `sim --job` the sweep's plan and the job's unit. */
typedef struct {
    char *text;
    size_t len;
    spec_origin origin;
    sweep_plan plan;
    int have_plan;
    size_t unit;
    char spec_path[4096];
} loaded_config;

static void loaded_free(loaded_config *l)
{
    free(l->text);
    if (l->have_plan) plan_free(&l->plan);
    memset(l, 0, sizeof *l);
}

/* --set on top, then the cross-key checks, located in the spec. */
static gs_status apply_sets(const cli_args *a, gs_config *cfg, loaded_config *l, char *err, size_t errlen)
{
    gs_status st;
    for (int i = 0; i < a->n_sets; i++)
        if ((st = spec_apply_set(cfg, &l->origin, a->sets[i], err, errlen)) != GS_OK) return st;
    char msg[512];
    if ((st = config_validate(cfg, msg, sizeof msg)) != GS_OK) {
        spec_locate(&l->origin, msg, err, errlen);
        return st;
    }
    return GS_OK;
}

/* Defaults, then the spec file (read once: its bytes go into the manifest), then --set;
 * then the cross-key checks. */
static gs_status load_config(const cli_args *a, gs_config *cfg, loaded_config *l, char *err, size_t errlen)
{
    memset(l, 0, sizeof *l);
    config_defaults(cfg);
    gs_status st;
    if (a->spec) {
        struct stat sb;
        if (stat(a->spec, &sb) == 0 && S_ISDIR(sb.st_mode))
            return gs_fail(err, errlen, GS_ERR_INPUT,
                           "%s: a directory, not a spec file (sim RUNDIR --job N re-runs job N of the sweep there)",
                           a->spec);
        snprintf(l->spec_path, sizeof l->spec_path, "%s", a->spec);
        if ((st = spec_read_file(a->spec, &l->text, &l->len, err, errlen)) != GS_OK) return st;
        if ((st = spec_parse(l->spec_path, l->text, l->len, cfg, &l->origin, NULL, NULL, err, errlen)) != GS_OK)
            return st;
    }
    return apply_sets(a, cfg, l, err, errlen);
}

/* `sim SPEC --job N`: job N of the sweep SPEC (or of RUNDIR/spec.ini when SPEC is a run
 * directory, which is then also --from), with --set on top. */
static gs_status load_job_config(const cli_args *a, gs_config *cfg, loaded_config *l, const char **from, char *err,
                                 size_t errlen)
{
    memset(l, 0, sizeof *l);
    *from = a->from;
    if (!a->spec) return gs_fail(err, errlen, GS_ERR_INPUT, "sim --job: needs the sweep's SPEC (or its run directory)");
    struct stat sb;
    if (stat(a->spec, &sb) == 0 && S_ISDIR(sb.st_mode)) {
        snprintf(l->spec_path, sizeof l->spec_path, "%s/spec.ini", a->spec);
        if (!*from) *from = a->spec;
    } else {
        snprintf(l->spec_path, sizeof l->spec_path, "%s", a->spec);
    }
    gs_status st = plan_load(l->spec_path, 1000000, &l->plan, err, errlen);
    l->have_plan = 1;
    if (st != GS_OK) return st;
    const sweep_plan *s = &l->plan;
    if ((size_t)a->job >= s->n_jobs)
        return gs_fail(err, errlen, GS_ERR_INPUT, "--job %ld: %s has job%s 0%s%zu", a->job, l->spec_path,
                       s->n_jobs == 1 ? "" : "s", s->n_jobs == 1 ? " only" : "–", s->n_jobs == 1 ? (size_t)0 : s->n_jobs - 1);
    if (s->n_dir == 2 && !a->direction)
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "--job %ld: continuation = both runs every job twice: say --direction up or --direction down",
                       a->job);
    if (s->n_dir == 1 && a->direction)
        return gs_fail(err, errlen, GS_ERR_INPUT, "--direction: only for a sweep with continuation = both");
    l->unit = (size_t)a->job * (size_t)s->n_dir + (a->direction && !strcmp(a->direction, "down") ? 1 : 0);
    l->origin = s->origin;
    if ((st = plan_config(s, (size_t)a->job, cfg, err, errlen)) != GS_OK) return st;
    return apply_sets(a, cfg, l, err, errlen);
}

/* ---- params ---- */

/* The key's admissible values; `bar` separates choices (" \\| " inside a Markdown table). */
static void print_range(const config_key *k, const char *bar, char *buf, size_t n)
{
    if (k->type == KEY_ENUM) {
        buf[0] = '\0';
        for (int i = 0; k->choices[i]; i++)
            snprintf(buf + strlen(buf), n - strlen(buf), "%s%s", i ? bar : "", k->choices[i]);
    } else if (k->type == KEY_BOOL) {
        snprintf(buf, n, "true%sfalse", bar);
    } else {
        snprintf(buf, n, "%s%.6g, %.6g%s", k->min_open ? "(" : "[", k->min, k->max, k->max_open ? ")" : "]");
    }
}

/* s, then blanks up to `width` columns and one more: the width counts code points, not
 * bytes, so that μm and kg m² line up with ASCII units on a terminal. */
static int text_columns(const char *s)
{
    int cols = 0;
    for (const char *c = s; *c; c++) cols += ((unsigned char)*c & 0xC0) != 0x80;
    return cols;
}

static void put_column(const char *s, int width)
{
    const int cols = text_columns(s);
    fputs(s, stdout);
    printf("%*s", (cols < width ? width - cols : 0) + 1, "");
}

/* The plain listing's range column: 26 columns, or the section's widest range (a long list
 * of choices), so that the meaning column starts at one column throughout the section. */
static int range_column_width(const char *section)
{
    int width = 26;
    for (size_t i = 0; i < config_key_count(); i++) {
        const config_key *k = config_key_at(i);
        if (strcmp(k->section, section)) continue;
        char range[256];
        print_range(k, " | ", range, sizeof range);
        if (text_columns(range) > width) width = text_columns(range);
    }
    return width;
}

/* The inputs, section by section: key, value, unit, range and meaning. */
static void print_keys(const gs_config *cfg, int md)
{
    static const char *const sections[] = {"model", "run", "hbm"};
    static const char *const titles[] = {"**[model]** — the model's parameters (§7)\n\n", "\n**[run]** — protocol and solver\n\n",
                                         "\n**[hbm]** — harmonic balance (`gearsweep hbm`)\n\n"};
    for (int sec = 0; sec < 3; sec++) {
        const char *section = sections[sec];
        if (md)
            printf("%s| key | symbol | unit | value | range | meaning |\n|---|---|---|---|---|---|\n", titles[sec]);
        else
            printf("%s[%s]\n", sec ? "\n" : "", section);
        const int range_width = md ? 0 : range_column_width(section);
        for (size_t i = 0; i < config_key_count(); i++) {
            const config_key *k = config_key_at(i);
            if (strcmp(k->section, section)) continue;
            char val[64], range[256];
            config_format(cfg, k, val, sizeof val);
            print_range(k, md ? " \\| " : " | ", range, sizeof range);
            if (md) {
                printf("| `%s` | %s | %s | %s | %s | %s |\n", k->name, k->symbol, k->unit, val, range, k->help);
            } else {
                printf("  %-22s = ", k->name);
                put_column(val, 12);
                put_column(k->unit, 7);
                put_column(range, range_width);
                printf("%s\n", k->help);
            }
        }
    }
}

/* The derived quantities of MODEL.md §2 at the values above. */
static void print_derived(const gear_derived *d, int md)
{
    struct { const char *name, *sym, *unit; double v; } derived[] = {
        {"alpha_t", "α_t", "deg", d->alpha_t * 180 / M_PI},
        {"beta", "β", "deg", d->beta * 180 / M_PI},
        {"R_p", "R_p", "mm", d->R_p * 1e3},
        {"R_g", "R_g", "mm", d->R_g * 1e3},
        {"r_p", "r_p", "mm", d->r_p * 1e3},
        {"r_g", "r_g", "mm", d->r_g * 1e3},
        {"m_e", "m_e", "kg", d->m_e},
        {"eps_alpha", "ε_α", "", d->eps_alpha},
        {"omega_m", "ω_m", "rad/s", d->omega_m},
        {"f_mesh", "ω_m/2π", "Hz", d->omega_m / (2 * M_PI)},
        {"Omega", "Ω", "rad/s", d->Omega},
        {"h_y", "h_y", "μm", d->h_y * 1e6},
        {"h_z", "h_z", "μm", d->h_z * 1e6},
        {"F0", "T_at/r_p", "N", d->F0},
    };
    if (md)
        printf("\n**Derived** (§2, at the values above)\n\n| quantity | symbol | unit | value |\n|---|---|---|---|\n");
    else
        printf("\n[derived]\n");
    for (size_t i = 0; i < sizeof derived / sizeof derived[0]; i++)
        if (md)
            printf("| %s | %s | %s | %.6g |\n", derived[i].name, derived[i].sym, derived[i].unit, derived[i].v);
        else
        {
            char val[32];
            snprintf(val, sizeof val, "%.6g", derived[i].v);
            printf("  %-22s = ", derived[i].name);
            put_column(val, 12);
            put_column(derived[i].unit, 7);
            printf("%s\n", derived[i].sym);
        }
}

/* The linearised modes, each with the speed at which the mesh frequency meets it. */
static void print_modes(const linear_modes *modes, int teeth_pinion, int md)
{
    if (md)
        printf("\n**Linearised modes** (clearances closed, mean stiffness)\n\n| mode | frequency (Hz) | damping ratio | resonance speed, mesh order 1 (r/min) |\n|---|---|---|---|\n");
    else
        printf("\n[modes]  (clearances closed, mean stiffness)\n");
    for (int i = 0; i < modes->n; i++) {
        /* ω_m = z_p 2π n/60 equals the mode's frequency at n = 60 f / z_p */
        double n_res = 60.0 * modes->freq_hz[i] / teeth_pinion;
        if (md)
            printf("| %d | %.6g | %.4f | %.1f |\n", i + 1, modes->freq_hz[i], modes->zeta[i], n_res);
        else
            printf("  mode %d: %10.6g Hz  zeta = %.4f  (mesh resonance at %.1f r/min)\n", i + 1, modes->freq_hz[i],
                   modes->zeta[i], n_res);
    }
}

/* `params`: the configuration, the model made from it and its modes, then the three
 * listings. */
static int cmd_params(const cli_args *a)
{
    char err[1024];
    gs_config cfg;
    loaded_config l;
    gs_status st = load_config(a, &cfg, &l, err, sizeof err);
    loaded_free(&l);
    gear_model m;
    linear_modes modes;
    if (st == GS_OK) st = model_init(&m, &cfg.model, err, sizeof err);
    if (st == GS_OK) st = modes_linear(&m, &modes, err, sizeof err);
    if (st != GS_OK) {
        fprintf(stderr, "gearsweep: %s\n", err);
        return gs_status_exit_code(st);
    }
    print_keys(&cfg, a->markdown);
    print_derived(&m.d, a->markdown);
    print_modes(&modes, cfg.model.teeth_pinion, a->markdown);
    return 0;
}

/* ---- sim ---- */

/* summary.csv: one row, job 0 with sim's columns; for `sim --job`, the sweep's key
 * columns and summary columns (a row of the sweep's summary.csv). */
static gs_status write_sim_summary(const cli_args *a, const loaded_config *l, const job_output *job, char *err,
                                   size_t errlen)
{
    char path[4096];
    gs_status st;
    store_file f;
    snprintf(path, sizeof path, "%s/summary.csv", a->out_dir);
    if ((st = store_open(&f, path, err, errlen)) != GS_OK) return st;
    const summary_kind kind = l->have_plan ? SUMMARY_SWEEP : SUMMARY_SIM;
    size_t row_len;
    const int lyap_k = l->have_plan ? l->plan.base.run.lyapunov : 0;
    char *row = summary_row(job, kind, lyap_k, &row_len);
    if (!row) {
        store_abort(&f);
        return gs_fail(err, errlen, GS_ERR_NOMEM, "summary row: out of memory");
    }
    if (l->have_plan) sweepdir_key_header(f.fp, &l->plan); else fputs("job", f.fp);
    fputc(',', f.fp);
    summary_header(f.fp, kind, lyap_k);
    fputc('\n', f.fp);
    if (l->have_plan) sweepdir_key_columns(f.fp, &l->plan, l->unit); else fputc('0', f.fp);
    fprintf(f.fp, ",%s\n", row);
    free(row);
    return store_commit(&f, err, errlen);
}

static gs_status write_sim_outputs(const cli_args *a, const loaded_config *l, const job_output *job, char *err,
                                   size_t errlen, double *dominant_order)
{
    char path[4096];
    gs_status st;
    if ((st = write_sim_summary(a, l, job, err, errlen)) != GS_OK) return st;

    const observer *o = &job->observer;
    snprintf(path, sizeof path, "%s/timeseries.npy", a->out_dir);
    if ((st = store_npy_write(path, o->samples, o->n_samples, OBS_TS_COLS, err, errlen)) != GS_OK) return st;
    if (a->csv) {
        char ts_header[256];
        size_t at = 0;
        for (int c = 0; c < OBS_TS_COLS; c++)
            at += (size_t)snprintf(ts_header + at, sizeof ts_header - at, "%s%s", c ? "," : "", observe_ts_names[c]);
        snprintf(path, sizeof path, "%s/timeseries.csv", a->out_dir);
        if ((st = store_csv_matrix(path, ts_header, o->samples, o->n_samples, OBS_TS_COLS, err, errlen)) != GS_OK)
            return st;
    }

    /* spectrum.csv: y_p z_p y_g z_g x delta_y in μm, orders of the mesh frequency */
    *dominant_order = NAN;
    if (o->n_samples >= 2) {
        static const int cols[6] = {1 + Q_YP, 1 + Q_ZP, 1 + Q_YG, 1 + Q_ZG, 1 + Q_X, 1 + MODEL_NSTATE};
        double *table;
        size_t rows;
        const double f_mesh = job->model.d.omega_m / (2 * M_PI);
        if ((st = spectrum_table(o->samples, o->n_samples, OBS_TS_COLS, cols, 6, o->sample_dt, f_mesh, 1e6, &table,
                                 &rows, dominant_order, err, errlen)) != GS_OK)
            return st;
        snprintf(path, sizeof path, "%s/spectrum.csv", a->out_dir);
        st = store_csv_matrix(path, "freq_hz,order,y_p_um,z_p_um,y_g_um,z_g_um,x_um,delta_y_um", table, rows, 8, err,
                              errlen);
        free(table);
        if (st != GS_OK) return st;
    }
    return GS_OK;
}

/* `lyapunov = k`: the job's k largest exponents over lyapunov_periods stroboscopic
 * periods (MODEL.md §11) — continued from where it ended (its final state and time), or
 * those of the λ₁ test that ended its transient, just before its window — and its
 * dynamics verdict (dynamics.h). */
static void print_lyapunov(const gs_config *cfg, const job_output *job)
{
    const lyap_result *r = &job->lyap;
    printf("  Lyapunov exponents   %s, averaged over %.6g–%.6g s (%g stroboscopic "
           "periods after one to align), renormalised every mesh period, method erk\n",
           job->transient_end == JOB_END_LYAPUNOV ? "the test that ended the transient" : "continued from the job's end",
           r->t_start, r->t_end, cfg->run.lyapunov_periods);
    for (int j = 0; j < r->k; j++)
        printf("    lambda_%-2d %+12.3f /s  ± %.3f (standard error of %d block averages)\n", j + 1, r->lambda[j],
               r->error[j], r->blocks);
    if (r->k == MODEL_NSTATE)
        printf("    sum        %+12.3f /s  (-tr M^-1 C = %+.3f /s, MODEL.md §11)\n", r->sum,
               -model_damping_trace(&job->model));
    printf("    cost       %ld steps (%ld rejected), %ld RHS evaluations\n", r->stats.steps, r->stats.rejected,
           r->stats.rhs_evals);
    printf("  dynamics             %s (%zu Poincare points)\n", dynamics_name(job->dynamics), job->observer.n_poincare);
}

/* transient = auto: whether the stroboscopic map repeated before t_end (the window then
 * starts before the cap, the first common period at or after t_end), where the window
 * starts, and the period of its Poincaré points. */
static void print_settling(const gs_config *cfg, const job_output *job)
{
    const gear_derived *d = &job->model.d;
    const double T_s = run_poincare_period(&cfg->run, d), T_c = d->common_period;
    const double cap = ceil(cfg->run.t_end / T_c - 1e-9) * T_c;
    char period[64];
    if (job->period > 0)
        snprintf(period, sizeof period, "period %d", job->period);
    else
        snprintf(period, sizeof period, "%s", job->period == 0 ? "aperiodic" : "period not determined");
    static const char *const ended_by[] = {
        [JOB_END_SETTLED] = "settled", [JOB_END_VERDICT] = "the aperiodic verdict",
        [JOB_END_LYAPUNOV] = "lambda_1 > 0 beyond its uncertainty"};
    if (job->transient_s < cap - 1e-9 * T_c && job->transient_end != JOB_END_CAP && job->transient_end != JOB_END_FIXED)
        printf("  transient = auto     %s: window from t = %.6g s (%.6g common periods); %s at the %.6g s "
               "stroboscope\n", ended_by[job->transient_end], job->transient_s, job->transient_s / T_c, period, T_s);
    else
        printf("  transient = auto     not settled before t_end = %.6g s: window from t = %.6g s; %s at the %.6g s "
               "stroboscope\n", cfg->run.t_end, job->transient_s, period, T_s);
}

/* The manifest of a sim directory: what ran (every key), what the spec, an axis or --set
 * gave, and for a sweep's job which one and where its start state came from. */
static gs_status write_sim_manifest(const cli_args *a, const loaded_config *l, const gs_config *cfg,
                                    const char *from, char *err, size_t errlen)
{
    char cmdline[8192];
    manifest_command_line(a->argc, a->argv, cmdline, sizeof cmdline);
    int given[SPEC_MAX_KEYS] = {0};
    for (size_t i = 0; i < config_key_count() && i < SPEC_MAX_KEYS; i++)
        given[i] = l->origin.line[i] > 0 || l->origin.option[i] != NULL;
    const manifest_info mi = {
        .command = "sim", .version = GEARSWEEP_VERSION, .command_line = cmdline,
        .spec_path = a->spec ? l->spec_path : NULL,
        .spec_text = l->have_plan ? l->plan.text : l->text, .spec_len = l->have_plan ? l->plan.text_len : l->len,
        .sets = a->sets, .n_sets = a->n_sets, .job = a->job,
        .direction = a->direction, .from = from,
    };
    return manifest_write_config(a->out_dir, &mi, cfg, given, err, errlen);
}

/* The configuration of `sim` (or of `sim --job`) and its start state: s0 stays NULL for
 * rest; *from is the run directory whose journal gave it. */
static gs_status sim_setup(const cli_args *a, gs_config *cfg, loaded_config *l, double *s0_buf, const double **s0,
                           const char **from, char *err, size_t errlen)
{
    *s0 = NULL;
    *from = NULL;
    if (a->job < 0) return load_config(a, cfg, l, err, errlen);
    gs_status st = load_job_config(a, cfg, l, from, err, errlen);
    if (st != GS_OK) return st;
    if (l->plan.base.run.continuation == CONTINUATION_NONE) return GS_OK;
    if (!*from) {
        const size_t c = plan_unit_chain(&l->plan, l->unit);
        if (plan_chain_unit(&l->plan, c, 0) != l->unit)
            fprintf(stderr,
                    "gearsweep sim: warning: job %ld runs from rest, not from the state its continuation chain "
                    "handed it in the sweep; --from RUNDIR (or RUNDIR as SPEC) takes that state from the sweep's "
                    "journal\n", a->job);
        return GS_OK;
    }
    long v;
    if ((st = sweepdir_start_state(*from, &l->plan, l->unit, s0_buf, &v, err, errlen)) != GS_OK) return st;
    if (v >= 0) {
        *s0 = s0_buf;
        const char *d = sweepdir_direction(&l->plan, (size_t)v);
        printf("gearsweep sim: job %ld starts from the final state of job %ld%s%s in %s/journal.bin\n", a->job,
               v / l->plan.n_dir, d ? " " : "", d ? d : "", *from);
    } else {
        printf("gearsweep sim: job %ld starts from rest, as in the sweep (the first good job of its chain)\n", a->job);
    }
    return GS_OK;
}

static int cmd_sim(const cli_args *a)
{
    char err[1024];
    gs_config cfg;
    loaded_config l;
    double s0_buf[MODEL_NSTATE];
    const double *s0;
    const char *from;
    gs_status st = sim_setup(a, &cfg, &l, s0_buf, &s0, &from, err, sizeof err);
    if (st == GS_OK && !a->out_dir) st = gs_fail(err, sizeof err, GS_ERR_INPUT, "sim: -o DIR is required");
    if (st == GS_OK) st = manifest_prepare_dir(a->out_dir, "sim", a->force, err, sizeof err);
    if (st != GS_OK) {
        fprintf(stderr, "gearsweep: %s\n", err);
        loaded_free(&l);
        return gs_status_exit_code(st);
    }
    integ_workspace *ws = NULL;
    if ((st = integ_workspace_create(&ws, err, sizeof err)) != GS_OK) {
        fprintf(stderr, "gearsweep: %s\n", err);
        loaded_free(&l);
        return gs_status_exit_code(st);
    }
    job_output job;
    double t0 = wallclock_seconds();
    gear_derived dv;
    const job_options jopt = {.samples_per_period = cfg.run.samples_per_period,
                              .poincare_period = params_derive(&cfg.model, &dv, err, sizeof err) == GS_OK
                                                     ? run_poincare_period(&cfg.run, &dv) : 0};
    job_run(ws, &cfg, s0, &jopt, &job);
    double wall = wallclock_seconds() - t0;
    integ_workspace_free(ws);

    double dom_order = NAN;
    gs_status wst = write_sim_outputs(a, &l, &job, err, sizeof err, &dom_order);
    if (wst == GS_OK) wst = write_sim_manifest(a, &l, &cfg, from, err, sizeof err);
    loaded_free(&l);
    const gear_derived *d = &job.model.d;
    const int rc = job.status != GS_OK ? gs_status_exit_code(job.status) : gs_status_exit_code(wst);
    if (job.status != GS_OK) fprintf(stderr, "gearsweep: sim: %s: %s\n", gs_status_text(job.status), job.message);
    if (wst != GS_OK) fprintf(stderr, "gearsweep: %s\n", err);
    if (job.status == GS_OK) {
        const obs_result *r = &job.obs;
        printf("gearsweep sim: n = %g r/min, T_at = %g N m, window %.6g–%.6g s (%.4g mesh periods)\n",
               cfg.model.speed * 60 / (2 * M_PI), cfg.model.torque, r->t_from, r->t_to,
               (r->t_to - r->t_from) / d->mesh_period);
        if (cfg.run.transient == TRANSIENT_AUTO) print_settling(&cfg, &job);
        printf("  contact regime       %s\n", observe_regime_name(r->regime));
        printf("  y_p  p2p %9.4f um   mean %9.4f um\n", r->stat[OBS_YP].p2p * 1e6, r->stat[OBS_YP].mean * 1e6);
        printf("  z_p  p2p %9.4f um   mean %9.4f um (axial means depend on the start: README, the model §6)\n",
               r->stat[OBS_ZP].p2p * 1e6, r->stat[OBS_ZP].mean * 1e6);
        printf("  dynamic mesh force   max F_y / (T_at/r_p) = %.4g\n", r->force_ratio);
        printf("  dominant line of y_p order %.4g of the mesh frequency (%.6g Hz)\n", dom_order,
               dom_order * d->omega_m / (2 * M_PI));
        printf("  cost                 %ld steps (%ld rejected), %ld RHS evaluations, %ld switch restarts, %.3f s\n",
               job.stats.steps, job.stats.rejected, job.stats.rhs_evals, job.stats.switch_restarts, wall);
        if (wst == GS_OK)
            printf("  wrote %s/summary.csv, timeseries.npy (%zu rows), spectrum.csv%s, manifest.json\n", a->out_dir,
                   job.observer.n_samples, a->csv ? ", timeseries.csv" : "");
    }
    if (job.status == GS_OK && job.have_lyap) print_lyapunov(&cfg, &job);
    job_output_free(&job);
    return rc;
}

/* ---- sweeps: expand, run, merge ---- */

typedef struct {
    const char *spec;
    const char *out_dir;
    const char *dirs[256];  /* merge: the shard directories */
    int n_dirs;
    int threads, resume, quiet, shard_k, shard_n;
    size_t max_jobs;
} sweep_args;

/* The word for n things: "1 job", "2 jobs". */
static const char *plural(size_t n, const char *one, const char *many) { return n == 1 ? one : many; }

static int parse_count(const char *s, double lo, double hi, double *v)
{
    char *end;
    *v = strtod(s, &end);
    return end != s && *end == '\0' && *v >= lo && *v <= hi && *v == floor(*v) ? 0 : -1;
}

static int parse_sweep_args(int argc, char **argv, sweep_args *a, char *err, size_t errlen)
{
    memset(a, 0, sizeof *a);
    a->shard_k = a->shard_n = 1;
    a->max_jobs = 1000000;
    const int is_run = !strcmp(argv[1], "run"), is_merge = !strcmp(argv[1], "merge");
    for (int i = 2; i < argc; i++) {
        const char *s = argv[i];
        double v;
        if ((!strcmp(s, "-o") || !strcmp(s, "--output")) && strcmp(argv[1], "expand")) {
            if (i + 1 >= argc) return snprintf(err, errlen, "%s needs a directory", s), -1;
            a->out_dir = argv[++i];
        } else if (is_run && (!strcmp(s, "-j") || !strncmp(s, "-j", 2))) {
            const char *n = s[2] ? s + 2 : (i + 1 < argc ? argv[++i] : "");
            if (parse_count(n, 1, 4096, &v)) return snprintf(err, errlen, "-j '%s': need a thread count ≥ 1", n), -1;
            a->threads = (int)v;
        } else if (is_run && !strcmp(s, "--resume")) {
            a->resume = 1;
        } else if (is_run && !strcmp(s, "--quiet")) {
            a->quiet = 1;
        } else if (is_run && !strcmp(s, "--shard")) {
            int k, n, used = 0;
            if (i + 1 >= argc || sscanf(argv[i + 1], "%d/%d%n", &k, &n, &used) != 2 || argv[i + 1][used] != '\0' ||
                n < 1 || k < 1 || k > n)
                return snprintf(err, errlen, "--shard needs K/N with 1 ≤ K ≤ N"), -1;
            a->shard_k = k, a->shard_n = n;
            i++;
        } else if (!strcmp(s, "--max-jobs")) {
            if (i + 1 >= argc || parse_count(argv[i + 1], 1, 1e12, &v))
                return snprintf(err, errlen, "--max-jobs needs a whole number ≥ 1"), -1;
            a->max_jobs = (size_t)v;
            i++;
        } else if (!strcmp(s, "--set") || !strncmp(s, "--set=", 6)) {
            /* the spec's bytes are what the manifest hashes and --resume and merge compare */
            return snprintf(err, errlen,
                            "takes no --set: the manifest's spec hash must cover everything a sweep runs, so "
                            "that --resume and merge can check it; put the key into the spec's [model] or "
                            "[run] section (a copy of the spec, if it is shared)"), -1;
        } else if (s[0] == '-' && s[1] != '\0') {
            return snprintf(err, errlen, "unknown option '%s'", s), -1;
        } else if (is_merge) {
            if (a->n_dirs >= 256) return snprintf(err, errlen, "too many shard directories"), -1;
            a->dirs[a->n_dirs++] = s;
        } else if (!a->spec) {
            a->spec = s;
        } else {
            return snprintf(err, errlen, "unexpected argument '%s' (one SPEC file)", s), -1;
        }
    }
    if (!is_merge && !a->spec) return snprintf(err, errlen, "a SPEC file is required"), -1;
    if ((is_run || is_merge) && !a->out_dir) return snprintf(err, errlen, "-o DIR is required"), -1;
    if (is_merge && a->n_dirs == 0) return snprintf(err, errlen, "no shard directories given"), -1;
    return 0;
}

/* The arguments and the expanded spec of `expand` and `run`: 0 when both are good,
 * else the exit code (the message is printed). */
static int load_sweep(int argc, char **argv, sweep_args *a, sweep_plan *s)
{
    char err[1024];
    if (parse_sweep_args(argc, argv, a, err, sizeof err) != 0) {
        fprintf(stderr, "gearsweep %s: %s\n", argv[1], err);
        return 2;
    }
    gs_status st = plan_load(a->spec, a->max_jobs, s, err, sizeof err);
    if (st != GS_OK) {
        fprintf(stderr, "gearsweep: %s\n", err);
        plan_free(s);
        return gs_status_exit_code(st);
    }
    return 0;
}

/* With continuation, the first job of each chain starts from rest (MODEL.md §6); with
 * transient = fixed and transient_periods = 0 its window starts there too, so it records
 * the start-up and hands an unsettled state down the chain.  A warning rather than a
 * refusal: the spec is consistent, and short chains from rest are how the runner's own
 * mechanics are checked.  Returns 1 when it warned. */
static int warn_window_at_rest(const char *command, const sweep_plan *s)
{
    if (s->base.run.continuation == CONTINUATION_NONE) return 0;
    for (size_t c = 0; c < s->n_chains; c++) {
        const size_t job = plan_chain_unit(s, c, 0) / (size_t)s->n_dir;
        gs_config cfg;
        char msg[512];
        if (plan_config(s, job, &cfg, msg, sizeof msg) != GS_OK) continue;
        if (cfg.run.transient != TRANSIENT_FIXED || cfg.run.transient_periods > 0) continue;
        fprintf(stderr,
                "gearsweep %s: warning: job %zu starts its continuation chain from rest and, with transient = fixed "
                "and transient_periods = 0, records from t = 0: its window holds the start-up transient and the "
                "state it hands on is unsettled; give the chain a transient (transient = auto, or "
                "transient_periods > 0 in [run])\n", command, job);
        return 1;
    }
    return 0;
}

static int cmd_expand(int argc, char **argv)
{
    sweep_args a;
    sweep_plan s;
    int rc = load_sweep(argc, argv, &a, &s);
    if (rc != 0) return rc;
    fputs("job", stdout);
    for (int i = 0; i < s.n_axes; i++) printf(",%s", s.axes[i].key->name);
    sweepdir_start_header(stdout, &s);
    putchar('\n');
    size_t idx[PLAN_MAX_AXES];
    for (size_t j = 0; j < s.n_jobs; j++) {
        plan_indices(&s, j, idx);
        printf("%zu", j);
        for (int i = 0; i < s.n_axes; i++) printf(",%s", s.axes[i].values[idx[i]]);
        sweepdir_start_columns(stdout, &s, j);
        putchar('\n');
    }
    if (s.n_axes == 0)
        fprintf(stderr, "gearsweep expand: 1 job (no [sweep] axis: the spec's configuration alone)\n");
    else
        fprintf(stderr, "gearsweep expand: %zu %s (%s of %d %s)%s\n", s.n_jobs, plural(s.n_jobs, "job", "jobs"),
                s.mode == PLAN_ZIP ? "zip" : "grid", s.n_axes, plural((size_t)s.n_axes, "axis", "axes"),
                s.n_dir == 2 ? ", each run up and down (continuation = both)" : "");
    if (s.basins.kind != BASINS_NONE)
        fprintf(stderr, "gearsweep expand: %zu sweep points × %zu starts ([basins] %s)\n", s.n_points,
                s.basins.n_starts, s.basins.kind == BASINS_GRID ? "grid" : "random");
    warn_window_at_rest("expand", &s);
    plan_free(&s);
    return 0;
}

/* SIGINT/SIGTERM while a sweep runs: counted, acted on by the runner's supervisor. */
static volatile sig_atomic_t sweep_signals;

static void on_sweep_signal(int sig)
{
    (void)sig;
    if (sweep_signals < 100) sweep_signals++;
}

typedef struct {
    int tty;
    double last;
    size_t width;
} progress_state;

static void print_progress(void *ctx, const sweep_progress *p)
{
    progress_state *ps = ctx;
    /* a terminal gets one line redrawn twice a second, a log a plain line every 5 s */
    if (!p->final && (p->elapsed_s - ps->last < (ps->tty ? 0.5 : 5.0) || p->done >= p->total)) return;
    ps->last = p->elapsed_s;
    const double rate = p->elapsed_s > 0 ? p->ran / p->elapsed_s : 0;
    char eta[32] = "-";
    if (p->done >= p->total)
        snprintf(eta, sizeof eta, "0 s");
    else if (rate > 0) {
        double t = (double)(p->total - p->done) / rate;
        if (t < 120) snprintf(eta, sizeof eta, "%.0f s", t);
        else if (t < 7200) snprintf(eta, sizeof eta, "%.1f min", t / 60);
        else snprintf(eta, sizeof eta, "%.1f h", t / 3600);
    }
    char line[256];
    int n = snprintf(line, sizeof line, "gearsweep run: %zu/%zu done (%zu failed), %.3g jobs/s, ETA %s", p->done,
                     p->total, p->failed, rate, eta);
    if (ps->tty) {
        fprintf(stderr, "\r%s%*s%s", line, n < (int)ps->width ? (int)ps->width - n : 0, "", p->final ? "\n" : "");
        ps->width = (size_t)n;
    } else {
        fprintf(stderr, "%s\n", line);
    }
    fflush(stderr);
}

static int cmd_run(int argc, char **argv)
{
    sweep_args a;
    sweep_plan s;
    char err[1024];
    int rc = load_sweep(argc, argv, &a, &s);
    if (rc != 0) return rc;
    gs_status st;
    if (s.min_poincare_samples < 8)
        fprintf(stderr,
                "gearsweep run: warning: the recording window of job %zu holds only %zu stroboscopic sample%s "
                "(fewer than 8); raise record_periods (or the window) to see the response's period\n",
                s.min_poincare_job, s.min_poincare_samples, s.min_poincare_samples == 1 ? "" : "s");
    warn_window_at_rest("run", &s);
    char cmdline[8192];
    manifest_command_line(argc, argv, cmdline, sizeof cmdline);
    progress_state ps = {.tty = isatty(STDERR_FILENO), .last = -1e9};
    sweep_options o = {
        .out_dir = a.out_dir, .threads = a.threads, .resume = a.resume, .shard_k = a.shard_k,
        .shard_n = a.shard_n, .version = GEARSWEEP_VERSION, .command_line = cmdline, .signals = &sweep_signals,
        .progress = a.quiet ? NULL : print_progress, .progress_ctx = &ps,
    };
    struct sigaction sa, old_int, old_term;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_sweep_signal;
    sa.sa_flags = SA_RESTART; /* a signal must not turn a write into an error */
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
    sweep_result r;
    st = sweep_run(&s, &o, &r, err, sizeof err);
    if (r.abandoned) {
        /* the running jobs still hold the spec: leave without freeing or waiting for them */
        fprintf(stderr, "gearsweep run: second signal: running jobs abandoned; %zu/%zu done and written to %s; "
                        "--resume runs the rest\n", r.p.done, r.p.total, a.out_dir);
        fflush(NULL);
        _exit(gs_status_exit_code(GS_INTERRUPTED));
    }
    sigaction(SIGINT, &old_int, NULL);
    sigaction(SIGTERM, &old_term, NULL);
    rc = gs_status_exit_code(st);
    if (st == GS_INTERRUPTED)
        fprintf(stderr, "gearsweep run: %s (%s)\n", err, a.out_dir);
    else if (st != GS_OK)
        fprintf(stderr, "gearsweep run: %s\n", err);
    else if (!a.quiet)
        fprintf(stderr, "gearsweep run: %zu %s done (%zu run now) in %.3g s; wrote %s/summary.csv, poincare.npy, "
                        "manifest.json, timing.csv\n", r.p.total, plural(r.p.total, "job", "jobs"), r.p.ran,
                r.p.elapsed_s, a.out_dir);
    if (st == GS_OK && r.p.failed) {
        fprintf(stderr, "gearsweep run: %zu of %zu %s failed (status and message in summary.csv)\n", r.p.failed,
                r.p.total, plural(r.p.total, "job", "jobs"));
        rc = EXIT_JOBS_FAILED;
    }
    plan_free(&s);
    return rc;
}

static int cmd_merge(int argc, char **argv)
{
    sweep_args a;
    char err[1024];
    if (parse_sweep_args(argc, argv, &a, err, sizeof err) != 0) {
        fprintf(stderr, "gearsweep merge: %s\n", err);
        return 2;
    }
    char cmdline[8192];
    manifest_command_line(argc, argv, cmdline, sizeof cmdline);
    sweep_result r;
    gs_status st = merge_shards(a.dirs, a.n_dirs, a.out_dir, a.max_jobs, GEARSWEEP_VERSION, cmdline, &r, err, sizeof err);
    if (st != GS_OK) {
        fprintf(stderr, "gearsweep merge: %s\n", err);
        return gs_status_exit_code(st);
    }
    fprintf(stderr, "gearsweep merge: %d %s, %zu %s (%zu failed) → %s\n", a.n_dirs,
            plural((size_t)a.n_dirs, "shard", "shards"), r.p.done, plural(r.p.done, "job", "jobs"), r.p.failed,
            a.out_dir);
    return r.p.failed ? EXIT_JOBS_FAILED : 0;
}

int cli_main(int argc, char **argv)
{
    if (argc < 2 || !strcmp(argv[1], "-h") || !strcmp(argv[1], "--help") || !strcmp(argv[1], "help")) {
        print_usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    if (!strcmp(argv[1], "--version")) {
        sundials_info si;
        char line[2048];
        sundials_info_get(&si);
        sundials_info_line(&si, line, sizeof line);
        printf("gearsweep %s\n%s\n", GEARSWEEP_VERSION, line);
        return 0;
    }
    int command = -1;
    for (int c = 0; c < N_COMMANDS; c++)
        if (!strcmp(argv[1], commands[c].name)) command = c;
    if (command < 0) {
        fprintf(stderr, "gearsweep: unknown command '%s'\n", argv[1]);
        print_usage(stderr);
        return 2;
    }
    for (int i = 2; i < argc; i++)
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) return print_command_usage(command);
    if (!strcmp(argv[1], "hbm")) return cli_hbm(argc, argv);
    if (!strcmp(argv[1], "attractors")) return cli_attractors(argc, argv);
    if (!strcmp(argv[1], "expand")) return cmd_expand(argc, argv);
    if (!strcmp(argv[1], "run")) return cmd_run(argc, argv);
    if (!strcmp(argv[1], "merge")) return cmd_merge(argc, argv);
    cli_args a;
    char err[512];
    if (parse_args(argc, argv, &a, err, sizeof err) != 0) {
        fprintf(stderr, "gearsweep %s: %s\n", argv[1], err);
        return 2;
    }
    if (!strcmp(argv[1], "params")) return cmd_params(&a);
    return cmd_sim(&a);
}
