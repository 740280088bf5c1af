/* observe.h — sampling and statistics over the recording window (MODEL.md §8).
 *
 * An observer is fed the integration segment by segment (its observe_segment matches
 * integ_segment_fn) and evaluates the continuous solution itself: time-means by 3-point
 * Gauss–Legendre quadrature on every step, extrema of displacements at the roots of their
 * velocities (not at output samples), uniform output samples for time histories and
 * spectra, and stroboscopic (Poincaré) samples once per chosen period.
 */
#ifndef GS_OBSERVE_H
#define GS_OBSERVE_H

#include <stddef.h>

#include "integ.h"
#include "model.h"

/* Channels: the five coordinates, δ_y, then their velocities. */
enum {
    OBS_YP, OBS_ZP, OBS_YG, OBS_ZG, OBS_X, OBS_DELTA_Y,
    OBS_V_YP, OBS_V_ZP, OBS_V_YG, OBS_V_ZG, OBS_V_X, OBS_V_DELTA_Y,
    OBS_COUNT,
    OBS_DISPLACEMENTS = 6  /* the first six: reported in μm in summaries */
};
extern const char *const observe_channel_names[OBS_COUNT];

/* Time-history columns: t, the 10 states, δ_y, F_y. */
enum { OBS_TS_COLS = 1 + MODEL_NSTATE + 2 };
/* Poincaré columns: t, the 10 states, δ_y. */
enum { OBS_PC_COLS = 1 + MODEL_NSTATE + 1 };
/* The names of the time-history columns; a Poincaré row's are the first OBS_PC_COLS of them. */
extern const char *const observe_ts_names[OBS_TS_COLS];

typedef struct { double mean, min, max, p2p, rms; } obs_stat;

typedef enum { REGIME_NO_BACKLASH, REGIME_NO_IMPACT, REGIME_SINGLE_SIDED, REGIME_DOUBLE_SIDED } contact_regime;
const char *observe_regime_name(contact_regime r);

typedef struct {
    double t_from, t_to;
    obs_stat stat[OBS_COUNT];   /* SI */
    double F_y_max;             /* N */
    double force_ratio;         /* max F_y / (T_at / r_p); NaN when T_at = 0 */
    contact_regime regime;
} obs_result;

typedef struct {
    const gear_model *m;
    double t_from, t_to;
    /* uniform samples (time history), owned */
    double sample_dt;
    size_t n_samples, cap_samples, next_sample;
    double *samples;            /* n_samples × OBS_TS_COLS */
    /* stroboscopic samples, owned */
    double poincare_period;
    size_t n_poincare, cap_poincare, next_poincare;
    double *poincare;           /* n_poincare × OBS_PC_COLS */
    /* accumulators */
    double sum[OBS_COUNT], sumsq[OBS_COUNT], min[OBS_COUNT], max[OBS_COUNT];
    double F_y_max;
    double covered;             /* seconds of the window seen */
    /* channels at the end of the last segment folded in (the next one's start) */
    int have_end;
    double end_t, end_ch[OBS_COUNT], end_F_y, end_sin, end_cos;
    int force_max_at_end;       /* its largest force sample was at its end */
} observer;

/* samples_per_period: uniform samples per mesh period in the window (0: none).
 * poincare_period: stroboscopic period in s (0: none). */
gs_status observe_init(observer *o, const gear_model *m, double t_from, double t_to,
                       int samples_per_period, double poincare_period, char *err, size_t errlen);
void observe_free(observer *o);

/* integ_segment_fn: fold one segment [t0, t1] of the solution in. */
int observe_segment(void *ctx, const integ_workspace *ws, double t0, double t1, const double *s1);

/* Statistics of the window so far. */
void observe_result(const observer *o, obs_result *r);

/* δ_y, F_y and the 12 channels at one state (used by the observer and the sweep). */
void observe_channels(const gear_model *m, double t, const double *s, double *ch, double *F_y);

#endif
