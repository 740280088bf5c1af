/* manifest.h — DIR/manifest.json of a sweep: what produced the directory (program, version,
 * command line, shard) and what it holds (the spec's text and hash, the expanded axes, the
 * kept time histories, the columns of poincare.npy), for readers of the results
 * (scripts/gsresult.py) and for `--resume`, which compares the spec hash.
 */
#ifndef GS_MANIFEST_H
#define GS_MANIFEST_H

#include "plan.h"
#include "status.h"

/* DIR/manifest.json for shard k of n of s (crash-safe, store.h). */
gs_status manifest_write(const char *dir, const sweep_plan *s, int shard_k, int shard_n, const char *version,
                         const char *command_line, char *err, size_t errlen);

/* The spec hash recorded in DIR/manifest.json into *hash; 0 on success, −1 when the file is
 * missing or holds no hash. */
int manifest_spec_hash(const char *dir, unsigned long long *hash);

#endif
