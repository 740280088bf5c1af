/* plan.c — the plan of a sweep: [sweep] axes and [output], expanded into numbered jobs (plan.h).
 *
 * The spec file is read once into memory (its bytes are the manifest's spec and hash) and
 * that text is parsed by spec_parse, which hands us the [sweep] and [output] lines.  Axis values are kept
 * as the text config_set receives, which reads back exactly (numtext.h), so `expand`, the
 * summary's axis columns, the manifest and the run all see exactly the same value.
 */
#include "plan.h"

#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "numtext.h"
#include "params.h"

uint64_t plan_hash(const void *data, size_t n)
{
    const unsigned char *p = data;
    uint64_t h = 1469598103934665603ULL;
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= 1099511628211ULL;
    }
    return h;
}

/* Raw [sweep]/[output] text gathered while spec_load reads the file; expanded afterwards,
 * once the whole [run] section (continuation, …) is known. */
/* Text that grows by appending (an axis list over continuation lines): doubling capacity
 * keeps a list of any length linear to gather. */
typedef struct {
    char *p;
    size_t len, cap;
} text_buf;

typedef struct {
    sweep_plan *s;
    text_buf raw[PLAN_MAX_AXES];
    char *keep_raw;
    int keep_line;
    int last_axis;          /* index of the axis read last, −1 if the last line was not one */
    size_t max_jobs;
} loader;

static char *dup_str(const char *a)
{
    size_t n = strlen(a);
    char *p = malloc(n + 1);
    if (p) memcpy(p, a, n + 1);
    return p;
}

/* Append sep (0: none) and b to t. */
static int text_append(text_buf *t, char sep, const char *b)
{
    const size_t nb = strlen(b), need = t->len + (sep ? 1 : 0) + nb + 1;
    if (need > t->cap) {
        size_t cap = t->cap ? t->cap : 64;
        while (cap < need) cap *= 2;
        char *p = realloc(t->p, cap);
        if (!p) return -1;
        t->p = p;
        t->cap = cap;
    }
    if (sep) t->p[t->len++] = sep;
    memcpy(t->p + t->len, b, nb + 1);
    t->len += nb;
    return 0;
}

static const char *trim_left(const char *s)
{
    while (*s == ' ' || *s == '\t') s++;
    return s;
}

/* Copy s without surrounding blanks into buf. */
static void trim_copy(const char *s, size_t n, char *buf, size_t buflen)
{
    while (n > 0 && (*s == ' ' || *s == '\t')) s++, n--;
    while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '\r' || s[n - 1] == '\n')) n--;
    if (n >= buflen) n = buflen - 1;
    memcpy(buf, s, n);
    buf[n] = '\0';
}

static int ends_with_comma(const text_buf *t)
{
    const char *s = t->p;
    size_t n = t->len;
    while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t')) n--;
    return n > 0 && s[n - 1] == ',';
}

/* 1 when line `line` (from 1) of text starts with a blank: inih's continuation line. */
static int line_indented(const char *text, size_t len, int line)
{
    size_t at = 0;
    for (int l = 1; l < line && at < len; at++)
        if (text[at] == '\n') l++;
    return at < len && (text[at] == ' ' || text[at] == '\t');
}

/* [sweep] mode = grid | zip. */
static gs_status on_mode(loader *L, const char *value, int line, char *err, size_t errlen)
{
    sweep_plan *s = L->s;
    L->last_axis = -1;
    if (s->mode_line > 0) return gs_fail(err, errlen, GS_ERR_INPUT, "mode: given twice (first at line %d)", s->mode_line);
    char w[32];
    trim_copy(value, strlen(value), w, sizeof w);
    if (!strcmp(w, "grid"))
        s->mode = PLAN_GRID;
    else if (!strcmp(w, "zip"))
        s->mode = PLAN_ZIP;
    else
        return gs_fail(err, errlen, GS_ERR_INPUT, "mode: '%s' is not one of grid, zip", value);
    s->mode_line = line;
    return GS_OK;
}

