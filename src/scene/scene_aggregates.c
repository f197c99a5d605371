/* scene_aggregates: turns a loaded scene's volumes into its aggregates, each walked by the accel that
   render.accel (and the aggregate's octree overrides) names. */
#include <stdio.h>
#include "mem.h"
#include "scene.h"

/* "12.3 MiB", or bytes below one MiB. */
static void format_bytes(char *buf, size_t cap, size_t n) {
    if (n < ((size_t)1 << 20)) snprintf(buf, cap, "%zu bytes", n);
    else snprintf(buf, cap, "%.1f MiB", (double)n / (1024.0 * 1024.0));
}

hz_status scene_build_aggregate(hz_scene *s, int i, int threads, aggregate *a, hz_error *err) {
    int accel = s->render.accel;
    const motion *frame = NULL;
    if (accel == ACCEL_OCTREE && s->aggregate_octree && s->aggregate_octree[i].space == SPACE_CAMERA)
        frame = &s->cam.xf;
    accel_input in = {s->volumes, s->nvolumes, {s->cam.shutter[0], s->cam.shutter[1]}, s->path};
    hz_status st = accel_build(a, &in, i, s->aggregate_names[i], accel, frame,
                               s->aggregate_octree ? &s->aggregate_octree[i] : NULL,
                               s->render.grid_resolution, threads, err);
    if (st != HZ_OK) return st;
    if (a->accel == ACCEL_OCTREE && a->nvolumes > 0 && a->oct.model.budget_bound) {
        oct_stats o;
        oct_info(&a->oct, &o);
        char budget[32], used[32];
        format_bytes(budget, sizeof budget, a->oct.model.max_bytes);
        format_bytes(used, sizeof used, o.bytes);
        scene_warn(s,
                   "%s: aggregate \"%s\": octree.max_bytes (%s%s) bound its octree: %u nodes kept (%s) of "
                   "more than %llu the %s would explore; a larger octree.max_bytes (or --memory-limit) lets it "
                   "split further",
                   s->path ? s->path : "scene", a->name, budget,
                   a->oct.model.default_budget ? ", the default: 1/16 of the memory limit, at most 256 MiB" : "",
                   o.nodes, used, (unsigned long long)a->oct.model.wanted_nodes,
                   a->oct.model.automatic ? "cost model" : "split rule");
    }
    s->build_seconds += a->build_seconds;
    return HZ_OK;
}

hz_status scene_build_aggregates(hz_scene *s, int threads, hz_error *err) {
    s->aggregates = mem_calloc((size_t)s->naggregates, sizeof *s->aggregates);
    if (!s->aggregates) {
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory allocating aggregates", s->path);
        return HZ_ERR_NOMEM;
    }
    motion_prepare(&s->cam.xf);
    for (int v = 0; v < s->nvolumes; ++v) vol_set_shutter(&s->volumes[v], s->cam.shutter[0], s->cam.shutter[1]);
    for (int i = 0; i < s->naggregates; ++i) {
        hz_status st = scene_build_aggregate(s, i, threads, &s->aggregates[i], err);
        if (st != HZ_OK) return st;
    }
    return HZ_OK;
}
