/* spectrum.h — one-sided amplitude spectra of uniformly sampled observables (FFTW). */
#ifndef GS_SPECTRUM_H
#define GS_SPECTRUM_H

#include <stddef.h>

#include "status.h"

/* FFTW's planner is not thread-safe: call once, before any thread starts. */
void spectrum_global_init(void);

typedef struct {
    size_t n_freq;      /* N/2 + 1 lines */
    double df;          /* line spacing, Hz */
    double *amp;        /* n_freq × n_series amplitudes (same unit as the input), line-major */
    size_t n_series;
} spectrum;

/* data: n samples of n_series series, row-major with a stride of `stride` doubles per
 * sample, series k at column cols[k]; dt the sampling interval.  Amplitude of line j:
 * |X_0|/N for the mean, 2|X_j|/N above it (|X_j|/N at the Nyquist line). No window:
 * a recording window of whole periods then has no leakage. */
gs_status spectrum_compute(const double *data, size_t n, size_t stride, const int *cols, size_t n_series,
                           double dt, spectrum *sp, char *err, size_t errlen);
void spectrum_free(spectrum *sp);

/* Each thread keeps the FFTW plan of its last spectrum_compute for the next call of the
 * same length; a thread that computed spectra releases it with this before it ends. */
void spectrum_thread_release(void);

/* The line (≥ 1) of largest amplitude of series k; 0 if there is none. */
size_t spectrum_dominant(const spectrum *sp, size_t k);

/* The spectra of n_series columns as a table of n_freq rows × (2 + n_series): the line's
 * frequency (Hz), its order f / f_ref, then each series' amplitude times `scale`; malloc'd
 * into *table (freed by the caller) with its row count in *rows.  *dominant_order is the
 * order of series 0's dominant line (spectrum_dominant; 0 when there is none). */
gs_status spectrum_table(const double *data, size_t n, size_t stride, const int *cols, size_t n_series, double dt,
                         double f_ref, double scale, double **table, size_t *rows, double *dominant_order, char *err,
                         size_t errlen);

#endif
