/* test_camera_visible: "camera_visible": false on a light. A sky hidden from the camera: where
   the camera sees only sky (alpha 0) the pixel is RGB 0 exactly; the cloud is lit the same,
   its direct, indirect and sky-group light and its alpha bitwise those of the visible sky's
   render (the same seed: hiding takes no random numbers), the sky lights the cloud (3/4 of its pixels at 32 spp),
   and the beauty is the visible render's less the sky's part of its emission AOV (the sky
   seen through the cloud) to float rounding. A sphere
   light hidden in view: where the visible render shows it (alpha 1, bright), the hidden one
   is RGB 0 and alpha 0 (sky black behind it), and every pixel that never saw the light is
   bitwise the same, so it lights the cloud as before. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "film.h"
#include "scene.h"
#include "testlib.h"

static const char *scene_json =
    "{\"format\":\"haze-1\",\"render\":{\"width\":40,\"height\":28,\"spp\":%d,\"seed\":9,\"threads\":2,"
    "\"aovs\":[\"emission\",\"direct\",\"indirect\",\"lightgroup:sky\"]},"
    "\"camera\":{\"fov\":40,\"transform\":[{\"look_at\":{\"eye\":[0,0,6],\"target\":[0,0,0]}}]},"
    "\"lights\":[{\"type\":\"distant\",\"direction\":[-0.4,-0.8,-0.4],\"irradiance\":[3,3,3]},"
    "{\"type\":\"sphere\",\"center\":[2.2,1.2,0.5],\"radius\":0.35,\"radiance\":[6,5,4],\"camera_visible\":%s},"
    "{\"type\":\"environment\",\"radiance\":[%s],\"group\":\"sky\",\"camera_visible\":%s}],"
    "\"volumes\":[{\"density\":{\"type\":\"sphere\",\"value\":1,\"radius\":1.2,\"falloff\":0.6},\"density_scale\":2,"
    "\"albedo\":[0.8,0.8,0.8]}]}";

static hz_scene *render(const char *name, const char *lamp, const char *sky_radiance, const char *sky) {
    char json[4096];
    snprintf(json, sizeof json, scene_json, tl_scaled(32), lamp, sky_radiance, sky);
    hz_overrides ov;
    hz_overrides_init(&ov);
    hz_stats st;
    return tl_render(tl_write_scene(name, json), &ov, &st);
}

static int same(const film *a, const film *b, size_t p, int c0, int c1) {
    for (int c = c0; c < c1; ++c)
        if (film_value(a, p, c) != film_value(b, p, c)) return 0;
    return 1;
}

int main(void) {
    /* 1. the sky */
    hz_scene *v = render("visible_sky", "true", "0.2,0.3,0.5", "true"), *h = render("hidden_sky", "true", "0.2,0.3,0.5", "false");
    CHECK(v && h, "renders");
    if (!v || !h) return tl_finish("test_camera_visible");
    const film *fv = v->film, *fh = h->film;
    size_t n = (size_t)fv->width * fv->height;
    int em = film_channel(fv, "emission.R"), dir = film_channel(fv, "direct.R"), sky = film_channel(fv, "lightgroup_sky.R");
    int sky_only = 0, sky_black = 0, lit_same = 0, cloud = 0, lit_by_sky = 0;
    double worst = 0;
    for (size_t p = 0; p < n; ++p) {
        /* direct, indirect (dir .. dir + 6) and the sky group's light, and alpha */
        lit_same += same(fv, fh, p, dir, dir + 6) && same(fv, fh, p, sky, sky + 3) && same(fv, fh, p, FILM_A, FILM_A + 1);
        for (int c = 0; c < 3; ++c) {
            /* less the sky's emission (the lamp in view is in both) */
            double want = film_value(fv, p, c) - film_value(fv, p, em + c) + film_value(fh, p, em + c);
            double e = fabs(film_value(fh, p, c) - want) / fmax(1.0, fabs(want));
            if (e > worst) worst = e;
        }
        /* the camera sees only sky: no alpha, nothing scattered */
        int scattered = 0;
        for (int c = dir; c < dir + 6; ++c) scattered |= film_value(fv, p, c) != 0;
        if (film_value(fv, p, FILM_A) == 0 && !scattered && film_value(fv, p, 0) > 0.1) {
            ++sky_only;
            sky_black += film_value(fh, p, 0) == 0 && film_value(fh, p, 1) == 0 && film_value(fh, p, 2) == 0 &&
                         film_value(fh, p, FILM_A) == 0;
        }
        if (film_value(fv, p, FILM_A) > 0.5) {
            ++cloud;
            lit_by_sky += film_value(fh, p, sky + 2) > 0;
        }
    }
    CHECK(sky_only > 50 && sky_black == sky_only, "%d of %d sky-only pixels black with the sky hidden", sky_black, sky_only);
    CHECK(lit_same == (int)n, "%d of %zu pixels lit the same (direct, indirect, sky group, alpha bitwise)", lit_same, n);
    /* (at 32 spp some pixels draw no sky light by chance: it is a fifth of the lights' power) */
    CHECK(cloud > 50 && lit_by_sky >= cloud * 3 / 4, "the hidden sky lights %d of %d cloud pixels", lit_by_sky, cloud);
    CHECK(worst <= 1e-5, "hidden = visible - emission within %.3g", worst);
    printf("sky: %d sky-only pixels black, %d of %d cloud pixels lit by it, hidden = visible - emission within %.3g\n",
           sky_black, lit_by_sky, cloud, worst);
    hz_scene_free(v);
    hz_scene_free(h);

    /* 2. a sphere light in view, before a black sky */
    v = render("visible_lamp", "true", "0,0,0", "true");
    h = render("hidden_lamp", "false", "0,0,0", "true");
    CHECK(v && h, "renders");
    if (!v || !h) return tl_finish("test_camera_visible");
    fv = v->film;
    fh = h->film;
    size_t brightest = 0;
    int unseen = 0, unseen_same = 0;
    for (size_t p = 0; p < n; ++p) {
        if (film_value(fv, p, em) > film_value(fv, brightest, em)) brightest = p;
        if (film_value(fv, p, em) == 0) {
            ++unseen;
            unseen_same += same(fv, fh, p, 0, fv->nsums);
        }
    }
    CHECK(film_value(fv, brightest, em) > 3 && film_value(fv, brightest, FILM_A) == 1, "the lamp in view: %g, alpha %g",
          film_value(fv, brightest, em), film_value(fv, brightest, FILM_A));
    CHECK(film_value(fh, brightest, 0) == 0 && film_value(fh, brightest, 1) == 0 && film_value(fh, brightest, 2) == 0 &&
              film_value(fh, brightest, FILM_A) == 0,
          "the hidden lamp's pixel: %g %g %g, alpha %g", film_value(fh, brightest, 0), film_value(fh, brightest, 1),
          film_value(fh, brightest, 2), film_value(fh, brightest, FILM_A));
    CHECK(unseen > (int)n / 2 && unseen_same == unseen, "%d of %d pixels that never saw the lamp the same", unseen_same,
          unseen);
    printf("lamp: hidden at its brightest pixel (%g visible); %d of %d other pixels bitwise the same\n",
           film_value(fv, brightest, em), unseen_same, unseen);
    hz_scene_free(v);
    hz_scene_free(h);
    return tl_finish("test_camera_visible");
}
