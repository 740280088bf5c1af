/* nvector_kernels.h — faster serial vector kernels for the SUNDIALS solvers of integ.c.
 *
 * Debian 12's SUNDIALS 6.4.1 libraries are compiled without optimisation (-O0), and with
 * a state of ten elements a solver step is mostly calls of the serial vector operations
 * (even with an optimised SUNDIALS, `make sundials`, they are a third of the solver's own
 * work).  SUNDIALS lets a vector carry its own operations: these replace the hot ones by
 * the same arithmetic in the same order, compiled with the project's flags, so a solver's
 * results are bit for bit those of nvector_serial.c (tests/test_nvector_kernels.c). */
#ifndef GS_NVECTOR_KERNELS_H
#define GS_NVECTOR_KERNELS_H

#include <sundials/sundials_nvector.h>

/* Give the serial vector v (N_VNew_Serial) the kernels of this module; vectors cloned
 * from v afterwards inherit them.  The linear combination of the state's length (and its
 * multiples) uses AVX where the processor has it (nvector_kernels_wide), pairs of SSE2
 * lanes elsewhere: the same results either way. */
void nvector_kernels_install(N_Vector v);

/* The same with the width chosen: wide = 0 the two-lane kernels on any processor, 1 the
 * AVX ones (only where nvector_kernels_wide() says the processor has them) — for the
 * tests that compare the two. */
void nvector_kernels_install_width(N_Vector v, int wide);

/* 1 if this processor runs the AVX kernels (x86-64 with AVX), else 0. */
int nvector_kernels_wide(void);

/* w_i = 1/(rtol |y_i| + atol_i) for serial vectors of one length: the weights of SUNDIALS'
 * scalar-relative, vector-absolute tolerances (|y|, then rtol·|y| + 1·atol, then the
 * reciprocal), the same to the bit, in one pass.  0, or −1 where a denominator is not
 * positive (the solvers' own test). */
int nvector_kernels_error_weights(realtype rtol, N_Vector y, N_Vector atol, N_Vector w);

/* 1 if every element of the state x (MODEL_NSTATE of them) is finite, and with nonzero
 * also not zero; else 0. */
int nvector_kernels_all_finite(const realtype *x, int nonzero);

#endif
