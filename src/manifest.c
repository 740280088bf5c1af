/* manifest.c — DIR/manifest.json (manifest.h): JSON written by hand, the few strings escaped. */
#include "manifest.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "model.h"
#include "numtext.h"
#include "observe.h"
#include "store.h"
#include "sundials_info.h"

static void json_string(FILE *fp, const char *s, size_t n)
{
    fputc('"', fp);
    for (size_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)s[i];
        if (c == '"' || c == '\\')
            fprintf(fp, "\\%c", c);
        else if (c == '\n')
            fputs("\\n", fp);
        else if (c == '\t')
            fputs("\\t", fp);
        else if (c == '\r')
            fputs("\\r", fp);
        else if (c < 0x20)
            fprintf(fp, "\\u%04x", c);
        else
            fputc(c, fp);
    }
    fputc('"', fp);
}

static void json_cstr(FILE *fp, const char *s) { json_string(fp, s ? s : "", s ? strlen(s) : 0); }

/* "sundials": the SUNDIALS this process runs on (sundials_info.h), after "version": a result
 * records which build produced it. */
static void write_sundials(FILE *fp)
{
    sundials_info si;
    sundials_info_get(&si);
    fputs(",\n  \"sundials\": {\"version\": ", fp);
    json_cstr(fp, si.version);
    fputs(", \"library\": ", fp);
    json_cstr(fp, si.library);
    fputs(", \"origin\": ", fp);
    json_cstr(fp, si.origin);
    fputs(", \"cflags\": ", fp);
    json_cstr(fp, si.linked ? si.cflags : "unknown");
    fprintf(fp, ", \"loaded_is_linked\": %s}", si.linked ? "true" : "false");
}

void manifest_json_string(FILE *fp, const char *s) { json_cstr(fp, s); }

/* The expanded axes: name, section, unit, line and values (numbers bare, words quoted). */
static void write_axes(FILE *fp, const sweep_plan *s)
{
    for (int a = 0; a < s->n_axes; a++) {
        const plan_axis *ax = &s->axes[a];
        const int numeric = ax->key->type == KEY_REAL || ax->key->type == KEY_INT;
        fprintf(fp, "%s\n    {\"name\": \"%s\", \"section\": \"%s\", \"unit\": ", a ? "," : "", ax->key->name,
                ax->key->section);
        json_cstr(fp, ax->key->unit);
        fprintf(fp, ", \"line\": %d, \"count\": %zu, \"values\": [", ax->line, ax->n);
        for (size_t i = 0; i < ax->n; i++) {
            if (i) fputs(", ", fp);
            if (numeric)
                fputs(ax->values[i], fp);
            else
                json_cstr(fp, ax->values[i]);
        }
        fputs("]}", fp);
    }
}

/* DIR/manifest.json, opened crash-safe (store.h): it appears whole or not at all. */
static gs_status open_manifest(const char *dir, store_file *f, char *err, size_t errlen)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/manifest.json", dir);
    return store_open(f, path, err, errlen);
}

gs_status manifest_write(const char *dir, const sweep_plan *s, int shard_k, int shard_n, const char *version,
                         const char *command_line, char *err, size_t errlen)
{
    store_file f;
    gs_status st = open_manifest(dir, &f, err, errlen);
    if (st != GS_OK) return st;
    FILE *fp = f.fp;
    static const char *const cont_names[] = {"none", "up", "down", "both"};
    fprintf(fp, "{\n  \"program\": \"gearsweep\",\n  \"version\": ");
    json_cstr(fp, version);
    write_sundials(fp);
    fprintf(fp, ",\n  \"command_line\": ");
    json_cstr(fp, command_line);
    fprintf(fp, ",\n  \"spec_path\": ");
    json_cstr(fp, s->path);
    fprintf(fp, ",\n  \"spec_hash\": \"fnv1a64:%016llx\",\n  \"spec\": ", (unsigned long long)s->hash);
    json_string(fp, s->text, s->text_len);
    fprintf(fp, ",\n  \"mode\": \"%s\",\n  \"continuation\": \"%s\",\n", s->mode == PLAN_ZIP ? "zip" : "grid",
            cont_names[s->base.run.continuation]);
    fprintf(fp, "  \"n_jobs\": %zu,\n  \"n_units\": %zu,\n  \"shard\": \"%d/%d\",\n  \"axes\": [", s->n_jobs,
            s->n_units, shard_k, shard_n);
    write_axes(fp, s);
    fprintf(fp, "%s],\n  \"keep_timeseries\": [", s->n_axes ? "\n  " : "");
    for (size_t i = 0; i < s->n_keep; i++) fprintf(fp, "%s%zu", i ? ", " : "", s->keep[i]);
    fprintf(fp, "],\n  \"poincare_columns\": [\"job\", \"k\", \"t\"");
    for (int c = 1; c < OBS_PC_COLS; c++) fprintf(fp, ", \"%s\"", observe_ts_names[c]);
    fprintf(fp, "%s]\n}\n", s->n_dir == 2 ? ", \"direction\"" : "");
    return store_commit(&f, err, errlen);
}

