/* main.c — process set-up that must happen once before any thread, then the CLI. */
#include "cli.h"
#include "spectrum.h"

int main(int argc, char **argv)
{
    spectrum_global_init();
    return cli_main(argc, argv);
}
