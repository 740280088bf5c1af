/* spectrum.c — amplitude spectra through FFTW's real-to-complex transform. */
#include "spectrum.h"

#include <complex.h>
#include <math.h>
#include <stdlib.h>

#include <fftw3.h>

void spectrum_global_init(void)
{
    fftw_make_planner_thread_safe();
}

/* Making an FFTW plan costs far more than using it, even with FFTW_ESTIMATE, and the
 * jobs of a sweep with transient = auto all transform the same length: each thread keeps
 * its last plan, with the arrays it was made for, until a call with another length or
 * spectrum_thread_release. */
static _Thread_local struct {
    size_t n;
    fftw_plan plan;
    double *in;
    fftw_complex *out;
} last_plan;

void spectrum_thread_release(void)
{
    if (last_plan.plan) fftw_destroy_plan(last_plan.plan);
    fftw_free(last_plan.in);
    fftw_free(last_plan.out);
    last_plan.plan = NULL;
    last_plan.in = NULL;
    last_plan.out = NULL;
    last_plan.n = 0;
}

static int plan_for(size_t n)
{
    if (last_plan.plan && last_plan.n == n) return 0;
    spectrum_thread_release();
    last_plan.in = fftw_malloc(n * sizeof *last_plan.in);
    last_plan.out = fftw_malloc((n / 2 + 1) * sizeof *last_plan.out);
    if (last_plan.in && last_plan.out)
        last_plan.plan = fftw_plan_dft_r2c_1d((int)n, last_plan.in, last_plan.out, FFTW_ESTIMATE);
    if (!last_plan.plan) {
        spectrum_thread_release();
        return -1;
    }
    last_plan.n = n;
    return 0;
}

gs_status spectrum_compute(const double *data, size_t n, size_t stride, const int *cols, size_t n_series,
                           double dt, spectrum *sp, char *err, size_t errlen)
{
    sp->n_freq = n / 2 + 1;
    sp->n_series = n_series;
    sp->df = 1.0 / (n * dt);
    sp->amp = calloc(sp->n_freq * n_series, sizeof *sp->amp);
    if (!sp->amp || plan_for(n) != 0) {
        spectrum_free(sp);
        return gs_fail(err, errlen, GS_ERR_NOMEM, "spectrum of %zu samples: out of memory", n);
    }
    double *in = last_plan.in;
    const fftw_complex *out = last_plan.out;
    for (size_t k = 0; k < n_series; k++) {
        for (size_t i = 0; i < n; i++) in[i] = data[i * stride + (size_t)cols[k]];
        fftw_execute(last_plan.plan);
        for (size_t j = 0; j < sp->n_freq; j++) {
            double a = cabs(out[j]) / (double)n;
            if (j > 0 && !(n % 2 == 0 && j == n / 2)) a *= 2.0;
            sp->amp[j * n_series + k] = a;
        }
    }
    return GS_OK;
}

void spectrum_free(spectrum *sp)
{
    free(sp->amp);
    sp->amp = NULL;
}

size_t spectrum_dominant(const spectrum *sp, size_t k)
{
    size_t best = 0;
    double a_best = 0.0;
    for (size_t j = 1; j < sp->n_freq; j++)
        if (sp->amp[j * sp->n_series + k] > a_best) {
            a_best = sp->amp[j * sp->n_series + k];
            best = j;
        }
    return best;
}

gs_status spectrum_table(const double *data, size_t n, size_t stride, const int *cols, size_t n_series, double dt,
                         double f_ref, double scale, double **table, size_t *rows, double *dominant_order, char *err,
                         size_t errlen)
{
    *table = NULL;
    *rows = 0;
    spectrum sp;
    gs_status st = spectrum_compute(data, n, stride, cols, n_series, dt, &sp, err, errlen);
    if (st != GS_OK) return st;
    const size_t w = 2 + n_series;
    double *t = malloc(sp.n_freq * w * sizeof *t);
    if (!t) {
        spectrum_free(&sp);
        return gs_fail(err, errlen, GS_ERR_NOMEM, "spectrum table: out of memory");
    }
    for (size_t j = 0; j < sp.n_freq; j++) {
        t[j * w + 0] = j * sp.df;
        t[j * w + 1] = j * sp.df / f_ref;
        for (size_t k = 0; k < n_series; k++) t[j * w + 2 + k] = sp.amp[j * n_series + k] * scale;
    }
    *dominant_order = spectrum_dominant(&sp, 0) * sp.df / f_ref;
    *table = t;
    *rows = sp.n_freq;
    spectrum_free(&sp);
    return GS_OK;
}
