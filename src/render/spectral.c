/* spectral: spectral tracking's collision event for chromatic media (spectral.h); the
   per-channel trackers are kinds of the one tracker (track.c). */
#include "spectral.h"
#include "volume.h"

int spec_collide(const volume *v, vec3 p, float time, float u, vec3 *beta) {
    vec3 sc, ext;
    vol_channels(v, p, time, &sc, &ext);
    vec3 null = v3(fmaxf(1 - ext.x, 0), fmaxf(1 - ext.y, 0), fmaxf(1 - ext.z, 0));
    vec3 b = *beta;
    /* |β| as weights: the history-aware probabilities, so that a channel the path has all
       but lost no longer steers which event is picked */
    float ws = fabsf(b.x) * sc.x + fabsf(b.y) * sc.y + fabsf(b.z) * sc.z;
    float wn = fabsf(b.x) * null.x + fabsf(b.y) * null.y + fabsf(b.z) * null.z;
    if (!(ws + wn > 0)) {
        *beta = v3s(0);
        return -1;
    }
    float ps = ws / (ws + wn);
    if (u < ps) {
        *beta = v3_scale(v3_mul(b, sc), 1 / ps);
        return 1;
    }
    *beta = v3_scale(v3_mul(b, null), 1 / (1 - ps));
    return 0;
}
