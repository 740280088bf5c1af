/* job.c — one operating point: integrate through a transient into a recording window,
 * fold the window into an observer (observe.h) and derive the sweep's observables.
 *
 *  1. fixed: the window of run_window, recorded from the start (rest, or s0: MODEL.md §6).
 *  2. auto: the settle detector (settle.h) samples the state once a mesh period.
 *  3. While it is near passing, a candidate window follows from each common period (kept
 *     while a pass awaits confirmation, settle.h).
 *  4. A pass: the window is the candidate if it began in the span found to repeat, else the next.
 *  5. The aperiodic verdict places an aperiodic window at the next common period.
 *  6. lyapunov > 0: a long transient stops at a common period for one λ₁ test.
 *  7. λ₁ > 0 beyond its uncertainty: the aperiodic window after the test; else the transient goes on.
 *  8. Neither by the cap (t_end, up to a common period): the aperiodic window starts there.
 *  9. A window placed apart (window_place_aperiodic) is integrated alone, at aperiodic_rtol.
 * 10. auto: the job ends at the window's end, a whole common period (MODEL.md §6).
 * 11. The window's statistics (MODEL.md §8), period and dominant line of y_p (mesh orders).
 * 12. lyapunov = k: the k largest exponents from the job's end (MODEL.md §11), the verdict.
 * The segment callback only reads the dense solution: it never changes the integration.
 */
#include "job.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dynamics.h"
#include "lyapunov.h"
#include "modes.h"
#include "poincare.h"
#include "settle.h"
#include "spectrum.h"
#include "tolerance.h"

/* Blocks of the aperiodic verdict, in stroboscopic periods (settle.h) */
#define JOB_STALL_PERIODS 4
/* The λ₁ test of a long transient comes after this many of those blocks past t_life */
#define JOB_LYAP_TEST_BLOCKS 4

/* Where the job stands in placing its window; job_segment does what the phase asks. */
typedef enum {
    PHASE_TRANSIENT,            /* auto, before the window: no candidate following */
    PHASE_CANDIDATE,            /* auto, before the window: a candidate follows the solution */
    PHASE_WINDOW,               /* the window is placed and recorded (fixed: from the start) */
    PHASE_APART,                /* an aperiodic window placed apart: stop the transient at its start */
    PHASE_LYAP_TEST,            /* the transient stopped for the λ₁ test */
    PHASE_DONE                  /* auto: the window's end reached, its state kept */
} job_phase;

typedef struct {
    const gear_model *m;
    const job_options *opt;
    observer *obs;
    int auto_mode;
    job_phase phase;
    double win_from, win_to;
    double t_stop;              /* the integration's end if the callback does not stop it */
    double atol[MODEL_NSTATE];  /* the solver's absolute tolerances (tolerance.h) */
    /* y_p samples of the window for the spectrum */
    double yp_dt;
    size_t yp_cap, yp_n;
    double *yp;
    /* transient = auto */
    double T_s, T_c, T_m;       /* stroboscopic, common and mesh period */
    long n_common;              /* mesh periods per common period */
    double win_len;             /* record_periods · T_c */
    double win_len_aperiodic;   /* max(record_periods, aperiodic_periods) · T_c */
    double cap_from;            /* window start if the detector never passes */
    settle_detector *settle;
    double aperiodic_rtol;      /* rtol of the window of a job that does not repeat */
    int loose_window;           /* it is looser than rtol (and the method has a tolerance) */
    double apart_t0;            /* where a window placed apart starts: win_from, or after the λ₁ test
                                 * the end of the test's integration */
    double s_apart[MODEL_NSTATE]; /* the state there */
    /* the λ₁ test of a long transient (lyapunov > 0): at sample lyap_test_k, a common
     * period JOB_LYAP_TEST_BLOCKS blocks past t_life, if neither test has passed by then */
    long lyap_test_k;           /* −1: none (or done) */
    job_phase after_test;       /* the phase a transient the test does not end goes on in */
    double t_test, s_test[MODEL_NSTATE];
    int settled_period;         /* 0 while not settled */
    job_transient_end transient_end;
    const integ_workspace *ws;  /* the current segment, for the detector's state callback */
    double seg_t0;
    double s_end[MODEL_NSTATE]; /* PHASE_DONE: the state at the window's end (dense solution);
                                 * also a candidate's, kept when it ends before a pass */
    int candidate_ended;        /* the candidate window has ended, its end state in s_end */
    char err[256];
} job_ctx;

