/* cli_attractors.c — `gearsweep attractors DIR`: the attractors of a finished run (or of
 * merged shards) and the basin of every job, from DIR/spec.ini and DIR/journal.bin.
 *
 * Part of the CLI layer (it prints); the grouping itself is attractors.h's.  Per sweep point
 * the work units of the point (its [basins] starts, and with continuation = both its up and
 * down runs) are grouped by the attractor they end on; the attractors of successive points
 * (in job order: along the axis of a one-axis sweep) are matched so that an id names the
 * same attractor along the sweep.  Summary values are read by column name from the
 * journal's summary rows (summary.h's header), so columns added there do not move them.
 *
 * What a unit hands to the grouping (attractors.h):
 *   Poincaré points: y_p, y_g, x and their velocities — not z_p, z_g, whose means float
 *     inside the bearing clearance with the start (MODEL.md §6) without making another
 *     attractor, and not δ_y, which the others and the phase determine (MODEL.md §5);
 *   scale of each: its peak-to-peak over the window (velocities: ω_m times that, the
 *     size of a motion at the mesh frequency), at least a tenth of the largest of the
 *     group, so that a coordinate that barely moves is not held to its own solver noise;
 *   features: min, max and mean of y_p, y_g, x and δ_y over the window (MODEL.md §8),
 *     against the largest of their peak-to-peaks.
 *
 * Writes (crash-safe, store.h):
 *   DIR/attractors.csv  point, <axes>, attractor, jobs, fraction, fraction_se, representative,
 *                       period, y_p_p2p_um, y_p_mean_um, delta_y_p2p_um, delta_y_mean_um,
 *                       regime [, branch (continuation = both: up, down)] [, lyap_1];
 *                       one row per attractor of a point (by id), then one of attractor
 *                       −1 for its unsettled jobs if any; fraction of the point's units
 *                       found, standard error √(f(1−f)/N)
 *   DIR/basins.npy      float64 rows job, point, start, attractor [, direction (+1 up,
 *                       −1 down)] by unit; attractor −1 unsettled, −2 not in the journal
 */
#include "cli_attractors.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "attractors.h"
#include "cli.h"
#include "cli_options.h"
#include "journal.h"
#include "params.h"
#include "plan.h"
#include "status.h"
#include "store.h"
#include "summary.h"
#include "sweepdir.h"

/* channels read from the summary: their features, in this order */
enum { CH_YP, CH_YG, CH_X, CH_DY, N_CH, N_FEAT = 3 * N_CH };
static const char *const ch_names[N_CH] = {"y_p", "y_g", "x", "delta_y"};
/* Poincaré coordinates compared: state indices (model.h) into the journal's rows (t first) */
enum { N_PC = 6 };
static const int pc_state[N_PC] = {0, 2, 4, 5, 7, 9};
static const int pc_channel[N_PC] = {CH_YP, CH_YG, CH_X, CH_YP, CH_YG, CH_X};

/* Attractors of successive points are the same one when their features differ by at
 * most this share of the larger response. */
static const double match_max_dist = 0.25;

typedef struct {
    int have, ok;
    int period;                 /* ≥ 1, 0 aperiodic, −1 not determined */
    double min[N_CH], max[N_CH], mean[N_CH], p2p[N_CH];     /* μm */
    char regime[24];
    char lambda1[40];
    size_t n_pc;
    double *pc;                 /* n_pc × N_PC, SI */
} unit_data;

typedef struct {
    const sweep_plan *s;
    unit_data *u;
    char **names;               /* summary row columns */
    int n_names;
    int col_status, col_period, col_regime, col_lambda1;
    int col_stat[N_CH][4];      /* min, max, mean, p2p */
    char *err;
    size_t errlen;
} reader;

/* ---- the summary row ---- */

/* Split a CSV line in place into at most max fields (quotes honoured); the count. */
static int split_csv(char *line, char **field, int max)
{
    int n = 0;
    char *p = line;
    while (n < max) {
        if (*p == '"') {
            char *w = ++p;
            field[n++] = w;
            while (*p && !(*p == '"' && p[1] != '"')) {
                if (*p == '"') p++;
                *w++ = *p++;
            }
            if (*p == '"') p++;
            *w = '\0';
            if (*p != ',') return n;
            p++;
        } else {
            field[n++] = p;
            char *c = strchr(p, ',');
            if (!c) return n;
            *c = '\0';
            p = c + 1;
        }
    }
    return n;
}

