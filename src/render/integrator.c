/* integrator: volumetric path tracing through surfaces and interior aggregates — delta-
   tracking free flight in the aggregate on top of the ray's stack, next-event estimation with
   MIS against phase and BSDF sampling, Russian roulette, emission, light links, matte
   holdouts, emissive volumes as light sources (vlight.h), equiangular sampling toward
   sphere and quad lights, product importance sampling with virtual density segments (vds.h)
   — and the alpha pass. */
#include "integrator.h"
#include "aggstack.h"
#include "bsdf.h"
#include "light.h"
#include "light_select.h"
#include "sampling.h"
#include "spectral.h"
#include "surface.h"
#include "vds.h"
#include "vlight.h"
#include "volume.h"

/* ---------------------------------------------------------------- far origins */

/* Where the line o + d·t, t >= 0, enters box b grown by a margin (1e-3 of its diagonal plus
   about 80 float ulps of its largest coordinate, so that the entry point rounded to float
   still lies outside b), in double: 0 when o is inside, −1 when the line misses it. */
static double box_entry(box3 b, vec3 o, vec3 d) {
    if (box_is_empty(b)) return -1;
    double lo[3] = {b.lo.x, b.lo.y, b.lo.z}, hi[3] = {b.hi.x, b.hi.y, b.hi.z};
    double od[3] = {o.x, o.y, o.z}, dd[3] = {d.x, d.y, d.z}, big = 0, diag2 = 0;
    for (int k = 0; k < 3; ++k) {
        big = fmax(big, fmax(fabs(lo[k]), fabs(hi[k])));
        diag2 += (hi[k] - lo[k]) * (hi[k] - lo[k]);
    }
    double m = 1e-3 * sqrt(diag2) + 1e-5 * big, t0 = 0, t1 = INFINITY;
    for (int k = 0; k < 3; ++k) {
        double a = lo[k] - m, c = hi[k] + m;
        if (dd[k] == 0) {
            if (!(od[k] >= a && od[k] <= c)) return -1;
            continue;
        }
        a = (a - od[k]) / dd[k];
        c = (c - od[k]) / dd[k];
        t0 = fmax(t0, fmin(a, c));
        t1 = fmin(t1, fmax(a, c));
    }
    return t0 <= t1 ? t0 : -1;
}

/* The ray parameter is a float measured from the ray's origin: seen from 10⁶ units away,
   segment ends a tenth of a unit apart merge, and from 10⁷ a thin slab vanishes and a
   sphere's quadratic cancels (it then reports hits that are not there). So a camera ray
   whose origin lies outside everything it could meet (aggregates, shapes, sphere and quad
   lights; environments and sun disks depend on its direction alone) starts instead just
   before the first of them, the point computed in double, and every walk, Embree query and
   light test works with small t; a ray that meets none of them starts where it passes
   nearest the centre of their bounds, where no test cancels. Returns the distance moved
   (for the depth AOV); 0 leaves the ray as it was. */
static float enter_scene(const hz_scene *s, ray3 *r) {
    double t = INFINITY;
    box3 all = box_empty();
    for (int i = 0; i < s->naggregates; ++i) {
        if (s->aggregates[i].nvolumes <= 0) continue;
        all = box_union(all, s->aggregates[i].bounds);
        double e = box_entry(s->aggregates[i].bounds, r->o, r->d);
        if (e >= 0) t = fmin(t, e);
    }
    all = box_union(all, surf_bounds(s->surfaces));
    double e = box_entry(surf_bounds(s->surfaces), r->o, r->d);
    if (e >= 0) t = fmin(t, e);
    for (int i = 0; i < s->nlights; ++i) {
        const light *l = &s->lights[i];
        box3 b = box_empty();
        if (l->type == LIGHT_SPHERE) {
            b.lo = v3_sub(l->center, v3s(l->radius));
            b.hi = v3_add(l->center, v3s(l->radius));
        } else if (l->type == LIGHT_QUAD) {
            b = box_grow(box_grow(b, l->corner), v3_add(l->corner, l->edge_u));
            b = box_grow(box_grow(b, v3_add(l->corner, l->edge_v)), v3_add(v3_add(l->corner, l->edge_u), l->edge_v));
        }
        all = box_union(all, b);
        e = box_entry(b, r->o, r->d);
        if (e >= 0) t = fmin(t, e);
    }
    if (t == INFINITY && !box_is_empty(all)) {
        vec3 c = box_center(all);
        t = ((double)c.x - r->o.x) * r->d.x + ((double)c.y - r->o.y) * r->d.y + ((double)c.z - r->o.z) * r->d.z;
    }
    if (!(t > 0) || !isfinite(t)) return 0.0f;
    r->o = v3((float)(r->o.x + r->d.x * t), (float)(r->o.y + r->d.y * t), (float)(r->o.z + r->d.z * t));
    return (float)t;
}

/* ---------------------------------------------------------------- shadow rays */

/* Transmittance by render.transmittance: residual ratio tracking, or unbiased ray marching
   (its per-segment rule inside; docs/rendering.md). A ray-marched estimate may be negative:
   callers test for exactly 0 (or NaN), never for T > 0, since dropping the negative
   estimates would bias the rest. */
static float transmittance(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, int light,
                           rng *g, trk_counters *c) {
    if (s->render.transmittance == TRANS_MARCH) return trk_transmittance_march(s, a, r, tmax, cls, light, NULL, g, c);
    return trk_transmittance(s, a, r, tmax, cls, light, g, c);
}
static inline int no_light(float T) { return T == 0 || isnan(T); }

