/* nvector_kernels.h — faster serial vector kernels for the SUNDIALS solvers of integ.c.
 *
 * Debian 12's SUNDIALS 6.4.1 libraries are compiled without optimisation (-O0), and with
 * a state of ten elements a solver step is mostly calls of the serial vector operations.  SUNDIALS lets a vector carry its own operations: these replace the hot
 * ones by the same arithmetic in the same order, compiled with the project's flags, so a
 * solver's results are bit for bit those of nvector_serial.c. */
#ifndef GS_NVECTOR_KERNELS_H
#define GS_NVECTOR_KERNELS_H

#include <sundials/sundials_nvector.h>

/* Give the serial vector v (N_VNew_Serial) the kernels of this module; vectors cloned
 * from v afterwards inherit them. */
void nvector_kernels_install(N_Vector v);

#endif
