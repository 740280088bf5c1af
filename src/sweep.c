/* sweep.c — the sweep runner and shard merge (sweep.h).
 *
 * Flow of a run: expand (jobs.c) → directory, spec copy, manifest, journal (or, resuming,
 * read the journal back and cut its torn tail) → pending chains → an OpenMP team on a
 * helper thread runs them (dynamic schedule, one integ_workspace per thread) while the
 * calling thread supervises → final files written from the journal, ordered by unit.
 *
 * Determinism: a unit's result depends on its configuration and start state only; the start
 * state of a continuation step is the previous step's final state, taken from memory or,
 * after a resume, from the journal's exact bits — so every schedule, a resumed run and
 * merged shards write the same summary.csv and poincare.npy.
 */
#include "sweep.h"

#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <omp.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "integ.h"
#include "job.h"
#include "journal.h"
#include "observe.h"
#include "spec.h"
#include "store.h"
#include "wallclock.h"

/* the journal stores the observer's Poincaré rows as they are */
_Static_assert((int)OBS_PC_COLS == (int)JOURNAL_PC_COLS, "journal and observer Poincaré rows differ");

static const char *const pc_state_names[MODEL_NSTATE + 1] = {"y_p",   "z_p",   "y_g",   "z_g", "x",      "v_y_p",
                                                              "v_z_p", "v_y_g", "v_z_g", "v_x", "delta_y"};

static void path_join(char *out, size_t n, const char *dir, const char *name)
{
    snprintf(out, n, "%s/%s", dir, name);
}

static const char *dir_name(const sweep_spec *s, size_t unit)
{
    if (s->n_dir != 2) return NULL;
    return unit % 2 ? "down" : "up";
}

static void timeseries_path(char *out, size_t n, const char *dir, const sweep_spec *s, size_t unit)
{
    const char *d = dir_name(s, unit);
    char name[128];
    if (d)
        snprintf(name, sizeof name, "timeseries_%zu_%s.npy", unit / 2, d);
    else
        snprintf(name, sizeof name, "timeseries_%zu.npy", unit);
    path_join(out, n, dir, name);
}

/* ---- manifest ---- */

static void json_string(FILE *fp, const char *s, size_t n)
{
    fputc('"', fp);
    for (size_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)s[i];
        if (c == '"' || c == '\\')
            fprintf(fp, "\\%c", c);
        else if (c == '\n')
            fputs("\\n", fp);
        else if (c == '\t')
            fputs("\\t", fp);
        else if (c == '\r')
            fputs("\\r", fp);
        else if (c < 0x20)
            fprintf(fp, "\\u%04x", c);
        else
            fputc(c, fp);
    }
    fputc('"', fp);
}

static void json_cstr(FILE *fp, const char *s) { json_string(fp, s ? s : "", s ? strlen(s) : 0); }

static gs_status write_manifest(const char *dir, const sweep_spec *s, int shard_k, int shard_n, const char *version,
                                const char *command_line, char *err, size_t errlen)
{
    char path[4096];
    path_join(path, sizeof path, dir, "manifest.json");
    store_file f;
    gs_status st = store_open(&f, path, err, errlen);
    if (st != GS_OK) return st;
    FILE *fp = f.fp;
    static const char *const cont_names[] = {"none", "up", "down", "both"};
    fprintf(fp, "{\n  \"program\": \"gearsweep\",\n  \"version\": ");
    json_cstr(fp, version);
    fprintf(fp, ",\n  \"command_line\": ");
    json_cstr(fp, command_line);
    fprintf(fp, ",\n  \"spec_path\": ");
    json_cstr(fp, s->path);
    fprintf(fp, ",\n  \"spec_hash\": \"fnv1a64:%016llx\",\n  \"spec\": ", (unsigned long long)s->hash);
    json_string(fp, s->text, s->text_len);
    fprintf(fp, ",\n  \"mode\": \"%s\",\n  \"continuation\": \"%s\",\n", s->mode == SWEEP_ZIP ? "zip" : "grid",
            cont_names[s->base.run.continuation]);
    fprintf(fp, "  \"n_jobs\": %zu,\n  \"n_units\": %zu,\n  \"shard\": \"%d/%d\",\n  \"axes\": [", s->n_jobs,
            s->n_units, shard_k, shard_n);
    for (int a = 0; a < s->n_axes; a++) {
        const sweep_axis *ax = &s->axes[a];
        const int numeric = ax->key->type == KEY_REAL || ax->key->type == KEY_INT;
        fprintf(fp, "%s\n    {\"name\": \"%s\", \"section\": \"%s\", \"unit\": ", a ? "," : "", ax->key->name,
                ax->key->section);
        json_cstr(fp, ax->key->unit);
        fprintf(fp, ", \"line\": %d, \"count\": %zu, \"values\": [", ax->line, ax->n);
        for (size_t i = 0; i < ax->n; i++) {
            if (i) fputs(", ", fp);
            if (numeric)
                fputs(ax->values[i], fp);
            else
                json_cstr(fp, ax->values[i]);
        }
        fputs("]}", fp);
    }
    fprintf(fp, "%s],\n  \"keep_timeseries\": [", s->n_axes ? "\n  " : "");
    for (size_t i = 0; i < s->n_keep; i++) fprintf(fp, "%s%zu", i ? ", " : "", s->keep[i]);
    fprintf(fp, "],\n  \"poincare_columns\": [\"job\", \"k\", \"t\"");
    for (int c = 0; c <= MODEL_NSTATE; c++) fprintf(fp, ", \"%s\"", pc_state_names[c]);
    fprintf(fp, "%s]\n}\n", s->n_dir == 2 ? ", \"direction\"" : "");
    return store_commit(&f, err, errlen);
}

