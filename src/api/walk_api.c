/* walk_api: the aggregate walk as a public interval iterator (hz_interval_iter_*) and point
   sampling of extinction (hz_sample_extinction): the trackers' own walk (accel.h walker) in
   the caller's storage, and the sum the majorants bound. */
#include <math.h>
#include <string.h>
#include "accel.h"
#include "api.h"
#include "volume.h"

/* What the caller's hz_interval_iter holds. */
typedef struct iter_state {
    walker w;
    ray3 r;
} iter_state;
_Static_assert(sizeof(iter_state) <= HZ_INTERVAL_ITER_BYTES,
               "the walk no longer fits hz_interval_iter: raise HZ_INTERVAL_ITER_BYTES (an ABI change)");

int hz_aggregate_count(const hz_scene *s) { return s && s->aggregates ? s->naggregates : 0; }

int hz_aggregate_index(const hz_scene *s, const char *name) {
    for (int i = 0; s && s->aggregates && name && i < s->naggregates; ++i)
        if (!strcmp(s->aggregate_names[i], name)) return i;
    return -1;
}

/* agg and cls name an aggregate and a class of a committed scene. */
static hz_status check_target(const hz_scene *s, int agg, int cls, const char *call, hz_error *err) {
    if (!s || !s->aggregates) {
        if (!s) hz_errorf(err, HZ_ERR_INVALID, "%s: the scene is NULL", call);
        else hz_errorf(err, HZ_ERR_INVALID, "%s: %s: the scene is not committed yet (hz_scene_commit)", s->path, call);
        return HZ_ERR_INVALID;
    }
    if (agg < 0 || agg >= s->naggregates) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: %s: no aggregate %d (the scene has %d)", s->path, call, agg, s->naggregates);
        return HZ_ERR_INVALID;
    }
    if (cls < 0 || cls >= RAY_CLASSES) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: %s: unknown ray class %d (HZ_RAY_CAMERA, HZ_RAY_SHADOW, HZ_RAY_INDIRECT)",
                  s->path, call, cls);
        return HZ_ERR_INVALID;
    }
    return HZ_OK;
}

hz_status hz_interval_iter_begin(hz_interval_iter *it, const hz_scene *s, int agg, hz_ray_class cls,
                                 const hz_ray *ray, hz_error *err) {
    API_ERR(err);
    static const char call[] = "hz_interval_iter_begin";
    hz_status st = check_target(s, agg, (int)cls, call, err);
    if (st == HZ_OK && (!it || !ray)) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: %s: %s is NULL", s->path, call, !it ? "the iterator" : "the ray");
        st = HZ_ERR_INVALID;
    }
    if (st == HZ_OK) st = ctx_check_size("hz_interval_iter", it->size, sizeof *it, err);
    if (st == HZ_OK) {
        float v[9] = {ray->org[0], ray->org[1], ray->org[2], ray->dir[0], ray->dir[1], ray->dir[2], ray->tnear,
                      ray->time, ray->tfar};
        int finite = 1;
        for (int i = 0; i < 8; ++i) finite &= isfinite(v[i]) != 0;
        if (!finite || isnan(ray->tfar) || !(ray->tnear <= ray->tfar)) {
            hz_errorf(err, HZ_ERR_INVALID, "%s: %s: the ray must be finite (tfar may be infinite) with tnear <= tfar",
                      s->path, call);
            st = HZ_ERR_INVALID;
        }
    }
    if (st != HZ_OK) return ctx_fail(s ? s->ctx : NULL, st, err);
    iter_state *is = (iter_state *)it->state.bytes;
    is->r.o = v3(ray->org[0], ray->org[1], ray->org[2]);
    is->r.d = v3(ray->dir[0], ray->dir[1], ray->dir[2]);
    is->r.time = ray->time;
    is->w.include_empty = 0;
    walk_begin(&is->w, &s->aggregates[agg], &is->r, ray->tnear, ray->tfar, (int)cls);
    return HZ_OK;
}

int hz_interval_iter_next(hz_interval_iter *it, hz_interval *out) {
    if (!it || !out || it->size != sizeof *it) return 0;
    iter_state *is = (iter_state *)it->state.bytes;
    seg sg;
    if (!walk_next(&is->w, &sg)) return 0;
    out->t0 = sg.t0;
    out->t1 = sg.t1;
    out->majorant = sg.maj;
    out->minorant = sg.min;
    return 1;
}

float hz_sample_extinction(const hz_scene *s, int agg, hz_ray_class cls, const float p[3], float time) {
    hz_error err;
    if (check_target(s, agg, (int)cls, "hz_sample_extinction", &err) != HZ_OK || !p) {
        if (p == NULL && s && s->aggregates) hz_errorf(&err, HZ_ERR_INVALID, "%s: hz_sample_extinction: p is NULL", s->path);
        ctx_fail(s ? s->ctx : NULL, HZ_ERR_INVALID, &err);
        return NAN;
    }
    const aggregate *a = &s->aggregates[agg];
    vec3 q = v3(p[0], p[1], p[2]);
    uint64_t evals = 0;
    float sum = 0;
    for (int k = 0; k < a->nvolumes; ++k) {
        const volume *v = &s->volumes[a->volumes[k]];
        if (v->visibility & (1u << cls)) sum += vol_extinction(v, q, time, &evals);
    }
    return sum;
}
