/* sampler: slots to dimensions, dimensions to scrambled Sobol points (sampler.h). */
#include "sampler.h"
#include "sobol.h"

void spl_start(sampler *sp, int mode, uint64_t seed, uint64_t pixel, uint32_t index) {
    rng_seed(&sp->g, seed, pixel, index, 0);
    sp->mode = mode;
    sp->index = index;
    sp->key = rng_hash64(seed ^ rng_hash64(pixel ^ 0x5bd1e9955bd1e995ULL));
    sp->bounce = SPL_CAMERA;
    sp->used = 0;
}

int spl_dimension(const sampler *sp, int slot) {
    if (sp->bounce == SPL_CAMERA) return slot < SPL_CAMERA_SLOTS && !(sp->used & (1u << slot)) ? slot : -1;
    if (sp->bounce >= SPL_TABLE_BOUNCES || slot >= SPL_BOUNCE_SLOTS || (sp->used & (1u << slot))) return -1;
    return SPL_CAMERA_SLOTS + SPL_BOUNCE_SLOTS * sp->bounce + slot;
}

/* Each dimension its own scramble and index shuffle: pairs are decorrelated (sobol.h). */
static uint64_t dim_seed(const sampler *sp, int d) {
    return rng_hash64(sp->key ^ (0x9e3779b97f4a7c15ULL * (uint64_t)(d + 1)));
}

float spl_1d(sampler *sp, int slot) {
    if (sp->mode == SAMPLER_INDEPENDENT) return rng_f(&sp->g);
    int d = spl_dimension(sp, slot);
    sp->used |= 1u << slot;
    return d < 0 ? rng_f(&sp->g) : sob_1d(sp->index, dim_seed(sp, d));
}

void spl_2d(sampler *sp, int slot, float u[2]) {
    if (sp->mode != SAMPLER_INDEPENDENT) {
        int d = spl_dimension(sp, slot);
        sp->used |= 1u << slot;
        if (d >= 0) {
            sob_2d(sp->index, dim_seed(sp, d), u);
            return;
        }
    }
    u[0] = rng_f(&sp->g);
    u[1] = rng_f(&sp->g);
}
