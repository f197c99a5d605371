/* integrator: volumetric path tracing through surfaces and interior aggregates — delta-
   tracking free flight in the aggregate on top of the ray's stack, next-event estimation with
   MIS against phase and BSDF sampling, Russian roulette, emission, light links, matte
   holdouts — and the alpha pass. */
#include "integrator.h"
#include "bsdf.h"
#include "light.h"
#include "nanovdb.h"
#include "sampling.h"
#include "surface.h"

/* ---------------------------------------------------------------- the aggregate stack */

/* A dielectric that an interior aggregate is bound to replaces the aggregate walked while the
   ray is inside it; leaving through the same surface restores the one below. An entry with
   aggregate -1 is the inside of a dielectric that names none: nothing is walked there. */
static void stack_init(agg_stack *st) {
    st->n = 1;
    st->agg[0] = 0; /* global */
    st->shape[0] = -1;
}

static inline const aggregate *stack_top(const hz_scene *s, const agg_stack *st) {
    int a = st->agg[st->n - 1];
    return a >= 0 ? &s->aggregates[a] : NULL;
}

/* Crossing shape `shape` with material m, entering when `front`. Returns 0 when the stack
   is full (the documented limit: the path ends there). */
static int stack_cross(agg_stack *st, const material *m, int shape, int front) {
    if (front) {
        if (st->n >= HZ_STACK_MAX) return 0;
        st->agg[st->n] = m->interior;
        st->shape[st->n] = shape;
        ++st->n;
        return 1;
    }
    /* leaving: drop this surface's entry (the top one unless surfaces overlap) */
    for (int i = st->n - 1; i >= 1; --i)
        if (st->shape[i] == shape) {
            for (int k = i; k + 1 < st->n; ++k) {
                st->agg[k] = st->agg[k + 1];
                st->shape[k] = st->shape[k + 1];
            }
            --st->n;
            break;
        }
    return 1;
}

/* An ior-1 dielectric is an index-matched interface: rays cross it unbent (bsdf.h). */
static inline int index_matched(const material *m) { return m->type == MAT_DIELECTRIC && m->ior == 1.0f; }

/* ---------------------------------------------------------------- shadow rays */

/* Transmittance from o along wi over dist toward light `target` (-1: none), walking the
   aggregates the stack gives, through index-matched interfaces. Other surfaces block: light
   reaches the inside of a dielectric through path continuation, as in pbrt-v4, since a
   straight shadow ray cannot follow refraction. Emitters other than the target block too. */
static float shadow(const hz_scene *s, const agg_stack *stk, vec3 o, vec3 wi, float dist, int target, float time,
                    rng *g, integ_counters *c) {
    ray3 sr = {o, wi, time};
    float th;
    int hit = light_hit(s, &sr, 0.0f, dist, &th);
    if (hit >= 0 && hit != target) return 0.0f;
    ++c->shadow_rays;
    agg_stack st = *stk;
    float T = 1.0f, left = dist;
    for (int crossings = 0; crossings < 4 * HZ_STACK_MAX; ++crossings) {
        surf_hit h;
        int hs = s->surfaces && surf_intersect(s->surfaces, &sr, 0.0f, left, VIS_SHADOW, &h);
        const aggregate *a = stack_top(s, &st);
        if (a) T *= trk_transmittance(s, a, &sr, hs ? h.t : left, RAY_SHADOW, target, g, &c->trk);
        if (!hs || !(T > 0)) return T;
        const material *m = &s->materials[h.material];
        if (!index_matched(m) || !stack_cross(&st, m, h.shape, h.front)) return 0.0f;
        vec3 no = surf_spawn(&h, wi);
        left -= v3_len(v3_sub(no, sr.o));
        sr.o = no;
        if (!(left > 0)) return T;
    }
    return 0.0f;
}

/* ---------------------------------------------------------------- next-event estimation */