/* Transmittance from o along wi over dist toward light `target` (-1: none), walking the
   aggregates the stack gives, through index-matched interfaces. Other surfaces block: light
   reaches the inside of a dielectric through path continuation, as in pbrt-v4, since a
   straight shadow ray cannot follow refraction. Emitters other than the target block too.
   Per channel: with chromatic media each channel has its own (spectral.h); else all three are
   the one grey estimate. */
static vec3 shadow(const hz_scene *s, const agg_stack *stk, vec3 o, vec3 wi, float dist, int target, float time,
                   rng *g, integ_counters *c) {
    ray3 sr = {o, wi, time};
    float th;
    int hit = light_hit(s, &sr, 0.0f, dist, &th);
    if (hit >= 0 && hit != target) return v3s(0);
    ++c->shadow_rays;
    astk_walk w;
    astk_begin(&w, stk, sr, dist);
    surf_hit h;
    int hs;
    const aggregate *a;
    float T = 1.0f;
    vec3 T3 = v3s(1);
    int chroma = s->any_chroma;
    while (astk_leg(s, &w, VIS_SHADOW, &h, &hs, &a)) {
        if (a && chroma) {
            T3 = v3_mul(T3, trk_transmittance_rgb(s, a, &w.r, hs ? h.t : w.left, RAY_SHADOW, target, g, &c->trk[HZ_RAYS_SHADOW]));
            T = v3_maxc(T3);
        } else if (a) {
            T *= transmittance(s, a, &w.r, hs ? h.t : w.left, RAY_SHADOW, target, g, &c->trk[HZ_RAYS_SHADOW]);
        }
        if (!hs || no_light(T)) return chroma ? T3 : v3s(T);
        if (astk_next(s, &w, &h) != ASTK_CROSSED) return v3s(0);
        if (!(w.left > 0)) return chroma ? T3 : v3s(T);
    }
    return v3s(0);
}

/* ---------------------------------------------------------------- MIS weights */

/* Every technique's MIS weight is computed here, by the power heuristic on the pdfs of the
   techniques that estimate the same thing (docs/rendering.md, "Estimators"); equiangular
   sampling's pair, which needs the segment, is eq_weight_distance and eq_weight_point below. */

/* Light NEE of light l (selection included) against the phase or BSDF sample (pdf spdf) that
   could have found it. With light links the two techniques would see different media
   (unlinked volumes are null matter only for shadow rays), so direct light comes from NEE
   alone; a delta light only NEE finds. */
static float mis_light_nee(const hz_scene *s, const light_sample *ls, const light *l, float spdf) {
    return ls->delta || s->any_links || s->render.light_sampling == LIGHTS_LIGHT
               ? 1.0f
               : smp_power_heuristic(ls->pdf * l->select, spdf);
}

/* Volume-light NEE (direction pdf vl_pdf) against phase or BSDF sampling (spdf): the NEE
   side's weight; the continuation's side at the emission it reaches is mis_vlight(spdf, vl). */
static float mis_vlight(float pdf, float other) { return smp_power_heuristic(pdf, other); }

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
   nothing, and so do the lights virtual-density-segment sampling covers when vds_skip is set
   (a volume vertex: vds_direct estimated their light along the ray). Returns the scattering-
   weighted, MIS-weighted estimate, without the throughput. */
static vec3 direct_light(const hz_scene *s, const vertex *x, const agg_stack *st, float time, sampler *sp,
                         integ_counters *c, int *chosen, int vds_skip) {
    rng *g = &sp->g;
    int li = lsel_light(s, spl_1d(sp, SPL_LIGHT_CHOICE));
    *chosen = li;
    if (li < 0 || (x->v && !vol_linked(x->v, li)) || (vds_skip && vds_covers(&s->lights[li]))) return v3s(0);
    const light *l = &s->lights[li];
    float ul[2];
    spl_2d(sp, SPL_LIGHT, ul);
    light_sample ls;
    if (!light_sample_at(l, x->p, ul[0], ul[1], &ls) || !(ls.pdf > 0)) return v3s(0);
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
    if (s->render.light_sampling == LIGHTS_PHASE && !ls.delta) return v3s(0); /* phase sampling alone finds it */
    vec3 T = shadow(s, st, o, ls.wi, ls.dist, li, time, g, c);
    if (s->any_chroma ? v3_is_zero(T) : no_light(T.x)) return v3s(0);
    float w = mis_light_nee(s, &ls, l, spdf);
    if (s->any_chroma) return v3_mul(v3_scale(v3_mul(ls.li, f), w / (ls.pdf * l->select)), T);
    return v3_scale(v3_mul(ls.li, f), T.x * w / (ls.pdf * l->select));
}

/* Direct light arriving at o from along unit d, as next-event estimation with a delta light
   sample in that direction would estimate it: the first sphere or quad light that d meets
   (nothing when its unlit back faces o), or else every environment and sun disk seen along
   d, each times shadow()'s transmittance toward it. With light links this is how a delta
   (specular) vertex gets its direct light: NEE cannot sample a delta lobe, and the path's own
   continuation cannot stand in for it, because it walks every volume while a volume not
   linked to a light is null matter for that light's shadows. So a mirror, or glass, shows a
   light through the volumes linked to it, as a rough surface there would in the limit of
   zero roughness; what it shows of the volumes themselves comes from the continuation. */