/* The hash recorded in DIR/manifest.json; 0 on success. */
static int manifest_hash(const char *dir, unsigned long long *hash)
{
    char path[4096], buf[65536];
    path_join(path, sizeof path, dir, "manifest.json");
    FILE *fp = fopen(path, "rb");
    if (!fp) return -1;
    size_t n = fread(buf, 1, sizeof buf - 1, fp);
    fclose(fp);
    buf[n] = '\0';
    const char *key = "\"spec_hash\": \"fnv1a64:";
    const char *p = strstr(buf, key);
    if (!p) return -1;
    return sscanf(p + strlen(key), "%16llx", hash) == 1 ? 0 : -1;
}

static gs_status write_bytes_file(const char *path, const void *data, size_t n, char *err, size_t errlen)
{
    store_file f;
    gs_status st = store_open(&f, path, err, errlen);
    if (st != GS_OK) return st;
    if (n) fwrite(data, 1, n, f.fp);
    return store_commit(&f, err, errlen);
}

/* ---- final files, from the journal ---- */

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

static void csv_key_columns(FILE *fp, const sweep_spec *s, size_t unit)
{
    size_t idx[JOBS_MAX_AXES];
    const size_t job = unit / (size_t)s->n_dir;
    jobs_indices(s, job, idx);
    fprintf(fp, "%zu", job);
    for (int a = 0; a < s->n_axes; a++) fprintf(fp, ",%s", s->axes[a].values[idx[a]]);
    if (s->n_dir == 2) fprintf(fp, ",%s", dir_name(s, unit));
}

static void csv_key_header(FILE *fp, const sweep_spec *s)
{
    fputs("job", fp);
    for (int a = 0; a < s->n_axes; a++) fprintf(fp, ",%s", s->axes[a].key->name);
    if (s->n_dir == 2) fputs(",direction", fp);
}

