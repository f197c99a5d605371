/* vds: product importance sampling of single scattering with virtual density segments
   (render.volume_sampling "vds"; after Wrenninge & Villemin 2020). Along a ray, the walk's
   majorant segments are cut into pieces on which a *virtual density* λ is constant: the
   product of the segment's majorant, its largest albedo, an upper bound of the transmittance
   to it (the minorants' e^(−∫σ_min)) and the unoccluded light reaching it (each light's
   fall-off integrated exactly over the piece; the pieces follow equal-angle bins of the
   brightest point-like light, so they are short near it and long far away), scaled so that
   ∫λ = M = render.vds_candidates. M candidates are drawn from the pdf q = λ/M, one in each
   of M equal strata of its CDF, each with one light sample (a covered light by its
   selection probability, then light_sample_at); one is resampled in proportion to
   p̂ = lum(σs·phase·Li / pdf_light) · e^(−∫σ_min) through a one-slot weighted reservoir, and
   the estimate is f̂(t_j)·W/p̂_j with W = Σ p̂_i/λ(t_i) = (1/M) Σ p̂_i/q(t_i). This is
   resampled importance sampling with independent candidates from disjoint strata
   (candidate k has pdf M·q on stratum k; its MIS weight, 1 on the stratum and 0 elsewhere,
   makes a partition of unity), so E[f̂_J·W/p̂_J] = Σ_k ∫_stratum f = ∫ f wherever p̂ > 0
   where f > 0, which holds since λ > 0 and p̂ > 0 wherever something can scatter light.
   The caller multiplies in the two transmittances (T(0, t_j) along the ray, unbiased by
   residual ratio tracking, and the shadow ray's); since e^(−∫σ_min) bounds T(0, t) and its
   estimate (up to Russian roulette's factor 2), the estimate is at most about W times the
   colour of ĝ. No allocation, no recursion: the first walk keeps its pieces in fixed arrays
   for the second (it walks again when they overflow), and each candidate is streamed
   through the reservoir. */
#ifndef HZ_VDS_H
#define HZ_VDS_H

#include "track.h"

#define VDS_BINS 16          /* equal-angle bins of the reference light's angle along a ray */
#define VDS_SHAPE_LIGHTS 8   /* point-like lights whose fall-off shapes λ (the brightest on the ray) */

/* The point a ray's resampling chose, and what its estimate needs besides transmittance. */
typedef struct vds_pick {
    float t;        /* distance along the ray */
    vec3 p;         /* the point, world */
    int light;      /* the light sampled from it (scene index) */
    vec3 wi;        /* unit direction toward the light sample */
    float dist;     /* distance to it */
    vec3 weight;    /* ĝ·W/p̂: the estimate of ∫ T σs ∫ phase Li T_L dω dt over the ray divided
                       by T(0, t) and the shadow ray's transmittance, which the caller estimates */
} vds_pick;

/* Whether virtual-density-segment sampling estimates light l's single scattering: sphere,
   quad and distant lights that next-event estimation can pick. Environment lights stay with
   the path's next-event estimation and its MIS against phase sampling, which estimates their
   broad, smooth light far better than one light sample per candidate could. */
int vds_covers(const light *l);

/* Whether the scene renders with virtual-density-segment sampling: render.volume_sampling is
   "vds", some light is covered, and no volume has a light list (light links would make
   shadow rays see other media than the estimate's T). */
int vds_enabled(const hz_scene *s);

/* Runs the two walks of ray r over (0, tmax) in aggregate a for ray class cls, draws the
   candidates and resamples one. Returns 0 when no candidate can contribute (no scattering
   medium along the ray, or none was drawn), else 1 with *out filled. Density evaluations
   and segments are counted in c. */
int vds_pick_point(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, rng *g,
                   trk_counters *c, vds_pick *out);

/* The virtual density λ(t) that vds_pick_point would use at distance t of r (0 where it
   draws no candidates), for tests: its integral over (0, tmax) is render.vds_candidates. */
float vds_virtual_density(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, float t);

#endif
