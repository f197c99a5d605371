/* octree: placeholder until the octree lands (the scene loader rejects accel "octree"). */
#include "accel.h"
hz_status oct_build(oct_tree *t, const hz_scene *s, const aggregate *a, const octree_params *p, int threads,
                    hz_error *err) {
    (void)t; (void)a; (void)p; (void)threads;
    hz_errorf(err, HZ_ERR_UNSUPPORTED, "%s: render.accel: \"octree\" is not supported yet", s->path);
    return HZ_ERR_UNSUPPORTED;
}
void oct_free(oct_tree *t) { (void)t; }
void oct_walk_begin(oct_walk *w, const oct_tree *t, const ray3 *r, float tmin, float tmax, int cls,
                    int include_empty) {
    (void)t; (void)r; (void)tmin; (void)tmax; (void)cls; (void)include_empty;
    w->done = 1;
}
int oct_walk_next(oct_walk *w, const oct_tree *t, seg *s) { (void)w; (void)t; (void)s; return 0; }