/* [sweep] KEY = values: a new axis, or the continuation line of the axis just read. */
static gs_status on_axis(loader *L, const char *key, const char *value, int line, char *err, size_t errlen)
{
    sweep_plan *s = L->s;
    const config_key *k = config_find(NULL, key);
    if (!k) {
        const char *near = config_suggest(key, NULL);
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: unknown parameter (an axis must be a [model] or [run] key)%s%s%s",
                       key, near ? "; did you mean " : "", near ? near : "", near ? "?" : "");
    }
    if (!strcmp(k->name, "continuation") || !strcmp(k->name, "transient") || !strcmp(k->name, "poincare") ||
        !strcmp(k->name, "lyapunov"))
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: is a protocol choice of the whole sweep, not an axis", key);
    for (int a = 0; a < s->n_axes; a++) {
        if (s->axes[a].key != k) continue;
        /* inih hands an indented continuation line over as the same key again */
        if (a == L->last_axis && ends_with_comma(&L->raw[a])) {
            if (text_append(&L->raw[a], ' ', value) != 0)
                return gs_fail(err, errlen, GS_ERR_NOMEM, "%s: out of memory", key);
            return GS_OK;
        }
        if (a == L->last_axis && line_indented(s->text, s->text_len, line))
            return gs_fail(err, errlen, GS_ERR_INPUT,
                           "%s: this indented line ('%s') reads as more values of the list begun at line %d, but "
                           "the line before it does not end with a comma: a list goes on over lines only after "
                           "a trailing comma", key, value, s->axes[a].line);
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: axis given twice (first at line %d)", key, s->axes[a].line);
    }
    if (s->n_axes >= PLAN_MAX_AXES)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: more than %d axes", key, PLAN_MAX_AXES);
    plan_axis *ax = &s->axes[s->n_axes];
    ax->key = k;
    ax->line = line;
    if (text_append(&L->raw[s->n_axes], 0, value) != 0)
        return gs_fail(err, errlen, GS_ERR_NOMEM, "%s: out of memory", key);
    L->last_axis = s->n_axes++;
    return GS_OK;
}

/* [output] keep_timeseries, kept as text until the job count is known. */
static gs_status on_output(loader *L, const char *key, const char *value, int line, char *err, size_t errlen)
{
    if (strcmp(key, "keep_timeseries"))
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: unknown key of [output] (known: keep_timeseries)", key);
    if (L->keep_raw)
        return gs_fail(err, errlen, GS_ERR_INPUT, "keep_timeseries: given twice (first at line %d)", L->keep_line);
    if (!(L->keep_raw = dup_str(value))) return gs_fail(err, errlen, GS_ERR_NOMEM, "%s: out of memory", key);
    L->keep_line = line;
    return GS_OK;
}

/* spec_parse's handler of the sections it does not know itself. */
static gs_status on_section(void *user, const char *section, const char *key, const char *value, int line,
                            char *err, size_t errlen)
{
    loader *L = user;
    if (!strcmp(section, "sweep"))
        return !strcmp(key, "mode") ? on_mode(L, value, line, err, errlen) : on_axis(L, key, value, line, err, errlen);
    L->last_axis = -1;
    if (!strcmp(section, "output")) return on_output(L, key, value, line, err, errlen);
    if (!strcmp(section, "basins")) return basins_key(&L->s->basins, key, value, line, err, errlen);
    if (section[0] == '\0') return gs_fail(err, errlen, GS_ERR_INPUT, "%s: key outside any section", key);
    static const char *const known[] = {"model", "run", "hbm", "sweep", "output", "basins", NULL};
    const char *near = config_suggest(section, known);
    return gs_fail(err, errlen, GS_ERR_INPUT, "%s: unknown section [%s] (known: model, run, hbm, sweep, output, basins)%s%s%s",
                   key, section, near ? "; did you mean [" : "", near ? near : "", near ? "]?" : "");
}

/* One finite number, the whole token. */
static int parse_real(const char *tok, double *v)
{
    char buf[128];
    trim_copy(tok, strlen(tok), buf, sizeof buf);
    if (!buf[0]) return -1;
    char *end;
    errno = 0;
    *v = strtod(buf, &end);
    return (*end != '\0' || !isfinite(*v) || errno == ERANGE) ? -1 : 0;
}

/* Split "a, b, c" (no nesting) into at most max tokens. */
static int split_commas(const char *s, char tok[][128], int max)
{
    int n = 0;
    for (;;) {
        const char *c = strchr(s, ',');
        size_t len = c ? (size_t)(c - s) : strlen(s);
        if (n == max) return -1;
        trim_copy(s, len, tok[n], 128);
        n++;
        if (!c) return n;
        s = c + 1;
    }
}

static gs_status add_value(plan_axis *ax, size_t i, const char *text, char *err, size_t errlen)
{
    if (!(ax->values[i] = dup_str(text))) return gs_fail(err, errlen, GS_ERR_NOMEM, "%s: out of memory", ax->key->name);
    return GS_OK;
}

static gs_status alloc_values(plan_axis *ax, size_t n, size_t max_jobs, char *err, size_t errlen)
{
    if (n == 0) return gs_fail(err, errlen, GS_ERR_INPUT, "%s: empty range", ax->key->name);
    if (n > max_jobs)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: %zu values, more than --max-jobs = %zu", ax->key->name, n,
                       max_jobs);
    ax->values = calloc(n, sizeof *ax->values);
    if (!ax->values) return gs_fail(err, errlen, GS_ERR_NOMEM, "%s: out of memory", ax->key->name);
    ax->n = n;
    return GS_OK;
}

/* lin(a, b, n) or log(a, b, n) after its name: n values from a to b, the ends exactly as
 * written. */
