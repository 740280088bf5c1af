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

gs_status spectrum_compute(const double *data, size_t n, size_t stride, const int *cols, size_t n_series,
                           double dt, spectrum *sp, char *err, size_t errlen)
{
    sp->n_freq = n / 2 + 1;
    sp->n_series = n_series;
    sp->df = 1.0 / (n * dt);
    sp->amp = calloc(sp->n_freq * n_series, sizeof *sp->amp);
    double *in = fftw_malloc(n * sizeof *in);
    fftw_complex *out = fftw_malloc(sp->n_freq * sizeof *out);
    fftw_plan plan = (in && out) ? fftw_plan_dft_r2c_1d((int)n, in, out, FFTW_ESTIMATE) : NULL;
    if (!sp->amp || !plan) {
        if (plan) fftw_destroy_plan(plan);
        fftw_free(in);
        fftw_free(out);
        spectrum_free(sp);
        return gs_fail(err, errlen, GS_ERR_NOMEM, "spectrum of %zu samples: out of memory", n);
    }
    for (size_t k = 0; k < n_series; k++) {
        for (size_t i = 0; i < n; i++) in[i] = data[i * stride + (size_t)cols[k]];
        fftw_execute(plan);
        for (size_t j = 0; j < sp->n_freq; j++) {
            double a = cabs(out[j]) / (double)n;
            if (j > 0 && !(n % 2 == 0 && j == n / 2)) a *= 2.0;
            sp->amp[j * n_series + k] = a;
        }
    }
    fftw_destroy_plan(plan);
    fftw_free(in);
    fftw_free(out);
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
