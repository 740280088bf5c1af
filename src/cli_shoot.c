/* cli_shoot.c — `gearsweep shoot`: periodic orbits by shooting, their branches in one
 * [model] parameter, their bifurcations, branch switching at period doublings, and with
 * shoot.curve_param the bifurcation curves in two parameters (shoot.h, continuation.h,
 * branches.h, bifcurves.h).
 *
 * Part of the CLI layer (it prints).  Reads [model], [run] and [shoot] from SPEC and --set
 * (a bare KEY that names a [shoot] key is that key: from, to, step, …); the starts come
 * from shoot.start (a transient from rest, a close return, harmonic balance), from a
 * sweep's jobs (--from RUNDIR --job N …: their final states in the journal, each with the
 * period its summary.csv row detected), or from the
 * attractors of a [basins] run (--attractors DIR: each representative job run again from
 * its own start).  A start whose configuration differs from this run's in a [model] key
 * other than the continuation parameter is refused: its state is another model's.
 *
 * DIR holds (each written crash-safe, store.h):
 *   branch.csv           one row per point of every branch
 *   multipliers.npy      branch, point, Re μ₀…μ₉, Im μ₀…μ₉ (entry 9 is the neutral 1 when floating)
 *   states.npy           branch, point, parameter, the state at phase 0 (SI): any point can be re-run
 *   poincare.npy         branch, point, k, parameter, the state at k T_c (k < p)
 *   bifurcations.csv     every located bifurcation, bifurcation_states.npy their orbits at phase 0
 *   branches.csv         one row per branch: its start, parent, period, range and how it ended
 *   cascade.csv          period-doubling cascades with the ratios of successive intervals
 *   bifurcation_curves.csv, slices.csv   (curve_param ≠ none) the two-parameter curves
 *   manifest.json
 */
#include "cli_shoot.h"

#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "bifcurves.h"
#include "branches.h"
#include "cli.h"
#include "cli_options.h"
#include "manifest.h"
#include "params.h"
#include "plan.h"
#include "shoot_start.h"
#include "spec.h"
#include "store.h"
#include "sweepdir.h"
#include "wallclock.h"

static const char *const obs_names[OBS_DISPLACEMENTS] = {"y_p", "z_p", "y_g", "z_g", "x", "delta_y"};

/* ---- the command line ---- */

typedef struct {
    const char *spec, *out_dir;
    cli_list sets;
    int force;
    long threads;
    const char *from_dir;       /* --from RUNDIR */
    cli_list jobs;              /* --job N, repeatable */
    long job;                   /* the first of them (−1: none) */
    const char *direction;      /* --direction up|down */
    const char *attractors;     /* --attractors DIR */
    long attr_point, attr_id;   /* --attractor POINT:ID (−1: every one) */
} shoot_args;

static int parse_attractor(const char *v, void *to)
{
    long *pid = to;
    int used = 0;
    return sscanf(v, "%ld:%ld%n", &pid[0], &pid[1], &used) == 2 && !v[used] && pid[0] >= 0 && pid[1] >= 0 ? 0 : -1;
}

static const char *const directions[] = {"up", "down", NULL};

/* Returns 0, or the exit code 2 after a message on stderr. */
static int parse_shoot_args(int argc, char **argv, shoot_args *a)
{
    memset(a, 0, sizeof *a);
    a->job = a->attr_point = a->attr_id = -1;
    long attr[2] = {-1, -1};
    const cli_option options[] = {
        {.name = "--set", .kind = CLI_LIST, .to = &a->sets, .needs = "KEY=VALUE"},
        {.name = "-o", .alias = "--output", .kind = CLI_TEXT, .to = &a->out_dir, .value = "DIR",
         .needs = "a directory", .required = 1},
        {.name = "--force", .kind = CLI_FLAG, .to = &a->force},
        {.name = "-j", .kind = CLI_COUNT, .to = &a->threads, .needs = "a thread count", .lo = 1, .hi = 4096},
        {.name = "--from", .kind = CLI_TEXT, .to = &a->from_dir, .needs = "a run directory"},
        {.name = "--job", .kind = CLI_LIST, .to = &a->jobs, .needs = "a job id (0, 1, …: expand lists them)"},
        {.name = "--direction", .kind = CLI_TEXT, .to = &a->direction, .needs = "up or down", .choices = directions},
        {.name = "--attractors", .kind = CLI_TEXT, .to = &a->attractors,
         .needs = "the directory of a [basins] run (its attractors.csv)"},
        {.name = "--attractor", .kind = CLI_CHECKED, .to = attr, .needs = "POINT:ID (a row of attractors.csv)",
         .check = parse_attractor},
    };
    cli_list spec = {.n = 0};
    const cli_command c = {.synopsis = cli_synopsis("shoot"), .options = options,
                           .n_options = sizeof options / sizeof *options, .operand = "SPEC file",
                           .min_operands = 0, .max_operands = 1, .operands = &spec};
    char err[1024];
    const char *bad = NULL;
    if (cli_options_parse(&c, argc, argv, 2, err, sizeof err) != GS_OK) bad = err;
    a->spec = spec.n ? spec.item[0] : NULL;
    a->attr_point = attr[0], a->attr_id = attr[1];
    for (int i = 0; !bad && i < a->jobs.n; i++) {
        char *end;
        const long j = strtol(a->jobs.item[i], &end, 10);
        if (!*a->jobs.item[i] || *end || j < 0) bad = "--job needs a job id (0, 1, …: expand lists them)";
        if (i == 0) a->job = j;
    }
    if (!bad && (a->from_dir != NULL) != (a->job >= 0)) bad = "--from RUNDIR and --job N go together";
    if (!bad && a->direction && !a->from_dir) bad = "--direction goes with --from RUNDIR --job N";
    if (!bad && a->from_dir && a->attractors) bad = "--from and --attractors are two kinds of start: give one";
    if (!bad && a->attr_point >= 0 && !a->attractors) bad = "--attractor goes with --attractors DIR";
    if (bad) {
        fprintf(stderr, "gearsweep shoot: %s\n", bad);
        return 2;
    }
    return 0;
}