static int find_name(const reader *R, const char *name)
{
    for (int i = 0; i < R->n_names; i++)
        if (!strcmp(R->names[i], name)) return i;
    return -1;
}

/* The header of summary rows, split into R->names. */
static gs_status read_header(reader *R)
{
    char *text = NULL;
    size_t len = 0;
    FILE *m = open_memstream(&text, &len);
    if (!m) return gs_fail(R->err, R->errlen, GS_ERR_NOMEM, "out of memory");
    summary_header(m, SUMMARY_SWEEP, R->s->base.run.lyapunov);
    if (fclose(m) != 0) {
        free(text);
        return gs_fail(R->err, R->errlen, GS_ERR_NOMEM, "out of memory");
    }
    int n = 1;
    for (const char *c = text; *c; c++) n += *c == ',';
    R->names = malloc((size_t)n * sizeof *R->names);
    if (!R->names) {
        free(text);
        return gs_fail(R->err, R->errlen, GS_ERR_NOMEM, "out of memory");
    }
    R->n_names = split_csv(text, R->names, n); /* names[0] owns text */
    static const char *const stat[4] = {"min", "max", "mean", "p2p"};
    char name[64];
    R->col_status = find_name(R, "status");
    R->col_period = find_name(R, "period");
    R->col_regime = find_name(R, "regime");
    /* the largest Lyapunov exponent, where the run computed it (lyapunov ≥ 1) */
    R->col_lambda1 = find_name(R, "lyap_1");
    int missing = R->col_status < 0 || R->col_period < 0 || R->col_regime < 0;
    for (int c = 0; c < N_CH; c++)
        for (int k = 0; k < 4; k++) {
            snprintf(name, sizeof name, "%s_%s_um", ch_names[c], stat[k]);
            missing |= (R->col_stat[c][k] = find_name(R, name)) < 0;
        }
    if (missing) return gs_fail(R->err, R->errlen, GS_ERR_INTERNAL, "summary rows lack a column the grouping reads");
    return GS_OK;
}

static double field_number(char **f, int n, int col)
{
    if (col < 0 || col >= n || !f[col][0]) return NAN;
    char *end;
    const double v = strtod(f[col], &end);
    return *end ? NAN : v;
}

static gs_status on_record(void *ctx, const journal_record *r, long offset)
{
    (void)offset;
    reader *R = ctx;
    const sweep_plan *s = R->s;
    if (r->unit >= s->n_units)
        return gs_fail(R->err, R->errlen, GS_ERR_INPUT, "journal: unit %llu beyond the spec's %zu",
                       (unsigned long long)r->unit, s->n_units);
    unit_data *u = &R->u[r->unit];
    if (u->have) return GS_OK;
    u->have = 1;
    char *line = malloc(r->row_len + 1);
    char **f = malloc(((size_t)R->n_names + 1) * sizeof *f);
    if (!line || !f) {
        free(line);
        free(f);
        return gs_fail(R->err, R->errlen, GS_ERR_NOMEM, "out of memory");
    }
    memcpy(line, r->row, r->row_len);
    line[r->row_len] = '\0';
    const int n = split_csv(line, f, R->n_names + 1);
    u->ok = r->status == 0 && R->col_status < n && !strcmp(f[R->col_status], "ok");
    u->period = -1;
    if (R->col_period < n) {
        if (!strcmp(f[R->col_period], "aperiodic"))
            u->period = 0;
        else if (f[R->col_period][0])
            u->period = atoi(f[R->col_period]);
    }
    for (int c = 0; c < N_CH; c++) {
        u->min[c] = field_number(f, n, R->col_stat[c][0]);
        u->max[c] = field_number(f, n, R->col_stat[c][1]);
        u->mean[c] = field_number(f, n, R->col_stat[c][2]);
        u->p2p[c] = field_number(f, n, R->col_stat[c][3]);
        if (!isfinite(u->p2p[c]) || !isfinite(u->mean[c])) u->ok = 0;
    }
    snprintf(u->regime, sizeof u->regime, "%s", R->col_regime < n ? f[R->col_regime] : "");
    if (R->col_lambda1 >= 0 && R->col_lambda1 < n) snprintf(u->lambda1, sizeof u->lambda1, "%s", f[R->col_lambda1]);
    free(f);
    free(line);
    if (u->ok && r->n_poincare > 0) {
        if (!(u->pc = malloc((size_t)r->n_poincare * N_PC * sizeof *u->pc)))
            return gs_fail(R->err, R->errlen, GS_ERR_NOMEM, "out of memory");
        u->n_pc = r->n_poincare;
        for (size_t k = 0; k < u->n_pc; k++)
            for (int c = 0; c < N_PC; c++) u->pc[k * N_PC + c] = r->poincare[k * JOURNAL_PC_COLS + 1 + pc_state[c]];
    }
    return GS_OK;
}

