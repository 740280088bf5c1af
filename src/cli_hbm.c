/* cli_hbm.c — `gearsweep hbm`: harmonic-balance frequency response (hbm.h).
 *
 * Kept apart from cli.c so the sweep commands and this one can grow independently; it is
 * part of the CLI layer (it prints).  Reads [model], [run] and [hbm] from SPEC and --set,
 * continues the periodic solution in hbm.param over [from, to] (one point without a
 * range) and writes DIR/frf.csv (one row per point) and DIR/coeffs.npy (parameter, ω_m,
 * then the 5 (2H+1) Fourier coefficients in metres, hbm.h's layout).
 */
#include "cli_hbm.h"

#include <malloc.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "cli_options.h"
#include "hbm.h"
#include "manifest.h"
#include "params.h"
#include "spec.h"
#include "status.h"
#include "store.h"

static const char *const obs_names[HBM_OBS] = {"y_p", "z_p", "y_g", "z_g", "x", "delta_y"};

typedef struct {
    size_t n;               /* coefficients per point */
    int n_harm;             /* δ_y harmonic columns */
    size_t rows, cap;
    double *coeffs;         /* rows × (2 + n) */
    double *table;          /* rows × cols of frf.csv */
    size_t cols;
    char (*bif)[8];         /* rows: bifurcation label between the previous point and this one */
    double *bif_at;         /* rows: where (parameter); NaN if not located */
    double mr[10], mi[10];  /* multipliers of the previous point */
} frf_rows;

/* Room for one more row (doubling); −1 when out of memory. */
static int frf_reserve(frf_rows *f)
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