/* The first whole common period at or after t (1e-9 periods of slack for rounding). */
static double next_common(double t, double T_c)
{
    return ceil(t / T_c - 1e-9) * T_c;
}

/* The dense solution at t, clipped to the segment's start t0 against rounding. */
static int dense_at(job_ctx *c, const integ_workspace *ws, double t0, double t, double *s)
{
    if (integ_dense_state(ws, fmax(t, t0), s) == GS_OK) return 0;
    snprintf(c->err, sizeof c->err, "dense output failed at t = %.9g s", t);
    return -1;
}

/* settle_state_fn: the state at t on the current segment. */
static int settle_state_at(void *ctx, double t, double *s)
{
    job_ctx *c = ctx;
    return dense_at(c, c->ws, c->seg_t0, t, s);
}

/* A candidate window follows the solution from t_from with a fresh observer and fresh
 * spectrum samples, until the detector accepts it (window_search). */
static int window_follow(job_ctx *c, double t_from)
{
    c->win_from = t_from;
    c->win_to = t_from + c->win_len;
    c->yp_n = 0;
    c->candidate_ended = 0;
    c->phase = PHASE_CANDIDATE;
    observe_free(c->obs);
    if (observe_init(c->obs, c->m, c->win_from, c->win_to, c->opt->samples_per_period, c->opt->poincare_period,
                     c->err, sizeof c->err) != GS_OK)
        return -1;
    return 0;
}

/* Place the window at t_from for good. */
static int window_place(job_ctx *c, double t_from)
{
    if (window_follow(c, t_from)) return -1;
    c->phase = PHASE_WINDOW;
    return 0;
}

/* The detector passed at x: keep the candidate if it started inside the span found to
 * repeat (where the run of passes began, settle.h) — the job's window, ended already if the
 * pass came after its end (its end state was kept: the job ends there) — else start the
 * window at the next common period. */
static int window_place_settled(job_ctx *c, const settle_sample *x)
{
    c->settled_period = x->period;
    c->transient_end = JOB_END_SETTLED;
    if (c->phase == PHASE_CANDIDATE && c->win_from >= x->from - 1e-9 * c->T_m) {
        c->phase = c->candidate_ended ? PHASE_DONE : PHASE_WINDOW;
        return 0;
    }
    return window_place(c, next_common(x->t, c->T_c));
}

/* The window of a job that does not repeat, from t_from: aperiodic_periods long, and
 * after the verdict or the λ₁ test integrated apart at aperiodic_rtol when that is looser
 * than rtol (the transient stops at t_from and job_run goes on from there) — a chaotic
 * orbit's statistics, not its one trajectory, are the result, and any integration error
 * grows along it anyway.  The cap's window keeps rtol: a job that reached it was judged
 * neither way, and a slowly converging orbit may still show its period there
 * (tests/test_verdict.c, the slow edge at 750 r/min). */
static int window_place_aperiodic(job_ctx *c, double t_from, job_transient_end why)
{
    c->win_len = c->win_len_aperiodic;
    c->transient_end = why;
    /* after the λ₁ test the transient's integration has stopped: its window always runs apart */
    const int apart = why == JOB_END_LYAPUNOV || (why == JOB_END_VERDICT && c->loose_window);
    if (!apart) return window_place(c, t_from);
    c->phase = PHASE_APART;
    c->apart_t0 = t_from;
    c->win_from = t_from;
    c->win_to = t_from + c->win_len;
    return 0;
}

/* The λ₁ test's sample: keep the state there and stop the transient (job_segment), so that
 * the test integrates from it; a candidate window that starts here was just made, and
 * follows on if the transient goes on. */
