/* test_plan.c — sweep plans (plan.h): counts, float ranges, list/lin/log, grid
 * order, zip, FILE:LINE refusals, continuation chains and shards.
 * tier: fast */
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "testutil.h"

#include "plan.h"

static char spec_path[64];

/* Write text as a spec file and load it. */
static gs_status load_text(const char *text, size_t max_jobs, sweep_plan *s, char *err, size_t errlen)
{
    snprintf(spec_path, sizeof spec_path, "/tmp/gs_test_plan_XXXXXX");
    int fd = mkstemp(spec_path);
    assert_true(fd >= 0);
    size_t n = strlen(text);
    assert_int_equal(write(fd, text, n), (ssize_t)n);
    close(fd);
    gs_status st = plan_load(spec_path, max_jobs, s, err, errlen);
    unlink(spec_path);
    return st;
}

/* Expect a refusal that names the file and line, and the key (if given). */
static void expect_refused(const char *text, size_t max_jobs, int line, const char *key)
{
    sweep_plan s;
    char err[1024] = "", where[96];
    gs_status st = load_text(text, max_jobs, &s, err, sizeof err);
    plan_free(&s);
    if (st != GS_ERR_INPUT) fail_msg("expected a refusal, got %d (%s) for:\n%s", st, err, text);
    snprintf(where, sizeof where, "%s:%d: ", spec_path, line);
    if (!strstr(err, where)) fail_msg("message '%s' does not start with '%s'", err, where);
    if (key && !strstr(err, key)) fail_msg("message '%s' does not name %s", err, key);
}

static void load_ok(const char *text, sweep_plan *s)
{
    char err[1024] = "";
    gs_status st = load_text(text, 1000000, s, err, sizeof err);
    if (st != GS_OK) fail_msg("load failed: %s", err);
}

static double value(const sweep_plan *s, int axis, size_t i) { return atof(s->axes[axis].values[i]); }

static void test_grid_counts_and_order(void **state)
{
    (void)state;
    sweep_plan s;
    load_ok("[model]\ntorque_Nm = 12\n[sweep]\nspeed_rpm = 400:800:100\nbacklash_um = 0, 10\n"
            "torque_fluct = lin(0, 0.2, 3)\n",
            &s);
    assert_int_equal(s.n_axes, 3);
    assert_int_equal(s.n_jobs, 5 * 2 * 3);
    assert_int_equal(s.n_units, s.n_jobs);
    /* first axis slowest: job = ((i0 · n1) + i1) · n2 + i2, and the config carries the values */
    for (size_t j = 0; j < s.n_jobs; j++) {
        size_t idx[PLAN_MAX_AXES];
        plan_indices(&s, j, idx);
        assert_int_equal((idx[0] * s.axes[1].n + idx[1]) * s.axes[2].n + idx[2], j);
        gs_config c;
        char err[256];
        assert_int_equal(plan_config(&s, j, &c, err, sizeof err), GS_OK);
        for (int a = 0; a < 3; a++)
            assert_close(config_get_user(&c, s.axes[a].key), value(&s, a, idx[a]), 1e-12, 1e-15, "axis value");
        assert_close(c.model.torque, 12.0, 0, 0, "base [model] value kept");
    }
    plan_free(&s);
}

static void test_float_ranges(void **state)
{
    (void)state;
    static const struct { const char *range; size_t n; double last; } cases[] = {
        {"0.1:0.3:0.1", 3, 0.3},   /* (0.3 − 0.1)/0.1 = 1.9999999999999998 in doubles */
        {"0:1:0.1", 11, 1.0},
        {"0:0.7:0.1", 8, 0.7},
        {"0:1:0.3", 4, 0.9},       /* the stop need not be on the grid */
        {"1:0:-0.25", 5, 0.0},     /* descending */
        {"0.05:0.05:1", 1, 0.05},  /* a single value */
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        char text[256];
        snprintf(text, sizeof text, "[sweep]\ntorque_fluct = %s\n", cases[c].range);
        sweep_plan s;
        load_ok(text, &s);
        if (s.n_jobs != cases[c].n) fail_msg("%s: %zu values, expected %zu", cases[c].range, s.n_jobs, cases[c].n);
        assert_close(value(&s, 0, s.n_jobs - 1), cases[c].last, 1e-12, 1e-14, cases[c].range);
        /* values are start + i·step (no accumulated rounding) */
        double a, b, h;
        assert_int_equal(sscanf(cases[c].range, "%lf:%lf:%lf", &a, &b, &h), 3);
        for (size_t i = 0; i < s.n_jobs; i++) assert_close(value(&s, 0, i), a + (double)i * h, 1e-11, 1e-14, "range value");
        plan_free(&s);
    }
}

