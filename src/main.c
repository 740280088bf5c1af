/* main.c — process set-up that must happen once before any thread, then the CLI. */
#include "cli.h"
#include "spectrum.h"

int main(int argc, char **argv)
{
    spectrum_global_init();
    const int rc = cli_main(argc, argv);
    spectrum_thread_release(); /* the main thread's (gearsweep sim) */
    return rc;
}
