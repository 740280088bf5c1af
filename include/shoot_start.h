/* shoot_start.h — starting guesses for shooting (shoot.h): a state at excitation phase 0
 * (t = 0 mod T_c, MODEL.md §6) near a periodic orbit.
 *
 *   transient   rest, then the [run] protocol of `sim` (job.h), then on to the next whole
 *               common period: the orbit an integration from rest settles to;
 *   recurrence  a transient, then `periods` common periods of the trajectory, and the
 *               stroboscopic point closest to its own image p periods later (a close
 *               return): the start for unstable orbits inside a chaotic range, whose
 *               trajectory passes near them;
 *   hbm         the harmonic-balance solution of the [hbm] keys (hbm.h) at t = 0: base =
 *               shaft when τ ≠ 0, mesh otherwise, subharmonic p on the mesh base.
 * Pure computation: no files (the command reads run directories and attractors.csv).
 */
#ifndef GS_SHOOT_START_H
#define GS_SHOOT_START_H

#include <stddef.h>

#include "params.h"
#include "status.h"

/* From s0 (NULL: rest) the [run] protocol of cfg, then to the next whole common period;
 * s receives the state there (phase 0). */
gs_status shoot_start_transient(const gs_config *cfg, const double *s0, double *s, char *err, size_t errlen);

/* From (t0, s) on to the next whole common period at or after t0 (s in and out): a state
 * a job ended with, at whatever time, brought to phase 0. */
gs_status shoot_start_advance(const gs_config *cfg, double t0, double *s, char *err, size_t errlen);

/* The closest return to itself after p common periods among `periods` stroboscopic points
 * after a transient from rest; *distance (may be NULL): max |P_{k+p} − P_k| / scale over
 * the radial and torsional states (the axial pair may float). */
gs_status shoot_start_recurrence(const gs_config *cfg, int p, int periods, double *s, double *distance, char *err,
                                 size_t errlen);

/* The harmonic-balance solution's state at t = 0. */
gs_status shoot_start_hbm(const gs_config *cfg, int p, double *s, char *err, size_t errlen);

/* The start of cfg->shoot.start (transient, recurrence or hbm) for period p at cfg's
 * [model] values; label (n bytes) says which. */
gs_status shoot_start_config(const gs_config *cfg, int p, double *s, char *label, size_t n, char *err, size_t errlen);

#endif
