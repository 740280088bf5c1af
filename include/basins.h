/* basins.h — starting states as a sweep dimension: the [basins] section of a spec.
 *
 * Every sweep point (one combination of the [sweep] axes) is run from n_starts starting
 * states instead of from rest (MODEL.md §6), so that the jobs of one point show which
 * attractors coexist there and how large their basins are (attractors.h groups them).
 * The coordinates not varied start at rest (q = 0, q̇ = 0).
 *
 *   [basins]
 *   y_p = -30, 30          a varied coordinate and its box lo, hi (lo < hi):
 *   v_x = -0.5, 0.5        displacements y_p z_p y_g z_g x in μm, velocities
 *                          v_y_p v_z_p v_y_g v_z_g v_x in m/s (MODEL.md §1)
 *   grid = 40, 40          a grid: one count per varied coordinate (one or two of them),
 *                          the ends of the box included; the first coordinate varies slowest
 *   random = 200           or N random states per sweep point, uniform in the box
 *   seed = 1               of the random states (a whole number, default 1)
 *
 * A random state depends only on (seed, sweep point, start index, coordinate), through a
 * counter-based generator (SplitMix64 of those four): no sequence is shared between jobs,
 * so any thread count, a resume and shards draw the same states.
 *
 * Pure: no I/O, no solver.  Messages read "KEY: what is wrong" (basins_key) or
 * "FILE:LINE: KEY: what is wrong" (basins_finish).
 */
#ifndef GS_BASINS_H
#define GS_BASINS_H

#include <stddef.h>
#include <stdint.h>

#include "status.h"

enum { BASINS_STATE = 10, BASINS_GRID_MAX_COORDS = 2 };
typedef enum { BASINS_NONE = 0, BASINS_GRID = 1, BASINS_RANDOM = 2 } basins_kind;

typedef struct {
    int kind;                       /* basins_kind; NONE: no [basins] section */
    int n_coords;                   /* varied coordinates, in the order written */
    int coord[BASINS_STATE];        /* their state indices (model.h's layout) */
    double lo[BASINS_STATE], hi[BASINS_STATE];   /* the box, user units */
    int coord_line[BASINS_STATE];
    size_t grid_n[BASINS_GRID_MAX_COORDS];
    int n_grid;                     /* counts given in grid = */
    int grid_line;
    size_t n_random;
    int random_line;
    uint64_t seed;
    int seed_line;
    int first_line;                 /* the section's first key */
    size_t n_starts;                /* per sweep point: 1 without [basins] */
} basins_spec;

/* No [basins]: one start per point, from rest. */
void basins_init(basins_spec *b);

/* One KEY = VALUE line of [basins]. */
gs_status basins_key(basins_spec *b, const char *key, const char *value, int line, char *err, size_t errlen);

/* After the whole section: its keys agree (coordinates with a grid or a random count, not
 * both) and n_starts is set; max_starts bounds it. */
gs_status basins_finish(basins_spec *b, const char *path, size_t max_starts, char *err, size_t errlen);

/* The name of state coordinate i (0 … 9): "y_p" … "x", "v_y_p" … "v_x"; its unit "um" or
 * "m_s" (as in column names). */
const char *basins_coord_name(int i);
const char *basins_coord_unit(int i);

/* The varied coordinates' values of start `start` at sweep point `point`, in user units
 * (b->n_coords values). */
void basins_start_values(const basins_spec *b, size_t point, size_t start, double *v);

/* The whole starting state in SI (the other coordinates 0). */
void basins_start_state(const basins_spec *b, size_t point, size_t start, double s0[BASINS_STATE]);

#endif
