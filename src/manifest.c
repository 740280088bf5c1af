/* manifest.c — DIR/manifest.json (manifest.h): JSON written by hand, the few strings escaped. */
#include "manifest.h"

#include <stdio.h>
#include <string.h>

#include "observe.h"
#include "store.h"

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

gs_status manifest_write(const char *dir, const sweep_plan *s, int shard_k, int shard_n, const char *version,
                         const char *command_line, char *err, size_t errlen)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/manifest.json", dir);
    store_file f;
    gs_status st = store_open(&f, path, err, errlen);
    if (st != GS_OK) return st;
    FILE *fp = f.fp;
    static const char *const cont_names[] = {"none", "up", "down", "both"};
    fprintf(fp, "{\n  \"program\": \"gearsweep\",\n  \"version\": ");
    json_cstr(fp, version);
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
