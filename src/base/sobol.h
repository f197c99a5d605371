/* sobol: Owen-scrambled Sobol points for the low-discrepancy sampler. Each pair of sample
   dimensions is the first two Sobol dimensions (a (0,2)-sequence in base 2), shuffled and
   scrambled by hash-based nested uniform (Owen) scrambling with its own seed (Burley,
   "Practical Hash-based Owen Scrambling", JCGT 2020). A pixel's first 2^m samples of any
   pair are then a (0,m,2)-net: every 2^k × 2^(m−k) grid of boxes holds exactly one point, for
   every k, and the pairs are decorrelated from each other by their own shuffles. Pure
   functions of (index, seed): any sample can be drawn alone, in any order, by any thread. */
#ifndef HZ_SOBOL_H
#define HZ_SOBOL_H

#include <stdint.h>

static inline uint32_t sob_reverse_bits(uint32_t x) {
    x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
    x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
    x = ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
    x = ((x >> 8) & 0x00ff00ffu) | ((x & 0x00ff00ffu) << 8);
    return (x >> 16) | (x << 16);
}

/* A Laine-Karras style permutation: output bit j depends only on input bits 0..j, which is
   what makes it, applied to bit-reversed values, a nested uniform scramble (constants from
   the hash search of Vegdahl, as used by pbrt-v4's FastOwenScrambler). */
static inline uint32_t sob_lk_permute(uint32_t x, uint32_t seed) {
    x ^= x * 0x3d20adeau;
    x += seed;
    x *= (seed >> 16) | 1u;
    x ^= x * 0x05526c56u;
    x ^= x * 0x53a22864u;
    return x;
}

/* Nested uniform scramble of the fixed-point fraction x (most significant bit first). */
static inline uint32_t sob_owen(uint32_t x, uint32_t seed) {
    return sob_reverse_bits(sob_lk_permute(sob_reverse_bits(x), seed));
}

/* Sobol dimension 0 (the van der Corput sequence) and dimension 1 of index i, unscrambled,
   as 32-bit fractions. */
static inline uint32_t sob_dim0(uint32_t i) { return sob_reverse_bits(i); }
uint32_t sob_dim1(uint32_t i);

/* Fraction in [0, 1) from 32 bits (24 significant, so it never rounds up to 1). */
static inline float sob_to_float(uint32_t x) { return (float)(x >> 8) * 0x1p-24f; }

/* Sample `index` of the scrambled 1D sequence with this seed. */
static inline float sob_1d(uint32_t index, uint64_t seed) {
    uint32_t i = sob_owen(index, (uint32_t)(seed >> 32)); /* shuffle: keeps every 2^m prefix a net */
    return sob_to_float(sob_owen(sob_dim0(i), (uint32_t)seed));
}

/* Sample `index` of the scrambled 2D sequence with this seed, into u[0], u[1]. */
void sob_2d(uint32_t index, uint64_t seed, float u[2]);

#endif
