/* cli.h — the gearsweep command line: parses arguments, runs a subcommand, returns the
 * process exit code.  Only this layer (and main) prints. */
#ifndef GS_CLI_H
#define GS_CLI_H

/* The program's version, as `--version` prints it and the manifests record it. */
#define GEARSWEEP_VERSION "0.1.0"

int cli_main(int argc, char **argv);

/* The synopsis of a command as `gearsweep --help` lists it ("run SPEC -o DIR …"), for the
 * messages of cli_options.h; the name itself for a command it does not know. */
const char *cli_synopsis(const char *command);

#endif
