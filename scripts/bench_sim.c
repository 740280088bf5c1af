/* bench_sim.c — single-job benchmark of the integrator.
 *
 * For the paper's protocol job (MODEL.md §7: defaults, 1000 r/min, 0–3 s from rest,
 * window 2.95–3.00 s) and the same job with bearing_clearance_um = 0, it measures
 *   - the engine (job_run with the default method, rtol 1e-8): wall time (median of
 *     --reps runs), steps, rejected steps, RHS evaluations, switch restarts;
 *   - ns per RHS evaluation: model_rhs alone, timed in a loop (thread CPU time);
 *   - solver overhead = wall / (RHS evaluations × ns per RHS);
 *   - beside the wall-clock medians, medians of the thread's CPU time (less disturbed by
 *     other processes on a shared machine); engine and DP5 floor runs alternate;
 * and, in the same run, the floor:
 *   - a plain adaptive Dormand–Prince 5(4) loop (FSAL, no SUNDIALS) with the engine's
 *     tolerances and error weights: w_i = 1/(rtol |y_i| + atol_i), atol_i from
 *     tolerance_absolute (tolerance.h: the same per-state absolute tolerances the engine
 *     uses), WRMS norm, step accepted if ‖err‖ ≤ 1;
 *   - a plain fixed-step RK4 at the smallest step (steps per mesh period from a doubling
 *     ladder) whose p2p(y_p) matches the engine's to 1e-4 (relative).
 * Both plain loops see the model only through model_rhs (the same pure function as the
 * engine), cross the clearance kinks as they come, and find p2p(y_p) on the window from
 * the cubic Hermite interpolant of (y_p, ẏ_p) on every step (its extremum where the
 * cubic's derivative vanishes), so their p2p is comparable with the engine's; p2p(z_p)
 * likewise, the axial observable.
 *
 * Extra rows (levers of the integrator, and the convergence check): the engine with
 * switch_roots toggled, with the other erk_table, with the uniform absolute tolerance
 * atol_um = 1e-6 (the per-job cost of the scaled default against it), at rtol 1e-6 (what a
 * looser sweep gains), at rtol 1e-10, and a tight reference (rtol/100) — the p2p columns
 * show how far each is from converged.
 *
 * Usage: bench_sim [--reps N] [--csv FILE] [--set KEY=VALUE]... [--engine-only | --core]
 *        bench_sim --only engine|floor [--case base|bb0] [--set KEY=VALUE]...
 *        bench_sim --xppaut FILE [--case base|bb0] [--set KEY=VALUE]...
 * (--core: only the engine's default and the DP5 floor; --only: one job of one of them,
 * nothing else (after one uncounted job of the engine, which makes its FFTW plan and solver
 * memory as a sweep's thread does once), the job alone wrapped in CALLGRIND_TOGGLE_COLLECT, so that
 * `valgrind --tool=callgrind --collect-atstart=no` counts its instructions, which do not
 * depend on the load; prints "case,solver,steps,rejected,rhs_evals,wall_s,cpu_s", the
 * times of that one job)
 * (--xppaut: the case's job as an XPPAUT model file, for scripts/bench.sh --peer: the
 * equations of model.c — harmonic mesh stiffness — with the numbers of model_init, from
 * rest over [0, t_end], stored from record_from on)
 * --set applies to every job (e.g. --set switch_roots=false).  Prints a table to
 * stdout; writes FILE (CSV, one row per case × solver) if given.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <valgrind/callgrind.h>

#include "integ.h"
#include "job.h"
#include "model.h"
#include "observe.h"
#include "params.h"
#include "tolerance.h"

enum { MAX_SETS = 32, MAX_ROWS = 32 };

typedef struct {
    char case_name[32];
    char solver[48];
    double wall_med, cpu_med;  /* medians: wall clock and this thread's CPU time */
    long steps, rejected, rhs_evals, switch_restarts;
    double ns_rhs;
    double p2p_yp_um, p2p_zp_um;
    double note;       /* RK4: steps per mesh period; others NaN */
} bench_row;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* ---- window extremum of y_p from the cubic Hermite interpolant of one step ---- */

typedef struct {
    int coord;          /* the coordinate (Q_YP, Q_ZP) */
    double t_from, t_to;
    double min, max;
} window_p2p;

static void hermite_eval(double h, double y0, double v0, double y1, double v1, double th, double *y)
{
    /* cubic Hermite basis on θ ∈ [0, 1] */
    const double th2 = th * th, th3 = th2 * th;
    *y = (2 * th3 - 3 * th2 + 1) * y0 + (th3 - 2 * th2 + th) * h * v0 + (-2 * th3 + 3 * th2) * y1 +
         (th3 - th2) * h * v1;
}

