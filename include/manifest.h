/* manifest.h — DIR/manifest.json of a sweep: what produced the directory (program, version,
 * command line, shard) and what it holds (the spec's text and hash, the expanded axes, the
 * kept time histories, the columns of poincare.npy), for readers of the results
 * (scripts/gsresult.py) and for `--resume`, which compares the spec hash.
 */
#ifndef GS_MANIFEST_H
#define GS_MANIFEST_H

#include <stdio.h>

#include "params.h"
#include "plan.h"
#include "status.h"

/* DIR/manifest.json for shard k of n of s (crash-safe, store.h). */
gs_status manifest_write(const char *dir, const sweep_plan *s, int shard_k, int shard_n, const char *version,
                         const char *command_line, char *err, size_t errlen);

/* What made the directory of a single-configuration command (`sim`, `hbm`): its name,
 * version and command line, the spec's path and text (NULL: none) and the --set options;
 * for `sim --job`, the job, its direction (NULL: none), the run directory given for its
 * start (--from or RUNDIR; NULL: none) and the state it started from (NULL: rest) — its
 * own of [basins], or the one its continuation chain handed it. */
typedef struct {
    const char *command, *version, *command_line;
    const char *spec_path, *spec_text;
    size_t spec_len;
    const char *const *sets;
    int n_sets;
    long job;               /* −1: not a sweep's job */
    const char *direction, *from;
    const double *start_state;  /* MODEL_NSTATE values, SI */
} manifest_info;

/* DIR/manifest.json of `sim` or `hbm` (crash-safe): the fields of *mi, "parameters" — every
 * key of [model], [run] and [hbm] as run — and "given": the keys the spec, an axis or
 * --set gave (a line or an option in origin), the ones a plot title names. */
gs_status manifest_write_config(const char *dir, const manifest_info *mi, const gs_config *cfg,
                                const spec_origin *origin, char *err, size_t errlen);

/* The command whose results DIR holds, into name (n bytes): "sim" or "hbm" (their
 * manifest's "command"), "run" (a sweep's manifest, journal.bin, spec.ini, poincare.npy or
 * run.lock; merge writes the same), "hbm" (frf.csv or coeffs.npy), "sim" (timeseries.npy or
 * spectrum.csv), "shoot" (branch.csv or bifurcation_curves.csv); "" when DIR is missing, empty, or holds none of these. */
void manifest_dir_owner(const char *dir, char *name, size_t n);

/* The output directory of `sim` or `hbm` (command): refused when it holds another command's
 * results (manifest_dir_owner), whatever force says; else store_prepare_dir. */
gs_status manifest_prepare_dir(const char *dir, const char *command, int force, char *err, size_t errlen);

/* JSON pieces, also for `params --json`: s as a JSON string (quotes and control characters
 * escaped); key k's value in cfg as JSON (numbers bare, null when not finite; words quoted;
 * true or false). */
void manifest_json_string(FILE *fp, const char *s);
void manifest_json_value(FILE *fp, const gs_config *cfg, const config_key *k);

/* argv as one line for a manifest (arguments with blanks or quotes in single quotes). */
void manifest_command_line(int argc, char **argv, char *out, size_t n);

/* The spec hash recorded in DIR/manifest.json into *hash; 0 on success, −1 when the file is
 * missing or holds no hash. */
int manifest_spec_hash(const char *dir, unsigned long long *hash);

#endif