/* ---- the configuration ---- */

typedef struct {
    gs_config cfg;
    spec_origin origin;
    char *text;
    size_t len;
    sweep_plan plan;            /* --from / --attractors: the run's spec */
    int have_plan;
} shoot_config_src;

/* --set KEY=VALUE with a bare KEY of [shoot] (from, to, step, …, which [hbm] has too) is
 * shoot.KEY. */
static gs_status apply_set(gs_config *cfg, spec_origin *origin, const char *set, char *err, size_t errlen)
{
    const char *eq = strchr(set, '=');
    char buf[512];
    if (eq && !memchr(set, '.', (size_t)(eq - set)) && (size_t)(eq - set) < 64) {
        char key[64];
        snprintf(key, sizeof key, "%.*s", (int)(eq - set), set);
        if (config_find("shoot", key)) {
            snprintf(buf, sizeof buf, "shoot.%s", set);
            set = buf;
        }
    }
    return spec_apply_set(cfg, origin, set, err, errlen);
}

/* Defaults, SPEC, --set, the cross-key checks. */
static gs_status load_config(const shoot_args *a, shoot_config_src *c, char *err, size_t errlen)
{
    config_defaults(&c->cfg);
    gs_status st = GS_OK;
    if (a->spec) {
        struct stat sb;
        if (stat(a->spec, &sb) == 0 && S_ISDIR(sb.st_mode))
            return gs_fail(err, errlen, GS_ERR_INPUT,
                           "%s: a directory, not a spec file (--from RUNDIR --job N starts from a sweep's job)", a->spec);
        if ((st = spec_read_file(a->spec, &c->text, &c->len, err, errlen)) != GS_OK) return st;
        if ((st = spec_parse(a->spec, c->text, c->len, &c->cfg, &c->origin, NULL, NULL, err, errlen)) != GS_OK)
            return st;
    }
    for (int i = 0; i < a->sets.n && st == GS_OK; i++) st = apply_set(&c->cfg, &c->origin, a->sets.item[i], err, errlen);
    char msg[512];
    if (st == GS_OK && (st = config_validate(&c->cfg, msg, sizeof msg)) != GS_OK) spec_locate(&c->origin, msg, err, errlen);
    return st;
}

/* A start's configuration (a run's job) against this run's: every [model] key but the
 * continuation parameter must agree. */
static gs_status same_model(const gs_config *run, const gs_config *job, const config_key *param, const char *what,
                            char *err, size_t errlen)
{
    for (size_t i = 0; i < config_key_count(); i++) {
        const config_key *k = config_key_at(i);
        if (strcmp(k->section, "model") || k == param) continue;
        const double a = config_get_user(run, k), b = config_get_user(job, k);
        if (a == b || fabs(a - b) <= 1e-12 * fmax(fabs(a), fabs(b))) continue;
        char va[64], vb[64];
        config_format(job, k, vb, sizeof vb);
        config_format(run, k, va, sizeof va);
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "%s ran with %s = %s, this run has %s = %s: its state belongs to another configuration (give "
                       "the same [model] keys, or no SPEC to take the run's)", what, k->name, vb, k->name, va);
    }
    return GS_OK;
}

/* ---- the starts ---- */

/* The state a sweep's job ended with, at phase 0. */
static gs_status job_state(const sweep_plan *plan, const char *dir, size_t job, int down, const gs_config *cfg,
                           double *s, char *err, size_t errlen)
{
    const size_t unit = job * (size_t)plan->n_dir + (size_t)down;
    gs_status st = sweepdir_final_state(dir, plan, unit, s, err, errlen);
    if (st != GS_OK) return st;
    /* transient = auto ends a job on a whole common period; a fixed window where it ends */
    gear_derived d;
    if ((st = params_derive(&cfg->model, &d, err, errlen)) != GS_OK) return st;
    double t_from, t_to;
    run_window(&cfg->run, &d, &t_from, &t_to);
    return cfg->run.transient == TRANSIENT_AUTO ? GS_OK : shoot_start_advance(cfg, t_to, s, err, errlen);
}

/* The fields of a CSV line without quotes (attractors.csv's, summary.csv's first columns),
 * in place. */
static int split_fields(char *line, char **f, int max)
{
    int n = 0;
    for (char *p = line; n < max;) {
        f[n++] = p;
        char *c = strchr(p, ',');
        if (!c) break;
        *c = '\0';
        p = c + 1;
    }
    return n;
}

/* The period summary.csv of DIR reports for the unit (job, down) — its stroboscopic
 * period, the common period where poincare = auto —, or 0 when it has none (aperiodic,
 * not determined, no file). */
static int unit_period(const char *dir, long job, int down)
{
    char path[4096], line[8192], *f[512];
    snprintf(path, sizeof path, "%s/summary.csv", dir);
    FILE *fp = fopen(path, "r");
    if (!fp) return 0;
    int cj = -1, cd = -1, cp = -1, nf = 0, period = 0;
    if (fgets(line, sizeof line, fp)) {
        line[strcspn(line, "\r\n")] = '\0';
        nf = split_fields(line, f, 512);
        for (int i = 0; i < nf; i++) {
            if (!strcmp(f[i], "job")) cj = i;
            if (!strcmp(f[i], "direction")) cd = i;
            if (!strcmp(f[i], "period")) cp = i;
        }
    }
    while (cj >= 0 && cp >= 0 && fgets(line, sizeof line, fp)) {
        line[strcspn(line, "\r\n")] = '\0';
        if (split_fields(line, f, 512) < nf || strtol(f[cj], NULL, 10) != job) continue;
        if (cd >= 0 && strcmp(f[cd], down ? "down" : "up")) continue;
        period = (int)strtol(f[cp], NULL, 10);
        break;
    }
    fclose(fp);
    return period > 0 && period <= 64 ? period : 0;
}

