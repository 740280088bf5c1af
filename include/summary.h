/* summary.h — the summary row of a job: the one owner of summary.csv's columns after the key
 * columns (job, axes, direction), for `sim` and for the sweep's journal records (journal.h).
 *
 * Columns, in order:
 *   status, <obs>_<stat>_um for obs in y_p z_p y_g z_g x delta_y and stat in mean min max
 *   p2p rms (MODEL.md §8, in μm), force_ratio, regime, steps, rhs_evals
 *   and for a sweep also: period, f_dom_order, transient_s, then with lyapunov = k > 0
 *   lyap_1 … lyap_k (1/s), lyap_1_err and dynamics (dynamics.h), then message
 * A value that is not defined for the job (a failed job's statistics, an undetected period)
 * is an empty field; the message (a failed job's reason, or an ok job's notice: job.h) is
 * quoted, with line breaks turned to spaces.
 */
#ifndef GS_SUMMARY_H
#define GS_SUMMARY_H

#include <stddef.h>
#include <stdio.h>

#include "job.h"

typedef enum {
    SUMMARY_SIM,    /* status and the observables */
    SUMMARY_SWEEP   /* the same, then period, f_dom_order, transient_s, message */
} summary_kind;

/* The header of the columns above for lyap_k exponents (the sweep's lyapunov: one for
 * all its jobs), without a leading comma or a line end. */
void summary_header(FILE *fp, summary_kind kind, int lyap_k);

/* The values of out in those columns (lyap_k as in the header), without a leading comma or a line end; a malloc'd
 * string of *len bytes (terminated), or NULL when out of memory. */
char *summary_row(const job_output *out, summary_kind kind, int lyap_k, size_t *len);

#endif
