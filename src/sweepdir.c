/* sweepdir.c — the shared files of a sweep directory (sweepdir.h). */
#include "sweepdir.h"

#include <errno.h>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>
#include <stdlib.h>
#include <string.h>

#include "journal.h"
#include "observe.h"
#include "store.h"
#include "summary.h"

/* the journal stores the observer's Poincaré rows as they are */
_Static_assert((int)OBS_PC_COLS == (int)JOURNAL_PC_COLS, "journal and observer Poincaré rows differ");

void sweepdir_path(char *out, size_t n, const char *dir, const char *name) { snprintf(out, n, "%s/%s", dir, name); }

const char *sweepdir_direction(const sweep_plan *s, size_t unit)
{
    if (s->n_dir != 2) return NULL;
    return unit % 2 ? "down" : "up";
}

void sweepdir_timeseries_path(char *out, size_t n, const char *dir, const sweep_plan *s, size_t unit)
{
    const char *d = sweepdir_direction(s, unit);
    char name[128];
    if (d)
        snprintf(name, sizeof name, "timeseries_%zu_%s.npy", unit / 2, d);
    else
        snprintf(name, sizeof name, "timeseries_%zu.npy", unit);
    sweepdir_path(out, n, dir, name);
}

gs_status sweepdir_lock(const char *dir, int must_create, int *fd, char *err, size_t errlen)
{
    char path[4096];
    sweepdir_path(path, sizeof path, dir, "run.lock");
    *fd = open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (*fd < 0 && !must_create && (errno == EACCES || errno == EROFS || errno == EPERM)) {
        /* flock needs no write access: a lock file that exists is taken read-only */
        *fd = open(path, O_RDONLY | O_CLOEXEC);
        if (*fd < 0 && errno == ENOENT) return GS_OK;
    }
    if (*fd < 0 && !must_create && (errno == ENOENT || errno == ENOTDIR)) return GS_OK; /* no directory: no run */
    if (*fd < 0) return gs_fail(err, errlen, GS_ERR_IO, "%s: cannot create: %s", path, strerror(errno));
    if (flock(*fd, LOCK_EX | LOCK_NB) != 0)
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "%s: another gearsweep run (or attractors) is working in this directory (%s is "
                       "held)", dir, path);
    return GS_OK;
}

gs_status sweepdir_write_spec(const char *dir, const sweep_plan *s, char *err, size_t errlen)
{
    char path[4096];
    sweepdir_path(path, sizeof path, dir, "spec.ini");
    store_file f;
    gs_status st = store_open(&f, path, err, errlen);
    if (st != GS_OK) return st;
    if (s->text_len) fwrite(s->text, 1, s->text_len, f.fp);
    return store_commit(&f, err, errlen);
}

/* Where each unit's record starts in the journal, and how many Poincaré rows they hold. */
typedef struct {
    long *offset;       /* by unit; −1: not in the journal */
    size_t rows;        /* Poincaré rows of the units found */
    size_t found;
    size_t n_units;     /* the spec's */
    char *err;
    size_t errlen;
} journal_index;

static gs_status index_record(void *ctx, const journal_record *r, long offset)
{
    journal_index *ix = ctx;
    if (r->unit >= ix->n_units)
        return gs_fail(ix->err, ix->errlen, GS_ERR_INPUT, "journal: unit %llu beyond the spec's %zu",
                       (unsigned long long)r->unit, ix->n_units);
    if (ix->offset[r->unit] >= 0) return GS_OK; /* a duplicate (cannot happen by design): first wins */
    ix->offset[r->unit] = offset;
    ix->rows += r->n_poincare;
    ix->found++;
    return GS_OK;
}