/* --from RUNDIR --job N …: each job's final state (SPEC must agree with the run's
 * configuration; without SPEC the run's is this one's), with the period summary.csv gives
 * it (else shoot.period). */
static gs_status starts_from_jobs(const shoot_args *a, shoot_config_src *c, branch_start **starts, int *n, char *err,
                                  size_t errlen)
{
    char spec[4096];
    snprintf(spec, sizeof spec, "%s/spec.ini", a->from_dir);
    gs_status st = plan_load(spec, 10000000, &c->plan, err, errlen);
    c->have_plan = 1;
    if (st != GS_OK) return st;
    const sweep_plan *s = &c->plan;
    if (s->n_dir == 2 && !a->direction)
        return gs_fail(err, errlen, GS_ERR_INPUT, "--job %ld: the run went up and down: say --direction up or down", a->job);
    if (!(*starts = calloc((size_t)a->jobs.n, sizeof **starts))) return gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
    const int down = a->direction && !strcmp(a->direction, "down");
    for (int i = 0; i < a->jobs.n && st == GS_OK; i++) {
        const long jn = strtol(a->jobs.item[i], NULL, 10);
        if ((size_t)jn >= s->n_jobs)
            return gs_fail(err, errlen, GS_ERR_INPUT, "--job %ld: %s has jobs 0 … %zu", jn, spec, s->n_jobs - 1);
        gs_config job;
        if ((st = plan_config(s, (size_t)jn, &job, err, errlen)) != GS_OK) return st;
        if (!a->spec && i == 0) {
            /* the run's configuration with this command's [shoot] and --set on top (a --set
             * of a [model] key then makes it another model than the job's: refused below) */
            gs_config run = job;
            run.shoot = c->cfg.shoot;
            for (int k = 0; k < a->sets.n && st == GS_OK; k++) st = apply_set(&run, &c->origin, a->sets.item[k], err, errlen);
            if (st != GS_OK) return st;
            c->cfg = run;
        }
        const config_key *param = config_find("model", shoot_param_names[c->cfg.shoot.param]);
        char what[4200];
        snprintf(what, sizeof what, "--from %s --job %ld", a->from_dir, jn);
        if ((st = same_model(&c->cfg, &job, param, what, err, errlen)) != GS_OK) return st;
        branch_start *b = &(*starts)[i];
        b->lambda = config_get_user(&job, param);
        const int p = unit_period(a->from_dir, jn, down);
        b->period = p > 0 ? p : c->cfg.shoot.period;
        snprintf(b->label, sizeof b->label, "job %ld%s%s", jn, a->direction ? " " : "", a->direction ? a->direction : "");
        st = job_state(s, a->from_dir, (size_t)jn, down, &job, b->state, err, errlen);
        *n = i + 1;
    }
    return st;
}

/* --attractors DIR: one start per settled attractor row (or the one --attractor names),
 * its representative job run again from its own start; period from the row. */
static gs_status starts_from_attractors(const shoot_args *a, shoot_config_src *c, branch_start **starts, int *n,
                                        char *err, size_t errlen)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/spec.ini", a->attractors);
    gs_status st = plan_load(path, 10000000, &c->plan, err, errlen);
    c->have_plan = 1;
    if (st != GS_OK) return st;
    snprintf(path, sizeof path, "%s/attractors.csv", a->attractors);
    FILE *fp = fopen(path, "r");
    if (!fp) return gs_fail(err, errlen, GS_ERR_INPUT, "%s: cannot open (run `gearsweep attractors %s` first)", path, a->attractors);
    char line[8192], *f[64];
    int col_point = -1, col_id = -1, col_rep = -1, col_period = -1, nf = 0, cap = 0;
    if (fgets(line, sizeof line, fp)) {
        line[strcspn(line, "\r\n")] = '\0';
        nf = split_fields(line, f, 64);
        for (int i = 0; i < nf; i++) {
            if (!strcmp(f[i], "point")) col_point = i;
            if (!strcmp(f[i], "attractor")) col_id = i;
            if (!strcmp(f[i], "representative")) col_rep = i;
            if (!strcmp(f[i], "period")) col_period = i;
        }
    }
    if (col_point < 0 || col_id < 0 || col_rep < 0 || col_period < 0) {
        fclose(fp);
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: not an attractors.csv (no point, attractor, representative or period column)", path);
    }
    const config_key *param = config_find("model", shoot_param_names[c->cfg.shoot.param]);
    *n = 0;
    for (int row = 2; st == GS_OK && fgets(line, sizeof line, fp); row++) {
        line[strcspn(line, "\r\n")] = '\0';
        if (split_fields(line, f, 64) < nf) continue;
        const long point = strtol(f[col_point], NULL, 10), id = strtol(f[col_id], NULL, 10);
        const long rep = strtol(f[col_rep], NULL, 10), period = strtol(f[col_period], NULL, 10);
        if (id < 0 || period < 1) continue; /* unsettled, or aperiodic: no orbit to shoot */
        if (a->attr_point >= 0 && (point != a->attr_point || id != a->attr_id)) continue;
        if (rep < 0 || (size_t)rep >= c->plan.n_jobs) {
            st = gs_fail(err, errlen, GS_ERR_INPUT, "%s:%d: representative %ld is not a job of %s/spec.ini", path, row, rep,
                         a->attractors);
            break;
        }
        gs_config job;
        if ((st = plan_config(&c->plan, (size_t)rep, &job, err, errlen)) != GS_OK) break;
        if (!a->spec && *n == 0) {
            /* without SPEC the run's configuration, this command's [shoot] and --set on top */
            gs_config run = job;
            run.shoot = c->cfg.shoot;
            for (int k = 0; k < a->sets.n && st == GS_OK; k++) st = apply_set(&run, &c->origin, a->sets.item[k], err, errlen);
            if (st != GS_OK) break;
            c->cfg = run;
        }
        char what[4200];
        snprintf(what, sizeof what, "%s:%d (job %ld)", path, row, rep);
        if ((st = same_model(&c->cfg, &job, param, what, err, errlen)) != GS_OK) break;
        if (*n == cap) {
            cap = cap ? 2 * cap : 8;
            branch_start *q = realloc(*starts, (size_t)cap * sizeof *q);
            if (!q) {
                st = gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
                break;
            }
            *starts = q;
        }
        branch_start *b = &(*starts)[*n];
        memset(b, 0, sizeof *b);
        b->lambda = config_get_user(&job, param);
        b->period = (int)period;
        snprintf(b->label, sizeof b->label, "attractor %ld of point %ld (job %ld)", id, point, rep);
        /* the representative's own start ([basins] runs have no continuation: unit = job) */
        double own[BASINS_STATE];
        const double *s0 = plan_unit_start(&c->plan, (size_t)rep * (size_t)c->plan.n_dir, NULL, own);
        if ((st = shoot_start_transient(&job, s0, b->state, err, errlen)) != GS_OK) break;
        (*n)++;
    }
    fclose(fp);
    if (st == GS_OK && *n == 0)
        st = gs_fail(err, errlen, GS_ERR_INPUT, "%s: no periodic attractor%s", path,
                     a->attr_point >= 0 ? " with that POINT:ID" : "");
    return st;
}