/* summary.csv, poincare.npy and timing.csv of every unit in DIR/journal.bin. */
static gs_status finalize(const char *dir, const sweep_spec *s, char *err, size_t errlen)
{
    char path[4096];
    path_join(path, sizeof path, dir, "journal.bin");
    journal_index ix = {.offset = malloc(s->n_units * sizeof(long)), .n_units = s->n_units,
                        .err = err, .errlen = errlen};
    if (!ix.offset) return gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
    for (size_t u = 0; u < s->n_units; u++) ix.offset[u] = -1;
    journal_header h;
    store_file fs = {0}, fp = {0}, ft = {0};
    FILE *jf = NULL;
    unsigned char *buf = NULL;
    size_t cap = 0;
    gs_status st = journal_read_header(path, &h, err, errlen);
    if (st == GS_OK && (h.hash != s->hash || h.n_units != s->n_units))
        st = gs_fail(err, errlen, GS_ERR_INPUT, "%s: journal belongs to another spec", path);
    if (st == GS_OK) st = journal_scan(path, &h, index_record, &ix, NULL, NULL, err, errlen);
    if (st != GS_OK) goto fail;
    if (!(jf = fopen(path, "rb"))) {
        st = gs_fail(err, errlen, GS_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
        goto fail;
    }
    char p1[4096], p2[4096], p3[4096];
    path_join(p1, sizeof p1, dir, "summary.csv");
    path_join(p2, sizeof p2, dir, "poincare.npy");
    path_join(p3, sizeof p3, dir, "timing.csv");
    if ((st = store_open(&fs, p1, err, errlen)) != GS_OK || (st = store_open(&fp, p2, err, errlen)) != GS_OK ||
        (st = store_open(&ft, p3, err, errlen)) != GS_OK)
        goto fail;
    csv_key_header(fs.fp, s);
    fputs(",status", fs.fp);
    store_summary_columns(fs.fp);
    fputs(",period,f_dom_order,transient_s,message\n", fs.fp);
    csv_key_header(ft.fp, s);
    fputs(",thread,wall_s\n", ft.fp);
    const size_t cols = 2 + JOURNAL_PC_COLS + (s->n_dir == 2 ? 1 : 0);
    store_npy_header(fp.fp, ix.rows, cols);
    for (size_t u = 0; u < s->n_units; u++) {
        if (ix.offset[u] < 0) continue;
        journal_record r;
        if ((st = journal_read_at(jf, ix.offset[u], &r, &buf, &cap, err, errlen)) != GS_OK) goto fail;
        csv_key_columns(fs.fp, s, u);
        fputc(',', fs.fp);
        fwrite(r.row, 1, r.row_len, fs.fp);
        fputc('\n', fs.fp);
        csv_key_columns(ft.fp, s, u);
        fprintf(ft.fp, ",%d,%.6f\n", r.thread, r.wall_s);
        double row[2 + JOURNAL_PC_COLS + 1];
        for (uint32_t k = 0; k < r.n_poincare; k++) {
            row[0] = (double)(u / (size_t)s->n_dir);
            row[1] = (double)k;
            memcpy(row + 2, r.poincare + (size_t)k * JOURNAL_PC_COLS, JOURNAL_PC_COLS * sizeof(double));
            row[2 + JOURNAL_PC_COLS] = u % 2 ? -1.0 : 1.0;
            fwrite(row, sizeof(double), cols, fp.fp);
        }
    }
    fclose(jf);
    jf = NULL;
    free(buf);
    buf = NULL;
    free(ix.offset);
    ix.offset = NULL;
    gs_status s1 = store_commit(&fs, err, errlen);
    gs_status s2 = s1 == GS_OK ? store_commit(&fp, err, errlen) : (store_abort(&fp), s1);
    gs_status s3 = s2 == GS_OK ? store_commit(&ft, err, errlen) : (store_abort(&ft), s2);
    return s3;
fail:
    if (fs.fp) store_abort(&fs);
    if (fp.fp) store_abort(&fp);
    if (ft.fp) store_abort(&ft);
    if (jf) fclose(jf);
    free(buf);
    free(ix.offset);
    return st;
}

/* ---- the run ---- */

typedef struct {
    const sweep_spec *s;
    const sweep_options *o;
    int threads;
    int cont;                   /* continuation: start states are carried */
    unsigned char *done;        /* by unit: 0 pending, 1 ok, 2 failed */
    double *s_final;            /* by unit × MODEL_NSTATE (continuation only) */
    size_t *pending;            /* chains with work left */
    size_t n_pending;
    journal j;
    omp_lock_t lock;            /* the one writer: journal, counters, first error */
    size_t total, n_done, n_failed, n_ran;
    gs_status error;            /* first fatal error (write failure) */
    char err[512];
    atomic_int stop;            /* stop dispatching: a signal or an error */
    atomic_int finished;        /* the team has returned */
    int lock_fd;                /* DIR/run.lock, held (flock) for the whole run */
} run_state;

static void fatal(run_state *R, gs_status st, const char *msg)
{
    /* caller holds the lock */
    if (R->error == GS_OK) {
        R->error = st;
        snprintf(R->err, sizeof R->err, "%s", msg);
    }
    atomic_store(&R->stop, 1);
}

static void csv_quoted(FILE *fp, const char *s)
{
    fputc('"', fp);
    for (; *s; s++) {
        if (*s == '"') fputc('"', fp);
        fputc(*s == '\n' || *s == '\r' ? ' ' : *s, fp);
    }
    fputc('"', fp);
}

/* The summary row after its key columns (journal.h). */
static char *summary_row(const job_output *out, size_t *len)
{
    char *row = NULL;
    FILE *m = open_memstream(&row, len);
    if (!m) return NULL;
    const int ok = out->status == GS_OK;
    fputs(gs_status_name(out->status), m);
    store_summary_values(m, &out->obs, &out->stats, ok);
    if (ok && out->period > 0)
        fprintf(m, ",%d", out->period);
    else if (ok && out->period == 0)
        fputs(",aperiodic", m);
    else
        fputs(",", m);
    if (ok && isfinite(out->f_dom_order))
        fprintf(m, ",%.10g", out->f_dom_order);
    else
        fputs(",", m);
    if (isfinite(out->transient_s))
        fprintf(m, ",%.10g", out->transient_s);
    else
        fputs(",", m);
    fputc(',', m);
    if (!ok) csv_quoted(m, out->message[0] ? out->message : gs_status_text(out->status));
    if (fclose(m) != 0) {
        free(row);
        return NULL;
    }
    return row;
}

/* Run one unit from s0 (NULL: rest); *ok and s_out (continuation) on return. */
static void run_unit(run_state *R, size_t unit, const double *s0, integ_workspace *ws, int tid, double *s_out,
                     int *ok)
{
    const sweep_spec *s = R->s;
    const size_t job = unit / (size_t)s->n_dir;
    char msg[512];
    *ok = 0;
    job_output out;
    memset(&out, 0, sizeof out);
    gs_config cfg;
    gear_derived d;
    job_options jo = {0};
    double t0 = wallclock_seconds();
    gs_status st = jobs_config(s, job, &cfg, msg, sizeof msg);
    if (st == GS_OK) st = params_derive(&cfg.model, &d, msg, sizeof msg);
    if (st == GS_OK) {
        const int keep = jobs_keep_timeseries(s, job);
        jo.samples_per_period = keep ? cfg.run.samples_per_period : 0;
        jo.poincare_period = run_poincare_period(&cfg.run, &d);
        job_run(ws, &cfg, s0, &jo, &out);
    } else {
        /* validated at expansion, so this is not expected; record it as the job's failure */
        out.status = st;
        out.period = -1;
        out.f_dom_order = NAN;
        out.transient_s = NAN;
        snprintf(out.message, sizeof out.message, "%s", msg);
    }
    const double wall = wallclock_seconds() - t0;
    *ok = out.status == GS_OK;
    if (*ok && R->cont) memcpy(s_out, out.s_final, sizeof out.s_final);

    gs_status wst = GS_OK;
    char wmsg[512] = "";
    if (st == GS_OK && jobs_keep_timeseries(s, job)) {
        char path[4096];
        timeseries_path(path, sizeof path, R->o->out_dir, s, unit);
        wst = store_npy_write(path, out.observer.samples, out.observer.n_samples, OBS_TS_COLS, wmsg, sizeof wmsg);
    }
    size_t row_len = 0;
    char *row = summary_row(&out, &row_len);
    journal_record rec = {
        .unit = unit,
        .status = (int32_t)out.status,
        .thread = tid,
        .wall_s = wall,
        .row_len = (uint32_t)row_len,
        .n_poincare = *ok ? (uint32_t)out.observer.n_poincare : 0,
        .row = row,
        .poincare = out.observer.poincare,
    };
    memcpy(rec.s_final, out.s_final, sizeof rec.s_final);
    journal_blob blob = {0};
    if (wst == GS_OK && !row) wst = gs_fail(wmsg, sizeof wmsg, GS_ERR_NOMEM, "summary row: out of memory");
    if (wst == GS_OK) wst = journal_encode(&rec, &blob, wmsg, sizeof wmsg);
    free(row);
    job_output_free(&out);

    omp_set_lock(&R->lock);
    if (wst != GS_OK) {
        fatal(R, wst, wmsg);
    } else if (R->error == GS_OK) {
        /* durable before it counts as done */
        if ((wst = journal_append(&R->j, &blob, wmsg, sizeof wmsg)) != GS_OK) {
            fatal(R, wst, wmsg);
        } else {
            R->done[unit] = *ok ? 1 : 2;
            if (*ok && R->cont) memcpy(R->s_final + unit * MODEL_NSTATE, s_out, MODEL_NSTATE * sizeof(double));
            R->n_done++;
            R->n_ran++;
            if (!*ok) R->n_failed++;
        }
    }
    omp_unset_lock(&R->lock);
    journal_blob_free(&blob);
}

/* A chain in its running order; a failed step hands on the last good state (or rest). */
static void run_chain(run_state *R, size_t c, integ_workspace *ws, int tid)
{
    const sweep_spec *s = R->s;
    const size_t len = jobs_chain_length(s);
    double cur[MODEL_NSTATE], next[MODEL_NSTATE];
    int have = 0;
    for (size_t pos = 0; pos < len; pos++) {
        const size_t u = jobs_chain_unit(s, c, pos);
        if (R->done[u]) {
            /* finished before a resume: its journaled final state carries the chain on */
            if (R->cont && R->done[u] == 1) {
                memcpy(cur, R->s_final + u * MODEL_NSTATE, sizeof cur);
                have = 1;
            }
            continue;
        }
        if (atomic_load(&R->stop)) return;
        int ok;
        run_unit(R, u, have ? cur : NULL, ws, tid, next, &ok);
        if (ok && R->cont) {
            memcpy(cur, next, sizeof cur);
            have = 1;
        }
    }
}

static void *team_main(void *arg)
{
    run_state *R = arg;
    /* signals are the supervisor's business: the workers (which inherit this mask) never
     * see them, so no write or fsync of theirs is ever cut short by EINTR */
    sigset_t block;
    sigemptyset(&block);
    sigaddset(&block, SIGINT);
    sigaddset(&block, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &block, NULL);
#pragma omp parallel num_threads(R->threads)
    {
        integ_workspace *ws = NULL;
        char msg[512];
        if (integ_workspace_create(&ws, msg, sizeof msg) != GS_OK) {
            omp_set_lock(&R->lock);
            fatal(R, GS_ERR_SOLVER, msg);
            omp_unset_lock(&R->lock);
        }
        const int tid = omp_get_thread_num();
#pragma omp for schedule(dynamic, 1)
        for (size_t i = 0; i < R->n_pending; i++) {
            if (ws && !atomic_load(&R->stop)) run_chain(R, R->pending[i], ws, tid);
        }
        integ_workspace_free(ws);
        job_thread_release();
    }
    atomic_store(&R->finished, 1);
    return NULL;
}

typedef struct {
    run_state *R;
    size_t foreign;
    char *err;
    size_t errlen;
} resume_ctx;

static gs_status resume_record(void *ctx, const journal_record *r, long offset)
{
    (void)offset;
    resume_ctx *C = ctx;
    run_state *R = C->R;
    const sweep_spec *s = R->s;
    const size_t u = (size_t)r->unit;
    if (u >= s->n_units) return gs_fail(C->err, C->errlen, GS_ERR_INPUT, "journal: unit %zu beyond the spec's %zu", u, s->n_units);
    if (!jobs_chain_in_shard(jobs_unit_chain(s, u), R->o->shard_k, R->o->shard_n)) {
        C->foreign++;
        return GS_OK;
    }
    if (R->done[u]) return GS_OK;
    R->done[u] = r->status == GS_OK ? 1 : 2;
    if (R->cont && r->status == GS_OK) memcpy(R->s_final + u * MODEL_NSTATE, r->s_final, sizeof r->s_final);
    R->n_done++;
    if (r->status != GS_OK) R->n_failed++;
    return GS_OK;
}

static void snapshot(run_state *R, double t0, int final, sweep_progress *p)
{
    omp_set_lock(&R->lock);
    p->done = R->n_done;
    p->total = R->total;
    p->failed = R->n_failed;
    p->ran = R->n_ran;
    omp_unset_lock(&R->lock);
    p->elapsed_s = wallclock_seconds() - t0;
    p->final = final;
}

/* One run per directory at a time (a requeued batch task while the old one still runs
 * would otherwise journal every job twice): an exclusive flock on DIR/run.lock. */
static gs_status lock_dir(const char *dir, run_state *R, char *err, size_t errlen)
{
    char path[4096];
    path_join(path, sizeof path, dir, "run.lock");
    R->lock_fd = open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (R->lock_fd < 0) return gs_fail(err, errlen, GS_ERR_IO, "%s: cannot create: %s", path, strerror(errno));
    if (flock(R->lock_fd, LOCK_EX | LOCK_NB) != 0)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: another gearsweep run is working in this directory", dir);
    return GS_OK;
}

/* spec.ini, manifest.json and an empty journal in a prepared, locked directory. */
static gs_status start_fresh(const sweep_spec *s, const sweep_options *o, run_state *R, const char *jpath,
                             const journal_header *want, char *err, size_t errlen)
{
    char path[4096];
    gs_status st;
    path_join(path, sizeof path, o->out_dir, "spec.ini");
    if ((st = write_bytes_file(path, s->text, s->text_len, err, errlen)) != GS_OK) return st;
    if ((st = write_manifest(o->out_dir, s, o->shard_k, o->shard_n, o->version, o->command_line, err, errlen)) != GS_OK)
        return st;
    return journal_create(&R->j, jpath, want, err, errlen);
}

/* 1 when DIR holds nothing but what a run that stopped before its manifest leaves behind:
 * run.lock, this spec's spec.ini, and temporary files of the two; else 0 and the first
 * other entry's name in *other. */
static int holds_only_start_of(const char *dir, const sweep_spec *s, char *other, size_t n)
{
    DIR *d = opendir(dir);
    if (!d) {
        snprintf(other, n, "(unreadable: %s)", strerror(errno));
        return 0;
    }
    int only = 1;
    struct dirent *e;
    while (only && (e = readdir(d))) {
        const char *name = e->d_name;
        if (!strcmp(name, ".") || !strcmp(name, "..") || !strcmp(name, "run.lock") ||
            !strncmp(name, "spec.ini.tmp.", 13) || !strncmp(name, "manifest.json.tmp.", 18))
            continue;
        if (!strcmp(name, "spec.ini")) {
            char path[4096], *text = NULL;
            size_t len = 0;
            char msg[256];
            path_join(path, sizeof path, dir, name);
            if (spec_read_file(path, &text, &len, msg, sizeof msg) == GS_OK && len == s->text_len &&
                !memcmp(text, s->text, len)) {
                free(text);
                continue;
            }
            free(text);
            snprintf(other, n, "spec.ini (another spec's)");
        } else {
            snprintf(other, n, "%s", name);
        }
        only = 0;
    }
    closedir(d);
    return only;
}

/* A fresh run needs an empty (or new) directory.  --resume continues the sweep found there
 * — or starts it when there is none yet (no directory, or one a crash left before its
 * manifest was written), so that a batch script can always pass --resume. */
static gs_status open_output(const sweep_spec *s, const sweep_options *o, run_state *R, char *err, size_t errlen)
{
    char jpath[4096], mpath[4096];
    path_join(jpath, sizeof jpath, o->out_dir, "journal.bin");
    path_join(mpath, sizeof mpath, o->out_dir, "manifest.json");
    const journal_header want = {.hash = s->hash, .n_units = s->n_units, .shard_k = (uint32_t)o->shard_k,
                                 .shard_n = (uint32_t)o->shard_n};
    gs_status st;
    struct stat sb;
    if ((st = store_check_dir(o->out_dir, err, errlen)) != GS_OK) return st;
    if (!o->resume || stat(o->out_dir, &sb) != 0) {
        st = store_prepare_dir(o->out_dir, 0, err, errlen);
        if (st == GS_ERR_EXISTS)
            return gs_fail(err, errlen, GS_ERR_EXISTS,
                           "%s: holds results already; use --resume to continue that sweep, or another directory",
                           o->out_dir);
        if (st != GS_OK) return st;
        if ((st = lock_dir(o->out_dir, R, err, errlen)) != GS_OK) return st;
        return start_fresh(s, o, R, jpath, &want, err, errlen);
    }
    if (!S_ISDIR(sb.st_mode)) return gs_fail(err, errlen, GS_ERR_INPUT, "%s: not a directory", o->out_dir);
    unsigned long long mh;
    if (stat(mpath, &sb) != 0) {
        if (stat(jpath, &sb) == 0)
            return gs_fail(err, errlen, GS_ERR_INPUT, "%s: a journal without manifest.json: not a gearsweep sweep directory",
                           o->out_dir);
        /* the manifest is written before the journal: nothing of this sweep ran yet — unless
         * the directory holds something else (a sim's results, another sweep's files), which
         * resuming must not overwrite; checked before the lock file is made, and again after */
        char other[300];
        for (int locked = 0; locked < 2; locked++) {
            if (!holds_only_start_of(o->out_dir, s, other, sizeof other))
                return gs_fail(err, errlen, GS_ERR_INPUT,
                               "%s: holds %s but no manifest.json: not a directory of this sweep; resuming is refused "
                               "and nothing was changed: run into a new or empty directory",
                               o->out_dir, other);
            if (!locked && (st = lock_dir(o->out_dir, R, err, errlen)) != GS_OK) return st;
        }
        return start_fresh(s, o, R, jpath, &want, err, errlen);
    }
    if ((st = lock_dir(o->out_dir, R, err, errlen)) != GS_OK) return st;
    if (manifest_hash(o->out_dir, &mh) != 0)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: unreadable, or not a gearsweep manifest", mpath);
    if (mh != (unsigned long long)s->hash)
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "%s: the spec changed since this sweep started (manifest hash %016llx, %s has %016llx); "
                       "resuming is refused: run it into a new directory",
                       o->out_dir, mh, s->path, (unsigned long long)s->hash);
    if (stat(jpath, &sb) != 0 || sb.st_size < JOURNAL_HEADER_BYTES) {
        /* a crash between creating the journal and its header reaching the disk */
        unlink(jpath);
        return journal_create(&R->j, jpath, &want, err, errlen);
    }
    journal_header h;
    long good_end, torn;
    resume_ctx C = {.R = R, .err = err, .errlen = errlen};
    /* the header first: its unit count bounds the records the scan hands to resume_record */
    if ((st = journal_read_header(jpath, &h, err, errlen)) != GS_OK) return st;
    if (h.hash != s->hash || h.n_units != s->n_units)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: journal belongs to another spec", jpath);
    if (h.shard_k != (uint32_t)o->shard_k || h.shard_n != (uint32_t)o->shard_n)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: this directory holds shard %u/%u, not %d/%d", o->out_dir,
                       h.shard_k, h.shard_n, o->shard_k, o->shard_n);
    if ((st = journal_scan(jpath, &h, resume_record, &C, &good_end, &torn, err, errlen)) != GS_OK) return st;
    if (h.hash != s->hash || h.n_units != s->n_units)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: journal belongs to another spec", jpath);
    return journal_reopen(&R->j, jpath, good_end, err, errlen);
}