static void fold(window_p2p *w, double y)
{
    if (y < w->min) w->min = y;
    if (y > w->max) w->max = y;
}

/* One step [t0, t1] with states s0, s1 (the coordinate and its velocity). */
static void window_step(window_p2p *w, double t0, const double *s0, double t1, const double *s1)
{
    if (t1 < w->t_from || t0 > w->t_to) return;
    const double h = t1 - t0;
    const int k = w->coord;
    const double y0 = s0[k], v0 = s0[MODEL_DOF + k], y1 = s1[k], v1 = s1[MODEL_DOF + k];
    const double ta = fmax(0.0, (w->t_from - t0) / h), tb = fmin(1.0, (w->t_to - t0) / h);
    double y;
    hermite_eval(h, y0, v0, y1, v1, ta, &y);
    fold(w, y);
    hermite_eval(h, y0, v0, y1, v1, tb, &y);
    fold(w, y);
    /* dy/dθ = a θ² + b θ + c */
    const double a = 6 * y0 + 3 * h * v0 - 6 * y1 + 3 * h * v1;
    const double b = -6 * y0 - 4 * h * v0 + 6 * y1 - 2 * h * v1;
    const double c = h * v0;
    double r[2];
    int nr = 0;
    if (fabs(a) < 1e-300) {
        if (b != 0) r[nr++] = -c / b;
    } else {
        const double disc = b * b - 4 * a * c;
        if (disc >= 0) {
            /* the cancellation-free pair of roots */
            const double q = -0.5 * (b + copysign(sqrt(disc), b));
            if (q != 0) r[nr++] = c / q;
            r[nr++] = q / a;
        }
    }
    for (int i = 0; i < nr; i++)
        if (r[i] > ta && r[i] < tb) {
            hermite_eval(h, y0, v0, y1, v1, r[i], &y);
            fold(w, y);
        }
}

/* ---- the floor: plain Dormand–Prince 5(4), FSAL, I-controller ---- */

typedef struct {
    long steps, rejected, rhs_evals;
    double p2p, p2p_z;  /* y_p, z_p */
    int ok;
} plain_result;

static void weights(const run_options *r, const double *atol, const double *y, double *w)
{
    for (int i = 0; i < MODEL_NSTATE; i++) w[i] = 1.0 / (r->rtol * fabs(y[i]) + atol[i]);
}

static plain_result plain_dp5(const gear_model *m, const run_options *r, double t_from, double t_to)
{
    /* Dormand & Prince (1980) RK5(4)7M */
    static const double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
    static const double a21 = 1.0 / 5;
    static const double a31 = 3.0 / 40, a32 = 9.0 / 40;
    static const double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
    static const double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561, a54 = -212.0 / 729;
    static const double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                        a65 = -5103.0 / 18656;
    static const double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784, b6 = 11.0 / 84;
    /* b − b̂: the embedded 4th-order error estimate */
    static const double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
                        e6 = 22.0 / 525, e7 = -1.0 / 40;
    enum { N = MODEL_NSTATE };
    plain_result res = {0, 0, 0, NAN, NAN, 1};
    window_p2p w = {Q_YP, t_from, t_to, INFINITY, -INFINITY}, wz = {Q_ZP, t_from, t_to, INFINITY, -INFINITY};
    double y[N] = {0}, yn[N], tmp[N], k1[N], k2[N], k3[N], k4[N], k5[N], k6[N], k7[N], wt[N], atol[N];
    tolerance_absolute(m, r, atol);
    double t = 0.0, h = 1e-7;
    int last_rejected = 0;
    model_rhs(m, t, y, k1);
    res.rhs_evals++;
    while (t < t_to) {
        if (t + h > t_to) h = t_to - t;
        for (int i = 0; i < N; i++) tmp[i] = y[i] + h * a21 * k1[i];
        model_rhs(m, t + c2 * h, tmp, k2);
        for (int i = 0; i < N; i++) tmp[i] = y[i] + h * (a31 * k1[i] + a32 * k2[i]);
        model_rhs(m, t + c3 * h, tmp, k3);
        for (int i = 0; i < N; i++) tmp[i] = y[i] + h * (a41 * k1[i] + a42 * k2[i] + a43 * k3[i]);
        model_rhs(m, t + c4 * h, tmp, k4);
        for (int i = 0; i < N; i++) tmp[i] = y[i] + h * (a51 * k1[i] + a52 * k2[i] + a53 * k3[i] + a54 * k4[i]);
        model_rhs(m, t + c5 * h, tmp, k5);
        for (int i = 0; i < N; i++)
            tmp[i] = y[i] + h * (a61 * k1[i] + a62 * k2[i] + a63 * k3[i] + a64 * k4[i] + a65 * k5[i]);
        model_rhs(m, t + h, tmp, k6);
        for (int i = 0; i < N; i++) yn[i] = y[i] + h * (b1 * k1[i] + b3 * k3[i] + b4 * k4[i] + b5 * k5[i] + b6 * k6[i]);
        model_rhs(m, t + h, yn, k7);
        res.rhs_evals += 6;
        weights(r, atol, y, wt);
        double sum = 0;
        for (int i = 0; i < N; i++) {
            const double e = h * (e1 * k1[i] + e3 * k3[i] + e4 * k4[i] + e5 * k5[i] + e6 * k6[i] + e7 * k7[i]);
            sum += (e * wt[i]) * (e * wt[i]);
        }
        const double err = sqrt(sum / N);
        if (!isfinite(err)) {
            res.ok = 0;
            return res;
        }
        if (err <= 1.0) {
            window_step(&w, t, y, t + h, yn);
            window_step(&wz, t, y, t + h, yn);
            t += h;
            memcpy(y, yn, sizeof y);
            memcpy(k1, k7, sizeof k1); /* FSAL */
            res.steps++;
            double fac = err > 0 ? 0.9 * pow(err, -0.2) : 5.0;
            fac = fmin(last_rejected ? 1.0 : 5.0, fmax(0.2, fac));
            h *= fac;
            last_rejected = 0;
        } else {
            res.rejected++;
            h *= fmax(0.2, 0.9 * pow(err, -0.2));
            last_rejected = 1;
        }
    }
    res.p2p = w.max - w.min;
    res.p2p_z = wz.max - wz.min;
    return res;
}