/* ---- grouping ---- */

/* A unit as attractors.h sees it; omega_m scales the velocities. */
static attr_job make_job(const unit_data *u, double omega_m)
{
    attr_job j = {.settled = 0, .period = u->period, .n = u->n_pc, .pts = u->pc, .stride = N_PC, .col0 = 0};
    if (!u->ok || u->period < 0 || u->n_pc < 8) return j;
    double size = 1e-3; /* μm: a floor far below any response of this gear pair */
    for (int c = 0; c < N_CH; c++) size = fmax(size, u->p2p[c]);
    j.size = size;
    double big = 0.0;
    for (int c = 0; c < N_PC; c++) big = fmax(big, u->p2p[pc_channel[c]]);
    big = fmax(big, 1e-3);
    for (int c = 0; c < N_PC; c++) {
        const double disp = fmax(u->p2p[pc_channel[c]], 0.1 * big) * 1e-6; /* m */
        j.scale[c] = c < 3 ? disp : omega_m * disp;
    }
    for (int c = 0; c < N_CH; c++) {
        j.feat[3 * c] = u->min[c];
        j.feat[3 * c + 1] = u->max[c];
        j.feat[3 * c + 2] = u->mean[c];
    }
    j.settled = u->period > 0 || !attractors_converging(u->pc, u->n_pc, N_PC, 0, N_PC, j.scale);
    return j;
}

/* One attractor of one point. */
typedef struct {
    size_t point;
    int id;
    size_t jobs, n;             /* its units, the point's units found */
    size_t rep;                 /* representative unit */
    int dirs;                   /* bit 0: an up unit, bit 1: a down unit */
} attr_row;

typedef struct {
    attr_row *rows;
    size_t n_rows, cap;
    int *unit_id;               /* by unit: id, −1 unsettled, −2 missing */
    /* the ids seen so far with the features and size of their last representative */
    double *known_feat, *known_size;
    int *known_id;
    size_t n_known;
    int next_id;
} attr_table;

static int add_row(attr_table *T, attr_row r)
{
    if (T->n_rows == T->cap) {
        size_t cap = T->cap ? 2 * T->cap : 64;
        attr_row *p = realloc(T->rows, cap * sizeof *p);
        if (!p) return -1;
        T->rows = p;
        T->cap = cap;
    }
    T->rows[T->n_rows++] = r;
    return 0;
}

static int cmp_row(const void *x, const void *y)
{
    const attr_row *a = x, *b = y;
    if (a->point != b->point) return a->point < b->point ? -1 : 1;
    /* unsettled (−1) last */
    const long ia = a->id < 0 ? 1L << 40 : a->id, ib = b->id < 0 ? 1L << 40 : b->id;
    return ia < ib ? -1 : ia > ib;
}