static gs_status expand_spaced(plan_axis *ax, const char *raw, const char *s, int is_log, size_t max_jobs, char *err,
                               size_t errlen)
{
    const char *name = ax->key->name;
    const char *close = strrchr(s, ')');
    char inner[256], tok[4][128], num[NUMTEXT_MAX];
    gs_status st;
    if (!close || *trim_left(close + 1) != '\0')
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: '%s': expected %s(a, b, n)", name, raw, is_log ? "log" : "lin");
    trim_copy(s + 4, (size_t)(close - s - 4), inner, sizeof inner);
    double a, b;
    uint64_t nw = 0;
    const int three = split_commas(inner, tok, 4) == 3;
    const numtext_result nr = three ? numtext_whole(tok[2], 1, max_jobs, &nw) : NUMTEXT_NOT_NUMBER;
    if (!three || parse_real(tok[0], &a) || parse_real(tok[1], &b) || nr == NUMTEXT_NOT_NUMBER)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: '%s': expected %s(a, b, n) with three numbers", name, raw,
                       is_log ? "log" : "lin");
    if (nr == NUMTEXT_NOT_WHOLE || nr == NUMTEXT_BELOW)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: '%s': n must be a whole number ≥ 1", name, raw);
    if (is_log && !(a > 0 && b > 0))
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: '%s': log needs a > 0 and b > 0", name, raw);
    if (nr == NUMTEXT_ABOVE)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: '%s': %s values, more than --max-jobs = %zu", name, raw, tok[2],
                       max_jobs);
    size_t n = (size_t)nw;
    if ((st = alloc_values(ax, n, max_jobs, err, errlen)) != GS_OK) return st;
    for (size_t i = 0; i < n; i++) {
        double f = n > 1 ? (double)i / (double)(n - 1) : 0.0, v;
        if (i == 0 || i == n - 1) {
            numtext_exact(i == 0 ? a : b, num); /* the end points exactly as written */
        } else {
            /* the point as meant, to within the rounding of computing it (numtext.h) */
            v = is_log ? exp(log(a) + (log(b) - log(a)) * f) : a + (b - a) * f;
            numtext_near(v, is_log ? 4 * DBL_EPSILON * fabs(v) * (1 + fabs(log(a)) + fabs(log(b)))
                                   : 3 * DBL_EPSILON * (fabs(a) + fabs(b)), num);
        }
        if ((st = add_value(ax, i, num, err, errlen)) != GS_OK) return st;
    }
    return GS_OK;
}

/* start:stop:step, inclusive (plan.h). */
static gs_status expand_range(plan_axis *ax, const char *raw, const char *s, size_t max_jobs, char *err,
                              size_t errlen)
{
    const char *name = ax->key->name;
    char tok[3][128], num[NUMTEXT_MAX];
    gs_status st;
    int nt = 0;
    for (const char *p = s;;) {
        const char *c = strchr(p, ':');
        size_t len = c ? (size_t)(c - p) : strlen(p);
        if (nt == 3) { nt = 4; break; }
        trim_copy(p, len, tok[nt++], 128);
        if (!c) break;
        p = c + 1;
    }
    double a, b, h;
    if (nt != 3 || parse_real(tok[0], &a) || parse_real(tok[1], &b) || parse_real(tok[2], &h))
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: '%s': expected start:stop:step with three numbers", name, raw);
    if (h == 0) return gs_fail(err, errlen, GS_ERR_INPUT, "%s: '%s': the step is zero", name, raw);
    /* the count of steps, forgiving the rounding of decimal steps (0.1:0.3:0.1 is 2 steps) */
    double q = (b - a) / h;
    if (q < -1e-9)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: '%s': empty range (the step goes away from stop)", name, raw);
    if (q + 1 > (double)max_jobs)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: '%s': %.0f values, more than --max-jobs = %zu", name, raw,
                       floor(q + 1e-9) + 1, max_jobs);
    size_t n = (size_t)floor(q + 1e-9) + 1;
    if ((st = alloc_values(ax, n, max_jobs, err, errlen)) != GS_OK) return st;
    for (size_t i = 0; i < n; i++) {
        double v = a + (double)i * h; /* by multiplication: no accumulated rounding */
        if (fabs(v) < 1e-12 * fabs(h)) v = 0.0; /* −1:1:0.1 passes 0, not 1e-17 */
        /* start + i·step as meant: within the rounding of a, h and the two operations */
        numtext_near(v, 2 * DBL_EPSILON * (fabs(a) + (double)i * fabs(h)), num);
        if ((st = add_value(ax, i, num, err, errlen)) != GS_OK) return st;
    }
    return GS_OK;
}

/* v1, v2, …: numbers for numeric keys (each the shortest text that reads back as it, so
 * 1e3 is 1000), words for enum keys. */