/* ---- the floor: plain fixed-step RK4 ---- */

static plain_result plain_rk4(const gear_model *m, int per_period, double t_from, double t_to)
{
    enum { N = MODEL_NSTATE };
    plain_result res = {0, 0, 0, NAN, NAN, 1};
    window_p2p w = {Q_YP, t_from, t_to, INFINITY, -INFINITY}, wz = {Q_ZP, t_from, t_to, INFINITY, -INFINITY};
    const double h = m->d.mesh_period / per_period;
    const long nsteps = lround(t_to / h);
    double y[N] = {0}, yn[N], tmp[N], k1[N], k2[N], k3[N], k4[N];
    for (long n = 0; n < nsteps; n++) {
        const double t = (double)n * h; /* no drift of the time grid */
        model_rhs(m, t, y, k1);
        for (int i = 0; i < N; i++) tmp[i] = y[i] + 0.5 * h * k1[i];
        model_rhs(m, t + 0.5 * h, tmp, k2);
        for (int i = 0; i < N; i++) tmp[i] = y[i] + 0.5 * h * k2[i];
        model_rhs(m, t + 0.5 * h, tmp, k3);
        for (int i = 0; i < N; i++) tmp[i] = y[i] + h * k3[i];
        model_rhs(m, t + h, tmp, k4);
        for (int i = 0; i < N; i++) yn[i] = y[i] + h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
        window_step(&w, t, y, t + h, yn);
        window_step(&wz, t, y, t + h, yn);
        memcpy(y, yn, sizeof y);
    }
    res.steps = nsteps;
    res.rhs_evals = 4 * nsteps;
    for (int i = 0; i < N; i++)
        if (!isfinite(y[i])) res.ok = 0;
    res.p2p = w.max - w.min;
    res.p2p_z = wz.max - wz.min;
    return res;
}

/* ---- ns per RHS evaluation ---- */

static double time_rhs(const gear_model *m, const double *s_ref)
{
    enum { LOOP = 2000000, REPS = 5 };
    double s[MODEL_NSTATE], ds[MODEL_NSTATE], sink = 0, v[REPS];
    memcpy(s, s_ref, sizeof s);
    const double dt = 1e-7; /* ~ a step: the phases move as in a real run */
    for (int r = 0; r < REPS; r++) {
        /* CPU time of this thread: on a shared machine, time spent preempted is not the RHS's */
        const double t0 = cpu_s();
        double t = 2.0;
        for (int i = 0; i < LOOP; i++) {
            model_rhs(m, t, s, ds);
            /* feed a tiny part of the result back so the calls cannot be hoisted */
            s[0] += 1e-30 * ds[9];
            sink += ds[5];
            t += dt;
        }
        v[r] = (cpu_s() - t0) / LOOP * 1e9;
    }
    volatile double keep = sink;
    (void)keep;
    return median(v, REPS);
}

/* ---- the engine ---- */

enum { MAX_REPS = 64 };