static int lyap_test_stop(job_ctx *c, const settle_sample *x)
{
    c->after_test = c->phase;
    c->phase = PHASE_LYAP_TEST;
    c->lyap_test_k = -1;
    c->t_test = x->t;
    return dense_at(c, c->ws, c->seg_t0, x->t, c->s_test);
}

/* transient = auto, before the window: the detector's samples on the segment up to t1,
 * and a new candidate at each common period while the detector is near passing (none
 * through a long aperiodic transient, where observing would be work for nothing). */
static int window_search(job_ctx *c, const integ_workspace *ws, double t0, double t1, const double *s1)
{
    c->ws = ws;
    c->seg_t0 = t0;
    settle_sample x;
    int rc;
    while ((rc = settle_step(c->settle, t1, settle_state_at, c, &x)) > 0) {
        if (x.period > 0) return window_place_settled(c, &x);
        if (x.stalled) return window_place_aperiodic(c, next_common(x.t, c->T_c), JOB_END_VERDICT);
        /* a new candidate at each common period, but not while a pass awaits the samples
         * that must hold it: the candidate that began in its span is the one it keeps */
        if (x.k > 0 && x.k % c->n_common == 0 && !(x.pending && c->phase == PHASE_CANDIDATE)) {
            c->phase = PHASE_TRANSIENT;
            if (x.near && window_follow(c, (double)(x.k / c->n_common) * c->T_c)) return -1;
        }
        if (x.k == c->lyap_test_k) return lyap_test_stop(c, &x);
    }
    if (rc < 0) return -1;
    settle_note(c->settle, s1);
    if (t1 >= c->cap_from) return window_place_aperiodic(c, c->cap_from, JOB_END_CAP);
    return 0;
}

/* The window's uniform y_p samples that fall on [t0, t1]. */
static int take_yp(job_ctx *c, const integ_workspace *ws, double t0, double t1)
{
    double s[MODEL_NSTATE];
    while (c->yp_n < c->yp_cap) {
        const double ts = c->win_from + (double)c->yp_n * c->yp_dt;
        /* the window's end is left out (window_setup_yp); a candidate ends there too */
        if (ts > t1 || ts > c->win_to - 0.5 * c->yp_dt) break;
        if (dense_at(c, ws, t0, ts, s)) return -1;
        c->yp[c->yp_n++] = s[Q_YP];
    }
    return 0;
}

/* An aperiodic window placed to be integrated apart: stop the transient at its start, with
 * the state there. */
static int window_stop_apart(job_ctx *c, const integ_workspace *ws, double t0, double t1)
{
    if (t1 < c->win_from) return 0;
    return dense_at(c, ws, t0, c->win_from, c->s_apart) ? -1 : 1;
}

/* The window, or before it is placed the candidate (clipped to its own start): the
 * observer and the spectrum's samples; auto: the job ends exactly at the window's end (a
 * whole common period), not at the step's — a candidate that ends before the detector
 * passes keeps its end state for that. */
static int window_record(job_ctx *c, const integ_workspace *ws, double t0, double t1, const double *s1)
{
    int rc = observe_segment(c->obs, ws, t0, t1, s1);
    if (rc) {
        if (!c->err[0]) snprintf(c->err, sizeof c->err, "observer failed on [%.9g, %.9g] s", t0, t1);
        return rc;
    }
    if (c->yp && t1 >= c->win_from && take_yp(c, ws, t0, t1)) return -1;
    if (!c->auto_mode || t1 < c->win_to || (c->phase == PHASE_CANDIDATE && c->candidate_ended)) return 0;
    if (integ_dense_state(ws, c->win_to, c->s_end) != GS_OK) {
        snprintf(c->err, sizeof c->err, "dense output failed at t = %.9g s", c->win_to);
        return -1;
    }
    if (c->phase == PHASE_CANDIDATE) {
        c->candidate_ended = 1;
        return 0;
    }
    c->phase = PHASE_DONE;
    return 1;
}

/* integ_segment_fn of the job: before the window is placed the detector may place it (or
 * stop the transient for the λ₁ test); then the segment does what the phase asks. */
