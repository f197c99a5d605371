/* sampler: the random numbers of one camera sample, by a fixed dimension allocation, from
   independent streams (render.sampler "independent") or Owen-scrambled Sobol points
   ("sobol"). Every value is a pure function of (seed, pixel, sample index, dimension), so
   the image does not depend on threads, on a stop and resume, or on an MPI split.

   Dimension allocation (docs/rendering.md). A slot is one 1D or 2D request; its dimension is
   its slot for the camera (bounce SPL_CAMERA), else 3 + 6·bounce + slot:
       camera  0 pixel position (2D)   1 lens (2D, drawn only with depth of field)   2 time
       bounce  0 light choice          1 light sample (2D)   2 phase or BSDF direction (2D)
               3 BSDF lobe choice      4 first free-flight uniform   5 Russian roulette
   Bounce b is the path vertex that b scattering events precede: its ray's free flight, then
   the vertex's light sample, roulette and scattering direction. Past SPL_TABLE_BOUNCES, and
   for a slot asked twice within one bounce (a ray continued through an index-matched
   surface), the value comes from the sample's hashed PCG32 stream instead, as do every
   draw not in the table (tracker internals, equiangular, volume lights, vds, alpha pass):
   padding by randomised dimensions. In independent mode every slot is the stream's next
   value, in the order asked, so that mode is bitwise the renderer before the table. */
#ifndef HZ_SAMPLER_H
#define HZ_SAMPLER_H

#include <stdint.h>
#include "rng.h"

enum { SAMPLER_INDEPENDENT = 0, SAMPLER_SOBOL = 1 };

enum { SPL_PIXEL = 0, SPL_LENS = 1, SPL_TIME = 2, SPL_CAMERA_SLOTS = 3 };
enum {
    SPL_LIGHT_CHOICE = 0,
    SPL_LIGHT = 1,
    SPL_SCATTER = 2,
    SPL_LOBE = 3,
    SPL_FREE_FLIGHT = 4,
    SPL_RR = 5,
    SPL_BOUNCE_SLOTS = 6
};
#define SPL_CAMERA (-1)
#define SPL_TABLE_BOUNCES 16

typedef struct sampler {
    rng g;          /* the sample's stream: all of independent mode, the padding otherwise */
    int mode;       /* SAMPLER_* */
    uint32_t index; /* sample index within the pixel */
    uint64_t key;   /* hash of (seed, pixel): each pixel its own scrambles */
    int bounce;     /* what the per-bounce slots refer to (SPL_CAMERA before the first ray) */
    uint32_t used;  /* slots of this bounce already drawn (bit per slot) */
} sampler;

/* Sample `index` of pixel `pixel` under seed; its stream is rng_seed(seed, pixel, index, 0). */
void spl_start(sampler *sp, int mode, uint64_t seed, uint64_t pixel, uint32_t index);

/* The per-bounce slots refer to bounce b from now on (b >= 0; a new b clears the used set). */
static inline void spl_bounce(sampler *sp, int b) {
    if (b != sp->bounce) {
        sp->bounce = b;
        sp->used = 0;
    }
}

float spl_1d(sampler *sp, int slot);
void spl_2d(sampler *sp, int slot, float u[2]);

/* The dimension slot would take now, or -1 when it would be padding (exposed for tests). */
int spl_dimension(const sampler *sp, int slot);

#endif