static void test_lin_log_list(void **state)
{
    (void)state;
    sweep_plan s;
    load_ok("[sweep]\nspeed_rpm = lin(500, 1500, 5)\n", &s);
    assert_int_equal(s.n_jobs, 5);
    for (size_t i = 0; i < 5; i++) assert_close(value(&s, 0, i), 500 + 250.0 * (double)i, 1e-12, 0, "lin value");
    plan_free(&s);

    load_ok("[sweep]\nmesh_k = log(1e7, 1e10, 4)\n", &s);
    assert_int_equal(s.n_jobs, 4);
    for (size_t i = 0; i < 4; i++) assert_close(value(&s, 0, i), 1e7 * pow(10.0, (double)i), 1e-11, 0, "log value");
    plan_free(&s);

    load_ok("[sweep]\nspeed_rpm = lin(700, 900, 1)\n", &s);
    assert_int_equal(s.n_jobs, 1);
    assert_close(value(&s, 0, 0), 700, 0, 0, "lin with n = 1 is a");
    plan_free(&s);

    load_ok("[sweep]\nte_um = 5, 20,  12.5 ,40\nmesh_k_shape = harmonic, rectangular\n", &s);
    assert_int_equal(s.axes[0].n, 4);
    assert_close(value(&s, 0, 2), 12.5, 0, 0, "list item");
    assert_int_equal(s.axes[1].n, 2);
    assert_string_equal(s.axes[1].values[1], "rectangular");
    assert_int_equal(s.n_jobs, 8);
    gs_config c;
    char err[256];
    assert_int_equal(plan_config(&s, 7, &c, err, sizeof err), GS_OK);
    assert_int_equal(c.model.mesh_k_shape, MESH_K_RECTANGULAR);
    assert_close(c.model.te, 40e-6, 1e-12, 0, "list value in SI");
    plan_free(&s);

    /* a long list continues on indented lines after a trailing comma */
    load_ok("[sweep]\nspeed_rpm = 400, 500,\n  600, 700,\n  800\n", &s);
    assert_int_equal(s.n_jobs, 5);
    assert_close(value(&s, 0, 4), 800, 0, 0, "continued list");
    plan_free(&s);

    /* [run] keys are axes too */
    load_ok("[sweep]\nmax_steps = 1e8, 1e5\n", &s);
    assert_int_equal(plan_config(&s, 1, &c, err, sizeof err), GS_OK);
    assert_close(c.run.max_steps, 1e5, 0, 0, "run key axis");
    plan_free(&s);
}

static void test_zip(void **state)
{
    (void)state;
    sweep_plan s;
    load_ok("[sweep]\nmode = zip\nspeed_rpm = 400, 500, 600\ntorque_Nm = 5:15:5\n", &s);
    assert_int_equal(s.n_jobs, 3);
    gs_config c;
    char err[256];
    assert_int_equal(plan_config(&s, 2, &c, err, sizeof err), GS_OK);
    assert_close(config_get_user(&c, config_find(NULL, "speed_rpm")), 600, 1e-12, 0, "zip speed");
    assert_close(c.model.torque, 15, 0, 0, "zip torque");
    plan_free(&s);
    /* unequal lengths: refused at the line of the axis that differs */
    expect_refused("[sweep]\nmode = zip\nspeed_rpm = 400, 500, 600\ntorque_Nm = 5:20:5\n", 1000000, 4, "torque_Nm");
}