gs_status sweep_run(const sweep_spec *s, const sweep_options *o, sweep_result *res, char *err, size_t errlen)
{
    memset(res, 0, sizeof *res);
    if (o->shard_n < 1 || o->shard_k < 1 || o->shard_k > o->shard_n)
        return gs_fail(err, errlen, GS_ERR_INPUT, "--shard %d/%d: need 1 ≤ K ≤ N", o->shard_k, o->shard_n);
    run_state *R = calloc(1, sizeof *R);
    if (!R) return gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
    atomic_init(&R->stop, 0);
    atomic_init(&R->finished, 0);
    R->lock_fd = -1;
    R->s = s;
    R->o = o;
    R->threads = o->threads > 0 ? o->threads : omp_get_num_procs();
    R->cont = s->base.run.continuation != CONTINUATION_NONE;
    R->error = GS_OK;
    omp_init_lock(&R->lock);
    gs_status st = GS_OK;
    R->done = calloc(s->n_units, 1);
    R->s_final = R->cont ? calloc(s->n_units * MODEL_NSTATE, sizeof(double)) : NULL;
    R->pending = malloc(s->n_chains * sizeof *R->pending);
    if (!R->done || !R->pending || (R->cont && !R->s_final)) {
        st = gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory for %zu jobs", s->n_units);
        goto out;
    }
    if ((st = open_output(s, o, R, err, errlen)) != GS_OK) goto out;

    /* the shard's units, and the chains with work left */
    const size_t len = jobs_chain_length(s);
    for (size_t c = 0; c < s->n_chains; c++) {
        if (!jobs_chain_in_shard(c, o->shard_k, o->shard_n)) continue;
        R->total += len;
        int todo = 0;
        for (size_t pos = 0; pos < len && !todo; pos++) todo = !R->done[jobs_chain_unit(s, c, pos)];
        if (todo) R->pending[R->n_pending++] = c;
    }

    const double t0 = wallclock_seconds();
    pthread_t team;
    if (pthread_create(&team, NULL, team_main, R) != 0) {
        st = gs_fail(err, errlen, GS_ERR_INTERNAL, "cannot start the worker threads");
        journal_close(&R->j, NULL, 0);
        goto out;
    }
    sweep_progress p;
    while (!atomic_load(&R->finished)) {
        const struct timespec tick = {0, 100 * 1000 * 1000};
        nanosleep(&tick, NULL);
        const int sig = o->signals ? (int)*o->signals : 0;
        if (sig >= 1 && !atomic_load(&R->stop)) {
            atomic_store(&R->stop, 1); /* stop dispatching; running jobs finish */
            res->interrupted = 1;
        }
        if (sig >= 2) {
            /* abandon the running jobs: hold the writer lock for good (no more records), write
             * what the journal holds, and return; the caller exits without waiting */
            omp_set_lock(&R->lock);
            res->abandoned = 1;
            res->p.done = R->n_done;
            res->p.total = R->total;
            res->p.failed = R->n_failed;
            res->p.ran = R->n_ran;
            res->p.elapsed_s = wallclock_seconds() - t0;
            res->p.final = 1;
            fflush(R->j.fp);
            gs_status fst = finalize(o->out_dir, s, err, errlen);
            return fst != GS_OK ? fst : GS_INTERRUPTED; /* R and the team are left to the exit */
        }
        if (o->progress) {
            snapshot(R, t0, 0, &p);
            o->progress(o->progress_ctx, &p);
        }
    }
    pthread_join(team, NULL);
    char cmsg[512];
    gs_status cst = journal_close(&R->j, cmsg, sizeof cmsg);
    if (R->error == GS_OK && cst != GS_OK) fatal(R, cst, cmsg);
    snapshot(R, t0, 1, &res->p);
    if (o->progress) o->progress(o->progress_ctx, &res->p);
    gs_status fst = finalize(o->out_dir, s, err, errlen);
    if (R->error != GS_OK) {
        st = gs_fail(err, errlen, R->error, "%s", R->err); /* the first error wins over the final files' */
    } else if (fst != GS_OK) {
        st = fst;
    } else if (res->p.done < res->p.total) {
        res->interrupted = 1;
        st = gs_fail(err, errlen, GS_INTERRUPTED, "interrupted: %zu of %zu jobs done; --resume runs the rest",
                     res->p.done, res->p.total);
    } else {
        res->interrupted = 0;
        st = GS_OK;
    }
out:
    if (R->lock_fd >= 0) close(R->lock_fd);
    omp_destroy_lock(&R->lock);
    free(R->done);
    free(R->s_final);
    free(R->pending);
    free(R);
    return st;
}

