/* track: delta tracking (free flight) and residual ratio tracking (transmittance). */
#include "track.h"
#include "volume.h"

float trk_extinction(const hz_scene *s, const seg *sg, vec3 p, int cls, int light, trk_counters *c) {
    float sum = 0;
    unsigned bit = 1u << cls;
    for (uint32_t i = 0; i < sg->nvols; ++i) {
        const volume *v = &s->volumes[sg->vols[i]];
        if ((v->visibility & bit) && vol_linked(v, light)) sum += vol_extinction(v, p, sg->time, &c->density_evals);
    }
    return sum;
}

/* an exponential optical depth: −ln(1 − ξ) */
static inline float exp_depth(rng *g) { return -logf(1.0f - rng_f(g)); }

/* Every tracker below draws one exponential optical depth and spends it across segments
   (τ -= rate·length on each segment it outlives): the exponential is memoryless, so this is
   the same process as a fresh draw per segment, without a logarithm per segment crossed. */

int trk_free_flight(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, rng *g,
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
                tau -= left; /* outlives the segment: carry the rest to the next one */
                break;
            }
            t += tau / sg.maj;
            tau = exp_depth(g);
            vec3 p = ray_at(r, t);
            /* One uniform decides both whether the collision is real (prob σt/σmaj) and which
               volume owns it (prob σi/σt): walk the cumulative sum against ξ·σmaj and stop at
               the first volume that passes it, so a real collision often costs fewer evaluations. */
            float target = rng_f(g) * sg.maj, cum = 0;
            for (uint32_t i = 0; i < sg.nvols; ++i) {
                const volume *v = &s->volumes[sg.vols[i]];
                if (!(v->visibility & bit)) continue;
                cum += vol_extinction(v, p, r->time, &c->density_evals);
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

float trk_transmittance(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, int light,
                        rng *g, trk_counters *c) {
    return trk_transmittance_with(s, a, r, tmax, cls, light, 1, g, c);
}

float trk_transmittance_with(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, int light,
                             int use_minorant, rng *g, trk_counters *c) {
    int links = (light >= 0 && s->any_links) || !use_minorant;
    walker w;
    w.include_empty = 0;
    walk_begin(&w, a, r, 0.0f, tmax, cls);
    seg sg;
    float T = 1.0f, tau = exp_depth(g);
    while (walk_next(&w, &sg)) {
        ++c->segments;
        if (!(sg.maj > 0)) continue;
        float minor = sg.min > 0 && !links ? sg.min : 0.0f;
        T *= expf(-minor * (sg.t1 - sg.t0));
        float rate = sg.maj - minor;
        if (rate > 1e-6f * sg.maj) {
            float t = sg.t0;
            for (;;) {
                float left = (sg.t1 - t) * rate;
                if (tau >= left) {
                    tau -= left;
                    break;
                }
                t += tau / rate;
                tau = exp_depth(g);
                float sigma = trk_extinction(s, &sg, ray_at(r, t), cls, light, c);
                T *= 1.0f - (sigma - minor) / rate;
                ++c->null_collisions;
            }
        }
        /* Russian roulette once the estimate is small: unbiased, and it stops long walks
           through dense media that would only multiply a tiny number */
        if (T < 0.05f) {
            if (!(T > 0) || rng_f(g) < 0.5f) return 0.0f;
            T *= 2.0f;
        }
    }
    return T;
}

void trk_alpha_ratio(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, rng *g, trk_counters *c,
                     float *T_out, float *matte_out) {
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
                sigma += e;
                if (v->matte) sigma_m += e;
            }
            ++c->null_collisions;
            am += sigma_m / sg.maj * T;
            T *= 1.0f - sigma / sg.maj;
        }
    }
    *T_out = T;
    *matte_out = am;
}
