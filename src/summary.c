/* summary.c — the summary row of a job (summary.h). */
#include "summary.h"

#include <math.h>
#include <stdlib.h>

#include "observe.h"

static const char *const stat_names[5] = {"mean", "min", "max", "p2p", "rms"};

void summary_header(FILE *fp, summary_kind kind, int lyap_k)
{
    fputs("status", fp);
    for (int c = 0; c < OBS_DISPLACEMENTS; c++)
        for (int k = 0; k < 5; k++) fprintf(fp, ",%s_%s_um", observe_channel_names[c], stat_names[k]);
    fputs(",force_ratio,regime,steps,rhs_evals", fp);
    if (kind != SUMMARY_SWEEP) return;
    fputs(",period,f_dom_order,transient_s", fp);
    if (lyap_k > 0) {
        for (int j = 1; j <= lyap_k; j++) fprintf(fp, ",lyap_%d", j);
        fputs(",lyap_1_err,dynamics", fp);
    }
    fputs(",message", fp);
}

/* ",v" for a finite value with have, else "," (an empty field). */
static void optional_value(FILE *fp, int have, double v)
{
    if (have && isfinite(v))
        fprintf(fp, ",%.10g", v);
    else
        fputs(",", fp);
}

/* The displacement statistics (μm), force ratio, regime and solver counts. */
static void observable_values(FILE *fp, const obs_result *r, const integ_stats *s, int have_result)
{
    for (int c = 0; c < OBS_DISPLACEMENTS; c++) {
        const obs_stat *st = &r->stat[c];
        const double v[5] = {st->mean, st->min, st->max, st->p2p, st->rms};
        for (int k = 0; k < 5; k++)
            if (have_result && isfinite(v[k]))
                fprintf(fp, ",%.10g", v[k] * 1e6);
            else
                fputs(",", fp);
    }
    optional_value(fp, have_result, r->force_ratio);
    fprintf(fp, ",%s,%ld,%ld", have_result ? observe_regime_name(r->regime) : "", s->steps, s->rhs_evals);
}

static void csv_quoted(FILE *fp, const char *s)
{
    fputc('"', fp);
    for (; *s; s++) {
        if (*s == '"') fputc('"', fp);
        fputc(*s == '\n' || *s == '\r' ? ' ' : *s, fp);
    }
    fputc('"', fp);
}

/* period (or "aperiodic"), f_dom_order, transient_s, the exponents and the dynamics
 * verdict (lyap_k > 0), and the message: why a job failed, or the notice of one that is ok
 * (job.h). */
static void sweep_values(FILE *fp, const job_output *out, int ok, int lyap_k)
{
    if (ok && out->period > 0)
        fprintf(fp, ",%d", out->period);
    else if (ok && out->period == 0)
        fputs(",aperiodic", fp);
    else
        fputs(",", fp);
    optional_value(fp, ok, out->f_dom_order);
    optional_value(fp, 1, out->transient_s);
    if (lyap_k > 0) {
        const int have = ok && out->have_lyap;
        for (int j = 0; j < lyap_k; j++) optional_value(fp, have && j < out->lyap.k, out->lyap.lambda[j]);
        optional_value(fp, have, out->lyap.error[0]);
        fprintf(fp, ",%s", ok ? dynamics_name(out->dynamics) : "");
    }
    fputc(',', fp);
    if (!ok)
        csv_quoted(fp, out->message[0] ? out->message : gs_status_text(out->status));
    else if (out->message[0])
        csv_quoted(fp, out->message);
}

char *summary_row(const job_output *out, summary_kind kind, int lyap_k, size_t *len)
{
    char *row = NULL;
    FILE *m = open_memstream(&row, len);
    if (!m) return NULL;
    const int ok = out->status == GS_OK;
    fputs(gs_status_name(out->status), m);
    observable_values(m, &out->obs, &out->stats, ok);
    if (kind == SUMMARY_SWEEP) sweep_values(m, out, ok, lyap_k);
    if (fclose(m) != 0) {
        free(row);
        return NULL;
    }
    return row;
}
