/* accel: an aggregate of volumes and the walk over it that yields majorant segments.
   The trackers (track.h) consume segments and never see which structure made them, so the
   octree, the grid baseline and the global majorant are interchangeable. */
#ifndef HZ_ACCEL_H
#define HZ_ACCEL_H

#include <stdint.h>
#include "haze/haze.h"
#include "segment.h"
#include "vec.h"
#include "xform.h"

enum { ACCEL_OCTREE = 0, ACCEL_GRID = 1, ACCEL_NONE = 2 }; /* what an aggregate is walked with */

#include "octree.h"
#include "grid.h"

struct volume;

/* What building an aggregate's structure reads: the volumes (an array that
   volume.aggregate indexes into aggregates), the shutter, and a name for messages. */
typedef struct accel_input {
    const struct volume *volumes;  /* every volume, members or not (indices as in seg.vols) */
    int nvolumes;
    float shutter[2];              /* open, close (shutter units): rays live in it */
    const char *path;              /* the scene's file, for messages, or NULL */
} accel_input;

typedef struct aggregate aggregate;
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

/* Builds aggregate i (its index in the volumes' `aggregate`) into *a (zeroed by the caller)
   over the members among in->volumes, prepared and with the shutter set, walked by accel
   (ACCEL_*); an octree is built with op in the rigid frame of `frame` (NULL: the world; a
   camera-space octree: the camera's motion), a grid at grid_resolution cells per axis
   (threads: 0 = all cores). No members: ACCEL_NONE. On failure *a still needs accel_free. */
hz_status accel_build(aggregate *a, const accel_input *in, int i, const char *name, int accel,
                      const motion *frame, const octree_params *op, int grid_resolution, int threads,
                      hz_error *err);
void accel_free(aggregate *a);

/* Adds the accel's facts ("octree": {...} or "grid": {...}) to a haze-info JSON object. */
struct json_t;
void accel_info_json(const aggregate *a, struct json_t *obj);
/* Appends the text form (with a depth histogram) to buf; returns the characters written. */
size_t accel_info_text(const aggregate *a, char *buf, size_t cap);

#endif
