/* merge.c — shard directories joined into one (merge.h).
 *
 * Phases: check the shards' journals share one spec → index every unit's record in its
 * shard (overlaps and gaps refused) → prepare the output directory → spec copy, manifest,
 * one journal of every unit in order → kept time histories copied → final files
 * (sweepdir.h).  A failed merge removes what it wrote.
 */
#include "merge.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "journal.h"
#include "manifest.h"
#include "store.h"
#include "sweepdir.h"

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
static void remove_merge_output(const char *out_dir, const sweep_plan *s, int remove_dir)
{
    static const char *const names[] = {"spec.ini", "manifest.json", "journal.bin", "summary.csv", "poincare.npy",
                                        "timing.csv"};
    char path[4096];
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        sweepdir_path(path, sizeof path, out_dir, names[i]);
        unlink(path);
    }
    for (size_t i = 0; i < s->n_keep; i++)
        for (int d = 0; d < s->n_dir; d++) {
            sweepdir_timeseries_path(path, sizeof path, out_dir, s, s->keep[i] * (size_t)s->n_dir + (size_t)d);
            unlink(path);
        }
    if (remove_dir) rmdir(out_dir);
}

/* The shards' journals share one spec: their headers' hash and unit count, into *h0. */
static gs_status check_shards(const char *const *dirs, int n_dirs, const char *out_dir, journal_header *h0,
                              char *err, size_t errlen)
{
    gs_status st = store_check_dir(out_dir, err, errlen);
    for (int i = 0; i < n_dirs && st == GS_OK; i++) st = store_check_dir(dirs[i], err, errlen);
    if (st != GS_OK) return st;
    char path[4096];
    journal_header h;
    sweepdir_path(path, sizeof path, dirs[0], "journal.bin");
    if ((st = journal_scan(path, h0, NULL, NULL, NULL, NULL, err, errlen)) != GS_OK) return st;
    for (int i = 1; i < n_dirs; i++) {
        sweepdir_path(path, sizeof path, dirs[i], "journal.bin");
        if ((st = journal_scan(path, &h, NULL, NULL, NULL, NULL, err, errlen)) != GS_OK) return st;
        if (h.hash != h0->hash || h.n_units != h0->n_units)
            return gs_fail(err, errlen, GS_ERR_INPUT, "%s and %s were run from different specs (hash %016llx vs %016llx)",
                           dirs[0], dirs[i], (unsigned long long)h0->hash, (unsigned long long)h.hash);
    }
    return GS_OK;
}

/* Every unit's shard and record offset (overlaps refused), each shard's journal open for
 * reading in in[], and no unit missing. */
static gs_status index_shards(merge_ctx *M, const sweep_plan *s, int n_dirs, FILE **in, char *err, size_t errlen)
{
    char path[4096];
    journal_header h;
    gs_status st;
    for (size_t u = 0; u < s->n_units; u++) M->src[u] = -1;
    for (int i = 0; i < n_dirs; i++) {
        M->dir = i;
        sweepdir_path(path, sizeof path, M->dirs[i], "journal.bin");
        if ((st = journal_scan(path, &h, merge_record, M, NULL, NULL, err, errlen)) != GS_OK) return st;
        if (!(in[i] = fopen(path, "rb")))
            return gs_fail(err, errlen, GS_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    }
    size_t missing = 0, first_missing = 0;
    for (size_t u = 0; u < s->n_units; u++)
        if (M->src[u] < 0 && missing++ == 0) first_missing = u;
    if (missing)
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "%zu of %zu jobs are in none of the shards (first: job %zu); a shard is missing or unfinished "
                       "(finish it with run --resume)",
                       missing, s->n_units, first_missing / (size_t)s->n_dir);
    return GS_OK;
}

/* One journal holding every unit in order, so that the merged directory is a finished run;
 * one write per record, made durable once at the end (enough for a copy). */
static gs_status write_journal(const char *out_dir, const sweep_plan *s, const merge_ctx *M, FILE **in,
                               sweep_result *res, char *err, size_t errlen)
{
    char path[4096];
    sweepdir_path(path, sizeof path, out_dir, "journal.bin");
    const journal_header hw = {.hash = s->hash, .n_units = s->n_units, .shard_k = 1, .shard_n = 1};
    journal *out;
    unsigned char *buf = NULL;
    size_t cap = 0;
    gs_status st = journal_create(&out, path, &hw, err, errlen);
    for (size_t u = 0; u < s->n_units && st == GS_OK; u++) {
        journal_record r;
        journal_blob b = {0};
        if ((st = journal_read_at(in[M->src[u]], M->offset[u], &r, &buf, &cap, err, errlen)) == GS_OK &&
            (st = journal_encode(&r, &b, err, errlen)) == GS_OK)
            st = journal_append_unsynced(out, &b, err, errlen);
        journal_blob_free(&b);
        if (st != GS_OK) break;
        if (r.status != GS_OK) res->p.failed++;
        res->p.done++;
    }
    free(buf);
    if (st == GS_OK) st = journal_sync(out, err, errlen);
    gs_status cst = journal_close(out, st == GS_OK ? err : NULL, errlen);
    return st != GS_OK ? st : cst;
}

