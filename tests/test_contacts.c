/* test_contacts.c — contacts shorter than a solver step in the tangent integration
 * (MODEL.md §11–§12: the switches located, J held on each piece), on a system of this test.
 *
 * The system: a damped oscillator ẍ + c ẋ + k x = 0 whose stiffness is k₀ outside a contact
 * and k₀ + K inside it, the contact lasting d around every t = j·T (T = 2π): the switching
 * function g(t) = cos t − cos(d/2) ≥ 0 there, with rate ġ = −sin t.  Both the state and the
 * tangent equations hold the piece's stiffness (the sides of the located switches), so the
 * monodromy matrix over [t₀, t₀ + T] is the product of matrix exponentials
 *     Φ = e^{J₀ (t₀ + T − 2π − d/2)} e^{J₁ d} e^{J₀ (2π − d/2 − t₀)}      (0 < t₀ < π),
 * J = [0 1; −k −c], computed here in closed form (e^{At} = e^{τt}[cosh qt I + sinh qt / q
 * (A − τI)], τ = tr A / 2, q² = τ² − det A), not by any integrator.  Its Floquet exponents
 * ln|μ|/T are the system's Lyapunov exponents.  With d = 0.004 the contact lasts under a
 * tenth of the solver's mean step (K d = 0.8: it moves λ₁ from −1 to −1.26).
 *
 * 1. The generic integrator (ode.h) with the rates: both switches of every contact are
 *    stops, at cos t = cos(d/2) to 1e-9; the entries are counted as contacts shorter than
 *    a step; the 2×2 fundamental matrix integrated alongside equals Φ to 1e-7 (9.9e-9
 *    measured).  Without the rates no contact is seen, and the matrix is wrong by more
 *    than 10 %.
 * 2. A root function found on the other side of its side at a stop (a changed state handed
 *    to ode_reset) is reported there and counted as not located.
 * 3. lyapunov_run on the same system: λ₁, λ₂ = ln|μ|/T of Φ's eigenvalues to 1e-6
 *    relative (10 periods discarded: the vectors align by |μ₂/μ₁| = 0.05 per period), 2
 *    switches per period, none unlocated; without the rates λ₁ is off by more than 10 %.
 * 4. The tolerance's share of the error (lyap_options.check_every): at a loose rtol (1e-4,
 *    where the tolerance's bias in this periodic system exceeds the spread of its block
 *    averages: 1.3e-4 against 5.1e-5 measured) the estimate lies within 3 of its error bars
 *    of the exact exponent, though beyond 3 of the block averages' standard errors; one
 *    interval in 5 of the 40 averaged is checked, also when the average runs on to its cap
 *    (80, one in 5 again); the options are checked.
 *
 * tier: fast
 */
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "ode.h"
#include "lyapunov.h"

enum { K0 = 2, C_DAMP = 3 };
static const double K_CONTACT = 200.0, D_CONTACT = 0.004, T_PERIOD = 2 * M_PI;

/* e^{A t} of a 2×2 A (row-major), closed form. */
static void expm2(const double A[4], double t, double E[4])
{
    const double tau = 0.5 * (A[0] + A[3]), det = A[0] * A[3] - A[1] * A[2];
    const double q2 = tau * tau - det;
    double ch, sh_q; /* cosh(q t) and sinh(q t) / q, for q real or imaginary */
    if (q2 >= 0) {
        const double q = sqrt(q2);
        ch = cosh(q * t);
        sh_q = q > 0 ? sinh(q * t) / q : t;
    } else {
        const double w = sqrt(-q2);
        ch = cos(w * t);
        sh_q = sin(w * t) / w;
    }
    const double e = exp(tau * t);
    E[0] = e * (ch + sh_q * (A[0] - tau));
    E[1] = e * sh_q * A[1];
    E[2] = e * sh_q * A[2];
    E[3] = e * (ch + sh_q * (A[3] - tau));
}

static void mul2(const double A[4], const double B[4], double C[4])
{
    const double c0 = A[0] * B[0] + A[1] * B[2], c1 = A[0] * B[1] + A[1] * B[3];
    const double c2 = A[2] * B[0] + A[3] * B[2], c3 = A[2] * B[1] + A[3] * B[3];
    C[0] = c0, C[1] = c1, C[2] = c2, C[3] = c3;
}

static void jacobian_of(int contact, double J[4])
{
    J[0] = 0, J[1] = 1, J[2] = -(K0 + (contact ? K_CONTACT : 0)), J[3] = -C_DAMP;
}

