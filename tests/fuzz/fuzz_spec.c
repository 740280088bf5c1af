/* fuzz_spec.c — fuzz target of the spec reader: any bytes as a sweep spec (plan_parse, which
 * reads [model], [run], [sweep] and [output] through spec_parse).
 *
 * The result is either a clean refusal — GS_ERR_INPUT with a message that names the file —
 * or an expansion that holds together: 1 … max_jobs jobs, each of which configures, the
 * hash of exactly the input bytes, and chains that cover every unit once.  A broken
 * property aborts, which libFuzzer (or the replay driver) reports.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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
