/* accel: an aggregate of volumes and the walk over it that yields majorant segments.
   The trackers (track.h) consume segments and never see which structure made them, so the
   octree, the grid baseline and the global majorant are interchangeable. */
#ifndef HZ_ACCEL_H
#define HZ_ACCEL_H

#include <stdint.h>
#include "scene.h"

/* One piece of a ray on which the summed extinction of the class lies in [min, maj]. */
typedef struct seg {
    float t0, t1;          /* ray parameter range, t0 < t1 */
    float maj, min;        /* majorant and minorant of summed extinction (1/unit) */
    const uint32_t *vols;  /* volumes that can be non-zero here (scene volume indices) */
    uint32_t nvols;
    float time;            /* the ray's time, where the volumes are (vol_extinction) */
} seg;

#include "octree.h"
#include "grid.h"

struct aggregate {
    int index;
    const char *name;          /* points into scene aggregate_names */
    int nvolumes;
    uint32_t *volumes;         /* scene volume indices of the members (owned) */
    box3 bounds;               /* world, union of member bounds over the shutter */
    int accel;                 /* ACCEL_* */
    const motion *frame;       /* octree space: NULL = world; camera space: the camera's
                                  motion, whose rigid part (motion_frame_at) the tree follows */
    float global_max[RAY_CLASSES]; /* accel none: sum of member maxima per class */
    oct_tree oct;              /* accel octree */
    grid_accel grid;           /* accel grid */
    double build_seconds;
};

#define WALK_LEAVES 2

typedef struct walker {
    int kind;                  /* ACCEL_* of the aggregate */
    const aggregate *agg;
    int cls;                   /* ray class */
    int include_empty;         /* 0: segments (an octree coalesces and stops descents);
                                  1: also the maj = 0 pieces, every leaf as it is (tests of
                                  tiling); WALK_LEAVES: every leaf as it is, no empty pieces */
    float time;                /* the ray's, copied into every segment */
    union {
        oct_walk oct;
        grid_walk grid;
        struct { float t0, t1; int done; } none;
    } u;
} walker;

/* Starts a walk of the world ray r over [tmin, tmax]. A camera-space octree is walked with
   r mapped into the camera's frame at r->time; the map is rigid, so the segments' t are r's
   own parameter and trackers evaluate ray_at(r, t) in the world as for any walk. */
void walk_begin(walker *w, const aggregate *a, const ray3 *r, float tmin, float tmax, int cls);
/* Next segment in increasing t; returns 0 when the walk is over. */
int walk_next(walker *w, seg *s);
/* Inner nodes the walk descended so far (an octree's; 0 for the others). */
static inline uint32_t walk_descents(const walker *w) { return w->kind == ACCEL_OCTREE ? w->u.oct.descents : 0; }

/* Builds every aggregate of the scene with its accel (threads: 0 = all cores). Prepares the
   camera's motion first and narrows moving volumes' bounds to the shutter (vol_set_shutter). */
hz_status accel_build_all(hz_scene *s, int threads, hz_error *err);
/* Builds aggregate i of s into *a (zeroed by the caller) from the volumes as they are, with
   the camera's motion prepared and the shutter set (accel_build_all's first steps). On
   failure *a still needs accel_free. */
hz_status accel_build_one(hz_scene *s, int i, int threads, aggregate *a, hz_error *err);
void accel_free(aggregate *a);

/* Adds the accel's facts ("octree": {...} or "grid": {...}) to a haze-info JSON object. */
struct json_t;
void accel_info_json(const aggregate *a, struct json_t *obj);
/* Appends the text form (with a depth histogram) to buf; returns the characters written. */
size_t accel_info_text(const aggregate *a, char *buf, size_t cap);

#endif
