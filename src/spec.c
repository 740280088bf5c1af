/* spec.c — INI specs through inih, with the line of every key kept for messages.
 *
 * A spec is read once into memory (so a pipe or /dev/stdin works, and the text that is
 * hashed and copied is the text parsed) and handed to inih line by line. */
#include "spec.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <ini.h>

typedef struct {
    const char *text;         /* the whole spec, read once (spec_read_file) */
    size_t len, pos;          /* its length, and where the next line starts */
    int line;                 /* line last handed to inih */
    gs_config *cfg;
    spec_origin *origin;
    spec_section_fn extra;
    void *user;
    const char *path;
    gs_status status;         /* first failure */
    char err[512];
    int indented_line;        /* last line read that starts with blanks and holds text */
    char last_name[128];      /* key of the previous handler call */
    int have_prev_name;       /* inih's own state: a key was read since the last section line */
    int key_line[SPEC_MAX_KEYS]; /* by config key index: the line that set it, 0 = not yet */
    struct { char name[64]; int line; } sections[32];
    int n_sections;
} spec_reader;

static void reader_fail(spec_reader *r, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void reader_fail(spec_reader *r, const char *fmt, ...)
{
    if (r->status != GS_OK) return;
    r->status = GS_ERR_INPUT;
    char msg[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    snprintf(r->err, sizeof r->err, "%s:%d: %s", r->path, r->line, msg);
}

/* Where an inline comment or one of `chars` starts in s, as inih finds it: a ';' counts as a
 * comment only after a blank. */
static const char *find_chars_or_comment(const char *s, const char *chars)
{
    int was_space = 0;
    while (*s && (!chars || !strchr(chars, *s)) && !(was_space && *s == ';')) {
        was_space = *s == ' ' || *s == '\t' || *s == '\r' || *s == '\n' || *s == '\f' || *s == '\v';
        s++;
    }
    return s;
}

/* A "[section]" line, recognised as inih recognises it: refuse one without its ']', and a
 * section given twice. */
static void check_section_line(spec_reader *r, const char *line)
{
    const char *start = line;
    if (r->line == 1 && !strncmp(start, "\xEF\xBB\xBF", 3)) start += 3;
    while (*start == ' ' || *start == '\t' || *start == '\r' || *start == '\n' || *start == '\f' || *start == '\v')
        start++;
    if (!*start || strchr(";#", *start)) return;            /* blank or comment */
    if (r->have_prev_name && start > line) return;          /* a continuation line */
    if (*start != '[') return;                               /* a key = value line */
    const char *end = find_chars_or_comment(start + 1, "]");
    if (*end != ']') {
        if (strchr(start, ']'))
            reader_fail(r, "section line '%.60s': its ']' comes after a ';' comment", start);
        else
            reader_fail(r, "section line '%.60s' has no closing ']'", start);
        return;
    }
    char name[64];
    size_t n = (size_t)(end - start - 1);
    if (n >= 50) n = 49; /* inih keeps 49 characters of a section name */
    memcpy(name, start + 1, n);
    name[n] = '\0';
    r->have_prev_name = 0;
    for (int i = 0; i < r->n_sections; i++)
        if (!strcmp(r->sections[i].name, name)) {
            reader_fail(r, "[%s] given twice (first at line %d); write each section once", name, r->sections[i].line);
            return;
        }
    if (r->n_sections < (int)(sizeof r->sections / sizeof r->sections[0])) {
        snprintf(r->sections[r->n_sections].name, sizeof r->sections[0].name, "%s", name);
        r->sections[r->n_sections++].line = r->line;
    }
}

/* inih's reader hook: the next line of the text in memory, counted, so that the handler
 * knows where it is.  inih takes at most size − 1 characters; a longer line would be split
 * into lines of its own (shifting every later line number): refuse it. */
static char *read_line(char *buf, int size, void *stream)
{
    spec_reader *r = stream;
    if (r->status != GS_OK || r->pos >= r->len) return NULL;
    const char *s = r->text + r->pos;
    const char *nl = memchr(s, '\n', r->len - r->pos);
    const size_t n = nl ? (size_t)(nl - s) + 1 : r->len - r->pos; /* with its newline */
    r->pos += n;
    r->line++;
    size_t content = n - (nl ? 1 : 0);
    if (content > 0 && s[content - 1] == '\r') content--;
    if (memchr(s, '\0', n)) {
        reader_fail(r, "a NUL byte in the line: not a text file");
        return NULL; /* end of input for inih; spec_parse reports r->status */
    }
    if (content > (size_t)size - 1) {
        reader_fail(r, "line longer than %d characters", size - 1);
        return NULL;
    }
    memcpy(buf, s, content);
    buf[content] = '\0';
    check_section_line(r, buf);
    if (r->status != GS_OK) return NULL;
    const char *c = buf;
    while (*c == ' ' || *c == '\t') c++;
    if (c != buf && *c && !strchr(";#", *c)) r->indented_line = r->line;
    return buf;
}

static int key_index(const config_key *k)
{
    for (size_t i = 0; k && i < config_key_count() && i < SPEC_MAX_KEYS; i++)
        if (config_key_at(i) == k) return (int)i;
    return -1;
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
    r->have_prev_name = 1;
    const int model_run = config_is_section(section);
    const int ki = model_run && !continuation ? key_index(config_find(section, name)) : -1;
    /* inih ends a value at a blank followed by ';'; any other comment mark stays in the value */
    if (strchr(value, '#') || strchr(value, ';'))
    {
        st = gs_fail(msg, sizeof msg, GS_ERR_INPUT,
                     "%s: '%s' holds a comment mark; a comment after a value needs a blank before its ';' "
                     "(\"0.5  ; note\"), and '#' starts a comment only at the beginning of a line", name, value);
    }
    else if (continuation && model_run)
    {
        st = gs_fail(msg, sizeof msg, GS_ERR_INPUT,
                     "%s: this indented line ('%s') would continue the value of %s on the line above; "
                     "remove the leading blanks", name, value, name);
    }
    else if (ki >= 0 && r->key_line[ki] > 0)
    {
        st = gs_fail(msg, sizeof msg, GS_ERR_INPUT, "%s: given twice (first at line %d); write each key once",
                     name, r->key_line[ki]);
    }
    else if (model_run)
    {
        st = config_set(r->cfg, section, name, value, msg, sizeof msg);
        if (st == GS_OK && r->origin) record_origin(r->origin, section, name, r->line, NULL);
        if (st == GS_OK && ki >= 0) r->key_line[ki] = r->line;
    }
    else if (r->extra)
        st = r->extra(r->user, section, name, value, r->line, msg, sizeof msg);
    else if (section[0] == '\0')
        st = gs_fail(msg, sizeof msg, GS_ERR_INPUT, "%s: key outside any section ([model] or [run])", name);
    else if (!strcmp(section, "sweep") || !strcmp(section, "output"))
        st = gs_fail(msg, sizeof msg, GS_ERR_INPUT,
                     "%s: section [%s] belongs to a sweep spec; this command runs one configuration "
                     "(gearsweep sim SPEC --job N runs job N of a sweep, as expand lists them)", name, section);
    else {
        const char *near = config_suggest(section, config_sections);
        st = gs_fail(msg, sizeof msg, GS_ERR_INPUT, "%s: unknown section [%s]%s%s%s", name, section,
                     near ? "; did you mean [" : "", near ? near : "", near ? "]?" : "");
    }
    if (st != GS_OK) {
        r->status = st;
        snprintf(r->err, sizeof r->err, "%s:%d: %s", r->path, r->line, msg);
    }
    return 1;
}

gs_status spec_read_file(const char *path, char **text, size_t *len, char *err, size_t errlen)
{
    *text = NULL;
    *len = 0;
    FILE *fp = fopen(path, "rb");
    if (!fp) return gs_fail(err, errlen, GS_ERR_INPUT, "%s: cannot open: %s", path, strerror(errno));
    struct stat sb;
    if (fstat(fileno(fp), &sb) == 0 && S_ISDIR(sb.st_mode)) {
        fclose(fp);
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: a directory, not a spec file", path);
    }
    size_t cap = 4096, n = 0;
    char *buf = malloc(cap);
    int too_big = 0;
    while (buf) {
        if (n + 1 >= cap) {
            char *p = realloc(buf, cap *= 2);
            if (!p) {
                free(buf);
                buf = NULL;
                break;
            }
            buf = p;
        }
        size_t got = fread(buf + n, 1, cap - n - 1, fp);
        n += got;
        if (got == 0) break;
        /* a stream that never ends (/dev/zero) or a file that is no spec ends here */
        if (n > SPEC_MAX_BYTES) {
            too_big = 1;
            break;
        }
    }
    int bad = ferror(fp);
    fclose(fp);
    if (!buf) return gs_fail(err, errlen, GS_ERR_NOMEM, "%s: out of memory", path);
    if (too_big) {
        free(buf);
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: more than %d bytes (%d MiB), not a spec file", path,
                       SPEC_MAX_BYTES, SPEC_MAX_BYTES >> 20);
    }
    if (bad) {
        free(buf);
        return gs_fail(err, errlen, GS_ERR_IO, "%s: read error", path);
    }
    buf[n] = '\0';
    *text = buf;
    *len = n;
    return GS_OK;
}

gs_status spec_parse(const char *path, const char *text, size_t len, gs_config *c, spec_origin *origin,
                     spec_section_fn extra, void *user, char *err, size_t errlen)
{
    if (origin) origin->path = path;
    spec_reader *r = calloc(1, sizeof *r);
    if (!r) return gs_fail(err, errlen, GS_ERR_NOMEM, "%s: out of memory", path);
    *r = (spec_reader){.text = text, .len = len, .cfg = c, .origin = origin, .extra = extra, .user = user,
                       .path = path, .status = GS_OK};
    int rc = ini_parse_stream(read_line, r, on_key, r);
    gs_status st = GS_OK;
    if (r->status != GS_OK)
        st = gs_fail(err, errlen, r->status, "%s", r->err);
    else if (rc > 0)
        st = gs_fail(err, errlen, GS_ERR_INPUT, "%s:%d: malformed line (expected [section] or key = value)", path, rc);
    else if (rc < 0)
        st = gs_fail(err, errlen, GS_ERR_IO, "%s: read error", path);
    free(r);
    return st;
}

gs_status spec_load(const char *path, gs_config *c, spec_origin *origin, spec_section_fn extra,
                    void *user, char *err, size_t errlen)
{
    char *text;
    size_t len;
    gs_status st = spec_read_file(path, &text, &len, err, errlen);
    if (st != GS_OK) return st;
    st = spec_parse(path, text, len, c, origin, extra, user, err, errlen);
    free(text);
    return st;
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
