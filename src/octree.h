/* octree: the implicit aggregate octree (build, walk in ray order, point location, stats). */
#ifndef HZ_OCTREE_H
#define HZ_OCTREE_H

#include <stddef.h>
#include <stdint.h>
#include "haze/haze.h"
#include "scene.h"
#include "vec.h"

struct aggregate;
struct seg;

#define OCT_MAX_DEPTH 20          /* deepest level octree_params.max_depth may ask for */
#define OCT_LEAF 0x80000000u      /* link bit: the node is a leaf, the rest is a list offset */
#define OCT_STACK 64              /* walk stack: 3 pending siblings a level + 1: 61 at depth 20 */
#define OCT_BYTES_PER_NODE (RAY_CLASSES * 8 + 4 + 2)
#define OCT_FIRST_CHILD 8         /* the root's first child: slots 1..7 are padding */

/* Summed extinction bounds of one node for one ray class (1/unit). */
typedef struct oct_range { float min, max; } oct_range;

/* Nodes are stored breadth-first as a structure of arrays, with no pointers: the children of
   inner node i are the 8 consecutive nodes from link[i] on, in octant order (bit 0: upper x
   half, bit 1: upper y, bit 2: upper z). A node's box is implied by its path from the root.
   Per node: range[c] (8 B for each of the 3 classes) + link (4 B) + span (2 B) = 30 B. The
   arrays are 64-byte aligned and sibling groups start at multiples of 8 (the root is node 0,
   slots 1..7 are padding), so a walk reads one class's ranges of all 8 siblings from one
   cache line and their links from half of one. */
typedef struct oct_tree {
    box3 bounds;                       /* root box, in build space: the world, or the camera's
                                          rigid frame (aggregate.frame) */
    uint32_t nnodes, nleaves;          /* nnodes: array length, the padding included */
    int depth;                         /* deepest level present (root: 0) */
    uint32_t level_start[OCT_MAX_DEPTH + 2]; /* first node index of each level, then nnodes */
    oct_range *range[RAY_CLASSES];     /* per class, per node */
    uint32_t *link;                    /* inner: first child; leaf: OCT_LEAF | list offset */
    uint8_t (*span)[2];                /* occupied shutter part, 0..255 of [open, close]: the
                                          times the node's summed maximum may be non-zero,
                                          rounded outward */
    uint32_t *lists;                   /* list pool: at an offset, a count then volume indices */
    size_t nlist_words;
    uint32_t distinct_lists;           /* lists in the pool after de-duplication (empty included) */
    float shutter[2];                  /* shutter open and close the span bytes quantise */
    int full_spans;                    /* every span is the whole shutter: walks skip the time test */
    int built;
} oct_tree;

/* One pending node of a walk: its ray parameter range and its world box (children's boxes
   derive from it exactly as the build derived them, so the walk's planes are the build's). */
typedef struct oct_entry { uint32_t node; float t0, t1; float lo[3], hi[3]; } oct_entry;

/* Caller-allocated walk state: fixed size, no allocation per ray. */
typedef struct oct_walk {
    float o[3], inv[3];                /* ray origin and 1/direction, world */
    uint8_t flat[3];                   /* axis the ray does not move along (1/d not finite) */
    uint8_t neg[3];                    /* direction component < 0 */
    uint8_t qlo, qhi;                  /* the ray's time, quantised outward to span bytes */
    uint8_t timed;                     /* test spans against [qlo, qhi] */
    int cls, include_empty;
    int sp;                            /* stack size; 0 when the walk is over */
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

hz_status oct_build(oct_tree *t, const struct hz_scene *s, const struct aggregate *a,
                    const struct octree_params *p, int threads, hz_error *err);
void oct_free(oct_tree *t);

/* Starts a walk of r (in build space: accel.c maps world rays into a camera-space tree's
   frame) over [tmin, tmax] for ray class cls; include_empty also yields the skipped pieces
   (maj = 0) so that the segments tile the ray's overlap with the root. */
void oct_walk_begin(oct_walk *w, const oct_tree *t, const ray3 *r, float tmin, float tmax, int cls,
                    int include_empty);
/* Next leaf segment in increasing t; 0 when the walk is over. */
int oct_walk_next(oct_walk *w, const oct_tree *t, struct seg *s);

/* Leaf holding the world point p (the upper child on a split plane), or UINT32_MAX outside
   the root; depth and box of the leaf through the optional pointers. */
uint32_t oct_locate(const oct_tree *t, vec3 p, int *depth, box3 *box);
/* The volume list of leaf `node` (count through n). */
const uint32_t *oct_leaf_list(const oct_tree *t, uint32_t node, uint32_t *n);
/* Depth of node i (levels are contiguous in breadth-first order). */
int oct_node_depth(const oct_tree *t, uint32_t i);
/* Split measure of a node: max over classes of (max - min) · diag(box) · span / 255, the
   quantity the build compares with the threshold. */
double oct_split_measure(const oct_tree *t, uint32_t node, box3 box);

void oct_info(const oct_tree *t, oct_stats *out);

#endif
