/* segment: what a walk over an aggregate yields and the trackers consume (a piece of a ray
   with the majorant and minorant of its summed extinction, and the volumes that can be
   non-zero there), and the ray classes whose node bounds each walk reads. */
#ifndef HZ_SEGMENT_H
#define HZ_SEGMENT_H

#include <math.h>
#include <stdint.h>

/* Ray classes, each walking its own node bounds. */
enum { RAY_CAMERA = 0, RAY_SHADOW = 1, RAY_INDIRECT = 2, RAY_CLASSES = 3 };
#define VIS_CAMERA (1u << RAY_CAMERA)
#define VIS_SHADOW (1u << RAY_SHADOW)
#define VIS_INDIRECT (1u << RAY_INDIRECT)
#define VIS_ALL (VIS_CAMERA | VIS_SHADOW | VIS_INDIRECT)

/* One piece of a ray on which the summed extinction of the class lies in [min, maj]. */
typedef struct seg {
    float t0, t1;          /* ray parameter range, t0 < t1 */
    float maj, min;        /* majorant and minorant of summed extinction (1/unit) */
    const uint32_t *vols;  /* volumes that can be non-zero here (scene volume indices) */
    uint32_t nvols;
    float time;            /* the ray's time, where the volumes are (vol_extinction) */
} seg;

/* Node and cell bounds are summed in double and stored rounded outward, so that a stored
   majorant is never below the float sum a tracker could compute at a point (and a minorant
   never above): the float at or above x, and the float at or below x. */
static inline float seg_round_up(double x) {
    float f = (float)x;
    return (double)f < x ? nextafterf(f, INFINITY) : f;
}
static inline float seg_round_down(double x) {
    float f = (float)x;
    return (double)f > x ? nextafterf(f, -INFINITY) : f;
}

#endif
