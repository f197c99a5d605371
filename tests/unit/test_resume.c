/* test_resume: a render stopped early through the library (hz_request_stop from the progress
   callback, a time limit) keeps an even image of fewer samples, and a checkpoint of it
   resumed, with another thread count, finishes bitwise equal to the uninterrupted render;
   the stopped image's mean agrees with an uninterrupted render at the same spp. All of it
   twice: with independent samples and ratio tracking, and with the Sobol sampler and the
   ray-marching transmittance (render.sampler, render.transmittance). */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "film.h"
#include "scene.h"
#include "testlib.h"

#define SCENE_REST \
    "\"camera\":{\"fov\":40,\"transform\":[{\"look_at\":{\"eye\":[0,0,6],\"target\":[0,0,0],\"up\":[0,1,0]}}]}," \
    "\"lights\":[{\"type\":\"sphere\",\"center\":[2,2,2],\"radius\":0.4,\"radiance\":[20,20,20]}," \
    "{\"type\":\"environment\",\"radiance\":[0.2,0.25,0.3]}]," \
    "\"volumes\":[{\"density\":{\"type\":\"noise\",\"bounds\":[[-2,-1.5,-1.5],[2,1.5,1.5]],\"frequency\":1.3," \
    "\"octaves\":3,\"seed\":4,\"coverage\":0.6},\"density_scale\":5,\"albedo\":[0.9,0.85,0.8]}]}"
static const char *scene_sobol =
    "{\"format\":\"haze-1\",\"render\":{\"width\":40,\"height\":28,\"spp\":384,\"max_depth\":6,\"seed\":9,"
    "\"threads\":2,\"aovs\":[\"albedo\",\"direct\"],\"sampler\":\"sobol\",\"transmittance\":\"march\","
    "\"alpha_estimator\":\"ratio\"}," SCENE_REST;
static const char *scene_json =
    "{\"format\":\"haze-1\",\"render\":{\"width\":40,\"height\":28,\"spp\":384,\"max_depth\":6,\"seed\":9,"
    "\"threads\":2,\"aovs\":[\"albedo\",\"direct\"],\"sampler\":\"independent\",\"transmittance\":\"ratio\"},"
    SCENE_REST;

typedef struct {
    double fraction; /* ask to stop once this fraction of the samples is done */
    int calls;
} stop_at;

/* Called about every 0.1 s: stops at the fraction, or at the second call at the latest, so
   that a machine fast enough to finish between two calls still gets a stopped render (the
   render takes about 0.6 s on a 2-core machine). */
static void stop_progress(void *user, uint64_t done, uint64_t total, double seconds) {
    (void)seconds;
    stop_at *s = user;
    if ((double)done >= s->fraction * (double)total || ++s->calls >= 2) hz_request_stop();
}

static int same_film(const hz_scene *a, const hz_scene *b) {
    int w = hz_film_width(a), h = hz_film_height(a);
    if (w != hz_film_width(b) || h != hz_film_height(b)) return 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double ma[4], va[4], mb[4], vb[4];
            hz_film_pixel(a, x, y, ma, va);
            hz_film_pixel(b, x, y, mb, vb);
            if (memcmp(ma, mb, sizeof ma) || memcmp(va, vb, sizeof va)) return 0;
        }
    return 1;
}

static hz_scene *load(const char *path, const hz_overrides *ov) {
    hz_scene *s = NULL;
    hz_error err;
    if (hz_scene_load(path, ov, &s, &err) != HZ_OK) {
        fprintf(stderr, "load %s: %s\n", path, err.message);
        return NULL;
    }
    return s;
}