static gs_status expand_list(plan_axis *ax, const char *raw, const char *s, size_t max_jobs, char *err,
                             size_t errlen)
{
    const char *name = ax->key->name;
    char num[NUMTEXT_MAX];
    gs_status st;
    size_t n = 1;
    for (const char *c = s; *c; c++) n += *c == ',';
    if ((st = alloc_values(ax, n, max_jobs, err, errlen)) != GS_OK) return st;
    const char *p = s;
    for (size_t i = 0; i < n; i++) {
        const char *c = strchr(p, ',');
        size_t len = c ? (size_t)(c - p) : strlen(p);
        char tok[128];
        trim_copy(p, len, tok, sizeof tok);
        if (!tok[0]) return gs_fail(err, errlen, GS_ERR_INPUT, "%s: '%s': empty list item %zu", name, raw, i + 1);
        double v;
        if (ax->key->type == KEY_REAL || ax->key->type == KEY_INT) {
            if (parse_real(tok, &v))
                return gs_fail(err, errlen, GS_ERR_INPUT, "%s: '%s' is not a number", name, tok);
            numtext_exact(v, num);
            if ((st = add_value(ax, i, num, err, errlen)) != GS_OK) return st;
        } else if ((st = add_value(ax, i, tok, err, errlen)) != GS_OK) {
            return st;
        }
        p = c ? c + 1 : p + len;
    }
    return GS_OK;
}

/* Expand one axis's text into its values ("KEY: what is wrong" on failure). */
static gs_status expand_axis(plan_axis *ax, const char *raw, size_t max_jobs, char *err, size_t errlen)
{
    const char *s = trim_left(raw);
    const int is_lin = !strncmp(s, "lin(", 4), is_log = !strncmp(s, "log(", 4);
    if (is_lin || is_log) return expand_spaced(ax, raw, s, is_log, max_jobs, err, errlen);
    if (strchr(s, ':')) return expand_range(ax, raw, s, max_jobs, err, errlen);
    return expand_list(ax, raw, s, max_jobs, err, errlen);
}

static int cmp_size(const void *a, const void *b)
{
    size_t x = *(const size_t *)a, y = *(const size_t *)b;
    return x < y ? -1 : x > y;
}

static gs_status parse_keep(loader *L, char *err, size_t errlen)
{
    sweep_plan *s = L->s;
    const char *p = L->keep_raw;
    size_t n = 1;
    for (const char *c = p; *c; c++) n += *c == ',';
    s->keep = calloc(n, sizeof *s->keep);
    if (!s->keep) return gs_fail(err, errlen, GS_ERR_NOMEM, "keep_timeseries: out of memory");
    for (size_t i = 0; i < n; i++) {
        const char *c = strchr(p, ',');
        size_t len = c ? (size_t)(c - p) : strlen(p);
        char tok[128];
        trim_copy(p, len, tok, sizeof tok);
        uint64_t v;
        const numtext_result r = numtext_whole(tok, 0, s->n_jobs - 1, &v);
        if (r == NUMTEXT_ABOVE)
            return gs_fail(err, errlen, GS_ERR_INPUT, "%s:%d: keep_timeseries: job %s does not exist (jobs 0–%zu)",
                           s->path, L->keep_line, tok, s->n_jobs - 1);
        if (r != NUMTEXT_OK)
            return gs_fail(err, errlen, GS_ERR_INPUT, "%s:%d: keep_timeseries: '%s' is not a job id", s->path,
                           L->keep_line, tok);
        s->keep[s->n_keep++] = (size_t)v;
        p = c ? c + 1 : p + len;
    }
    qsort(s->keep, s->n_keep, sizeof *s->keep, cmp_size);
    size_t m = 0;
    for (size_t i = 0; i < s->n_keep; i++)
        if (m == 0 || s->keep[m - 1] != s->keep[i]) s->keep[m++] = s->keep[i];
    s->n_keep = m;
    return GS_OK;
}

static gs_status expand(const char *path, char *text, size_t len, size_t max_jobs, sweep_plan *s, char *err,
                        size_t errlen);

static size_t key_index(const config_key *k)
{
    for (size_t i = 0; i < config_key_count(); i++)
        if (config_key_at(i) == k) return i;
    return 0;
}

gs_status plan_load(const char *path, size_t max_jobs, sweep_plan *s, char *err, size_t errlen)
{
    memset(s, 0, sizeof *s);
    char *text;
    size_t len;
    gs_status st = spec_read_file(path, &text, &len, err, errlen);
    if (st != GS_OK) return st;
    return expand(path, text, len, max_jobs, s, err, errlen);
}

gs_status plan_parse(const char *path, const char *text, size_t len, size_t max_jobs, sweep_plan *s, char *err,
                     size_t errlen)
{
    memset(s, 0, sizeof *s);
    char *copy = malloc(len + 1);
    if (!copy) return gs_fail(err, errlen, GS_ERR_NOMEM, "%s: out of memory", path);
    memcpy(copy, text, len);
    copy[len] = '\0';
    return expand(path, copy, len, max_jobs, s, err, errlen);
}

/* An axis value as configured, with its position. */
typedef struct {
    double value;
    size_t i;
} axis_entry;

static int cmp_entry(const void *x, const void *y)
{
    const axis_entry *a = x, *b = y;
    if (a->value != b->value) return a->value < b->value ? -1 : 1;
    return a->i < b->i ? -1 : a->i > b->i;
}

