/* spectral: chromatic media, whose extinction differs by channel (volume scattering and
   absorption, docs/scene-format-extensions.md). Every volume's scalar extinction σ̄ is the
   channel maximum (vol_prepare_chroma), so free flight, majorants and the octree stay those
   of grey media; per channel c a collision with σ̄ is real with probability σt,c/σ̄ and null
   otherwise. These are the estimators that tell the channels apart: spectral tracking at
   collisions (Kutz et al. 2017: one event for all channels, picked in proportion to the
   throughput-weighted channel sum, each channel weighted by its own probability over it),
   ratio tracking per channel for transmittance, and one channel drawn per alpha ray. Grey
   scenes never call them, so their images are what they were. */
#ifndef HZ_SPECTRAL_H
#define HZ_SPECTRAL_H

#include "volume.h"

/* A collision with σ̄ at world point p of chromatic volume v, for a path of throughput *beta:
   picks with u whether the path scatters here (returns 1) or passes on as through null
   matter (returns 0), probabilities in proportion to Σ_c β_c·σs,c and Σ_c β_c·(σ̄ − σt,c), and
   multiplies *beta per channel by that event's fraction of σ̄ over its probability. Returns
   −1 (beta zeroed) when neither can happen: everything left is absorbed. The absorbed part's
   emission is the caller's (collision estimator, weight σa,c/σ̄ = v->abs_frac). */
int spec_collide(const volume *v, vec3 p, float time, float u, vec3 *beta);

/* The channel-aware tracking estimators (per-channel ratio tracking, the alpha estimators of
   one channel) are kinds of the one tracker: trk_transmittance_rgb, trk_alpha_ratio_channel
   and trk_free_flight_channel (track.h). */

/* The channel an alpha ray follows: uniform over the three, so that alpha estimates
   1 − (T_R + T_G + T_B)/3. */
static inline int spec_pick_channel(float u) { return u < 1.0f / 3 ? 0 : u < 2.0f / 3 ? 1 : 2; }

#endif