/* The start of shoot.start at the [model] value. */
static gs_status start_own(const gs_config *cfg, const config_key *param, branch_start *b, char *err, size_t errlen)
{
    memset(b, 0, sizeof *b);
    b->lambda = config_get_user(cfg, param);
    b->period = cfg->shoot.period;
    return shoot_start_config(cfg, b->period, b->state, b->label, sizeof b->label, err, errlen);
}

/* ---- outputs ---- */

static void csv_number(FILE *fp, double v)
{
    if (isfinite(v)) fprintf(fp, ",%.10g", v);
    else fputc(',', fp);
}

/* A text field, quoted when it holds a comma or a quote. */
static void csv_text(FILE *fp, const char *s)
{
    if (!strpbrk(s, ",\"\n")) {
        fprintf(fp, ",%s", s);
        return;
    }
    fputs(",\"", fp);
    for (; *s; s++) {
        if (*s == '"') fputc('"', fp);
        fputc(*s == '\n' ? ' ' : *s, fp);
    }
    fputc('"', fp);
}

static gs_status open_csv(store_file *f, const char *dir, const char *name, char *err, size_t errlen)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    return store_open(f, path, err, errlen);
}

static size_t count_points(const branch_result *r, int n)
{
    size_t c = 0;
    for (int i = 0; i < n; i++) c += r[i].curve.n;
    return c;
}

/* The branch's index in the files: slice s of a two-parameter run prefixes its own. */
typedef struct {
    const branch_result *r;
    int n;
    double slice_value;        /* NaN: no slices */
    int slice;
} result_set;

static void point_row(FILE *fp, const result_set *rs, int b, size_t i)
{
    const cont_point *pt = &rs->r[b].curve.pts[i];
    if (isfinite(rs->slice_value)) fprintf(fp, "%d,%.10g,", rs->slice, rs->slice_value);
    fprintf(fp, "%d,%zu,%d,%.12g", b, i, rs->r[b].curve.period, pt->lambda);
    const obs_result *o = &pt->meas.obs;
    for (int c = 0; c < OBS_DISPLACEMENTS; c++) {
        csv_number(fp, o->stat[c].p2p * 1e6);
        csv_number(fp, o->stat[c].mean * 1e6);
    }
    fprintf(fp, ",%s", observe_regime_name(o->regime));
    for (int z = 0; z < SHOOT_ZONES; z++) {
        csv_number(fp, pt->meas.u_min[z] * 1e6);
        csv_number(fp, pt->meas.u_max[z] * 1e6);
    }
    fprintf(fp, ",%d,%.10g,%d", pt->info.max_multiplier < 1.0, pt->info.max_multiplier, pt->info.floating);
    fprintf(fp, ",%s", bif_kind_names[pt->bif]);
    csv_number(fp, pt->bif_at);
    fprintf(fp, ",%s,%d,%.3g\n", pt->contact, pt->info.iters, pt->info.residual);
}

static void point_header(FILE *fp, const char *param, int slices, const char *curve_param)
{
    if (slices) fprintf(fp, "slice,%s,", curve_param);
    fprintf(fp, "branch,point,period,%s", param);
    for (int c = 0; c < OBS_DISPLACEMENTS; c++) fprintf(fp, ",%s_p2p_um,%s_mean_um", obs_names[c], obs_names[c]);
    fputs(",regime", fp);
    for (int z = 0; z < SHOOT_ZONES; z++) fprintf(fp, ",%s_min_um,%s_max_um", shoot_zone_names[z], shoot_zone_names[z]);
    fputs(",stable,max_multiplier,floating,bifurcation,bifurcation_at,contact,newton_iters,residual\n", fp);
}