/* Φ over [t0, t0 + T] for 0 < t0 < π: outside, the contact around 2π, outside. */
static void monodromy(double t0, double Phi[4])
{
    double J0[4], J1[4], A[4], B[4], C[4];
    jacobian_of(0, J0);
    jacobian_of(1, J1);
    expm2(J0, 2 * M_PI - D_CONTACT / 2 - t0, A);
    expm2(J1, D_CONTACT, B);
    expm2(J0, t0 + T_PERIOD - 2 * M_PI - D_CONTACT / 2, C);
    double BA[4];
    mul2(B, A, BA);
    mul2(C, BA, Phi);
}

/* The Floquet exponents ln|μ|/T of Φ, largest first. */
static void floquet_exponents(const double Phi[4], double lambda[2])
{
    const double tr = Phi[0] + Phi[3], det = Phi[0] * Phi[3] - Phi[1] * Phi[2];
    const double disc = tr * tr / 4 - det;
    if (disc >= 0) {
        const double m1 = tr / 2 + sqrt(disc), m2 = tr / 2 - sqrt(disc);
        const double a = log(fabs(m1)) / T_PERIOD, b = log(fabs(m2)) / T_PERIOD;
        lambda[0] = fmax(a, b);
        lambda[1] = fmin(a, b);
    } else {
        lambda[0] = lambda[1] = 0.5 * log(det) / T_PERIOD;
    }
}

static int switching_function(void *user, double t, const double *y, double *g)
{
    (void)user;
    (void)y;
    g[0] = cos(t) - cos(D_CONTACT / 2);
    return 0;
}

static int switching_rate(void *user, double t, const double *y, double *dg)
{
    (void)user;
    (void)y;
    dg[0] = -sin(t);
    return 0;
}

/* ---- 1, 2: the generic integrator ---- */

/* the state and the two columns of the fundamental matrix, each (x, ẋ), on the piece's side */
typedef struct {
    int contact;
} piece;

static int piece_rhs(void *user, double t, const double *y, double *dy)
{
    (void)t;
    const piece *p = user;
    double J[4];
    jacobian_of(p->contact, J);
    for (int c = 0; c < 3; c++) {
        dy[2 * c] = J[0] * y[2 * c] + J[1] * y[2 * c + 1];
        dy[2 * c + 1] = J[2] * y[2 * c] + J[3] * y[2 * c + 1];
    }
    return 0;
}

/* From t0 over one period: the fundamental matrix (Phi, row-major), the stops at switches
 * (times into stops, at most max_stops) and the integrator's counters. */
static int fundamental(int with_rates, double t0, double Phi[4], double *stops, int max_stops, ode_stats *stats)
{
    char err[512];
    piece p = {.contact = 0};
    double y[6] = {1e-3, 0, 1, 0, 0, 1}, atol[6];
    for (int i = 0; i < 6; i++) atol[i] = 1e-10;
    ode_integrator *o = NULL;
    assert_int_equal(ode_create(&o, 6, err, sizeof err), GS_OK);
    if (ode_start(o, piece_rhs, &p, ERK_TABLE_CASH_KARP, 1e-8, atol, 1e6, 1, switching_function, t0, y, err,
                  sizeof err) != GS_OK)
        fail_msg("ode_start: %s", err);
    if (with_rates && ode_set_root_rates(o, switching_rate, err, sizeof err) != GS_OK)
        fail_msg("ode_set_root_rates: %s", err);
    int n_stops = 0;
    const double t_end = t0 + T_PERIOD;
    while (ode_time(o) < t_end) {
        int dir = 0;
        if (ode_advance(o, t_end, y, &dir, err, sizeof err) != GS_OK) fail_msg("ode_advance: %s", err);
        if (ode_time(o) < t_end) {
            assert_true(dir != 0);
            p.contact = dir > 0;
            if (n_stops < max_stops) stops[n_stops] = ode_time(o);
            n_stops++;
            if (ode_reset(o, y, err, sizeof err) != GS_OK) fail_msg("ode_reset: %s", err);
        }
    }
    ode_get_stats(o, stats);
    ode_free(o);
    Phi[0] = y[2], Phi[1] = y[4], Phi[2] = y[3], Phi[3] = y[5];
    return n_stops;
}

static double matrix_difference(const double A[4], const double B[4])
{
    double num = 0, den = 0;
    for (int i = 0; i < 4; i++) {
        num += (A[i] - B[i]) * (A[i] - B[i]);
        den += B[i] * B[i];
    }
    return sqrt(num / den);
}

