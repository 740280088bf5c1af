/* cli_options.c — the command-line parser of every command (include/cli_options.h). */
#include "cli_options.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "numtext.h"

/* The option spelt by the len bytes at arg (its name or its alias), or NULL. */
static const cli_option *find_option(const cli_command *c, const char *arg, size_t len)
{
    for (int i = 0; i < c->n_options; i++) {
        const cli_option *o = &c->options[i];
        if ((strlen(o->name) == len && !strncmp(o->name, arg, len)) ||
            (o->alias && strlen(o->alias) == len && !strncmp(o->alias, arg, len)))
            return o;
    }
    return NULL;
}

static int is_choice(const char *const *choices, const char *v)
{
    for (int i = 0; choices[i]; i++)
        if (!strcmp(choices[i], v)) return 1;
    return 0;
}

static int append(cli_list *l, const char *v)
{
    if (l->n >= CLI_LIST_MAX) return -1;
    l->item[l->n++] = v;
    return 0;
}

/* The value v of option o (spelt `as`) into its target. */
static gs_status take_value(const cli_option *o, const char *as, const char *v, char *err, size_t errlen)
{
    switch (o->kind) {
    case CLI_TEXT:
        if (o->choices && !is_choice(o->choices, v))
            return gs_fail(err, errlen, GS_ERR_INPUT, "%s needs %s, not '%s'", as, o->needs, v);
        *(const char **)o->to = v;
        return GS_OK;
    case CLI_LIST:
        if (append(o->to, v) != 0)
            return gs_fail(err, errlen, GS_ERR_INPUT, "too many %s options (at most %d)", as, CLI_LIST_MAX);
        return GS_OK;
    case CLI_COUNT: {
        uint64_t x;
        if (numtext_whole(v, (uint64_t)o->lo, (uint64_t)o->hi, &x) != NUMTEXT_OK)
            return gs_fail(err, errlen, GS_ERR_INPUT, "%s needs %s from %ld to %ld, not '%s'", as, o->needs, o->lo,
                           o->hi, v);
        *(long *)o->to = (long)x;
        return GS_OK;
    }
    case CLI_CHECKED:
        if (o->check(v, o->to) != 0)
            return gs_fail(err, errlen, GS_ERR_INPUT, "%s needs %s, not '%s'", as, o->needs, v);
        return GS_OK;
    default:
        return gs_fail(err, errlen, GS_ERR_INTERNAL, "%s: no value expected", as);
    }
}

/* One option at argv[*i] (advanced past its value when that is the next argument). */
static gs_status take_option(const cli_command *c, int argc, char **argv, int *i, char *err, size_t errlen)
{
    const char *arg = argv[*i];
    const char *eq = arg[1] == '-' ? strchr(arg, '=') : NULL;
    size_t len = eq ? (size_t)(eq - arg) : strlen(arg);
    const char *v = eq ? eq + 1 : NULL;
    const cli_option *o = find_option(c, arg, len);
    if (!o && arg[1] != '-' && arg[2]) {
        /* a one-letter option with its value attached: -j4 */
        o = find_option(c, arg, 2);
        if (o && o->kind != CLI_FLAG && o->kind != CLI_REFUSED) {
            len = 2;
            v = arg + 2;
        } else {
            o = NULL;
        }
    }
    if (!o) return gs_fail(err, errlen, GS_ERR_INPUT, "unknown option '%s'", arg);
    char as[64];
    snprintf(as, sizeof as, "%.*s", (int)len, arg);
    if (o->kind == CLI_REFUSED) return gs_fail(err, errlen, GS_ERR_INPUT, "takes no %s: %s", o->name, o->needs);
    if (o->kind == CLI_FLAG) {
        if (v) return gs_fail(err, errlen, GS_ERR_INPUT, "%s takes no value", as);
        *(int *)o->to = 1;
        return GS_OK;
    }
    if (!v) {
        if (*i + 1 >= argc && o->kind == CLI_COUNT)
            return gs_fail(err, errlen, GS_ERR_INPUT, "%s needs %s from %ld to %ld", as, o->needs, o->lo, o->hi);
        if (*i + 1 >= argc) return gs_fail(err, errlen, GS_ERR_INPUT, "%s needs %s", as, o->needs);
        v = argv[++*i];
    }
    return take_value(o, as, v, err, errlen);
}

/* What the command line lacks: an operand, then a required option. */
static gs_status check_complete(const cli_command *c, char *err, size_t errlen)
{
    if (c->operands && c->operands->n < c->min_operands)
        return gs_fail(err, errlen, GS_ERR_INPUT, "a %s is required; usage: gearsweep %s", c->operand, c->synopsis);
    for (int i = 0; i < c->n_options; i++) {
        const cli_option *o = &c->options[i];
        if (o->required && o->kind == CLI_TEXT && !*(const char **)o->to)
            return gs_fail(err, errlen, GS_ERR_INPUT, "%s %s is required; usage: gearsweep %s", o->name, o->value,
                           c->synopsis);
    }
    return GS_OK;
}

gs_status cli_options_parse(const cli_command *c, int argc, char **argv, int first, char *err, size_t errlen)
{
    for (int i = first; i < argc; i++) {
        const char *arg = argv[i];
        if (arg[0] == '-' && arg[1] != '\0') {
            const gs_status st = take_option(c, argc, argv, &i, err, errlen);
            if (st != GS_OK) return st;
            continue;
        }
        if (!c->operands || c->operands->n >= c->max_operands) {
            if (!c->operands || c->max_operands < 1)
                return gs_fail(err, errlen, GS_ERR_INPUT, "unexpected argument '%s'", arg);
            if (c->max_operands > 1)
                return gs_fail(err, errlen, GS_ERR_INPUT, "unexpected argument '%s' (at most %d %s arguments)", arg,
                               c->max_operands, c->operand);
            return gs_fail(err, errlen, GS_ERR_INPUT, "unexpected argument '%s' (one %s%s)", arg, c->operand,
                           c->min_operands ? "" : " at most");
        }
        append(c->operands, arg);
    }
    return check_complete(c, err, errlen);
}
