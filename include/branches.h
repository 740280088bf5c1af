/* branches.h — the branches of periodic orbits one `gearsweep shoot` follows (MODEL.md
 * §12): one from each start, continued from the start's parameter value down, up or both
 * ways to the bounds, and with doublings = k the period-2p branch switched onto at each
 * located period doubling, level by level to k.  Every branch (and each direction of a
 * start's) is one task; a level's tasks run in parallel (OpenMP), each on its own shoot
 * problem (its SUNContexts) on the thread that runs it, each writing its own result: the
 * results do not depend on the thread count or the schedule.
 *
 * A period-2p branch that rejoins its parent at another of the parent's doublings (a
 * bubble) is the same branch as the one switched onto at that other doubling, traced from
 * its other end: the later of the two is marked a duplicate and not followed further.
 */
#ifndef GS_BRANCHES_H
#define GS_BRANCHES_H

#include <stddef.h>

#include "continuation.h"
#include "params.h"
#include "shoot.h"
#include "status.h"

typedef struct {
    double state[SHOOT_N];    /* at phase 0 */
    double lambda;            /* the parameter there, user unit */
    int period;               /* p, common periods */
    char label[96];           /* where it came from */
} branch_start;

typedef struct {
    int start;                /* the start it descends from */
    int parent;               /* the branch it doubled from (index into the results), −1: a start's */
    int parent_bif;           /* the parent's bifurcation it was switched at */
    int level;                /* doublings from its start */
    double origin;            /* the parameter it starts at */
    cont_branch curve;        /* points in order along the arc, and bifurcations */
    gs_status status;         /* GS_OK, or why not even its first point was found */
    char message[1536];
    int duplicate;            /* an earlier branch traced from its other end */
} branch_result;

typedef struct {
    gs_config cfg;            /* the starts' configuration (each start has its own parameter value) */
    const config_key *param;
    shoot_options shoot;      /* p of a start's branch is its start's */
    cont_options cont;
    int direction;            /* shoot_direction */
    int doublings;
    int threads;              /* 0: OpenMP's default */
    int single;               /* no range: one orbit per start */
} branch_plan;

/* The plan of cfg's [shoot] keys: the parameter, bounds (one point when from/to are NaN),
 * steps and tolerances, checked: GS_ERR_INPUT with "KEY: what is wrong". */
gs_status branches_plan(const gs_config *cfg, branch_plan *pl, char *err, size_t errlen);

/* A start's parameter value must lie within the bounds (GS_ERR_INPUT, naming both). */
gs_status branches_check_start(const branch_plan *pl, double lambda, char *err, size_t errlen);

/* Every branch of the starts; *out (n_out of them, in a fixed order: the starts' in start
 * order, then each level's in order of parent and doubling) is freed with branches_free. */
gs_status branches_run(const branch_plan *pl, const branch_start *starts, int n_starts, branch_result **out,
                       int *n_out, char *err, size_t errlen);
void branches_free(branch_result *r, int n);

/* A period-doubling cascade: the chain of branches each switched onto at a doubling of the
 * one before, from a start's branch, taking at each level the doubling nearest the last
 * one; its doublings' parameters (levels, ≤ 16) and the Feigenbaum ratios of successive
 * intervals (λ_k − λ_{k−1}) / (λ_{k+1} − λ_k). */
typedef struct {
    int start, branch;        /* the start, its level-0 branch */
    int n;                    /* doublings in the chain */
    double at[16];
    int period[16];           /* the period each one doubles into */
    int child[16];            /* the branch switched onto there */
} branch_cascade;

/* The cascades of the results (one per level-1 child of each start's branch); *n_out. */
gs_status branches_cascades(const branch_result *r, int n, branch_cascade **out, int *n_out, char *err,
                            size_t errlen);

#endif
