/* bsdf: scattering at surfaces (diffuse, conductor, smooth and rough dielectric; matte never
   scatters); sampling takes its random numbers as arguments, with its pdf beside it. */
#ifndef HZ_BSDF_H
#define HZ_BSDF_H

#include "scene.h"

/* Conventions, shared by every function below:
   - Vectors are world space and unit length. wo points from the surface toward where the
     path came from (wo = -ray.d); wi points toward where light comes from (the direction
     the path continues in).
   - ns and ng are the shading and geometric normals as surf_hit gives them: outward (the
     side the shape's outside faces), not turned toward wo, with dot(ns, ng) >= 0. The side
     of wo is decided by ng: wo is outside when dot(wo, ng) > 0 (surf_hit.front).
   - Reflection and transmission are decided by ng too: a direction counts only when the
     shading frame and the geometric normal agree on the side it leaves on; where they
     disagree (a shading normal bent past the silhouette) a sample is dropped and eval and
     pdf are 0, so eval, pdf and sample stay consistent. When wo itself lies below the
     shading hemisphere but above the surface, ng shades in place of ns.
   - Dielectric: ior is n_inside / n_outside. Seen from outside, the relative index of a
     transmission is eta = ior; from inside (wo on the back), eta = 1/ior. The outside is
     taken to be vacuum whatever surrounds the shape: nested dielectrics are not tracked.
   - Radiance transport (camera paths, pbrt-v4's TransportMode::Radiance): a transmission
     divides f (and so the sample weight) by eta², eta = n(wi's side) / n(wo's side), since
     radiance/n² is what is conserved across the interface. A path that enters and leaves
     a dielectric gets the factor back. bsdf_sample_out.eta reports eta so a caller can
     undo it (Russian roulette on throughput · eta², as pbrt-v4 does, or an energy test).
   - Lobes: diffuse is Lambertian (reflectance/π), both sides. Conductor is GGX with the
     height-correlated Smith G and Schlick's Fresnel with F0 = reflectance, both sides;
     roughness 0 is a mirror with weight F(cos θo). Dielectric is colourless: smooth, the
     exact Fresnel F picks reflection (probability F) or refraction (1 − F); rough, Walter
     et al. 2007 (reflection and transmission through GGX microfacets, the lobe picked with
     probability F(wo·wm) of the sampled visible normal wm). Sampling draws visible normals
     (Heitz 2018), so rough weights are G(wo, wi)/G1(wo), times 1/eta² for transmission
     (times F for conductors).
   - Roughness maps to the GGX (Trowbridge-Reitz) alpha = roughness²; alpha below
     BSDF_ALPHA_SMOOTH is treated as perfectly smooth (delta lobes), as pbrt-v4 does.
   - bsdf_eval returns f·|cos θi|, the cosine taken against the normal that shades (ns, or
     ng in the fallback above): multiply by Li and divide by the light's pdf, nothing
     more. The sample weight is the same quantity over the pdf. */

#define BSDF_ALPHA_SMOOTH 1e-3f

enum {
    BSDF_REFLECTION = 1u << 0,   /* wi on wo's side of the surface */
    BSDF_TRANSMISSION = 1u << 1, /* wi on the other side: the path crossed the surface */
    BSDF_SPECULAR = 1u << 2      /* a delta lobe: pdf is a discrete probability, no MIS */
};

typedef struct bsdf_sample_out {
    vec3 wi;        /* unit, world */
    vec3 weight;    /* f·|cos θi| / pdf (bsdf_eval / bsdf_pdf): the throughput factor (RGB) */
    float pdf;      /* solid-angle density of wi; for a delta lobe the probability of having
                       picked that lobe (do not use for MIS) */
    unsigned flags; /* BSDF_REFLECTION or BSDF_TRANSMISSION, | BSDF_SPECULAR for delta */
    int crossed;    /* 1 when wi leaves on the other side of ng than wo (a transmission):
                       the caller pushes the material's interior aggregate when entering
                       (front) and pops it when leaving (back) */
    float eta;      /* transmission: relative index n_t/n_i (weight carries 1/eta²); 1 for
                       reflection */
} bsdf_sample_out;

/* Samples wi for wo. u1, u2 pick the direction, u3 the lobe (dielectric: reflect when
   u3 < F). Returns 0 and leaves *out undefined when there is no sample: matte, wo exactly
   in the surface's plane, or a sampled direction dropped (below the surface, or
   disagreeing with ng). An ior-1 dielectric passes straight through whatever its roughness:
   wi = -wo, weight 1, BSDF_TRANSMISSION | BSDF_SPECULAR, crossed. */
int bsdf_sample(const material *m, vec3 ns, vec3 ng, vec3 wo, float u1, float u2, float u3,
                bsdf_sample_out *out);

/* f(wo, wi)·|cos θi| (RGB; the cosine included, see above), 0 for delta lobes and matte. */
vec3 bsdf_eval(const material *m, vec3 ns, vec3 ng, vec3 wo, vec3 wi);

/* Solid-angle density with which bsdf_sample produces wi, for MIS against light sampling;
   0 for delta lobes and matte. It integrates to the fraction of samples that are not
   dropped (1 for diffuse). */
float bsdf_pdf(const material *m, vec3 ns, vec3 ng, vec3 wo, vec3 wi);

/* 1 when bsdf_eval is 0 everywhere (only delta lobes, or matte): skip next-event
   estimation; BSDF samples then take MIS weight 1. */
int bsdf_is_delta(const material *m);

/* GGX alpha of a roughness. */
float bsdf_alpha(float roughness);

/* Unpolarized Fresnel reflectance of a dielectric interface, exact; cos_i > 0 on the side
   eta is measured from (eta = n_t/n_i), cos_i < 0 from the other side. 1 under total
   internal reflection. */
float bsdf_fresnel_dielectric(float cos_i, float eta);

#endif
