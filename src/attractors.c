/* attractors.c — grouping jobs by the attractor they end on, and ids along an axis
 * (attractors.h). */
#include "attractors.h"

#include <math.h>
#include <stdlib.h>

#include "poincare.h"

attr_options attractors_default_options(int dim, int n_feat)
{
    return (attr_options){.dim = dim, .n_feat = n_feat, .tol_periodic = 0.02, .tol_chaotic = 0.10};
}

static const double *row_of(const attr_job *j, size_t k) { return j->pts + k * j->stride + j->col0; }

/* max_a min_b |a − b| in units of scale. */
static double directed(const attr_job *a, const attr_job *b, int dim, const double *scale)
{
    double worst = 0.0;
    for (size_t i = 0; i < a->n; i++) {
        const double *x = row_of(a, i);
        double best = INFINITY;
        for (size_t k = 0; k < b->n && best > worst; k++) {
            const double *y = row_of(b, k);
            double d = 0.0;
            for (int c = 0; c < dim && d < best; c++) d = fmax(d, fabs(x[c] - y[c]) / scale[c]);
            best = fmin(best, d);
        }
        worst = fmax(worst, best);
    }
    return worst;
}

double attractors_set_distance(const attr_job *a, const attr_job *b, int dim)
{
    if (a->n == 0 || b->n == 0) return INFINITY;
    double scale[ATTR_MAX_DIM];
    for (int c = 0; c < dim; c++) scale[c] = fmax(a->scale[c], b->scale[c]);
    return fmax(directed(a, b, dim, scale), directed(b, a, dim, scale));
}

double attractors_feature_distance(const attr_job *a, const attr_job *b, int n_feat)
{
    const double size = fmax(a->size, b->size);
    double d = 0.0;
    for (int f = 0; f < n_feat; f++) d = fmax(d, fabs(a->feat[f] - b->feat[f]) / size);
    return d;
}

int attractors_same(const attr_job *a, const attr_job *b, const attr_options *o)
{
    if (!a->settled || !b->settled || a->period != b->period) return 0;
    if (a->period > 0) return attractors_set_distance(a, b, o->dim) <= o->tol_periodic;
    return attractors_feature_distance(a, b, o->n_feat) <= o->tol_chaotic;
}

int attractors_converging(const double *rows, size_t n, size_t stride, size_t col0, size_t ncols,
                          const double *scale)
{
    for (int p = 1; p <= 4; p++)
        if (poincare_shrink_ratio(rows, n, stride, col0, ncols, scale, p) < ATTR_CONVERGING) return 1;
    return 0;
}

size_t attractors_group(const attr_job *jobs, size_t n, const attr_options *o, int *label, size_t *rep)
{
    size_t groups = 0;
    for (size_t i = 0; i < n; i++) {
        label[i] = -1;
        if (!jobs[i].settled) continue;
        for (size_t g = 0; g < groups && label[i] < 0; g++)
            if (attractors_same(&jobs[rep[g]], &jobs[i], o)) label[i] = (int)g;
        if (label[i] < 0) {
            rep[groups] = i;
            label[i] = (int)groups++;
        }
    }
    return groups;
}

typedef struct {
    double d;
    size_t known, cur;
} match_pair;

static int cmp_pair(const void *x, const void *y)
{
    const match_pair *a = x, *b = y;
    if (a->d != b->d) return a->d < b->d ? -1 : 1;
    if (a->cur != b->cur) return a->cur < b->cur ? -1 : 1;
    return a->known < b->known ? -1 : a->known > b->known;
}

int attractors_match(const double *known_feat, const double *known_size, const int *known_id, size_t n_known,
                     const double *cur_feat, const double *cur_size, size_t n_cur, int n_feat, double max_dist,
                     int next_id, int *id)
{
    for (size_t j = 0; j < n_cur; j++) id[j] = -1;
    match_pair *pairs = n_known && n_cur ? malloc(n_known * n_cur * sizeof *pairs) : NULL;
    size_t np = 0;
    if (pairs) {
        for (size_t k = 0; k < n_known; k++)
            for (size_t j = 0; j < n_cur; j++) {
                const double size = fmax(known_size[k], cur_size[j]);
                double d = 0.0;
                for (int f = 0; f < n_feat; f++)
                    d = fmax(d, fabs(known_feat[k * (size_t)n_feat + (size_t)f] - cur_feat[j * (size_t)n_feat + (size_t)f]) / size);
                if (d <= max_dist) pairs[np++] = (match_pair){d, k, j};
            }
        qsort(pairs, np, sizeof *pairs, cmp_pair);
        unsigned char *used = calloc(n_known, 1);
        for (size_t i = 0; used && i < np; i++) {
            if (used[pairs[i].known] || id[pairs[i].cur] >= 0) continue;
            used[pairs[i].known] = 1;
            id[pairs[i].cur] = known_id[pairs[i].known];
        }
        free(used);
        free(pairs);
    }
    /* out of memory leaves every attractor unmatched: new ids, still a valid naming */
    for (size_t j = 0; j < n_cur; j++)
        if (id[j] < 0) id[j] = next_id++;
    return next_id;
}
