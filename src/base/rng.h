/* rng: counter-seeded PCG32 streams, one per (seed, pixel, sample, pass), so images do not
   depend on the thread schedule. */
#ifndef HZ_RNG_H
#define HZ_RNG_H

#include <stdint.h>

typedef struct rng { uint64_t state, inc; } rng;

/* A stream that is a pure function of its four keys. */
void rng_seed(rng *r, uint64_t seed, uint64_t pixel, uint64_t sample, uint64_t pass);

static inline uint32_t rng_u32(rng *r) {
    uint64_t old = r->state;
    r->state = old * 6364136223846793005ULL + r->inc;
    uint32_t xorshifted = (uint32_t)(((old >> 18u) ^ old) >> 27u);
    uint32_t rot = (uint32_t)(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((-rot) & 31));
}

/* Uniform in [0, 1), never 1. */
static inline float rng_f(rng *r) { return (float)(rng_u32(r) >> 8) * 0x1p-24f; }

uint64_t rng_hash64(uint64_t x);

#endif