static int job_segment(void *ctx, const integ_workspace *ws, double t0, double t1, const double *s1)
{
    job_ctx *c = ctx;
    if ((c->phase == PHASE_TRANSIENT || c->phase == PHASE_CANDIDATE) && window_search(c, ws, t0, t1, s1)) return -1;
    switch (c->phase) {
    case PHASE_TRANSIENT:
        return 0;
    case PHASE_CANDIDATE:
    case PHASE_WINDOW:
        return window_record(c, ws, t0, t1, s1);
    case PHASE_APART:
        return window_stop_apart(c, ws, t0, t1);
    case PHASE_LYAP_TEST:
    case PHASE_DONE:
        return 1;
    }
    return -1;
}

/* transient = auto: the periods, the cap, the detector, and the first candidate window
 * at t = 0 (the window's start is not known yet). */
static gs_status window_setup_auto(job_ctx *c, const run_options *r, const gear_derived *d, const double *s0,
                           char *err, size_t errlen)
{
    if (!(r->record_periods > 0))
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "record_periods: transient = auto needs the window in common periods (record_periods > 0)");
    settle_params sp = {.T_m = d->mesh_period, .rel_tol = r->settle_tol};
    c->T_s = run_poincare_period(r, d);
    c->T_c = d->common_period;
    c->T_m = d->mesh_period;
    /* every stroboscopic period is a whole number of mesh periods (MODEL.md §2) */
    sp.n_sub = (int)lround(c->T_s / c->T_m);
    if (sp.n_sub < 1) sp.n_sub = 1;
    c->n_common = lround(c->T_c / c->T_m);
    if (c->n_common < 1) c->n_common = 1;
    c->win_len = r->record_periods * c->T_c;
    c->win_len_aperiodic = fmax(r->record_periods, r->aperiodic_periods) * c->T_c;
    c->cap_from = next_common(r->t_end, c->T_c);
    sp.t_last = c->cap_from;
    c->aperiodic_rtol = r->aperiodic_rtol > 0 ? fmax(r->rtol, r->aperiodic_rtol) : r->rtol;
    c->loose_window = c->aperiodic_rtol > r->rtol && r->method != METHOD_RK4;
    /* the aperiodic verdict: blocks of JOB_STALL_PERIODS stroboscopic periods after the
     * life of a start transient at the slowest linear decay rate (MODEL.md §9) */
    linear_modes lm;
    gs_status st = modes_linear(c->m, &lm, err, errlen);
    if (st != GS_OK) return st;
    double sigma = INFINITY;
    for (int i = 0; i < lm.n; i++) sigma = fmin(sigma, lm.zeta[i] * 2.0 * M_PI * lm.freq_hz[i]);
    sp.t_life = settle_transient_life(sigma, r->settle_tol);
    sp.stall_block = JOB_STALL_PERIODS * (long)sp.n_sub;
    c->lyap_test_k = -1;
    if (r->lyapunov > 0 && isfinite(sp.t_life)) {
        const double t_test = next_common(sp.t_life + JOB_LYAP_TEST_BLOCKS * JOB_STALL_PERIODS * c->T_s, c->T_c);
        if (t_test < c->cap_from) c->lyap_test_k = lround(t_test / c->T_m);
    }
    /* no test before the first common period at or after settle_min_periods
     * stroboscopic periods: every candidate the detector can accept starts there or later */
    sp.k_min = lround(next_common(r->settle_min_periods * c->T_s, c->T_c) / c->T_m);
    memcpy(sp.atol, c->atol, sizeof sp.atol);
    c->settle = settle_create(&sp, s0 ? s0 : (const double[MODEL_NSTATE]){0});
    if (!c->settle) return gs_fail(err, errlen, GS_ERR_NOMEM, "job: out of memory");
    c->win_from = 0.0;
    c->win_to = c->win_len;
    c->t_stop = c->cap_from + c->win_len_aperiodic;
    c->phase = PHASE_CANDIDATE;
    return GS_OK;
}