/* One engine job; its wall and CPU time go to *wall, *cpu. */
static int engine_once(integ_workspace *ws, const gs_config *cfg, bench_row *row, double *s_final,
                       gear_model *model_out, double *wall, double *cpu)
{
    const job_options jopt = {0, 0.0};
    {
        job_output out;
        const double t0 = now_s(), c0 = cpu_s();
        gs_status st = job_run(ws, cfg, NULL, &jopt, &out);
        *cpu = cpu_s() - c0;
        *wall = now_s() - t0;
        if (st != GS_OK) {
            fprintf(stderr, "bench_sim: job failed: %s\n", out.message);
            job_output_free(&out);
            return -1;
        }
        row->steps = out.stats.steps;
        row->rejected = out.stats.rejected;
        row->rhs_evals = out.stats.rhs_evals;
        row->switch_restarts = out.stats.switch_restarts;
        row->p2p_yp_um = out.obs.stat[OBS_YP].p2p * 1e6;
        row->p2p_zp_um = out.obs.stat[OBS_ZP].p2p * 1e6;
        if (s_final) memcpy(s_final, out.s_final, sizeof out.s_final);
        if (model_out) *model_out = out.model;
        job_output_free(&out);
    }
    row->note = NAN;
    return 0;
}

static int engine_job(integ_workspace *ws, const gs_config *cfg, int reps, bench_row *row, double *s_final,
                      gear_model *model_out)
{
    double walls[MAX_REPS], cpus[MAX_REPS];
    if (reps > MAX_REPS) reps = MAX_REPS;
    for (int r = 0; r < reps; r++)
        if (engine_once(ws, cfg, row, s_final, model_out, &walls[r], &cpus[r])) return -1;
    row->wall_med = median(walls, reps);
    row->cpu_med = median(cpus, reps);
    return 0;
}

/* A lever row: the engine on a variant v of the case's configuration, reps runs (the
 * median kept), with the right-hand side's cost ns_rhs of the case; 0, or −1 if a run
 * failed. */
static int lever_row(integ_workspace *ws, const gs_config *v, int reps, const char *case_name, const char *solver,
                     double ns_rhs, bench_row *row)
{
    memset(row, 0, sizeof *row);
    snprintf(row->case_name, sizeof row->case_name, "%s", case_name);
    snprintf(row->solver, sizeof row->solver, "%s", solver);
    if (engine_job(ws, v, reps, row, NULL, NULL)) return -1;
    row->ns_rhs = ns_rhs;
    return 0;
}

static int set_all(gs_config *cfg, int nsets, char **sets)
{
    char err[512];
    for (int i = 0; i < nsets; i++) {
        char buf[256];
        snprintf(buf, sizeof buf, "%s", sets[i]);
        char *eq = strchr(buf, '=');
        if (!eq) {
            fprintf(stderr, "bench_sim: --set %s: expected KEY=VALUE\n", sets[i]);
            return -1;
        }
        *eq = '\0';
        if (config_set(cfg, NULL, buf, eq + 1, err, sizeof err) != GS_OK) {
            fprintf(stderr, "bench_sim: --set %s\n", err);
            return -1;
        }
    }
    if (config_validate(cfg, err, sizeof err) != GS_OK) {
        fprintf(stderr, "bench_sim: %s\n", err);
        return -1;
    }
    return 0;
}

static void print_row(const bench_row *r, double floor_wall, double floor_cpu)
{
    const double overhead = r->wall_med / ((double)r->rhs_evals * r->ns_rhs * 1e-9);
    printf("%-8s %-33s %7.3f %6.2f %7.3f %6.2f %8ld %7ld %9ld %6ld %6.1f %6.2f %13.9f %12.9f", r->case_name, r->solver,
           r->wall_med, r->wall_med / floor_wall, r->cpu_med, r->cpu_med / floor_cpu, r->steps, r->rejected,
           r->rhs_evals, r->switch_restarts, r->ns_rhs, overhead, r->p2p_yp_um, r->p2p_zp_um);
    if (isfinite(r->note)) printf("  (%g steps/mesh period)", r->note);
    printf("\n");
}

/* --xppaut: the job of cfg as an XPPAUT model (MODEL.md §3–§6 as model.c writes them, the
 * harmonic stiffness only), its constants those of model_init, written with 17 digits. */
