/* test_adaptive: adaptive sampling (render.noise_target). A soft cloud in front of a flat sky:
   the sky, whose every sample is the same, stops at min_spp while the cloud's edge takes
   many more; the pixels that stopped meet the target within its error against a uniform
   reference of many more samples; the spp AOV is each pixel's count; and the image, counts
   included, is bitwise the same for 1 and 2 threads and through a stop and a resume. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "film.h"
#include "scene.h"
#include "testlib.h"

#define W 32
#define H 24

static const char *scene(const char *name, int spp, const char *extra) {
    char json[2048];
    snprintf(json, sizeof json,
             "{\"format\":\"haze-1\",\"render\":{\"width\":%d,\"height\":%d,\"spp\":%d,\"max_depth\":4,\"seed\":3,"
             "\"threads\":2,\"aovs\":[\"spp\"]%s},"
             "\"camera\":{\"fov\":40,\"transform\":[{\"look_at\":{\"eye\":[0,0,5],\"target\":[0,0,0]}}]},"
             "\"lights\":[{\"type\":\"distant\",\"direction\":[-0.4,-0.8,-0.4],\"irradiance\":[3,3,3]},"
             "{\"type\":\"environment\",\"radiance\":[0.2,0.3,0.5]}],"
             "\"volumes\":[{\"density\":{\"type\":\"sphere\",\"value\":1,\"radius\":1.1,\"falloff\":0.6},"
             "\"density_scale\":3,\"albedo\":[0.8,0.8,0.8]}]}",
             W, H, spp, extra);
    return tl_write_scene(name, json);
}

/* Bitwise equality of two films: sums, spreads and counts. */
static int same_film(const hz_scene *a, const hz_scene *b) {
    const film *x = a->film, *y = b->film;
    size_t n = (size_t)W * H;
    return x->nsums == y->nsums && !memcmp(x->sum, y->sum, n * (size_t)x->nsums * sizeof *x->sum) &&
           !memcmp(x->m2, y->m2, n * 4 * sizeof *x->m2) && !memcmp(x->count, y->count, n * sizeof *x->count);
}

static int stop_calls;
static void stop_early(void *user, uint64_t done, uint64_t total, double seconds) {
    (void)user;
    (void)seconds;
    if ((double)done >= 0.3 * (double)total || ++stop_calls >= 2) hz_request_stop();
}