/* The index of jpath, after checking that its header is this spec's. */
static gs_status index_journal(const char *jpath, const sweep_plan *s, journal_index *ix, char *err, size_t errlen)
{
    *ix = (journal_index){.offset = malloc(s->n_units * sizeof(long)), .n_units = s->n_units, .err = err,
                          .errlen = errlen};
    if (!ix->offset) return gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
    for (size_t u = 0; u < s->n_units; u++) ix->offset[u] = -1;
    journal_header h;
    gs_status st = journal_read_header(jpath, &h, err, errlen);
    if (st == GS_OK && (h.hash != s->hash || h.n_units != s->n_units))
        st = gs_fail(err, errlen, GS_ERR_INPUT, "%s: journal belongs to another spec", jpath);
    if (st == GS_OK) st = journal_scan(jpath, &h, index_record, ix, NULL, NULL, err, errlen);
    return st;
}

void sweepdir_start_header(FILE *fp, const sweep_plan *s)
{
    const basins_spec *b = &s->basins;
    if (b->kind == BASINS_NONE) return;
    fputs(",start", fp);
    for (int i = 0; i < b->n_coords; i++)
        fprintf(fp, ",start_%s_%s", basins_coord_name(b->coord[i]), basins_coord_unit(b->coord[i]));
}

void sweepdir_start_columns(FILE *fp, const sweep_plan *s, size_t job)
{
    const basins_spec *b = &s->basins;
    if (b->kind == BASINS_NONE) return;
    double v[BASINS_STATE];
    basins_start_values(b, plan_point(s, job), plan_start(s, job), v);
    fprintf(fp, ",%zu", plan_start(s, job));
    for (int i = 0; i < b->n_coords; i++) fprintf(fp, ",%.12g", v[i]);
}

void sweepdir_key_columns(FILE *fp, const sweep_plan *s, size_t unit)
{
    size_t idx[PLAN_MAX_AXES];
    const size_t job = unit / (size_t)s->n_dir;
    plan_indices(s, job, idx);
    fprintf(fp, "%zu", job);
    for (int a = 0; a < s->n_axes; a++) fprintf(fp, ",%s", s->axes[a].values[idx[a]]);
    sweepdir_start_columns(fp, s, job);
    if (s->n_dir == 2) fprintf(fp, ",%s", sweepdir_direction(s, unit));
}

void sweepdir_key_header(FILE *fp, const sweep_plan *s)
{
    fputs("job", fp);
    for (int a = 0; a < s->n_axes; a++) fprintf(fp, ",%s", s->axes[a].key->name);
    sweepdir_start_header(fp, s);
    if (s->n_dir == 2) fputs(",direction", fp);
}

/* The three final files being written. */
typedef struct {
    store_file summary, poincare, timing;
    size_t pc_cols;     /* job, k, JOURNAL_PC_COLS [, direction] */
} final_files;

static void final_abort(final_files *F)
{
    if (F->summary.fp) store_abort(&F->summary);
    if (F->poincare.fp) store_abort(&F->poincare);
    if (F->timing.fp) store_abort(&F->timing);
}

/* Open the three files under temporary names and write their headers. */
static gs_status final_open(final_files *F, const char *dir, const sweep_plan *s, size_t pc_rows, char *err,
                            size_t errlen)
{
    char p1[4096], p2[4096], p3[4096];
    sweepdir_path(p1, sizeof p1, dir, "summary.csv");
    sweepdir_path(p2, sizeof p2, dir, "poincare.npy");
    sweepdir_path(p3, sizeof p3, dir, "timing.csv");
    gs_status st;
    if ((st = store_open(&F->summary, p1, err, errlen)) != GS_OK ||
        (st = store_open(&F->poincare, p2, err, errlen)) != GS_OK ||
        (st = store_open(&F->timing, p3, err, errlen)) != GS_OK)
        return st;
    sweepdir_key_header(F->summary.fp, s);
    fputc(',', F->summary.fp);
    summary_header(F->summary.fp, SUMMARY_SWEEP, s->base.run.lyapunov);
    fputc('\n', F->summary.fp);
    sweepdir_key_header(F->timing.fp, s);
    fputs(",thread,wall_s\n", F->timing.fp);
    F->pc_cols = 2 + JOURNAL_PC_COLS + (s->n_dir == 2 ? 1 : 0);
    store_npy_header(F->poincare.fp, pc_rows, F->pc_cols);
    return GS_OK;
}

