/* listpool: growable buffers and the de-duplicating list pool of the octree and the grid. */
#include "mem.h"
#include "listpool.h"
#include <stdlib.h>
#include <string.h>

int ubuf_reserve(ubuf *b, size_t extra) {
    if (b->n + extra <= b->cap) return 1;
    size_t cap = b->cap ? b->cap : 256;
    while (cap < b->n + extra) cap *= 2;
    uint32_t *v = mem_realloc(b->v, cap * sizeof *v);
    if (!v) return 0;
    b->v = v;
    b->cap = cap;
    return 1;
}

uint32_t *ubuf_take(ubuf *b, size_t *n) {
    uint32_t *v = b->n ? mem_realloc(b->v, b->n * sizeof *v) : NULL;
    if (!v) v = b->v; /* a failed shrink keeps the larger block */
    *n = b->n;
    b->v = NULL;
    b->n = b->cap = 0;
    return v;
}

static uint64_t list_hash(const uint32_t *v, uint32_t n) {
    uint64_t h = 1469598103934665603ULL ^ n;
    for (uint32_t i = 0; i < n; ++i) {
        h ^= v[i];
        h *= 1099511628211ULL;
    }
    return h ^ (h >> 29);
}

static int tab_grow(intern_tab *tab, const ubuf *pool) {
    size_t cap = tab->cap ? tab->cap * 2 : 1024;
    uint32_t *slot = mem_calloc(cap, sizeof *slot);
    if (!slot) return 0;
    for (size_t i = 0; i < tab->cap; ++i) {
        uint32_t s = tab->slot[i];
        if (!s) continue;
        const uint32_t *l = pool->v + (s - 1);
        size_t h = (size_t)list_hash(l + 1, l[0] & LP_COUNT_MASK) & (cap - 1);
        while (slot[h]) h = (h + 1) & (cap - 1);
        slot[h] = s;
    }
    mem_free(tab->slot);
    tab->slot = slot;
    tab->cap = cap;
    return 1;
}

uint32_t lp_intern(intern_tab *tab, ubuf *pool, const uint32_t *v, uint32_t n, size_t limit, uint32_t *distinct) {
    if (n == 0) return 0;
    if (n > LP_COUNT_MASK) return UINT32_MAX;
    if ((tab->used + 1) * 2 > tab->cap && !tab_grow(tab, pool)) return UINT32_MAX;
    size_t h = (size_t)list_hash(v, n) & (tab->cap - 1);
    while (tab->slot[h]) {
        const uint32_t *l = pool->v + (tab->slot[h] - 1);
        if ((l[0] & LP_COUNT_MASK) == n && memcmp(l + 1, v, n * sizeof *v) == 0) return tab->slot[h] - 1;
        h = (h + 1) & (tab->cap - 1);
    }
    if (pool->n + n + 1 >= limit || !ubuf_reserve(pool, (size_t)n + 1)) return UINT32_MAX;
    uint32_t off = (uint32_t)pool->n;
    pool->v[pool->n++] = n;
    memcpy(pool->v + pool->n, v, n * sizeof *v);
    pool->n += n;
    tab->slot[h] = off + 1;
    ++tab->used;
    ++*distinct;
    return off;
}
