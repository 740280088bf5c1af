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
#include "summary.h"
#include "plan.h"
#include "sweep.h"
#include "wallclock.h"
#include "merge.h"
#include "sweepdir.h"

#define GEARSWEEP_VERSION "0.1.0"

static const char usage_text[] =
    "usage: gearsweep COMMAND [options]\n"
    "\n"
    "commands:\n"
    "  params [SPEC] [--set KEY=VALUE ...] [--markdown]\n"
    "      print every parameter (inputs and derived) and the linearised modes\n"
    "  sim [SPEC] [--set KEY=VALUE ...] -o DIR [--force] [--csv]\n"
    "      integrate one operating point; write DIR/summary.csv, timeseries.npy, spectrum.csv\n"
    "  hbm [SPEC] [--set KEY=VALUE ...] -o DIR [--force]\n"
    "      harmonic balance ([hbm] keys): periodic solution, continued over hbm.from..to in\n"
    "      hbm.param; write DIR/frf.csv (one row per point) and coeffs.npy\n"
    "  expand SPEC [--max-jobs N]\n"
    "      print the sweep's job table (CSV: job + one column per axis); the count on stderr\n"
    "  run SPEC -o DIR [-j N] [--resume] [--shard K/N] [--quiet] [--max-jobs N]\n"
    "      run every job of the sweep; write DIR/summary.csv, poincare.npy, manifest.json, timing.csv\n"
    "  merge DIR... -o DIR [--max-jobs N]\n"
    "      join the shard directories of one sweep into what a single run would have written\n"
    "\n"
    "SPEC is an INI file with [model] and [run] sections; --set KEY=VALUE (or\n"
    "SECTION.KEY=VALUE) overrides it.  Exit codes: 0 ok, 1 run failed, 2 bad input,\n"
    "3 a sweep finished but some of its jobs failed (see summary.csv), 130 interrupted.\n";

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
} cli_args;

