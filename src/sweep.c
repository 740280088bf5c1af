/* sweep.c — the sweep runner (sweep.h); the shard merge is merge.c, the shared files sweepdir.c.
 *
 * Flow of a run: expand (plan.c) → directory, spec copy, manifest, journal (or, resuming,
 * read the journal back and cut its torn tail) → pending chains → an OpenMP team on a
 * helper thread runs them (dynamic schedule, one integ_workspace per thread) while the
 * calling thread supervises → final files written from the journal, ordered by unit.
 *
 * Determinism: a unit's result depends on its configuration and start state only; the start
 * state of a continuation step is the previous step's final state, taken from memory or,
 * after a resume, from the journal's exact bits; a start of [basins] is a function of the
 * job alone (basins.h) — so every schedule, a resumed run and merged shards write the same
 * summary.csv and poincare.npy.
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
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "integ.h"
#include "job.h"
#include "journal.h"
#include "manifest.h"
#include "observe.h"
#include "spec.h"
#include "store.h"
#include "summary.h"
#include "sweepdir.h"
#include "wallclock.h"

/* ---- the run ---- */

typedef struct {
    const sweep_plan *s;
    const sweep_options *o;
    int threads;
    int cont;                   /* continuation: start states are carried */
    unsigned char *done;        /* by unit: 0 pending, 1 ok, 2 failed */
    double *s_final;            /* by unit × MODEL_NSTATE (continuation only) */
    size_t *pending;            /* chains with work left */
    size_t n_pending;
    journal *j;
    omp_lock_t lock;            /* the one writer: journal, counters, first error */
    size_t total, n_done, n_failed, n_ran;
    gs_status error;            /* first fatal error (write failure) */
    char err[512];
    atomic_int stop;            /* stop dispatching: a signal or an error */
    atomic_int finished;        /* the team has returned */
    int lock_fd;                /* DIR/run.lock, held (flock) for the whole run */
    long cut_at, cut_bytes;     /* --resume: the journal's torn tail that was cut off */
    size_t cut_records;         /* the complete records in it */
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

/* Run one unit's job into *out from the state plan_unit_start names (handed: what its
 * continuation chain hands on, NULL: nothing); returns the status of its configuration
 * (GS_OK when the job itself ran, whatever its own status). */
static gs_status compute_unit(const run_state *R, size_t unit, const double *handed, integ_workspace *ws,
                              job_output *out)
{
    const sweep_plan *s = R->s;
    const size_t job = unit / (size_t)s->n_dir;
    double own[MODEL_NSTATE];
    const double *s0 = plan_unit_start(s, unit, handed, own);
    char msg[512];
    memset(out, 0, sizeof *out);
    gs_config cfg;
    gear_derived d;
    job_options jo = {0};
    gs_status st = plan_config(s, job, &cfg, msg, sizeof msg);
    if (st == GS_OK) st = params_derive(&cfg.model, &d, msg, sizeof msg);
    if (st == GS_OK) {
        const int keep = plan_keep_timeseries(s, job);
        jo.samples_per_period = keep ? cfg.run.samples_per_period : 0;
        jo.poincare_period = run_poincare_period(&cfg.run, &d);
        job_run(ws, &cfg, s0, &jo, out);
    } else {
        /* validated at expansion, so this is not expected; record it as the job's failure */
        out->status = st;
        out->period = -1;
        out->f_dom_order = NAN;
        out->transient_s = NAN;
        snprintf(out->message, sizeof out->message, "%s", msg);
    }
    return st;
}

/* The unit's kept time history (when its job is listed and ran) and its journal record in
 * *blob; a failure here is a write failure of the run, with its message in wmsg. */
static gs_status encode_unit(const run_state *R, size_t unit, int tid, double wall, const job_output *out,
                             int job_ran, journal_blob *blob, char *wmsg, size_t wlen)
{
    const sweep_plan *s = R->s;
    gs_status wst = GS_OK;
    if (job_ran && plan_keep_timeseries(s, unit / (size_t)s->n_dir)) {
        char path[4096];
        sweepdir_timeseries_path(path, sizeof path, R->o->out_dir, s, unit);
        wst = store_npy_write(path, out->observer.samples, out->observer.n_samples, OBS_TS_COLS, wmsg, wlen);
    }
    size_t row_len = 0;
    char *row = summary_row(out, SUMMARY_SWEEP, s->base.run.lyapunov, &row_len);
    journal_record rec = {
        .unit = unit,
        .status = (int32_t)out->status,
        .thread = tid,
        .wall_s = wall,
        .row_len = (uint32_t)row_len,
        .n_poincare = out->status == GS_OK ? (uint32_t)out->observer.n_poincare : 0,
        .row = row,
        .poincare = out->observer.poincare,
    };
    memcpy(rec.s_final, out->s_final, sizeof rec.s_final);
    if (wst == GS_OK && !row) wst = gs_fail(wmsg, wlen, GS_ERR_NOMEM, "summary row: out of memory");
    if (wst == GS_OK) wst = journal_encode(&rec, blob, wmsg, wlen);
    free(row);
    return wst;
}

/* Under the writer lock: append the record (durable before the unit counts as done) and
 * count the unit, or record the run's first fatal error. */
static void commit_unit(run_state *R, size_t unit, int ok, const double *s_out, gs_status wst, char *wmsg,
                        size_t wlen, const journal_blob *blob)
{
    omp_set_lock(&R->lock);
    if (wst != GS_OK) {
        fatal(R, wst, wmsg);
    } else if (R->error == GS_OK) {
        if ((wst = journal_append(R->j, blob, wmsg, wlen)) != GS_OK) {
            fatal(R, wst, wmsg);
        } else {
            R->done[unit] = ok ? 1 : 2;
            if (ok && R->cont) memcpy(R->s_final + unit * MODEL_NSTATE, s_out, MODEL_NSTATE * sizeof(double));
            R->n_done++;
            R->n_ran++;
            if (!ok) R->n_failed++;
        }
    }
    omp_unset_lock(&R->lock);
}

/* Run one unit from s0 (NULL: rest); *ok and s_out (continuation) on return. */
static void run_unit(run_state *R, size_t unit, const double *s0, integ_workspace *ws, int tid, double *s_out,
                     int *ok)
{
    job_output out;
    const double t0 = wallclock_seconds();
    const gs_status st = compute_unit(R, unit, s0, ws, &out);
    const double wall = wallclock_seconds() - t0;
    *ok = out.status == GS_OK;
    if (*ok && R->cont) memcpy(s_out, out.s_final, sizeof out.s_final);
    char wmsg[512] = "";
    journal_blob blob = {0};
    gs_status wst = encode_unit(R, unit, tid, wall, &out, st == GS_OK, &blob, wmsg, sizeof wmsg);
    job_output_free(&out);
    commit_unit(R, unit, *ok, s_out, wst, wmsg, sizeof wmsg, &blob);
    journal_blob_free(&blob);
}

/* A chain in its running order; a failed step hands on the last good state (or rest). */
static void run_chain(run_state *R, size_t c, integ_workspace *ws, int tid)
{
    const sweep_plan *s = R->s;
    const size_t len = plan_chain_length(s);
    double cur[MODEL_NSTATE], next[MODEL_NSTATE];
    int have = 0;
    for (size_t pos = 0; pos < len; pos++) {
        const size_t u = plan_chain_unit(s, c, pos);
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
    sigaddset(&block, SIGHUP);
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
    const sweep_plan *s = R->s;
    const size_t u = (size_t)r->unit;
    if (u >= s->n_units) return gs_fail(C->err, C->errlen, GS_ERR_INPUT, "journal: unit %zu beyond the spec's %zu", u, s->n_units);
    if (!plan_chain_in_shard(plan_unit_chain(s, u), R->o->shard_k, R->o->shard_n)) {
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
 * would otherwise journal every job twice): DIR/run.lock, held for the whole run. */
static gs_status lock_dir(const char *dir, run_state *R, char *err, size_t errlen)
{
    return sweepdir_lock(dir, 1, &R->lock_fd, err, errlen);
}

/* spec.ini, manifest.json and an empty journal in a prepared, locked directory. */
static gs_status start_fresh(const sweep_plan *s, const sweep_options *o, run_state *R, const char *jpath,
                             const journal_header *want, char *err, size_t errlen)
{
    gs_status st;
    if ((st = sweepdir_write_spec(o->out_dir, s, err, errlen)) != GS_OK) return st;
    if ((st = manifest_write(o->out_dir, s, o->shard_k, o->shard_n, o->version, o->command_line, err, errlen)) != GS_OK)
        return st;
    return journal_create(&R->j, jpath, want, err, errlen);
}

/* 1 when DIR holds nothing but what a run that stopped before its manifest leaves behind:
 * run.lock, this spec's spec.ini, and temporary files of the two; else 0 and the first
 * other entry's name in *other. */
static int holds_only_start_of(const char *dir, const sweep_plan *s, char *other, size_t n)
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
            sweepdir_path(path, sizeof path, dir, name);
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

/* A fresh run: a new or empty directory, locked, with spec, manifest and an empty journal. */
static gs_status open_fresh(const sweep_plan *s, const sweep_options *o, run_state *R, const char *jpath,
                            const journal_header *want, char *err, size_t errlen)
{
    gs_status st = store_prepare_dir(o->out_dir, 0, err, errlen);
    if (st == GS_ERR_EXISTS)
        return gs_fail(err, errlen, GS_ERR_EXISTS,
                       "%s: holds results already; use --resume to continue that sweep, or another directory",
                       o->out_dir);
    if (st != GS_OK) return st;
    if ((st = lock_dir(o->out_dir, R, err, errlen)) != GS_OK) return st;
    return start_fresh(s, o, R, jpath, want, err, errlen);
}

/* --resume on a directory without manifest.json: the manifest is written before the journal,
 * so nothing of this sweep ran yet — unless the directory holds something else (a sim's
 * results, another sweep's files), which resuming must not overwrite; checked before the
 * lock file is made, and again after. */
static gs_status resume_unstarted(const sweep_plan *s, const sweep_options *o, run_state *R, const char *jpath,
                                  const journal_header *want, char *err, size_t errlen)
{
    struct stat sb;
    if (stat(jpath, &sb) == 0)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: a journal without manifest.json: not a gearsweep sweep directory",
                       o->out_dir);
    char other[300];
    gs_status st;
    for (int locked = 0; locked < 2; locked++) {
        if (!holds_only_start_of(o->out_dir, s, other, sizeof other))
            return gs_fail(err, errlen, GS_ERR_INPUT,
                           "%s: holds %s but no manifest.json: not a directory of this sweep; resuming is refused "
                           "and nothing was changed: run into a new or empty directory",
                           o->out_dir, other);
        if (!locked && (st = lock_dir(o->out_dir, R, err, errlen)) != GS_OK) return st;
    }
    return start_fresh(s, o, R, jpath, want, err, errlen);
}

/* The journal of a started sweep read back (its units counted as done, the final states of
 * continuation kept) and reopened for appending past its last complete record. */
static gs_status resume_journal(const sweep_plan *s, const sweep_options *o, run_state *R, const char *jpath,
                                char *err, size_t errlen)
{
    journal_header h;
    long good_end, torn;
    resume_ctx C = {.R = R, .err = err, .errlen = errlen};
    gs_status st;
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
    if (torn > 0) {
        /* said, not silent: a crash tears one record, a damaged byte drops every one after it */
        R->cut_at = good_end;
        R->cut_bytes = torn;
        if ((st = journal_count_tail(jpath, good_end, h.n_units, &R->cut_records, err, errlen)) != GS_OK) return st;
    }
    return journal_reopen(&R->j, jpath, good_end, err, errlen);
}

/* --resume on a directory with a manifest: the same spec, locked, then its journal. */
static gs_status resume_started(const sweep_plan *s, const sweep_options *o, run_state *R, const char *jpath,
                                const journal_header *want, char *err, size_t errlen)
{
    char mpath[4096];
    sweepdir_path(mpath, sizeof mpath, o->out_dir, "manifest.json");
    unsigned long long mh;
    struct stat sb;
    gs_status st;
    if ((st = lock_dir(o->out_dir, R, err, errlen)) != GS_OK) return st;
    store_remove_stale(o->out_dir); /* a killed run's final files, half written */
    if (manifest_spec_hash(o->out_dir, &mh) != 0)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: unreadable, or not a gearsweep manifest", mpath);
    if (mh != (unsigned long long)s->hash)
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "%s: the spec changed since this sweep started (manifest hash %016llx, %s has %016llx); "
                       "resuming is refused: run it into a new directory",
                       o->out_dir, mh, s->path, (unsigned long long)s->hash);
    if (stat(jpath, &sb) != 0 || sb.st_size < JOURNAL_HEADER_BYTES) {
        /* a crash between creating the journal and its header reaching the disk */
        unlink(jpath);
        return journal_create(&R->j, jpath, want, err, errlen);
    }
    return resume_journal(s, o, R, jpath, err, errlen);
}

/* A fresh run needs an empty (or new) directory.  --resume continues the sweep found there
 * — or starts it when there is none yet (no directory, or one a crash left before its
 * manifest was written), so that a batch script can always pass --resume. */
static gs_status open_output(const sweep_plan *s, const sweep_options *o, run_state *R, char *err, size_t errlen)
{
    char jpath[4096], mpath[4096];
    sweepdir_path(jpath, sizeof jpath, o->out_dir, "journal.bin");
    sweepdir_path(mpath, sizeof mpath, o->out_dir, "manifest.json");
    const journal_header want = {.hash = s->hash, .n_units = s->n_units, .shard_k = (uint32_t)o->shard_k,
                                 .shard_n = (uint32_t)o->shard_n};
    gs_status st;
    struct stat sb;
    if ((st = store_check_dir(o->out_dir, err, errlen)) != GS_OK) return st;
    char owner[64];
    manifest_dir_owner(o->out_dir, owner, sizeof owner);
    if (!strcmp(owner, "sim") || !strcmp(owner, "hbm"))
        return gs_fail(err, errlen, GS_ERR_EXISTS,
                       "%s: holds the results of `gearsweep %s`, not a sweep; %s is refused and nothing was "
                       "changed: run into a new or empty directory", o->out_dir, owner,
                       o->resume ? "resuming" : "running there");
    if (!o->resume || stat(o->out_dir, &sb) != 0) return open_fresh(s, o, R, jpath, &want, err, errlen);
    if (!S_ISDIR(sb.st_mode)) return gs_fail(err, errlen, GS_ERR_INPUT, "%s: not a directory", o->out_dir);
    if (stat(mpath, &sb) != 0) return resume_unstarted(s, o, R, jpath, &want, err, errlen);
    return resume_started(s, o, R, jpath, &want, err, errlen);
}

static void run_state_free(run_state *R)
{
    if (R->lock_fd >= 0) close(R->lock_fd);
    omp_destroy_lock(&R->lock);
    free(R->done);
    free(R->s_final);
    free(R->pending);
    free(R);
}

/* The state of a run of s with o: nothing done yet, no directory touched. */
static gs_status run_state_new(run_state **Rp, const sweep_plan *s, const sweep_options *o, char *err, size_t errlen)
{
    run_state *R = *Rp = calloc(1, sizeof *R);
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
    R->done = calloc(s->n_units, 1);
    R->s_final = R->cont ? calloc(s->n_units * MODEL_NSTATE, sizeof(double)) : NULL;
    R->pending = malloc(s->n_chains * sizeof *R->pending);
    if (!R->done || !R->pending || (R->cont && !R->s_final)) {
        run_state_free(R);
        *Rp = NULL;
        return gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory for %zu jobs", s->n_units);
    }
    return GS_OK;
}

/* The shard's units, and the chains with work left. */
static void find_pending(run_state *R)
{
    const sweep_plan *s = R->s;
    const size_t len = plan_chain_length(s);
    for (size_t c = 0; c < s->n_chains; c++) {
        if (!plan_chain_in_shard(c, R->o->shard_k, R->o->shard_n)) continue;
        R->total += len;
        int todo = 0;
        for (size_t pos = 0; pos < len && !todo; pos++) todo = !R->done[plan_chain_unit(s, c, pos)];
        if (todo) R->pending[R->n_pending++] = c;
    }
}

/* On the calling thread while the team runs: progress about 10 times a second; a first
 * signal stops dispatching (running jobs finish), a second abandons the running jobs.
 * Returns 1 when abandoned: then the writer lock is held for good (no more records) and
 * *res holds the counts. */
static int supervise(run_state *R, double t0, sweep_result *res)
{
    const sweep_options *o = R->o;
    sweep_progress p;
    while (!atomic_load(&R->finished)) {
        const struct timespec tick = {0, 100 * 1000 * 1000};
        nanosleep(&tick, NULL);
        const int sig = o->signals ? (int)*o->signals : 0;
        if (sig >= 1 && !atomic_load(&R->stop)) {
            atomic_store(&R->stop, 1);
            res->interrupted = 1;
        }
        if (sig >= 2) {
            omp_set_lock(&R->lock);
            res->abandoned = 1;
            res->p.done = R->n_done;
            res->p.total = R->total;
            res->p.failed = R->n_failed;
            res->p.ran = R->n_ran;
            res->p.elapsed_s = wallclock_seconds() - t0;
            res->p.final = 1;
            return 1;
        }
        if (o->progress) {
            snapshot(R, t0, 0, &p);
            o->progress(o->progress_ctx, &p);
        }
    }
    return 0;
}

/* After the team: close the journal, write the final files, and say how the run ended —
 * the first fatal error wins over the final files', then an unfinished shard. */
static gs_status finish_run(run_state *R, double t0, sweep_result *res, char *err, size_t errlen)
{
    const sweep_options *o = R->o;
    char cmsg[512];
    gs_status cst = journal_close(R->j, cmsg, sizeof cmsg);
    R->j = NULL;
    if (R->error == GS_OK && cst != GS_OK) fatal(R, cst, cmsg);
    snapshot(R, t0, 1, &res->p);
    if (o->progress) o->progress(o->progress_ctx, &res->p);
    gs_status fst = sweepdir_finalize(o->out_dir, R->s, err, errlen);
    if (R->error != GS_OK) return gs_fail(err, errlen, R->error, "%s", R->err);
    if (fst != GS_OK) return fst;
    if (res->p.done < res->p.total) {
        res->interrupted = 1;
        return gs_fail(err, errlen, GS_INTERRUPTED, "interrupted: %zu of %zu jobs done; --resume runs the rest",
                       res->p.done, res->p.total);
    }
    res->interrupted = 0;
    return GS_OK;
}

gs_status sweep_run(const sweep_plan *s, const sweep_options *o, sweep_result *res, char *err, size_t errlen)
{
    memset(res, 0, sizeof *res);
    if (o->shard_n < 1 || o->shard_k < 1 || o->shard_k > o->shard_n)
        return gs_fail(err, errlen, GS_ERR_INPUT, "--shard %d/%d: need 1 ≤ K ≤ N", o->shard_k, o->shard_n);
    run_state *R;
    gs_status st = run_state_new(&R, s, o, err, errlen);
    if (st != GS_OK) return st;
    if ((st = open_output(s, o, R, err, errlen)) != GS_OK) goto out;
    res->cut_at = R->cut_at;
    res->cut_bytes = R->cut_bytes;
    res->cut_records = R->cut_records;
    find_pending(R);
    const double t0 = wallclock_seconds();
    pthread_t team;
    if (pthread_create(&team, NULL, team_main, R) != 0) {
        st = gs_fail(err, errlen, GS_ERR_INTERNAL, "cannot start the worker threads");
        journal_close(R->j, NULL, 0);
        R->j = NULL;
        goto out;
    }
    if (supervise(R, t0, res)) {
        /* abandoned: write what the journal holds and return; R and the team are left to
         * the caller's exit, which does not wait for them */
        journal_flush(R->j);
        gs_status fst = sweepdir_finalize(o->out_dir, s, err, errlen);
        return fst != GS_OK ? fst : GS_INTERRUPTED;
    }
    pthread_join(team, NULL);
    st = finish_run(R, t0, res, err, errlen);
out:
    run_state_free(R);
    return st;
}