static void add_lit(integ_result *out, vec3 x, int depth, const light *l);
/* (added to out times beta, light by light, at depth: each to its light group) */
static void direct_along(const hz_scene *s, const agg_stack *st, vec3 o, vec3 d, float time, rng *g,
                         integ_counters *c, integ_result *out, vec3 beta, int depth) {
    ray3 r = {o, d, time};
    float t;
    int li = light_hit(s, &r, 0.0f, INFINITY, &t);
    if (li >= 0) {
        vec3 le = light_emitted(&s->lights[li], &r, t);
        if (!v3_is_zero(le))
            add_lit(out, v3_mul(beta, v3_mul(le, shadow(s, st, o, d, t, li, time, g, c))), depth, &s->lights[li]);
        return;
    }
    for (int i = 0; i < s->nlights; ++i) {
        vec3 le = light_escaped(&s->lights[i], d);
        if (!v3_is_zero(le))
            add_lit(out, v3_mul(beta, v3_mul(le, shadow(s, st, o, d, INFINITY, i, time, g, c))), depth, &s->lights[i]);
    }
}

/* Volume emission that a ray from o along unit d picks up at its first real collision: the
   collision estimator's (1 − albedo)·Le there when the collider is a volume light, else 0
   (other emitters are left to path continuation, with weight 1). It walks exactly what the
   path's continuation ray would (ray class indirect, the aggregate stack through index-
   matched interfaces, stopped by other surfaces and by emitters), so given d the two
   techniques below estimate the same ∫ T σa Le along d, and MIS between them is exact. */
static vec3 emission_ray(const hz_scene *s, const agg_stack *stk, vec3 o, vec3 d, float time, rng *g,
                         integ_counters *c) {
    ray3 r = {o, d, time};
    astk_walk w;
    astk_begin(&w, stk, r, INFINITY);
    ++c->shadow_rays;
    surf_hit h;
    int hs;
    const aggregate *agg;
    while (astk_leg(s, &w, VIS_INDIRECT, &h, &hs, &agg)) {
        float t_surf = hs ? h.t : INFINITY, t_light = t_surf, t_vol;
        int lh = light_hit(s, &w.r, 0.0f, t_surf, &t_light) >= 0;
        int vi;
        if (agg && trk_free_flight(s, agg, &w.r, lh ? t_light : t_surf, RAY_INDIRECT, g, &c->trk[HZ_RAYS_SHADOW],
                                   &t_vol, &vi)) {
            const volume *v = &s->volumes[vi];
            if (!v->vlight || v->matte) return v3s(0);
            return v3_mul(v3_sub(v3s(1), v->albedo), vol_emission(v, ray_at(&w.r, t_vol), w.r.time));
        }
        if (lh || !hs) return v3s(0);
        if (astk_next(s, &w, &h) != ASTK_CROSSED) return v3s(0);
    }
    return v3s(0);
}

/* Next-event estimation of the volume lights (vlight.h), as a direction technique: a point y
   drawn from the tables (in proportion to σa·Le, times visibility) gives the direction
   ω = (y − x)/|y − x|, whose solid-angle pdf vl_dir_pdf is the table's pdf integrated along
   the ray (∫ pdf_V t² dt, exact by a DDA over the cells); along ω the emission is estimated by
   the collision estimator of emission_ray. Phase or BSDF sampling estimates the same
   quantity along its own direction (the path's next collision), so the two are combined by
   the power heuristic on their direction pdfs, which are both known exactly: the NEE weight
   here, the phase weight at the path's next collision (integ_radiance). Since f = pdf for
   phase sampling, w·f/pdf_vl <= 1/2: no fireflies from vertices inside or next to a dense
   emitter, where a point-to-point estimator (σa·Le·T/(pdf_V·r²)) has them. */
static vec3 direct_vlights(const hz_scene *s, const vertex *x, const agg_stack *st, float time, rng *g,
                           integ_counters *c) {
    float u0 = rng_f(g), u1 = rng_f(g), u2 = rng_f(g), u3 = rng_f(g), u4 = rng_f(g);
    vl_sample vs;
    if (!vl_sample_point(s, u0, u1, u2, u3, u4, &vs)) return v3s(0);
    vec3 to = v3_sub(vs.p, x->p);
    float d = v3_len(to);
    if (!(d > 0)) return v3s(0);
    vec3 wi = v3_scale(to, 1.0f / d), f, o = x->p;
    float spdf;
    agg_stack st2 = *st;
    if (x->v) {
        spdf = smp_hg_pdf(x->v->anisotropy, v3_dot(x->wd, wi));
        f = v3s(spdf);
    } else {
        vec3 wo = v3_scale(x->wd, -1);
        f = bsdf_eval(x->m, x->h->ns, x->h->ng, wo, wi);
        if (v3_is_zero(f)) return v3s(0);
        spdf = bsdf_pdf(x->m, x->h->ns, x->h->ng, wo, wi);
        o = surf_spawn(x->h, wi);
        /* a transmitted direction enters or leaves the surface's interior, as the BSDF sample
           of the path would: the emission ray must walk the same aggregates */
        if ((v3_dot(wi, x->h->ng) > 0) != (v3_dot(wo, x->h->ng) > 0) &&
            !astk_cross(&st2, x->m, x->h->shape, x->h->front))
            return v3s(0);
    }
    float pdf = vl_dir_pdf(s, x->p, wi);
    if (!(pdf > 0)) return v3s(0);
    vec3 le = emission_ray(s, &st2, o, wi, time, g, c);
    if (v3_is_zero(le)) return v3s(0);
    return v3_scale(v3_mul(f, le), mis_vlight(pdf, spdf) / pdf);
}

/* ---------------------------------------------------------------- equiangular sampling */