static void test_refusals(void **state)
{
    (void)state;
    expect_refused("[sweep]\nspeed_rpm = 3:1:1\n", 1000000, 2, "speed_rpm");         /* empty range */
    expect_refused("[sweep]\n\nspeed_rpm = 1:3:0\n", 1000000, 3, "speed_rpm");        /* zero step */
    expect_refused("[sweep]\nspeed_rpm = 500, -100\n", 1000000, 2, "speed_rpm");      /* out of range */
    expect_refused("[sweep]\nteeth_pinion = 40, 44.5\n", 1000000, 2, "teeth_pinion"); /* not whole */
    expect_refused("[sweep]\nspeed_rpm = 500, fast\n", 1000000, 2, "speed_rpm");      /* not a number */
    expect_refused("[sweep]\nspeed_rpm = lin(1, 2)\n", 1000000, 2, "speed_rpm");
    expect_refused("[sweep]\nmesh_k = log(0, 10, 3)\n", 1000000, 2, "mesh_k");
    expect_refused("[sweep]\nmesh_k_shape = harmonic, square\n", 1000000, 2, "mesh_k_shape");
    expect_refused("[sweep]\nspeed_rpm = 500\nwarp_factor = 1, 2\n", 1000000, 3, "warp_factor");
    expect_refused("[sweep]\nspeed_rpm = 500\nspeed_rpm = 600\n", 1000000, 3, "speed_rpm");    /* twice */
    expect_refused("[sweep]\nmode = spiral\n", 1000000, 2, "mode");
    expect_refused("[sweep]\ncontinuation = up, down\n", 1000000, 2, "continuation");
    expect_refused("[output]\nkeep_timeseries = 0, 9\n[sweep]\nspeed_rpm = 1:3:1\n", 1000000, 2, "keep_timeseries");
    expect_refused("[output]\nkeep_everything = 1\n", 1000000, 2, NULL);
    /* more than --max-jobs: refused at the axis that crosses the limit */
    expect_refused("[sweep]\nspeed_rpm = 1:100:1\ntorque_Nm = 1:100:1\n", 5000, 3, "max-jobs");
    expect_refused("[sweep]\nspeed_rpm = 1:100000:1\n", 5000, 2, "max-jobs");
    /* a cross-key check on a job: teeth_gear must exceed teeth_pinion (job 1 breaks it);
     * the message points at the key it names and says which job */
    expect_refused("[model]\nteeth_gear = 60\n[sweep]\nteeth_pinion = 45, 60\n", 1000000, 2, "job 1: teeth_pinion = 60");
    expect_refused("[sweep]\nteeth_gear = 60, 44\n", 1000000, 2, "teeth_gear");
    /* continuation needs whole-period windows */
    expect_refused("[run]\ncontinuation = up\n[sweep]\nspeed_rpm = 500, 600\n", 1000000, 2, "record_periods");
    expect_refused("[run]\ncontinuation = up\nrecord_periods = 8.5\n[sweep]\nspeed_rpm = 500, 600\n", 1000000, 3,
                   "record_periods");
    expect_refused("[run]\ncontinuation = both\nrecord_periods = 8\ntransient_periods = 0.5\n[sweep]\nspeed_rpm = 5, 6\n",
                   1000000, 4, "transient_periods");
}

static void test_keep_and_poincare_count(void **state)
{
    (void)state;
    sweep_plan s;
    load_ok("[run]\ntransient_periods = 3\nrecord_periods = 5\n[sweep]\nspeed_rpm = 1:4:1\n"
            "[output]\nkeep_timeseries = 3, 1, 3\n",
            &s);
    assert_int_equal(s.n_keep, 2);
    assert_true(plan_keep_timeseries(&s, 1) && plan_keep_timeseries(&s, 3));
    assert_false(plan_keep_timeseries(&s, 0) || plan_keep_timeseries(&s, 2));
    /* a window of 5 common periods holds 6 stroboscopic samples (both ends) */
    assert_int_equal(s.min_poincare_samples, 6);
    plan_free(&s);
    /* the paper's 50 ms window at 400 r/min (shaft period 150 ms): one sample */
    load_ok("[sweep]\nspeed_rpm = 400, 4000\n", &s);
    assert_int_equal(s.min_poincare_samples, 1);
    assert_int_equal(s.min_poincare_job, 0);
    plan_free(&s);
}

/* Every unit in exactly one chain, in order along the first axis, and every chain in
 * exactly one shard. */
