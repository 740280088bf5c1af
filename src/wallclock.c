/* wallclock.c — wallclock.h on POSIX clock_gettime(CLOCK_MONOTONIC). */
#include "wallclock.h"

#include <time.h>

double wallclock_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