static int write_xppaut(const char *path, const gs_config *cfg)
{
    char err[512];
    gear_model m;
    if (model_init(&m, &cfg->model, err, sizeof err) != GS_OK) {
        fprintf(stderr, "bench_sim: %s\n", err);
        return 2;
    }
    if (m.p.mesh_k_shape == MESH_K_RECTANGULAR) {
        fprintf(stderr, "bench_sim: --xppaut writes the harmonic mesh stiffness only\n");
        return 2;
    }
    FILE *f = fopen(path, "w");
    if (!f) {
        perror(path);
        return 1;
    }
    const gear_params *p = &m.p;
    const gear_derived *d = &m.d;
    fprintf(f, "# gear pair of gearsweep (MODEL.md §3-§6), written by scripts/bench_sim.c --xppaut\n");
    fprintf(f, "par wm=%.17g, om=%.17g, ey=%.17g, km=%.17g, ek=%.17g\n", d->omega_m, d->Omega, m.e_y, p->mesh_k,
            p->mesh_k_var);
    fprintf(f, "par cb=%.17g, sb=%.17g, tb=%.17g, cc=%.17g, cs=%.17g\n", m.cos_beta, m.sin_beta, m.tan_beta, m.cc, m.cs);
    fprintf(f, "par hy=%.17g, hz=%.17g, bb=%.17g, ca=%.17g, fa0=%.17g, tau=%.17g, dyn=%d\n", d->h_y, d->h_z, d->b_b,
            m.c_a, m.F_a0, p->torque_fluct, m.axial_dynamic);
    fprintf(f, "par mp=%.17g, mg=%.17g, me=%.17g, kr=%.17g, cr=%.17g, ka=%.17g, cz=%.17g\n", p->mass_pinion,
            p->mass_gear, d->m_e, p->bearing_k_radial, p->bearing_c_radial, p->bearing_k_axial, p->bearing_c_axial);
    fprintf(f, "par fx0=%.17g, fx1=%.17g\n", m.x_force0, m.x_force_fluct);
    fputs("f(u,h)=if(u>h)then(u-h)else(if(u<(-h))then(u+h)else(0))\n"
          "dely=yp-yg+x-ey*sin(wm*t)\n"
          "delyr=vyp-vyg+vx-ey*wm*cos(wm*t)\n"
          "delz=(zp-zg)-dely*tb\n"
          "delzr=(vzp-vzg)-delyr*tb\n"
          "kt=km*(1+ek*cos(wm*t))\n"
          "fy=kt*cb*f(dely,hy)+cc*delyr\n"
          "fz=kt*sb*f(delz,hz)+cs*delzr\n"
          "fa=if(dyn>0)then(ca*fy)else(fa0*(1+tau*sin(om*t)))\n"
          "yp'=vyp\nzp'=vzp\nyg'=vyg\nzg'=vzg\nx'=vx\n"
          "vyp'=(-fy-cr*vyp-kr*f(yp,bb))/mp\n"
          "vzp'=(-fz+fa-cz*vzp-ka*f(zp,bb))/mp\n"
          "vyg'=(fy-cr*vyg-kr*f(yg,bb))/mg\n"
          "vzg'=(fz-fa-cz*vzg-ka*f(zg,bb))/mg\n"
          "vx'=(fx0+fx1*sin(om*t)-fy)/me\n",
          f);
    double t_from, t_to;
    run_window(&cfg->run, d, &t_from, &t_to);
    /* output every 1/64 mesh period over the window: the engine's sample grid */
    fprintf(f, "@ total=%.17g, trans=%.17g, dt=%.17g, maxstor=%ld, bound=1e12\n", t_to, t_from,
            d->mesh_period / 64.0, (long)((t_to - t_from) / (d->mesh_period / 64.0)) + 100);
    fputs("done\n", f);
    if (fclose(f) != 0) {
        perror(path);
        return 1;
    }
    return 0;
}

/* The defaults of the case (bb0: b_b = 0), then the --set keys: 0, or the exit status. */
static int case_config(gs_config *cfg, const char *case_name, int nsets, char **sets)
{
    char err[512];
    config_defaults(cfg);
    if (!strcmp(case_name, "bb0") && config_set(cfg, "model", "bearing_clearance_um", "0", err, sizeof err) != GS_OK) {
        fprintf(stderr, "bench_sim: %s\n", err);
        return 1;
    }
    return set_all(cfg, nsets, sets) ? 2 : 0;
}

