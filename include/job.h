/* job.h — one operating point: configuration → model → integration → observation.
 * The single-job path shared by `gearsweep sim` and the sweep runner. */
#ifndef GS_JOB_H
#define GS_JOB_H

#include "integ.h"
#include "model.h"
#include "observe.h"
#include "params.h"

typedef struct {
    gs_status status;
    char message[512];
    gear_model model;
    obs_result obs;
    integ_stats stats;
    double s_final[MODEL_NSTATE];
    double t_final;
    observer observer;      /* owns the time history and Poincaré samples */
} job_output;

/* Run cfg from s0 (NULL: rest at q = 0, MODEL.md §6).  samples_per_period > 0 keeps a
 * time history of the window; poincare_period > 0 keeps stroboscopic samples.  The
 * status is returned and also kept in out->status with out->message. */
gs_status job_run(integ_workspace *ws, const gs_config *cfg, const double *s0,
                  int samples_per_period, double poincare_period, job_output *out);
void job_output_free(job_output *out);

#endif