/* transient = fixed: the window of run_window, recorded from the start. */
static void window_setup_fixed(job_ctx *c, const run_options *r, const gear_derived *d)
{
    run_window(r, d, &c->win_from, &c->win_to);
    c->t_stop = c->win_to;
    c->phase = PHASE_WINDOW;
}

/* y_p at the run's samples_per_period per mesh period, for f_dom_order only, unless the
 * observer keeps a time history anyway (then its samples serve); the window's end is
 * left out so that a window of whole periods is exactly periodic. */
static gs_status window_setup_yp(job_ctx *c, const run_options *r, const gear_derived *d, char *err, size_t errlen)
{
    c->yp_dt = d->mesh_period / (r->samples_per_period > 0 ? r->samples_per_period : 64);
    /* auto: room for the longest window the job may place */
    const double span = c->auto_mode ? fmax(c->win_len, c->win_len_aperiodic) : c->win_to - c->win_from;
    double n_yp = floor(span / c->yp_dt + 1e-9);
    /* keep it cheap: at most 2^20 samples (coarser sampling on very long windows) */
    if (n_yp > 1048576.0) {
        c->yp_dt *= ceil(n_yp / 1048576.0);
        n_yp = floor(span / c->yp_dt + 1e-9);
    }
    c->yp_cap = (n_yp > 0 && c->opt->samples_per_period <= 0) ? (size_t)n_yp : 0;
    if (c->yp_cap > 0 && !(c->yp = malloc(c->yp_cap * sizeof *c->yp)))
        return gs_fail(err, errlen, GS_ERR_NOMEM, "y_p samples: out of memory");
    return GS_OK;
}

/* The window (or the first candidate), the observer on it, the spectrum's samples. */
static gs_status window_setup(job_ctx *c, const run_options *r, const double *s0, job_output *out)
{
    const gear_derived *d = &out->model.d;
    tolerance_absolute(c->m, r, c->atol);
    gs_status st = GS_OK;
    if (c->auto_mode)
        st = window_setup_auto(c, r, d, s0, out->message, sizeof out->message);
    else
        window_setup_fixed(c, r, d);
    if (st != GS_OK) return st;
    out->transient_s = c->win_from;
    st = observe_init(&out->observer, &out->model, c->win_from, c->win_to, c->opt->samples_per_period,
                      c->opt->poincare_period, out->message, sizeof out->message);
    if (st != GS_OK) return st;
    return window_setup_yp(c, r, d, out->message, sizeof out->message);
}

static void add_stats(integ_stats *sum, const integ_stats *s)
{
    sum->steps += s->steps;
    sum->rejected += s->rejected;
    sum->rhs_evals += s->rhs_evals;
    sum->switch_restarts += s->switch_restarts;
    sum->jump_restarts += s->jump_restarts;
}

/* integ_run from (t0, s0) to t_end at the options r with job_segment; the counters add
 * to those of the integrations before. */
static gs_status integrate_from(job_ctx *c, integ_workspace *ws, const run_options *r, double t0, const double *s0,
                                double t_end, job_output *out)
{
    const integ_stats before = out->stats;
    gs_status st = integ_run(ws, &out->model, r, t0, s0, t_end, job_segment, c, out->s_final, &out->t_final,
                             &out->stats, out->message, sizeof out->message);
    add_stats(&out->stats, &before);
    return st;
}

/* The stroboscopic samples of the exponents' integration after the window (the verdict's
 * longer look, dynamics.h): the newest JOB_LOOK_KEEP in a ring. */
enum { JOB_LOOK_KEEP = 96 };
typedef struct {
    double s[JOB_LOOK_KEEP][MODEL_NSTATE];
    size_t n;                 /* taken; the newest min(n, JOB_LOOK_KEEP) are kept */
} job_look;

static void look_take(void *ctx, double t, const double *s)
{
    (void)t;
    job_look *l = ctx;
    memcpy(l->s[l->n++ % JOB_LOOK_KEEP], s, sizeof l->s[0]);
}

