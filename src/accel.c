/* accel: aggregate membership, builds, and the walk dispatch over octree, grid and the
   global-majorant baseline ("none"). */
#include <jansson.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "accel.h"
#include "volume.h"

static double now_seconds(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void walk_begin(walker *w, const aggregate *a, const ray3 *r, float tmin, float tmax, int cls) {
    w->kind = a->accel;
    w->agg = a;
    w->cls = cls;
    switch (a->accel) {
    case ACCEL_OCTREE:
        oct_walk_begin(&w->u.oct, &a->oct, r, tmin, tmax, cls, w->include_empty);
        break;
    case ACCEL_GRID:
        grid_walk_begin(&w->u.grid, &a->grid, r, tmin, tmax, cls, w->include_empty);
        break;
    default: {
        float t0 = tmin, t1 = tmax;
        vec3 inv = v3_inv(r->d);
        int hit = a->nvolumes > 0 && box_clip_ray(a->bounds, r->o, inv, &t0, &t1) && t0 < t1;
        w->u.none.t0 = t0;
        w->u.none.t1 = t1;
        w->u.none.done = !hit || (a->global_max[cls] <= 0 && !w->include_empty);
        break;
    }
    }
}

int walk_next(walker *w, seg *s) {
    switch (w->kind) {
    case ACCEL_OCTREE: return oct_walk_next(&w->u.oct, &w->agg->oct, s);
    case ACCEL_GRID: return grid_walk_next(&w->u.grid, &w->agg->grid, s);
    default:
        if (w->u.none.done) return 0;
        w->u.none.done = 1;
        s->t0 = w->u.none.t0;
        s->t1 = w->u.none.t1;
        s->maj = w->agg->global_max[w->cls];
        s->min = 0; /* the baseline knows no minorant */
        s->vols = w->agg->volumes;
        s->nvols = (uint32_t)w->agg->nvolumes;
        return 1;
    }
}

hz_status accel_build_all(hz_scene *s, int threads, hz_error *err) {
    s->aggregates = calloc((size_t)s->naggregates, sizeof *s->aggregates);
    if (!s->aggregates) {
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory allocating aggregates", s->path);
        return HZ_ERR_NOMEM;
    }
    for (int i = 0; i < s->naggregates; ++i) {
        aggregate *a = &s->aggregates[i];
        a->index = i;
        a->name = s->aggregate_names[i];
        a->accel = s->render.accel;
        a->bounds = box_empty();
        int n = 0;
        for (int v = 0; v < s->nvolumes; ++v) n += s->volumes[v].aggregate == i;
        a->volumes = malloc(sizeof *a->volumes * (size_t)(n ? n : 1));
        if (!a->volumes) {
            hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory building aggregate \"%s\"", s->path, a->name);
            return HZ_ERR_NOMEM;
        }
        for (int v = 0; v < s->nvolumes; ++v) {
            const volume *vol = &s->volumes[v];
            if (vol->aggregate != i) continue;
            a->volumes[a->nvolumes++] = (uint32_t)v;
            a->bounds = box_union(a->bounds, vol->world_bounds);
            for (int c = 0; c < RAY_CLASSES; ++c)
                if (vol->visibility & (1u << c)) a->global_max[c] += vol->max_extinction;
        }
        double t0 = now_seconds();
        hz_status st = HZ_OK;
        if (a->nvolumes > 0 && a->accel == ACCEL_OCTREE)
            st = oct_build(&a->oct, s, a, &s->aggregate_octree[i], threads, err);
        else if (a->nvolumes > 0 && a->accel == ACCEL_GRID)
            st = grid_build(&a->grid, s, a, s->render.grid_resolution, threads, err);
        if (st != HZ_OK) return st;
        if (a->nvolumes == 0) a->accel = ACCEL_NONE; /* nothing to walk */
        a->build_seconds = now_seconds() - t0;
        s->build_seconds += a->build_seconds;
    }
    return HZ_OK;
}

void accel_free(aggregate *a) {
    oct_free(&a->oct);
    grid_free(&a->grid);
    free(a->volumes);
    a->volumes = NULL;
}

/* ---------------------------------------------------------------- info */

void accel_info_json(const aggregate *a, json_t *obj) {
    (void)a;
    (void)obj;
}

size_t accel_info_text(const aggregate *a, char *buf, size_t cap) {
    (void)a;
    if (cap) buf[0] = '\0';
    return 0;
}