/* Equiangular sampling (Kulla & Fajardo 2012) of single scattering toward sphere and quad
   lights, combined with distance sampling by MIS (render.equiangular). Each free-flight
   segment [a, b] of a ray (its part inside the aggregate's bounds) gets one extra estimate:
   a light L picked as direct_light picks, a point t with the equiangular pdf toward L's
   centre, and T(0, t)·Σ σt·albedo·phase·Li·T_L / (p_eq(t)·pdf_L·select_L), T by ratio
   tracking. The distance technique's direct light toward L at a collision t (NEE and the
   phase-sampled hit of L from t) is weighted by w_d(t) and the equiangular estimate by
   w_eq(t) = 1 − w_d(t), both from the power heuristic of p_eq(t) against a deterministic
   stand-in for the distance pdf, p̃(t) = σ_n(t)·e^(−σ(t)·t) (σ_n: the non-matte extinction
   at t, σ: all of it; the true pdf, σ_n·T(0, t), is not known in closed form). Weights
   that sum to 1 at every t keep the sum unbiased whatever the stand-in; it only steers which
   technique carries which part (equiangular near the light in thin media, distance sampling
   in dense ones). The equiangular point uses light sampling alone, since nothing continues
   from it. Off with light links, with light_sampling "phase", and with moving volumes. */
typedef struct eq_seg {
    int on;
    vec3 o, d;                /* the segment's ray */
    float a, b;               /* its part inside the aggregate's bounds */
    float time;               /* the ray's time */
    const aggregate *agg;
    int cls;                  /* the ray class free flight used */
} eq_seg;

static int eq_enabled(const hz_scene *s) {
    /* chromatic media: off (its transmittances and weights are one channel's) */
    if (!s->render.equiangular || s->any_links || s->any_chroma || s->render.light_sampling == LIGHTS_PHASE) return 0;
    for (int i = 0; i < s->nvolumes; ++i)
        if (!vol_is_static(&s->volumes[i])) return 0; /* moving or velocity-blurred */
    return 1;
}

/* The point equiangular sampling aims at for light l, when it is a sphere or a quad. */
static int eq_target(const light *l, vec3 *c) {
    if (l->type == LIGHT_SPHERE) *c = l->center;
    else if (l->type == LIGHT_QUAD) *c = v3_add(l->corner, v3_scale(v3_add(l->edge_u, l->edge_v), 0.5f));
    else return 0;
    return 1;
}

static void eq_frame(const eq_seg *q, vec3 c, float *delta, float *D, float *ta, float *tb) {
    vec3 oc = v3_sub(c, q->o);
    *delta = v3_dot(oc, q->d);
    *D = fmaxf(v3_len(v3_sub(oc, v3_scale(q->d, *delta))), 1e-4f);
    *ta = atan2f(q->a - *delta, *D);
    *tb = atan2f(q->b - *delta, *D);
}

static float eq_pdf(const eq_seg *q, vec3 c, float t) {
    float delta, D, ta, tb;
    eq_frame(q, c, &delta, &D, &ta, &tb);
    if (!(tb > ta) || t < q->a || t > q->b) return 0.0f;
    float x = t - delta;
    return D / ((tb - ta) * (D * D + x * x));
}

/* Non-matte and total extinction at p of the segment's volumes visible to its class, and
   (scat non-NULL) Σ σs·phase(wd·wi) over the non-matte ones. */
static void eq_sigma(const hz_scene *s, const eq_seg *q, vec3 p, float *nm, float *all, vec3 wd, vec3 wi,
                     vec3 *scat, trk_counters *c) {
    *nm = *all = 0;
    if (scat) *scat = v3s(0);
    unsigned bit = 1u << q->cls;
    for (int k = 0; k < q->agg->nvolumes; ++k) {
        const volume *v = &s->volumes[q->agg->volumes[k]];
        if (!(v->visibility & bit)) continue;
        float e = vol_extinction(v, p, q->time, &c->density_evals);
        if (!(e > 0)) continue;
        *all += e;
        if (v->matte) continue;
        *nm += e;
        if (scat) *scat = v3_add(*scat, v3_scale(v->albedo, e * smp_hg_pdf(v->anisotropy, v3_dot(wd, wi))));
    }
}

/* w_d(t): the distance technique's weight for light target c at the collision p = o + d·t
   (its light NEE there, and its phase-sampled hit of that light). */
static float eq_weight_distance(const hz_scene *s, const eq_seg *q, vec3 c, vec3 p, float t, trk_counters *tc) {
    float nm, all;
    eq_sigma(s, q, p, &nm, &all, q->d, q->d, NULL, tc);
    float pd = nm * expf(-all * t);
    return smp_power_heuristic(pd, eq_pdf(q, c, t));
}

/* w_eq(t): the equiangular point's weight, given its pdf pe and the extinctions at it. */
static float eq_weight_point(float pe, float nm, float all, float t) {
    return smp_power_heuristic(pe, nm * expf(-all * t));
}

static vec3 eq_direct(const hz_scene *s, const eq_seg *q, const agg_stack *st, float time, rng *g,
                      integ_counters *c, int *chosen) {
    float u = rng_f(g), ut = rng_f(g), u1 = rng_f(g), u2 = rng_f(g);
    int li = lsel_light(s, u); /* as direct_light picks */
    *chosen = li;
    vec3 ct;
    if (li < 0 || !eq_target(&s->lights[li], &ct)) return v3s(0);
    const light *l = &s->lights[li];
    float delta, D, ta, tb;
    eq_frame(q, ct, &delta, &D, &ta, &tb);
    if (!(tb > ta)) return v3s(0);
    float t = delta + D * tanf(ta + ut * (tb - ta));
    t = fminf(fmaxf(t, q->a), q->b);
    float pe = eq_pdf(q, ct, t);
    if (!(pe > 0)) return v3s(0);
    vec3 p = v3_madd(q->o, q->d, t);
    light_sample ls;
    if (!light_sample_at(l, p, u1, u2, &ls) || !(ls.pdf > 0)) return v3s(0);
    float nm, all;
    vec3 scat;
    eq_sigma(s, q, p, &nm, &all, q->d, ls.wi, &scat, INTEG_PATH(c, q->cls));
    if (v3_is_zero(scat)) return v3s(0);
    float w = eq_weight_point(pe, nm, all, t);
    if (!(w > 0)) return v3s(0);
    ray3 r = {q->o, q->d, time};
    float T0 = transmittance(s, q->agg, &r, t, q->cls, -1, g, INTEG_PATH(c, q->cls));
    if (no_light(T0)) return v3s(0);
    float Tl = shadow(s, st, p, ls.wi, ls.dist, li, time, g, c).x; /* grey: eq_enabled */
    if (no_light(Tl)) return v3s(0);
    return v3_scale(v3_mul(scat, ls.li), T0 * Tl * w / (pe * ls.pdf * l->select));
}