/* branch.csv, multipliers.npy, states.npy, poincare.npy of one or more result sets. */
static gs_status write_points(const char *dir, const char *param, const result_set *sets, int n_sets,
                              const char *curve_param, char *err, size_t errlen)
{
    store_file f;
    gs_status st = open_csv(&f, dir, "branch.csv", err, errlen);
    if (st != GS_OK) return st;
    const int slices = isfinite(sets[0].slice_value);
    point_header(f.fp, param, slices, curve_param);
    size_t rows = 0, prows = 0;
    for (int s = 0; s < n_sets; s++) {
        rows += count_points(sets[s].r, sets[s].n);
        for (int b = 0; b < sets[s].n; b++) prows += sets[s].r[b].curve.n * (size_t)sets[s].r[b].curve.period;
    }
    const size_t lead = slices ? 2 : 0, mcols = lead + 2 + 2 * SHOOT_N, scols = lead + 3 + SHOOT_N,
                 pcols = lead + 4 + SHOOT_N;
    double *mu = malloc((rows ? rows : 1) * mcols * sizeof *mu), *sv = malloc((rows ? rows : 1) * scols * sizeof *sv);
    double *pc = malloc((prows ? prows : 1) * pcols * sizeof *pc);
    if (!mu || !sv || !pc) {
        free(mu), free(sv), free(pc);
        store_abort(&f);
        return gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
    }
    size_t r = 0, q = 0;
    for (int s = 0; s < n_sets; s++)
        for (int b = 0; b < sets[s].n; b++)
            for (size_t i = 0; i < sets[s].r[b].curve.n; i++, r++) {
                const cont_point *pt = &sets[s].r[b].curve.pts[i];
                point_row(f.fp, &sets[s], b, i);
                double *m = mu + r * mcols, *v = sv + r * scols;
                if (slices) m[0] = v[0] = sets[s].slice, m[1] = v[1] = sets[s].slice_value;
                m[lead] = v[lead] = b;
                m[lead + 1] = v[lead + 1] = (double)i;
                memcpy(m + lead + 2, pt->info.mu_re, SHOOT_N * sizeof *m);
                memcpy(m + lead + 2 + SHOOT_N, pt->info.mu_im, SHOOT_N * sizeof *m);
                v[lead + 2] = pt->lambda;
                memcpy(v + lead + 3, pt->S, SHOOT_N * sizeof *v);
                for (int k = 0; k < sets[s].r[b].curve.period; k++, q++) {
                    double *w = pc + q * pcols;
                    if (slices) w[0] = sets[s].slice, w[1] = sets[s].slice_value;
                    w[lead] = b, w[lead + 1] = (double)i, w[lead + 2] = k, w[lead + 3] = pt->lambda;
                    memcpy(w + lead + 4, pt->poincare + (size_t)k * SHOOT_N, SHOOT_N * sizeof *w);
                }
            }
    st = store_commit(&f, err, errlen);
    char path[4096];
    if (st == GS_OK) snprintf(path, sizeof path, "%s/multipliers.npy", dir), st = store_npy_write(path, mu, rows, mcols, err, errlen);
    if (st == GS_OK) snprintf(path, sizeof path, "%s/states.npy", dir), st = store_npy_write(path, sv, rows, scols, err, errlen);
    if (st == GS_OK) snprintf(path, sizeof path, "%s/poincare.npy", dir), st = store_npy_write(path, pc, prows, pcols, err, errlen);
    free(mu), free(sv), free(pc);
    return st;
}

/* bifurcations.csv and bifurcation_states.npy. */
static gs_status write_bifurcations(const char *dir, const char *param, const result_set *sets, int n_sets,
                                    const char *curve_param, char *err, size_t errlen)
{
    store_file f;
    gs_status st = open_csv(&f, dir, "bifurcations.csv", err, errlen);
    if (st != GS_OK) return st;
    const int slices = isfinite(sets[0].slice_value);
    if (slices) fprintf(f.fp, "slice,%s,", curve_param);
    fprintf(f.fp, "branch,period,after_point,kind,%s,contact,max_multiplier,critical_multiplier,y_p_um,z_p_um,y_g_um,x_um\n",
            param);
    size_t rows = 0;
    for (int s = 0; s < n_sets; s++)
        for (int b = 0; b < sets[s].n; b++) rows += sets[s].r[b].curve.nbif;
    const size_t lead = slices ? 2 : 0, cols = lead + 3 + SHOOT_N;
    double *sv = malloc((rows ? rows : 1) * cols * sizeof *sv);
    if (!sv) {
        store_abort(&f);
        return gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
    }
    size_t r = 0;
    for (int s = 0; s < n_sets; s++)
        for (int b = 0; b < sets[s].n; b++)
            for (size_t k = 0; k < sets[s].r[b].curve.nbif; k++, r++) {
                const cont_bif *x = &sets[s].r[b].curve.bifs[k];
                if (slices) fprintf(f.fp, "%d,%.10g,", sets[s].slice, sets[s].slice_value);
                fprintf(f.fp, "%d,%d,%zu,%s", b, sets[s].r[b].curve.period, x->after, bif_kind_names[x->kind]);
                csv_number(f.fp, x->lambda);
                fprintf(f.fp, ",%s", x->contact);
                csv_number(f.fp, x->info.max_multiplier);
                csv_number(f.fp, x->mu);
                csv_number(f.fp, x->S[Q_YP] * 1e6);
                csv_number(f.fp, x->S[Q_ZP] * 1e6);
                csv_number(f.fp, x->S[Q_YG] * 1e6);
                csv_number(f.fp, x->S[Q_X] * 1e6);
                fputc('\n', f.fp);
                double *v = sv + r * cols;
                if (slices) v[0] = sets[s].slice, v[1] = sets[s].slice_value;
                v[lead] = b, v[lead + 1] = (double)k, v[lead + 2] = x->lambda;
                memcpy(v + lead + 3, x->S, SHOOT_N * sizeof *v);
            }
    st = store_commit(&f, err, errlen);
    char path[4096];
    snprintf(path, sizeof path, "%s/bifurcation_states.npy", dir);
    if (st == GS_OK) st = store_npy_write(path, sv, rows, cols, err, errlen);
    free(sv);
    return st;
}

