/* light_select: the one pick of a light in proportion to its selection probability, shared
   by next-event estimation, equiangular sampling, VDS candidates (lights of the kinds VDS
   covers) and volume-light NEE (its tables). A scan of the running sum in index order: the
   lights are few, and the scan keeps every image what it was when each caller had its own. */
#ifndef HZ_LIGHT_SELECT_H
#define HZ_LIGHT_SELECT_H

#include "scene.h"
#include "vlight.h"

/* The first of entries 0..n−1 that keep(ctx, i) admits whose running sum of weight(ctx, i)
   passes target (target = u·Σweight, u in [0, 1)); when rounding leaves target at or past
   the sum, the last admitted entry; −1 when none is admitted. Both callbacks are static
   inline functions at every call site, so the compiler folds them into the loop. */
static inline int lsel_scan(int n, float target, float (*weight)(const void *, int), int (*keep)(const void *, int),
                            const void *ctx) {
    float cum = 0;
    int pick = -1;
    for (int i = 0; i < n; ++i) {
        if (!keep(ctx, i)) continue;
        pick = i;
        cum += weight(ctx, i);
        if (target < cum) break;
    }
    return pick;
}

static inline float lsel_light_weight(const void *ctx, int i) { return ((const hz_scene *)ctx)->lights[i].select; }
static inline int lsel_light_samplable(const void *ctx, int i) { return ((const hz_scene *)ctx)->lights[i].select > 0; }

/* A light for next-event estimation (select sums to 1 over the samplable ones): −1 when
   none can be sampled. */
static inline int lsel_light(const hz_scene *s, float u) {
    return lsel_scan(s->nlights, u, lsel_light_weight, lsel_light_samplable, s);
}

/* Among the lights admitted by keep (select > 0 among them), whose selection
   probabilities sum to total: one in proportion to select, *prob its probability select/total
   (0 when none is admitted). */
static inline int lsel_light_among(const hz_scene *s, float u, float total, int (*keep)(const void *, int),
                                   float *prob) {
    int li = lsel_scan(s->nlights, u * total, lsel_light_weight, keep, s);
    *prob = li >= 0 ? s->lights[li].select / total : 0.0f;
    return li;
}

static inline float lsel_table_weight(const void *ctx, int i) { return ((const hz_scene *)ctx)->vlights[i].select; }
static inline int lsel_table_any(const void *ctx, int i) { (void)ctx, (void)i; return 1; }

/* A volume-light table in proportion to its select (they sum to 1): the last one when
   rounding leaves u past the sum; −1 when there are none. */
static inline int lsel_vlight(const hz_scene *s, float u) {
    return lsel_scan(s->nvlights, u, lsel_table_weight, lsel_table_any, s);
}

#endif