/* One unit's summary row, timing row and Poincaré rows. */
static void final_unit(final_files *F, const sweep_plan *s, size_t u, const journal_record *r)
{
    sweepdir_key_columns(F->summary.fp, s, u);
    fputc(',', F->summary.fp);
    fwrite(r->row, 1, r->row_len, F->summary.fp);
    fputc('\n', F->summary.fp);
    sweepdir_key_columns(F->timing.fp, s, u);
    fprintf(F->timing.fp, ",%d,%.6f\n", r->thread, r->wall_s);
    double row[2 + JOURNAL_PC_COLS + 1];
    for (uint32_t k = 0; k < r->n_poincare; k++) {
        row[0] = (double)(u / (size_t)s->n_dir);
        row[1] = (double)k;
        memcpy(row + 2, r->poincare + (size_t)k * JOURNAL_PC_COLS, JOURNAL_PC_COLS * sizeof(double));
        row[2 + JOURNAL_PC_COLS] = u % 2 ? -1.0 : 1.0;
        fwrite(row, sizeof(double), F->pc_cols, F->poincare.fp);
    }
}

/* Commit all three, or none past the first failure. */
static gs_status final_commit(final_files *F, char *err, size_t errlen)
{
    gs_status s1 = store_commit(&F->summary, err, errlen);
    gs_status s2 = s1 == GS_OK ? store_commit(&F->poincare, err, errlen) : (store_abort(&F->poincare), s1);
    return s2 == GS_OK ? store_commit(&F->timing, err, errlen) : (store_abort(&F->timing), s2);
}

