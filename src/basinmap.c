/* basinmap.c — the attractors of a run directory and the basin of every unit
 * (include/basinmap.h): the journal's summary rows and Poincaré points read into units,
 * grouped per point by attractors.h, matched along the sweep, written as attractors.csv
 * and basins.npy.
 */
#include "basinmap.h"
#include "growbuf.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "attractors.h"
#include "journal.h"
#include "numtext.h"
#include "params.h"
#include "store.h"
#include "summary.h"
#include "sweepdir.h"

/* channels read from the summary (basinmap.h's order); their features */
enum { N_CH = BASINMAP_CHANNELS, N_FEAT = 3 * N_CH };
static const char *const ch_names[N_CH] = {"y_p", "y_g", "x", "delta_y"};
/* Poincaré coordinates compared: state indices (model.h) into the journal's rows (t first) */
enum { N_PC = 6 };
static const int pc_state[N_PC] = {0, 2, 4, 5, 7, 9};
static const int pc_channel[N_PC] = {BASINMAP_YP, BASINMAP_YG, BASINMAP_X, BASINMAP_YP, BASINMAP_YG, BASINMAP_X};

/* Attractors of successive points are the same one when their features differ by at
 * most this share of the larger response. */
static const double match_max_dist = 0.25;

typedef struct {
    const sweep_plan *s;
    basinmap_unit *u;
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
    basinmap_unit *u = &R->u[r->unit];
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
        else {
            uint64_t p; /* a period the row holds, read as every count is (numtext.h) */
            if (numtext_whole(f[R->col_period], 1, INT_MAX, &p) == NUMTEXT_OK) u->period = (int)p;
        }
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
static attr_job make_job(const basinmap_unit *u, double omega_m)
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

static int add_row(basinmap *T, basinmap_row r)
{
    basinmap_row *p = grow_array(T->rows, &T->cap, T->n_rows + 1, sizeof *p, 64);
    if (!p) return -1;
    T->rows = p;
    T->rows[T->n_rows++] = r;
    return 0;
}

static int cmp_row(const void *x, const void *y)
{
    const basinmap_row *a = x, *b = y;
    if (a->point != b->point) return a->point < b->point ? -1 : 1;
    /* unsettled (−1) last */
    const long ia = a->id < 0 ? 1L << 40 : a->id, ib = b->id < 0 ? 1L << 40 : b->id;
    return ia < ib ? -1 : ia > ib;
}

/* Record the attractors of one point under their matched ids. */
static gs_status name_point(basinmap *T, const attr_job *jobs, size_t point, size_t u0, size_t n_u,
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
        T->n_attractors = attractors_match(T->known_feat, T->known_size, T->known_id, T->n_known, feat, size,
                                           groups, N_FEAT, match_max_dist, T->n_attractors, id);
    for (size_t g = 0; st == GS_OK && g < groups; g++) {
        basinmap_row r = {.point = point, .id = id[g], .n = found, .rep = u0 + rep[g]};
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

/* Every point's units grouped and named (T->rows, T->unit_id), the rows sorted. */
static gs_status group_points(basinmap *T, char *err, size_t errlen)
{
    const sweep_plan *s = T->s;
    const basinmap_unit *units = T->units;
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
            const basinmap_unit *u = &units[u0 + i];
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
            basinmap_row r = {.point = p, .id = -1, .jobs = unsettled, .n = found, .rep = (size_t)-1};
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
    if (st == GS_OK && T->n_rows > 1) qsort(T->rows, T->n_rows, sizeof *T->rows, cmp_row);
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

static gs_status write_csv(const basinmap *T, const char *dir, char *err, size_t errlen)
{
    const sweep_plan *s = T->s;
    const int lambda = T->have_lambda1;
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
        const basinmap_row *r = &T->rows[i];
        const basinmap_unit *u = &T->units[r->rep];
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
            csv_value(f.fp, u->p2p[BASINMAP_YP]);
            csv_value(f.fp, u->mean[BASINMAP_YP]);
            csv_value(f.fp, u->p2p[BASINMAP_DY]);
            csv_value(f.fp, u->mean[BASINMAP_DY]);
            fprintf(f.fp, ",%s", u->regime);
        }
        if (s->n_dir == 2)
            fprintf(f.fp, ",%s", r->dirs == 3 ? "up down" : r->dirs == 1 ? "up" : r->dirs == 2 ? "down" : "");
        if (lambda) fprintf(f.fp, ",%s", r->id < 0 ? "" : u->lambda1);
        fputc('\n', f.fp);
    }
    return store_commit(&f, err, errlen);
}

static gs_status write_npy(const basinmap *T, const char *dir, char *err, size_t errlen)
{
    const sweep_plan *s = T->s;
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

/* Every finished unit of DIR's journal into R->u, after checking that the journal is
 * the one of DIR/spec.ini; its header into *h, and what of it was not read into m. */
static gs_status read_journal(const char *dir, const sweep_plan *s, reader *R, journal_header *h, basinmap *m,
                              char *err, size_t errlen)
{
    char path[4096];
    long good_end = 0, torn = 0;
    sweepdir_path(path, sizeof path, dir, "journal.bin");
    gs_status st = journal_read_header(path, h, err, errlen);
    if (st == GS_OK && (h->hash != s->hash || h->n_units != s->n_units))
        st = gs_fail(err, errlen, GS_ERR_INPUT, "%s: journal belongs to another spec than %s/spec.ini", path, dir);
    if (st == GS_OK && h->shard_n > 1)
        st = gs_fail(err, errlen, GS_ERR_INPUT,
                     "%s: holds shard %u/%u of the sweep, not the whole run: merge the %u shards (gearsweep merge "
                     "SHARD_DIR... -o ALL), then run attractors on ALL", dir, h->shard_k, h->shard_n, h->shard_n);
    if (st == GS_OK) st = journal_scan(path, h, on_record, R, &good_end, &torn, err, errlen);
    if (st == GS_OK && torn > 0) {
        m->dropped_at = good_end;
        m->dropped_bytes = torn;
        st = journal_count_tail(path, good_end, h->n_units, &m->dropped_records, err, errlen);
    }
    return st;
}

void basinmap_dropped_text(const basinmap *m, char *buf, size_t n)
{
    const int n_chars = snprintf(buf, n, "the journal's last %ld bytes, from byte %ld, were dropped: a record there "
                                 "is damaged or cut short", m->dropped_bytes, m->dropped_at);
    if (m->dropped_records > 0 && n_chars > 0 && (size_t)n_chars < n)
        snprintf(buf + n_chars, n - (size_t)n_chars, ", and %zu complete record%s after it went with it",
                 m->dropped_records, m->dropped_records == 1 ? "" : "s");
}

/* A finished run, whole: every unit in the journal (which a lone shard is not either). */
static gs_status check_finished(const basinmap *m, const char *dir, char *err, size_t errlen)
{
    const sweep_plan *s = m->s;
    size_t found = 0, first_missing = 0;
    for (size_t u = s->n_units; u-- > 0;)
        if (m->units[u].have)
            found++;
        else
            first_missing = u;
    if (found == s->n_units) return GS_OK;
    char dropped[300] = "";
    if (m->dropped_bytes > 0) {
        snprintf(dropped, sizeof dropped, "; ");
        basinmap_dropped_text(m, dropped + 2, sizeof dropped - 2);
    }
    const char *what = s->n_dir == 2 ? "job runs (up and down)" : "jobs";
    return gs_fail(err, errlen, GS_ERR_INPUT,
                   "%s: the run is unfinished: %zu of its %zu %s are in journal.bin (job %zu is the first missing)%s; "
                   "finish it (gearsweep run %s/spec.ini -o %s --resume), then run attractors", dir, found, s->n_units,
                   what, first_missing / (size_t)s->n_dir, dropped, dir, dir);
}

gs_status basinmap_build(basinmap *m, const char *dir, const sweep_plan *s, char *err, size_t errlen)
{
    memset(m, 0, sizeof *m);
    m->s = s;
    reader R = {.s = s, .err = err, .errlen = errlen};
    journal_header h;
    gs_status st = GS_OK;
    if (!(m->units = calloc(s->n_units, sizeof *m->units)) || !(m->unit_id = malloc(s->n_units * sizeof *m->unit_id)))
        st = gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
    R.u = m->units;
    if (st == GS_OK && (st = read_header(&R)) == GS_OK) m->have_lambda1 = R.col_lambda1 >= 0;
    if (st == GS_OK) st = read_journal(dir, s, &R, &h, m, err, errlen);
    if (st == GS_OK) st = check_finished(m, dir, err, errlen);
    if (st == GS_OK) st = group_points(m, err, errlen);
    if (R.names) free(R.names[0]);
    free(R.names);
    return st;
}

gs_status basinmap_write(const basinmap *m, const char *dir, char *err, size_t errlen)
{
    gs_status st = write_csv(m, dir, err, errlen);
    if (st == GS_OK) st = write_npy(m, dir, err, errlen);
    return st;
}

void basinmap_free(basinmap *m)
{
    for (size_t u = 0; m->units && u < m->s->n_units; u++) free(m->units[u].pc);
    free(m->units);
    free(m->rows);
    free(m->unit_id);
    free(m->known_feat);
    free(m->known_size);
    free(m->known_id);
    memset(m, 0, sizeof *m);
}
