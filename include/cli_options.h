/* cli_options.h — the one parser of every command's arguments (src/cli_options.c).
 *
 * A command lists its options in a table (cli_option) and names its operands (SPEC, DIR…);
 * cli_options_parse fills the targets and says, in the same words for every command:
 *   unknown option '--x'
 *   --set needs KEY=VALUE                               an option's value is missing
 *   -j needs a thread count from 1 to 4096, not '0'     the value is not one (a count is
 *                                                       read by numtext.h: never wrapped)
 *   --force takes no value                              --force=…
 *   takes no --set: <why>                               an option the command refuses
 *   too many --set options (at most 256)
 *   unexpected argument 'b' (one SPEC file at most)     an operand too many
 *   a SPEC file is required; usage: gearsweep run …     an operand missing
 *   -o DIR is required; usage: gearsweep run …          a required option missing
 * A value is the next argument, or follows '=' (--set=KEY=VALUE), or is attached to a
 * one-letter option (-j4).  "-" alone is an operand.  Options and operands mix in any
 * order; an option given twice keeps the last value.  `CMD --help` is the dispatcher's
 * (cli.c), before any parsing.
 */
#ifndef GS_CLI_OPTIONS_H
#define GS_CLI_OPTIONS_H

#include "status.h"

typedef enum {
    CLI_FLAG,       /* no value: *(int *)to = 1 */
    CLI_TEXT,       /* a value: *(const char **)to — one of `choices` when they are given */
    CLI_LIST,       /* a value each time the option is given, appended to *(cli_list *)to */
    CLI_COUNT,      /* a whole number in [lo, hi] (0 ≤ lo): *(long *)to; `needs` names it ("a
                     * thread count"), the message adds "from lo to hi" */
    CLI_CHECKED,    /* a value that check() accepts (returns 0), which stores it in to */
    CLI_REFUSED     /* not taken by this command: `needs` says why */
} cli_kind;

enum { CLI_LIST_MAX = 256 };

/* The values of a repeatable option, or a command's operands, in the order given. */
typedef struct {
    const char *item[CLI_LIST_MAX];
    int n;
} cli_list;

typedef struct {
    const char *name;               /* "--max-jobs", or one letter: "-o" */
    const char *alias;              /* another spelling ("--output"), or NULL */
    cli_kind kind;
    void *to;                       /* where the value goes (see cli_kind) */
    const char *value;              /* its placeholder, for "-o DIR is required" */
    const char *needs;              /* what the value must be ("a directory"); CLI_REFUSED: why */
    long lo, hi;                    /* CLI_COUNT */
    const char *const *choices;     /* CLI_TEXT: the admissible values (NULL-terminated), or NULL */
    int (*check)(const char *value, void *to);  /* CLI_CHECKED */
    int required;                   /* CLI_TEXT: the command cannot run without it */
} cli_option;

/* A command line: options, and operands of one kind (`operand`, e.g. "SPEC file"), at
 * least min_operands and at most max_operands (≤ CLI_LIST_MAX) of them. */
typedef struct {
    const char *synopsis;           /* "run SPEC -o DIR …", the usage a missing argument shows */
    const cli_option *options;
    int n_options;
    const char *operand;
    int min_operands, max_operands;
    cli_list *operands;
} cli_command;

/* Parse argv[first …] against c.  Targets of options not given keep what they held (the
 * caller's defaults); lists and operands are appended to.  GS_ERR_INPUT with one of the
 * messages above in err, without the "gearsweep CMD: " the caller puts before it. */
gs_status cli_options_parse(const cli_command *c, int argc, char **argv, int first, char *err, size_t errlen);

#endif
