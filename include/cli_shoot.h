/* cli_shoot.h — the `gearsweep shoot` subcommand (src/cli_shoot.c), dispatched by cli_main. */
#ifndef GS_CLI_SHOOT_H
#define GS_CLI_SHOOT_H

/* argv[1] is "shoot"; returns the process exit code (0 ok; 1 no orbit found at a start, or a
 * branch ended in a Newton failure — what was found is written —; 2 bad input). */
int cli_shoot(int argc, char **argv);

#endif
