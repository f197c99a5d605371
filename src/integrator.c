/* integrator: volumetric path tracing (delta-tracking free flight, next-event estimation
   with MIS against phase sampling, Russian roulette, emission, light links, matte holdouts)
   and the alpha pass. */
#include "integrator.h"
#include "light.h"
#include "sampling.h"

/* Transmittance from p along wi up to dist toward light `target`, blocked by the emitters
   in between (they are opaque). */
static float shadow(const hz_scene *s, vec3 p, vec3 wi, float dist, int target, rng *g, integ_counters *c) {
    ray3 sr = {p, wi, 0};
    float th;
    int hit = light_hit_sphere(s, &sr, 0.0f, dist, &th);
    if (hit >= 0 && hit != target) return 0.0f;
    ++c->shadow_rays;
    return trk_transmittance(s, &s->aggregates[0], &sr, dist, RAY_SHADOW, target, g, &c->trk);
}

/* Next-event estimation at a scattering point of volume v: one light, chosen by its selection
   probability; lights v is not linked to give nothing (and cost nothing). Returns the
   phase-weighted, MIS-weighted radiance estimate, without the path throughput. */
static vec3 direct_light(const hz_scene *s, const volume *v, vec3 p, vec3 wd, rng *g, integ_counters *c) {
    float u = rng_f(g), cum = 0;
    int li = -1;
    for (int i = 0; i < s->nlights; ++i) {
        if (s->lights[i].select <= 0) continue;
        li = i;
        cum += s->lights[i].select;
        if (u < cum) break;
    }
    if (li < 0 || !vol_linked(v, li)) return v3s(0);
    const light *l = &s->lights[li];
    float u1 = rng_f(g), u2 = rng_f(g);
    light_sample ls;
    if (!light_sample_at(l, p, u1, u2, &ls) || !(ls.pdf > 0)) return v3s(0);
    float ph = smp_hg_pdf(v->anisotropy, v3_dot(wd, ls.wi));
    float T = shadow(s, p, ls.wi, ls.dist, li, g, c);
    if (T == 0) return v3s(0);
    /* with light links the two techniques would see different media (unlinked volumes are
       null matter only for shadow rays), so direct light comes from NEE alone */
    float w = ls.delta || s->any_links ? 1.0f : smp_power_heuristic(ls.pdf * l->select, ph);
    return v3_scale(ls.li, ph * T * w / (ls.pdf * l->select));
}

/* Adds contribution x, reached after `depth` scattering events, to the result. */
static void add(integ_result *out, vec3 x, int depth) {
    out->radiance = v3_add(out->radiance, x);
    if (depth == 0)
        out->emission = v3_add(out->emission, x);
    else if (depth == 1)
        out->direct = v3_add(out->direct, x);
    else
        out->indirect = v3_add(out->indirect, x);
}

void integ_radiance(const hz_scene *s, ray3 r, rng *g, integ_counters *c, integ_result *out) {
    const aggregate *agg = &s->aggregates[0];
    vec3 zero = v3s(0);
    out->radiance = out->emission = out->direct = out->indirect = out->albedo = zero;
    out->depth = 0;
    vec3 beta = v3s(1);
    int cls = RAY_CAMERA, depth = 0;
    float phase_pdf = 0;          /* pdf of the last phase sample, for MIS at lights */
    for (;;) {
        float t_light = INFINITY, t_vol;
        int light_hit = light_hit_sphere(s, &r, 0.0f, INFINITY, &t_light);
        int vi;
        if (trk_free_flight(s, agg, &r, t_light, cls, g, &c->trk, &t_vol, &vi)) {
            const volume *v = &s->volumes[vi];
            vec3 p = ray_at(&r, t_vol);
            if (depth == 0) {
                out->albedo = v->matte ? zero : v->albedo;
                out->depth = t_vol;
            }
            /* a matte volume holds out: it absorbs, and adds no colour of its own */
            if (v->matte) break;
            if (v->emit.type == EMIT_COLOR) /* collision estimator of σa·Le: weight σa/σt */
                add(out, v3_mul(beta, v3_mul(v3_sub(v3s(1), v->albedo), v->emit_radiance)), depth);
            if (depth >= s->render.max_depth) break;
            beta = v3_mul(beta, v->albedo);
            if (v3_is_zero(beta)) break;
            add(out, v3_mul(beta, direct_light(s, v, p, r.d, g, c)), depth + 1);
            /* Russian roulette after a few bounces, on the throughput's largest channel */
            if (depth >= 3) {
                float q = fminf(0.95f, v3_maxc(beta));
                if (rng_f(g) >= q) break;
                beta = v3_scale(beta, 1.0f / q);
            }
            float u1 = rng_f(g), u2 = rng_f(g);
            r.o = p;
            r.d = smp_hg(v->anisotropy, r.d, u1, u2, &phase_pdf);
            cls = RAY_INDIRECT;
            ++depth;
            ++c->indirect_rays;
            continue;
        }
        /* the ray left the volumes: it sees an emitter or the environment (after a scattering
           event that is direct light, which NEE alone estimates when there are light links) */
        if (cls != RAY_CAMERA && s->any_links) break;
        if (light_hit >= 0) {
            const light *l = &s->lights[light_hit];
            float w = cls == RAY_CAMERA ? 1.0f : smp_power_heuristic(phase_pdf, light_pdf(l, r.o, r.d) * l->select);
            add(out, v3_mul(beta, v3_scale(light_emitted(l, &r, t_light), w)), depth);
        } else {
            for (int i = 0; i < s->nlights; ++i) {
                const light *l = &s->lights[i];
                if (l->type != LIGHT_ENVIRONMENT) continue;
                float w = cls == RAY_CAMERA ? 1.0f
                                            : smp_power_heuristic(phase_pdf, light_pdf(l, r.o, r.d) * l->select);
                add(out, v3_mul(beta, v3_scale(light_environment(l, r.d), w)), depth);
            }
            if (cls == RAY_CAMERA) add(out, v3_mul(beta, light_distant_disks(s, r.d)), depth);
        }
        break;
    }
}

float integ_alpha(const hz_scene *s, ray3 r, rng *g, integ_counters *c) {
    const aggregate *agg = &s->aggregates[0];
    float t_light = INFINITY;
    int opaque = light_hit_sphere(s, &r, 0.0f, INFINITY, &t_light) >= 0;
    if (s->render.alpha_estimator == ALPHA_RATIO) {
        float T, am;
        trk_alpha_ratio(s, agg, &r, t_light, g, &c->trk, &T, &am);
        return 1.0f - (opaque ? 0.0f : T) - am;
    }
    float t;
    int vol;
    if (trk_free_flight(s, agg, &r, t_light, RAY_CAMERA, g, &c->trk, &t, &vol))
        return s->volumes[vol].matte ? 0.0f : 1.0f;
    return opaque ? 1.0f : 0.0f;
}