/* The λ₁ test of a long transient has said enough once λ₁ is not positive beyond Λ (the
 * transient goes on, its exponents discarded); ctx: the stroboscopic period. */
static int test_decided(void *ctx, double lambda1, double err1)
{
    const double *T = ctx;
    return !(lambda1 > dynamics_lambda_bound(err1, *T));
}

/* The k largest exponents from (t0, s0), averaged over lyapunov_periods stroboscopic periods
 * and lyapunov_min_s at least, on to λ₁'s error target or lyapunov_max_s (lyapunov.h), at
 * their own tolerance (their uncertainty is the spread of block averages, far above the
 * integration error of a looser tolerance than the job's); s_final may be NULL, and so may
 * look (else it receives the integration's stroboscopic samples).  test: the λ₁ test of a
 * long transient, which stops at the minimum unless λ₁ > Λ (test_decided). */
static gs_status job_exponents(const gs_config *cfg, double t0, const double *s0, double *s_final,
                               lyap_result *res, job_look *look, int test, job_output *out)
{
    const run_options *r = &cfg->run;
    double T = run_poincare_period(r, &out->model.d);
    const lyap_gear_options g = {.k = r->lyapunov, .periods = r->lyapunov_periods, .min_s = r->lyapunov_min_s,
                                 .max_s = r->lyapunov_max_s, .err_abs = r->lyapunov_err_abs,
                                 .err_rel = r->lyapunov_err_rel, .strobe = look ? look_take : NULL, .strobe_ctx = look,
                                 .enough = test ? test_decided : NULL, .enough_ctx = &T};
    gs_config lc = *cfg;
    lc.run.rtol = fmax(cfg->run.rtol, cfg->run.lyapunov_rtol);
    char err[256];
    gs_status st = lyapunov_gear(&lc, &g, t0, s0, s_final, res, err, sizeof err);
    if (st != GS_OK) snprintf(out->message, sizeof out->message, "lyapunov: %s", err);
    return st;
}

/* Steps 6–7: the λ₁ test of a long transient, from the state where it stopped.  λ₁
 * positive beyond its uncertainty (the dynamics verdict's bound, dynamics.h): the transient
 * is over — the exponents are the job's, and its aperiodic window starts at the first
 * common period after their integration, integrated apart from its end.  Else the
 * transient goes on from the test's start at rtol, the test's integration discarded. */
static gs_status lyap_test_run(job_ctx *c, integ_workspace *ws, const gs_config *cfg, job_output *out)
{
    c->phase = c->after_test;
    out->lyap_tested = 1;
    double s_l[MODEL_NSTATE];
    lyap_result res;
    gs_status st = job_exponents(cfg, c->t_test, c->s_test, s_l, &res, NULL, 1, out);
    if (st != GS_OK) return st;
    if (!(res.lambda[0] > dynamics_lambda_bound(res.error[0], c->T_s)))
        return integrate_from(c, ws, &cfg->run, c->t_test, c->s_test, c->t_stop, out);
    out->lyap = res;
    out->have_lyap = 1;
    window_place_aperiodic(c, next_common(res.t_end, c->T_c), JOB_END_LYAPUNOV);
    c->apart_t0 = fmin(res.t_end, c->win_from); /* equal but for rounding */
    memcpy(c->s_apart, s_l, sizeof s_l);
    return GS_OK;
}

/* Step 9: the aperiodic window placed apart, integrated from apart_t0 at aperiodic_rtol
 * (and the absolute tolerances that go with it). */
static gs_status window_integrate_apart(job_ctx *c, integ_workspace *ws, const run_options *r, job_output *out)
{
    run_options wr = *r;
    wr.rtol = c->aperiodic_rtol;
    tolerance_absolute(c->m, &wr, c->atol);
    if (window_place(c, c->win_from)) return gs_fail(out->message, sizeof out->message, GS_ERR_INTERNAL, "%s", c->err);
    return integrate_from(c, ws, &wr, c->apart_t0, c->s_apart, c->win_to, out);
}

/* Steps 2–10: integrate from s0 until the callback ends the job or t_stop, with the λ₁
 * test and an aperiodic window placed apart where they came up. */
