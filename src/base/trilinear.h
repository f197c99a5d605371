/* trilinear: the one trilinear interpolation of eight lattice values, shared by the dense
   grids, the NanoVDB sampler and value noise. */
#ifndef HZ_TRILINEAR_H
#define HZ_TRILINEAR_H

/* Corner n of the unit cell is (n & 1, n >> 1 & 1, n >> 2) along (x, y, z): v[n] is the
   value there, and (a, b, c) in [0, 1]³ the point's place in the cell. Nested lerps along x,
   then y, then z, in this order of operations (every caller's images depend on it bitwise).
   The result lies within the corners' range up to rounding, which callers that must bound it
   clamp themselves. */
static inline float trilinear(const float v[8], float a, float b, float c) {
    float x00 = v[0] + (v[1] - v[0]) * a, x10 = v[2] + (v[3] - v[2]) * a;
    float x01 = v[4] + (v[5] - v[4]) * a, x11 = v[6] + (v[7] - v[6]) * a;
    float y0 = x00 + (x10 - x00) * b, y1 = x01 + (x11 - x01) * b;
    return y0 + (y1 - y0) * c;
}

/* The weight of corner n in the same interpolation written as a weighted sum (for vector
   values: Σ_n trilinear_weight(n, a, b, c)·v[n]; the same function, rounded differently). */
static inline float trilinear_weight(int n, float a, float b, float c) {
    return ((n & 1) ? a : 1 - a) * ((n >> 1 & 1) ? b : 1 - b) * ((n >> 2) ? c : 1 - c);
}

#endif
