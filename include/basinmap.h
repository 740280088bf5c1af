/* basinmap.h — the attractors of a finished run (or of merged shards) and the basin of every
 * work unit, from DIR/journal.bin (src/basinmap.c; `gearsweep attractors DIR` prints them).
 *
 * Per sweep point the work units of the point (its [basins] starts, and with continuation =
 * both its up and down runs) are grouped by the attractor they end on (attractors.h); the
 * attractors of successive points (in job order: along the axis of a one-axis sweep) are
 * matched so that an id names the same attractor along the sweep.  Summary values are read
 * by column name from the journal's summary rows (summary.h's header), so columns added
 * there do not move them.
 *
 * What a unit hands to the grouping (attractors.h):
 *   Poincaré points: y_p, y_g, x and their velocities — not z_p, z_g, whose means float
 *     inside the bearing clearance with the start (MODEL.md §6) without making another
 *     attractor, and not δ_y, which the others and the phase determine (MODEL.md §5);
 *   scale of each: its peak-to-peak over the window (velocities: ω_m times that, the
 *     size of a motion at the mesh frequency), at least a tenth of the largest of the
 *     group, so that a coordinate that barely moves is not held to its own solver noise;
 *   features: min, max and mean of y_p, y_g, x and δ_y over the window (MODEL.md §8),
 *     against the largest of their peak-to-peaks.
 *
 * Writes (crash-safe, store.h):
 *   DIR/attractors.csv  point, <axes>, attractor, jobs, fraction, fraction_se, representative,
 *                       period, y_p_p2p_um, y_p_mean_um, delta_y_p2p_um, delta_y_mean_um,
 *                       regime [, branch (continuation = both: up, down)] [, lyap_1];
 *                       one row per attractor of a point (by id), then one of attractor
 *                       −1 for its unsettled jobs if any; fraction of the point's units
 *                       found, standard error √(f(1−f)/N)
 *   DIR/basins.npy      float64 rows job, point, start, attractor [, direction (+1 up,
 *                       −1 down)] by unit; attractor −1 unsettled, −2 not in the journal
 */
#ifndef GS_BASINMAP_H
#define GS_BASINMAP_H

#include <stddef.h>

#include "plan.h"
#include "status.h"

/* The summary channels read for each unit: their statistics, in this order. */
enum { BASINMAP_YP, BASINMAP_YG, BASINMAP_X, BASINMAP_DY, BASINMAP_CHANNELS };

/* What the journal holds of one unit. */
typedef struct {
    int have, ok;                   /* in the journal; finished well, with finite statistics */
    int period;                     /* ≥ 1, 0 aperiodic, −1 not determined */
    double min[BASINMAP_CHANNELS], max[BASINMAP_CHANNELS], mean[BASINMAP_CHANNELS],
        p2p[BASINMAP_CHANNELS];     /* μm */
    char regime[24];
    char lambda1[40];               /* the summary's lyap_1 field as written ("" without) */
    size_t n_pc;
    double *pc;                     /* n_pc Poincaré points of the compared coordinates, SI */
} basinmap_unit;

/* One attractor of one point: a row of attractors.csv. */
typedef struct {
    size_t point;
    int id;                         /* ≥ 0, or −1 for the point's unsettled units */
    size_t jobs, n;                 /* its units, the point's units found */
    size_t rep;                     /* representative unit */
    int dirs;                       /* bit 0: an up unit, bit 1: a down unit */
} basinmap_row;

typedef struct {
    const sweep_plan *s;
    basinmap_unit *units;           /* by unit */
    int *unit_id;                   /* by unit: attractor id, −1 unsettled, −2 not in the journal */
    basinmap_row *rows;             /* by point, then id (unsettled last) */
    size_t n_rows, cap;
    int n_attractors;               /* ids 0 … n_attractors − 1 */
    int have_lambda1;               /* the summary rows hold lyap_1 (lyapunov ≥ 1) */
    /* the ids seen so far with the features and size of their last representative */
    double *known_feat, *known_size;
    int *known_id;
    size_t n_known;
    /* the journal's torn tail, not read: its first byte, its length, the complete records in it */
    long dropped_at, dropped_bytes;
    size_t dropped_records;
} basinmap;

/* The map of the finished run in dir of spec s (DIR/spec.ini, plan_load): every unit of
 * DIR/journal.bin, grouped and matched.  Refused (GS_ERR_INPUT, naming what is missing): a
 * journal of another spec, a lone shard, a run with units missing from its journal — an
 * unfinished one, or one whose journal lost records past a damaged one (the message says
 * how many).  m must be freed with basinmap_free, also on failure. */
gs_status basinmap_build(basinmap *m, const char *dir, const sweep_plan *s, char *err, size_t errlen);

/* What m->dropped_* say, as a sentence ("the journal's last N bytes, from byte X, were
 * dropped: …"), for a journal with a torn tail (m->dropped_bytes > 0). */
void basinmap_dropped_text(const basinmap *m, char *buf, size_t n);

/* DIR/attractors.csv and DIR/basins.npy of m. */
gs_status basinmap_write(const basinmap *m, const char *dir, char *err, size_t errlen);

void basinmap_free(basinmap *m);

#endif
