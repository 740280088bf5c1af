/* cli.c — subcommands `params` and `sim` (and the dispatch for the others). */
#include "cli.h"
#include "cli_hbm.h"
#include "cli_attractors.h"
#include "cli_options.h"
#include "cli_shoot.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include "basins.h"
#include "integ.h"
#include "job.h"
#include "lyapunov.h"
#include "model.h"
#include "modes.h"
#include "numtext.h"
#include "params.h"
#include "spec.h"
#include "status.h"
#include "sundials_info.h"
#include "plan.h"
#include "sweep.h"
#include "wallclock.h"
#include "merge.h"
#include "manifest.h"
#include "simdir.h"
#include "sweepdir.h"

/* One entry per command: its synopsis and what it does (the usage text and `CMD --help`). */
static const struct {
    const char *name, *synopsis, *what;
} commands[] = {
    {"params", "params [SPEC] [--set KEY=VALUE ...] [--markdown | --json]",
     "print every parameter (inputs and derived) and the linearised modes;\n"
     "      --json: every key and derived quantity with its symbol, unit and value, as JSON\n"},
    {"sim", "sim [SPEC|RUNDIR] [--set KEY=VALUE ...] -o DIR [--force] [--csv] [--job N [--direction up|down] [--from RUNDIR]]",
     "integrate one operating point; write DIR/summary.csv, timeseries.npy, spectrum.csv, manifest.json;\n"
     "      --job N: job N of the sweep SPEC (of RUNDIR/spec.ini), from the state its chain handed it\n"
     "      in RUNDIR's journal (continuation)\n"},
    {"hbm", "hbm [SPEC] [--set KEY=VALUE ...] -o DIR [--force]",
     "harmonic balance ([hbm] keys): periodic solution, continued over hbm.from..to in\n"
     "      hbm.param; write DIR/frf.csv (one row per point), coeffs.npy, manifest.json\n"},
    {"shoot",
     "shoot [SPEC] [--set KEY=VALUE ...] -o DIR [--force] [-j N] [--from RUNDIR --job N ... [--direction up|down] | --attractors DIR [--attractor POINT:ID]]",
     "periodic orbits by shooting ([shoot] keys): one, or branches in shoot.param over\n"
     "      shoot.from..to with their Floquet multipliers and bifurcations (and with shoot.curve_param,\n"
     "      the bifurcation curves in two parameters); write DIR/branch.csv, bifurcations.csv, states.npy, …\n"},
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
    "3 a sweep finished but some of its jobs failed (see summary.csv), 130 interrupted\n"
    "(SIGINT, SIGTERM or SIGHUP: run --resume continues; shoot writes what it found).\n";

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

const char *cli_synopsis(const char *command)
{
    for (int c = 0; c < N_COMMANDS; c++)
        if (!strcmp(command, commands[c].name)) return commands[c].synopsis;
    return command;
}

/* `run` and `merge` when every job ran but some failed: the files are complete, yet a
 * batch script should notice (a failure of the run itself is 1). */
enum { EXIT_JOBS_FAILED = 3 };

/* The arguments of `params` and `sim`. */
typedef struct {
    const char *spec;
    const char *out_dir;
    int markdown, json, force, csv;
    cli_list sets;
    long job;                   /* sim --job N; −1: none */
    const char *direction;      /* sim --direction up|down */
    const char *from;           /* sim --from RUNDIR */
    int argc;
    char **argv;
} cli_args;

static const char *const directions[] = {"up", "down", NULL};

static gs_status parse_args(int argc, char **argv, cli_args *a, char *err, size_t errlen)
{
    memset(a, 0, sizeof *a);
    a->job = -1;
    a->argc = argc;
    a->argv = argv;
    const cli_option sim_options[] = {
        {.name = "--set", .kind = CLI_LIST, .to = &a->sets, .needs = "KEY=VALUE"},
        {.name = "-o", .alias = "--output", .kind = CLI_TEXT, .to = &a->out_dir, .value = "DIR",
         .needs = "a directory", .required = 1},
        {.name = "--force", .kind = CLI_FLAG, .to = &a->force},
        {.name = "--csv", .kind = CLI_FLAG, .to = &a->csv},
        {.name = "--job", .kind = CLI_COUNT, .to = &a->job, .needs = "a job id", .lo = 0,
         .hi = PLAN_MAX_JOBS_LIMIT - 1},
        {.name = "--direction", .kind = CLI_TEXT, .to = &a->direction, .needs = "up or down", .choices = directions},
        {.name = "--from", .kind = CLI_TEXT, .to = &a->from, .needs = "a run directory"},
    };
    const cli_option params_options[] = {
        {.name = "--set", .kind = CLI_LIST, .to = &a->sets, .needs = "KEY=VALUE"},
        {.name = "--markdown", .kind = CLI_FLAG, .to = &a->markdown},
        {.name = "--json", .kind = CLI_FLAG, .to = &a->json},
    };
    const int is_sim = !strcmp(argv[1], "sim");
    cli_list spec = {.n = 0};
    const cli_command c = {
        .synopsis = cli_synopsis(argv[1]), .options = is_sim ? sim_options : params_options,
        .n_options = is_sim ? (int)(sizeof sim_options / sizeof *sim_options)
                            : (int)(sizeof params_options / sizeof *params_options),
        .operand = "SPEC file", .min_operands = 0, .max_operands = 1, .operands = &spec,
    };
    gs_status st = cli_options_parse(&c, argc, argv, 2, err, errlen);
    if (st != GS_OK) return st;
    a->spec = spec.n ? spec.item[0] : NULL;
    if ((a->direction || a->from) && a->job < 0)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s needs --job N", a->direction ? "--direction" : "--from");
    return GS_OK;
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
    for (int i = 0; i < a->sets.n; i++)
        if ((st = spec_apply_set(cfg, &l->origin, a->sets.item[i], err, errlen)) != GS_OK) return st;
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
    gs_status st = plan_load(l->spec_path, PLAN_MAX_JOBS_DEFAULT, &l->plan, err, errlen);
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
    int choices = 0;
    while (k->type == KEY_ENUM && k->choices[choices]) choices++;
    if (choices > 10) {
        /* a list of keys (shoot.param): its help says which */
        snprintf(buf, n, "%s%s… (%d keys)", k->choices[0], bar, choices);
    } else if (k->type == KEY_ENUM) {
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
    const char *const *sections = config_sections;
    static const char *const titles[] = {"**[model]** — the model's parameters (§7)\n\n", "\n**[run]** — protocol and solver\n\n",
                                         "\n**[hbm]** — harmonic balance (`gearsweep hbm`)\n\n",
                                         "\n**[shoot]** — periodic orbits by shooting (`gearsweep shoot`)\n\n"};
    for (int sec = 0; sections[sec]; sec++) {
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

/* The derived quantities of MODEL.md §2 at the configured values, in user units. */
typedef struct { const char *name, *sym, *unit; double v; } derived_row;
enum { N_DERIVED = 14 };

static void derived_rows(const gear_derived *d, derived_row derived[N_DERIVED])
{
    const derived_row rows[N_DERIVED] = {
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
    memcpy(derived, rows, sizeof rows);
}

static void print_derived(const gear_derived *d, int md)
{
    derived_row derived[N_DERIVED];
    derived_rows(d, derived);
    if (md)
        printf("\n**Derived** (§2, at the values above)\n\n| quantity | symbol | unit | value |\n|---|---|---|---|\n");
    else
        printf("\n[derived]\n");
    for (int i = 0; i < N_DERIVED; i++)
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

/* One "name": {"symbol": …, "unit": …, "value": …} member of params --json (value: the
 * key's, or the number v when k is NULL). */
static void json_member(const char *name, const char *symbol, const char *unit, const gs_config *cfg,
                        const config_key *k, double v, int last)
{
    printf("      ");
    manifest_json_string(stdout, name);
    printf(": {\"symbol\": ");
    manifest_json_string(stdout, symbol);
    printf(", \"unit\": ");
    manifest_json_string(stdout, unit);
    printf(", \"value\": ");
    if (k)
        manifest_json_value(stdout, cfg, k);
    else if (isfinite(v))
        printf("%.17g", v);
    else
        printf("null");
    printf("}%s\n", last ? "" : ",");
}

/* `params --json`: {"parameters": {"model": {KEY: {symbol, unit, value}, …}, "run": …,
 * "hbm": …, "shoot": …}, "derived": {NAME: {symbol, unit, value}, …}}, values in user units — the key
 * table the scripts read (scripts/gsresult.py) instead of keeping their own. */
static void print_params_json(const gs_config *cfg, const gear_derived *d)
{
    const char *const *sections = config_sections;
    printf("{\n  \"parameters\": {\n");
    for (int sec = 0; sections[sec]; sec++) {
        printf("    \"%s\": {\n", sections[sec]);
        size_t last = 0;
        for (size_t i = 0; i < config_key_count(); i++)
            if (!strcmp(config_key_at(i)->section, sections[sec])) last = i;
        for (size_t i = 0; i < config_key_count(); i++) {
            const config_key *k = config_key_at(i);
            if (!strcmp(k->section, sections[sec])) json_member(k->name, k->symbol, k->unit, cfg, k, 0, i == last);
        }
        printf("    }%s\n", sections[sec + 1] ? "," : "");
    }
    printf("  },\n  \"derived\": {\n");
    derived_row derived[N_DERIVED];
    derived_rows(d, derived);
    for (int i = 0; i < N_DERIVED; i++)
        json_member(derived[i].name, derived[i].sym, derived[i].unit, cfg, NULL, derived[i].v, i == N_DERIVED - 1);
    printf("  }\n}\n");
}

/* `params`: the configuration, the model made from it and its modes, then the three
 * listings (or, with --json, the keys and derived quantities). */
static int cmd_params(const cli_args *a)
{
    if (a->markdown && a->json) {
        fprintf(stderr, "gearsweep params: --markdown and --json exclude each other\n");
        return 2;
    }
    char err[1024];
    gs_config cfg;
    loaded_config l;
    gs_status st = load_config(a, &cfg, &l, err, sizeof err);
    loaded_free(&l);
    gear_model m;
    linear_modes modes;
    if (st == GS_OK) st = model_init(&m, &cfg.model, err, sizeof err);
    if (st == GS_OK && !a->json) st = modes_linear(&m, &modes, err, sizeof err);
    if (st != GS_OK) {
        fprintf(stderr, "gearsweep: %s\n", err);
        return gs_status_exit_code(st);
    }
    if (a->json) {
        print_params_json(&cfg, &m.d);
        return 0;
    }
    print_keys(&cfg, a->markdown);
    print_derived(&m.d, a->markdown);
    print_modes(&modes, cfg.model.teeth_pinion, a->markdown);
    return 0;
}

/* ---- sim ---- */

/* `lyapunov = k`: the job's k largest exponents of the motion (MODEL.md §11, §12), averaged
 * until λ₁'s standard error met its target or the cap — continued from where it ended (its
 * final state and time), or those of the λ₁ test that ended its transient, just before its
 * window — and its dynamics verdict (dynamics.h) with its reason. */
static void print_lyapunov(const gs_config *cfg, const job_output *job)
{
    const lyap_result *r = &job->lyap;
    const double T_s = run_poincare_period(&cfg->run, &job->model.d);
    printf("  Lyapunov exponents   %s, averaged over %.6g–%.6g s (%.4g stroboscopic periods after one to align: at "
           "least %g and %g s, on until lambda_1's error is within max(%g /s, %g |lambda_1|), at most %g s), "
           "renormalised every mesh period, method erk\n",
           job->transient_end == JOB_END_LYAPUNOV ? "the test that ended the transient" : "continued from the job's end",
           r->t_start, r->t_end, (r->t_end - r->t_start) / T_s, cfg->run.lyapunov_periods, cfg->run.lyapunov_min_s,
           cfg->run.lyapunov_err_abs, cfg->run.lyapunov_err_rel, cfg->run.lyapunov_max_s);
    if (r->neutral)
        printf("    of the motion: the floating axial pair's neutral direction (z_p = z_g shifted alike, exponent 0, "
               "MODEL.md §12) kept out%s\n", r->k == MODEL_NSTATE ? "; lambda_10 is its exact 0" : "");
    else if (r->restarted)
        printf("    of the whole tangent space: an axial bearing touched, so the common axial shift is not neutral "
               "(the average started again without keeping it out)\n");
    for (int j = 0; j < r->k; j++)
        if (r->checks > 0)
            printf("    lambda_%-2d %+12.3f /s  ± %.3f (standard error of %d block averages %.3f, the tolerance's "
                   "share %.3f)\n",
                   j + 1, r->lambda[j], r->error[j], r->blocks, r->stat_error[j], r->tol_error[j]);
        else
            printf("    lambda_%-2d %+12.3f /s  ± %.3f (standard error of %d block averages)\n", j + 1, r->lambda[j],
                   r->error[j], r->blocks);
    if (r->k == MODEL_NSTATE)
        printf("    sum        %+12.3f /s  (-tr M^-1 C = %+.3f /s, MODEL.md §11)\n", r->sum,
               -model_damping_trace(&job->model));
    printf("    cost       %ld steps (%ld rejected), %ld RHS evaluations\n", r->stats.steps, r->stats.rejected,
           r->stats.rhs_evals);
    if (r->checks > 0)
        printf("    tolerance  its share from %d of the intervals integrated again at lyapunov_rtol / %d\n", r->checks,
               LYAP_GEAR_CHECK_FACTOR);
    printf("    switches   %ld located, %ld of them in contacts shorter than a step, %ld not located\n", r->switches,
           r->brief, r->unlocated);
    printf("  dynamics             %s (%zu Poincare points)\n", dynamics_name(job->dynamics), job->observer.n_poincare);
    if (job->message[0]) printf("    %s\n", job->message);
}

/* transient = auto: how the transient ended — the settle test passed (with its period),
 * the aperiodic verdict, the λ₁ test, or none of them before t_end — and where the window
 * starts; then, on a line of its own, what the window's Poincaré points show. */
static void print_settling(const gs_config *cfg, const job_output *job)
{
    const gear_derived *d = &job->model.d;
    const double T_s = run_poincare_period(&cfg->run, d), T_c = d->common_period;
    const double cap = ceil(cfg->run.t_end / T_c - 1e-9) * T_c;
    if (job->transient_s < cap - 1e-9 * T_c && job->transient_end == JOB_END_SETTLED)
        printf("  transient = auto     settled: window from t = %.6g s (%.6g common periods)\n", job->transient_s,
               job->transient_s / T_c);
    else if (job->transient_s < cap - 1e-9 * T_c && job->transient_end == JOB_END_VERDICT)
        printf("  transient = auto     over by the aperiodic verdict: window from t = %.6g s (%.6g common periods)\n",
               job->transient_s, job->transient_s / T_c);
    else if (job->transient_s < cap - 1e-9 * T_c && job->transient_end == JOB_END_LYAPUNOV)
        printf("  transient = auto     over by lambda_1 > 0 beyond its uncertainty: window from t = %.6g s (%.6g "
               "common periods)\n", job->transient_s, job->transient_s / T_c);
    else
        printf("  transient = auto     not settled before t_end = %.6g s: window from t = %.6g s\n", cfg->run.t_end,
               job->transient_s);
    if (job->period > 0)
        printf("  window               period %d at the %.6g s stroboscope\n", job->period, T_s);
    else if (job->creeping > 0)
        printf("  window               repeats with period %d at the %.6g s stroboscope but has not converged: not "
               "settled\n", job->creeping, T_s);
    else
        printf("  window               %s at the %.6g s stroboscope\n",
               job->period == 0 ? "aperiodic" : "period not determined", T_s);
}

/* The manifest of a sim directory: what ran (every key), what the spec, an axis or --set
 * gave, and for a sweep's job which one and where its start state came from. */
static gs_status write_sim_manifest(const cli_args *a, const loaded_config *l, const gs_config *cfg,
                                    const char *from, const double *s0, char *err, size_t errlen)
{
    char cmdline[8192];
    manifest_command_line(a->argc, a->argv, cmdline, sizeof cmdline);
    const manifest_info mi = {
        .command = "sim", .version = GEARSWEEP_VERSION, .command_line = cmdline,
        .spec_path = a->spec ? l->spec_path : NULL,
        .spec_text = l->have_plan ? l->plan.text : l->text, .spec_len = l->have_plan ? l->plan.text_len : l->len,
        .sets = a->sets.item, .n_sets = a->sets.n, .job = a->job,
        .direction = a->direction, .from = from, .start_state = s0,
    };
    return manifest_write_config(a->out_dir, &mi, cfg, &l->origin, err, errlen);
}

/* "y_p = -30 um, x = 5 um": the varied coordinates of a job's own start of [basins]. */
static void describe_start(const sweep_plan *s, size_t job, char *buf, size_t n)
{
    const basins_spec *b = &s->basins;
    double v[BASINS_STATE];
    basins_start_values(b, plan_point(s, job), plan_start(s, job), v);
    buf[0] = '\0';
    for (int i = 0; i < b->n_coords; i++) {
        const size_t at = strlen(buf);
        snprintf(buf + at, n - at, "%s%s = %.12g %s", i ? ", " : "", basins_coord_name(b->coord[i]), v[i],
                 b->coord[i] < MODEL_DOF ? "um" : "m/s");
    }
}

/* The configuration of `sim` (or of `sim --job`) and its start state: s0 stays NULL for
 * rest; *from is the run directory given (--from, or RUNDIR as SPEC), whose journal must be
 * the sweep's.  The start is the plan's rule (plan_unit_start) with what that journal's
 * continuation chain handed the unit. */
static gs_status sim_setup(const cli_args *a, gs_config *cfg, loaded_config *l, double *s0_buf, const double **s0,
                           const char **from, char *err, size_t errlen)
{
    *s0 = NULL;
    *from = NULL;
    if (a->job < 0) return load_config(a, cfg, l, err, errlen);
    gs_status st = load_job_config(a, cfg, l, from, err, errlen);
    if (st != GS_OK) return st;
    const sweep_plan *s = &l->plan;
    double handed[MODEL_NSTATE];
    long v = -1;
    if (*from && (st = sweepdir_start_state(*from, s, l->unit, handed, &v, err, errlen)) != GS_OK) return st;
    const double *start = plan_unit_start(s, l->unit, v >= 0 ? handed : NULL, s0_buf);
    if (start == handed) memcpy(s0_buf, handed, sizeof handed);
    *s0 = start ? s0_buf : NULL;
    if (s->basins.kind != BASINS_NONE) {
        char values[256];
        describe_start(s, (size_t)a->job, values, sizeof values);
        printf("gearsweep sim: job %ld starts from start %zu of its [basins] (%s), as in the sweep\n", a->job,
               plan_start(s, (size_t)a->job), values);
        return GS_OK;
    }
    if (s->base.run.continuation == CONTINUATION_NONE) return GS_OK;
    if (!*from) {
        const size_t c = plan_unit_chain(s, l->unit);
        if (plan_chain_unit(s, c, 0) != l->unit)
            fprintf(stderr,
                    "gearsweep sim: warning: job %ld runs from rest, not from the state its continuation chain "
                    "handed it in the sweep; --from RUNDIR (or RUNDIR as SPEC) takes that state from the sweep's "
                    "journal\n", a->job);
    } else if (v >= 0) {
        const char *d = sweepdir_direction(s, (size_t)v);
        printf("gearsweep sim: job %ld starts from the final state of job %ld%s%s in %s/journal.bin\n", a->job,
               v / s->n_dir, d ? " " : "", d ? d : "", *from);
    } else {
        printf("gearsweep sim: job %ld starts from rest, as in the sweep (the first good job of its chain)\n", a->job);
    }
    return GS_OK;
}

/* What a finished sim reports on stdout: the window, its observables and cost (wall: the
 * job's seconds), the files when they were written (written), then the exponents. */
static void print_sim_report(const cli_args *a, const gs_config *cfg, const job_output *job, double dom_order,
                             double wall, int written)
{
    const gear_derived *d = &job->model.d;
    const obs_result *r = &job->obs;
    printf("gearsweep sim: n = %g r/min, T_at = %g N m, window %.6g–%.6g s (%.4g mesh periods)\n",
           cfg->model.speed * 60 / (2 * M_PI), cfg->model.torque, r->t_from, r->t_to,
           (r->t_to - r->t_from) / d->mesh_period);
    if (cfg->run.transient == TRANSIENT_AUTO) print_settling(cfg, job);
    printf("  contact regime       %s\n", observe_regime_name(r->regime));
    printf("  y_p  p2p %9.4f um   mean %9.4f um\n", r->stat[OBS_YP].p2p * 1e6, r->stat[OBS_YP].mean * 1e6);
    printf("  z_p  p2p %9.4f um   mean %9.4f um (axial means depend on the start: README, the model §6)\n",
           r->stat[OBS_ZP].p2p * 1e6, r->stat[OBS_ZP].mean * 1e6);
    printf("  dynamic mesh force   max F_y / (T_at/r_p) = %.4g\n", r->force_ratio);
    printf("  dominant line of y_p order %.4g of the mesh frequency (%.6g Hz)\n", dom_order,
           dom_order * d->omega_m / (2 * M_PI));
    printf("  cost                 %ld steps (%ld rejected), %ld RHS evaluations, %ld switch restarts, %.3f s\n",
           job->stats.steps, job->stats.rejected, job->stats.rhs_evals, job->stats.switch_restarts, wall);
    if (written)
        printf("  wrote %s/summary.csv, timeseries.npy (%zu rows), spectrum.csv%s, manifest.json\n", a->out_dir,
               job->observer.n_samples, a->csv ? ", timeseries.csv" : "");
    if (job->have_lyap) print_lyapunov(cfg, job);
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
    char msg[512];
    /* sim keeps the window's time history */
    if (st == GS_OK && (st = config_check_timeseries(&cfg, msg, sizeof msg)) != GS_OK)
        spec_locate(&l.origin, msg, err, sizeof err);
    if (st == GS_OK) st = manifest_prepare_dir(a->out_dir, "sim", a->force, err, sizeof err);
    integ_workspace *ws = NULL;
    if (st == GS_OK) st = integ_workspace_create(&ws, err, sizeof err);
    if (st != GS_OK) {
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
    gs_status wst = simdir_write(a->out_dir, &job, l.have_plan ? &l.plan : NULL, l.unit, a->csv, &dom_order, err,
                                 sizeof err);
    if (wst == GS_OK) wst = write_sim_manifest(a, &l, &cfg, from, s0, err, sizeof err);
    loaded_free(&l);
    const int rc = job.status != GS_OK ? gs_status_exit_code(job.status) : gs_status_exit_code(wst);
    if (job.status != GS_OK) fprintf(stderr, "gearsweep: sim: %s: %s\n", gs_status_text(job.status), job.message);
    if (wst != GS_OK) fprintf(stderr, "gearsweep: %s\n", err);
    if (job.status == GS_OK) print_sim_report(a, &cfg, &job, dom_order, wall, wst == GS_OK);
    job_output_free(&job);
    return rc;
}

/* ---- sweeps: expand, run, merge ---- */

/* The arguments of `expand`, `run` and `merge`. */
typedef struct {
    const char *spec;
    const char *out_dir;
    cli_list dirs;              /* the operands: run, expand: the SPEC; merge: the shard directories */
    long threads, max_jobs;
    int resume, quiet;
    int shard[2];               /* K, N */
} sweep_args;

/* The word for n things: "1 job", "2 jobs". */
static const char *plural(size_t n, const char *one, const char *many) { return n == 1 ? one : many; }

/* --shard K/N into shard[0], shard[1]: two whole numbers, 1 ≤ K ≤ N ≤ PLAN_MAX_SHARDS (the
 * limit its option's message names). */
_Static_assert(PLAN_MAX_SHARDS == 2147483647, "--shard's message names another limit");
static int parse_shard(const char *v, void *to)
{
    const char *slash = strchr(v, '/');
    char k_text[64];
    uint64_t k, n;
    if (!slash || (size_t)(slash - v) >= sizeof k_text) return -1;
    snprintf(k_text, sizeof k_text, "%.*s", (int)(slash - v), v);
    if (numtext_whole(slash + 1, 1, PLAN_MAX_SHARDS, &n) != NUMTEXT_OK || numtext_whole(k_text, 1, n, &k) != NUMTEXT_OK)
        return -1;
    int *shard = to;
    shard[0] = (int)k, shard[1] = (int)n;
    return 0;
}

/* the spec's bytes are what the manifest hashes and --resume and merge compare */
static const char no_set[] =
    "the manifest's spec hash must cover everything a sweep runs, so that --resume and merge can check it; put "
    "the key into the spec's [model] or [run] section (a copy of the spec, if it is shared)";

static gs_status parse_sweep_args(int argc, char **argv, sweep_args *a, char *err, size_t errlen)
{
    memset(a, 0, sizeof *a);
    a->shard[0] = a->shard[1] = 1;
    a->max_jobs = PLAN_MAX_JOBS_DEFAULT;
    const int is_run = !strcmp(argv[1], "run"), is_merge = !strcmp(argv[1], "merge");
    const cli_option options[] = {
        {.name = "--max-jobs", .kind = CLI_COUNT, .to = &a->max_jobs, .needs = "a job count", .lo = 1,
         .hi = PLAN_MAX_JOBS_LIMIT},
        {.name = "--set", .kind = CLI_REFUSED, .needs = no_set},
        {.name = "-o", .alias = "--output", .kind = CLI_TEXT, .to = &a->out_dir, .value = "DIR",
         .needs = "a directory", .required = 1},
        {.name = "-j", .kind = CLI_COUNT, .to = &a->threads, .needs = "a thread count", .lo = 1, .hi = 4096},
        {.name = "--resume", .kind = CLI_FLAG, .to = &a->resume},
        {.name = "--quiet", .kind = CLI_FLAG, .to = &a->quiet},
        {.name = "--shard", .kind = CLI_CHECKED, .to = a->shard, .needs = "K/N with 1 ≤ K ≤ N ≤ 2147483647",
         .check = parse_shard},
    };
    /* expand: the first two; merge: the first three; run: all */
    const cli_command c = {
        .synopsis = cli_synopsis(argv[1]), .options = options, .n_options = is_run ? 7 : is_merge ? 3 : 2,
        .operand = is_merge ? "shard directory" : "SPEC file", .min_operands = 1,
        .max_operands = is_merge ? CLI_LIST_MAX : 1, .operands = &a->dirs,
    };
    gs_status st = cli_options_parse(&c, argc, argv, 2, err, errlen);
    if (st == GS_OK && !is_merge) a->spec = a->dirs.item[0];
    return st;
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
    gs_status st = plan_load(a->spec, (size_t)a->max_jobs, s, err, sizeof err);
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
static int warn_window_at_rest(const char *command, const sweep_plan *s, int shard_k, int shard_n)
{
    if (s->base.run.continuation == CONTINUATION_NONE) return 0;
    for (size_t c = 0; c < s->n_chains; c++) {
        if (!plan_chain_in_shard(c, shard_k, shard_n)) continue;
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
    warn_window_at_rest("expand", &s, 1, 1);
    plan_free(&s);
    return 0;
}

static const int interrupting_signals[3] = {SIGINT, SIGTERM, SIGHUP};

void cli_catch_signals(void (*handler)(int), cli_saved_signals *saved)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = handler;
    sa.sa_flags = SA_RESTART;
    sigemptyset(&sa.sa_mask);
    for (int i = 0; i < 3; i++) sigaction(interrupting_signals[i], &sa, &saved->action[i]);
}

void cli_restore_signals(const cli_saved_signals *saved)
{
    for (int i = 0; i < 3; i++) sigaction(interrupting_signals[i], &saved->action[i], NULL);
}

/* SIGINT, SIGTERM or SIGHUP (a closed terminal or ssh session) while a sweep runs: counted,
 * acted on by the runner's supervisor. */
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
    /* about the jobs this run runs: a shard's own */
    size_t few_job = 0;
    const size_t few = plan_fewest_samples(&s, a.shard[0], a.shard[1], &few_job);
    if (few == (size_t)-1)
        fprintf(stderr, "gearsweep run: note: shard %d/%d holds no jobs (the sweep's %zu chain%s go to shards 1–%zu)\n",
                a.shard[0], a.shard[1], s.n_chains, s.n_chains == 1 ? "" : "s", s.n_chains);
    else if (few < 8)
        fprintf(stderr,
                "gearsweep run: warning: the recording window of job %zu holds only %zu stroboscopic sample%s "
                "(fewer than 8); raise record_periods (or the window) to see the response's period\n",
                few_job, few, few == 1 ? "" : "s");
    warn_window_at_rest("run", &s, a.shard[0], a.shard[1]);
    char cmdline[8192];
    manifest_command_line(argc, argv, cmdline, sizeof cmdline);
    progress_state ps = {.tty = isatty(STDERR_FILENO), .last = -1e9};
    sweep_options o = {
        .out_dir = a.out_dir, .threads = (int)a.threads, .resume = a.resume, .shard_k = a.shard[0],
        .shard_n = a.shard[1], .version = GEARSWEEP_VERSION, .command_line = cmdline, .signals = &sweep_signals,
        .progress = a.quiet ? NULL : print_progress, .progress_ctx = &ps,
    };
    cli_saved_signals saved;
    cli_catch_signals(on_sweep_signal, &saved);
    sweep_result r;
    st = sweep_run(&s, &o, &r, err, sizeof err);
    if (r.cut_bytes > 0 && r.cut_records == 0)
        fprintf(stderr, "gearsweep run: %s/journal.bin: its last %ld bytes, from byte %ld, were cut off (a torn or "
                        "damaged record): its job is run again\n", a.out_dir, r.cut_bytes, r.cut_at);
    else if (r.cut_bytes > 0)
        fprintf(stderr, "gearsweep run: %s/journal.bin: its last %ld bytes, from byte %ld, were cut off (a damaged "
                        "or torn record, and %zu complete record%s after it): their jobs are run again\n", a.out_dir,
                r.cut_bytes, r.cut_at, r.cut_records, r.cut_records == 1 ? "" : "s");
    if (r.abandoned) {
        /* the running jobs still hold the spec: leave without freeing or waiting for them */
        fprintf(stderr, "gearsweep run: second signal: running jobs abandoned; %zu/%zu done and written to %s; "
                        "--resume runs the rest\n", r.p.done, r.p.total, a.out_dir);
        fflush(NULL);
        _exit(gs_status_exit_code(GS_INTERRUPTED));
    }
    cli_restore_signals(&saved);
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
    gs_status st = merge_shards(a.dirs.item, a.dirs.n, a.out_dir, (size_t)a.max_jobs, GEARSWEEP_VERSION, cmdline, &r,
                                err, sizeof err);
    if (st != GS_OK) {
        fprintf(stderr, "gearsweep merge: %s\n", err);
        return gs_status_exit_code(st);
    }
    fprintf(stderr, "gearsweep merge: %d %s, %zu %s (%zu failed) → %s\n", a.dirs.n,
            plural((size_t)a.dirs.n, "shard", "shards"), r.p.done, plural(r.p.done, "job", "jobs"), r.p.failed,
            a.out_dir);
    return r.p.failed ? EXIT_JOBS_FAILED : 0;
}

static int dispatch(int argc, char **argv)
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
    if (!strcmp(argv[1], "shoot")) return cli_shoot(argc, argv);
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

/* Everything a command printed has reached its destination, or the command fails: a table
 * on a full disk (expand > /dev/full) is no table. */
static int check_stdout(const char *command, int rc)
{
    errno = 0;
    const int bad = fflush(stdout) != 0 || ferror(stdout);
    if (!bad) return rc;
    fprintf(stderr, "gearsweep%s%s: writing to standard output failed%s%s\n", command ? " " : "", command ? command : "",
            errno ? ": " : "", errno ? strerror(errno) : "");
    return rc ? rc : gs_status_exit_code(GS_ERR_IO);
}

int cli_main(int argc, char **argv)
{
    return check_stdout(argc >= 2 ? argv[1] : NULL, dispatch(argc, argv));
}