static gs_status integrate(job_ctx *c, integ_workspace *ws, const gs_config *cfg, const double *s0, job_output *out)
{
    const double rest[MODEL_NSTATE] = {0};
    gs_status st = integrate_from(c, ws, &cfg->run, 0.0, s0 ? s0 : rest, c->t_stop, out);
    if (st == GS_OK && c->phase == PHASE_LYAP_TEST) st = lyap_test_run(c, ws, cfg, out);
    if (st == GS_OK && c->phase == PHASE_APART) st = window_integrate_apart(c, ws, &cfg->run, out);
    if (st != GS_OK && c->err[0]) {
        /* the callback's own reason is more useful than "observer failed" */
        size_t len = strlen(out->message);
        snprintf(out->message + len, sizeof out->message - len, " (%s)", c->err);
    }
    if (c->phase == PHASE_DONE) {
        memcpy(out->s_final, c->s_end, sizeof c->s_end);
        out->t_final = c->win_to;
    }
    return st;
}

/* Dominant line of y_p over the window, in mesh orders (NaN without samples): from the
 * observer's time history when it keeps one, else from job_segment's own y_p samples. */
static gs_status dominant_order(const job_ctx *c, double *order, char *err, size_t errlen)
{
    *order = NAN;
    const observer *o = c->obs;
    const int own = o->n_samples == 0;
    const size_t n = own ? c->yp_n : o->n_samples;
    if (n < 4) return GS_OK;
    const int col = own ? 0 : 1 + Q_YP;
    spectrum sp;
    gs_status st = own ? spectrum_compute(c->yp, n, 1, &col, 1, c->yp_dt, &sp, err, errlen)
                       : spectrum_compute(o->samples, n, OBS_TS_COLS, &col, 1, o->sample_dt, &sp, err, errlen);
    if (st != GS_OK) return st;
    const size_t line = spectrum_dominant(&sp, 0);
    if (line > 0) *order = (double)line * sp.df / (c->m->d.omega_m / (2.0 * M_PI));
    spectrum_free(&sp);
    return GS_OK;
}

/* Period of the window's Poincaré samples (−1 without), judged as the detector judges,
 * keeping the period the transient settled on where the window is too short to show it. */
static int window_period(const job_ctx *c, const observer *o, double rel_tol, int *creeping)
{
    double ext[MODEL_NSTATE];
    for (int i = 0; i < MODEL_DOF; i++) {
        ext[i] = o->max[OBS_YP + i] - o->min[OBS_YP + i];
        ext[MODEL_DOF + i] = o->max[OBS_V_YP + i] - o->min[OBS_V_YP + i];
    }
    const int same_strobe = fabs(o->poincare_period - c->T_s) <= 1e-12 * c->T_s;
    return settle_window_period(o->poincare, o->n_poincare, OBS_PC_COLS, 1, ext, rel_tol, c->atol,
                                c->settled_period, same_strobe, creeping);
}

/* Step 11: the window's statistics, period and dominant order (the last two only after a
 * successful integration). */
static gs_status collect(const job_ctx *c, const gs_config *cfg, gs_status st, job_output *out)
{
    out->transient_s = c->win_from;
    out->transient_end = c->auto_mode ? c->transient_end : JOB_END_FIXED;
    observe_result(&out->observer, &out->obs);
    if (st != GS_OK) return st;
    out->period = window_period(c, &out->observer, cfg->run.settle_tol, &out->creeping);
    return dominant_order(c, &out->f_dom_order, out->message, sizeof out->message);
}

/* The period of the look's samples, judged as the window's (settle_window_period, at the
 * window's size and tolerances), or −1 when it holds too few or another stroboscope. */
