/* listpool: growable uint32 buffers and a pool of de-duplicated volume lists (count, then
   the indices), shared by the octree and the grid baseline for their leaf lists. */
#ifndef HZ_LISTPOOL_H
#define HZ_LISTPOOL_H

#include <stddef.h>
#include <stdint.h>

typedef struct ubuf { uint32_t *v; size_t n, cap; } ubuf;

/* A pool list's first word holds its count in these bits; the octree keeps its lists' cost
   class above them (octree.h), which de-duplication ignores. */
#define LP_COUNT_MASK 0x00FFFFFFu

/* Room for `extra` more values; 0 when out of memory. */
int ubuf_reserve(ubuf *b, size_t extra);

/* Hands the buffer's values over, shrunk to fit (the buffer is left empty). */
uint32_t *ubuf_take(ubuf *b, size_t *n);

/* Open-addressing table from list content to pool offset: cells of one region often see the
   same handful of volumes, so identical lists are stored once. */
typedef struct intern_tab { uint32_t *slot; size_t cap, used; } intern_tab; /* slot: offset + 1 */

/* Pool offset of the list v[0..n), appended when new (the pool must start with the empty
   list at offset 0, which n == 0 returns); UINT32_MAX when out of memory, when n does not
   fit LP_COUNT_MASK or when the pool would reach `limit` values. *distinct counts the lists
   appended. */
uint32_t lp_intern(intern_tab *tab, ubuf *pool, const uint32_t *v, uint32_t n, size_t limit, uint32_t *distinct);

#endif
