/* test_lowdisc: the Sobol sampler and the ray-marching transmittance (render.sampler "sobol",
   render.transmittance "march") converge to the images of independent samples and residual
   ratio tracking, which the rest of the suite checks against independent answers: per-pixel
   means within 4 standard errors (at most one channel in a thousand beyond: about 0.06 are
   expected by chance, since the Sobol images' sample variance overstates their error) and
   whole-image means within 4 standard errors, on four scenes — lit volume and floor under
   four kinds of light, a moving cloud (motion blur), a glowing emissive sphere, and a cloud
   under a sun; alpha too (delta tracking against the ray-marched ratio pass). And the new images are bitwise
   the same for 1 and 2 threads. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "testlib.h"

#define W 16

static const char *const scenes[4] = {
    /* lit: sphere, quad, environment and distant lights, a volume over a diffuse floor */
    "\"camera\":{\"fov\":45,\"transform\":[{\"look_at\":{\"eye\":[0,1.5,4],\"target\":[0,0.5,0]}}]},"
    "\"lights\":[{\"type\":\"sphere\",\"center\":[1.5,2,0.5],\"radius\":0.6,\"radiance\":[4,3,2]},"
    "{\"type\":\"quad\",\"corner\":[-2,2.5,-1],\"edge_u\":[1.5,0,0],\"edge_v\":[0,0,1.5],\"radiance\":[1,2,3]},"
    "{\"type\":\"environment\",\"radiance\":[0.2,0.2,0.25]},"
    "{\"type\":\"distant\",\"direction\":[0.3,-1,-0.2],\"irradiance\":[0.5,0.5,0.5]}],"
    "\"materials\":{\"floor\":{\"type\":\"diffuse\",\"reflectance\":[0.6,0.6,0.6]}},"
    "\"shapes\":[{\"type\":\"quad\",\"corner\":[-4,0,4],\"edge_u\":[8,0,0],\"edge_v\":[0,0,-8],\"material\":\"floor\"}],"
    "\"volumes\":[{\"density\":{\"type\":\"sphere\",\"value\":3,\"radius\":0.8,\"falloff\":0.6},"
    "\"albedo\":[0.8,0.8,0.8],\"anisotropy\":0.5,\"transform\":[{\"translate\":[0,0.9,0]}]}]}",
    /* moving: a noise cloud that travels and turns over the shutter */
    "\"camera\":{\"fov\":40,\"transform\":[{\"look_at\":{\"eye\":[0,0,6],\"target\":[0,0,0]}}],\"shutter\":[0,1]},"
    "\"lights\":[{\"type\":\"sphere\",\"center\":[2,2,2],\"radius\":0.4,\"radiance\":[20,20,20]},"
    "{\"type\":\"environment\",\"radiance\":[0.2,0.25,0.3]}],"
    "\"volumes\":[{\"density\":{\"type\":\"noise\",\"bounds\":[[-1.2,-1,-1],[1.2,1,1]],\"frequency\":1.3,"
    "\"octaves\":3,\"seed\":4,\"coverage\":0.6},\"density_scale\":6,\"albedo\":[0.9,0.85,0.8],"
    "\"motion\":[{\"time\":0,\"transform\":[{\"translate\":[-0.6,0,0]}]},"
    "{\"time\":1,\"transform\":[{\"rotate\":[40,0,1,0]},{\"translate\":[0.6,0.2,0]}]}]}]}",
    /* emissive: a glowing soft sphere, absorbing and scattering, with a dim environment */
    "\"camera\":{\"fov\":40,\"transform\":[{\"look_at\":{\"eye\":[0,0,4],\"target\":[0,0,0]}}]},"
    "\"lights\":[{\"type\":\"environment\",\"radiance\":[0.1,0.1,0.1]}],"
    "\"volumes\":[{\"density\":{\"type\":\"sphere\",\"value\":4,\"radius\":1,\"falloff\":0.7},"
    "\"albedo\":[0.5,0.5,0.5],\"emission\":{\"color\":[1,0.5,0.2],\"scale\":2}}]}",
    /* sun: a dense noise cloud under a sun and sky, alpha by ratio tracking */
    "\"camera\":{\"fov\":40,\"transform\":[{\"look_at\":{\"eye\":[0,0.3,6],\"target\":[0,0,0]}}]},"
    "\"lights\":[{\"type\":\"distant\",\"direction\":[-0.85,-0.4,-0.35],\"irradiance\":[3,3,3],\"angle\":0.53},"
    "{\"type\":\"environment\",\"radiance\":[1,1,1]}],"
    "\"volumes\":[{\"density\":{\"type\":\"noise\",\"bounds\":[[-1.5,-1,-1],[1.5,1,1]],\"frequency\":1.1,"
    "\"octaves\":4,\"seed\":8,\"coverage\":0.5},\"density_scale\":12,\"albedo\":[0.9,0.9,0.9]}]}"};
