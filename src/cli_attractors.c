/* cli_attractors.c — `gearsweep attractors DIR`: the attractors of a finished run (or of
 * merged shards) and the basin of every job (basinmap.h), from DIR/spec.ini and
 * DIR/journal.bin: its arguments, the table it prints and its messages.
 */
#include "cli_attractors.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "basinmap.h"
#include "cli.h"
#include "cli_options.h"
#include "plan.h"
#include "status.h"
#include "store.h"
#include "sweepdir.h"

/* A short table on stdout: per point, each attractor's fraction. */
static void print_table(const sweep_plan *s, const basinmap *T)
{
    size_t idx[PLAN_MAX_AXES];
    for (size_t i = 0; i < T->n_rows; i++) {
        const basinmap_row *r = &T->rows[i];
        if (i == 0 || T->rows[i - 1].point != r->point) {
            plan_indices(s, r->point * s->basins.n_starts, idx);
            printf("point %zu", r->point);
            for (int a = 0; a < s->n_axes; a++) printf(" %s = %s", s->axes[a].key->name, s->axes[a].values[idx[a]]);
            printf(" (%zu jobs)\n", r->n);
        }
        const double f = (double)r->jobs / (double)r->n;
        if (r->id < 0) {
            printf("  unsettled    %5zu jobs  %.4f ± %.4f\n", r->jobs, f, sqrt(f * (1 - f) / (double)r->n));
            continue;
        }
        const basinmap_unit *u = &T->units[r->rep];
        char per[16];
        snprintf(per, sizeof per, u->period > 0 ? "period %d" : "aperiodic", u->period);
        printf("  attractor %-3d%5zu jobs  %.4f ± %.4f  %-10s y_p p2p %8.4f um  mean %8.4f um  %s\n", r->id, r->jobs,
               f, sqrt(f * (1 - f) / (double)r->n), per, u->p2p[BASINMAP_YP], u->mean[BASINMAP_YP], u->regime);
    }
}

/* DIR and --max-jobs; 0, or the exit code 2 after saying what is wrong. */
static int parse_attractors_args(int argc, char **argv, const char **dir, size_t *max_jobs)
{
    long n = PLAN_MAX_JOBS_DEFAULT;
    const cli_option options[] = {
        {.name = "--max-jobs", .kind = CLI_COUNT, .to = &n, .needs = "a job count", .lo = 1, .hi = PLAN_MAX_JOBS_LIMIT},
    };
    cli_list dirs = {.n = 0};
    const cli_command c = {.synopsis = cli_synopsis("attractors"), .options = options, .n_options = 1,
                           .operand = "run directory", .min_operands = 1, .max_operands = 1, .operands = &dirs};
    char err[1024];
    if (cli_options_parse(&c, argc, argv, 2, err, sizeof err) != GS_OK) {
        fprintf(stderr, "gearsweep attractors: %s\n", err);
        return 2;
    }
    *dir = dirs.item[0];
    *max_jobs = (size_t)n;
    return 0;
}

int cli_attractors(int argc, char **argv)
{
    const char *dir;
    size_t max_jobs;
    const int bad = parse_attractors_args(argc, argv, &dir, &max_jobs);
    if (bad) return bad;
    char err[1024], path[4096];
    sweep_plan s = {0};
    basinmap m = {0};
    int lock_fd = -1;
    /* held while it reads and writes: no run starts or resumes under it, and it reads no
     * journal a run is still appending to */
    gs_status st = sweepdir_lock(dir, 0, &lock_fd, err, sizeof err);
    if (st == GS_OK) store_remove_stale(dir); /* what a killed attractors (or run) left half written */
    sweepdir_path(path, sizeof path, dir, "spec.ini");
    if (st == GS_OK) st = plan_load(path, max_jobs, &s, err, sizeof err);
    if (st == GS_OK) st = basinmap_build(&m, dir, &s, err, sizeof err);
    if (st == GS_OK) st = basinmap_write(&m, dir, err, sizeof err);
    if (lock_fd >= 0) close(lock_fd);
    int rc = gs_status_exit_code(st);
    if (st != GS_OK) {
        fprintf(stderr, "gearsweep attractors: %s\n", err);
    } else {
        if (m.dropped_bytes > 0) {
            char dropped[300];
            basinmap_dropped_text(&m, dropped, sizeof dropped);
            fprintf(stderr, "gearsweep attractors: warning: %s/journal.bin: %s (every job is in the records "
                            "before it)\n", dir, dropped);
        }
        print_table(&s, &m);
        fprintf(stderr, "gearsweep attractors: %zu points, %d attractors; wrote %s/attractors.csv, basins.npy\n",
                s.n_points, m.n_attractors, dir);
    }
    basinmap_free(&m);
    plan_free(&s);
    return rc;
}
