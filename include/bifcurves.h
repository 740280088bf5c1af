/* bifcurves.h — bifurcation curves in two parameters (MODEL.md §12): the folds, period
 * doublings, Neimark–Sacker points and grazings of a continuation in shoot.param (λ₁)
 * followed along a second [model] parameter (λ₂ = shoot.curve_param).
 *
 * Method: one continuation per value of λ₂ on the grid curve_from : curve_step : curve_to
 * (a slice; the slices in parallel, each from its own start), then the slices' points of
 * each kind (and period, and for a grazing its contact) joined into curves:
 *  - between neighbouring slices the points are paired in their order along λ₁ (curves of
 *    one kind do not cross), at the least total displacement, a point left over costing
 *    half the λ₁ range;
 *  - points left over on one side come in neighbours along λ₁: such a pair is a curve
 *    that turns in λ₂ between the slices (two doublings that merge and vanish, a cusp of
 *    two folds).  The turn is joined, not cut: it is refined by bisection in λ₂ (a slice
 *    at the midpoint, whether the pair is still there), `refine` times, and the curve goes
 *    through the last pair and their midpoint at the last λ₂ bracket's middle;
 *  - a point left alone ends its curve (it leaves through a bound of λ₁ or λ₂, or its
 *    branch ends).
 * A curve is a chain of points; one whose ends meet is closed.
 */
#ifndef GS_BIFCURVES_H
#define GS_BIFCURVES_H

#include <stddef.h>

#include "branches.h"
#include "status.h"

typedef struct {
    double value;             /* λ₂ */
    int refinement;           /* a slice added by a turn's bisection */
    branch_result *r;         /* its branches */
    int n;
    gs_status status;         /* its start or continuation failed (r empty) */
    char message[1536];
} bif_slice;

typedef struct {
    bif_kind kind;
    int period;
    char contact[24];
    size_t n;
    double *lambda1, *lambda2; /* the points in order along the curve */
    int *slice;               /* the slice of each (−1: a turn's vertex) */
    int closed;
} bif_curve;

typedef struct {
    const config_key *param2;
    double from, to, step;
    int refine;               /* bisections of each turn in λ₂ */
} bif_grid;

/* The slices of pl (each λ₂ value a configuration with its own start by shoot.start) and
 * their curves; *slices and *curves are freed with bifcurves_free.  A slice that fails is
 * kept with its status (the others go on); GS_OK unless out of memory or bad input. */
gs_status bifcurves_run(const branch_plan *pl, const bif_grid *g, bif_slice **slices, int *n_slices,
                        bif_curve **curves, int *n_curves, char *err, size_t errlen);
void bifcurves_free(bif_slice *s, int n_s, bif_curve *c, int n_c);

#endif