static void check_chains(const char *text, int down_first_dir)
{
    sweep_plan s;
    load_ok(text, &s);
    const size_t len = plan_chain_length(&s);
    assert_int_equal(s.n_chains * len, s.n_units);
    int *seen = calloc(s.n_units, sizeof *seen);
    for (size_t c = 0; c < s.n_chains; c++) {
        size_t prev_i0 = 0;
        for (size_t pos = 0; pos < len; pos++) {
            size_t u = plan_chain_unit(&s, c, pos), idx[PLAN_MAX_AXES], idx0[PLAN_MAX_AXES];
            assert_true(u < s.n_units);
            seen[u]++;
            assert_int_equal(plan_unit_chain(&s, u), c);
            plan_indices(&s, u / (size_t)s.n_dir, idx);
            plan_indices(&s, plan_chain_unit(&s, c, 0) / (size_t)s.n_dir, idx0);
            for (int a = 1; a < s.n_axes && s.mode == PLAN_GRID; a++) assert_int_equal(idx[a], idx0[a]); /* others fixed */
            const int down = s.n_dir == 2 ? (int)(u % 2) : down_first_dir;
            if (pos > 0) assert_int_equal(idx[0], down ? prev_i0 - 1 : prev_i0 + 1);
            prev_i0 = idx[0];
        }
    }
    for (size_t u = 0; u < s.n_units; u++) assert_int_equal(seen[u], 1);
    for (int n = 1; n <= 4; n++)
        for (size_t c = 0; c < s.n_chains; c++) {
            int owners = 0;
            for (int k = 1; k <= n; k++) owners += plan_chain_in_shard(c, k, n);
            assert_int_equal(owners, 1);
        }
    free(seen);
    plan_free(&s);
}

static void test_chains_and_shards(void **state)
{
    (void)state;
    check_chains("[run]\nrecord_periods = 4\ncontinuation = both\n[sweep]\nspeed_rpm = 500:900:100\nbacklash_um = 0, 5, 10\n", 0);
    check_chains("[run]\nrecord_periods = 4\ncontinuation = up\n[sweep]\nspeed_rpm = 500:900:100\nbacklash_um = 0, 5\n", 0);
    check_chains("[run]\nrecord_periods = 4\ncontinuation = down\n[sweep]\nspeed_rpm = 500:900:100\n", 1);
    check_chains("[run]\nrecord_periods = 4\ncontinuation = up\n[sweep]\nmode = zip\nspeed_rpm = 500:900:100\n"
                 "torque_Nm = 1:5:1\n", 0);
    check_chains("[sweep]\nspeed_rpm = 500:900:100\nbacklash_um = 0, 5\n", 0); /* no continuation */
    sweep_plan s;
    load_ok("[run]\nrecord_periods = 4\ncontinuation = both\n[sweep]\nspeed_rpm = 500:900:100\nbacklash_um = 0, 5, 10\n", &s);
    assert_int_equal(s.n_dir, 2);
    assert_int_equal(s.n_units, 30);
    assert_int_equal(s.n_chains, 6);
    /* chain 1 runs down: it starts at the last speed */
    size_t idx[PLAN_MAX_AXES];
    plan_indices(&s, plan_chain_unit(&s, 1, 0) / 2, idx);
    assert_int_equal(idx[0], 4);
    plan_free(&s);
}

/* Repeated keys, sections and `mode` are refused like a repeated axis, naming both lines;
 * a section line without ']' is reported on its own line; lines up to inih's 199
 * characters are read, longer ones refused. */
static void expect_twice(const char *text, int line, int first, const char *key)
{
    char first_at[64];
    snprintf(first_at, sizeof first_at, "first at line %d", first);
    sweep_plan s;
    char err[1024] = "";
    gs_status st = load_text(text, 1000000, &s, err, sizeof err);
    plan_free(&s);
    if (st != GS_ERR_INPUT || !strstr(err, first_at)) fail_msg("expected '%s' in a refusal, got %d: %s", first_at, st, err);
    expect_refused(text, 1000000, line, key);
}

