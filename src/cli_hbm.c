/* cli_hbm.c — `gearsweep hbm`: harmonic-balance frequency response (hbm.h).
 *
 * Kept apart from cli.c so the sweep commands and this one can grow independently; it is
 * part of the CLI layer (it prints).  Reads [model], [run] and [hbm] from SPEC and --set,
 * continues the periodic solution in hbm.param over [from, to] (one point without a
 * range) into the table of frf.h and writes DIR/frf.csv (one row per point),
 * DIR/coeffs.npy and for a single point DIR/orbit.npy.
 */
#include "cli_hbm.h"

#include <malloc.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "cli_options.h"
#include "frf.h"
#include "hbm.h"
#include "manifest.h"
#include "params.h"
#include "spec.h"
#include "status.h"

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
    const manifest_info mi = {.command = "hbm", .version = GEARSWEEP_VERSION, .command_line = cmdline,
                              .spec_path = a->spec, .spec_text = text, .spec_len = len, .sets = a->sets.item,
                              .n_sets = a->sets.n, .job = -1};
    return manifest_write_config(a->out_dir, &mi, cfg, origin, err, errlen);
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

/* The changes of stability along the curve, one line each (frf.h: the kind, where it lies,
 * and the stretch of points it was found between), or that there were none. */
static void print_bifurcations(const char *param, const frf_table *f)
{
    static const struct {
        const char *label, *text;
    } kinds[] = {{"fold", "fold (a multiplier through +1)"},
                 {"pd", "period doubling (a multiplier through -1)"},
                 {"ns", "Neimark-Sacker (a complex pair through |mu| = 1)"}};
    size_t found = 0;
    for (size_t r = 1; r < f->rows; r++) {
        if (!f->bif[r][0]) continue;
        const char *text = f->bif[r];
        for (size_t k = 0; k < sizeof kinds / sizeof kinds[0]; k++)
            if (strcmp(f->bif[r], kinds[k].label) == 0) text = kinds[k].text;
        if (found++ == 0) printf("  bifurcations (stability changes, frf.csv's bifurcation_at):\n");
        if (isfinite(f->bif_at[r]))
            printf("    %s = %-12.6g %s, %s between the points at %g and %g\n", param, f->bif_at[r], text,
                   frf_max_multiplier(f, r) < 1 ? "stable after it" : "unstable after it", frf_param(f, r - 1),
                   frf_param(f, r));
        else
            printf("    %s between %g and %g: %s (not located)\n", param, frf_param(f, r - 1), frf_param(f, r), text);
    }
    if (f->rows > 1 && found == 0) printf("  bifurcations: none (the stability does not change along the curve)\n");
}

/* frf.csv and coeffs.npy, and for a single point orbit.npy; returns a non-zero exit code
 * on a write error. */
static int write_outputs(const char *out_dir, const hbm_problem *hp, const gs_config *cfg, const char *param,
                         const frf_table *f)
{
    char werr[1024];
    gs_status wst = frf_write(out_dir, param, f, werr, sizeof werr);
    const int single = !isfinite(cfg->hbm.from);
    if (wst == GS_OK && single) wst = frf_write_orbit(out_dir, hp, f, werr, sizeof werr);
    if (wst != GS_OK) {
        fprintf(stderr, "gearsweep: %s\n", werr);
        return gs_status_exit_code(wst);
    }
    printf("gearsweep hbm: H = %d, N = %d, %zu points of %s", hbm_harmonics(hp), hbm_samples(hp), f->rows, param);
    if (f->rows > 1)
        printf(" from %g to %g", f->table[0], f->table[(f->rows - 1) * f->cols]);
    printf("\n  wrote %s/frf.csv, coeffs.npy (%zu × %zu)%s, manifest.json\n", out_dir, f->rows, 2 + f->n,
           single ? ", orbit.npy (t, q, q', q'', delta_y over one period)" : "");
    print_bifurcations(param, f);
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
    frf_table f;
    frf_init(&f, hp);
    long n_points = 0;
    double failed_param = NAN, failed_residual = NAN;
    err[0] = '\0';
    st = hbm_continue(hp, frf_add_point, &f, &n_points, &failed_param, &failed_residual, err, sizeof err);
    rc = continuation_exit(st, err, param, failed_param, failed_residual);
    frf_locate(hp, &f);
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
    frf_free(&f);
    hbm_free(hp);
    return rc;
}
