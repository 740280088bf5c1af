/* spec.h — reading a spec (INI file, via inih) and --set options into a gs_config.
 *
 * [model] holds the parameters of MODEL.md §7 and [run] the protocol and solver keys
 * (params.h).  Every error names its source: "FILE:LINE: KEY: what is wrong" for the file,
 * "--set KEY=VALUE: KEY: what is wrong" for an option.
 *
 * Sections other than [model] and [run] are handed, line by line, to an optional
 * extra-section callback (the sweep engine's [sweep] and [output]); with none given,
 * an unknown section is an error.
 */
#ifndef GS_SPEC_H
#define GS_SPEC_H

#include <stddef.h>

#include "params.h"
#include "status.h"

/* Where each key's value came from, so that a check involving several keys
 * (config_validate) can still say FILE:LINE or --set. */
enum { SPEC_MAX_KEYS = 128 };
typedef struct {
    const char *path;                    /* spec file, or NULL */
    int line[SPEC_MAX_KEYS];             /* by config key index; 0 = default */
    const char *option[SPEC_MAX_KEYS];   /* the --set assignment that set it last, or NULL */
} spec_origin;

/* Prefix "KEY: message" (from config_validate) with where KEY came from. */
void spec_locate(const spec_origin *o, const char *msg, char *out, size_t outlen);

/* Return GS_OK or an error with err = "KEY: what is wrong". */
typedef gs_status (*spec_section_fn)(void *user, const char *section, const char *key,
                                     const char *value, int line, char *err, size_t errlen);

/* Apply the file at `path` on top of *c (spec_read_file, then spec_parse). */
gs_status spec_load(const char *path, gs_config *c, spec_origin *origin, spec_section_fn extra,
                    void *user, char *err, size_t errlen);

/* The whole file (a pipe too) in one read: *text (NUL-terminated, freed by the caller) and
 * *len.  Refused (GS_ERR_INPUT): a directory, and more than SPEC_MAX_BYTES (a spec is a few
 * kB of text; /dev/zero or a data file given by mistake ends there, not in memory). */
enum { SPEC_MAX_BYTES = 8 << 20 };
gs_status spec_read_file(const char *path, char **text, size_t *len, char *err, size_t errlen);

/* Apply spec text (len bytes; path names it in messages) on top of *c.  Refused: a line longer
 * than inih's 199 characters, a NUL byte, a section line without ']', a section or a [model],
 * [run] or [hbm] key given twice (the message names both lines). */
gs_status spec_parse(const char *path, const char *text, size_t len, gs_config *c, spec_origin *origin,
                     spec_section_fn extra, void *user, char *err, size_t errlen);

/* Apply one "KEY=VALUE" or "SECTION.KEY=VALUE" option on top of *c. */
gs_status spec_apply_set(gs_config *c, spec_origin *origin, const char *assignment, char *err,
                         size_t errlen);

#endif
