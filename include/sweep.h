/* sweep.h — the sweep runner: every job of a sweep_plan (plan.h) on all cores, results
 * journaled as they finish (journal.h), final files written from the journal.
 *
 * Output directory:
 *   spec.ini        the spec file, byte for byte (what `merge` and `--resume` compare)
 *   manifest.json   spec text and hash, expanded axes, program version, command line, shard
 *   journal.bin     the append-only record of finished units (journal.h)
 *   summary.csv     one row per finished unit, by unit (job, then up before down):
 *                   job, <axes>, [start, start_<coord>_<unit>… ([basins], sweepdir.h),]
 *                   [direction,] then the summary row (summary.h: status,
 *                   the observables, period, f_dom_order, transient_s, message)
 *   poincare.npy    float64 rows job, k, t, state[10], δ_y [, direction (+1 up, −1 down:
 *                   continuation = both only)], by unit then k; failed jobs add none
 *   timing.csv      job, [direction,] thread, wall_s — apart, because only it depends on
 *                   the schedule
 *   timeseries_<job>[_up|_down].npy   for [output] keep_timeseries (sim's column layout)
 *
 * The files that the shard merge (merge.h) writes as well come from sweepdir.h, the
 * manifest from manifest.h.
 *
 * Threads: one OpenMP team over the pending chains (dynamic scheduling), each thread with
 * one integ_workspace for all its jobs; one writer lock around the journal; the calling
 * thread supervises (progress, signals) and returns when the team is done — or, on a
 * second signal, writes what is done and returns at once, abandoning the running jobs.
 */
#ifndef GS_SWEEP_H
#define GS_SWEEP_H

#include <signal.h>
#include <stddef.h>

#include "plan.h"
#include "status.h"

typedef struct {
    size_t done;        /* units finished, this run and before (of this shard) */
    size_t total;       /* units of this shard */
    size_t failed;      /* of done, those with a status other than ok */
    size_t ran;         /* finished by this run */
    double elapsed_s;   /* of this run */
    int final;          /* 1 on the last call */
} sweep_progress;

typedef void (*sweep_progress_fn)(void *ctx, const sweep_progress *p);

typedef struct {
    const char *out_dir;
    int threads;                        /* ≤ 0: all cores */
    int resume;
    int shard_k, shard_n;               /* 1/1: everything */
    const char *version;
    const char *command_line;           /* for the manifest */
    volatile sig_atomic_t *signals;     /* signals received so far (may be NULL) */
    sweep_progress_fn progress;         /* called ~10×/s from the calling thread (may be NULL) */
    void *progress_ctx;
} sweep_options;

typedef struct {
    sweep_progress p;
    int interrupted;    /* stopped by a signal: resumable */
    int abandoned;      /* a second signal: running jobs were abandoned */
    long cut_at, cut_bytes;   /* --resume: the journal's torn tail cut off (bytes 0: none) */
    size_t cut_records;       /* the complete records in it, whose jobs run again */
} sweep_result;

/* Run (or resume) the sweep into o->out_dir.  GS_OK when every unit of the shard is done
 * (failed jobs included: they are results), GS_INTERRUPTED after a signal, GS_ERR_IO on a
 * write error (the run stops cleanly; what was journaled stays). */
gs_status sweep_run(const sweep_plan *s, const sweep_options *o, sweep_result *r, char *err, size_t errlen);

#endif