/* ---------------------------------------------------------------- virtual density segments */

/* Single scattering from the lights along ray r over (0, tmax), by product importance
   sampling with virtual density segments (vds.h): the resampled point's estimate times
   T(0, t) by residual ratio tracking and the transmittance of its shadow ray (shadow(), as
   next-event estimation at a collision there would trace it). With it on, it replaces next-
   event estimation of the lights it covers (sphere, quad, distant: vds_covers) at volume
   collisions, and the phase-sampled hits of those lights after them (its MIS partner), so
   their direct light at volume vertices is counted once; environment lights, emission, volume
   lights and surface vertices are estimated as without it. */
static vec3 vds_direct(const hz_scene *s, const aggregate *agg, const agg_stack *st, const ray3 *r, float tmax,
                       int cls, rng *g, integ_counters *c, int *chosen) {
    vds_pick pk;
    *chosen = -1;
    if (!vds_pick_point(s, agg, r, tmax, cls, g, INTEG_PATH(c, cls), &pk)) return v3s(0);
    *chosen = pk.light;
    float T0 = transmittance(s, agg, r, pk.t, cls, -1, g, INTEG_PATH(c, cls));
    if (no_light(T0)) return v3s(0);
    float Tl = shadow(s, st, pk.p, pk.wi, pk.dist, pk.light, r->time, g, c).x; /* grey: vds_enabled */
    if (no_light(Tl)) return v3s(0);
    return v3_scale(pk.weight, T0 * Tl);
}

/* ---------------------------------------------------------------- the path */

/* What the path knows between vertices: the throughput, the ray, where it is in the stack,
   and the last vertex's sampling record, which the emitter its continuation reaches needs
   for its MIS weight. */
typedef struct path {
    sampler *sp;       /* the camera sample's dimensions, and its stream sp->g (sampler.h) */
    ray3 r;            /* the ray being traced (world) */
    vec3 beta;         /* throughput */
    int cls;           /* its ray class (RAY_CAMERA, then RAY_INDIRECT) */
    int depth;         /* scattering events so far */
    agg_stack st;      /* interior aggregates the ray is inside */
    float travelled;   /* along the camera ray to its origin, for the depth AOV (world units) */
    /* the last vertex */
    float prev_pdf;    /* pdf of its phase or BSDF sample (solid angle) */
    int prev_delta;    /* that sample was a delta (specular) event */
    int prev_vl;       /* it ran volume-light NEE and sampled a non-delta direction */
    vec3 prev_p;       /* the vertex (world): the origin of the volume-light pdf */
    int prev_vds;      /* it was in a volume and left its VDS-covered lights to vds_direct */
    eq_seg prev_q;     /* equiangular: the segment it lay on (on = 0: none) */
    float prev_t;      /* and its distance along it */
    int seen0;         /* the camera ray's first collision set the albedo and depth AOVs */
} path;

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

/* The same for light from light l (NULL: none chosen): scattered light also goes to l's
   light group, so emission plus the groups is the beauty when every light has one. */
static void add_lit(integ_result *out, vec3 x, int depth, const light *l) {
    add(out, x, depth);
    if (depth > 0 && l && l->group >= 0) out->group[l->group] = v3_add(out->group[l->group], x);
}

static const light *light_at(const hz_scene *s, int li) { return li >= 0 ? &s->lights[li] : NULL; }

/* Russian roulette on the throughput's largest channel, from the third bounce: 0 ends the
   path. */
static int roulette(path *P) {
    if (P->depth < 3) return 1;
    float q = fminf(0.95f, v3_maxc(P->beta));
    if (spl_1d(P->sp, SPL_RR) >= q) return 0;
    P->beta = v3_scale(P->beta, 1.0f / q);
    return 1;
}

/* ---------------------------------------------------------------- emitter hits */

/* MIS weight of light l that the path's ray reached, against the NEE that could have
   sampled it from the last vertex. After a delta (specular) event no next-event estimate
   reached the emitter through it, so the hit is the only estimate: weight 1. A sun disk is
   sampled as a delta light, so after any other event it is next-event estimation's alone.
   A sphere or quad light after an equiangular segment gives up equiangular's share. */
static float mis_emitter_hit(const hz_scene *s, const path *P, const light *l, trk_counters *tc) {
    float w;
    if (P->cls == RAY_CAMERA || P->prev_delta) w = 1.0f;
    else if (l->type == LIGHT_DISTANT) w = 0.0f;
    else if (s->render.light_sampling != LIGHTS_MIS) w = s->render.light_sampling == LIGHTS_PHASE ? 1.0f : 0.0f;
    else w = smp_power_heuristic(P->prev_pdf, light_pdf(l, P->r.o, P->r.d) * l->select);
    vec3 ct;
    if (P->cls != RAY_CAMERA && P->prev_q.on && w > 0 && eq_target(l, &ct)) /* equiangular's share */
        w *= eq_weight_distance(s, &P->prev_q, ct, P->prev_p, P->prev_t, tc);
    return w;
}

