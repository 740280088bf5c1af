/* frf.c — the frequency-response table of a continuation and its files (include/frf.h). */
#include "frf.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "store.h"

static const char *const obs_names[HBM_OBS] = {"y_p", "z_p", "y_g", "z_g", "x", "delta_y"};

/* Room for one more row (doubling); −1 when out of memory. */
static int frf_reserve(frf_table *f)
{
    if (f->rows < f->cap) return 0;
    size_t cap = f->cap ? 2 * f->cap : 64;
    double *c = realloc(f->coeffs, cap * (2 + f->n) * sizeof *c);
    if (!c) return -1;
    f->coeffs = c;
    double *t = realloc(f->table, cap * f->cols * sizeof *t);
    if (!t) return -1;
    f->table = t;
    char(*b)[8] = realloc(f->bif, cap * sizeof *b);
    if (!b) return -1;
    f->bif = b;
    double *ba = realloc(f->bif_at, cap * sizeof *ba);
    if (!ba) return -1;
    f->bif_at = ba;
    f->cap = cap;
    return 0;
}

void frf_init(frf_table *f, const hbm_problem *hp)
{
    memset(f, 0, sizeof *f);
    f->n = hbm_size(hp);
    f->n_harm = hbm_harmonics(hp) < HBM_MAX_REPORT_HARMONICS ? hbm_harmonics(hp) : HBM_MAX_REPORT_HARMONICS;
    f->cols = 2 + 2 * HBM_OBS + (size_t)f->n_harm + 4;
}

void frf_free(frf_table *f)
{
    free(f->coeffs);
    free(f->table);
    free(f->bif);
    free(f->bif_at);
    memset(f, 0, sizeof *f);
}

double frf_param(const frf_table *f, size_t r) { return f->coeffs[r * (2 + f->n)]; }
double frf_max_multiplier(const frf_table *f, size_t r) { return f->table[r * f->cols + f->cols - 3]; }

int frf_add_point(void *ctx, const hbm_problem *hp, double lambda, const double *X, const hbm_solve_info *info)
{
    frf_table *f = ctx;
    if (frf_reserve(f) != 0) return -1;
    const double omega_m = hbm_model(hp)->d.omega_m;
    double *c = f->coeffs + f->rows * (2 + f->n);
    c[0] = lambda;
    c[1] = omega_m;
    memcpy(c + 2, X, f->n * sizeof *X);
    hbm_observables o;
    hbm_observe(hp, X, &o);
    double *r = f->table + f->rows * f->cols;
    size_t k = 0;
    r[k++] = lambda;
    r[k++] = omega_m;
    for (int i = 0; i < HBM_OBS; i++) {
        r[k++] = o.p2p[i] * 1e6;
        r[k++] = o.mean[i] * 1e6;
    }
    for (int h = 0; h < f->n_harm; h++) r[k++] = o.delta_y_amp[h] * 1e6;
    /* stability from the Floquet multipliers (hbm_continue's); the label compares with the
     * previous point */
    const double *mr = info->mu_re, *mi = info->mu_im, mmax = info->max_multiplier;
    r[k++] = mmax < 1.0;
    r[k++] = mmax;
    snprintf(f->bif[f->rows], sizeof f->bif[f->rows], "%s", f->rows ? hbm_classify(f->mr, f->mi, mr, mi) : "");
    memcpy(f->mr, mr, sizeof f->mr);
    memcpy(f->mi, mi, sizeof f->mi);
    f->bif_at[f->rows] = NAN;
    r[k++] = (double)info->iters;
    r[k++] = info->residual;
    f->rows++;
    return 0;
}

void frf_locate(hbm_problem *hp, frf_table *f)
{
    const size_t w = 2 + f->n;
    for (size_t r = 1; r < f->rows; r++) {
        if (!f->bif[r][0]) continue;
        const double *ca = f->coeffs + (r - 1) * w, *cb = f->coeffs + r * w;
        if (!strcmp(f->bif[r], "fold")) {
            const double dir = r >= 2 ? ca[0] - f->coeffs[(r - 2) * w] : cb[0] - ca[0];
            double best = ca[0];
            for (size_t q = r; q <= r + 1 && q < f->rows; q++) {
                const double l = f->coeffs[q * w];
                if ((dir > 0 && l > best) || (dir < 0 && l < best)) best = l;
            }
            f->bif_at[r] = best;
            continue;
        }
        if (ca[0] == cb[0]) continue;
        double at;
        char err[256];
        if (hbm_locate(hp, ca + 2, ca[0], cb + 2, cb[0], 12, &at, err, sizeof err) == GS_OK) f->bif_at[r] = at;
    }
}

gs_status frf_write(const char *dir, const char *param, const frf_table *f, char *err, size_t errlen)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/frf.csv", dir);
    store_file sf;
    gs_status st = store_open(&sf, path, err, errlen);
    if (st != GS_OK) return st;
    fprintf(sf.fp, "%s,omega_m", param);
    for (int i = 0; i < HBM_OBS; i++) fprintf(sf.fp, ",%s_p2p_um,%s_mean_um", obs_names[i], obs_names[i]);
    for (int h = 1; h <= f->n_harm; h++) fprintf(sf.fp, ",delta_y_h%d_um", h);
    fputs(",stable,max_multiplier,bifurcation,bifurcation_at,newton_iters,residual\n", sf.fp);
    for (size_t r = 0; r < f->rows; r++) {
        const double *v = f->table + r * f->cols;
        for (size_t k = 0; k < f->cols; k++) {
            /* the label sits between max_multiplier and newton_iters */
            if (k == f->cols - 2) {
                fprintf(sf.fp, ",%s,", f->bif[r]);
                if (isfinite(f->bif_at[r])) fprintf(sf.fp, "%.17g", f->bif_at[r]);
            }
            if (k == f->cols - 4)
                fprintf(sf.fp, ",%d", (int)v[k]);
            else
                fprintf(sf.fp, k ? ",%.17g" : "%.17g", v[k]);
        }
        fputc('\n', sf.fp);
    }
    if ((st = store_commit(&sf, err, errlen)) != GS_OK) return st;
    snprintf(path, sizeof path, "%s/coeffs.npy", dir);
    return store_npy_write(path, f->coeffs, f->rows, 2 + f->n, err, errlen);
}

gs_status frf_write_orbit(const char *dir, const hbm_problem *hp, const frf_table *f, char *err, size_t errlen)
{
    const size_t rows = 64 * (size_t)llround(hbm_model(hp)->d.omega_m / hbm_base_omega(hp));
    double *o = malloc(rows * HBM_ORBIT_COLS * sizeof *o);
    if (!o) return gs_fail(err, errlen, GS_ERR_NOMEM, "orbit: out of memory");
    hbm_orbit(hp, f->coeffs + 2, rows, o);
    char path[4096];
    snprintf(path, sizeof path, "%s/orbit.npy", dir);
    gs_status st = store_npy_write(path, o, rows, HBM_ORBIT_COLS, err, errlen);
    free(o);
    return st;
}