/* A scattering vertex: a point in volume v (phase function), or on a surface (BSDF). */
typedef struct vertex {
    vec3 p;
    vec3 wd;              /* propagation direction of the arriving ray */
    const volume *v;      /* volume vertex, or NULL */
    const surf_hit *h;    /* surface vertex, or NULL */
    const material *m;
} vertex;

/* One light, chosen by its selection probability; lights a volume is not linked to give
   nothing. Returns the scattering-weighted, MIS-weighted estimate, without the throughput. */
static vec3 direct_light(const hz_scene *s, const vertex *x, const agg_stack *st, float time, rng *g,
                         integ_counters *c) {
    float u = rng_f(g), cum = 0;
    int li = -1;
    for (int i = 0; i < s->nlights; ++i) {
        if (s->lights[i].select <= 0) continue;
        li = i;
        cum += s->lights[i].select;
        if (u < cum) break;
    }
    if (li < 0 || (x->v && !vol_linked(x->v, li))) return v3s(0);
    const light *l = &s->lights[li];
    float u1 = rng_f(g), u2 = rng_f(g);
    light_sample ls;
    if (!light_sample_at(l, x->p, u1, u2, &ls) || !(ls.pdf > 0)) return v3s(0);
    vec3 f;
    float spdf;
    vec3 o = x->p;
    if (x->v) {
        spdf = smp_hg_pdf(x->v->anisotropy, v3_dot(x->wd, ls.wi));
        f = v3s(spdf);
    } else {
        vec3 wo = v3_scale(x->wd, -1);
        f = bsdf_eval(x->m, x->h->ns, x->h->ng, wo, ls.wi);
        if (v3_is_zero(f)) return v3s(0);
        spdf = bsdf_pdf(x->m, x->h->ns, x->h->ng, wo, ls.wi);
        o = surf_spawn(x->h, ls.wi);
    }
    int mode = s->render.light_sampling;
    if (mode == LIGHTS_PHASE && !ls.delta) return v3s(0); /* phase sampling alone finds it */
    float T = shadow(s, st, o, ls.wi, ls.dist, li, time, g, c);
    if (T == 0) return v3s(0);
    /* with light links the two techniques would see different media (unlinked volumes are
       null matter only for shadow rays), so direct light comes from NEE alone */
    float w = ls.delta || s->any_links || mode == LIGHTS_LIGHT ? 1.0f : smp_power_heuristic(ls.pdf * l->select, spdf);
    return v3_scale(v3_mul(ls.li, f), T * w / (ls.pdf * l->select));
}