static void test_syntax_refusals(void **state)
{
    (void)state;
    expect_twice("[model]\nmass_pinion = 1\nmass_gear = 2\nmass_pinion = 3\n", 4, 2, "mass_pinion");
    expect_twice("[run]\nrecord_periods = 10\n\nrecord_periods = 20\n", 4, 2, "record_periods");
    expect_twice("[model]\nmass_pinion = 1\n[run]\nrtol = 1e-8\n[model]\nmass_gear = 2\n", 5, 1, "[model]");
    expect_twice("[sweep]\nmode = zip\nspeed_rpm = 500, 600\nmode = grid\n", 4, 2, "mode");
    expect_twice("[output]\nkeep_timeseries = 0\nkeep_timeseries = 1\n[sweep]\nspeed_rpm = 1:3:1\n", 3, 2,
                 "keep_timeseries");
    /* a section line without ']': that line, not the key after it */
    expect_refused("[run]\nrtol = 1e-8\n[model\nmass_pinion = 1\n", 1000000, 3, "[model");
    expect_refused("[model ; comment]\nmass_pinion = 1\n", 1000000, 1, "[model");
    /* a NUL byte: not a text file */
    {
        static const char text[] = "[model]\nmass_pinion = 1\0\n";
        sweep_plan s;
        char err[1024] = "";
        assert_int_equal(plan_parse("nul.ini", text, sizeof text - 1, 10, &s, err, sizeof err), GS_ERR_INPUT);
        assert_non_null(strstr(err, "nul.ini:2: "));
        plan_free(&s);
    }
    /* line length: 199 characters are read (with or without CR LF), 200 refused on their line */
    char line199[256], text[512];
    for (int crlf = 0; crlf < 2; crlf++) {
        const char *eol = crlf ? "\r\n" : "\n";
        snprintf(line199, sizeof line199, "; %0197d", 0);
        assert_int_equal(strlen(line199), 199);
        snprintf(text, sizeof text, "[model]%s%s%smass_pinion = 1%s", eol, line199, eol, eol);
        sweep_plan s;
        load_ok(text, &s);
        plan_free(&s);
        snprintf(text, sizeof text, "[model]%s%s0%smass_pinion = 1%s", eol, line199, eol, eol);
        expect_refused(text, 1000000, 2, "longer than 199 characters");
    }
    /* keys may repeat across sections only as what they are: the same key twice is refused
     * even when the values agree */
    expect_twice("[model]\nmass_pinion = 1\nmass_pinion = 1\n", 3, 2, "mass_pinion");
}

/* A long list over continuation lines is gathered whole, in order. */
static void test_long_continued_list(void **state)
{
    (void)state;
    enum { N = 20000 };
    size_t cap = 64 + (size_t)N * 16, n = 0;
    char *text = malloc(cap);
    assert_non_null(text);
    n += (size_t)snprintf(text + n, cap - n, "[sweep]\nspeed_rpm = ");
    for (int i = 0; i < N; i++)
        n += (size_t)snprintf(text + n, cap - n, "%d%s", 100 + i, i + 1 < N ? ",\n  " : "\n");
    sweep_plan s;
    char err[1024] = "";
    gs_status st = plan_parse("long.ini", text, n, 1000000, &s, err, sizeof err);
    if (st != GS_OK) fail_msg("%s", err);
    assert_int_equal(s.n_axes, 1);
    assert_int_equal(s.axes[0].n, N);
    for (int i = 0; i < N; i++) assert_int_equal(atoi(s.axes[0].values[i]), 100 + i);
    plan_free(&s);
    free(text);
}

static void test_hash_is_of_the_text(void **state)
{
    (void)state;
    sweep_plan a, b;
    load_ok("[sweep]\nspeed_rpm = 500, 600\n", &a);
    load_ok("[sweep]\nspeed_rpm = 500, 600\n; a comment changes the spec as given\n", &b);
    assert_true(a.hash != b.hash);
    assert_true(a.hash == plan_hash(a.text, a.text_len));
    plan_free(&a);
    plan_free(&b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_grid_counts_and_order), cmocka_unit_test(test_float_ranges),
        cmocka_unit_test(test_lin_log_list),          cmocka_unit_test(test_zip),
        cmocka_unit_test(test_refusals),              cmocka_unit_test(test_keep_and_poincare_count),
        cmocka_unit_test(test_chains_and_shards),     cmocka_unit_test(test_hash_is_of_the_text),
        cmocka_unit_test(test_syntax_refusals),       cmocka_unit_test(test_long_continued_list),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
