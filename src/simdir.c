/* simdir.c — the files of a `gearsweep sim` directory (include/simdir.h). */
#include "simdir.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "observe.h"
#include "spectrum.h"
#include "store.h"
#include "summary.h"
#include "sweepdir.h"

/* summary.csv: one row, job 0 with sim's columns; for `sim --job`, the sweep's key
 * columns and summary columns (a row of the sweep's summary.csv). */
static gs_status write_summary(const char *dir, const job_output *job, const sweep_plan *plan, size_t unit, char *err,
                               size_t errlen)
{
    char path[4096];
    gs_status st;
    store_file f;
    snprintf(path, sizeof path, "%s/summary.csv", dir);
    if ((st = store_open(&f, path, err, errlen)) != GS_OK) return st;
    const summary_kind kind = plan ? SUMMARY_SWEEP : SUMMARY_SIM;
    size_t row_len;
    const int lyap_k = plan ? plan->base.run.lyapunov : 0;
    char *row = summary_row(job, kind, lyap_k, &row_len);
    if (!row) {
        store_abort(&f);
        return gs_fail(err, errlen, GS_ERR_NOMEM, "summary row: out of memory");
    }
    if (plan) sweepdir_key_header(f.fp, plan); else fputs("job", f.fp);
    fputc(',', f.fp);
    summary_header(f.fp, kind, lyap_k);
    fputc('\n', f.fp);
    if (plan) sweepdir_key_columns(f.fp, plan, unit); else fputc('0', f.fp);
    fprintf(f.fp, ",%s\n", row);
    free(row);
    return store_commit(&f, err, errlen);
}

gs_status simdir_write(const char *dir, const job_output *job, const sweep_plan *plan, size_t unit, int csv,
                       double *dominant_order, char *err, size_t errlen)
{
    char path[4096];
    gs_status st;
    if ((st = write_summary(dir, job, plan, unit, err, errlen)) != GS_OK) return st;

    const observer *o = &job->observer;
    snprintf(path, sizeof path, "%s/timeseries.npy", dir);
    if ((st = store_npy_write(path, o->samples, o->n_samples, OBS_TS_COLS, err, errlen)) != GS_OK) return st;
    if (csv) {
        char ts_header[256];
        size_t at = 0;
        for (int c = 0; c < OBS_TS_COLS; c++)
            at += (size_t)snprintf(ts_header + at, sizeof ts_header - at, "%s%s", c ? "," : "", observe_ts_names[c]);
        snprintf(path, sizeof path, "%s/timeseries.csv", dir);
        if ((st = store_csv_matrix(path, ts_header, o->samples, o->n_samples, OBS_TS_COLS, err, errlen)) != GS_OK)
            return st;
    }

    /* spectrum.csv: y_p z_p y_g z_g x delta_y in μm, orders of the mesh frequency */
    *dominant_order = NAN;
    if (o->n_samples >= 2) {
        static const int cols[6] = {1 + Q_YP, 1 + Q_ZP, 1 + Q_YG, 1 + Q_ZG, 1 + Q_X, 1 + MODEL_NSTATE};
        double *table;
        size_t rows;
        const double f_mesh = job->model.d.omega_m / (2 * M_PI);
        if ((st = spectrum_table(o->samples, o->n_samples, OBS_TS_COLS, cols, 6, o->sample_dt, f_mesh, 1e6, &table,
                                 &rows, dominant_order, err, errlen)) != GS_OK)
            return st;
        snprintf(path, sizeof path, "%s/spectrum.csv", dir);
        st = store_csv_matrix(path, "freq_hz,order,y_p_um,z_p_um,y_g_um,z_g_um,x_um,delta_y_um", table, rows, 8, err,
                              errlen);
        free(table);
        if (st != GS_OK) return st;
    }
    return GS_OK;
}