/* A sphere or quad light reached at t_light. After a scattering event an emitter is direct
   light, which NEE alone estimates when there are light links (direct_along after a specular
   event); after a vertex that left this light to vds_direct, its hit is vds's already. */
static void hit_light(const hz_scene *s, const path *P, int li, float t_light, integ_counters *c, integ_result *out) {
    const light *l = &s->lights[li];
    if ((P->cls == RAY_CAMERA || !s->any_links) && !(P->prev_vds && vds_covers(l))) {
        float w = mis_emitter_hit(s, P, l, INTEG_PATH(c, P->cls));
        add_lit(out, v3_mul(P->beta, v3_scale(light_emitted(l, &P->r, t_light), w)), P->depth, l);
    }
}

/* The ray left the scene: environments (vds covers none) and sun disks. */
static void hit_escaped(const hz_scene *s, const path *P, integ_counters *c, integ_result *out) {
    if (P->cls != RAY_CAMERA && s->any_links) return;
    for (int i = 0; i < s->nlights; ++i) {
        const light *l = &s->lights[i];
        if (P->cls == RAY_CAMERA && l->camera_hidden) continue; /* seen through: alpha 0, black */
        vec3 le = light_escaped(l, P->r.d);
        if (v3_is_zero(le)) continue;
        float w = mis_emitter_hit(s, P, l, INTEG_PATH(c, P->cls));
        add_lit(out, v3_mul(P->beta, v3_scale(le, w)), P->depth, l);
    }
}

/* Emission of volume v at the collision p: the collision estimator of σa·Le (weight σa/σt).
   A volume light's emission after a vertex that ran volume-light NEE is the phase/BSDF
   technique of that MIS. */
static void hit_volume_emission(const hz_scene *s, const path *P, const volume *v, vec3 p, integ_result *out) {
    float w = v->vlight && P->prev_vl ? mis_vlight(P->prev_pdf, vl_dir_pdf(s, P->prev_p, P->r.d)) : 1.0f;
    vec3 absorbed = v->chroma ? v->abs_frac : v3_sub(v3s(1), v->albedo);
    add(out, v3_mul(P->beta, v3_scale(v3_mul(absorbed, vol_emission(v, p, P->r.time)), w)), P->depth);
}

/* ---------------------------------------------------------------- vertices */

/* Light NEE at a volume vertex x on the segment eqs (t_vol along it); with VDS on, the
   lights it covers are left to vds_direct. Its share against equiangular sampling is w_d. */
static vec3 nee_volume(const hz_scene *s, const path *P, const vertex *x, const eq_seg *eqs, float t_vol, int vds,
                       integ_counters *c, int *chosen) {
    int li;
    vec3 dl = direct_light(s, x, &P->st, P->r.time, P->sp, c, &li, vds);
    *chosen = li;
    vec3 ct;
    if (eqs->on && li >= 0 && !v3_is_zero(dl) && eq_target(&s->lights[li], &ct))
        dl = v3_scale(dl, eq_weight_distance(s, eqs, ct, x->p, t_vol, INTEG_PATH(c, P->cls)));
    return dl;
}

/* Light NEE at a surface vertex x. */
static vec3 nee_surface(const hz_scene *s, const path *P, const vertex *x, integ_counters *c, int *chosen) {
    return direct_light(s, x, &P->st, P->r.time, P->sp, c, chosen, 0);
}

/* Phase-function continuation from volume v at p. 0 ends the path (roulette). */
static int continue_phase(path *P, const volume *v, vec3 p, integ_counters *c) {
    if (!roulette(P)) return 0;
    float us[2];
    spl_2d(P->sp, SPL_SCATTER, us);
    P->r.o = p;
    P->r.d = smp_hg(v->anisotropy, P->r.d, us[0], us[1], &P->prev_pdf);
    P->prev_delta = 0;
    P->cls = RAY_INDIRECT;
    ++P->depth;
    ++c->indirect_rays;
    return 1;
}

/* BSDF continuation from surface h (material m); vl_here: the vertex ran volume-light NEE.
   0 ends the path. */
static int continue_bsdf(const hz_scene *s, path *P, const surf_hit *h, const material *m, int vl_here, rng *g,
                         integ_counters *c, integ_result *out) {
    vec3 wo = v3_scale(P->r.d, -1);
    bsdf_sample_out bs;
    float us[2];
    spl_2d(P->sp, SPL_SCATTER, us);
    float u3 = spl_1d(P->sp, SPL_LOBE);
    if (!bsdf_sample(m, h->ns, h->ng, wo, us[0], us[1], u3, &bs)) return 0;
    P->beta = v3_mul(P->beta, bs.weight);
    if (v3_is_zero(P->beta)) return 0;
    if (bs.crossed && !astk_cross(&P->st, m, h->shape, h->front)) return 0;
    if (!roulette(P)) return 0;
    P->prev_delta = (bs.flags & BSDF_SPECULAR) != 0;
    P->prev_pdf = bs.pdf;
    P->prev_vl = vl_here && !P->prev_delta; /* NEE's bsdf_eval has no delta lobe */
    P->prev_p = h->p;
    P->prev_q.on = 0;
    P->prev_vds = 0;
    P->r.o = surf_spawn(h, bs.wi);
    P->r.d = bs.wi;
    P->cls = RAY_INDIRECT;
    ++P->depth;
    ++c->indirect_rays;
    /* with light links the continuation counts no emitter: a specular event's direct
       light comes from here */
    if (P->prev_delta && s->any_links)
        direct_along(s, &P->st, P->r.o, P->r.d, P->r.time, g, c, out, P->beta, P->depth);
    return 1;
}

