/* fuzz_spec.c — fuzz target of the spec reader: any bytes as a sweep spec (plan_parse, which
 * reads [model], [run], [sweep] and [output] through spec_parse).
 *
 * The result is either a clean refusal — GS_ERR_INPUT with a message that names the file —
 * or an expansion that holds together: 1 … max_jobs jobs, each of which configures, the
 * hash of exactly the input bytes, chains that cover every unit once, axis values that are
 * the exact text of distinct values, and for every unit the start state of the plan's one
 * rule (a [basins] job's own, inside its box, as run and sim --job take it).  A broken
 * property aborts, which libFuzzer (or the replay driver) reports.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "numtext.h"
#include "plan.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* small enough that an input expands and validates in well under a millisecond per job */
enum { FUZZ_MAX_JOBS = 64 };

#define CHECK(cond)                                                                                                  \
    do {                                                                                                             \
        if (!(cond)) {                                                                                               \
            fprintf(stderr, "fuzz_spec: property failed: %s (line %d)\n", #cond, __LINE__);                          \
            abort();                                                                                                 \
        }                                                                                                            \
    } while (0)

/* Every numeric axis value is the exact text of the value it configures; in grid mode no
 * two values of an axis configure the same, and in zip mode (where a value may repeat on
 * one axis) no two jobs configure the same on every axis. */
static void check_axes(const sweep_plan *s)
{
    const int zip = s->mode == PLAN_ZIP;
    const size_t n = s->n_axes > 0 ? s->axes[0].n : 0; /* zip: the jobs */
    double *jobs = zip ? malloc(((size_t)s->n_axes * n + 1) * sizeof *jobs) : NULL;
    CHECK(!zip || jobs != NULL);
    for (int a = 0; a < s->n_axes; a++) {
        const plan_axis *ax = &s->axes[a];
        double *held = malloc((ax->n + 1) * sizeof *held);
        CHECK(held != NULL);
        for (size_t i = 0; i < ax->n; i++) {
            gs_config c = s->base;
            CHECK(config_set(&c, ax->key->section, ax->key->name, ax->values[i], NULL, 0) == GS_OK);
            held[i] = config_get_stored(&c, ax->key);
            if (ax->key->type == KEY_REAL || ax->key->type == KEY_INT) {
                char text[NUMTEXT_MAX];
                numtext_exact(strtod(ax->values[i], NULL), text);
                CHECK(!strcmp(text, ax->values[i]));
            }
            for (size_t k = 0; k < i && !zip; k++) CHECK(held[k] != held[i]);
        }
        if (zip) {
            CHECK(ax->n == n);
            memcpy(jobs + (size_t)a * n, held, n * sizeof *held);
        }
        free(held);
    }
    for (size_t i = 0; zip && i < n; i++)
        for (size_t k = 0; k < i; k++) {
            int same = 1;
            for (int a = 0; a < s->n_axes && same; a++) same = jobs[(size_t)a * n + k] == jobs[(size_t)a * n + i];
            CHECK(!same);
        }
    free(jobs);
}

/* The state every unit starts from, by the plan's one rule (what run and sim --job both
 * use): a [basins] job's own, inside its box and at rest elsewhere; else what is handed on. */
static void check_starts(const sweep_plan *s)
{
    const double handed[BASINS_STATE] = {1};
    for (size_t u = 0; u < s->n_units; u++) {
        double own[BASINS_STATE];
        const double *st = plan_unit_start(s, u, handed, own);
        if (s->basins.kind == BASINS_NONE) {
            CHECK(st == handed);
            continue;
        }
        CHECK(st == own);
        const basins_spec *b = &s->basins;
        for (int i = 0; i < BASINS_STATE; i++) {
            int k = -1;
            for (int c = 0; c < b->n_coords; c++)
                if (b->coord[c] == i) k = c;
            if (k < 0) {
                CHECK(own[i] == 0.0);
                continue;
            }
            const double unit = i < BASINS_STATE / 2 ? 1e-6 : 1.0; /* μm, m/s */
            const double lo = b->lo[k] * unit, hi = b->hi[k] * unit, slack = 1e-12 * (fabs(lo) + fabs(hi));
            CHECK(own[i] >= lo - slack && own[i] <= hi + slack);
        }
    }
}

static void check_expansion(const sweep_plan *s, const uint8_t *data, size_t size)
{
    CHECK(s->text_len == size && !memcmp(s->text, data, size) && s->hash == plan_hash(data, size));
    CHECK(s->n_jobs >= 1 && s->n_jobs <= FUZZ_MAX_JOBS);
    CHECK(s->n_dir == 1 || s->n_dir == 2);
    CHECK(s->n_units == s->n_jobs * (size_t)s->n_dir);
    for (size_t j = 0; j < s->n_jobs; j++) {
        gs_config c;
        char err[512];
        CHECK(plan_config(s, j, &c, err, sizeof err) == GS_OK);
        size_t idx[PLAN_MAX_AXES];
        plan_indices(s, j, idx);
        for (int a = 0; a < s->n_axes; a++) CHECK(idx[a] < s->axes[a].n);
    }
    /* every unit in exactly one chain, at the chain plan_unit_chain names */
    unsigned char *seen = calloc(s->n_units, 1);
    CHECK(seen != NULL);
    const size_t len = plan_chain_length(s);
    CHECK(len >= 1 && s->n_chains * len == s->n_units);
    for (size_t c = 0; c < s->n_chains; c++)
        for (size_t pos = 0; pos < len; pos++) {
            const size_t u = plan_chain_unit(s, c, pos);
            CHECK(u < s->n_units && !seen[u]);
            CHECK(plan_unit_chain(s, u) == c);
            seen[u] = 1;
        }
    free(seen);
    for (size_t i = 0; i < s->n_keep; i++) CHECK(s->keep[i] < s->n_jobs && (i == 0 || s->keep[i - 1] < s->keep[i]));
    check_axes(s);
    check_starts(s);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    sweep_plan s;
    char err[1024] = "";
    gs_status st = plan_parse("fuzz.ini", (const char *)data, size, FUZZ_MAX_JOBS, &s, err, sizeof err);
    if (st == GS_OK)
        check_expansion(&s, data, size);
    else
        CHECK(st == GS_ERR_INPUT && strstr(err, "fuzz.ini") != NULL);
    plan_free(&s);
    return 0;
}
