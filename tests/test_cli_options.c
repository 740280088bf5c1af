/* test_cli_options.c — the command-line parser of cli_options.h on a command with one option
 * of each kind: values in every spelling (next argument, --name=value, -jN), operands mixed
 * with options, defaults kept, and each mistake refused with its message.
 * tier: fast
 */
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "cli_options.h"

typedef struct {
    int force;
    const char *out, *mode;
    cli_list sets, operands;
    long count;
    int pair[2];
} parsed;

static const char *const modes[] = {"up", "down", NULL};

static int parse_pair(const char *v, void *to)
{
    int *p = to, used = 0;
    return sscanf(v, "%d/%d%n", &p[0], &p[1], &used) == 2 && v[used] == '\0' ? 0 : -1;
}

/* Parse the words of `line` (blank-separated) after "gearsweep test"; the status, with the
 * message in err. */
static gs_status parse(const char *line, parsed *p, char *err, size_t errlen)
{
    static char buf[8192];
    static char *argv[300] = {"gearsweep", "test"};
    int argc = 2;
    snprintf(buf, sizeof buf, "%s", line);
    for (char *w = strtok(buf, " "); w && argc < 300; w = strtok(NULL, " ")) argv[argc++] = w;
    memset(p, 0, sizeof *p);
    p->count = 7;
    const cli_option options[] = {
        {.name = "--force", .kind = CLI_FLAG, .to = &p->force},
        {.name = "-o", .alias = "--output", .kind = CLI_TEXT, .to = &p->out, .value = "DIR", .needs = "a directory",
         .required = 1},
        {.name = "--mode", .kind = CLI_TEXT, .to = &p->mode, .needs = "up or down", .choices = modes},
        {.name = "--set", .kind = CLI_LIST, .to = &p->sets, .needs = "KEY=VALUE"},
        {.name = "-j", .kind = CLI_COUNT, .to = &p->count, .needs = "a count", .lo = 1, .hi = 8},
        {.name = "--pair", .kind = CLI_CHECKED, .to = p->pair, .needs = "K/N", .check = parse_pair},
        {.name = "--no", .kind = CLI_REFUSED, .needs = "not here"},
    };
    const cli_command c = {.synopsis = "test FILE -o DIR", .options = options,
                           .n_options = sizeof options / sizeof *options, .operand = "FILE", .min_operands = 1,
                           .max_operands = 2, .operands = &p->operands};
    err[0] = '\0';
    return cli_options_parse(&c, argc, argv, 2, err, errlen);
}

static void test_values(void **state)
{
    (void)state;
    parsed p;
    char err[512];
    assert_int_equal(parse("a --set x=1 -o out --set=y=2 b --force --mode down -j4 --pair 2/3", &p, err, sizeof err),
                     GS_OK);
    assert_int_equal(p.operands.n, 2);
    assert_string_equal(p.operands.item[0], "a");
    assert_string_equal(p.operands.item[1], "b");
    assert_int_equal(p.sets.n, 2);
    assert_string_equal(p.sets.item[0], "x=1");
    assert_string_equal(p.sets.item[1], "y=2");
    assert_string_equal(p.out, "out");
    assert_string_equal(p.mode, "down");
    assert_int_equal(p.force, 1);
    assert_int_equal(p.count, 4);
    assert_int_equal(p.pair[0], 2);
    assert_int_equal(p.pair[1], 3);
    /* the alias, the last of two values, a value that starts with '-', defaults kept */
    assert_int_equal(parse("--output=first a -o -dir -j 8", &p, err, sizeof err), GS_OK);
    assert_string_equal(p.out, "-dir");
    assert_int_equal(p.count, 8);
    assert_int_equal(parse("- -o d", &p, err, sizeof err), GS_OK);
    assert_string_equal(p.operands.item[0], "-");
    assert_int_equal(p.count, 7);
    assert_null(p.mode);
    assert_int_equal(p.force, 0);
}

/* Each mistake: GS_ERR_INPUT and exactly this message. */
static void expect(const char *line, const char *message)
{
    parsed p;
    char err[512];
    if (parse(line, &p, err, sizeof err) != GS_ERR_INPUT) fail_msg("'%s' accepted", line);
    if (strcmp(err, message)) fail_msg("'%s': got \"%s\", expected \"%s\"", line, err, message);
}

static void test_mistakes(void **state)
{
    (void)state;
    expect("a -o d --bogus", "unknown option '--bogus'");
    expect("a -o d --", "unknown option '--'");
    expect("a -o d -x", "unknown option '-x'");
    expect("a -o d --forced", "unknown option '--forced'");
    expect("a --set", "--set needs KEY=VALUE");
    expect("a -o", "-o needs a directory");
    expect("a --output", "--output needs a directory");
    expect("a -o d -j 0", "-j needs a count from 1 to 8, not '0'");
    expect("a -o d -j9", "-j needs a count from 1 to 8, not '9'");
    expect("a -o d -j 2.5", "-j needs a count from 1 to 8, not '2.5'");
    expect("a -o d -j x", "-j needs a count from 1 to 8, not 'x'");
    /* past any integer type: refused as it is written, not wrapped into range */
    expect("a -o d -j 4294967297", "-j needs a count from 1 to 8, not '4294967297'");
    expect("a -o d -j 18446744073709551617", "-j needs a count from 1 to 8, not '18446744073709551617'");
    expect("a -o d -j", "-j needs a count from 1 to 8");
    expect("a -o d --mode sideways", "--mode needs up or down, not 'sideways'");
    expect("a -o d --pair 2", "--pair needs K/N, not '2'");
    expect("a -o d --force=1", "--force takes no value");
    expect("a -o d --no", "takes no --no: not here");
    expect("a b c -o d", "unexpected argument 'c' (at most 2 FILE arguments)");
    expect("-o d", "a FILE is required; usage: gearsweep test FILE -o DIR");
    expect("a", "-o DIR is required; usage: gearsweep test FILE -o DIR");
    char line[4096] = "a -o d";
    for (int i = 0; i <= CLI_LIST_MAX; i++) strcat(line, " --set=k=v");
    expect(line, "too many --set options (at most 256)");
}

/* A command of one operand at most, and one that takes none. */
static void test_operand_counts(void **state)
{
    (void)state;
    char *argv[] = {"gearsweep", "one", "a", "b", NULL};
    char err[256];
    cli_list ops = {.n = 0};
    cli_command c = {.synopsis = "one [FILE]", .operand = "SPEC file", .max_operands = 1, .operands = &ops};
    assert_int_equal(cli_options_parse(&c, 4, argv, 2, err, sizeof err), GS_ERR_INPUT);
    assert_string_equal(err, "unexpected argument 'b' (one SPEC file at most)");
    ops.n = 0;
    c.min_operands = 1;
    assert_int_equal(cli_options_parse(&c, 4, argv, 2, err, sizeof err), GS_ERR_INPUT);
    assert_string_equal(err, "unexpected argument 'b' (one SPEC file)");
    const cli_command none = {.synopsis = "none"};
    assert_int_equal(cli_options_parse(&none, 4, argv, 2, err, sizeof err), GS_ERR_INPUT);
    assert_string_equal(err, "unexpected argument 'a'");
    assert_int_equal(cli_options_parse(&none, 2, argv, 2, err, sizeof err), GS_OK);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_values),
        cmocka_unit_test(test_mistakes),
        cmocka_unit_test(test_operand_counts),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