/* Item i of a list axis as written ("1e3"), or the axis's value i for a range. */
static void written_value(const plan_axis *ax, const char *raw, size_t i, char *buf, size_t n)
{
    const char *p = trim_left(raw);
    if (strncmp(p, "lin(", 4) && strncmp(p, "log(", 4) && !strchr(p, ':')) {
        for (size_t k = 0; k < i && p; k++) p = strchr(p, ',') ? strchr(p, ',') + 1 : NULL;
        if (p) {
            trim_copy(p, strchr(p, ',') ? (size_t)(strchr(p, ',') - p) : strlen(p), buf, n);
            return;
        }
    }
    snprintf(buf, n, "%s", ax->values[i]);
}

/* Two values of an axis that configure the same job (1000, 1e3, 1000.0; true, 1): refused,
 * each value is one job's. */
static gs_status refuse_repeats(const plan_axis *ax, const char *raw, const gs_config *base, char *err,
                                size_t errlen)
{
    axis_entry *e = malloc(ax->n * sizeof *e);
    if (!e) return gs_fail(err, errlen, GS_ERR_NOMEM, "%s: out of memory", ax->key->name);
    for (size_t i = 0; i < ax->n; i++) {
        gs_config c = *base;
        config_set(&c, ax->key->section, ax->key->name, ax->values[i], NULL, 0); /* checked before */
        e[i] = (axis_entry){config_get_stored(&c, ax->key), i};
    }
    qsort(e, ax->n, sizeof *e, cmp_entry);
    gs_status st = GS_OK;
    for (size_t k = 1; k < ax->n && st == GS_OK; k++) {
        if (e[k].value != e[k - 1].value) continue;
        char first[128], again[128];
        written_value(ax, raw, e[k - 1].i, first, sizeof first);
        written_value(ax, raw, e[k].i, again, sizeof again);
        st = gs_fail(err, errlen, GS_ERR_INPUT,
                     "%s: value %zu ('%s') is value %zu ('%s') again: an axis lists each value once", ax->key->name,
                     e[k].i + 1, again, e[k - 1].i + 1, first);
    }
    free(e);
    return st;
}

/* The axes' values, each checked alone through config_set, none twice; a cross-key error
 * about an axis key then points at its axis line. */
static gs_status expand_axes(loader *L, const char *path, size_t max_jobs, char *err, size_t errlen)
{
    sweep_plan *s = L->s;
    char msg[512];
    gs_status st;
    for (int a = 0; a < s->n_axes; a++) {
        plan_axis *ax = &s->axes[a];
        if ((st = expand_axis(ax, L->raw[a].p, max_jobs, msg, sizeof msg)) != GS_OK)
            return gs_fail(err, errlen, st, "%s:%d: %s", path, ax->line, msg);
        for (size_t i = 0; i < ax->n; i++) {
            gs_config c = s->base;
            if ((st = config_set(&c, ax->key->section, ax->key->name, ax->values[i], msg, sizeof msg)) != GS_OK)
                return gs_fail(err, errlen, st, "%s:%d: %s", path, ax->line, msg);
        }
        /* with mode = zip an axis may repeat a value (800, 800 beside torques 50, 90): there
         * the jobs, not the values, must differ, which refuse_zip_repeats checks */
        if (s->mode != PLAN_ZIP && (st = refuse_repeats(ax, L->raw[a].p, &s->base, msg, sizeof msg)) != GS_OK)
            return gs_fail(err, errlen, st, "%s:%d: %s", path, ax->line, msg);
        size_t ki = key_index(ax->key);
        /* a key of [model] or [run] that is also an axis: the axis would win unseen */
        if (ki < SPEC_MAX_KEYS && s->origin.line[ki] > 0)
            return gs_fail(err, errlen, GS_ERR_INPUT,
                           "%s:%d: %s: set in [%s] at line %d and swept here in [sweep]; the axis would override "
                           "line %d: keep one of the two", path, ax->line, ax->key->name, ax->key->section,
                           s->origin.line[ki], s->origin.line[ki]);
        if (ki < SPEC_MAX_KEYS) {
            s->origin.line[ki] = ax->line;
            s->origin.option[ki] = NULL;
        }
    }
    return GS_OK;
}

/* [basins]: every point becomes n_starts jobs (plan.h). */
static gs_status count_starts(sweep_plan *s, const char *path, size_t max_jobs, char *err, size_t errlen)
{
    gs_status st = basins_finish(&s->basins, path, max_jobs, err, errlen);
    if (st != GS_OK) return st;
    s->n_points = s->n_jobs;
    const basins_spec *b = &s->basins;
    if ((double)s->n_points * (double)b->n_starts > (double)max_jobs)
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "%s:%d: [basins]: %zu sweep points × %zu starts = %.0f jobs, more than --max-jobs = %zu", path,
                       b->grid_line ? b->grid_line : b->random_line, s->n_points, b->n_starts,
                       (double)s->n_points * (double)b->n_starts, max_jobs);
    s->n_jobs = s->n_points * b->n_starts;
    if (b->kind != BASINS_NONE && s->base.run.continuation != CONTINUATION_NONE) {
        char msg[400], located[600];
        snprintf(msg, sizeof msg,
                 "continuation: [basins] (line %d) starts every job from a state of its own, while continuation "
                 "starts it from the previous job's final state; use continuation = none with [basins]",
                 b->first_line);
        spec_locate(&s->origin, msg, located, sizeof located);
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s", located);
    }
    return GS_OK;
}

