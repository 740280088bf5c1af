/* basins.c — the [basins] section: starting states drawn on a grid or at random (basins.h). */
#include "basins.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"
#include "numtext.h"

_Static_assert((int)BASINS_STATE == (int)MODEL_NSTATE, "basins and model state sizes differ");

static const char *const coord_names[BASINS_STATE] = {"y_p",   "z_p",   "y_g",   "z_g",   "x",
                                                      "v_y_p", "v_z_p", "v_y_g", "v_z_g", "v_x"};

/* Limits that catch a value given in the wrong unit (m for μm, mm/s for m/s): a start a
 * centimetre away, or at 100 m/s, is no state this gear pair can reach. */
static const double max_displacement_um = 1e4, max_velocity_m_s = 100.0;

const char *basins_coord_name(int i) { return i >= 0 && i < BASINS_STATE ? coord_names[i] : "?"; }

const char *basins_coord_unit(int i) { return i < MODEL_DOF ? "um" : "m_s"; }

void basins_init(basins_spec *b)
{
    memset(b, 0, sizeof *b);
    b->seed = 1;
    b->n_starts = 1;
}

static void trim(const char *s, char *buf, size_t n)
{
    while (*s == ' ' || *s == '\t') s++;
    size_t len = strlen(s);
    while (len > 0 && (s[len - 1] == ' ' || s[len - 1] == '\t' || s[len - 1] == '\r' || s[len - 1] == '\n')) len--;
    if (len >= n) len = n - 1;
    memcpy(buf, s, len);
    buf[len] = '\0';
}

/* One finite number, the whole token. */
static int parse_number(const char *tok, double *v)
{
    char buf[128];
    trim(tok, buf, sizeof buf);
    if (!buf[0]) return -1;
    char *end;
    errno = 0;
    *v = strtod(buf, &end);
    return (*end != '\0' || !isfinite(*v) || errno == ERANGE) ? -1 : 0;
}

/* "a, b, …" into at most max numbers; the count, or −1 when an item is not a number or
 * there are more than max. */
static int parse_numbers(const char *value, double *v, int max)
{
    int n = 0;
    const char *p = value;
    for (;;) {
        const char *c = strchr(p, ',');
        size_t len = c ? (size_t)(c - p) : strlen(p);
        char tok[128];
        if (n == max || len >= sizeof tok) return -1;
        memcpy(tok, p, len);
        tok[len] = '\0';
        if (parse_number(tok, &v[n])) return -1;
        n++;
        if (!c) return n;
        p = c + 1;
    }
}

static int find_coord(const char *key)
{
    for (int i = 0; i < BASINS_STATE; i++)
        if (!strcmp(key, coord_names[i])) return i;
    return -1;
}

static gs_status twice(const char *key, int first, char *err, size_t errlen)
{
    return gs_fail(err, errlen, GS_ERR_INPUT, "%s: given twice (first at line %d)", key, first);
}

/* Counts of [basins]: at most 10^9 starts per sweep point (grid = one count per coordinate). */
static const uint64_t max_count = 1000000000;

/* "a, b, …" split into at most max trimmed items, each shorter than 128 bytes; the count, or
 * −1 when there are more items or one is too long. */
static int split_items(const char *value, char item[][128], int max)
{
    int n = 0;
    for (const char *p = value;;) {
        const char *c = strchr(p, ',');
        const size_t len = c ? (size_t)(c - p) : strlen(p);
        if (n == max || len >= 128) return -1;
        char raw[128];
        memcpy(raw, p, len);
        raw[len] = '\0';
        trim(raw, item[n], 128);
        n++;
        if (!c) return n;
        p = c + 1;
    }
}

static gs_status on_coord(basins_spec *b, int c, const char *key, const char *value, int line, char *err,
                          size_t errlen)
{
    for (int i = 0; i < b->n_coords; i++)
        if (b->coord[i] == c) return twice(key, b->coord_line[i], err, errlen);
    double v[2];
    if (parse_numbers(value, v, 2) != 2)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: '%s': expected the box as two numbers lo, hi (%s)", key, value,
                       c < MODEL_DOF ? "μm" : "m/s");
    if (!(v[0] < v[1]))
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: '%s': the box needs lo < hi", key, value);
    const double lim = c < MODEL_DOF ? max_displacement_um : max_velocity_m_s;
    if (fabs(v[0]) > lim || fabs(v[1]) > lim)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: '%s': beyond ±%g %s (%s are given in %s)", key, value, lim,
                       c < MODEL_DOF ? "μm" : "m/s", c < MODEL_DOF ? "displacements" : "velocities",
                       c < MODEL_DOF ? "μm" : "m/s");
    const int k = b->n_coords++;
    b->coord[k] = c;
    b->lo[k] = v[0];
    b->hi[k] = v[1];
    b->coord_line[k] = line;
    return GS_OK;
}

