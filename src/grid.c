/* grid: placeholder until the grid baseline lands. */
#include "accel.h"
hz_status grid_build(grid_accel *t, const hz_scene *s, const aggregate *a, int resolution, int threads,
                    hz_error *err) {
    (void)t; (void)a; (void)resolution; (void)threads;
    hz_errorf(err, HZ_ERR_UNSUPPORTED, "%s: render.accel: \"grid\" is not supported yet", s->path);
    return HZ_ERR_UNSUPPORTED;
}
void grid_free(grid_accel *t) { (void)t; }
void grid_walk_begin(grid_walk *w, const grid_accel *t, const ray3 *r, float tmin, float tmax, int cls,
                    int include_empty) {
    (void)t; (void)r; (void)tmin; (void)tmax; (void)cls; (void)include_empty;
    w->done = 1;
}
int grid_walk_next(grid_walk *w, const grid_accel *t, seg *s) { (void)w; (void)t; (void)s; return 0; }
