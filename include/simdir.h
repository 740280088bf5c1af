/* simdir.h — the files of a `gearsweep sim` directory (src/simdir.c), as sweepdir.h holds a
 * sweep's: DIR/summary.csv (one row: job 0 with sim's columns, or for `sim --job` the
 * sweep's key and summary columns — a row of its summary.csv), DIR/timeseries.npy (the
 * window's samples, observe.h's columns) and optionally timeseries.csv, and
 * DIR/spectrum.csv (amplitude spectra of y_p z_p y_g z_g x δ_y in μm against the frequency
 * and its order of the mesh frequency; none for fewer than 2 samples).  manifest.json is
 * manifest.h's.
 */
#ifndef GS_SIMDIR_H
#define GS_SIMDIR_H

#include <stddef.h>

#include "job.h"
#include "plan.h"
#include "status.h"

/* The files of job in dir; plan and unit: the sweep and unit of `sim --job` (plan NULL:
 * none); csv: also timeseries.csv.  *dominant_order: the mesh order of y_p's dominant line
 * in spectrum.csv (NaN without it). */
gs_status simdir_write(const char *dir, const job_output *job, const sweep_plan *plan, size_t unit, int csv,
                       double *dominant_order, char *err, size_t errlen);

#endif