gs_status sweepdir_finalize(const char *dir, const sweep_plan *s, char *err, size_t errlen)
{
    char path[4096];
    sweepdir_path(path, sizeof path, dir, "journal.bin");
    journal_index ix;
    final_files F = {0};
    FILE *jf = NULL;
    unsigned char *buf = NULL;
    size_t cap = 0;
    gs_status st = index_journal(path, s, &ix, err, errlen);
    if (st == GS_OK && !(jf = fopen(path, "rb")))
        st = gs_fail(err, errlen, GS_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    if (st == GS_OK) st = final_open(&F, dir, s, ix.rows, err, errlen);
    for (size_t u = 0; u < s->n_units && st == GS_OK; u++) {
        if (ix.offset[u] < 0) continue;
        journal_record r;
        if ((st = journal_read_at(jf, ix.offset[u], &r, &buf, &cap, err, errlen)) == GS_OK) final_unit(&F, s, u, &r);
    }
    if (jf) fclose(jf);
    free(buf);
    free(ix.offset);
    if (st != GS_OK) {
        final_abort(&F);
        return st;
    }
    return final_commit(&F, err, errlen);
}

/* The units of a chain that sweepdir_start_state looks back over: status and final state. */
typedef struct {
    const sweep_plan *s;
    size_t chain;
    signed char *status;    /* by unit: −1 not in the journal, 0 ok, 1 failed */
    double *s_final;        /* by unit, MODEL_NSTATE each */
} chain_states;

static gs_status chain_record(void *ctx, const journal_record *r, long offset)
{
    (void)offset;
    chain_states *C = ctx;
    if (r->unit >= C->s->n_units || plan_unit_chain(C->s, (size_t)r->unit) != C->chain || C->status[r->unit] >= 0)
        return GS_OK;
    C->status[r->unit] = r->status == GS_OK ? 0 : 1;
    memcpy(C->s_final + r->unit * MODEL_NSTATE, r->s_final, sizeof r->s_final);
    return GS_OK;
}

gs_status sweepdir_start_state(const char *dir, const sweep_plan *s, size_t unit, double *s0, long *from_unit,
                               char *err, size_t errlen)
{
    *from_unit = -1;
    /* whatever the spec, a directory named as the sweep's must hold this sweep's journal */
    char jpath[4096];
    sweepdir_path(jpath, 4096, dir, "journal.bin");
    journal_header h;
    gs_status st = journal_read_header(jpath, &h, err, errlen);
    if (st != GS_OK) return st;
    if (h.hash != s->hash || h.n_units != s->n_units)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: the journal of another spec (not this sweep's)", jpath);
    if (s->base.run.continuation == CONTINUATION_NONE) return GS_OK;
    const size_t c = plan_unit_chain(s, unit), len = plan_chain_length(s);
    size_t pos = 0;
    while (pos < len && plan_chain_unit(s, c, pos) != unit) pos++;
    if (pos == 0 || pos >= len) return GS_OK; /* the chain's first unit starts from rest */
    chain_states C = {.s = s, .chain = c, .status = malloc(s->n_units), .s_final = malloc(s->n_units * MODEL_NSTATE * sizeof(double))};
    if (!C.status || !C.s_final) st = gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
    if (st == GS_OK) {
        memset(C.status, -1, s->n_units);
        st = journal_scan(jpath, &h, chain_record, &C, NULL, NULL, err, errlen);
    }
    /* as the runner does: the last good state before the unit in its chain, else rest */
    for (size_t p = pos; st == GS_OK && p-- > 0;) {
        const size_t v = plan_chain_unit(s, c, p);
        if (C.status[v] < 0) {
            const char *d = sweepdir_direction(s, v);
            st = gs_fail(err, errlen, GS_ERR_INPUT,
                         "%s: job %zu%s%s, before this one in its continuation chain, is not in the journal (the "
                         "sweep has not run it, or it ran in another shard's directory): its start state is unknown",
                         dir, v / (size_t)s->n_dir, d ? " " : "", d ? d : "");
        } else if (C.status[v] == 0) {
            memcpy(s0, C.s_final + v * MODEL_NSTATE, MODEL_NSTATE * sizeof *s0);
            *from_unit = (long)v;
            break;
        }
    }
    free(C.status);
    free(C.s_final);
    return st;
}

/* The one unit sweepdir_final_state looks for. */
typedef struct {
    size_t unit;
    int found, ok;
    double s_final[MODEL_NSTATE];
} unit_state;

static gs_status unit_record(void *ctx, const journal_record *r, long offset)
{
    (void)offset;
    unit_state *u = ctx;
    if (r->unit != u->unit || u->found) return GS_OK;
    u->found = 1;
    u->ok = r->status == GS_OK;
    memcpy(u->s_final, r->s_final, sizeof u->s_final);
    return GS_OK;
}

gs_status sweepdir_final_state(const char *dir, const sweep_plan *s, size_t unit, double *s_final, char *err,
                               size_t errlen)
{
    char jpath[4096];
    sweepdir_path(jpath, sizeof jpath, dir, "journal.bin");
    journal_header h;
    gs_status st = journal_read_header(jpath, &h, err, errlen);
    if (st != GS_OK) return st;
    if (h.hash != s->hash || h.n_units != s->n_units)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: the journal of another spec (not %s's)", jpath, s->path);
    unit_state u = {.unit = unit};
    if ((st = journal_scan(jpath, &h, unit_record, &u, NULL, NULL, err, errlen)) != GS_OK) return st;
    const char *d = sweepdir_direction(s, unit);
    if (!u.found)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: job %zu%s%s is not in the journal (not run, or another shard's)",
                       dir, unit / (size_t)s->n_dir, d ? " " : "", d ? d : "");
    if (!u.ok)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: job %zu%s%s failed: it has no final state", dir,
                       unit / (size_t)s->n_dir, d ? " " : "", d ? d : "");
    memcpy(s_final, u.s_final, sizeof u.s_final);
    return GS_OK;
}