/* branches.csv and cascade.csv. */
static gs_status write_branches(const char *dir, const char *param, const result_set *sets, int n_sets,
                                const branch_start *starts, const char *curve_param, char *err, size_t errlen)
{
    store_file f;
    gs_status st = open_csv(&f, dir, "branches.csv", err, errlen);
    if (st != GS_OK) return st;
    const int slices = isfinite(sets[0].slice_value);
    if (slices) fprintf(f.fp, "slice,%s,", curve_param);
    fprintf(f.fp, "branch,start,start_from,parent,parent_bifurcation,level,period,segments,points,%s_min,%s_max,"
                  "origin,failed,duplicate,status,end\n", param, param);
    for (int s = 0; s < n_sets; s++)
        for (int b = 0; b < sets[s].n; b++) {
            const branch_result *x = &sets[s].r[b];
            double lo = INFINITY, hi = -INFINITY;
            for (size_t i = 0; i < x->curve.n; i++) lo = fmin(lo, x->curve.pts[i].lambda), hi = fmax(hi, x->curve.pts[i].lambda);
            if (slices) fprintf(f.fp, "%d,%.10g,", sets[s].slice, sets[s].slice_value);
            fprintf(f.fp, "%d,%d", b, x->start);
            csv_text(f.fp, starts ? starts[x->start].label : "");
            fprintf(f.fp, ",%d,%d,%d,%d,%d,%zu", x->parent, x->parent_bif, x->level, x->curve.period, x->curve.m, x->curve.n);
            csv_number(f.fp, lo);
            csv_number(f.fp, hi);
            csv_number(f.fp, x->origin);
            fprintf(f.fp, ",%d,%d,%s", x->curve.failed, x->duplicate, gs_status_name(x->status));
            csv_text(f.fp, x->status == GS_OK ? x->curve.end : x->message);
            fputc('\n', f.fp);
        }
    if ((st = store_commit(&f, err, errlen)) != GS_OK) return st;
    if ((st = open_csv(&f, dir, "cascade.csv", err, errlen)) != GS_OK) return st;
    if (slices) fprintf(f.fp, "slice,%s,", curve_param);
    fprintf(f.fp, "cascade,start,level,branch,period,%s,interval,ratio\n", param);
    for (int s = 0; s < n_sets && st == GS_OK; s++) {
        branch_cascade *c = NULL;
        int nc = 0;
        if ((st = branches_cascades(sets[s].r, sets[s].n, &c, &nc, err, errlen)) != GS_OK) break;
        for (int k = 0; k < nc; k++)
            for (int l = 0; l < c[k].n; l++) {
                if (slices) fprintf(f.fp, "%d,%.10g,", sets[s].slice, sets[s].slice_value);
                fprintf(f.fp, "%d,%d,%d,%d,%d,%.12g", k, c[k].start, l + 1, c[k].child[l], c[k].period[l], c[k].at[l]);
                const double d0 = l > 0 ? c[k].at[l] - c[k].at[l - 1] : NAN;
                const double dm = l > 1 ? c[k].at[l - 1] - c[k].at[l - 2] : NAN;
                csv_number(f.fp, d0);
                csv_number(f.fp, dm / d0);
                fputc('\n', f.fp);
            }
        free(c);
    }
    if (st != GS_OK) {
        store_abort(&f);
        return st;
    }
    return store_commit(&f, err, errlen);
}

static gs_status write_manifest(int argc, char **argv, const shoot_args *a, const shoot_config_src *c, char *err,
                                size_t errlen)
{
    char cmdline[8192];
    manifest_command_line(argc, argv, cmdline, sizeof cmdline);
    const manifest_info mi = {.command = "shoot", .version = GEARSWEEP_VERSION, .command_line = cmdline,
                              .spec_path = a->spec, .spec_text = c->text, .spec_len = c->len, .sets = a->sets.item,
                              .n_sets = a->sets.n, .job = a->job, .direction = a->direction,
                              .from = a->from_dir ? a->from_dir : a->attractors};
    return manifest_write_config(a->out_dir, &mi, &c->cfg, &c->origin, err, errlen);
}

/* The exit code of the branches (1: a start found no orbit, or a branch ended in a Newton
 * failure — the message names the parameter and the last good point), printed. */
static int report(const char *param, const result_set *sets, int n_sets, const branch_start *starts)
{
    int rc = 0;
    for (int s = 0; s < n_sets; s++)
        for (int b = 0; b < sets[s].n; b++) {
            const branch_result *x = &sets[s].r[b];
            char where[96] = "";
            if (isfinite(sets[s].slice_value)) snprintf(where, sizeof where, " (slice %d)", sets[s].slice);
            if (x->status == GS_INTERRUPTED) {
                fprintf(stderr, "gearsweep shoot: branch %d%s: %s\n", b, where, x->message);
            } else if (x->status != GS_OK) {
                fprintf(stderr, "gearsweep shoot: branch %d%s from %s at %s = %.10g: %s\n", b, where,
                        starts ? starts[x->start].label : "its start", param, x->origin, x->message);
                rc = 1;
            } else if (x->curve.failed) {
                fprintf(stderr, "gearsweep shoot: branch %d%s (period %d) stops short: %s: %s\n", b, where, x->curve.period,
                        param, x->curve.end);
                rc = 1;
            }
        }
    return rc;
}

static void print_summary(const char *dir, const char *param, const result_set *set)
{
    for (int b = 0; b < set->n; b++) {
        const branch_result *x = &set->r[b];
        if (x->status != GS_OK) continue;
        printf("  branch %d: period %d, %zu points%s", b, x->curve.period, x->curve.n, x->duplicate ? " (duplicate)" : "");
        if (x->curve.n)
            printf(", %s %.6g … %.6g", param, x->curve.pts[0].lambda, x->curve.pts[x->curve.n - 1].lambda);
        printf("\n");
        for (size_t k = 0; k < x->curve.nbif; k++) {
            const cont_bif *f = &x->curve.bifs[k];
            printf("    %-5s at %s = %.10g%s%s\n", bif_kind_names[f->kind], param, f->lambda, f->contact[0] ? "  " : "",
                   f->contact);
        }
    }
    printf("  wrote %s/branch.csv, multipliers.npy, states.npy, poincare.npy, bifurcations.csv, branches.csv, "
           "cascade.csv, manifest.json\n", dir);
}

