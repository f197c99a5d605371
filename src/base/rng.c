/* rng: seeding of the per-sample PCG32 streams. */
#include "rng.h"

uint64_t rng_hash64(uint64_t x) {
    /* splitmix64 finaliser: a bijection with good avalanche */
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
}

void rng_seed(rng *r, uint64_t seed, uint64_t pixel, uint64_t sample, uint64_t pass) {
    uint64_t a = rng_hash64(seed ^ rng_hash64(pixel ^ rng_hash64(pass * 0x632be59bd9b4e019ULL)));
    uint64_t b = rng_hash64(sample + 0x1234567ULL * (pass + 1));
    r->state = 0;
    r->inc = (b << 1u) | 1u;
    (void)rng_u32(r);
    r->state += a;
    (void)rng_u32(r);
}