int manifest_spec_hash(const char *dir, unsigned long long *hash)
{
    char path[4096], buf[65536];
    snprintf(path, sizeof path, "%s/manifest.json", dir);
    FILE *fp = fopen(path, "rb");
    if (!fp) return -1;
    size_t n = fread(buf, 1, sizeof buf - 1, fp);
    fclose(fp);
    buf[n] = '\0';
    const char *key = "\"spec_hash\": \"fnv1a64:";
    const char *p = strstr(buf, key);
    if (!p) return -1;
    return sscanf(p + strlen(key), "%16llx", hash) == 1 ? 0 : -1;
}

/* One key's value as JSON: numbers bare (null when not finite), words quoted. */
void manifest_json_value(FILE *fp, const gs_config *cfg, const config_key *k)
{
    char val[64];
    config_format(cfg, k, val, sizeof val);
    if (k->type == KEY_ENUM)
        json_cstr(fp, val);
    else if (k->type == KEY_BOOL)
        fputs(val, fp); /* true or false */
    else if (!isfinite(config_get_user(cfg, k)))
        fputs("null", fp);
    else
        fputs(val, fp);
}

/* "parameters": {"model": {…}, "run": {…}, "hbm": {…}, "shoot": {…}}, every key in table
 * order. */
static void write_parameters(FILE *fp, const gs_config *cfg)
{
    const char *const *sections = config_sections;
    fputs("  \"parameters\": {", fp);
    for (int sec = 0; sections[sec]; sec++) {
        fprintf(fp, "%s\n    \"%s\": {", sec ? "," : "", sections[sec]);
        int first = 1;
        for (size_t i = 0; i < config_key_count(); i++) {
            const config_key *k = config_key_at(i);
            if (strcmp(k->section, sections[sec])) continue;
            fprintf(fp, "%s\"%s\": ", first ? "" : ", ", k->name);
            manifest_json_value(fp, cfg, k);
            first = 0;
        }
        fputs("}", fp);
    }
    fputs("\n  }\n", fp);
}