/* Record the attractors of one point under their matched ids. */
static gs_status name_point(attr_table *T, const attr_job *jobs, size_t point, size_t u0, size_t n_u,
                            const int *label, const size_t *rep, size_t groups, size_t found, int n_dir, char *err,
                            size_t errlen)
{
    double *feat = malloc((groups + 1) * N_FEAT * sizeof *feat), *size = malloc((groups + 1) * sizeof *size);
    int *id = malloc((groups + 1) * sizeof *id);
    double *kf = realloc(T->known_feat, (T->n_known + groups + 1) * N_FEAT * sizeof *kf);
    if (kf) T->known_feat = kf;
    double *ks = realloc(T->known_size, (T->n_known + groups + 1) * sizeof *ks);
    if (ks) T->known_size = ks;
    int *ki = realloc(T->known_id, (T->n_known + groups + 1) * sizeof *ki);
    if (ki) T->known_id = ki;
    gs_status st = GS_OK;
    if (!feat || !size || !id || !kf || !ks || !ki) st = gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
    for (size_t g = 0; st == GS_OK && g < groups; g++) {
        memcpy(feat + g * N_FEAT, jobs[rep[g]].feat, N_FEAT * sizeof *feat);
        size[g] = jobs[rep[g]].size;
    }
    if (st == GS_OK)
        T->next_id = attractors_match(T->known_feat, T->known_size, T->known_id, T->n_known, feat, size, groups,
                                      N_FEAT, match_max_dist, T->next_id, id);
    for (size_t g = 0; st == GS_OK && g < groups; g++) {
        attr_row r = {.point = point, .id = id[g], .n = found, .rep = u0 + rep[g]};
        for (size_t i = 0; i < n_u; i++)
            if (label[i] == (int)g) {
                r.jobs++;
                r.dirs |= n_dir == 2 ? 1 << ((u0 + i) % 2) : 0;
            }
        if (add_row(T, r) != 0) st = gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
        /* the id's latest features: a known id is updated, a new one appended */
        size_t k = 0;
        while (k < T->n_known && T->known_id[k] != id[g]) k++;
        if (k == T->n_known) T->n_known++;
        T->known_id[k] = id[g];
        memcpy(T->known_feat + k * N_FEAT, feat + g * N_FEAT, N_FEAT * sizeof *feat);
        T->known_size[k] = size[g];
    }
    for (size_t i = 0; st == GS_OK && i < n_u; i++)
        if (T->unit_id[u0 + i] != -2) T->unit_id[u0 + i] = label[i] >= 0 ? id[label[i]] : -1;
    free(feat);
    free(size);
    free(id);
    return st;
}

static gs_status group_points(const sweep_plan *s, const unit_data *units, attr_table *T, char *err, size_t errlen)
{
    const size_t per_point = s->basins.n_starts * (size_t)s->n_dir;
    attr_job *jobs = malloc(per_point * sizeof *jobs);
    int *label = malloc(per_point * sizeof *label);
    size_t *rep = malloc(per_point * sizeof *rep);
    gs_status st = jobs && label && rep ? GS_OK : gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
    for (size_t p = 0; st == GS_OK && p < s->n_points; p++) {
        const size_t u0 = p * per_point;
        gs_config cfg;
        gear_derived d;
        char msg[512];
        if ((st = plan_config(s, p * s->basins.n_starts, &cfg, msg, sizeof msg)) != GS_OK ||
            (st = params_derive(&cfg.model, &d, msg, sizeof msg)) != GS_OK) {
            st = gs_fail(err, errlen, st, "point %zu: %s", p, msg);
            break;
        }
        size_t found = 0, unsettled = 0;
        for (size_t i = 0; i < per_point; i++) {
            const unit_data *u = &units[u0 + i];
            jobs[i] = make_job(u, d.omega_m);
            found += u->have;
            T->unit_id[u0 + i] = u->have ? -1 : -2;
        }
        const attr_options opt = attractors_default_options(N_PC, N_FEAT);
        const size_t groups = attractors_group(jobs, per_point, &opt, label, rep);
        for (size_t i = 0; i < per_point; i++) {
            if (!units[u0 + i].have) label[i] = -1;
            unsettled += units[u0 + i].have && label[i] < 0;
        }
        st = name_point(T, jobs, p, u0, per_point, label, rep, groups, found, s->n_dir, err, errlen);
        if (st == GS_OK && unsettled) {
            attr_row r = {.point = p, .id = -1, .jobs = unsettled, .n = found, .rep = (size_t)-1};
            for (size_t i = 0; i < per_point; i++)
                if (units[u0 + i].have && label[i] < 0) {
                    if (r.rep == (size_t)-1) r.rep = u0 + i;
                    r.dirs |= s->n_dir == 2 ? 1 << ((u0 + i) % 2) : 0;
                }
            if (add_row(T, r) != 0) st = gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
        }
    }
    free(jobs);
    free(label);
    free(rep);
    if (st == GS_OK) qsort(T->rows, T->n_rows, sizeof *T->rows, cmp_row);
    return st;
}

/* ---- outputs ---- */

static void csv_value(FILE *fp, double v)
{
    if (isfinite(v))
        fprintf(fp, ",%.10g", v);
    else
        fputs(",", fp);
}