/* Emitted radiance Le of volume v at world point p (its source term is σa·Le). */
static vec3 vol_emission(const volume *v, vec3 p) {
    switch (v->emit.type) {
    case EMIT_COLOR: return v->emit_radiance;
    case EMIT_BLACKBODY: {
        float kelvin = nvdb_grid_sample(v->emit_grid, xf_point(&v->to_local, p));
        return v3_scale(nvdb_blackbody(kelvin), v->emit.scale);
    }
    case EMIT_GRID: {
        float e = nvdb_grid_sample(v->emit_grid, xf_point(&v->to_local, p));
        return v3_scale(v->emit.color, e * v->emit.scale);
    }
    default: return v3s(0);
    }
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

/* MIS weight of an emitter that a sampled ray reached (prev_pdf: the sampling pdf there). */
static float emitter_weight(const hz_scene *s, int cls, int prev_delta, float prev_pdf, const light *l, vec3 o,
                            vec3 d) {
    if (cls == RAY_CAMERA || prev_delta) return 1.0f;
    if (s->render.light_sampling != LIGHTS_MIS) return s->render.light_sampling == LIGHTS_PHASE ? 1.0f : 0.0f;
    return smp_power_heuristic(prev_pdf, light_pdf(l, o, d) * l->select);
}

/* ---------------------------------------------------------------- the lighting pass */

void integ_radiance(const hz_scene *s, ray3 r, rng *g, integ_counters *c, integ_result *out) {
    vec3 zero = v3s(0);
    out->radiance = out->emission = out->direct = out->indirect = out->albedo = zero;
    out->depth = 0;
    vec3 beta = v3s(1);
    int cls = RAY_CAMERA, depth = 0, prev_delta = 0;
    float prev_pdf = 0; /* pdf of the last phase or BSDF sample, for MIS at emitters */
    float travelled = 0; /* along the camera ray, for the depth AOV across interfaces */
    agg_stack st;
    stack_init(&st);
    for (int guard = 0; guard < 1 << 16; ++guard) {
        surf_hit h;
        int hs = s->surfaces && surf_intersect(s->surfaces, &r, 0.0f, INFINITY, 1u << cls, &h);
        float t_surf = hs ? h.t : INFINITY, t_light = t_surf, t_vol;
        int light_hit_i = light_hit(s, &r, 0.0f, t_surf, &t_light);
        float tmax = light_hit_i >= 0 ? t_light : t_surf;
        const aggregate *agg = stack_top(s, &st);
        int vi;
        if (agg && trk_free_flight(s, agg, &r, tmax, cls, g, &c->trk, &t_vol, &vi)) {
            const volume *v = &s->volumes[vi];
            vec3 p = ray_at(&r, t_vol);
            if (depth == 0) {
                out->albedo = v->matte ? zero : v->albedo;
                out->depth = travelled + t_vol;
            }
            /* a matte volume holds out: it absorbs, and adds no colour of its own */
            if (v->matte) break;
            if (v->emit.type != EMIT_NONE) /* collision estimator of σa·Le: weight σa/σt */
                add(out, v3_mul(beta, v3_mul(v3_sub(v3s(1), v->albedo), vol_emission(v, p))), depth);
            if (depth >= s->render.max_depth) break;
            beta = v3_mul(beta, v->albedo);
            if (v3_is_zero(beta)) break;
            vertex x = {p, r.d, v, NULL, NULL};
            add(out, v3_mul(beta, direct_light(s, &x, &st, r.time, g, c)), depth + 1);
            if (depth >= 3) { /* Russian roulette on the throughput's largest channel */
                float q = fminf(0.95f, v3_maxc(beta));
                if (rng_f(g) >= q) break;
                beta = v3_scale(beta, 1.0f / q);
            }
            float u1 = rng_f(g), u2 = rng_f(g);
            r.o = p;
            r.d = smp_hg(v->anisotropy, r.d, u1, u2, &prev_pdf);
            prev_delta = 0;
            cls = RAY_INDIRECT;
            ++depth;
            ++c->indirect_rays;
            continue;
        }
        /* after a scattering event an emitter is direct light, which NEE alone estimates when
           there are light links */
        if (light_hit_i >= 0) {
            if (cls == RAY_CAMERA || !s->any_links) {
                const light *l = &s->lights[light_hit_i];
                float w = emitter_weight(s, cls, prev_delta, prev_pdf, l, r.o, r.d);
                add(out, v3_mul(beta, v3_scale(light_emitted(l, &r, t_light), w)), depth);
            }
            break;
        }
        if (!hs) {
            if (cls == RAY_CAMERA || !s->any_links)
                for (int i = 0; i < s->nlights; ++i) {
                    const light *l = &s->lights[i];
                    if (l->type != LIGHT_ENVIRONMENT) continue;
                    float w = emitter_weight(s, cls, prev_delta, prev_pdf, l, r.o, r.d);
                    add(out, v3_mul(beta, v3_scale(light_environment(l, r.d), w)), depth);
                }
            if (cls == RAY_CAMERA) add(out, v3_mul(beta, light_distant_disks(s, r.d)), depth);
            break;
        }
        /* a surface */
        const material *m = &s->materials[h.material];
        if (index_matched(m)) { /* the ray goes on unbent: no scattering event */
            if (!stack_cross(&st, m, h.shape, h.front)) break;
            vec3 no = surf_spawn(&h, r.d);
            travelled += v3_len(v3_sub(no, r.o));
            r.o = no;
            continue;
        }
        if (depth == 0) {
            out->albedo = m->type == MAT_DIELECTRIC ? v3s(1) : (m->type == MAT_MATTE ? zero : m->reflectance);
            out->depth = travelled + h.t;
        }
        if (m->type == MAT_MATTE || depth >= s->render.max_depth) break; /* a holdout is black */
        vec3 wo = v3_scale(r.d, -1);
        if (!bsdf_is_delta(m)) {
            vertex x = {h.p, r.d, NULL, &h, m};
            add(out, v3_mul(beta, direct_light(s, &x, &st, r.time, g, c)), depth + 1);
        }
        bsdf_sample_out bs;
        float u1 = rng_f(g), u2 = rng_f(g), u3 = rng_f(g);
        if (!bsdf_sample(m, h.ns, h.ng, wo, u1, u2, u3, &bs)) break;
        beta = v3_mul(beta, bs.weight);
        if (v3_is_zero(beta)) break;
        if (bs.crossed && !stack_cross(&st, m, h.shape, h.front)) break;
        if (depth >= 3) {
            float q = fminf(0.95f, v3_maxc(beta));
            if (rng_f(g) >= q) break;
            beta = v3_scale(beta, 1.0f / q);
        }
        prev_delta = (bs.flags & BSDF_SPECULAR) != 0;
        prev_pdf = bs.pdf;
        r.o = surf_spawn(&h, bs.wi);
        r.d = bs.wi;
        cls = RAY_INDIRECT;
        ++depth;
        ++c->indirect_rays;
    }
}

/* ---------------------------------------------------------------- the alpha pass */

float integ_alpha(const hz_scene *s, ray3 r, rng *g, integ_counters *c) {
    agg_stack st;
    stack_init(&st);
    int ratio = s->render.alpha_estimator == ALPHA_RATIO;
    float T = 1.0f, am = 0.0f; /* ratio form: transmittance so far and the matte correction */
    for (int guard = 0; guard < 4 * HZ_STACK_MAX; ++guard) {
        surf_hit h;
        int hs = s->surfaces && surf_intersect(s->surfaces, &r, 0.0f, INFINITY, VIS_CAMERA, &h);
        float t_surf = hs ? h.t : INFINITY, t_light = t_surf;
        int lh = light_hit(s, &r, 0.0f, t_surf, &t_light) >= 0;
        float tmax = lh ? t_light : t_surf;
        const aggregate *agg = stack_top(s, &st);
        if (agg) {
            if (ratio) {
                float Tp, amp;
                trk_alpha_ratio(s, agg, &r, tmax, g, &c->trk, &Tp, &amp);
                am += T * amp;
                T *= Tp;
            } else {
                float t;
                int vol;
                if (trk_free_flight(s, agg, &r, tmax, RAY_CAMERA, g, &c->trk, &t, &vol))
                    return s->volumes[vol].matte ? 0.0f : 1.0f;
            }
        }
        if (lh) return ratio ? 1.0f - am : 1.0f; /* an emitter is opaque */
        if (!hs) return ratio ? 1.0f - T - am : 0.0f;
        const material *m = &s->materials[h.material];
        if (m->type == MAT_MATTE) return ratio ? 1.0f - am - T : 0.0f; /* held out: its share joins α_m */
        if (!index_matched(m)) return ratio ? 1.0f - am : 1.0f;            /* opaque */
        if (!stack_cross(&st, m, h.shape, h.front)) return ratio ? 1.0f - am : 1.0f;
        r.o = surf_spawn(&h, r.d);
    }
    return ratio ? 1.0f - am : 1.0f;
}
