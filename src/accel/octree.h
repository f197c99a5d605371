/* octree: the implicit aggregate octree (a cost-driven build under a node budget, the walk in
   ray order with stopped descents and coalesced segments, point location, stats). */
#ifndef HZ_OCTREE_H
#define HZ_OCTREE_H

#include <stddef.h>
#include <stdint.h>
#include "haze/haze.h"
#include "segment.h"
#include "vec.h"

struct aggregate;
struct accel_input;

enum { SPACE_WORLD = 0, SPACE_CAMERA = 1 };
typedef struct octree_params {
    int automatic;    /* 1: the cost model decides splits (octree.threshold "auto", the default) */
    float threshold;  /* else T in the rule (max − min)·diag·span > T (octree.threshold N) */
    int max_depth;    /* default 12 */
    size_t max_bytes; /* node and list budget; 0: oct_default_max_bytes() (octree.max_bytes) */
    int space;        /* SPACE_WORLD or SPACE_CAMERA */
    int time_spans;   /* 1: nodes record when they are occupied (default); 0: every node spans
                         the whole shutter, kept for measurement (octree.time_spans) */
    int coalesce;     /* 1: walks coalesce segments and stop descents (default); 0: every leaf
                         its own segment, kept for measurement (octree.coalesce) */
} octree_params;

#define OCT_MAX_DEPTH 20          /* deepest level octree_params.max_depth may ask for */
#define OCT_LEAF 0x80000000u      /* link bit: the node is a leaf, the rest is a list offset */
#define OCT_GROUP_BITS 28         /* an inner link: its child group in the low 28 bits ... */
#define OCT_GROUP_MASK ((1u << OCT_GROUP_BITS) - 1u)
#define OCT_CLASS_SHIFT OCT_GROUP_BITS /* ... and in bits 28..30 the cost class of its list */
#define OCT_MAX_GROUPS OCT_GROUP_MASK /* sibling groups a tree may hold (2.1e9 nodes) */
#define OCT_STACK 64              /* walk stack: 3 pending siblings a level + 1: 61 at depth 20 */
/* a group's bytes: a line per class stored (oct_tree.nlines), 8 spans, its stop list */
#define OCT_GROUP_BYTES(nlines) ((size_t)(nlines) * 64 + 8 * 2 + 4)
#define OCT_FIRST_CHILD 8         /* the root's first child: node ids 1..7 are padding */
#define OCT_LIST_COUNT 0x00FFFFFFu /* a pool list's first word: its count in the low 24 bits, */
#define OCT_LIST_CLASS_SHIFT 24    /* the cost class of evaluating it in bits 24..26 */

/* Summed extinction bounds of one node for one ray class (1/unit). */
typedef struct oct_range { float min, max; } oct_range;

/* The 8 children of an inner node for one ray class: one 64-byte cache line, so that a
   descent reads one line and tests the 8 children together. Bounds are bfloat16 (the upper
   16 bits of a float: 8 exponent bits, 7 mantissa bits), max rounded up and min down, so a
   stored majorant is at most 0.8% above the exact float one and never below the truth. The
   links are the same in every class's line. */
typedef struct oct_group {
    uint16_t max[8];  /* majorant of summed extinction, bfloat16 rounded up (1/unit) */
    uint16_t min[8];  /* minorant, bfloat16 rounded down (1/unit) */
    uint32_t link[8]; /* inner: child group | cost class << 28; leaf: OCT_LEAF | list offset */
} oct_group;

/* What the build decided, for `haze info`. */
typedef struct oct_model {
    int automatic;            /* the cost model ("auto"); 0: the threshold rule */
    double threshold;         /* the rule's T, when not automatic */
    size_t max_bytes;         /* the budget (nodes + lists) */
    int default_budget;       /* max_bytes is oct_default_max_bytes(), the scene gave none */
    int budget_bound;         /* the budget bound the tree (the scene warns) */
    double priority_floor;    /* best-first: splits of lower priority left out */
    uint64_t wanted_nodes;    /* nodes the build would have had, before the model's pruning,
                               when the budget first bound */
    uint64_t explored_nodes;  /* nodes evaluated, the pruned ones included */
    uint64_t lookahead_stops; /* nodes the look-ahead kept from splitting (their parent's split did not pay) */
    uint64_t pruned_nodes;    /* of those, cut by the cost model's bottom-up pass */
    uint64_t voxel_leaves;    /* leaves the voxel bound stopped */
    double expected_cost;     /* the model's cost of a ray crossing the root, in segments */
} oct_model;

/* Nodes are stored breadth-first in sibling groups, with no pointers: node ids are 0 for the
   root and 8·(g + 1) + octant for the children in group g (octant bit 0: upper x half, bit
   1: upper y, bit 2: upper z); a node's box is implied by its path from the root. */