/* A real collision with volume vi at t_vol along the path's ray (on segment eqs): emission,
   NEE, and the phase continuation. 0 ends the path. */
static int volume_vertex(const hz_scene *s, path *P, int vi, float t_vol, const eq_seg *eqs, int vds, rng *g,
                         integ_counters *c, integ_result *out) {
    const volume *v = &s->volumes[vi];
    vec3 p = ray_at(&P->r, t_vol);
    if (P->depth == 0 && !P->seen0) {
        out->albedo = v->matte ? v3s(0) : v->albedo;
        out->depth = P->travelled + t_vol;
        P->seen0 = 1;
    }
    /* a matte volume holds out: it absorbs, and adds no colour of its own */
    if (v->matte) return 0;
    if (v->emit.type != EMIT_NONE) hit_volume_emission(s, P, v, p, out);
    if (v->chroma) {
        /* spectral tracking: scatter, or go on through the channels' null matter (same ray,
           same class, no new vertex) */
        int ev = spec_collide(v, p, P->r.time, rng_f(g), &P->beta);
        if (ev < 0) return 0;
        if (ev == 0) {
            if (P->depth == 0) P->travelled += t_vol;
            P->r.o = p;
            return 1;
        }
        if (P->depth >= s->render.max_depth) return 0;
    } else {
        if (P->depth >= s->render.max_depth) return 0;
        P->beta = v3_mul(P->beta, v->albedo);
    }
    if (v3_is_zero(P->beta)) return 0;
    vertex x = {p, P->r.d, v, NULL, NULL};
    int li; /* the light NEE chose, for its light group */
    vec3 dl = nee_volume(s, P, &x, eqs, t_vol, vds, c, &li);
    add_lit(out, v3_mul(P->beta, dl), P->depth + 1, light_at(s, li));
    P->prev_q = *eqs;
    P->prev_t = t_vol;
    P->prev_vds = vds;
    P->prev_vl = s->nvlights > 0;
    P->prev_p = p;
    if (P->prev_vl) add(out, v3_mul(P->beta, direct_vlights(s, &x, &P->st, P->r.time, g, c)), P->depth + 1);
    return continue_phase(P, v, p, c);
}

/* A surface that is not an index-matched interface: the albedo AOV, holdouts, NEE and the
   BSDF continuation. 0 ends the path. */
static int surface_vertex(const hz_scene *s, path *P, const surf_hit *h, rng *g, integ_counters *c,
                          integ_result *out) {
    const material *m = &s->materials[h->material];
    if (P->depth == 0 && !P->seen0) {
        out->albedo = m->type == MAT_DIELECTRIC ? v3s(1) : (m->type == MAT_MATTE ? v3s(0) : m->reflectance);
        out->depth = P->travelled + h->t;
    }
    if (m->type == MAT_MATTE || P->depth >= s->render.max_depth) return 0; /* a holdout is black */
    int vl_here = 0;
    if (!bsdf_is_delta(m)) {
        vertex x = {h->p, P->r.d, NULL, h, m};
        int li;
        vec3 dl = nee_surface(s, P, &x, c, &li);
        add_lit(out, v3_mul(P->beta, dl), P->depth + 1, light_at(s, li));
        vl_here = s->nvlights > 0;
        if (vl_here) add(out, v3_mul(P->beta, direct_vlights(s, &x, &P->st, P->r.time, g, c)), P->depth + 1);
    }
    return continue_bsdf(s, P, h, m, vl_here, g, c, out);
}

/* The equiangular segment of the path's ray inside aggregate agg, up to tmax: on = 0 when
   the ray does not cross its bounds within a finite stretch. */
static eq_seg eq_segment(const path *P, const aggregate *agg, float tmax) {
    eq_seg q = {0};
    float a = 0, b = tmax;
    if (box_clip_ray(agg->bounds, P->r.o, v3_inv(P->r.d), &a, &b) && b > a && isfinite(b)) {
        eq_seg qq = {1, P->r.o, P->r.d, a, b, P->r.time, agg, P->cls};
        q = qq;
    }
    return q;
}

/* ---------------------------------------------------------------- the lighting pass */