/* --only: one job of the engine or the floor on the case, its instructions alone collected. */
static int only_one(const char *what, const char *case_name, int nsets, char **sets)
{
    char err[512];
    gs_config cfg;
    int rc = case_config(&cfg, case_name, nsets, sets);
    if (rc) return rc;
    gear_model m;
    if (model_init(&m, &cfg.model, err, sizeof err) != GS_OK) {
        fprintf(stderr, "bench_sim: %s\n", err);
        return 2;
    }
    long steps = 0, rejected = 0, rhs_evals = 0;
    double t0 = 0, t1 = 0, c0 = 0, c1 = 0;
    if (!strcmp(what, "engine")) {
        integ_workspace *ws = NULL;
        if (integ_workspace_create(&ws, err, sizeof err) != GS_OK) {
            fprintf(stderr, "bench_sim: %s\n", err);
            return 1;
        }
        const job_options jopt = {0, 0.0};
        job_output out;
        /* a first job, not counted, as the first of a sweep's thread: its FFTW plan and
         * solver memory are made once, then reused, as in the median of bench_sim's runs */
        if (job_run(ws, &cfg, NULL, &jopt, &out) != GS_OK) {
            fprintf(stderr, "bench_sim: job failed: %s\n", out.message);
            job_output_free(&out);
            integ_workspace_free(ws);
            return 1;
        }
        job_output_free(&out);
        t0 = now_s(), c0 = cpu_s();
        CALLGRIND_TOGGLE_COLLECT;
        gs_status st = job_run(ws, &cfg, NULL, &jopt, &out);
        CALLGRIND_TOGGLE_COLLECT;
        c1 = cpu_s(), t1 = now_s();
        integ_workspace_free(ws);
        if (st != GS_OK) {
            fprintf(stderr, "bench_sim: job failed: %s\n", out.message);
            job_output_free(&out);
            return 1;
        }
        steps = out.stats.steps;
        rejected = out.stats.rejected;
        rhs_evals = out.stats.rhs_evals;
        job_output_free(&out);
    } else if (!strcmp(what, "floor")) {
        double t_from, t_to;
        run_window(&cfg.run, &m.d, &t_from, &t_to);
        t0 = now_s(), c0 = cpu_s();
        CALLGRIND_TOGGLE_COLLECT;
        const plain_result pr = plain_dp5(&m, &cfg.run, t_from, t_to);
        CALLGRIND_TOGGLE_COLLECT;
        c1 = cpu_s(), t1 = now_s();
        if (!pr.ok) {
            fprintf(stderr, "bench_sim: plain DP5 diverged\n");
            return 1;
        }
        steps = pr.steps;
        rejected = pr.rejected;
        rhs_evals = pr.rhs_evals;
    } else {
        fprintf(stderr, "bench_sim: --only %s: engine or floor\n", what);
        return 2;
    }
    printf("%s,%s,%ld,%ld,%ld,%.6f,%.6f\n", case_name, what, steps, rejected, rhs_evals, t1 - t0, c1 - c0);
    return 0;
}

