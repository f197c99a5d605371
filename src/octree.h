/* octree: the implicit aggregate octree (placeholder API until the octree lands). */
#ifndef HZ_OCTREE_H
#define HZ_OCTREE_H
#include "haze/haze.h"
#include "vec.h"
struct hz_scene;
struct aggregate;
struct octree_params;
struct seg;
typedef struct oct_tree { int built; } oct_tree;
typedef struct oct_walk { int done; } oct_walk;
hz_status oct_build(oct_tree *t, const struct hz_scene *s, const struct aggregate *a,
                    const struct octree_params *p, int threads, hz_error *err);
void oct_free(oct_tree *t);
void oct_walk_begin(oct_walk *w, const oct_tree *t, const ray3 *r, float tmin, float tmax, int cls,
                    int include_empty);
int oct_walk_next(oct_walk *w, const oct_tree *t, struct seg *s);
#endif