/* The kept time histories, each from the shard that ran its unit. */
static gs_status copy_timeseries(const char *out_dir, const sweep_plan *s, const merge_ctx *M, char *err,
                                 size_t errlen)
{
    char from[4096], to[4096];
    gs_status st;
    for (size_t i = 0; i < s->n_keep; i++)
        for (int d = 0; d < s->n_dir; d++) {
            const size_t u = s->keep[i] * (size_t)s->n_dir + (size_t)d;
            sweepdir_timeseries_path(from, sizeof from, M->dirs[M->src[u]], s, u);
            sweepdir_timeseries_path(to, sizeof to, out_dir, s, u);
            if ((st = copy_file(from, to, err, errlen)) != GS_OK) return st;
        }
    return GS_OK;
}

/* A new or empty out_dir; *made: 1 when it existed (empty), 2 when merge created it. */
static gs_status prepare_output(const char *out_dir, int *made, char *err, size_t errlen)
{
    struct stat sb;
    const int existed = stat(out_dir, &sb) == 0;
    gs_status st = store_prepare_dir(out_dir, 0, err, errlen);
    if (st == GS_ERR_EXISTS)
        return gs_fail(err, errlen, GS_ERR_EXISTS, "%s: holds files already; merge into a new or empty directory",
                       out_dir);
    if (st == GS_OK) *made = existed ? 1 : 2;
    return st;
}

/* The merged directory's files, in the order a run writes them. */
static gs_status write_output(const char *out_dir, const sweep_plan *s, const merge_ctx *M, FILE **in,
                              const char *version, const char *command_line, sweep_result *res, char *err,
                              size_t errlen)
{
    gs_status st;
    if ((st = sweepdir_write_spec(out_dir, s, err, errlen)) != GS_OK ||
        (st = manifest_write(out_dir, s, 1, 1, version, command_line, err, errlen)) != GS_OK ||
        (st = write_journal(out_dir, s, M, in, res, err, errlen)) != GS_OK ||
        (st = copy_timeseries(out_dir, s, M, err, errlen)) != GS_OK)
        return st;
    res->p.total = s->n_units;
    return sweepdir_finalize(out_dir, s, err, errlen);
}

gs_status merge_shards(const char *const *dirs, int n_dirs, const char *out_dir, size_t max_jobs,
                       const char *version, const char *command_line, sweep_result *res, char *err, size_t errlen)
{
    memset(res, 0, sizeof *res);
    if (n_dirs < 1) return gs_fail(err, errlen, GS_ERR_INPUT, "no shard directories given");
    journal_header h0;
    gs_status st = check_shards(dirs, n_dirs, out_dir, &h0, err, errlen);
    if (st != GS_OK) return st;
    char path[4096];
    sweep_plan s;
    sweepdir_path(path, sizeof path, dirs[0], "spec.ini");
    if ((st = plan_load(path, max_jobs, &s, err, errlen)) != GS_OK) {
        plan_free(&s);
        return st;
    }
    merge_ctx M = {.dirs = dirs, .err = err, .errlen = errlen, .units = (size_t)s.n_dir, .n_units = s.n_units};
    M.src = malloc(s.n_units * sizeof *M.src);
    M.offset = malloc(s.n_units * sizeof *M.offset);
    FILE **in = calloc((size_t)n_dirs, sizeof *in);
    int made = 0; /* 1: out_dir was empty and is being filled, 2: and merge created it */
    if (!M.src || !M.offset || !in)
        st = gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
    else if (s.hash != h0.hash || s.n_units != h0.n_units)
        st = gs_fail(err, errlen, GS_ERR_INPUT, "%s: does not match its journal", path);
    if (st == GS_OK) st = index_shards(&M, &s, n_dirs, in, err, errlen);
    if (st == GS_OK) st = prepare_output(out_dir, &made, err, errlen);
    if (st == GS_OK) st = write_output(out_dir, &s, &M, in, version, command_line, res, err, errlen);
    if (st != GS_OK && made) remove_merge_output(out_dir, &s, made == 2);
    for (int i = 0; in && i < n_dirs; i++)
        if (in[i]) fclose(in[i]);
    free(in);
    free(M.src);
    free(M.offset);
    plan_free(&s);
    return st;
}
