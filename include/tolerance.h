/* tolerance.h — the integrator's absolute tolerance of each state, scaled from the problem
 * (sweeps/README.md, "Integration").
 *
 * A tolerance means what it says when the error weights are relative to each coordinate's
 * own size: w_i = 1 / (rtol |y_i| + atol_i) with atol_i = rtol · scale_i, where scale_i is
 * the size of the response of coordinate i in the linearised problem (clearances closed,
 * mean stiffness: MODEL.md §9) — its static deflection plus the amplitudes of its
 * mesh-frequency and shaft-frequency responses.  The axial coordinates (MODEL.md §5:
 * driven through tan β and the small cone-angle force) move one to two orders of
 * magnitude less than the transverse ones, so one absolute tolerance for all of them
 * cannot serve both.
 * A user's atol_um > 0 overrides the scaling: atol for every displacement, atol·ω_m for
 * every velocity.  Pure functions of the model; no SUNDIALS.
 */
#ifndef GS_TOLERANCE_H
#define GS_TOLERANCE_H

#include "model.h"

/* The size of each state in the linearised problem: displacements (m) in scale[0..4],
 * velocities (m/s) in scale[5..9]; every entry > 0. */
void tolerance_scales(const gear_model *m, double scale[MODEL_NSTATE]);

/* The absolute tolerance of each state for run options r: rtol · scale_i, or the user's
 * atol_um (velocities atol·ω_m) when r->atol > 0.  Every entry > 0. */
void tolerance_absolute(const gear_model *m, const run_options *r, double atol[MODEL_NSTATE]);

#endif