/* bifurcation_curves.csv and slices.csv. */
static gs_status write_curves(const char *dir, const char *p1, const char *p2, const bif_slice *s, int ns,
                              const bif_curve *c, int nc, char *err, size_t errlen)
{
    store_file f;
    gs_status st = open_csv(&f, dir, "bifurcation_curves.csv", err, errlen);
    if (st != GS_OK) return st;
    fprintf(f.fp, "curve,kind,period,contact,closed,point,%s,%s,slice\n", p1, p2);
    for (int k = 0; k < nc; k++)
        for (size_t i = 0; i < c[k].n; i++)
            fprintf(f.fp, "%d,%s,%d,%s,%d,%zu,%.10g,%.10g,%d\n", k, bif_kind_names[c[k].kind], c[k].period, c[k].contact,
                    c[k].closed, i, c[k].lambda1[i], c[k].lambda2[i], c[k].slice[i]);
    if ((st = store_commit(&f, err, errlen)) != GS_OK) return st;
    if ((st = open_csv(&f, dir, "slices.csv", err, errlen)) != GS_OK) return st;
    fprintf(f.fp, "slice,%s,refinement,status,branches,message\n", p2);
    for (int i = 0; i < ns; i++) {
        fprintf(f.fp, "%d,%.10g,%d,%s,%d", i, s[i].value, s[i].refinement, gs_status_name(s[i].status), s[i].n);
        csv_text(f.fp, s[i].message);
        fputc('\n', f.fp);
    }
    return store_commit(&f, err, errlen);
}

/* shoot.curve_param ≠ none: the slices and their curves (bifcurves.h), written with the
 * slice in front of every row; the exit code. */
static int bifcurves_command(const branch_plan *pl, const char *dir, char *err, size_t errlen)
{
    const shoot_settings *k = &pl->cfg.shoot;
    const bif_grid g = {.param2 = config_find("model", shoot_curve_names[k->curve_param]), .from = k->curve_from,
                        .to = k->curve_to, .step = k->curve_step, .refine = k->curve_refine};
    if (g.param2 == pl->param) {
        fprintf(stderr, "gearsweep: shoot: curve_param: %s is param already\n", g.param2->name);
        return 2;
    }
    bif_slice *s = NULL;
    bif_curve *c = NULL;
    int ns = 0, nc = 0;
    const double t0 = wallclock_seconds();
    gs_status st = bifcurves_run(pl, &g, &s, &ns, &c, &nc, err, errlen);
    if (st != GS_OK) {
        fprintf(stderr, "gearsweep: shoot: %s\n", err);
        return gs_status_exit_code(st);
    }
    result_set *sets = calloc((size_t)ns, sizeof *sets);
    int rc = 0;
    if (!sets) st = gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
    for (int i = 0; sets && i < ns; i++) {
        sets[i] = (result_set){.r = s[i].r, .n = s[i].n, .slice_value = s[i].value, .slice = i};
        if (s[i].status != GS_OK) fprintf(stderr, "gearsweep shoot: slice %d: %s\n", i, s[i].message), rc = 1;
    }
    const char *p1 = pl->param->name, *p2 = g.param2->name;
    if (st == GS_OK) rc |= report(p1, sets, ns, NULL);
    if (st == GS_OK) st = write_points(dir, p1, sets, ns, p2, err, errlen);
    if (st == GS_OK) st = write_bifurcations(dir, p1, sets, ns, p2, err, errlen);
    if (st == GS_OK) st = write_branches(dir, p1, sets, ns, NULL, p2, err, errlen);
    if (st == GS_OK) st = write_curves(dir, p1, p2, s, ns, c, nc, err, errlen);
    if (st != GS_OK) {
        fprintf(stderr, "gearsweep: %s\n", err);
        rc = gs_status_exit_code(st);
    } else {
        printf("gearsweep shoot: %d slices of %s (%s), %d curves, %.3g s\n", ns, p2, p1, nc, wallclock_seconds() - t0);
        for (int i = 0; i < nc; i++)
            printf("  curve %d: %s%s%s of period %d, %zu points%s, %s %.6g … %.6g\n", i, bif_kind_names[c[i].kind],
                   c[i].contact[0] ? " " : "", c[i].contact, c[i].period, c[i].n, c[i].closed ? " (closed)" : "", p2,
                   c[i].lambda2[0], c[i].lambda2[c[i].n - 1]);
        printf("  wrote %s/bifurcation_curves.csv, slices.csv, branch.csv, bifurcations.csv, branches.csv, … "
               "manifest.json\n", dir);
    }
    free(sets);
    bifcurves_free(s, ns, c, nc);
    return rc;
}

/* ---- the command ---- */

/* SIGINT, SIGTERM or SIGHUP while branches are traced: the first has every branch end at
 * its next point and what was found written (exit 130); a second one at least
 * SECOND_SIGNAL_NS later exits at once, writing nothing.  One sooner is the first one
 * delivered twice, not a person insisting: timeout(1), for one, signals both the command
 * and its process group, and a batch system may signal every process of a job. */
#define SECOND_SIGNAL_NS 1000000000LL
static volatile sig_atomic_t shoot_signals;
static long long first_signal_ns;

static long long monotonic_ns(void)
{
    struct timespec t;
    /* clock_gettime is async-signal-safe (POSIX) */
    if (clock_gettime(CLOCK_MONOTONIC, &t) != 0) return 0;
    return (long long)t.tv_sec * 1000000000LL + t.tv_nsec;
}

static void on_shoot_signal(int sig)
{
    (void)sig;
    const long long now = monotonic_ns();
    if (shoot_signals == 0) {
        first_signal_ns = now;
        shoot_signals = 1;
        static const char msg[] = "gearsweep shoot: signal: every branch stops at its next point, and what was found is "
                                  "written (another signal a second or more later exits at once)\n";
        const ssize_t w = write(STDERR_FILENO, msg, sizeof msg - 1);
        (void)w;
    } else if (now - first_signal_ns >= SECOND_SIGNAL_NS) {
        _exit(gs_status_exit_code(GS_INTERRUPTED));
    }
}

