/* sobol: Sobol dimension 1 and the scrambled 2D points (sobol.h). */
#include "sobol.h"
#include "rng.h"

/* Generator matrix of Sobol dimension 1 (primitive polynomial x + 1): direction numbers
   m_1 = 1, m_k = 2·m_(k−1) xor m_(k−1), column k = m_(k+1) · 2^(31−k). */
static const uint32_t dim1_columns[32] = {
    0x80000000u, 0xc0000000u, 0xa0000000u, 0xf0000000u, 0x88000000u, 0xcc000000u, 0xaa000000u, 0xff000000u,
    0x80800000u, 0xc0c00000u, 0xa0a00000u, 0xf0f00000u, 0x88880000u, 0xcccc0000u, 0xaaaa0000u, 0xffff0000u,
    0x80008000u, 0xc000c000u, 0xa000a000u, 0xf000f000u, 0x88008800u, 0xcc00cc00u, 0xaa00aa00u, 0xff00ff00u,
    0x80808080u, 0xc0c0c0c0u, 0xa0a0a0a0u, 0xf0f0f0f0u, 0x88888888u, 0xccccccccu, 0xaaaaaaaau, 0xffffffffu};

uint32_t sob_dim1(uint32_t i) {
    uint32_t v = 0;
    for (int k = 0; i; i >>= 1, ++k)
        if (i & 1u) v ^= dim1_columns[k];
    return v;
}

void sob_2d(uint32_t index, uint64_t seed, float u[2]) {
    /* one shuffle of the index for both coordinates (they must stay a pair of the same
       point), then an independent scramble of each */
    uint64_t h = rng_hash64(seed);
    uint32_t i = sob_owen(index, (uint32_t)(seed >> 32) ^ (uint32_t)h);
    u[0] = sob_to_float(sob_owen(sob_dim0(i), (uint32_t)seed));
    u[1] = sob_to_float(sob_owen(sob_dim1(i), (uint32_t)(h >> 32)));
}