void integ_radiance(const hz_scene *s, ray3 r, sampler *sp, integ_counters *c, integ_result *out) {
    rng *g = &sp->g; /* the stream: what the dimension table does not name (sampler.h) */
    vec3 zero = v3s(0);
    out->radiance = out->emission = out->direct = out->indirect = out->albedo = zero;
    out->depth = 0;
    for (int k = 0; k < s->render.nlightgroups; ++k) out->group[k] = zero;
    path P = {0};
    P.sp = sp;
    P.r = r;
    P.beta = v3s(1);
    P.cls = RAY_CAMERA;
    P.travelled = enter_scene(s, &P.r);
    astk_init(&P.st);
    int vds = vds_enabled(s); /* virtual density segments (vds.h) replace equiangular sampling */
    int eq = !vds && eq_enabled(s);
    for (int guard = 0; guard < 1 << 16; ++guard) {
        spl_bounce(sp, P.depth);
        surf_hit h;
        int hs = s->surfaces && surf_intersect(s->surfaces, &P.r, 0.0f, INFINITY, 1u << P.cls, &h);
        float t_surf = hs ? h.t : INFINITY, t_light = t_surf, t_vol;
        int light_hit_i = light_hit_ray(s, &P.r, 0.0f, t_surf, P.cls == RAY_CAMERA, &t_light);
        float tmax = light_hit_i >= 0 ? t_light : t_surf;
        const aggregate *agg = astk_top(s, &P.st);
        int live = agg && P.depth < s->render.max_depth; /* single scattering can still follow */
        int lc; /* the light a next-event estimate chose, for its light group */
        if (vds && live) {
            vec3 dv = vds_direct(s, agg, &P.st, &P.r, tmax, P.cls, g, c, &lc);
            add_lit(out, v3_mul(P.beta, dv), P.depth + 1, light_at(s, lc));
        }
        eq_seg eqs = {0}; /* this segment, for equiangular sampling */
        if (eq && live && !box_is_empty(agg->bounds)) {
            eqs = eq_segment(&P, agg, tmax);
            if (eqs.on) {
                vec3 de = eq_direct(s, &eqs, &P.st, P.r.time, g, c, &lc);
                add_lit(out, v3_mul(P.beta, de), P.depth + 1, light_at(s, lc));
            }
        }
        int vi;
        if (agg && trk_free_flight_u(s, agg, &P.r, tmax, P.cls, spl_1d(sp, SPL_FREE_FLIGHT), g, INTEG_PATH(c, P.cls),
                                     &t_vol, &vi)) {
            if (!volume_vertex(s, &P, vi, t_vol, &eqs, vds, g, c, out)) break;
            continue;
        }
        if (light_hit_i >= 0) {
            hit_light(s, &P, light_hit_i, t_light, c, out);
            break;
        }
        if (!hs) {
            hit_escaped(s, &P, c, out);
            break;
        }
        float moved;
        int k = astk_pass(s, &P.st, &P.r, &h, &moved);
        if (k == ASTK_CROSSED) { /* an index-matched interface: no scattering event */
            P.travelled += moved;
            continue;
        }
        if (k == ASTK_FULL || !surface_vertex(s, &P, &h, g, c, out)) break;
    }
}

/* ---------------------------------------------------------------- the alpha pass */

/* Whether a camera-visible member of aggregate a is a matte (holdout) volume. */
static int has_matte(const hz_scene *s, const aggregate *a) {
    for (int k = 0; k < a->nvolumes; ++k) {
        const volume *v = &s->volumes[a->volumes[k]];
        if (v->matte && (v->visibility & VIS_CAMERA)) return 1;
    }
    return 0;
}

float integ_alpha(const hz_scene *s, ray3 r, rng *g, integ_counters *c) { return integ_alpha_at(s, r, g, c, NULL); }

float integ_alpha_at(const hz_scene *s, ray3 r, rng *g, integ_counters *c, float *event) {
    float travelled = enter_scene(s, &r); /* for the event's distance (deep output) */
    agg_stack st0;
    astk_init(&st0);
    astk_walk w;
    astk_begin(&w, &st0, r, INFINITY);
    int ratio = s->render.alpha_estimator == ALPHA_RATIO;
    float T = 1.0f, am = 0.0f; /* ratio form: transmittance so far and the matte correction */
    /* chromatic media: the ray follows one channel, drawn uniformly (spectral.h) */
    int ch = s->any_chroma ? spec_pick_channel(rng_f(g)) : -1;
    surf_hit h;
    int hs;
    const aggregate *agg;
    while (astk_leg(s, &w, VIS_CAMERA, &h, &hs, &agg)) {
        float t_surf = hs ? h.t : INFINITY, t_light = t_surf;
        int lh = light_hit_ray(s, &w.r, 0.0f, t_surf, 1, &t_light) >= 0; /* hidden lights: seen through */
        float tmax = lh ? t_light : t_surf;
        if (agg) {
            if (ratio) {
                float Tp, amp;
                if (ch >= 0) {
                    trk_alpha_ratio_channel(s, agg, &w.r, tmax, ch, g, &c->trk[HZ_RAYS_ALPHA], &Tp, &amp);
                } else if (s->render.transmittance == TRANS_MARCH && !has_matte(s, agg)) {
                    /* no holdout in it: α_m gains nothing, and T is a transmittance */
                    Tp = trk_transmittance_march(s, agg, &w.r, tmax, RAY_CAMERA, -1, NULL, g, &c->trk[HZ_RAYS_ALPHA]);
                    amp = 0;
                } else {
                    trk_alpha_ratio(s, agg, &w.r, tmax, g, &c->trk[HZ_RAYS_ALPHA], &Tp, &amp);
                }
                am += T * amp;
                T *= Tp;
            } else {
                float t;
                int vol;
                if (ch < 0 ? trk_free_flight(s, agg, &w.r, tmax, RAY_CAMERA, g, &c->trk[HZ_RAYS_ALPHA], &t, &vol)
                           : trk_free_flight_channel(s, agg, &w.r, tmax, RAY_CAMERA, ch, g, &c->trk[HZ_RAYS_ALPHA], &t, &vol)) {
                    if (event) *event = travelled + t;
                    return s->volumes[vol].matte ? 0.0f : 1.0f;
                }
            }
        }
        if (event) *event = travelled + tmax; /* where an opaque return below ends the ray */
        if (lh) return ratio ? 1.0f - am : 1.0f; /* an emitter is opaque */
        if (!hs) return ratio ? 1.0f - T - am : 0.0f;
        if (s->materials[h.material].type == MAT_MATTE) return ratio ? 1.0f - am - T : 0.0f; /* held out: its share joins α_m */
        vec3 o = w.r.o;
        if (astk_next(s, &w, &h) != ASTK_CROSSED) return ratio ? 1.0f - am : 1.0f; /* opaque, or the stack is full */
        travelled += v3_len(v3_sub(w.r.o, o));
    }
    return ratio ? 1.0f - am : 1.0f;
}