static const char *const names[4] = {"lit", "moving", "emissive", "sun"};

static double M[2][W * W][4], V[2][W * W][4];

static hz_scene *render(int k, const char *settings, int threads, int spp) {
    char json[8192];
    snprintf(json, sizeof json,
             "{\"format\":\"haze-1\",\"render\":{\"width\":%d,\"height\":%d,\"spp\":%d,\"seed\":3,\"threads\":%d,"
             "\"max_depth\":8,%s},%s",
             W, W, spp, threads, settings, scenes[k]);
    return tl_render(tl_write_scene("lowdisc", json), NULL, NULL);
}

int main(void) {
    /* the reference's alpha by delta tracking: 0/1 samples, whose sample variance is honest,
       where ratio tracking's heavy tail through a dense core (most samples 0, a few large)
       understates its standard error at 256 spp (their variance taken as p(1 − p)/n at the
       new image's p, since 256 samples of p near 1 are often all 1); the new images' alpha
       is the ray-marched 1 − T (alpha_estimator "ratio" with transmittance "march") */
    const char *settings[2] = {"\"sampler\":\"independent\",\"transmittance\":\"ratio\",\"alpha_estimator\":\"delta\"",
                               "\"sampler\":\"sobol\",\"transmittance\":\"march\",\"alpha_estimator\":\"ratio\""};
    const int spp = tl_scaled(256);
    for (int k = 0; k < 4; ++k) {
        for (int m = 0; m < 2; ++m) {
            hz_scene *s = render(k, settings[m], 2, spp);
            CHECK(s != NULL, "%s renders", names[k]);
            if (!s) return tl_finish("test_lowdisc");
            for (int i = 0; i < W * W; ++i) hz_film_pixel(s, i % W, i / W, M[m][i], V[m][i]);
            hz_scene_free(s);
        }
        int bad = 0, n = 0;
        double d[4] = {0}, v[4] = {0}, worst = 0;
        for (int i = 0; i < W * W; ++i)
            for (int c = 0; c < 4; ++c) {
                double v0 = V[0][i][c];
                if (c == 3) { /* delta alpha is Bernoulli: its variance p(1 − p)/n, p from the new image */
                    double p = fmin(1.0, fmax(0.0, M[1][i][c]));
                    v0 = fmax(v0, p * (1 - p) / spp);
                    V[0][i][c] = v0;
                }
                double diff = M[1][i][c] - M[0][i][c], se = sqrt(V[1][i][c] + v0);
                if (se > 0) {
                    worst = fmax(worst, fabs(diff) / se);
                    ++n;
                }
                if (fabs(diff) > 4 * se + 1e-6) {
                    ++bad;
                    printf("  %s pixel %d channel %d: %.6g vs %.6g (se %.3g, %.3g)\n", names[k], i, c, M[1][i][c],
                           M[0][i][c], sqrt(V[1][i][c]), sqrt(V[0][i][c]));
                }
                d[c] += diff;
                v[c] += V[1][i][c] + V[0][i][c];
            }
        printf("%s: %d of %d channels beyond 4 se (largest %.2f se)\n", names[k], bad, n, worst);
        CHECK(bad <= 1 + n / 1000, "%s: %d pixel channels differ by more than 4 standard errors", names[k], bad);
        for (int c = 0; c < 4; ++c)
            CHECK(fabs(d[c]) <= 4 * sqrt(v[c]) + 1e-6, "%s: channel %d image means differ by %g (se %g)", names[k], c,
                  d[c] / (W * W), sqrt(v[c]) / (W * W));
    }
    /* 1 and 2 threads: bitwise the same image (the moving and the sun scene) */
    for (int k = 1; k < 4; k += 2) {
        hz_scene *a = render(k, settings[1], 1, 16), *b = render(k, settings[1], 2, 16);
        int diff = !a || !b;
        for (int i = 0; !diff && i < W * W; ++i) {
            double ma[4], va[4], mb[4], vb[4];
            hz_film_pixel(a, i % W, i / W, ma, va);
            hz_film_pixel(b, i % W, i / W, mb, vb);
            diff = memcmp(ma, mb, sizeof ma) || memcmp(va, vb, sizeof va);
        }
        CHECK(!diff, "%s: sobol + march differs between 1 and 2 threads", names[k]);
        hz_scene_free(a);
        hz_scene_free(b);
    }
    return tl_finish("test_lowdisc");
}
