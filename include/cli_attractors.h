/* cli_attractors.h — the `gearsweep attractors` subcommand (src/cli_attractors.c),
 * dispatched by cli_main. */
#ifndef GS_CLI_ATTRACTORS_H
#define GS_CLI_ATTRACTORS_H

/* argv[1] is "attractors"; returns the process exit code (0 ok, 1 a read or write failure,
 * 2 bad input). */
int cli_attractors(int argc, char **argv);

#endif
