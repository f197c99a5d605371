/* test_density: every density type's range(box) bounds density(p) at random points of
   random boxes; dense-grid trilinear values checked by hand; sphere falloff analytic. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "density.h"
#include "rng.h"
#include "testlib.h"

static float uni(rng *g, float a, float b) { return a + (b - a) * rng_f(g); }

static void check_ranges(const char *name, dens_field *f, box3 domain, int nboxes) {
    rng g;
    rng_seed(&g, 42, 0, 0, 0);
    int bad = 0, tight = 0;
    for (int i = 0; i < nboxes; ++i) {
        vec3 a = v3(uni(&g, domain.lo.x, domain.hi.x), uni(&g, domain.lo.y, domain.hi.y),
                    uni(&g, domain.lo.z, domain.hi.z));
        float s = powf(10.0f, uni(&g, -2.5f, 0.3f)) * box_diag(domain);
        box3 b = {a, v3_add(a, v3(s * rng_f(&g), s * rng_f(&g), s * rng_f(&g)))};
        float lo, hi;
        dens_range(f, b, &lo, &hi);
        for (int k = 0; k < 20; ++k) {
            vec3 p = v3(uni(&g, b.lo.x, b.hi.x), uni(&g, b.lo.y, b.hi.y), uni(&g, b.lo.z, b.hi.z));
            float d = dens_eval(f, p);
            if (d > hi || d < lo) {
                if (bad++ < 5)
                    fprintf(stderr, "  %s: density %g outside range [%g, %g]\n", name, d, lo, hi);
            }
        }
        tight += hi - lo < 0.5f * (hi + 1e-3f);
    }
    CHECK(bad == 0, "%s: %d points outside their box's range", name, bad);
    CHECK(tight > 0, "%s: no range was ever tight (range() looks trivial)", name);
}

int main(void) {
    dens_field f;
    box3 dom = {v3(-2, -2, -2), v3(2, 2, 2)};

    memset(&f, 0, sizeof f);
    f.type = DENS_CONSTANT;
    f.value = 2.5f;
    f.bounds = (box3){v3(-1, -0.5f, -1), v3(1, 0.5f, 1.5f)};
    dens_prepare(&f, NULL);
    check_ranges("constant", &f, dom, 20000);

    memset(&f, 0, sizeof f);
    f.type = DENS_SPHERE;
    f.value = 3;
    f.radius = 1.5f;
    f.falloff = 0.5f;
    f.bounds = (box3){v3s(-1.5f), v3s(1.5f)};
    dens_prepare(&f, NULL);
    check_ranges("sphere falloff", &f, dom, 20000);
    CHECK(fabsf(dens_eval(&f, v3(1.25f, 0, 0)) - 1.5f) < 1e-5f, "sphere falloff midpoint is value/2");
    CHECK(dens_eval(&f, v3(0.9f, 0, 0)) == 3.0f, "sphere core is value");
    f.falloff = 0;
    check_ranges("sphere hard", &f, dom, 20000);

    memset(&f, 0, sizeof f);
    f.type = DENS_NOISE;
    f.bounds = (box3){v3(-1.8f, -1, -1.2f), v3(1.8f, 1, 1.2f)};
    f.frequency = 1.3f;
    f.octaves = 5;
    f.seed = 3;
    f.coverage = 0.6f;
    f.sharpness = 4;
    dens_prepare(&f, NULL);
    check_ranges("noise", &f, dom, 20000);
    float c = dens_eval(&f, v3(0, 0, 0));
    CHECK(c > 0, "noise is non-empty at its centre (%g)", c);

    /* dense 3x2x2: trilinear between cell centres, 0 beyond the grid */
    memset(&f, 0, sizeof f);
    f.type = DENS_DENSE;
    f.res[0] = 3; f.res[1] = 2; f.res[2] = 2;
    f.bounds = (box3){v3(0, 0, 0), v3(3, 2, 2)};
    f.values = malloc(12 * sizeof(float));
    for (int i = 0; i < 12; ++i) f.values[i] = (float)(i + 1);
    CHECK(dens_prepare(&f, NULL) == HZ_OK, "pyramid builds");
    /* cell (i,j,k) centred at (i+.5, j+.5, k+.5), value 1 + i + 3j + 6k */
    CHECK(fabsf(dens_eval(&f, v3(0.5f, 0.5f, 0.5f)) - 1) < 1e-5f, "cell centre value");
    CHECK(fabsf(dens_eval(&f, v3(1.0f, 0.5f, 0.5f)) - 1.5f) < 1e-5f, "halfway in x");
    CHECK(fabsf(dens_eval(&f, v3(1.5f, 1.0f, 1.0f)) - (2 + 5 + 8 + 11) / 4.0f) < 1e-5f, "centre of 4 cells");
    /* half a cell from the edge the neighbour is outside the grid and reads 0 */
    CHECK(fabsf(dens_eval(&f, v3(0.25f, 0.5f, 0.5f)) - 0.75f) < 1e-5f, "edge blends with 0");
    CHECK(dens_eval(&f, v3(3.1f, 0.5f, 0.5f)) == 0.0f, "outside the bounds is 0");
    check_ranges("dense", &f, (box3){v3(-0.5f, -0.5f, -0.5f), v3(3.5f, 2.5f, 2.5f)}, 20000);
    dens_free(&f);

    /* a larger random dense grid exercises several pyramid levels */
    memset(&f, 0, sizeof f);
    f.type = DENS_DENSE;
    f.res[0] = 37; f.res[1] = 20; f.res[2] = 9;
    f.bounds = (box3){v3(-1, -1, -1), v3(1, 1, 0.5f)};
    f.values = malloc(37 * 20 * 9 * sizeof(float));
    rng g;
    rng_seed(&g, 7, 0, 0, 0);
    for (int i = 0; i < 37 * 20 * 9; ++i) f.values[i] = rng_f(&g) < 0.3f ? 0 : 5 * rng_f(&g);
    dens_prepare(&f, NULL);
    check_ranges("dense random", &f, dom, 20000);
    dens_free(&f);
    return tl_finish("test_density");
}
