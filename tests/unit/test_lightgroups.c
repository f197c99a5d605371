/* test_lightgroups: light groups ("group" on lights, "lightgroup:NAME" AOVs). In every pixel
   of a lit cloud with a diffuse sphere, a key (distant), a fill (a sphere light in view) and a
   sky, each in a group, the emission AOV plus the three groups is the beauty RGB to float
   rounding (1e-5); and each group is that light's own light: the key group's image mean equals
   the scattered light (beauty less emission) of the same scene with the fill and sky at
   radiance 0 (so they still block and are seen alike) within 4 standard errors, and so does
   the fill group's. Without the
   attribution a group would be empty, or hold its neighbours' light. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "film.h"
#include "scene.h"
#include "testlib.h"

static const char *scene_json =
    "{\"format\":\"haze-1\",\"render\":{\"width\":40,\"height\":28,\"spp\":%d,\"seed\":%d,\"threads\":2,"
    "\"aovs\":[\"emission\",\"lightgroup:key\",\"lightgroup:fill\",\"lightgroup:sky\"]},"
    "\"camera\":{\"fov\":40,\"transform\":[{\"look_at\":{\"eye\":[0,0,6],\"target\":[0,0,0]}}]},"
    "\"lights\":[{\"type\":\"distant\",\"direction\":[-0.4,-0.8,-0.4],\"irradiance\":[%g,%g,%g],\"group\":\"key\"},"
    "{\"type\":\"sphere\",\"center\":[2.2,1.2,0.5],\"radius\":0.35,\"radiance\":[%g,%g,%g],\"group\":\"fill\"},"
    "{\"type\":\"environment\",\"radiance\":[%g,%g,%g],\"group\":\"sky\"}],"
    "\"materials\":{\"grey\":{\"type\":\"diffuse\",\"reflectance\":[0.5,0.5,0.5]}},"
    "\"shapes\":[{\"type\":\"sphere\",\"center\":[0.9,-0.6,-1.5],\"radius\":0.9,\"material\":\"grey\"}],"
    "\"volumes\":[{\"density\":{\"type\":\"sphere\",\"value\":1,\"radius\":1.2,\"falloff\":0.6},\"density_scale\":2,"
    "\"albedo\":[0.8,0.8,0.8]}]}";

static hz_scene *render(int spp, int seed, double key, double fill, double sky) {
    char json[4096], name[64];
    snprintf(json, sizeof json, scene_json, spp, seed, 3 * key, 3 * key, 3 * key, 6 * fill, 5 * fill, 4 * fill,
             0.2 * sky, 0.3 * sky, 0.5 * sky);
    snprintf(name, sizeof name, "lightgroups_%d_%g%g%g", seed, key, fill, sky);
    hz_overrides ov;
    hz_overrides_init(&ov);
    hz_stats st;
    return tl_render(tl_write_scene(name, json), &ov, &st);
}

/* The image mean of group layer `group` (channel c) of a against b's scattered light (its
   beauty less its emission, at em), channel c: the mean difference and its standard error
   over the pixels (independent renders), and b's mean. */
static void compare(const film *a, int group, const film *b, int em, int c, double *mean, double *se, double *level) {
    size_t n = (size_t)a->width * a->height;
    double s = 0, s2 = 0, l = 0;
    for (size_t p = 0; p < n; ++p) {
        double scattered = film_value(b, p, c) - film_value(b, p, em + c);
        double d = film_value(a, p, group + c) - scattered;
        s += d;
        s2 += d * d;
        l += scattered;
    }
    *mean = s / (double)n;
    *se = sqrt(fmax(s2 / (double)n - *mean * *mean, 0) / (double)(n - 1));
    *level = l / (double)n;
}

int main(void) {
    int spp = tl_scaled(64);
    hz_scene *s = render(spp, 5, 1, 1, 1);
    CHECK(s != NULL, "render");
    if (!s) return tl_finish("test_lightgroups");
    const film *f = s->film;
    int em = film_channel(f, "emission.R"), key = film_channel(f, "lightgroup_key.R"),
        fill = film_channel(f, "lightgroup_fill.R"), sky = film_channel(f, "lightgroup_sky.R");
    CHECK(em >= 0 && key >= 0 && fill >= 0 && sky >= 0, "channels %d %d %d %d", em, key, fill, sky);
    if (em < 0 || key < 0 || fill < 0 || sky < 0) return tl_finish("test_lightgroups");
    double worst = 0, total[3] = {0};
    for (size_t p = 0; p < (size_t)f->width * f->height; ++p)
        for (int c = 0; c < 3; ++c) {
            double beauty = film_value(f, p, c);
            double parts = film_value(f, p, em + c) + film_value(f, p, key + c) + film_value(f, p, fill + c) +
                           film_value(f, p, sky + c);
            double e = fabs(beauty - parts) / fmax(1.0, fabs(beauty));
            if (e > worst) worst = e;
        }
    for (size_t p = 0; p < (size_t)f->width * f->height; ++p)
        for (int g = 0; g < 3; ++g) total[g] += film_value(f, p, (g == 0 ? key : g == 1 ? fill : sky) + 1);
    CHECK(worst <= 1e-5, "emission + groups differ from the beauty by %.3g", worst);
    CHECK(total[0] > 0 && total[1] > 0 && total[2] > 0, "every group lights something: %g %g %g", total[0], total[1],
          total[2]);
    printf("emission + key + fill + sky = beauty within %.3g\n", worst);

    /* each group against its light alone (the others at radiance 0, another seed) */
    hz_scene *k = render(spp, 6, 1, 0, 0), *l = render(spp, 7, 0, 1, 0);
    CHECK(k && l, "the single-light renders");
    for (int c = 0; k && l && c < 3; ++c) {
        double m, se, level;
        compare(f, key, k->film, em, c, &m, &se, &level);
        CHECK(fabs(m) <= 4 * se && level > 20 * se, "key group channel %d: mean difference %.3g, se %.3g, level %.3g",
              c, m, se, level);
        if (c == 0) printf("key: group - alone %.3g (se %.3g) of %.3g\n", m, se, level);
        compare(f, fill, l->film, em, c, &m, &se, &level);
        CHECK(fabs(m) <= 4 * se && level > 10 * se, "fill group channel %d: mean difference %.3g, se %.3g, level %.3g",
              c, m, se, level);
        if (c == 0) printf("fill: group - alone %.3g (se %.3g) of %.3g\n", m, se, level);
    }
    hz_scene_free(k);
    hz_scene_free(l);
    hz_scene_free(s);
    return tl_finish("test_lightgroups");
}