gs_status manifest_write_config(const char *dir, const manifest_info *mi, const gs_config *cfg,
                                const spec_origin *origin, char *err, size_t errlen)
{
    store_file f;
    gs_status st = open_manifest(dir, &f, err, errlen);
    if (st != GS_OK) return st;
    FILE *fp = f.fp;
    fputs("{\n  \"program\": \"gearsweep\",\n  \"version\": ", fp);
    json_cstr(fp, mi->version);
    write_sundials(fp);
    fputs(",\n  \"command\": ", fp);
    json_cstr(fp, mi->command);
    fputs(",\n  \"command_line\": ", fp);
    json_cstr(fp, mi->command_line);
    fputs(",\n  \"spec_path\": ", fp);
    if (mi->spec_path) json_cstr(fp, mi->spec_path); else fputs("null", fp);
    if (mi->spec_text) {
        fprintf(fp, ",\n  \"spec_hash\": \"fnv1a64:%016llx\",\n  \"spec\": ",
                (unsigned long long)plan_hash(mi->spec_text, mi->spec_len));
        json_string(fp, mi->spec_text, mi->spec_len);
    }
    fputs(",\n  \"set\": [", fp);
    for (int i = 0; i < mi->n_sets; i++) {
        if (i) fputs(", ", fp);
        json_cstr(fp, mi->sets[i]);
    }
    fputs("],\n", fp);
    if (mi->job >= 0) {
        fprintf(fp, "  \"job\": %ld,\n  \"direction\": ", mi->job);
        if (mi->direction) json_cstr(fp, mi->direction); else fputs("null", fp);
        fputs(",\n  \"start_from\": ", fp);
        if (mi->from) json_cstr(fp, mi->from); else fputs("null", fp);
        fputs(",\n  \"start_state\": ", fp);
        if (mi->start_state) {
            for (int i = 0; i < MODEL_NSTATE; i++) {
                char v[NUMTEXT_MAX];
                numtext_exact(mi->start_state[i], v);
                fprintf(fp, "%s%s", i ? ", " : "[", v);
            }
            fputs("]", fp);
        } else {
            fputs("null", fp);
        }
        fputs(",\n", fp);
    }
    fputs("  \"given\": {", fp);
    int first = 1;
    for (size_t i = 0; i < config_key_count() && i < SPEC_MAX_KEYS; i++) {
        if (!(origin->line[i] > 0 || origin->option[i] != NULL)) continue;
        const config_key *k = config_key_at(i);
        fprintf(fp, "%s\"%s\": ", first ? "" : ", ", k->name);
        manifest_json_value(fp, cfg, k);
        first = 0;
    }
    fputs("},\n", fp);
    write_parameters(fp, cfg);
    fputs("}\n", fp);
    return store_commit(&f, err, errlen);
}

static int dir_has(const char *dir, const char *name)
{
    char path[4096];
    struct stat sb;
    snprintf(path, sizeof path, "%s/%s", dir, name);
    return stat(path, &sb) == 0;
}

void manifest_dir_owner(const char *dir, char *name, size_t n)
{
    name[0] = '\0';
    char path[4096], buf[65536];
    snprintf(path, sizeof path, "%s/manifest.json", dir);
    FILE *fp = fopen(path, "rb");
    if (fp) {
        size_t got = fread(buf, 1, sizeof buf - 1, fp);
        fclose(fp);
        buf[got] = '\0';
        const char *key = "\"command\": \"";
        const char *p = strstr(buf, key);
        if (p) {
            p += strlen(key);
            const size_t len = strcspn(p, "\"");
            snprintf(name, n, "%.*s", (int)(len < 32 ? len : 32), p);
            return;
        }
        snprintf(name, n, "run");
        return;
    }
    if (dir_has(dir, "journal.bin") || dir_has(dir, "spec.ini") || dir_has(dir, "poincare.npy") ||
        dir_has(dir, "run.lock"))
        snprintf(name, n, "run");
    else if (dir_has(dir, "frf.csv") || dir_has(dir, "coeffs.npy"))
        snprintf(name, n, "hbm");
    else if (dir_has(dir, "timeseries.npy") || dir_has(dir, "spectrum.csv"))
        snprintf(name, n, "sim");
    else if (dir_has(dir, "branch.csv") || dir_has(dir, "bifurcation_curves.csv"))
        snprintf(name, n, "shoot");
}

gs_status manifest_prepare_dir(const char *dir, const char *command, int force, char *err, size_t errlen)
{
    char owner[64];
    manifest_dir_owner(dir, owner, sizeof owner);
    if (owner[0] && strcmp(owner, command))
        return gs_fail(err, errlen, GS_ERR_EXISTS,
                       "%s: holds the results of `gearsweep %s`; %s writes only into a new or empty directory "
                       "or one of its own results (--force or not): choose another directory", dir, owner, command);
    gs_status st = store_prepare_dir(dir, force, err, errlen);
    if (st == GS_ERR_EXISTS && owner[0])
        return gs_fail(err, errlen, GS_ERR_EXISTS, "%s: holds results of `gearsweep %s` already; --force overwrites them",
                       dir, command);
    if (st == GS_OK) store_remove_stale(dir);
    return st;
}

void manifest_command_line(int argc, char **argv, char *out, size_t n)
{
    out[0] = '\0';
    for (int i = 0; i < argc; i++) {
        size_t len = strlen(out);
        const int quote = strpbrk(argv[i], " \t'\"") != NULL;
        snprintf(out + len, n - len, "%s%s%s%s", i ? " " : "", quote ? "'" : "", argv[i], quote ? "'" : "");
    }
}