int main(int argc, char **argv)
{
    int reps = 5, engine_only = 0, core_only = 0, nsets = 0;
    const char *csv = NULL, *only = NULL, *only_case = "bb0", *xppaut = NULL;
    char *sets[MAX_SETS];
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--reps") && i + 1 < argc)
            reps = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--csv") && i + 1 < argc)
            csv = argv[++i];
        else if (!strcmp(argv[i], "--set") && i + 1 < argc && nsets < MAX_SETS)
            sets[nsets++] = argv[++i];
        else if (!strcmp(argv[i], "--engine-only"))
            engine_only = 1;
        else if (!strcmp(argv[i], "--core"))
            core_only = 1;
        else if (!strcmp(argv[i], "--only") && i + 1 < argc)
            only = argv[++i];
        else if (!strcmp(argv[i], "--case") && i + 1 < argc)
            only_case = argv[++i];
        else if (!strcmp(argv[i], "--xppaut") && i + 1 < argc)
            xppaut = argv[++i];
        else {
            fprintf(stderr, "usage: bench_sim [--reps N] [--csv FILE] [--set KEY=VALUE]... [--engine-only | --core]\n"
                            "       bench_sim --only engine|floor [--case base|bb0] [--set KEY=VALUE]...\n"
                            "       bench_sim --xppaut FILE [--case base|bb0] [--set KEY=VALUE]...\n");
            return 2;
        }
    }
    if (xppaut) {
        gs_config cfg;
        int rc = case_config(&cfg, only_case, nsets, sets);
        return rc ? rc : write_xppaut(xppaut, &cfg);
    }
    if (only) return only_one(only, only_case, nsets, sets);
    if (reps < 1) reps = 1;

    char err[512];
    integ_workspace *ws = NULL;
    if (integ_workspace_create(&ws, err, sizeof err) != GS_OK) {
        fprintf(stderr, "bench_sim: %s\n", err);
        return 1;
    }
    static const char *const case_names[2] = {"base", "bb0"};
    bench_row rows[MAX_ROWS];
    int nrows = 0;
    double floor_wall[2] = {NAN, NAN}, floor_cpu[2] = {NAN, NAN};
    int rc = 0;

    printf("%-8s %-33s %7s %6s %7s %6s %8s %7s %9s %6s %6s %6s %13s %12s\n", "case", "solver", "wall_s", "/floor",
           "cpu_s", "/floor", "steps", "reject", "rhs_evals", "switch", "ns/rhs", "ovhd", "p2p_yp_um", "p2p_zp_um");
    for (int c = 0; c < 2 && rc == 0; c++) {
        gs_config cfg;
        config_defaults(&cfg);
        if (c == 1 && config_set(&cfg, "model", "bearing_clearance_um", "0", err, sizeof err) != GS_OK) {
            fprintf(stderr, "bench_sim: %s\n", err);
            rc = 1;
            break;
        }
        if (set_all(&cfg, nsets, sets)) {
            rc = 2;
            break;
        }
        gear_model m;
        double s_final[MODEL_NSTATE];
        bench_row *eng = &rows[nrows++];
        memset(eng, 0, sizeof *eng);
        snprintf(eng->case_name, sizeof eng->case_name, "%s", case_names[c]);
        snprintf(eng->solver, sizeof eng->solver, "engine (default method)");
        /* a first run gives the model and a state for the RHS timing (and warms up) */
        double w_e[MAX_REPS], c_e[MAX_REPS], w_f[MAX_REPS], c_f[MAX_REPS];
        if (engine_once(ws, &cfg, eng, s_final, &m, &w_e[0], &c_e[0])) {
            rc = 1;
            break;
        }
        const double ns = time_rhs(&m, s_final);
        eng->ns_rhs = ns;
        double t_from, t_to;
        run_window(&cfg.run, &m.d, &t_from, &t_to);

        if (engine_only && engine_job(ws, &cfg, reps, eng, NULL, NULL)) {
            rc = 1;
            break;
        }
        if (!engine_only) {
            /* the floor: plain DP5 */
            bench_row *dp = &rows[nrows++];
            memset(dp, 0, sizeof *dp);
            snprintf(dp->case_name, sizeof dp->case_name, "%s", case_names[c]);
            snprintf(dp->solver, sizeof dp->solver, "plain DP5 (floor)");
            double walls[MAX_REPS], cpus[MAX_REPS];
            const int nr = reps < MAX_REPS ? reps : MAX_REPS;
            plain_result pr = {0};
            /* engine and floor alternate, so that both see the same load on a shared machine */
            for (int r = 0; r < nr; r++) {
                if (engine_once(ws, &cfg, eng, NULL, NULL, &w_e[r], &c_e[r])) {
                    rc = 1;
                    break;
                }
                const double t0 = now_s(), c0 = cpu_s();
                pr = plain_dp5(&m, &cfg.run, t_from, t_to);
                c_f[r] = cpu_s() - c0;
                w_f[r] = now_s() - t0;
            }
            if (rc) break;
            if (!pr.ok) fprintf(stderr, "bench_sim: plain DP5 diverged\n");
            eng->wall_med = median(w_e, nr);
            eng->cpu_med = median(c_e, nr);
            dp->wall_med = median(w_f, nr);
            dp->cpu_med = median(c_f, nr);
            dp->steps = pr.steps;
            dp->rejected = pr.rejected;
            dp->rhs_evals = pr.rhs_evals;
            dp->switch_restarts = 0;
            dp->ns_rhs = ns;
            dp->p2p_yp_um = pr.p2p * 1e6;
            dp->p2p_zp_um = pr.p2p_z * 1e6;
            dp->note = NAN;
            floor_wall[c] = dp->wall_med;
            floor_cpu[c] = dp->cpu_med;

            if (core_only) goto print;
            /* the floor: plain RK4 at the coarsest ladder step matching the engine's p2p to 1e-4 */
            static const int ladder[] = {64, 96, 128, 192, 256, 384, 512, 768, 1024, 1536, 2048, 3072, 4096};
            const int nl = (int)(sizeof ladder / sizeof ladder[0]);
            int found = -1;
            plain_result rk = {0};
            for (int l = 0; l < nl; l++) {
                rk = plain_rk4(&m, ladder[l], t_from, t_to);
                if (rk.ok && fabs(rk.p2p * 1e6 - eng->p2p_yp_um) <= 1e-4 * fabs(eng->p2p_yp_um)) {
                    found = l;
                    break;
                }
            }
            const int use = found >= 0 ? found : nl - 1;
            for (int r = 0; r < nr; r++) {
                const double t0 = now_s(), c0 = cpu_s();
                rk = plain_rk4(&m, ladder[use], t_from, t_to);
                cpus[r] = cpu_s() - c0;
                walls[r] = now_s() - t0;
            }
            bench_row *rr = &rows[nrows++];
            memset(rr, 0, sizeof *rr);
            snprintf(rr->case_name, sizeof rr->case_name, "%s", case_names[c]);
            snprintf(rr->solver, sizeof rr->solver, found >= 0 ? "plain RK4 (p2p to 1e-4)" : "plain RK4 (1e-4 NOT met)");
            rr->wall_med = median(walls, nr);
            rr->cpu_med = median(cpus, nr);
            rr->steps = rk.steps;
            rr->rhs_evals = rk.rhs_evals;
            rr->ns_rhs = ns;
            rr->p2p_yp_um = rk.p2p * 1e6;
            rr->p2p_zp_um = rk.p2p_z * 1e6;
            rr->note = ladder[use];

            char solver[sizeof rows[0].solver];
            /* lever: the engine without switch location */
            gs_config alt = cfg;
            alt.run.switch_roots = !cfg.run.switch_roots;
            snprintf(solver, sizeof solver, "engine, switch_roots=%s", alt.run.switch_roots ? "true" : "false");
            if (lever_row(ws, &alt, reps, case_names[c], solver, ns, &rows[nrows++])) {
                rc = 1;
                break;
            }

            /* lever: the other Butcher table */
            gs_config tab = cfg;
            tab.run.erk_table = cfg.run.erk_table == ERK_TABLE_CASH_KARP ? ERK_TABLE_DORMAND_PRINCE : ERK_TABLE_CASH_KARP;
            snprintf(solver, sizeof solver, "engine, erk_table=%s",
                     tab.run.erk_table == ERK_TABLE_CASH_KARP ? "cash_karp" : "dormand_prince");
            if (lever_row(ws, &tab, reps, case_names[c], solver, ns, &rows[nrows++])) {
                rc = 1;
                break;
            }

            /* cost of the scaled absolute tolerance: the uniform atol_um = 1e-6 */
            gs_config uni = cfg;
            uni.run.atol = 1e-12;
            if (lever_row(ws, &uni, reps, case_names[c], "engine, atol_um 1e-6", ns, &rows[nrows++])) {
                rc = 1;
                break;
            }

            /* a looser sweep: rtol 1e-6 */
            gs_config r6 = cfg;
            r6.run.rtol = 1e-6;
            if (lever_row(ws, &r6, reps, case_names[c], "engine, rtol 1e-6", ns, &rows[nrows++])) {
                rc = 1;
                break;
            }

            /* convergence: rtol 1e-10 (the absolute tolerance scales with it by default) */
            gs_config r10 = cfg;
            r10.run.rtol = 1e-10;
            if (lever_row(ws, &r10, 1, case_names[c], "engine, rtol 1e-10", ns, &rows[nrows++])) {
                rc = 1;
                break;
            }

            /* convergence reference: much tighter tolerances, one run */
            gs_config tight = cfg;
            tight.run.rtol = cfg.run.rtol * 1e-2;
            tight.run.atol = cfg.run.atol * 1e-2; /* 0 (scaled) stays 0 */
            if (lever_row(ws, &tight, 1, case_names[c], "engine, rtol/100 atol/100", ns, &rows[nrows++])) {
                rc = 1;
                break;
            }
        }
    print:
        for (int i = 0; i < nrows; i++)
            if (!strcmp(rows[i].case_name, case_names[c]))
                print_row(&rows[i], isfinite(floor_wall[c]) ? floor_wall[c] : rows[i].wall_med,
                          isfinite(floor_cpu[c]) ? floor_cpu[c] : rows[i].cpu_med);
        fflush(stdout);
    }
    integ_workspace_free(ws);
    if (rc == 0 && csv) {
        FILE *f = fopen(csv, "w");
        if (!f) {
            perror(csv);
            return 1;
        }
        fprintf(f, "case,solver,wall_median_s,wall_over_dp5_floor,cpu_median_s,cpu_over_dp5_floor,steps,rejected,"
                   "rhs_evals,switch_restarts,ns_per_rhs,solver_overhead,p2p_yp_um,p2p_zp_um,rk4_steps_per_mesh_period\n");
        for (int i = 0; i < nrows; i++) {
            const bench_row *r = &rows[i];
            const int c = strcmp(r->case_name, "base") ? 1 : 0;
            fprintf(f, "%s,\"%s\",%.6f,%.4f,%.6f,%.4f,%ld,%ld,%ld,%ld,%.2f,%.3f,%.9f,%.12f,%s%.0f\n", r->case_name, r->solver,
                    r->wall_med, r->wall_med / floor_wall[c], r->cpu_med, r->cpu_med / floor_cpu[c], r->steps,
                    r->rejected, r->rhs_evals,
                    r->switch_restarts, r->ns_rhs, r->wall_med / ((double)r->rhs_evals * r->ns_rhs * 1e-9),
                    r->p2p_yp_um, r->p2p_zp_um, "", isfinite(r->note) ? r->note : 0.0);
        }
        if (fclose(f) != 0) {
            perror(csv);
            return 1;
        }
    }
    return rc;
}