static gs_status write_csv(const char *dir, const sweep_plan *s, const unit_data *units, const attr_table *T,
                           int lambda, char *err, size_t errlen)
{
    char path[4096];
    sweepdir_path(path, sizeof path, dir, "attractors.csv");
    store_file f;
    gs_status st = store_open(&f, path, err, errlen);
    if (st != GS_OK) return st;
    fputs("point", f.fp);
    for (int a = 0; a < s->n_axes; a++) fprintf(f.fp, ",%s", s->axes[a].key->name);
    fputs(",attractor,jobs,fraction,fraction_se,representative,period,y_p_p2p_um,y_p_mean_um,delta_y_p2p_um,"
          "delta_y_mean_um,regime", f.fp);
    if (s->n_dir == 2) fputs(",branch", f.fp);
    if (lambda) fputs(",lyap_1", f.fp);
    fputc('\n', f.fp);
    size_t idx[PLAN_MAX_AXES];
    for (size_t i = 0; i < T->n_rows; i++) {
        const attr_row *r = &T->rows[i];
        const unit_data *u = &units[r->rep];
        const double frac = r->n ? (double)r->jobs / (double)r->n : NAN;
        plan_indices(s, r->point * s->basins.n_starts, idx);
        fprintf(f.fp, "%zu", r->point);
        for (int a = 0; a < s->n_axes; a++) fprintf(f.fp, ",%s", s->axes[a].values[idx[a]]);
        fprintf(f.fp, ",%d,%zu", r->id, r->jobs);
        csv_value(f.fp, frac);
        csv_value(f.fp, sqrt(frac * (1.0 - frac) / (double)r->n));
        fprintf(f.fp, ",%zu", r->rep / (size_t)s->n_dir);
        if (r->id < 0) {
            fputs(",,,,,,unsettled", f.fp);
        } else {
            if (u->period > 0)
                fprintf(f.fp, ",%d", u->period);
            else
                fputs(",aperiodic", f.fp);
            csv_value(f.fp, u->p2p[CH_YP]);
            csv_value(f.fp, u->mean[CH_YP]);
            csv_value(f.fp, u->p2p[CH_DY]);
            csv_value(f.fp, u->mean[CH_DY]);
            fprintf(f.fp, ",%s", u->regime);
        }
        if (s->n_dir == 2)
            fprintf(f.fp, ",%s", r->dirs == 3 ? "up down" : r->dirs == 1 ? "up" : r->dirs == 2 ? "down" : "");
        if (lambda) fprintf(f.fp, ",%s", r->id < 0 ? "" : u->lambda1);
        fputc('\n', f.fp);
    }
    return store_commit(&f, err, errlen);
}

static gs_status write_npy(const char *dir, const sweep_plan *s, const attr_table *T, char *err, size_t errlen)
{
    const size_t cols = s->n_dir == 2 ? 5 : 4;
    double *m = malloc(s->n_units * cols * sizeof *m);
    if (!m) return gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
    for (size_t u = 0; u < s->n_units; u++) {
        const size_t job = u / (size_t)s->n_dir;
        double *r = m + u * cols;
        r[0] = (double)job;
        r[1] = (double)plan_point(s, job);
        r[2] = (double)plan_start(s, job);
        r[3] = (double)T->unit_id[u];
        if (cols == 5) r[4] = u % 2 ? -1.0 : 1.0;
    }
    char path[4096];
    sweepdir_path(path, sizeof path, dir, "basins.npy");
    gs_status st = store_npy_write(path, m, s->n_units, cols, err, errlen);
    free(m);
    return st;
}

/* A short table on stdout: per point, each attractor's fraction. */
static void print_table(const sweep_plan *s, const unit_data *units, const attr_table *T)
{
    size_t idx[PLAN_MAX_AXES];
    for (size_t i = 0; i < T->n_rows; i++) {
        const attr_row *r = &T->rows[i];
        if (i == 0 || T->rows[i - 1].point != r->point) {
            plan_indices(s, r->point * s->basins.n_starts, idx);
            printf("point %zu", r->point);
            for (int a = 0; a < s->n_axes; a++) printf(" %s = %s", s->axes[a].key->name, s->axes[a].values[idx[a]]);
            printf(" (%zu jobs)\n", r->n);
        }
        const double f = (double)r->jobs / (double)r->n;
        if (r->id < 0) {
            printf("  unsettled    %5zu jobs  %.4f ± %.4f\n", r->jobs, f, sqrt(f * (1 - f) / (double)r->n));
            continue;
        }
        const unit_data *u = &units[r->rep];
        char per[16];
        snprintf(per, sizeof per, u->period > 0 ? "period %d" : "aperiodic", u->period);
        printf("  attractor %-3d%5zu jobs  %.4f ± %.4f  %-10s y_p p2p %8.4f um  mean %8.4f um  %s\n", r->id, r->jobs,
               f, sqrt(f * (1 - f) / (double)r->n), per, u->p2p[CH_YP], u->mean[CH_YP], u->regime);
    }
}