static void test_generic_integrator(void **state)
{
    (void)state;
    const double t0 = 1.0;
    double want[4], Phi[4], stops[8];
    monodromy(t0, want);
    ode_stats st;
    const int n = fundamental(1, t0, Phi, stops, 8, &st);
    const double steps_per_time = (double)st.steps / T_PERIOD;
    printf("  with the rates: %d stops at %.12f, %.12f (exact %.12f, %.12f), %ld brief, %ld steps "
           "(contact %.2f of the mean step); |Phi - exact| / |exact| = %.2g\n",
           n, n > 0 ? stops[0] : NAN, n > 1 ? stops[1] : NAN, 2 * M_PI - D_CONTACT / 2, 2 * M_PI + D_CONTACT / 2,
           st.brief, st.steps, D_CONTACT * steps_per_time, matrix_difference(Phi, want));
    assert_int_equal(n, 2);
    assert_close(stops[0], 2 * M_PI - D_CONTACT / 2, 0, 1e-9, "entry into the contact");
    assert_close(stops[1], 2 * M_PI + D_CONTACT / 2, 0, 1e-9, "exit from the contact");
    assert_true(st.brief >= 1);        /* the contact was shorter than the step that found it */
    assert_int_equal(st.unlocated, 0);
    assert_true(D_CONTACT * steps_per_time < 0.2); /* the contact is a small fraction of a step */
    assert_true(matrix_difference(Phi, want) < 1e-7);

    /* without the rates the contact goes unseen, and it matters */
    const int n0 = fundamental(0, t0, Phi, stops, 8, &st);
    printf("  without the rates: %d stops; |Phi - exact| / |exact| = %.2g\n", n0, matrix_difference(Phi, want));
    assert_int_equal(n0, 0);
    assert_true(matrix_difference(Phi, want) > 0.1);
}

static int one_rhs(void *user, double t, const double *y, double *dy)
{
    (void)user;
    (void)t;
    (void)y;
    dy[0] = 0;
    return 0;
}

static int one_root(void *user, double t, const double *y, double *g)
{
    (void)user;
    (void)t;
    g[0] = y[0];
    return 0;
}

static void test_unlocated(void **state)
{
    (void)state;
    char err[512];
    ode_integrator *o = NULL;
    double y[1] = {1}, atol[1] = {1e-9};
    assert_int_equal(ode_create(&o, 1, err, sizeof err), GS_OK);
    assert_int_equal(ode_start(o, one_rhs, NULL, ERK_TABLE_CASH_KARP, 1e-8, atol, 1e5, 1, one_root, 0.0, y, err,
                               sizeof err),
                     GS_OK);
    int dir = 7;
    assert_int_equal(ode_advance(o, 1.0, y, &dir, err, sizeof err), GS_OK);
    assert_int_equal(dir, 0);
    /* a state on the other side handed on: no root is ever seen, the side is wrong */
    y[0] = -1;
    assert_int_equal(ode_reset(o, y, err, sizeof err), GS_OK);
    assert_int_equal(ode_advance(o, 2.0, y, &dir, err, sizeof err), GS_OK);
    ode_stats st;
    ode_get_stats(o, &st);
    assert_close(ode_time(o), 2.0, 0, 0, "the stop");
    assert_int_equal(dir, -1);
    assert_int_equal(st.unlocated, 1);
    /* reported once: the side is now right */
    assert_int_equal(ode_advance(o, 3.0, y, &dir, err, sizeof err), GS_OK);
    assert_int_equal(dir, 0);
    ode_free(o);
}

/* ---- 3, 4: the Lyapunov exponents ---- */

typedef struct {
    int contact;
    long changes;
} lyap_piece;

static int lp_rhs(void *user, double t, const double *y, const signed char *side, double *dy)
{
    (void)user;
    (void)t;
    double J[4];
    jacobian_of(side && side[0] > 0, J);
    dy[0] = J[0] * y[0] + J[1] * y[1];
    dy[1] = J[2] * y[0] + J[3] * y[1];
    return 0;
}

static int lp_jacobian(void *user, double t, const double *y, const signed char *side, double *J)
{
    (void)user;
    (void)t;
    (void)y;
    jacobian_of(side && side[0] > 0, J);
    return 0;
}

static void lp_sides(void *user, const signed char *side)
{
    lyap_piece *p = user;
    if ((side[0] > 0) != p->contact) p->changes++;
    p->contact = side[0] > 0;
}

static lyap_result lyap_case(int with_rates, double rtol, long check_every, long max_intervals, long *changes)
{
    lyap_piece p = {0};
    const double atol[2] = {1e-12, 1e-12};
    const lyap_system sys = {.n = 2, .nswitch = 1, .switches = switching_function,
                             .switch_rates = with_rates ? switching_rate : NULL, .sides_changed = lp_sides,
                             .rhs = lp_rhs, .jacobian = lp_jacobian, .user = &p, .atol = atol};
    const lyap_options opt = {.k = 2, .interval = T_PERIOD, .discard = 10, .intervals = 40, .blocks = 5,
                              .rtol = rtol, .tangent_atol = rtol, .erk_table = ERK_TABLE_CASH_KARP,
                              .max_steps = 1e6, .check_every = check_every, .check_factor = 10,
                              .max_intervals = max_intervals, .err_abs = max_intervals > 40 ? 1e-300 : 0};
    double y[2] = {1e-3, 0};
    lyap_result r;
    char err[512];
    if (lyapunov_run(&sys, &opt, 1.0, y, &r, err, sizeof err) != GS_OK) fail_msg("lyapunov_run: %s", err);
    *changes = p.changes;
    return r;
}