/* mode = zip: job i sets value i of every axis; two jobs with every stored value alike would
 * be one job run twice, and are refused. */
typedef struct {
    const double *v; /* n stored values, one per axis */
    int n;
    size_t i;
} zip_entry;

static int cmp_zip(const void *x, const void *y)
{
    const zip_entry *a = x, *b = y;
    for (int k = 0; k < a->n; k++)
        if (a->v[k] != b->v[k]) return a->v[k] < b->v[k] ? -1 : 1;
    return a->i < b->i ? -1 : a->i > b->i;
}

static gs_status refuse_zip_repeats(const sweep_plan *s, const char *path, char *err, size_t errlen)
{
    const size_t n = s->n_jobs;
    const int na = s->n_axes;
    if (na == 0 || n < 2) return GS_OK;
    double *v = malloc(n * (size_t)na * sizeof *v);
    zip_entry *e = malloc(n * sizeof *e);
    if (!v || !e) {
        free(v);
        free(e);
        return gs_fail(err, errlen, GS_ERR_NOMEM, "%s: out of memory", path);
    }
    for (size_t i = 0; i < n; i++) {
        for (int a = 0; a < na; a++) {
            gs_config c = s->base;
            config_set(&c, s->axes[a].key->section, s->axes[a].key->name, s->axes[a].values[i], NULL, 0); /* checked */
            v[i * (size_t)na + (size_t)a] = config_get_stored(&c, s->axes[a].key);
        }
        e[i] = (zip_entry){v + i * (size_t)na, na, i};
    }
    qsort(e, n, sizeof *e, cmp_zip);
    gs_status st = GS_OK;
    for (size_t k = 1; k < n && st == GS_OK; k++) {
        int same = 1;
        for (int a = 0; a < na && same; a++) same = e[k].v[a] == e[k - 1].v[a];
        if (same)
            st = gs_fail(err, errlen, GS_ERR_INPUT,
                         "%s:%d: mode = zip: job %zu sets every axis as job %zu does (%s = %s, ...): each job is "
                         "listed once",
                         path, s->axes[0].line, e[k].i, e[k - 1].i, s->axes[0].key->name, s->axes[0].values[e[k].i]);
    }
    free(e);
    free(v);
    return st;
}

/* The job count, refused before anything is allocated per job. */
static gs_status count_jobs(sweep_plan *s, const char *path, size_t max_jobs, char *err, size_t errlen)
{
    if (s->mode == PLAN_ZIP) {
        for (int a = 1; a < s->n_axes; a++)
            if (s->axes[a].n != s->axes[0].n)
                return gs_fail(err, errlen, GS_ERR_INPUT,
                               "%s:%d: %s: %zu values, but mode = zip needs every axis as long as %s (%zu values, line %d)",
                               path, s->axes[a].line, s->axes[a].key->name, s->axes[a].n, s->axes[0].key->name,
                               s->axes[0].n, s->axes[0].line);
        s->n_jobs = s->n_axes ? s->axes[0].n : 1;
        gs_status st = refuse_zip_repeats(s, path, err, errlen);
        if (st != GS_OK) return st;
    } else {
        double count = 1;
        for (int a = 0; a < s->n_axes; a++) {
            count *= (double)s->axes[a].n;
            if (count > (double)max_jobs)
                return gs_fail(err, errlen, GS_ERR_INPUT,
                               "%s:%d: %s: the sweep expands to %.0f jobs or more, more than --max-jobs = %zu", path,
                               s->axes[a].line, s->axes[a].key->name, count, max_jobs);
        }
        s->n_jobs = (size_t)count;
    }
    if (s->n_jobs == 0) return gs_fail(err, errlen, GS_ERR_INPUT, "%s: the sweep expands to no jobs", path);
    return count_starts(s, path, max_jobs, err, errlen);
}

/* Work units and chains (plan.h); continuation needs an axis to continue along. */
static gs_status units_and_chains(sweep_plan *s, char *err, size_t errlen)
{
    const int cont = s->base.run.continuation;
    s->n_dir = cont == CONTINUATION_BOTH ? 2 : 1;
    s->n_units = s->n_jobs * (size_t)s->n_dir;
    if (cont != CONTINUATION_NONE && s->n_axes == 0) {
        spec_locate(&s->origin, "continuation: needs a [sweep] axis to continue along", err, errlen);
        return GS_ERR_INPUT;
    }
    if (cont == CONTINUATION_NONE)
        s->n_chains = s->n_units;
    else
        s->n_chains = (s->n_jobs / plan_chain_length(s)) * (size_t)s->n_dir;
    return GS_OK;
}

