/* sweepdir.h — the files of a sweep's result directory (layout in sweep.h) that the runner
 * and the shard merge (merge.h) both write: their paths, the spec copy, and the final files
 * summary.csv, poincare.npy and timing.csv, written from DIR/journal.bin ordered by unit, so
 * that every schedule, a resumed run and merged shards write the same bytes.
 */
#ifndef GS_SWEEPDIR_H
#define GS_SWEEPDIR_H

#include <stddef.h>
#include <stdio.h>

#include "plan.h"
#include "status.h"

/* DIR/NAME into out (n bytes). */
void sweepdir_path(char *out, size_t n, const char *dir, const char *name);

/* "up" or "down" for a unit of a continuation = both sweep, else NULL. */
const char *sweepdir_direction(const sweep_plan *s, size_t unit);

/* With [basins]: ",start,start_<coord>_<unit>…" (the header) and the job's values (the start
 * index and its varied coordinates in user units), after the axis columns of summary.csv,
 * timing.csv and `expand`; nothing without [basins]. */
void sweepdir_start_header(FILE *fp, const sweep_plan *s);
void sweepdir_start_columns(FILE *fp, const sweep_plan *s, size_t job);

/* DIR/timeseries_<job>[_up|_down].npy of a unit. */
void sweepdir_timeseries_path(char *out, size_t n, const char *dir, const sweep_plan *s, size_t unit);

/* The key columns of summary.csv and timing.csv: their header (job, the axes, [direction])
 * and a unit's values, without a trailing comma or line end. */
void sweepdir_key_header(FILE *fp, const sweep_plan *s);
void sweepdir_key_columns(FILE *fp, const sweep_plan *s, size_t unit);

/* The state the sweep in DIR (its journal.bin, of spec s) handed to `unit` along its
 * continuation chain: the final state of the last unit before it that ran well, into s0
 * (MODEL_NSTATE values) with that unit in *from_unit; *from_unit = −1 for rest (no
 * continuation, the chain's first unit, or no good unit before it).  Refused when the
 * journal is another spec's (with continuation or without) or lacks a unit before this
 * one.  A job's own start of [basins] is the plan's (plan_unit_start), not the journal's. */
gs_status sweepdir_start_state(const char *dir, const sweep_plan *s, size_t unit, double *s0, long *from_unit,
                               char *err, size_t errlen);

/* The final state of `unit` in DIR/journal.bin (of spec s) into s_final (MODEL_NSTATE
 * values); GS_ERR_INPUT when the journal is another spec's, lacks the unit, or holds it as
 * failed (the message names which). */
gs_status sweepdir_final_state(const char *dir, const sweep_plan *s, size_t unit, double *s_final, char *err,
                               size_t errlen);
/* DIR/run.lock held exclusively (flock) in *fd, so that one gearsweep command at a time
 * works in a sweep directory: a run (fresh or resumed) and `attractors`.  GS_ERR_INPUT when
 * another one holds it.  must_create 0: a directory where the file can be neither created
 * nor opened (read-only, never run in) leaves *fd = −1 with GS_OK — no run works there. */
gs_status sweepdir_lock(const char *dir, int must_create, int *fd, char *err, size_t errlen);

/* DIR/spec.ini: the spec's bytes as read (what `merge` and `--resume` compare; crash-safe). */
gs_status sweepdir_write_spec(const char *dir, const sweep_plan *s, char *err, size_t errlen);

/* summary.csv, poincare.npy and timing.csv of every unit in DIR/journal.bin (which must be
 * of this spec); units not in the journal are left out. */
gs_status sweepdir_finalize(const char *dir, const sweep_plan *s, char *err, size_t errlen);

#endif
