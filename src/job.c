/* job.c — one integration with its observer. */
#include "job.h"

#include <math.h>
#include <string.h>

gs_status job_run(integ_workspace *ws, const gs_config *cfg, const double *s0,
                  const job_options *opt, job_output *out)
{
    memset(out, 0, sizeof *out);
    out->period = -1;
    out->f_dom_order = NAN;
    gs_status st = model_init(&out->model, &cfg->model, out->message, sizeof out->message);
    if (st != GS_OK) return out->status = st;
    double t_from, t_to;
    run_window(&cfg->run, &out->model.d, &t_from, &t_to);
    out->transient_s = t_from;
    st = observe_init(&out->observer, &out->model, t_from, t_to, opt->samples_per_period, opt->poincare_period,
                      out->message, sizeof out->message);
    if (st != GS_OK) return out->status = st;
    const double rest[MODEL_NSTATE] = {0};
    st = integ_run(ws, &out->model, &cfg->run, 0.0, s0 ? s0 : rest, t_to, observe_segment, &out->observer,
                   out->s_final, &out->t_final, &out->stats, out->message, sizeof out->message);
    observe_result(&out->observer, &out->obs);
    return out->status = st;
}

void job_output_free(job_output *out)
{
    observe_free(&out->observer);
}
