/* growbuf.h — the one way a table of results grows: its capacity doubled (from `first`)
 * until it holds `need` elements of `elem` bytes.
 *
 *   q = grow_array(p, &cap, need, elem, first);
 *
 * returns the array to use (p itself when it has room), or NULL when out of memory, in
 * which case p and cap are unchanged and still valid. */
#ifndef GS_GROWBUF_H
#define GS_GROWBUF_H

#include <stdlib.h>

static inline void *grow_array(void *p, size_t *cap, size_t need, size_t elem, size_t first)
{
    if (need <= *cap) return p;
    size_t c = *cap ? *cap : first;
    while (c < need) c *= 2;
    void *q = realloc(p, c * elem);
    if (q) *cap = c;
    return q;
}

#endif
