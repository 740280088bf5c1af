/* merge.h — join the shard directories of one sweep (run --shard K/N, sweep.h) into one
 * directory, as one run of the whole sweep would have written it: the same summary.csv and
 * poincare.npy byte for byte, one journal of every unit, and a manifest of shard 1/1.
 */
#ifndef GS_MERGE_H
#define GS_MERGE_H

#include <stddef.h>

#include "status.h"
#include "sweep.h"

/* Join dirs into out_dir (new or empty); refuses shards of different specs, overlapping
 * shards and gaps, and leaves nothing behind when it fails.  r->p counts the units. */
gs_status merge_shards(const char *const *dirs, int n_dirs, const char *out_dir, size_t max_jobs,
                       const char *version, const char *command_line, sweep_result *r, char *err, size_t errlen);

#endif
