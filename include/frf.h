/* frf.h — the frequency-response table of a harmonic-balance continuation (src/frf.c): one
 * row per point hbm_continue hands on, its stability, the bifurcations between
 * neighbouring points and where they lie, and the files `gearsweep hbm` writes of it.
 *
 * Rows (frf.csv's columns): parameter, ω_m, then p2p and mean of y_p z_p y_g z_g x δ_y in μm
 * (MODEL.md §8 over one period of the HB solution), |δ_y| at harmonics 1 … min(H, 4) in
 * μm, stable (max |μ| < 1), max |μ|, the bifurcation label between the previous point and
 * this one (hbm_classify: "", fold, pd, ns) and where it lies (bifurcation_at), Newton's
 * iterations and final residual.  coeffs.npy: per row the parameter, ω_m and the 5 (2H+1)
 * Fourier coefficients in metres (hbm.h's layout).
 *
 * bifurcation_at: a fold is the turning point of the parameter — the extreme, in the
 * direction the curve travelled into the labelled stretch, of the parameter at that
 * stretch's ends and the next point; pd and ns are located by bisection between the two
 * points whose stability differs (hbm_locate, 12 halvings).  A failed bisection leaves it
 * NaN (an empty field).
 */
#ifndef GS_FRF_H
#define GS_FRF_H

#include <stddef.h>

#include "hbm.h"
#include "status.h"

typedef struct {
    size_t n;               /* coefficients per point */
    int n_harm;             /* δ_y harmonic columns */
    size_t rows, cap;
    double *coeffs;         /* rows × (2 + n): coeffs.npy */
    double *table;          /* rows × cols: frf.csv's numeric columns, without the label pair */
    size_t cols;
    char (*bif)[8];         /* rows: bifurcation label between the previous point and this one */
    double *bif_at;         /* rows: where (parameter); NaN if not located */
    double mr[MODEL_NSTATE], mi[MODEL_NSTATE]; /* multipliers of the previous point */
} frf_table;

/* An empty table for the points of hp. */
void frf_init(frf_table *f, const hbm_problem *hp);
void frf_free(frf_table *f);

/* hbm_continue's callback (ctx: the frf_table): one row per point, labelled against the
 * previous one; −1 when out of memory (the continuation then stops). */
int frf_add_point(void *ctx, const hbm_problem *hp, double lambda, const double *X, const hbm_solve_info *info);

/* bifurcation_at of every labelled row (above). */
void frf_locate(hbm_problem *hp, frf_table *f);

/* Row r's parameter and largest Floquet multiplier. */
double frf_param(const frf_table *f, size_t r);
double frf_max_multiplier(const frf_table *f, size_t r);

/* DIR/frf.csv (header: param, the name of the continued key) and DIR/coeffs.npy. */
gs_status frf_write(const char *dir, const char *param, const frf_table *f, char *err, size_t errlen);

/* DIR/orbit.npy of the first row: one base period, 64 samples per mesh period
 * (hbm_orbit's columns) — what a single point gets. */
gs_status frf_write_orbit(const char *dir, const hbm_problem *hp, const frf_table *f, char *err, size_t errlen);

#endif
