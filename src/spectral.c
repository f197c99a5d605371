/* spectral: spectral tracking, per-channel ratio tracking and one-channel alpha for
   chromatic media (spectral.h). */
#include "spectral.h"
#include "volume.h"

static inline float chan(vec3 a, int c) { return c == 0 ? a.x : c == 1 ? a.y : a.z; }

/* an exponential optical depth: −ln(1 − ξ) (as track.c draws them) */
static inline float exp_depth(rng *g) { return -logf(1.0f - rng_f(g)); }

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

/* Σ over the segment's volumes visible to cls (and linked to light) of σt,c at p. */
static vec3 extinction3(const hz_scene *s, const seg *sg, vec3 p, int cls, int light, trk_counters *c) {
    vec3 sum = v3s(0);
    unsigned bit = 1u << cls;
    for (uint32_t i = 0; i < sg->nvols; ++i) {
        const volume *v = &s->volumes[sg->vols[i]];
        if (!(v->visibility & bit) || !vol_linked(v, light)) continue;
        float e = vol_extinction(v, p, sg->time, &c->density_evals);
        if (!(e > 0)) continue;
        vec3 sc, ext;
        vol_channels(v, p, sg->time, &sc, &ext);
        sum = v3_add(sum, v3_scale(ext, e));
    }
    return sum;
}

vec3 spec_transmittance(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, int light,
                        rng *g, trk_counters *c) {
    walker w;
    w.include_empty = 0;
    walk_begin(&w, a, r, 0.0f, tmax, cls);
    seg sg;
    vec3 T = v3s(1);
    float tau = exp_depth(g);
    while (walk_next(&w, &sg)) {
        ++c->segments;
        if (!(sg.maj > 0)) continue;
        /* no minorant control variate: it bounds σ̄, not each channel */
        float t = sg.t0;
        for (;;) {
            float left = (sg.t1 - t) * sg.maj;
            if (tau >= left) {
                tau -= left;
                break;
            }
            t += tau / sg.maj;
            tau = exp_depth(g);
            vec3 sigma = extinction3(s, &sg, ray_at(r, t), cls, light, c);
            T = v3_mul(T, v3(1 - sigma.x / sg.maj, 1 - sigma.y / sg.maj, 1 - sigma.z / sg.maj));
            ++c->ratio_steps;
        }
        float m = v3_maxc(T);
        if (m < 0.05f) {
            if (!(m > 0) || rng_f(g) < 0.5f) return v3s(0);
            T = v3_scale(T, 2.0f);
        }
    }
    return T;
}

void spec_alpha_ratio(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int ch, rng *g,
                      trk_counters *c, float *T_out, float *matte_out) {
    walker w;
    w.include_empty = 0;
    walk_begin(&w, a, r, 0.0f, tmax, RAY_CAMERA);
    seg sg;
    float T = 1.0f, am = 0.0f, tau = exp_depth(g);
    const unsigned bit = VIS_CAMERA;
    while (walk_next(&w, &sg)) {
        ++c->segments;
        if (!(sg.maj > 0)) continue;
        float t = sg.t0;
        for (;;) {
            float left = (sg.t1 - t) * sg.maj;
            if (tau >= left) {
                tau -= left;
                break;
            }
            t += tau / sg.maj;
            tau = exp_depth(g);
            vec3 p = ray_at(r, t);
            float sigma = 0, sigma_m = 0;
            for (uint32_t i = 0; i < sg.nvols; ++i) {
                const volume *v = &s->volumes[sg.vols[i]];
                if (!(v->visibility & bit)) continue;
                float e = vol_extinction(v, p, r->time, &c->density_evals);
                if (!(e > 0)) continue;
                vec3 sc, ext;
                vol_channels(v, p, r->time, &sc, &ext);
                e *= chan(ext, ch);
                sigma += e;
                if (v->matte) sigma_m += e;
            }
            ++c->ratio_steps;
            am += sigma_m / sg.maj * T;
            T *= 1.0f - sigma / sg.maj;
        }
    }
    *T_out = T;
    *matte_out = am;
}

int spec_free_flight(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, int ch, rng *g,
                     trk_counters *c, float *t_hit, int *vol_hit) {
    walker w;
    w.include_empty = 0;
    walk_begin(&w, a, r, 0.0f, tmax, cls);
    seg sg;
    unsigned bit = 1u << cls;
    float tau = exp_depth(g);
    while (walk_next(&w, &sg)) {
        ++c->segments;
        if (!(sg.maj > 0)) continue;
        float t = sg.t0;
        for (;;) {
            float left = (sg.t1 - t) * sg.maj;
            if (tau >= left) {
                tau -= left;
                break;
            }
            t += tau / sg.maj;
            tau = exp_depth(g);
            vec3 p = ray_at(r, t);
            float target = rng_f(g) * sg.maj, cum = 0;
            for (uint32_t i = 0; i < sg.nvols; ++i) {
                const volume *v = &s->volumes[sg.vols[i]];
                if (!(v->visibility & bit)) continue;
                float e = vol_extinction(v, p, r->time, &c->density_evals);
                if (!(e > 0)) continue;
                vec3 sc, ext;
                vol_channels(v, p, r->time, &sc, &ext);
                cum += e * chan(ext, ch);
                if (cum > target) {
                    ++c->real_collisions;
                    *t_hit = t;
                    *vol_hit = (int)sg.vols[i];
                    return 1;
                }
            }
            ++c->null_collisions;
        }
    }
    return 0;
}