static int parse_args(int argc, char **argv, cli_args *a, char *err, size_t errlen)
{
    memset(a, 0, sizeof *a);
    for (int i = 2; i < argc; i++) {
        const char *s = argv[i];
        if (!strcmp(s, "--set")) {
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
    return 0;
}

/* Defaults, then the spec file, then --set; then the cross-key checks. */
static gs_status load_config(const cli_args *a, gs_config *cfg, char *err, size_t errlen)
{
    spec_origin origin;
    memset(&origin, 0, sizeof origin);
    config_defaults(cfg);
    gs_status st;
    if (a->spec && (st = spec_load(a->spec, cfg, &origin, NULL, NULL, err, errlen)) != GS_OK) return st;
    for (int i = 0; i < a->n_sets; i++)
        if ((st = spec_apply_set(cfg, &origin, a->sets[i], err, errlen)) != GS_OK) return st;
    char msg[512];
    if ((st = config_validate(cfg, msg, sizeof msg)) != GS_OK) {
        spec_locate(&origin, msg, err, errlen);
        return st;
    }
    return GS_OK;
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

static int cmd_params(const cli_args *a)
{
    char err[1024];
    gs_config cfg;
    gs_status st = load_config(a, &cfg, err, sizeof err);
    if (st != GS_OK) {
        fprintf(stderr, "gearsweep: %s\n", err);
        return gs_status_exit_code(st);
    }
    gear_model m;
    if ((st = model_init(&m, &cfg.model, err, sizeof err)) != GS_OK) {
        fprintf(stderr, "gearsweep: %s\n", err);
        return gs_status_exit_code(st);
    }
    linear_modes modes;
    if ((st = modes_linear(&m, &modes, err, sizeof err)) != GS_OK) {
        fprintf(stderr, "gearsweep: %s\n", err);
        return gs_status_exit_code(st);
    }
    const gear_derived *d = &m.d;
    const int md = a->markdown;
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
            config_format(&cfg, k, val, sizeof val);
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
    if (md)
        printf("\n**Linearised modes** (clearances closed, mean stiffness)\n\n| mode | frequency (Hz) | damping ratio | resonance speed, mesh order 1 (r/min) |\n|---|---|---|---|\n");
    else
        printf("\n[modes]  (clearances closed, mean stiffness)\n");
    for (int i = 0; i < modes.n; i++) {
        /* ω_m = z_p 2π n/60 equals the mode's frequency at n = 60 f / z_p */
        double n_res = 60.0 * modes.freq_hz[i] / cfg.model.teeth_pinion;
        if (md)
            printf("| %d | %.6g | %.4f | %.1f |\n", i + 1, modes.freq_hz[i], modes.zeta[i], n_res);
        else
            printf("  mode %d: %10.6g Hz  zeta = %.4f  (mesh resonance at %.1f r/min)\n", i + 1, modes.freq_hz[i],
                   modes.zeta[i], n_res);
    }
    return 0;
}

/* ---- sim ---- */

static gs_status write_sim_outputs(const cli_args *a, const job_output *job, char *err, size_t errlen,
                                   size_t *dominant_line, double *dominant_order)
{
    char path[4096];
    gs_status st;
    /* summary.csv */
    store_file f;
    snprintf(path, sizeof path, "%s/summary.csv", a->out_dir);
    if ((st = store_open(&f, path, err, errlen)) != GS_OK) return st;
    size_t row_len;
    char *row = summary_row(job, SUMMARY_SIM, &row_len);
    if (!row) {
        store_abort(&f);
        return gs_fail(err, errlen, GS_ERR_NOMEM, "summary row: out of memory");
    }
    fputs("job,", f.fp);
    summary_header(f.fp, SUMMARY_SIM);
    fprintf(f.fp, "\n0,%s\n", row);
    free(row);
    if ((st = store_commit(&f, err, errlen)) != GS_OK) return st;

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

    /* spectrum.csv: y_p z_p y_g z_g x delta_y in μm */
    *dominant_line = 0;
    *dominant_order = NAN;
    if (o->n_samples >= 2) {
        static const int cols[6] = {1 + Q_YP, 1 + Q_ZP, 1 + Q_YG, 1 + Q_ZG, 1 + Q_X, 1 + MODEL_NSTATE};
        spectrum sp;
        if ((st = spectrum_compute(o->samples, o->n_samples, OBS_TS_COLS, cols, 6, o->sample_dt, &sp, err, errlen)) != GS_OK)
            return st;
        const double f_mesh = job->model.d.omega_m / (2 * M_PI);
        double *table = malloc(sp.n_freq * 8 * sizeof *table);
        if (!table) {
            spectrum_free(&sp);
            return gs_fail(err, errlen, GS_ERR_NOMEM, "spectrum table: out of memory");
        }
        for (size_t j = 0; j < sp.n_freq; j++) {
            table[j * 8 + 0] = j * sp.df;
            table[j * 8 + 1] = j * sp.df / f_mesh;
            for (int k = 0; k < 6; k++) table[j * 8 + 2 + k] = sp.amp[j * 6 + (size_t)k] * 1e6;
        }
        *dominant_line = spectrum_dominant(&sp, 0);
        *dominant_order = *dominant_line * sp.df / f_mesh;
        snprintf(path, sizeof path, "%s/spectrum.csv", a->out_dir);
        st = store_csv_matrix(path, "freq_hz,order,y_p_um,z_p_um,y_g_um,z_g_um,x_um,delta_y_um", table, sp.n_freq, 8,
                              err, errlen);
        free(table);
        spectrum_free(&sp);
        if (st != GS_OK) return st;
    }
    return GS_OK;
}

/* `lyapunov = k`: the k largest exponents continued from where the job ended (its final
 * state and time), averaged over lyapunov_periods stroboscopic periods (MODEL.md §11). */
static int print_lyapunov(const gs_config *cfg, const job_output *job)
{
    char err[1024];
    const lyap_gear_options g = {.k = cfg->run.lyapunov, .periods = cfg->run.lyapunov_periods};
    lyap_result r;
    const double t0 = wallclock_seconds();
    gs_status st = lyapunov_gear(cfg, &g, job->t_final, job->s_final, NULL, &r, err, sizeof err);
    const double wall = wallclock_seconds() - t0;
    if (st != GS_OK) {
        fprintf(stderr, "gearsweep: sim: lyapunov: %s\n", err);
        return gs_status_exit_code(st);
    }
    printf("  Lyapunov exponents   continued from the job's end, averaged over %.6g–%.6g s (%g stroboscopic "
           "periods after one to align), renormalised every mesh period, method erk\n",
           r.t_start, r.t_end, cfg->run.lyapunov_periods);
    for (int j = 0; j < r.k; j++)
        printf("    lambda_%-2d %+12.3f /s  ± %.3f (standard error of %d block averages)\n", j + 1, r.lambda[j],
               r.error[j], r.blocks);
    if (r.k == MODEL_NSTATE)
        printf("    sum        %+12.3f /s  (-tr M^-1 C = %+.3f /s, MODEL.md §11)\n", r.sum,
               -model_damping_trace(&job->model));
    printf("    cost       %ld steps (%ld rejected), %ld RHS evaluations, %.3f s\n", r.stats.steps, r.stats.rejected,
           r.stats.rhs_evals, wall);
    return 0;
}

static int cmd_sim(const cli_args *a)
{
    char err[1024];
    gs_config cfg;
    gs_status st = load_config(a, &cfg, err, sizeof err);
    if (st == GS_OK && !a->out_dir) st = gs_fail(err, sizeof err, GS_ERR_INPUT, "sim: -o DIR is required");
    if (st == GS_OK) st = store_prepare_dir(a->out_dir, a->force, err, sizeof err);
    if (st != GS_OK) {
        fprintf(stderr, "gearsweep: %s\n", err);
        return gs_status_exit_code(st);
    }
    integ_workspace *ws = NULL;
    if ((st = integ_workspace_create(&ws, err, sizeof err)) != GS_OK) {
        fprintf(stderr, "gearsweep: %s\n", err);
        return gs_status_exit_code(st);
    }
    job_output job;
    double t0 = wallclock_seconds();
    const job_options jopt = {.samples_per_period = cfg.run.samples_per_period};
    job_run(ws, &cfg, NULL, &jopt, &job);
    double wall = wallclock_seconds() - t0;
    integ_workspace_free(ws);

    size_t dom_line = 0;
    double dom_order = NAN;
    gs_status wst = write_sim_outputs(a, &job, err, sizeof err, &dom_line, &dom_order);
    const gear_derived *d = &job.model.d;
    const int rc = job.status != GS_OK ? gs_status_exit_code(job.status) : gs_status_exit_code(wst);
    if (job.status != GS_OK) fprintf(stderr, "gearsweep: sim: %s: %s\n", gs_status_text(job.status), job.message);
    if (wst != GS_OK) fprintf(stderr, "gearsweep: %s\n", err);
    if (job.status == GS_OK) {
        const obs_result *r = &job.obs;
        printf("gearsweep sim: n = %g r/min, T_at = %g N m, window %.6g–%.6g s (%.4g mesh periods)\n",
               cfg.model.speed * 60 / (2 * M_PI), cfg.model.torque, r->t_from, r->t_to,
               (r->t_to - r->t_from) / d->mesh_period);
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
            printf("  wrote %s/summary.csv, timeseries.npy (%zu rows), spectrum.csv%s\n", a->out_dir,
                   job.observer.n_samples, a->csv ? ", timeseries.csv" : "");
    }
    int lrc = 0;
    if (job.status == GS_OK && cfg.run.lyapunov > 0) lrc = print_lyapunov(&cfg, &job);
    job_output_free(&job);
    return rc ? rc : lrc;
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

static void command_line(int argc, char **argv, char *out, size_t n)
{
    out[0] = '\0';
    for (int i = 0; i < argc; i++) {
        size_t len = strlen(out);
        const int quote = strpbrk(argv[i], " \t'\"") != NULL;
        snprintf(out + len, n - len, "%s%s%s%s", i ? " " : "", quote ? "'" : "", argv[i], quote ? "'" : "");
    }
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
    fprintf(stderr, "gearsweep expand: %zu jobs (%s of %d axes)%s\n", s.n_jobs, s.mode == PLAN_ZIP ? "zip" : "grid",
            s.n_axes, s.n_dir == 2 ? ", each run up and down (continuation = both)" : "");
    if (s.basins.kind != BASINS_NONE)
        fprintf(stderr, "gearsweep expand: %zu sweep points × %zu starts ([basins] %s)\n", s.n_points,
                s.basins.n_starts, s.basins.kind == BASINS_GRID ? "grid" : "random");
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
    char cmdline[8192];
    command_line(argc, argv, cmdline, sizeof cmdline);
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
        fprintf(stderr, "gearsweep run: %zu jobs done (%zu run now) in %.3g s; wrote %s/summary.csv, poincare.npy, "
                        "manifest.json, timing.csv\n", r.p.total, r.p.ran, r.p.elapsed_s, a.out_dir);
    if (st == GS_OK && r.p.failed) {
        fprintf(stderr, "gearsweep run: %zu of %zu jobs failed (status and message in summary.csv)\n", r.p.failed,
                r.p.total);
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
    command_line(argc, argv, cmdline, sizeof cmdline);
    sweep_result r;
    gs_status st = merge_shards(a.dirs, a.n_dirs, a.out_dir, a.max_jobs, GEARSWEEP_VERSION, cmdline, &r, err, sizeof err);
    if (st != GS_OK) {
        fprintf(stderr, "gearsweep merge: %s\n", err);
        return gs_status_exit_code(st);
    }
    fprintf(stderr, "gearsweep merge: %d shards, %zu jobs (%zu failed) → %s\n", a.n_dirs, r.p.done, r.p.failed,
            a.out_dir);
    return r.p.failed ? EXIT_JOBS_FAILED : 0;
}

int cli_main(int argc, char **argv)
{
    if (argc < 2 || !strcmp(argv[1], "-h") || !strcmp(argv[1], "--help") || !strcmp(argv[1], "help")) {
        fputs(usage_text, argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    if (!strcmp(argv[1], "--version")) {
        printf("gearsweep %s\n", GEARSWEEP_VERSION);
        return 0;
    }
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
    if (!strcmp(argv[1], "sim")) return cmd_sim(&a);
    fprintf(stderr, "gearsweep: unknown command '%s'\n%s", argv[1], usage_text);
    return 2;
}
