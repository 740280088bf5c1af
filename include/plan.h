/* plan.h — the plan of a sweep: a spec file (read by spec.h) with its base configuration
 * ([model], [run]), the axes of [sweep] and the [output] section, expanded into numbered
 * jobs, work units and chains.  The runner (sweep.h) executes a plan; one job of it is
 * job.h's.
 *
 * Axis syntax (one line per axis in [sweep], any key of the params.h table, user units):
 *   name = start:stop:step     inclusive; the count is round((stop − start)/step) + 1 when
 *                              that is within 1e-9 of a whole number, else its floor, so
 *                              0.1:0.3:0.1 has 3 values; values are start + i·step
 *   name = lin(a, b, n)        n values evenly spaced from a to b (both included)
 *   name = log(a, b, n)        n values evenly spaced in log from a to b (a, b > 0)
 *   name = v1, v2, v3          a list (numbers, or words for enum keys)
 * A list may go on over indented continuation lines when a line ends with a comma.
 *   mode = grid | zip          grid: Cartesian product, first axis varies slowest (default);
 *                              zip: the axes advance together and must have equal lengths.
 * [output]
 *   keep_timeseries = 0, 17    job ids whose time histories are stored as well.
 * [basins]                     starting states (basins.h): every sweep point becomes
 *                              n_starts jobs, job = point · n_starts + start, so the jobs of
 *                              one point are consecutive; not with continuation ≠ none
 *                              (each start is its own state, not the previous job's).
 *
 * Every axis value is checked through config_set (range, unit, type) and every job through
 * config_validate before anything runs; errors read "FILE:LINE: KEY: what is wrong".  Two
 * values of one axis that configure the same (1000, 1e3) are refused.  A numeric value is
 * kept as the shortest text that reads back as it (numtext_exact; a range's or lin/log's
 * point: numtext_near, as meant to within the rounding of computing it), so expand, the
 * summary's columns, the manifest and the job all see one exact value.
 *
 * Work units.  With continuation = both every job is run twice (up, down); a unit is one
 * (job, direction) pair, unit = job · n_dir + dir (dir 0 = up, 1 = down), so outputs ordered
 * by unit are ordered by job, then up before down.  Without `both` unit = job.
 *
 * Chains.  Without continuation every unit is its own chain of length one (chain = unit).
 * With continuation the jobs sharing the indices of all axes but the first form a chain,
 * run in order along the first axis — up: from its first value as written to its last;
 * down: the reverse.  In zip mode all jobs form one chain.  Chain c has direction c % n_dir
 * and group c / n_dir (the combination of the other axes).
 */
#ifndef GS_PLAN_H
#define GS_PLAN_H

#include <stddef.h>
#include <stdint.h>

#include "basins.h"
#include "params.h"
#include "spec.h"
#include "status.h"

enum { PLAN_MAX_AXES = 16 };
/* --max-jobs: 1 000 000 unless given; at most 10^9 (a plan checks every job before any
 * runs).  --shard K/N: N ≤ 2^31 − 1 (shards past the chain count are empty). */
enum { PLAN_MAX_JOBS_DEFAULT = 1000000, PLAN_MAX_JOBS_LIMIT = 1000000000, PLAN_MAX_SHARDS = 2147483647 };
typedef enum { PLAN_GRID = 0, PLAN_ZIP = 1 } plan_mode;

typedef struct {
    const config_key *key;  /* the parameter varied */
    int line;               /* its line in the spec */
    size_t n;               /* number of values */
    char **values;          /* each as handed to config_set: numbers by numtext.h (exact), words for enums */
} plan_axis;

typedef struct {
    char *path;             /* spec file as given */
    char *text;             /* its bytes, verbatim */
    size_t text_len;
    uint64_t hash;          /* FNV-1a 64 of text: the manifest hash */
    gs_config base;         /* defaults + [model] + [run] */
    spec_origin origin;
    int n_axes;
    plan_axis axes[PLAN_MAX_AXES];
    int mode;               /* plan_mode */
    int mode_line;
    size_t n_jobs;          /* n_points · basins.n_starts */
    size_t n_points;        /* combinations of the axes */
    basins_spec basins;     /* [basins]; kind BASINS_NONE: one start per point, from rest */
    int n_dir;              /* 2 with continuation = both, else 1 */
    size_t n_units;         /* n_jobs · n_dir */
    size_t n_chains;
    size_t *keep;           /* keep_timeseries job ids, ascending */
    size_t n_keep;
    /* the fewest stroboscopic samples any job's window holds, and that job */
    size_t min_poincare_samples;
    size_t min_poincare_job;
} sweep_plan;

/* Read and expand the spec at path; refuse (GS_ERR_INPUT, "FILE:LINE: ...") a bad value,
 * zero jobs or more than max_jobs.  s must be freed with plan_free even on failure. */
gs_status plan_load(const char *path, size_t max_jobs, sweep_plan *s, char *err, size_t errlen);
/* The same from spec text in memory (len bytes, copied; path names it in messages). */
gs_status plan_parse(const char *path, const char *text, size_t len, size_t max_jobs, sweep_plan *s, char *err,
                     size_t errlen);
void plan_free(sweep_plan *s);

/* The sweep point of a job and its start index there (0 without [basins]). */
static inline size_t plan_point(const sweep_plan *s, size_t job) { return job / s->basins.n_starts; }
static inline size_t plan_start(const sweep_plan *s, size_t job) { return job % s->basins.n_starts; }
/* The state a unit starts from, the one rule that `run` and `sim --job` both follow: the
 * job's own starting state of [basins] (basins.h, in SI, written into own), else the state
 * its continuation chain handed it (handed; NULL: rest).  Returns own, handed, or NULL for
 * rest. */
const double *plan_unit_start(const sweep_plan *s, size_t unit, const double *handed, double own[BASINS_STATE]);

/* The value index of every axis for a job (first axis slowest in grid mode). */
void plan_indices(const sweep_plan *s, size_t job, size_t *idx);
/* The job's configuration: base plus its axis values. */
gs_status plan_config(const sweep_plan *s, size_t job, gs_config *cfg, char *err, size_t errlen);

size_t plan_chain_length(const sweep_plan *s);
/* The unit at position pos (0 … plan_chain_length − 1, in running order) of chain c. */
size_t plan_chain_unit(const sweep_plan *s, size_t c, size_t pos);
/* Shard k of n (1 ≤ k ≤ n) owns chain c when c % n == k − 1. */
static inline int plan_chain_in_shard(size_t c, int k, int n) { return (int)(c % (size_t)n) == k - 1; }
/* The chain a unit belongs to. */
size_t plan_unit_chain(const sweep_plan *s, size_t unit);

/* The fewest stroboscopic samples the window of a job of shard k/n holds, that job in *job
 * (the first such); (size_t)−1 when the shard holds no job (more shards than chains). */
size_t plan_fewest_samples(const sweep_plan *s, int shard_k, int shard_n, size_t *job);

/* 1 if job is listed in keep_timeseries. */
int plan_keep_timeseries(const sweep_plan *s, size_t job);

/* FNV-1a 64. */
uint64_t plan_hash(const void *data, size_t n);

#endif