/* Job j whole: its configuration, cross-key checks, and with continuation a window of whole
 * periods, so that the state handed on is at excitation phase zero (MODEL.md §6). */
static gs_status check_job(const sweep_plan *s, size_t j, gs_config *c, char *msg, size_t msglen)
{
    const int cont = s->base.run.continuation;
    gs_status st = plan_config(s, j, c, msg, msglen);
    if (st == GS_OK) st = config_validate(c, msg, msglen);
    if (st == GS_OK && cont != CONTINUATION_NONE && !(c->run.record_periods > 0))
        st = gs_fail(msg, msglen, GS_ERR_INPUT,
                     "continuation: needs record_periods > 0 so that every job ends on a whole number of periods "
                     "(MODEL.md §6)");
    if (st == GS_OK && cont != CONTINUATION_NONE && c->run.record_periods != floor(c->run.record_periods))
        st = gs_fail(msg, msglen, GS_ERR_INPUT,
                     "record_periods: %.10g is not a whole number; continuation hands each job's final state on "
                     "and needs it at excitation phase zero (MODEL.md §6)", c->run.record_periods);
    if (st == GS_OK && cont != CONTINUATION_NONE && c->run.transient == TRANSIENT_FIXED &&
        c->run.transient_periods != floor(c->run.transient_periods))
        st = gs_fail(msg, msglen, GS_ERR_INPUT,
                     "transient_periods: %.10g is not a whole number; continuation hands each job's final state "
                     "on and needs it at excitation phase zero (MODEL.md §6)", c->run.transient_periods);
    return st;
}

/* A job's error located in the spec ("FILE:LINE: KEY: …") and followed by the job's axis
 * values. */
static gs_status job_error(const sweep_plan *s, size_t j, gs_status st, const char *msg, char *err, size_t errlen)
{
    char located[600];
    spec_locate(&s->origin, msg, located, sizeof located);
    gs_fail(err, errlen, st, "%s", located);
    if (s->n_axes) {
        size_t idx[PLAN_MAX_AXES];
        plan_indices(s, j, idx);
        size_t at = strlen(err);
        snprintf(err + at, errlen - at, " (job %zu:", j);
        for (int a = 0; a < s->n_axes; a++) {
            at = strlen(err);
            snprintf(err + at, errlen - at, " %s = %s", s->axes[a].key->name, s->axes[a].values[idx[a]]);
        }
        at = strlen(err);
        snprintf(err + at, errlen - at, ")");
    }
    return st;
}

/* The stroboscopic samples of job c's window: both ends of a window of whole periods
 * (observe.c); (size_t)−1 when its geometry is refused (check_job says why). */
static size_t window_samples(const gs_config *c)
{
    gear_derived d;
    char msg[256];
    if (params_derive(&c->model, &d, msg, sizeof msg) != GS_OK) return (size_t)-1;
    double t_from, t_to;
    run_window(&c->run, &d, &t_from, &t_to);
    return (size_t)floor((t_to - t_from) / run_poincare_period(&c->run, &d) + 1e-9) + 1;
}

size_t plan_fewest_samples(const sweep_plan *s, int shard_k, int shard_n, size_t *job)
{
    size_t fewest = (size_t)-1;
    const size_t len = plan_chain_length(s);
    for (size_t c = 0; c < s->n_chains; c++) {
        if (!plan_chain_in_shard(c, shard_k, shard_n)) continue;
        for (size_t pos = 0; pos < len; pos++) {
            const size_t j = plan_chain_unit(s, c, pos) / (size_t)s->n_dir;
            gs_config cfg;
            char msg[256];
            if (plan_config(s, j, &cfg, msg, sizeof msg) != GS_OK) continue;
            const size_t n = window_samples(&cfg);
            if (n < fewest || (n == fewest && j < *job)) fewest = n, *job = j;
        }
    }
    return fewest;
}

/* Every job checked, and the fewest stroboscopic samples any job's window holds. */
static gs_status check_jobs(sweep_plan *s, const char *path, char *err, size_t errlen)
{
    char msg[512];
    gs_status st;
    s->min_poincare_samples = (size_t)-1;
    for (size_t j = 0; j < s->n_jobs; j++) {
        gs_config c;
        if ((st = check_job(s, j, &c, msg, sizeof msg)) != GS_OK ||
            (plan_keep_timeseries(s, j) && (st = config_check_timeseries(&c, msg, sizeof msg)) != GS_OK))
            return job_error(s, j, st, msg, err, errlen);
        gear_derived d;
        if ((st = params_derive(&c.model, &d, msg, sizeof msg)) != GS_OK)
            return gs_fail(err, errlen, st, "%s: job %zu: %s", path, j, msg);
        const size_t n = window_samples(&c);
        if (n < s->min_poincare_samples) {
            s->min_poincare_samples = n;
            s->min_poincare_job = j;
        }
    }
    return GS_OK;
}