int main(void) {
    const int cap = 1024;
    const double target = 0.04;
    char extra[128];
    snprintf(extra, sizeof extra, ",\"noise_target\":%g,\"min_spp\":16", target);
    char path[4096];
    snprintf(path, sizeof path, "%s", scene("adaptive", cap, extra));
    hz_overrides ov;
    hz_overrides_init(&ov);
    hz_stats st;
    hz_scene *a = tl_render(path, &ov, &st);
    CHECK(a && !st.stopped, "adaptive render");
    if (!a) return tl_finish("test_adaptive");
    const film *f = a->film;
    CHECK(f->complete && f->spp >= 16 && f->spp_channel >= 0, "complete, fewest %d spp", f->spp);

    /* the flat sky (alpha exactly 0: no sample met the cloud) against the cloud's edge
       (alpha strictly between 0.05 and 0.6) */
    double sky = 0, edge = 0;
    int nsky = 0, nedge = 0, capped = 0, sky_min = 0;
    for (int p = 0; p < W * H; ++p) {
        double alpha = film_value(f, (size_t)p, FILM_A);
        uint32_t n = f->count[p];
        if (alpha == 0) { sky += n; ++nsky; sky_min += n == 16; }
        else if (alpha > 0.05 && alpha < 0.6) { edge += n; ++nedge; }
        capped += n == (uint32_t)cap;
        CHECK(film_value(f, (size_t)p, f->spp_channel) == n, "spp AOV at %d", p);
    }
    CHECK(nsky > 20 && nedge > 20, "%d sky and %d edge pixels", nsky, nedge);
    sky /= nsky > 0 ? nsky : 1;
    edge /= nedge > 0 ? nedge : 1;
    /* (a sky pixel whose lighting pass met the cloud while its alpha pass did not has noise) */
    CHECK(sky_min >= 0.9 * nsky, "%d of %d sky pixels stopped at min_spp", sky_min, nsky);
    /* 4x: measured 7.9-8.5x as the random stream varies (the octree, the sampler); without
       adaptivity both are the cap, 1x */
    CHECK(edge > 4 * sky, "the cloud's edge took %.1f samples a pixel, the sky %.1f", edge, sky);
    printf("spp: sky %.1f, edge %.1f, %d of %d pixels at the cap\n", sky, edge, capped, W * H);

    /* the pixels the target stopped (past min_spp, before the cap) meet it: without alpha,
       so that the colour's error decides, their mean squared relative error against a
       uniform reference of 4096 samples (less the reference's own variance) is target²
       within a factor 1.5 either way (stopping at a pass boundary overshoots a little;
       stopping when a pixel's estimated variance happens to be low biases it the other way) */
    hz_overrides ro = ov;
    ro.spp = 4096;
    char ref_path[4096], noalpha[4096];
    snprintf(ref_path, sizeof ref_path, "%s", scene("adaptive_ref", 4096, ",\"alpha\":false"));
    snprintf(extra, sizeof extra, ",\"noise_target\":%g,\"min_spp\":16,\"alpha\":false", target);
    snprintf(noalpha, sizeof noalpha, "%s", scene("adaptive_noalpha", cap, extra));
    hz_scene *r = tl_render(ref_path, &ro, &st), *na = tl_render(noalpha, &ov, &st);
    if (r && na) {
        double mse = 0, z2 = 0;
        int n = 0;
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                size_t p = (size_t)y * W + x;
                if (na->film->count[p] >= (uint32_t)cap || na->film->count[p] <= 16) continue;
                double ma[4], va[4], mr[4], vr[4];
                hz_film_pixel(na, x, y, ma, va);
                hz_film_pixel(r, x, y, mr, vr);
                double m = (mr[0] + mr[1] + mr[2]) / 3;
                if (!(m > 0)) continue;
                for (int c = 0; c < 3; ++c) {
                    double d = ma[c] - mr[c];
                    mse += (d * d - vr[c]) / (target * target * m * m) / 3;
                    z2 += d * d / (va[c] + vr[c] + 1e-30) / 3;
                }
                ++n;
            }
        mse /= n > 0 ? n : 1;
        z2 /= n > 0 ? n : 1;
        printf("converged pixels: %d, mean squared error %.3f target², z² %.3f\n", n, mse, z2);
        CHECK(n > 100 && mse <= 1.5 && mse >= 1 / 1.5, "%d converged pixels: mean squared relative error %.3f target^2",
              n, mse);
    }
    hz_scene_free(r);
    hz_scene_free(na);

    /* 1 thread: bitwise the same, counts included */
    hz_overrides one = ov;
    one.threads = 1;
    hz_scene *b = tl_render(path, &one, &st);
    CHECK(b && same_film(a, b), "1 and 2 threads differ");
    hz_scene_free(b);

    /* stopped at about 30%, checkpointed, resumed with 1 thread: bitwise the same (a smaller
       target, so that the render lasts long enough to be stopped) */
    char slow[4096];
    snprintf(slow, sizeof slow, "%s", scene("adaptive_slow", 4096, ",\"noise_target\":0.005,\"min_spp\":16"));
    hz_scene_free(a);
    a = tl_render(slow, &ov, &st);
    hz_error err;
    hz_scene *c = NULL;
    hz_clear_stop();
    stop_calls = 0;
    CHECK(hz_scene_load(slow, &ov, &c, &err) == HZ_OK && hz_render(c, stop_early, NULL, &st, &err) == HZ_OK,
          "stopped render: %s", err.message);
    hz_clear_stop();
    CHECK(c && st.stopped, "the render stopped");
    char ckpt[4200];
    snprintf(ckpt, sizeof ckpt, "%s.ckpt", slow);
    CHECK(c && hz_checkpoint_write(c, ckpt, NULL, &err) == HZ_OK, "checkpoint: %s", err.message);
    hz_scene_free(c);
    hz_checkpoint *ck = NULL;
    const char *sp = NULL;
    hz_overrides co;
    hz_overrides_init(&co);
    CHECK(hz_checkpoint_open(ckpt, &ck, &sp, &co, &err) == HZ_OK, "open: %s", err.message);
    if (ck) {
        co.threads = 1;
        hz_scene *d = NULL;
        CHECK(hz_scene_load(sp, &co, &d, &err) == HZ_OK && hz_checkpoint_resume(d, ck, &err) == HZ_OK &&
                  hz_render(d, NULL, NULL, &st, &err) == HZ_OK && !st.stopped,
              "resume: %s", err.message);
        CHECK(d && same_film(a, d), "stopped and resumed differs from the uninterrupted render");
        hz_scene_free(d);
        hz_checkpoint_close(ck);
    }
    unlink(ckpt);
    hz_scene_free(a);
    return tl_finish("test_adaptive");
}