static int look_period(const job_look *l, const job_output *out, double rel_tol, const double *atol, double T)
{
    const observer *o = &out->observer;
    const size_t n = l->n < JOB_LOOK_KEEP ? l->n : JOB_LOOK_KEEP;
    if (n < poincare_samples_needed(1) || fabs(o->poincare_period - T) > 1e-12 * T) return -1;
    double rows[JOB_LOOK_KEEP][MODEL_NSTATE], ext[MODEL_NSTATE];
    for (size_t i = 0; i < n; i++) memcpy(rows[i], l->s[(l->n - n + i) % JOB_LOOK_KEEP], sizeof rows[i]);
    for (int i = 0; i < MODEL_DOF; i++) {
        ext[i] = o->max[OBS_YP + i] - o->min[OBS_YP + i];
        ext[MODEL_DOF + i] = o->max[OBS_V_YP + i] - o->min[OBS_V_YP + i];
    }
    const int p = settle_window_period(&rows[0][0], n, MODEL_NSTATE, 0, ext, rel_tol, atol, 0, 0, NULL);
    return p > 0 ? p : 0;
}

/* Append a sentence to the job's message ("; " between sentences). */
static void message_add(job_output *out, const char *text)
{
    if (!text[0]) return;
    const size_t len = strlen(out->message);
    snprintf(out->message + len, sizeof out->message - len, "%s%s", len ? "; " : "", text);
}

/* Step 12: the exponents from the job's end — also where the λ₁ test's came before a window
 * that repeats: the test measured the transient, not the window — and the dynamics verdict,
 * with the stroboscopic samples of the exponents' integration as its longer look and its
 * reason in the message. */
static gs_status exponents(const gs_config *cfg, const job_ctx *c, job_output *out)
{
    job_look *look = calloc(1, sizeof *look);
    if (!look) return gs_fail(out->message, sizeof out->message, GS_ERR_NOMEM, "job: out of memory");
    const observer *o = &out->observer;
    if (!out->have_lyap || (out->transient_end == JOB_END_LYAPUNOV && out->period > 0)) {
        gs_status st = job_exponents(cfg, out->t_final, out->s_final, NULL, &out->lyap, look, 0, out);
        if (st != GS_OK) {
            free(look);
            return st;
        }
        out->have_lyap = 1;
    }
    const dynamics_inputs in = {
        .period = out->period,
        .creeping = out->creeping,
        .have_lambda = 1,
        .lambda1 = out->lyap.lambda[0],
        .err1 = out->lyap.error[0],
        .T = o->poincare_period,
        .n_points = o->n_poincare,
        .closed_curve = dynamics_closed_curve(o->poincare, o->n_poincare, OBS_PC_COLS, 1, MODEL_NSTATE),
        .look_period = look->n ? look_period(look, out, cfg->run.settle_tol, c->atol,
                                             run_poincare_period(&cfg->run, &out->model.d))
                               : -1,
        .look_points = look->n < JOB_LOOK_KEEP ? look->n : JOB_LOOK_KEEP,
    };
    free(look);
    dynamics_why why;
    out->dynamics = dynamics_judge(&in, &why);
    char text[400];
    dynamics_explain(out->dynamics, why, &in, text, sizeof text);
    message_add(out, text);
    return GS_OK;
}

gs_status job_run(integ_workspace *ws, const gs_config *cfg, const double *s0,
                  const job_options *opt, job_output *out)
{
    memset(out, 0, sizeof *out);
    out->period = -1;
    out->f_dom_order = NAN;
    out->dynamics = DYN_UNDETERMINED;
    gs_status st = model_init(&out->model, &cfg->model, out->message, sizeof out->message);
    if (st != GS_OK) return out->status = st;
    job_ctx c = {.m = &out->model, .opt = opt, .obs = &out->observer,
                 .auto_mode = cfg->run.transient == TRANSIENT_AUTO};
    st = window_setup(&c, &cfg->run, s0, out);
    if (st == GS_OK) {
        st = integrate(&c, ws, cfg, s0, out);
        st = collect(&c, cfg, st, out);
        if (st == GS_OK && cfg->run.lyapunov > 0) st = exponents(cfg, &c, out);
    }
    settle_free(c.settle);
    free(c.yp);
    return out->status = st;
}

void job_output_free(job_output *out)
{
    observe_free(&out->observer);
}

void job_thread_release(void)
{
    spectrum_thread_release();
}