/* ---- merge ---- */

typedef struct {
    int *src;           /* by unit: shard directory index, −1 none */
    long *offset;
    int dir;
    const char *const *dirs;
    gs_status st;
    char *err;
    size_t errlen;
    size_t units;
    size_t n_units;     /* the spec's */
} merge_ctx;

static gs_status merge_record(void *ctx, const journal_record *r, long offset)
{
    merge_ctx *M = ctx;
    const size_t u = (size_t)r->unit;
    if (u >= M->n_units)
        return gs_fail(M->err, M->errlen, GS_ERR_INPUT, "%s: journal belongs to another spec", M->dirs[M->dir]);
    if (M->src[u] == M->dir) return GS_OK;
    if (M->src[u] >= 0)
        return gs_fail(M->err, M->errlen, GS_ERR_INPUT, "unit %zu (job %zu) is in both %s and %s: shards overlap", u,
                       u / M->units, M->dirs[M->src[u]], M->dirs[M->dir]);
    M->src[u] = M->dir;
    M->offset[u] = offset;
    return GS_OK;
}

static gs_status copy_file(const char *from, const char *to, char *err, size_t errlen)
{
    FILE *in = fopen(from, "rb");
    if (!in) return gs_fail(err, errlen, GS_ERR_IO, "%s: cannot open: %s", from, strerror(errno));
    store_file f;
    gs_status st = store_open(&f, to, err, errlen);
    if (st != GS_OK) {
        fclose(in);
        return st;
    }
    char buf[65536];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, in)) > 0) fwrite(buf, 1, n, f.fp);
    int bad = ferror(in);
    fclose(in);
    if (bad) {
        store_abort(&f);
        return gs_fail(err, errlen, GS_ERR_IO, "%s: read error", from);
    }
    return store_commit(&f, err, errlen);
}