static void test_lyapunov_contact(void **state)
{
    (void)state;
    double Phi[4], want[2];
    monodromy(1.0, Phi);
    floquet_exponents(Phi, want);
    long changes;
    lyap_result r = lyap_case(1, 1e-8, 0, 0, &changes);
    printf("  with the rates: lambda = %.8f, %.8f (exact %.8f, %.8f); %ld switches (%ld brief), %ld sides changed\n",
           r.lambda[0], r.lambda[1], want[0], want[1], r.switches, r.brief, changes);
    assert_close(r.lambda[0], want[0], 1e-6, 0, "lambda_1 vs ln|mu_1|/T of the product of matrix exponentials");
    assert_close(r.lambda[1], want[1], 1e-6, 0, "lambda_2 vs ln|mu_2|/T");
    assert_int_equal(r.switches, 2 * 50); /* discard + intervals periods, one contact each */
    assert_int_equal(changes, 2 * 50);
    assert_true(r.brief >= 1);
    assert_int_equal(r.unlocated, 0);
    /* the contact matters: without it λ₁ would be −1 */
    assert_true(fabs(want[0] + 1.0) > 0.1);

    r = lyap_case(0, 1e-8, 0, 0, &changes);
    printf("  without the rates: lambda = %.6f, %.6f; %ld switches\n", r.lambda[0], r.lambda[1], r.switches);
    assert_true(fabs(r.lambda[0] - want[0]) > 0.1 * fabs(want[0]));
}

static void test_tolerance_share(void **state)
{
    (void)state;
    double Phi[4], want[2];
    monodromy(1.0, Phi);
    floquet_exponents(Phi, want);
    long changes;
    lyap_result r = lyap_case(1, 1e-4, 5, 0, &changes);
    printf("  rtol 1e-4: lambda_1 = %.8f ± %.3g (block averages %.3g, tolerance %.3g from %d checks), exact %.8f, "
           "off by %.3g\n",
           r.lambda[0], r.error[0], r.stat_error[0], r.tol_error[0], r.checks, want[0], fabs(r.lambda[0] - want[0]));
    assert_int_equal(r.checks, 8);
    assert_true(r.tol_error[0] > 0);
    assert_close(r.error[0], hypot(r.stat_error[0], r.tol_error[0]), 1e-12, 0, "the combined error");
    assert_close(r.lambda[0], want[0], 0, 3 * r.error[0], "lambda_1 at rtol 1e-4 vs exact, within 3 error bars");
    /* the block averages alone would not cover it: the share is what makes the bar honest */
    assert_true(fabs(r.lambda[0] - want[0]) > 3 * r.stat_error[0]);

    /* an average that runs on (a target it cannot meet, to its cap of 80 intervals) keeps
     * checking one in 5 */
    r = lyap_case(1, 1e-4, 5, 80, &changes);
    printf("  rtol 1e-4, to the cap: %ld intervals averaged, %d checks\n", r.intervals, r.checks);
    assert_int_equal(r.intervals, 80);
    assert_int_equal(r.checks, 16);

    /* the options are checked */
    const double atol[2] = {1e-12, 1e-12};
    lyap_piece p = {0};
    const lyap_system sys = {.n = 2, .nswitch = 1, .switches = switching_function, .sides_changed = lp_sides,
                             .rhs = lp_rhs, .jacobian = lp_jacobian, .user = &p, .atol = atol};
    lyap_options opt = {.k = 1, .interval = T_PERIOD, .discard = 0, .intervals = 4, .blocks = 2, .rtol = 1e-6,
                        .tangent_atol = 1e-6, .max_steps = 1e5, .check_every = 5, .check_factor = 10};
    double y[2] = {1e-3, 0};
    lyap_result bad;
    char err[512];
    assert_int_equal(lyapunov_run(&sys, &opt, 1.0, y, &bad, err, sizeof err), GS_ERR_INPUT);
    assert_non_null(strstr(err, "one interval checked in 5 of 4"));
    opt.check_every = 2;
    opt.check_factor = 1;
    assert_int_equal(lyapunov_run(&sys, &opt, 1.0, y, &bad, err, sizeof err), GS_ERR_INPUT);
    assert_non_null(strstr(err, "1 times tighter"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_generic_integrator),
        cmocka_unit_test(test_unlocated),
        cmocka_unit_test(test_lyapunov_contact),
        cmocka_unit_test(test_tolerance_share),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
