/* cli.h — the gearsweep command line: parses arguments, runs a subcommand, returns the
 * process exit code.  Only this layer (and main) prints. */
#ifndef GS_CLI_H
#define GS_CLI_H

#include <signal.h>

/* The program's version, as `--version` prints it and the manifests record it. */
#define GEARSWEEP_VERSION "0.1.0"

int cli_main(int argc, char **argv);

/* The synopsis of a command as `gearsweep --help` lists it ("run SPEC -o DIR …"), for the
 * messages of cli_options.h; the name itself for a command it does not know. */
const char *cli_synopsis(const char *command);

/* The signals that interrupt a long command (SIGINT, SIGTERM, SIGHUP: a closed terminal or
 * ssh session) caught by handler, with SA_RESTART (a signal must not turn a write into an
 * error); the actions they had are kept in *saved for cli_restore_signals. */
typedef struct {
    struct sigaction action[3];
} cli_saved_signals;
void cli_catch_signals(void (*handler)(int), cli_saved_signals *saved);
void cli_restore_signals(const cli_saved_signals *saved);

#endif