gs_status basins_key(basins_spec *b, const char *key, const char *value, int line, char *err, size_t errlen)
{
    if (!b->first_line) b->first_line = line;
    const int c = find_coord(key);
    if (c >= 0) return on_coord(b, c, key, value, line, err, errlen);
    char tok[128];
    trim(value, tok, sizeof tok);
    gs_status st;
    uint64_t n;
    if (!strcmp(key, "grid")) {
        if (b->grid_line) return twice(key, b->grid_line, err, errlen);
        /* as many counts as there could be coordinates: whether they match the coordinates
         * (one or two) is basins_finish's to say, once all of them are known */
        char item[BASINS_STATE][128];
        const int k = split_items(value, item, BASINS_STATE);
        if (k < 0)
            return gs_fail(err, errlen, GS_ERR_INPUT, "grid: '%s': more counts than the %d state coordinates", tok,
                           BASINS_STATE);
        for (int i = 0; i < k; i++) {
            if ((st = numtext_count(key, item[i], 1, max_count, "points per varied coordinate", &n, err, errlen)) != GS_OK)
                return st;
            if (i < BASINS_GRID_MAX_COORDS) b->grid_n[i] = (size_t)n;
        }
        b->n_grid = k;
        b->grid_line = line;
        return GS_OK;
    }
    if (!strcmp(key, "random")) {
        if (b->random_line) return twice(key, b->random_line, err, errlen);
        if ((st = numtext_count(key, value, 1, max_count, "starts per sweep point", &n, err, errlen)) != GS_OK) return st;
        b->n_random = (size_t)n;
        b->random_line = line;
        return GS_OK;
    }
    if (!strcmp(key, "seed")) {
        if (b->seed_line) return twice(key, b->seed_line, err, errlen);
        if ((st = numtext_count(key, value, 0, NUMTEXT_EXACT_MAX, "the random states' seed", &n, err, errlen)) != GS_OK)
            return st;
        b->seed = n;
        b->seed_line = line;
        return GS_OK;
    }
    return gs_fail(err, errlen, GS_ERR_INPUT,
                   "%s: unknown key of [basins] (known: grid, random, seed, and the coordinates y_p z_p y_g z_g x "
                   "in μm, v_y_p v_z_p v_y_g v_z_g v_x in m/s)", key);
}

gs_status basins_finish(basins_spec *b, const char *path, size_t max_starts, char *err, size_t errlen)
{
    if (!b->first_line) return GS_OK;
    if (b->grid_line && b->random_line)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s:%d: random: a grid is given too (line %d): choose one", path,
                       b->random_line, b->grid_line);
    if (!b->grid_line && !b->random_line)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s:%d: [basins]: needs grid = … or random = N", path,
                       b->first_line);
    if (b->n_coords == 0)
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "%s:%d: [basins]: no coordinate to vary (give e.g. y_p = -30, 30 in μm or v_x = -1, 1 in m/s)",
                       path, b->first_line);
    double n = 1;
    if (b->grid_line) {
        if (b->n_coords > BASINS_GRID_MAX_COORDS)
            return gs_fail(err, errlen, GS_ERR_INPUT,
                           "%s:%d: grid: a grid varies one or two coordinates, not %d (random = N draws starts of "
                           "more)", path, b->grid_line, b->n_coords);
        if (b->n_grid != b->n_coords)
            return gs_fail(err, errlen, GS_ERR_INPUT,
                           "%s:%d: grid: %d count%s for %d varied coordinate%s (one count per coordinate)", path,
                           b->grid_line, b->n_grid, b->n_grid == 1 ? "" : "s", b->n_coords,
                           b->n_coords == 1 ? "" : "s");
        for (int i = 0; i < b->n_grid; i++) n *= (double)b->grid_n[i];
        b->kind = BASINS_GRID;
    } else {
        n = (double)b->n_random;
        b->kind = BASINS_RANDOM;
    }
    if (n > (double)max_starts)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s:%d: %s: %.0f starts per sweep point, more than --max-jobs = %zu",
                       path, b->grid_line ? b->grid_line : b->random_line, b->grid_line ? "grid" : "random", n,
                       max_starts);
    b->n_starts = (size_t)n;
    return GS_OK;
}

/* SplitMix64's finaliser: a bijection of 64-bit words that mixes every input bit. */
static uint64_t mix64(uint64_t z)
{
    z += 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

/* A uniform number in [0, 1) from (seed, point, start, coordinate) alone. */
static double uniform(uint64_t seed, size_t point, size_t start, int coord)
{
    uint64_t h = mix64(seed);
    h = mix64(h ^ (uint64_t)point);
    h = mix64(h ^ (uint64_t)start);
    h = mix64(h ^ (uint64_t)coord);
    return (double)(h >> 11) * 0x1.0p-53;
}

void basins_start_values(const basins_spec *b, size_t point, size_t start, double *v)
{
    if (b->kind == BASINS_RANDOM) {
        for (int i = 0; i < b->n_coords; i++)
            v[i] = b->lo[i] + (b->hi[i] - b->lo[i]) * uniform(b->seed, point, start, b->coord[i]);
        return;
    }
    /* grid: the last coordinate varies fastest; both ends of the box are points */
    size_t rest = start;
    for (int i = b->n_coords - 1; i >= 0; i--) {
        const size_t n = b->grid_n[i], k = rest % n;
        rest /= n;
        if (n == 1)
            v[i] = 0.5 * (b->lo[i] + b->hi[i]);
        else if (k == n - 1)
            v[i] = b->hi[i];
        else
            v[i] = b->lo[i] + (b->hi[i] - b->lo[i]) * (double)k / (double)(n - 1);
    }
}

void basins_start_state(const basins_spec *b, size_t point, size_t start, double s0[BASINS_STATE])
{
    double v[BASINS_STATE];
    memset(s0, 0, BASINS_STATE * sizeof *s0);
    basins_start_values(b, point, start, v);
    for (int i = 0; i < b->n_coords; i++) s0[b->coord[i]] = b->coord[i] < MODEL_DOF ? v[i] * 1e-6 : v[i];
}