/* DIR and --max-jobs; 0, or the exit code 2 after saying what is wrong. */
static int parse_attractors_args(int argc, char **argv, const char **dir, size_t *max_jobs)
{
    long n = 1000000;
    const cli_option options[] = {
        {.name = "--max-jobs", .kind = CLI_COUNT, .to = &n, .needs = "a whole number ≥ 1", .lo = 1, .hi = 1e12},
    };
    cli_list dirs = {.n = 0};
    const cli_command c = {.synopsis = cli_synopsis("attractors"), .options = options, .n_options = 1,
                           .operand = "run directory", .min_operands = 1, .max_operands = 1, .operands = &dirs};
    char err[1024];
    if (cli_options_parse(&c, argc, argv, 2, err, sizeof err) != GS_OK) {
        fprintf(stderr, "gearsweep attractors: %s\n", err);
        return 2;
    }
    *dir = dirs.item[0];
    *max_jobs = (size_t)n;
    return 0;
}

/* Every finished unit of DIR's journal into R->u, after checking that the journal is
 * the one of DIR/spec.ini. */
static gs_status read_journal(const char *dir, const sweep_plan *s, reader *R, char *err, size_t errlen)
{
    char path[4096];
    journal_header h;
    sweepdir_path(path, sizeof path, dir, "journal.bin");
    gs_status st = journal_read_header(path, &h, err, errlen);
    if (st == GS_OK && (h.hash != s->hash || h.n_units != s->n_units))
        st = gs_fail(err, errlen, GS_ERR_INPUT, "%s: journal belongs to another spec than %s/spec.ini", path, dir);
    if (st == GS_OK) st = journal_scan(path, &h, on_record, R, NULL, NULL, err, errlen);
    return st;
}

static void free_attractors(const sweep_plan *s, unit_data *units, reader *R, attr_table *T)
{
    for (size_t u = 0; units && u < s->n_units; u++) free(units[u].pc);
    free(units);
    if (R->names) free(R->names[0]);
    free(R->names);
    free(T->rows);
    free(T->unit_id);
    free(T->known_feat);
    free(T->known_size);
    free(T->known_id);
}

int cli_attractors(int argc, char **argv)
{
    const char *dir;
    size_t max_jobs;
    const int bad = parse_attractors_args(argc, argv, &dir, &max_jobs);
    if (bad) return bad;
    char err[1024], path[4096];
    sweep_plan s;
    sweepdir_path(path, sizeof path, dir, "spec.ini");
    gs_status st = plan_load(path, max_jobs, &s, err, sizeof err);
    unit_data *units = NULL;
    attr_table T = {0};
    reader R = {.s = &s, .err = err, .errlen = sizeof err};
    if (st == GS_OK && !(units = calloc(s.n_units, sizeof *units)))
        st = gs_fail(err, sizeof err, GS_ERR_NOMEM, "out of memory");
    if (st == GS_OK && !(T.unit_id = malloc(s.n_units * sizeof *T.unit_id)))
        st = gs_fail(err, sizeof err, GS_ERR_NOMEM, "out of memory");
    R.u = units;
    if (st == GS_OK) st = read_header(&R);
    if (st == GS_OK) st = read_journal(dir, &s, &R, err, sizeof err);
    if (st == GS_OK) st = group_points(&s, units, &T, err, sizeof err);
    if (st == GS_OK) st = write_csv(dir, &s, units, &T, R.col_lambda1 >= 0, err, sizeof err);
    if (st == GS_OK) st = write_npy(dir, &s, &T, err, sizeof err);
    int rc = gs_status_exit_code(st);
    if (st != GS_OK) {
        fprintf(stderr, "gearsweep attractors: %s\n", err);
    } else {
        print_table(&s, units, &T);
        fprintf(stderr, "gearsweep attractors: %zu points, %d attractors; wrote %s/attractors.csv, basins.npy\n",
                s.n_points, T.next_id, dir);
    }
    free_attractors(&s, units, &R, &T);
    plan_free(&s);
    return rc;
}