static void run_case(const char *name, const char *json) {
    const char *path = tl_write_scene(name, json);
    hz_overrides ov;
    hz_overrides_init(&ov);
    hz_stats st;
    hz_error err;

    hz_scene *ref = tl_render(path, &ov, &st);
    CHECK(ref && !st.stopped && st.spp == 384, "uninterrupted render");
    if (!ref) return;

    /* stopped at about 40% from the progress callback */
    hz_clear_stop();
    hz_scene *part = load(path, &ov);
    stop_at at = {0.4, 0};
    CHECK(part && hz_render(part, stop_progress, &at, &st, &err) == HZ_OK, "stopped render: %s", err.message);
    hz_clear_stop();
    CHECK(st.stopped == 1 && st.spp_target == 384 && st.spp < 384, "stopped: %d, %d of %d spp", st.stopped, st.spp,
          st.spp_target);
    int reached = st.spp;

    /* the stopped image, where every pixel reached `reached` samples, is an unbiased image:
       compare it with an uninterrupted render at that many samples within 5 standard errors
       (only meaningful when at least one pass finished) */
    if (reached >= 3) {
        hz_overrides o2 = ov;
        o2.spp = reached;
        hz_stats s2;
        hz_scene *low = tl_render(path, &o2, &s2);
        double chi = 0;
        int n = 0, outliers = 0;
        for (int y = 0; low && y < 28; ++y)
            for (int x = 0; x < 40; ++x) {
                double ma[4], va[4], mb[4], vb[4];
                hz_film_pixel(part, x, y, ma, va);
                hz_film_pixel(low, x, y, mb, vb);
                for (int c = 0; c < 4; ++c) {
                    double v = va[c] + vb[c];
                    if (v <= 0) continue;
                    double z = (ma[c] - mb[c]) / sqrt(v);
                    chi += z * z;
                    outliers += fabs(z) > 5;
                    ++n;
                }
            }
        /* pixels that got more than `reached` samples agree too; chi²/n about 1 or below */
        CHECK(low && n > 0 && outliers <= n / 1000 + 1 && chi / n < 1.5, "stopped image vs %d spp: chi2/n %.3f, %d outliers of %d",
              reached, n ? chi / n : 0, outliers, n);
        hz_scene_free(low);
    }

    char ckpt[4096];
    snprintf(ckpt, sizeof ckpt, "%s.ckpt", path);
    CHECK(hz_checkpoint_write(part, ckpt, NULL, &err) == HZ_OK, "checkpoint: %s", err.message);
    /* compressed: the counts and the sums (4-byte values) and the spreads (2-byte) take less
       than their raw size, the JSON header aside */
    {
        struct stat sb;
        const film *f = part->film;
        double raw = (double)f->width * f->height * ((1 + f->nsums) * 4 + 4 * 2);
        CHECK(stat(ckpt, &sb) == 0 && (double)sb.st_size < 0.8 * raw + 1024, "checkpoint of %lld bytes, raw %.0f",
              (long long)sb.st_size, raw);
        printf("checkpoint: %lld bytes, its payload raw %.0f\n", (long long)sb.st_size, raw);
    }
    hz_scene_free(part);

    /* resume with one thread instead of two */
    hz_checkpoint *ck = NULL;
    const char *scene = NULL;
    hz_overrides ro;
    hz_overrides_init(&ro);
    CHECK(hz_checkpoint_open(ckpt, &ck, &scene, &ro, &err) == HZ_OK, "open checkpoint: %s", err.message);
    if (ck) {
        ro.threads = 1;
        hz_scene *res = load(scene, &ro);
        CHECK(res && hz_checkpoint_resume(res, ck, &err) == HZ_OK, "resume: %s", err.message);
        hz_stats rs;
        CHECK(res && hz_render(res, NULL, NULL, &rs, &err) == HZ_OK && !rs.stopped && rs.spp == 384, "resumed render");
        uint64_t missing = (uint64_t)40 * 28 * 384 - (uint64_t)40 * 28 * (uint64_t)reached;
        CHECK(rs.camera_rays <= missing, "the resumed render traced %llu camera rays, at most %llu are missing",
              (unsigned long long)rs.camera_rays, (unsigned long long)missing);
        CHECK(res && same_film(ref, res), "resumed film differs from the uninterrupted one");
        hz_scene_free(res);
        hz_checkpoint_close(ck);
    }

    /* a time limit stops the same way; resuming it finishes bitwise too */
    hz_scene *tl = load(path, &ov);
    if (tl) {
        hz_set_time_limit(tl, 0.05);
        CHECK(hz_render(tl, NULL, NULL, &st, &err) == HZ_OK, "time-limited render");
        CHECK(st.stopped, "a 0.05 s limit stopped a render of %.2f s", st.render_seconds);
        CHECK(hz_checkpoint_write(tl, ckpt, NULL, &err) == HZ_OK, "checkpoint: %s", err.message);
        hz_scene_free(tl);
        hz_overrides_init(&ro);
        ck = NULL;
        CHECK(hz_checkpoint_open(ckpt, &ck, &scene, &ro, &err) == HZ_OK, "open: %s", err.message);
        hz_scene *res = ck ? load(scene, &ro) : NULL;
        CHECK(res && hz_checkpoint_resume(res, ck, &err) == HZ_OK, "resume: %s", err.message);
        CHECK(res && hz_render(res, NULL, NULL, &st, &err) == HZ_OK && !st.stopped, "resumed");
        CHECK(res && same_film(ref, res), "time-limited then resumed film differs");
        hz_scene_free(res);
        hz_checkpoint_close(ck);
    }
    unlink(ckpt);

    /* a stop requested before the render starts renders nothing and says so */
    hz_request_stop();
    hz_scene *none = load(path, &ov);
    CHECK(none && hz_render(none, NULL, NULL, &st, &err) == HZ_OK && st.stopped && st.spp == 0 &&
              st.camera_rays == 0,
          "stop before the start: %d spp, %llu rays", st.spp, (unsigned long long)st.camera_rays);
    hz_clear_stop();
    hz_scene_free(none);
    hz_scene_free(ref);
}

int main(void) {
    run_case("resume", scene_json);
    run_case("resume_sobol", scene_sobol);
    return tl_finish("test_resume");
}
