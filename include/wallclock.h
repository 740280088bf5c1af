/* wallclock.h — elapsed wall time for the run times that sweeps and `sim` report.
 *
 * A monotonic clock: it does not jump when the system time is set, so the difference of
 * two readings is the time that passed between them. */
#ifndef GS_WALLCLOCK_H
#define GS_WALLCLOCK_H

/* Seconds on the monotonic clock since an unspecified start; only differences mean
 * anything. */
double wallclock_seconds(void);

#endif