/* Progress on stderr while branches are traced, from whichever thread gains a point: a line
 * every 10 s. */
typedef struct {
    const char *param;
    double t0, last;
    long points;
} shoot_progress;

static void on_point(void *ctx, const cont_branch_view *v)
{
    shoot_progress *p = ctx;
#pragma omp critical(shoot_progress)
    {
        p->points++;
        const double now = wallclock_seconds();
        if (now - p->last >= 10.0) {
            p->last = now;
            fprintf(stderr, "gearsweep shoot: %ld points in %.0f s; a period-%d branch at %s = %.10g (its %zu points)\n",
                    p->points, now - p->t0, v->period, p->param, v->lambda, v->n);
        }
    }
}

static gs_status make_starts(const shoot_args *a, shoot_config_src *c, const branch_plan *pl, branch_start **starts,
                             int *n, char *err, size_t errlen)
{
    gs_status st;
    if (c->cfg.shoot.curve_param > 0) {
        /* every slice starts by shoot.start at its own configuration */
        if (a->attractors || a->from_dir)
            return gs_fail(err, errlen, GS_ERR_INPUT,
                           "curve_param: each slice of the curves starts by shoot.start at its own configuration; "
                           "--from and --attractors give one configuration's states");
        *n = 0;
        return GS_OK;
    }
    if (a->attractors) {
        st = starts_from_attractors(a, c, starts, n, err, errlen);
    } else if (a->from_dir) {
        st = starts_from_jobs(a, c, starts, n, err, errlen);
    } else {
        *starts = calloc(1, sizeof **starts);
        if (!*starts) return gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
        *n = 1;
        st = start_own(&c->cfg, pl->param, *starts, err, errlen);
    }
    for (int i = 0; i < *n && st == GS_OK; i++) st = branches_check_start(pl, (*starts)[i].lambda, err, errlen);
    return st;
}

int cli_shoot(int argc, char **argv)
{
    shoot_args a;
    int rc = parse_shoot_args(argc, argv, &a);
    if (rc) return rc;
    char err[2048];
    shoot_config_src c;
    memset(&c, 0, sizeof c);
    branch_plan pl;
    branch_start *starts = NULL;
    int n_starts = 0;
    gs_status st = load_config(&a, &c, err, sizeof err);
    /* --from without SPEC takes the run's configuration: the plan comes after it */
    if (st == GS_OK) st = branches_plan(&c.cfg, &pl, err, sizeof err);
    if (st == GS_OK) st = manifest_prepare_dir(a.out_dir, "shoot", a.force, err, sizeof err);
    const double t0 = wallclock_seconds();
    if (st == GS_OK) st = make_starts(&a, &c, &pl, &starts, &n_starts, err, sizeof err);
    if (st == GS_OK && (a.from_dir || a.attractors) && !a.spec) st = branches_plan(&c.cfg, &pl, err, sizeof err);
    if (st != GS_OK) {
        fprintf(stderr, "gearsweep: shoot: %s\n", err);
        free(starts);
        free(c.text);
        if (c.have_plan) plan_free(&c.plan);
        return gs_status_exit_code(st);
    }
    pl.threads = (int)a.threads;
    const char *param = pl.param->name;
    shoot_progress progress = {.param = param, .t0 = t0, .last = t0};
    pl.cont.stop = &shoot_signals;
    pl.cont.on_point = on_point;
    pl.cont.ctx = &progress;
    cli_saved_signals saved;
    cli_catch_signals(on_shoot_signal, &saved);
    if (c.cfg.shoot.curve_param > 0) {
        rc = bifcurves_command(&pl, a.out_dir, err, sizeof err);
        if (rc == 0 || rc == 1) {
            gs_status ms = write_manifest(argc, argv, &a, &c, err, sizeof err);
            if (ms != GS_OK) fprintf(stderr, "gearsweep: %s\n", err), rc = gs_status_exit_code(ms);
        }
    } else {
        branch_result *res = NULL;
        int n_res = 0;
        st = branches_run(&pl, starts, n_starts, &res, &n_res, err, sizeof err);
        if (st != GS_OK) {
            fprintf(stderr, "gearsweep: shoot: %s\n", err);
            rc = gs_status_exit_code(st);
        } else {
            const result_set set = {.r = res, .n = n_res, .slice_value = NAN};
            rc = report(param, &set, 1, starts);
            st = write_points(a.out_dir, param, &set, 1, NULL, err, sizeof err);
            if (st == GS_OK) st = write_bifurcations(a.out_dir, param, &set, 1, NULL, err, sizeof err);
            if (st == GS_OK) st = write_branches(a.out_dir, param, &set, 1, starts, NULL, err, sizeof err);
            if (st == GS_OK) st = write_manifest(argc, argv, &a, &c, err, sizeof err);
            if (st != GS_OK) {
                fprintf(stderr, "gearsweep: %s\n", err);
                rc = gs_status_exit_code(st);
            } else {
                printf("gearsweep shoot: %d start%s, %d branch%s of %s, %.3g s\n", n_starts, n_starts == 1 ? "" : "s",
                       n_res, n_res == 1 ? "" : "es", param, wallclock_seconds() - t0);
                print_summary(a.out_dir, param, &set);
            }
        }
        branches_free(res, n_res);
    }
    cli_restore_signals(&saved);
    if (shoot_signals && rc <= 1) {
        fprintf(stderr, "gearsweep shoot: interrupted: the points found so far are written to %s\n", a.out_dir);
        rc = gs_status_exit_code(GS_INTERRUPTED);
    }
    free(starts);
    free(c.text);
    if (c.have_plan) plan_free(&c.plan);
    return rc;
}
