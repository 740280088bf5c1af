/* job.h — one operating point: configuration → model → integration → observation.
 * The single-job path shared by `gearsweep sim` and the sweep runner. */
#ifndef GS_JOB_H
#define GS_JOB_H

#include "dynamics.h"
#include "integ.h"
#include "lyapunov.h"
#include "model.h"
#include "observe.h"
#include "params.h"

/* What a job keeps besides its statistics. */
typedef struct {
    int samples_per_period;     /* > 0: keep a time history of the window (observer.samples) */
    double poincare_period;     /* > 0: keep stroboscopic samples of the window (observer.poincare) */
} job_options;

/* How the transient ended (transient = auto). */
typedef enum {
    JOB_END_FIXED,          /* transient = fixed: the window given */
    JOB_END_SETTLED,        /* the settle detector found the period */
    JOB_END_VERDICT,        /* the aperiodic verdict (settle.h) */
    JOB_END_LYAPUNOV,       /* the λ₁ test of a long transient: positive beyond its uncertainty */
    JOB_END_CAP             /* neither before t_end */
} job_transient_end;

typedef struct {
    gs_status status;
    char message[512];      /* why the job failed; on a job that is ok, empty or a notice (the
                             * dynamics verdict's reason, dynamics_explain) */
    gear_model model;
    obs_result obs;
    integ_stats stats;
    double s_final[MODEL_NSTATE];
    double t_final;
    observer observer;      /* owns the time history and Poincaré samples */
    /* the sweep's observables of the window (job.c, step 3) */
    int period;             /* distinct Poincaré points, 1–32; 0 = aperiodic; −1 = not determined */
    int creeping;           /* > 0: the window repeats with this period but has not converged
                             * (settle_window_period): period is −1 */
    double f_dom_order;     /* dominant spectral line of y_p in mesh orders (NaN if not computed) */
    double transient_s;     /* time integrated before the window */
    job_transient_end transient_end;
    /* lyapunov = k > 0 (job.c, step 4) */
    int have_lyap;
    lyap_result lyap;       /* the k largest exponents (1/s) and their uncertainties: from the
                             * job's end, or (JOB_END_LYAPUNOV) those of the λ₁ test */
    int lyap_tested;        /* the λ₁ test of a long transient ran (job.c, step 2e) */
    dynamics_kind dynamics; /* the verdict (dynamics.h); undetermined without exponents */
} job_output;

/* Run cfg from s0 (NULL: rest at q = 0, MODEL.md §6).  The status is returned and also
 * kept in out->status with out->message; out must be freed with job_output_free even
 * on failure. */
gs_status job_run(integ_workspace *ws, const gs_config *cfg, const double *s0,
                  const job_options *opt, job_output *out);
void job_output_free(job_output *out);

/* A thread that ran jobs calls this before it ends: it frees what the thread keeps from
 * job to job (the spectrum's FFT plan, spectrum.h). */
void job_thread_release(void);

#endif