/* hbm_continue's callback: one row of coeffs.npy and of frf.csv per point. */
static int on_point(void *ctx, const hbm_problem *hp, double lambda, const double *X, const hbm_solve_info *info)
{
    frf_rows *f = ctx;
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

/* bifurcation_at: a fold is the turning point of the parameter — the extreme, in the
 * direction the curve travelled into the labelled stretch, of the parameter at that
 * stretch's ends and the next point; pd and ns are located by bisection between the two
 * points whose stability differs (hbm_locate, 12 halvings).  A failed bisection leaves
 * the column empty. */
static void locate_bifurcations(hbm_problem *hp, frf_rows *f)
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

static gs_status write_frf(const char *dir, const char *param, const frf_rows *f, char *err, size_t errlen)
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

/* A single point also gets its orbit: one base period, 64 samples per mesh period. */
static gs_status write_orbit(const char *dir, const hbm_problem *hp, const frf_rows *f, char *err, size_t errlen)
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

/* The command line of `gearsweep hbm [SPEC] [--set KEY=VALUE]… -o DIR [--force]`. */
typedef struct {
    const char *spec, *out_dir;
    cli_list sets;
    int force;
} hbm_args;

/* Returns 0, or the exit code 2 after a message on stderr. */
static int parse_args(int argc, char **argv, hbm_args *a)
{
    memset(a, 0, sizeof *a);
    const cli_option options[] = {
        {.name = "--set", .kind = CLI_LIST, .to = &a->sets, .needs = "KEY=VALUE"},
        {.name = "-o", .alias = "--output", .kind = CLI_TEXT, .to = &a->out_dir, .value = "DIR",
         .needs = "a directory", .required = 1},
        {.name = "--force", .kind = CLI_FLAG, .to = &a->force},
    };
    cli_list spec = {.n = 0};
    const cli_command c = {.synopsis = cli_synopsis("hbm"), .options = options,
                           .n_options = sizeof options / sizeof *options, .operand = "SPEC file",
                           .min_operands = 0, .max_operands = 1, .operands = &spec};
    char err[1024];
    if (cli_options_parse(&c, argc, argv, 2, err, sizeof err) != GS_OK) {
        fprintf(stderr, "gearsweep hbm: %s\n", err);
        return 2;
    }
    a->spec = spec.n ? spec.item[0] : NULL;
    return 0;
}

/* The configuration from SPEC (read once: its bytes go into the manifest, *text) and
 * --set, checked; the problem made from it; the output directory prepared.  A message
 * naming the spec's file and line goes to err. */
static gs_status prepare(const hbm_args *a, gs_config *cfg, spec_origin *origin, char **text, size_t *len,
                         hbm_problem **hp, char *err, size_t errlen)
{
    char msg[1024];
    memset(origin, 0, sizeof *origin);
    config_defaults(cfg);
    gs_status st = GS_OK;
    if (a->spec && (st = spec_read_file(a->spec, text, len, err, errlen)) == GS_OK)
        st = spec_parse(a->spec, *text, *len, cfg, origin, NULL, NULL, err, errlen);
    for (int i = 0; st == GS_OK && i < a->sets.n; i++)
        st = spec_apply_set(cfg, origin, a->sets.item[i], err, errlen);
    if (st == GS_OK && (st = config_validate(cfg, msg, sizeof msg)) != GS_OK) spec_locate(origin, msg, err, errlen);
    if (st == GS_OK && (st = hbm_create(hp, cfg, msg, sizeof msg)) != GS_OK) spec_locate(origin, msg, err, errlen);
    if (st == GS_OK) st = manifest_prepare_dir(a->out_dir, "hbm", a->force, err, errlen);
    return st;
}

/* DIR/manifest.json: every key as run, the ones the spec or --set gave, the command line. */
static gs_status write_manifest(int argc, char **argv, const hbm_args *a, const gs_config *cfg,
                                const spec_origin *origin, const char *text, size_t len, char *err, size_t errlen)
{
    char cmdline[8192];
    manifest_command_line(argc, argv, cmdline, sizeof cmdline);
    int given[SPEC_MAX_KEYS] = {0};
    for (size_t i = 0; i < config_key_count() && i < SPEC_MAX_KEYS; i++)
        given[i] = origin->line[i] > 0 || origin->option[i] != NULL;
    const manifest_info mi = {.command = "hbm", .version = GEARSWEEP_VERSION, .command_line = cmdline,
                              .spec_path = a->spec, .spec_text = text, .spec_len = len, .sets = a->sets.item,
                              .n_sets = a->sets.n, .job = -1};
    return manifest_write_config(a->out_dir, &mi, cfg, given, err, errlen);
}

/* The exit code of the continuation: its own on an error, 1 when the curve stops short
 * of `to` (the points so far are still written), 0 otherwise; says why on stderr. */
static int continuation_exit(gs_status st, const char *err, const char *param, double failed_param,
                             double failed_residual)
{
    if (st != GS_OK) {
        fprintf(stderr, "gearsweep hbm: %s\n", err);
        return gs_status_exit_code(st);
    }
    if (!isfinite(failed_param)) return 0;
    if (isfinite(failed_residual))
        fprintf(stderr, "gearsweep hbm: Newton failed near %s = %g (residual %.3g); the curve stops there: %s\n",
                param, failed_param, failed_residual, err);
    else
        fprintf(stderr, "gearsweep hbm: the curve stops near %s = %g: %s\n", param, failed_param, err);
    return 1;
}

/* frf.csv and coeffs.npy, and for a single point orbit.npy; returns a non-zero exit code
 * on a write error. */
static int write_outputs(const char *out_dir, const hbm_problem *hp, const gs_config *cfg, const char *param,
                         const frf_rows *f)
{
    char werr[1024];
    gs_status wst = write_frf(out_dir, param, f, werr, sizeof werr);
    const int single = !isfinite(cfg->hbm.from);
    if (wst == GS_OK && single) wst = write_orbit(out_dir, hp, f, werr, sizeof werr);
    if (wst != GS_OK) {
        fprintf(stderr, "gearsweep: %s\n", werr);
        return gs_status_exit_code(wst);
    }
    printf("gearsweep hbm: H = %d, N = %d, %zu points of %s", hbm_harmonics(hp), hbm_samples(hp), f->rows, param);
    if (f->rows > 1)
        printf(" from %g to %g", f->table[0], f->table[(f->rows - 1) * f->cols]);
    printf("\n  wrote %s/frf.csv, coeffs.npy (%zu × %zu)%s, manifest.json\n", out_dir, f->rows, 2 + f->n,
           single ? ", orbit.npy (t, q, q', q'', delta_y over one period)" : "");
    return 0;
}

int cli_hbm(int argc, char **argv)
{
    /* Every Newton solve of the continuation allocates and frees Jacobians of a few
     * hundred kB; above glibc's mmap threshold each one would be a fresh mapping that
     * page-faults on first touch, so they stay in the heap instead. */
    mallopt(M_MMAP_THRESHOLD, 64 << 20);
    mallopt(M_TRIM_THRESHOLD, 128 << 20);
    hbm_args a;
    int rc = parse_args(argc, argv, &a);
    if (rc != 0) return rc;
    char err[1024];
    gs_config cfg;
    hbm_problem *hp = NULL;
    spec_origin origin;
    char *text = NULL;
    size_t text_len = 0;
    gs_status st = prepare(&a, &cfg, &origin, &text, &text_len, &hp, err, sizeof err);
    if (st != GS_OK) {
        fprintf(stderr, "gearsweep: %s\n", err);
        hbm_free(hp);
        free(text);
        return gs_status_exit_code(st);
    }

    const char *param = hbm_param_names[cfg.hbm.param];
    frf_rows f = {.n = hbm_size(hp)};
    f.n_harm = hbm_harmonics(hp) < HBM_MAX_REPORT_HARMONICS ? hbm_harmonics(hp) : HBM_MAX_REPORT_HARMONICS;
    f.cols = 2 + 2 * HBM_OBS + (size_t)f.n_harm + 4;
    long n_points = 0;
    double failed_param = NAN, failed_residual = NAN;
    err[0] = '\0';
    st = hbm_continue(hp, on_point, &f, &n_points, &failed_param, &failed_residual, err, sizeof err);
    rc = continuation_exit(st, err, param, failed_param, failed_residual);
    locate_bifurcations(hp, &f);
    if (f.rows > 0) {
        const int wrc = write_outputs(a.out_dir, hp, &cfg, param, &f);
        if (wrc != 0) rc = wrc;
        char merr[1024];
        if (wrc == 0 && (st = write_manifest(argc, argv, &a, &cfg, &origin, text, text_len, merr, sizeof merr)) != GS_OK) {
            fprintf(stderr, "gearsweep: %s\n", merr);
            rc = gs_status_exit_code(st);
        }
    }
    free(text);
    free(f.coeffs);
    free(f.table);
    free(f.bif);
    free(f.bif_at);
    hbm_free(hp);
    return rc;
}
