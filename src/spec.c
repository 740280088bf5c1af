/* spec.c — INI specs through inih, with the line of every key kept for messages. */
#include "spec.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#include <ini.h>

typedef struct {
    FILE *fp;
    int line;                 /* line last read by the reader */
    gs_config *cfg;
    spec_origin *origin;
    spec_section_fn extra;
    void *user;
    const char *path;
    gs_status status;         /* first failure */
    char err[512];
    int indented_line;        /* last line read that starts with blanks and holds text */
    char last_name[128];      /* key of the previous handler call */
} spec_reader;

/* inih's reader hook: fgets that counts lines, so the handler knows where it is. */
static char *read_line(char *buf, int size, void *stream)
{
    spec_reader *r = stream;
    char *s = fgets(buf, size, r->fp);
    if (s) {
        r->line++;
        /* inih hands at most size − 1 characters at a time and takes the rest of a longer
         * line for a line of its own (shifting every later line number): refuse it */
        const size_t n = strlen(s);
        if (n > 0 && s[n - 1] != '\n') {
            const int next = fgetc(r->fp);
            if (next != EOF && next != '\n') {
                if (r->status == GS_OK) {
                    r->status = GS_ERR_INPUT;
                    snprintf(r->err, sizeof r->err, "%s:%d: line longer than %d characters", r->path, r->line,
                             size - 1);
                }
                return NULL; /* end of input for inih; spec_load reports r->status */
            }
        }
        const char *c = s;
        while (*c == ' ' || *c == '\t') c++;
        if (c != s && *c && !strchr("\r\n;#", *c)) r->indented_line = r->line;
    }
    return s;
}

static void record_origin(spec_origin *o, const char *section, const char *name, int line,
                          const char *option)
{
    const config_key *k = config_find(section, name);
    for (size_t i = 0; k && i < config_key_count() && i < SPEC_MAX_KEYS; i++)
        if (config_key_at(i) == k) {
            o->line[i] = line;
            o->option[i] = option;
        }
}

void spec_locate(const spec_origin *o, const char *msg, char *out, size_t outlen)
{
    char key[128];
    size_t n = strcspn(msg, ":");
    if (n >= sizeof key) n = sizeof key - 1;
    memcpy(key, msg, n);
    key[n] = '\0';
    const config_key *k = config_find(NULL, key);
    for (size_t i = 0; o && k && i < config_key_count() && i < SPEC_MAX_KEYS; i++) {
        if (config_key_at(i) != k) continue;
        if (o->option[i]) {
            snprintf(out, outlen, "--set %s: %s", o->option[i], msg);
            return;
        }
        if (o->path && o->line[i] > 0) {
            snprintf(out, outlen, "%s:%d: %s", o->path, o->line[i], msg);
            return;
        }
    }
    /* KEY kept its default, so the conflict was made by another key the message names
     * ("teeth_gear: 60 must exceed teeth_pinion = 70"): point at where that one was set */
    for (size_t i = 0; o && i < config_key_count() && i < SPEC_MAX_KEYS; i++) {
        const config_key *other = config_key_at(i);
        char pat[96];
        snprintf(pat, sizeof pat, " %s = ", other->name);
        if (other == k || !strstr(msg, pat)) continue;
        if (o->option[i]) {
            snprintf(out, outlen, "--set %s: %s (%s: default value)", o->option[i], msg, key);
            return;
        }
        if (o->path && o->line[i] > 0) {
            snprintf(out, outlen, "%s:%d: %s: %s (%s: default value)", o->path, o->line[i], other->name, msg, key);
            return;
        }
    }
    if (o && o->path)
        snprintf(out, outlen, "%s: %s (default value)", o->path, msg);
    else
        snprintf(out, outlen, "%s (default value)", msg);
}

static int on_key(void *user, const char *section, const char *name, const char *value)
{
    spec_reader *r = user;
    if (r->status != GS_OK) return 1; /* report the first problem only */
    char msg[400];
    gs_status st;
    /* inih (INI_ALLOW_MULTILINE) reads an indented line after a key as more of that key's
     * value: "  mass_gear = 2" under "mass_pinion = 1" would arrive as mass_pinion's */
    const int continuation = r->indented_line == r->line && !strcmp(name, r->last_name);
    snprintf(r->last_name, sizeof r->last_name, "%s", name);
    if (continuation && (!strcmp(section, "model") || !strcmp(section, "run") || !strcmp(section, "hbm")))
    {
        st = gs_fail(msg, sizeof msg, GS_ERR_INPUT,
                     "%s: this indented line ('%s') would continue the value of %s on the line above; "
                     "remove the leading blanks", name, value, name);
    }
    else if (!strcmp(section, "model") || !strcmp(section, "run") || !strcmp(section, "hbm"))
    {
        st = config_set(r->cfg, section, name, value, msg, sizeof msg);
        if (st == GS_OK && r->origin) record_origin(r->origin, section, name, r->line, NULL);
    }
    else if (r->extra)
        st = r->extra(r->user, section, name, value, r->line, msg, sizeof msg);
    else if (section[0] == '\0')
        st = gs_fail(msg, sizeof msg, GS_ERR_INPUT, "%s: key outside any section ([model] or [run])", name);
    else
        st = gs_fail(msg, sizeof msg, GS_ERR_INPUT, "%s: unknown section [%s]", name, section);
    if (st != GS_OK) {
        r->status = st;
        snprintf(r->err, sizeof r->err, "%s:%d: %s", r->path, r->line, msg);
    }
    return 1;
}

gs_status spec_load(const char *path, gs_config *c, spec_origin *origin, spec_section_fn extra,
                    void *user, char *err, size_t errlen)
{
    if (origin) origin->path = path;
    spec_reader r = {.cfg = c, .origin = origin, .extra = extra, .user = user, .path = path, .status = GS_OK};
    r.fp = fopen(path, "r");
    if (!r.fp) return gs_fail(err, errlen, GS_ERR_INPUT, "%s: cannot open: %s", path, strerror(errno));
    int rc = ini_parse_stream(read_line, &r, on_key, &r);
    fclose(r.fp);
    if (r.status != GS_OK) return gs_fail(err, errlen, r.status, "%s", r.err);
    if (rc > 0)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s:%d: malformed line (expected [section] or key = value)", path, rc);
    if (rc < 0) return gs_fail(err, errlen, GS_ERR_IO, "%s: read error", path);
    return GS_OK;
}

gs_status spec_apply_set(gs_config *c, spec_origin *origin, const char *assignment, char *err,
                         size_t errlen)
{
    const char *eq = strchr(assignment, '=');
    if (!eq || eq == assignment)
        return gs_fail(err, errlen, GS_ERR_INPUT, "--set %s: expected KEY=VALUE", assignment);
    char key[128];
    size_t n = (size_t)(eq - assignment);
    if (n >= sizeof key) return gs_fail(err, errlen, GS_ERR_INPUT, "--set %s: key too long", assignment);
    memcpy(key, assignment, n);
    key[n] = '\0';
    const char *section = NULL, *name = key;
    char *dot = strchr(key, '.');
    if (dot) {
        *dot = '\0';
        section = key;
        name = dot + 1;
    }
    char msg[400];
    gs_status st = config_set(c, section, name, eq + 1, msg, sizeof msg);
    if (st != GS_OK) return gs_fail(err, errlen, st, "--set %s: %s", assignment, msg);
    if (origin) record_origin(origin, section, name, 0, assignment);
    return GS_OK;
}