typedef struct oct_tree {
    box3 bounds;                       /* root box, in build space: the world, or the camera's
                                          rigid frame (aggregate.frame): org + ext·[0, 1] */
    float org[3], ext[3];              /* a node at depth d with integer coordinates x spans
                                          org + ext·(x·2^-d) to org + ext·((x + 1)·2^-d) per
                                          axis: the one formula build, walk and location share
                                          (exact across levels, 2x·2^-(d+1) being x·2^-d) */
    uint32_t ngroups;
    uint32_t nnodes;                   /* node ids: 8·(ngroups + 1) (padding included), or 1 */
    uint32_t nleaves;
    int depth;                         /* deepest level present (root: 0) */
    uint32_t level_start[OCT_MAX_DEPTH + 2]; /* first node id of each level, then nnodes */
    oct_group root[RAY_CLASSES];       /* slot 0: the root's bounds and link */
    oct_group *grp[RAY_CLASSES];       /* per class, per group, 64-byte aligned; with nlines 1
                                          the three are one array */
    int nlines;                        /* class lines stored: 1 when every member volume is
                                          seen by every class (their bounds are the same), else 3 */
    uint8_t (*span)[2];                /* per node id: occupied shutter part, 0..255 of [open,
                                          close]: the times its maximum may be non-zero,
                                          rounded outward */
    uint32_t *glist;                   /* per group: its parent's list (a stopped descent's) */
    uint32_t *lists;                   /* list pool: at an offset, count | class << 24, then
                                          volume indices */
    size_t nlist_words;
    uint32_t distinct_lists;           /* lists in the pool (the empty one included) */
    float shutter[2];                  /* shutter open and close the span bytes quantise */
    int full_spans;                    /* every span is the whole shutter: walks skip the time test */
    float tau_merge[8], tau_stop[8];   /* walk thresholds per cost class (octcost.h) */
    int coalesce;                      /* walks coalesce segments and stop descents */
    oct_model model;
    int built;
} oct_tree;

/* One pending node of a walk: its ray parameter range, its place (its children's planes
   come from it by the build's own formula, so the walk's planes are the build's), and what
   its parent's line said of it. */
typedef struct oct_entry {
    float t0, t1;
    float maj, min;                    /* its bounds for the walk's class */
    uint32_t link;
    uint32_t c[3];                     /* integer coordinates at its depth (oct_tree.org) */
    int depth;
} oct_entry;

/* Caller-allocated walk state: fixed size, no allocation per ray. */
typedef struct oct_walk {
    float o[3], inv[3];                /* ray origin and 1/direction, world */
    float org[3], ext[3];              /* the tree's (oct_tree.org), beside the ray */
    uint8_t flat[3];                   /* axis the ray does not move along (1/d not finite) */
    uint8_t neg[3];                    /* direction component < 0 */
    uint8_t qlo, qhi;                  /* the ray's time, quantised outward to span bytes */
    uint8_t timed;                     /* test spans against [qlo, qhi] */
    uint8_t raw;                       /* every leaf its own segment: no coalescing, no stops */
    int cls, include_empty;
    int sp;                            /* stack size; 0 when the walk is over */
    uint32_t descents;                 /* inner nodes descended (the cost bench counts them) */
    int held;                          /* a coalesced segment is waiting in `hold` */
    float hold_t0, hold_t1, hold_maj, hold_min, hold_area; /* it, and ∫ of its pieces' max − min */
    const uint32_t *hold_list;
    oct_entry stack[OCT_STACK];
} oct_walk;

/* What `haze info` prints per aggregate. */
typedef struct oct_stats {
    uint32_t nodes, leaves, empty_leaves;
    int max_depth;
    size_t bytes;                      /* nodes + list pool */
    size_t list_bytes;                 /* list pool alone */
    double bytes_per_node;             /* node arrays alone */
    uint32_t distinct_lists;
    double mean_volumes_per_leaf;      /* over every leaf, empty ones included */
    uint32_t leaves_per_depth[OCT_MAX_DEPTH + 1];
} oct_stats;

/* The budget octree.max_bytes defaults to: a sixteenth of the memory limit, at most 256 MiB. */
size_t oct_default_max_bytes(void);

hz_status oct_build(oct_tree *t, const struct accel_input *s, const struct aggregate *a,
                    const struct octree_params *p, int threads, hz_error *err);
void oct_free(oct_tree *t);

/* Starts a walk of r (in build space: accel.c maps world rays into a camera-space tree's
   frame) over [tmin, tmax] for ray class cls; include_empty also yields the skipped pieces
   (maj = 0) so that the segments tile the ray's overlap with the root, and like raw yields
   every leaf as it is. Otherwise an inner node whose (max − min)·(chord of this ray) is
   below the tree's tau_stop is yielded whole with its own list (its descent would cost more
   than the null collisions it saves), and, where tau_merge > 0, consecutive pieces with the
   same list are coalesced while the null-collision depth the merge adds stays below it:
   every segment's bounds hold over all of it. */
void oct_walk_begin(oct_walk *w, const oct_tree *t, const ray3 *r, float tmin, float tmax, int cls,
                    int include_empty, int raw);
/* Next segment in increasing t; 0 when the walk is over. */
int oct_walk_next(oct_walk *w, const oct_tree *t, struct seg *s);

/* Leaf holding the world point p (the upper child on a split plane), or UINT32_MAX outside
   the root; depth and box of the leaf through the optional pointers. */
uint32_t oct_locate(const oct_tree *t, vec3 p, int *depth, box3 *box);
/* The volume list of leaf `node` (count through n). */
const uint32_t *oct_leaf_list(const oct_tree *t, uint32_t node, uint32_t *n);
/* The box of the node at integer coordinates c at depth d (oct_tree.org). */
box3 oct_cell_box(const oct_tree *t, const uint32_t c[3], int d);
/* Node i's bounds for class c, as walks see them, and its link. */
oct_range oct_node_range(const oct_tree *t, int c, uint32_t node);
uint32_t oct_node_link(const oct_tree *t, uint32_t node);
/* The first child (node id) of an inner node with link `link`. */
static inline uint32_t oct_first_child(uint32_t link) { return 8u * ((link & OCT_GROUP_MASK) + 1u); }
/* Depth of node i (levels are contiguous in breadth-first order). */
int oct_node_depth(const oct_tree *t, uint32_t i);
/* Split measure of the threshold rule: max over classes of (max − min) · diag(box) · span /
   255 of a node's exact bounds, the quantity the rule compares with T. */
double oct_split_measure(const oct_tree *t, uint32_t node, box3 box);

void oct_info(const oct_tree *t, oct_stats *out);

#endif
