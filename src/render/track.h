/* track: free-flight sampling and transmittance estimation over majorant segments, all by
   one tracker (track.c) that spends exponential optical depth across the segments and asks
   the estimator at each tentative collision whether to go on. They see only segments
   (accel.h), never the structure that made them. */
#ifndef HZ_TRACK_H
#define HZ_TRACK_H

#include "accel.h"
#include "scene.h"
#include "rng.h"

/* Per-thread counters the trackers add to (one set per kind of ray, integrator.h). */
typedef struct trk_counters {
    uint64_t density_evals, segments, real_collisions, null_collisions;
    uint64_t ratio_steps; /* ratio tracking's collisions: neither real nor null */
    uint64_t descents;    /* octree inner nodes the walks descended */
    uint64_t ff_evals;    /* density evaluations made by free flight (delta tracking) */
} trk_counters;

/* Delta tracking along r over (0, tmax) through aggregate a for ray class cls. Returns 1 at a
   real collision, with its distance and the volume it belongs to (picked in proportion to
   its extinction there); 0 when the ray leaves without one. */
int trk_free_flight(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, rng *g,
                    trk_counters *c, float *t_hit, int *vol_hit);

/* Transmittance estimate along r over (0, tmax): residual ratio tracking with the segment
   minorant as control variate (plain ratio tracking where the minorant is 0). With light >= 0
   the ray is a shadow ray toward that light, and volumes not linked to it are null matter;
   then a minorant is no longer a bound of what is summed, so those segments use plain ratio
   tracking. */
float trk_transmittance(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, int light,
                        rng *g, trk_counters *c);

/* The same with the control variate switchable (0: plain ratio tracking everywhere), for
   the bench that measures the per-segment rule. */
float trk_transmittance_with(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, int light,
                             int use_minorant, rng *g, trk_counters *c);

/* Summed extinction at p of the segment's volumes visible to cls (and linked to light, if
   light >= 0). */
float trk_extinction(const hz_scene *s, const seg *sg, vec3 p, int cls, int light, trk_counters *c);

/* Alpha by ratio tracking with the matte correction (docs/design.md): over (0, tmax), T_k =
   T_(k−1)·(1 − σt/σ̄) and α_m += (σm/σ̄)·T_(k−1); returns T in *T_out and α_m in *matte_out. */
void trk_alpha_ratio(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, rng *g, trk_counters *c,
                     float *T_out, float *matte_out);

/* Chromatic media (spectral.h), whose σt,c = σ̄·ext_c differs by channel under the grey σ̄ of
   free flight and the majorants. Per-channel transmittance as trk_transmittance (same ray
   class and light rules) but by plain ratio tracking in each channel against the shared
   majorant, T_c ·= 1 − σt,c/σ̄maj at each tentative collision (no minorant control variate:
   it bounds σ̄, not each channel), Russian roulette on the largest channel: */
vec3 trk_transmittance_rgb(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, int light,
                           rng *g, trk_counters *c);
/* trk_alpha_ratio for channel ch (0..2) alone: σt,ch in place of σ: */
void trk_alpha_ratio_channel(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int ch, rng *g,
                             trk_counters *c, float *T_out, float *matte_out);
/* trk_free_flight for channel ch alone (a collision with σ̄ is real with probability
   σt,ch/σ̄), for the delta-tracking alpha estimator: 1 at a real collision of that channel,
   with its volume: */
int trk_free_flight_channel(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, int ch,
                            rng *g, trk_counters *c, float *t_hit, int *vol_hit);

/* The tracker's walk without collisions, for estimators that read only the segments (VDS):
   on_segment(user, sg) for every segment of positive majorant along r over (0, tmax), in
   increasing t, until it returns 1; returns 1 when it stopped the walk. c may be NULL. */
int trk_segments(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, trk_counters *c,
                 int (*on_segment)(void *user, const seg *sg), void *user);

/* The unbiased ray-marching estimator's parameters (Kettunen, d'Eon, Pantaleoni and Novák
   2021; docs/rendering.md). */
typedef struct trk_march_params {
    float points_per_depth; /* comb points per unit of residual optical depth (maj − min)·length */
    float ratio_below;      /* the rule: a piece of ray whose residual optical depth is below this
                               is estimated by residual ratio tracking instead */
    float q_first;          /* probability of evaluating the first-order term */
    float q_min;            /* floor of the later orders' probabilities */
} trk_march_params;

/* The renderer's parameters (measured: docs/performance.md). */
trk_march_params trk_march_default(void);

/* Transmittance along r over (0, tmax) by the unbiased ray-marching estimator. The ray's
   segments are pooled in pieces of up to 64; on a piece of residual optical depth R (over the
   segment minorants, the control variate) the optical depth is estimated by jittered
   equidistant combs of ceil(R·points_per_depth) points, uniform in the residual majorant's
   measure; T = e^(−c)·Σ_k Π_(i≤k) (c − X_i)/i, a power series around the pivot comb c with
   independent combs X_i, its order chosen by Russian roulette, unbiased for any pivot. A
   piece with R below ratio_below uses residual ratio tracking; homogeneous segments are
   exact. The estimate may be negative or above 1; its mean is T. Light, cls and the control
   variate as for trk_transmittance. mp NULL: trk_march_default(). */
float trk_transmittance_march(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, int light,
                              const trk_march_params *mp, rng *g, trk_counters *c);

/* Delta tracking whose first exponential optical depth comes from the uniform u (a sampler
   dimension); trk_free_flight is this with u drawn from g. */
int trk_free_flight_u(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, float u, rng *g,
                      trk_counters *c, float *t_hit, int *vol_hit);

#endif
