/* cli_hbm.h — the `gearsweep hbm` subcommand (src/cli_hbm.c), dispatched by cli_main. */
#ifndef GS_CLI_HBM_H
#define GS_CLI_HBM_H

/* argv[1] is "hbm"; returns the process exit code (0 ok, 1 solver failure or an
 * incomplete curve — outputs are still written —, 2 bad input). */
int cli_hbm(int argc, char **argv);

#endif