/* Parse and expand text (len bytes, owned by s from here on). */
static gs_status expand(const char *path, char *text, size_t len, size_t max_jobs, sweep_plan *s, char *err,
                        size_t errlen)
{
    loader L = {.s = s, .last_axis = -1, .max_jobs = max_jobs};
    gs_status st;
    /* the bytes parsed are the bytes hashed and copied into the manifest and spec.ini */
    s->text = text;
    s->text_len = len;
    s->hash = plan_hash(text, len);
    if (!(s->path = dup_str(path))) return gs_fail(err, errlen, GS_ERR_NOMEM, "out of memory");
    config_defaults_sweep(&s->base);
    basins_init(&s->basins);
    /* s->path, not path: s->origin keeps the pointer, and a caller's buffer may be reused */
    if ((st = spec_parse(s->path, text, len, &s->base, &s->origin, on_section, &L, err, errlen)) == GS_OK &&
        (st = expand_axes(&L, path, max_jobs, err, errlen)) == GS_OK &&
        (st = count_jobs(s, path, max_jobs, err, errlen)) == GS_OK && (st = units_and_chains(s, err, errlen)) == GS_OK &&
        (!L.keep_raw || (st = parse_keep(&L, err, errlen)) == GS_OK))
        st = check_jobs(s, path, err, errlen);
    for (int a = 0; a < PLAN_MAX_AXES; a++) free(L.raw[a].p);
    free(L.keep_raw);
    return st;
}

void plan_free(sweep_plan *s)
{
    for (int a = 0; a < s->n_axes; a++) {
        for (size_t i = 0; s->axes[a].values && i < s->axes[a].n; i++) free(s->axes[a].values[i]);
        free(s->axes[a].values);
    }
    free(s->keep);
    free(s->text);
    free(s->path);
    memset(s, 0, sizeof *s);
}

const double *plan_unit_start(const sweep_plan *s, size_t unit, const double *handed, double own[BASINS_STATE])
{
    if (s->basins.kind == BASINS_NONE) return handed;
    const size_t job = unit / (size_t)s->n_dir;
    basins_start_state(&s->basins, plan_point(s, job), plan_start(s, job), own);
    return own;
}

void plan_indices(const sweep_plan *s, size_t job, size_t *idx)
{
    job = plan_point(s, job);
    if (s->mode == PLAN_ZIP) {
        for (int a = 0; a < s->n_axes; a++) idx[a] = job;
        return;
    }
    for (int a = s->n_axes - 1; a >= 0; a--) {
        idx[a] = job % s->axes[a].n;
        job /= s->axes[a].n;
    }
}

gs_status plan_config(const sweep_plan *s, size_t job, gs_config *cfg, char *err, size_t errlen)
{
    size_t idx[PLAN_MAX_AXES];
    *cfg = s->base;
    plan_indices(s, job, idx);
    for (int a = 0; a < s->n_axes; a++) {
        const plan_axis *ax = &s->axes[a];
        gs_status st = config_set(cfg, ax->key->section, ax->key->name, ax->values[idx[a]], err, errlen);
        if (st != GS_OK) return st;
    }
    return GS_OK;
}

size_t plan_chain_length(const sweep_plan *s)
{
    if (s->base.run.continuation == CONTINUATION_NONE || s->n_axes == 0) return 1;
    return s->mode == PLAN_ZIP ? s->n_jobs : s->axes[0].n;
}

/* Direction of a chain: 1 when it runs down the first axis. */
static int chain_down(const sweep_plan *s, size_t c)
{
    int cont = s->base.run.continuation;
    return cont == CONTINUATION_DOWN || (cont == CONTINUATION_BOTH && c % 2 == 1);
}

size_t plan_chain_unit(const sweep_plan *s, size_t c, size_t pos)
{
    if (s->base.run.continuation == CONTINUATION_NONE) return c;
    const size_t len = plan_chain_length(s), groups = s->n_jobs / len;
    const size_t dir = c % (size_t)s->n_dir, g = c / (size_t)s->n_dir;
    const size_t i0 = chain_down(s, c) ? len - 1 - pos : pos;
    const size_t job = i0 * groups + g; /* first axis slowest: its index is the leading digit */
    return job * (size_t)s->n_dir + dir;
}

size_t plan_unit_chain(const sweep_plan *s, size_t unit)
{
    if (s->base.run.continuation == CONTINUATION_NONE) return unit;
    const size_t groups = s->n_jobs / plan_chain_length(s);
    const size_t job = unit / (size_t)s->n_dir, dir = unit % (size_t)s->n_dir;
    return (job % groups) * (size_t)s->n_dir + dir;
}

int plan_keep_timeseries(const sweep_plan *s, size_t job)
{
    size_t lo = 0, hi = s->n_keep;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (s->keep[mid] == job) return 1;
        if (s->keep[mid] < job) lo = mid + 1; else hi = mid;
    }
    return 0;
}