/* A failed merge leaves nothing half-made: every file it writes into the (empty or new)
 * output directory is removed again, and the directory too when merge made it, so that
 * the same merge can simply be run again. */
static void remove_merge_output(const char *out_dir, const sweep_spec *s, int remove_dir)
{
    static const char *const names[] = {"spec.ini", "manifest.json", "journal.bin", "summary.csv", "poincare.npy",
                                        "timing.csv"};
    char path[4096];
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        path_join(path, sizeof path, out_dir, names[i]);
        unlink(path);
    }
    for (size_t i = 0; i < s->n_keep; i++)
        for (int d = 0; d < s->n_dir; d++) {
            timeseries_path(path, sizeof path, out_dir, s, s->keep[i] * (size_t)s->n_dir + (size_t)d);
            unlink(path);
        }
    if (remove_dir) rmdir(out_dir);
}

gs_status sweep_merge(const char *const *dirs, int n_dirs, const char *out_dir, size_t max_jobs,
                      const char *version, const char *command_line, sweep_result *res, char *err, size_t errlen)
{
    memset(res, 0, sizeof *res);
    if (n_dirs < 1) return gs_fail(err, errlen, GS_ERR_INPUT, "no shard directories given");
    gs_status st = store_check_dir(out_dir, err, errlen);
    for (int i = 0; i < n_dirs && st == GS_OK; i++) st = store_check_dir(dirs[i], err, errlen);
    if (st != GS_OK) return st;
    char path[4096];
    journal_header h0, h;
    path_join(path, sizeof path, dirs[0], "journal.bin");
    st = journal_scan(path, &h0, NULL, NULL, NULL, NULL, err, errlen);
    if (st != GS_OK) return st;
    for (int i = 1; i < n_dirs; i++) {
        path_join(path, sizeof path, dirs[i], "journal.bin");
        if ((st = journal_scan(path, &h, NULL, NULL, NULL, NULL, err, errlen)) != GS_OK) return st;
        if (h.hash != h0.hash || h.n_units != h0.n_units)
            return gs_fail(err, errlen, GS_ERR_INPUT, "%s and %s were run from different specs (hash %016llx vs %016llx)",
                           dirs[0], dirs[i], (unsigned long long)h0.hash, (unsigned long long)h.hash);
    }
    sweep_spec s;
    path_join(path, sizeof path, dirs[0], "spec.ini");
    if ((st = jobs_load(path, max_jobs, &s, err, errlen)) != GS_OK) {
        jobs_free(&s);
        return st;
    }
    merge_ctx M = {.dirs = dirs, .err = err, .errlen = errlen, .units = (size_t)s.n_dir, .n_units = s.n_units};
    M.src = malloc(s.n_units * sizeof *M.src);
    M.offset = malloc(s.n_units * sizeof *M.offset);
    FILE **in = calloc((size_t)n_dirs, sizeof *in);
    unsigned char *buf = NULL;
    size_t cap = 0;
    journal out = {0};
    int made = 0; /* 1: out_dir was empty and is being filled, 2: and merge created it */
    if (!M.src || !M.offset || !in) {
        st = gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
        goto done;
    }
    if (s.hash != h0.hash || s.n_units != h0.n_units) {
        st = gs_fail(err, errlen, GS_ERR_INPUT, "%s: does not match its journal", path);
        goto done;
    }
    for (size_t u = 0; u < s.n_units; u++) M.src[u] = -1;
    for (int i = 0; i < n_dirs; i++) {
        M.dir = i;
        path_join(path, sizeof path, dirs[i], "journal.bin");
        if ((st = journal_scan(path, &h, merge_record, &M, NULL, NULL, err, errlen)) != GS_OK) goto done;
        if (!(in[i] = fopen(path, "rb"))) {
            st = gs_fail(err, errlen, GS_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
            goto done;
        }
    }
    size_t missing = 0, first_missing = 0;
    for (size_t u = 0; u < s.n_units; u++)
        if (M.src[u] < 0 && missing++ == 0) first_missing = u;
    if (missing) {
        st = gs_fail(err, errlen, GS_ERR_INPUT,
                     "%zu of %zu jobs are in none of the shards (first: job %zu); a shard is missing or unfinished "
                     "(finish it with run --resume)",
                     missing, s.n_units, first_missing / (size_t)s.n_dir);
        goto done;
    }
    struct stat sb;
    const int existed = stat(out_dir, &sb) == 0;
    if ((st = store_prepare_dir(out_dir, 0, err, errlen)) != GS_OK) {
        if (st == GS_ERR_EXISTS)
            st = gs_fail(err, errlen, GS_ERR_EXISTS, "%s: holds files already; merge into a new or empty directory",
                         out_dir);
        goto done;
    }
    made = existed ? 1 : 2;
    path_join(path, sizeof path, out_dir, "spec.ini");
    if ((st = write_bytes_file(path, s.text, s.text_len, err, errlen)) != GS_OK) goto done;
    if ((st = write_manifest(out_dir, &s, 1, 1, version, command_line, err, errlen)) != GS_OK) goto done;
    /* one journal holding every unit in order: the merged directory is a finished run */
    path_join(path, sizeof path, out_dir, "journal.bin");
    const journal_header hw = {.hash = s.hash, .n_units = s.n_units, .shard_k = 1, .shard_n = 1};
    if ((st = journal_create(&out, path, &hw, err, errlen)) != GS_OK) goto done;
    for (size_t u = 0; u < s.n_units; u++) {
        journal_record r;
        journal_blob b = {0};
        if ((st = journal_read_at(in[M.src[u]], M.offset[u], &r, &buf, &cap, err, errlen)) != GS_OK ||
            (st = journal_encode(&r, &b, err, errlen)) != GS_OK)
            goto done;
        /* one write per record; durability once at the end is enough for a copy */
        if (fwrite(b.bytes, 1, b.len, out.fp) != b.len) {
            journal_blob_free(&b);
            st = gs_fail(err, errlen, GS_ERR_IO, "%s: write failed: %s", path, strerror(errno));
            goto done;
        }
        journal_blob_free(&b);
        if (r.status != GS_OK) res->p.failed++;
        res->p.done++;
    }
    if (fflush(out.fp) != 0 || fsync(fileno(out.fp)) != 0) {
        st = gs_fail(err, errlen, GS_ERR_IO, "%s: write failed: %s", path, strerror(errno));
        goto done;
    }
    if ((st = journal_close(&out, err, errlen)) != GS_OK) goto done;
    for (size_t i = 0; i < s.n_keep; i++)
        for (int d = 0; d < s.n_dir; d++) {
            const size_t u = s.keep[i] * (size_t)s.n_dir + (size_t)d;
            char from[4096];
            timeseries_path(from, sizeof from, dirs[M.src[u]], &s, u);
            timeseries_path(path, sizeof path, out_dir, &s, u);
            if ((st = copy_file(from, path, err, errlen)) != GS_OK) goto done;
        }
    res->p.total = s.n_units;
    st = finalize(out_dir, &s, err, errlen);
done:
    if (out.fp) fclose(out.fp);
    if (st != GS_OK && made) remove_merge_output(out_dir, &s, made == 2);
    for (int i = 0; in && i < n_dirs; i++)
        if (in[i]) fclose(in[i]);
    free(in);
    free(buf);
    free(M.src);
    free(M.offset);
    jobs_free(&s);
    return st;
}
