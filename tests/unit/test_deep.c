/* test_deep: the deep image (render.deep). Its samples, composited front to back, give the
   flat pixel (RGBA) to float rounding, in every pixel of a scene of a lit cloud before a sky
   and an opaque sphere behind it; every pixel has at most deep_samples + 1 samples (its bins
   and the background), in depth order, disjoint, Z <= ZBack; the background sample is
   transparent and last; the bins' merge rule (film_deep_insert) keeps the nearest pairs
   apart; and the deep bins, like the film, are bitwise the same for 1 and 2 threads and
   through a stop and a resume. */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "film.h"
#include "scene.h"
#include "testlib.h"

static const char *scene_json =
    "{\"format\":\"haze-1\",\"render\":{\"width\":40,\"height\":28,\"spp\":%d,\"seed\":6,\"threads\":2,\"deep\":true,"
    "\"deep_samples\":6},"
    "\"camera\":{\"fov\":40,\"transform\":[{\"look_at\":{\"eye\":[0,0,6],\"target\":[0,0,0]}}]},"
    "\"lights\":[{\"type\":\"distant\",\"direction\":[-0.4,-0.8,-0.4],\"irradiance\":[3,3,3]},"
    "{\"type\":\"environment\",\"radiance\":[0.2,0.3,0.5]}],"
    "\"materials\":{\"grey\":{\"type\":\"diffuse\",\"reflectance\":[0.5,0.5,0.5]}},"
    "\"shapes\":[{\"type\":\"sphere\",\"center\":[0.8,0,-2],\"radius\":0.9,\"material\":\"grey\"}],"
    "\"volumes\":[{\"density\":{\"type\":\"sphere\",\"value\":1,\"radius\":1.2,\"falloff\":0.6},\"density_scale\":2,"
    "\"albedo\":[0.8,0.8,0.8]}]}";

static int same_deep(const film *a, const film *b) {
    size_t n = (size_t)a->width * a->height;
    return a->deep == b->deep && !memcmp(a->deep_n, b->deep_n, n * sizeof *a->deep_n) &&
           !memcmp(a->deep_bins, b->deep_bins, n * (size_t)a->deep * FILM_DEEP_FIELDS * sizeof *a->deep_bins) &&
           !memcmp(a->deep_bg, b->deep_bg, n * 3 * sizeof *a->deep_bg) &&
           !memcmp(a->sum, b->sum, n * (size_t)a->nsums * sizeof *a->sum);
}

static int calls;
static void stop_soon(void *user, uint64_t done, uint64_t total, double seconds) {
    (void)user;
    (void)seconds;
    if ((double)done >= 0.4 * (double)total || ++calls >= 2) hz_request_stop();
}

static void merge_rule(void) {
    /* events at 1, 2, 10, 11, 5 into 3 bins: [1,2] and [10,11] merge first (gaps 1), then 5
       joins its nearer neighbour's gap... the smallest gap decides each time */
    double bins[4 * FILM_DEEP_FIELDS];
    uint32_t n = 0;
    const double one[4] = {1, 0, 0, 0};
    const double z[5] = {1, 2, 10, 11, 5};
    for (int i = 0; i < 5; ++i) film_deep_insert(bins, &n, 3, z[i], z[i], one);
    /* after 1, 2, 10: three bins; 11 makes four, the gaps 1 (1-2), 8 (2-10), 1 (10-11): the
       nearest pair 1-2 merges; 5 makes [1,2] [5] [10] [11]... gaps 3, 5, 1: 10-11 merges */
    CHECK(n == 3, "%u bins", n);
    CHECK(n == 3 && bins[4] == 1 && bins[5] == 2 && bins[6 + 4] == 5 && bins[6 + 5] == 5 && bins[12 + 4] == 10 &&
              bins[12 + 5] == 11 && bins[0] == 2 && bins[6] == 1 && bins[12] == 2,
          "bins [%g,%g]x%g [%g,%g]x%g [%g,%g]x%g", bins[4], bins[5], bins[0], bins[10], bins[11], bins[6], bins[16],
          bins[17], bins[12]);
    /* an event spanning two bins merges them */
    film_deep_insert(bins, &n, 3, 1.5, 6, one);
    CHECK(n == 2 && bins[4] == 1 && bins[5] == 6 && bins[0] == 4, "span merge: %u bins, [%g,%g]x%g", n, bins[4],
          bins[5], bins[0]);
}

int main(void) {
    merge_rule();
    char json[4096];
    snprintf(json, sizeof json, scene_json, 128);
    char path[4096];
    snprintf(path, sizeof path, "%s", tl_write_scene("deep", json));
    hz_overrides ov;
    hz_overrides_init(&ov);
    hz_stats st;
    hz_scene *s = tl_render(path, &ov, &st);
    CHECK(s && s->film->deep == 6, "deep render");
    if (!s) return tl_finish("test_deep");
    const film *f = s->film;
    /* flattening: over, front to back */
    double worst = 0;
    int bad_order = 0, too_many = 0, bg_last = 1;
    for (size_t p = 0; p < (size_t)f->width * f->height; ++p) {
        float smp[FILM_DEEP_MAX + 1][6];
        int k = film_deep_samples(f, p, smp);
        too_many += k > f->deep + 1;
        double T = 1, c[4] = {0};
        for (int i = 0; i < k; ++i) {
            for (int j = 0; j < 3; ++j) c[j] += T * smp[i][1 + j];
            c[3] += T * smp[i][0];
            T *= 1 - smp[i][0];
            bad_order += smp[i][4] > smp[i][5] || (i > 0 && smp[i][4] <= smp[i - 1][5] && smp[i][4] != FLT_MAX);
            if (smp[i][4] == FLT_MAX) bg_last &= i == k - 1 && smp[i][0] == 0;
        }
        for (int j = 0; j < 4; ++j) {
            double flat = film_value(f, p, j == 3 ? FILM_A : j);
            double e = fabs(c[j] - flat) / fmax(1.0, fabs(flat));
            if (e > worst) worst = e;
        }
    }
    CHECK(worst < 2e-6, "deep samples composite to the flat pixel within %.3g", worst);
    CHECK(too_many == 0 && bad_order == 0 && bg_last, "%d pixels over the cap, %d out of order, background last %d",
          too_many, bad_order, bg_last);
    printf("flatten: largest difference %.3g\n", worst);

    /* 1 thread, bitwise */
    hz_overrides one = ov;
    one.threads = 1;
    hz_scene *b = tl_render(path, &one, &st);
    CHECK(b && same_deep(f, b->film), "1 and 2 threads differ");
    hz_scene_free(b);

    /* stopped and resumed, bitwise */
    snprintf(json, sizeof json, scene_json, 4096);
    char slow[4096];
    snprintf(slow, sizeof slow, "%s", tl_write_scene("deep_slow", json));
    hz_scene *ref = tl_render(slow, &ov, &st);
    hz_error err;
    hz_scene *c = NULL;
    hz_clear_stop();
    calls = 0;
    CHECK(hz_scene_load(slow, &ov, &c, &err) == HZ_OK && hz_render(c, stop_soon, NULL, &st, &err) == HZ_OK && st.stopped,
          "stopped: %s", err.message);
    hz_clear_stop();
    char ckpt[4200];
    snprintf(ckpt, sizeof ckpt, "%s.ckpt", slow);
    CHECK(c && hz_checkpoint_write(c, ckpt, NULL, &err) == HZ_OK, "checkpoint: %s", err.message);
    hz_scene_free(c);
    hz_checkpoint *ck = NULL;
    const char *sp = NULL;
    hz_overrides co;
    hz_overrides_init(&co);
    if (hz_checkpoint_open(ckpt, &ck, &sp, &co, &err) == HZ_OK) {
        co.threads = 1;
        hz_scene *d = NULL;
        CHECK(hz_scene_load(sp, &co, &d, &err) == HZ_OK && hz_checkpoint_resume(d, ck, &err) == HZ_OK &&
                  hz_render(d, NULL, NULL, &st, &err) == HZ_OK && !st.stopped,
              "resume: %s", err.message);
        CHECK(d && ref && same_deep(ref->film, d->film), "stopped and resumed deep differs");
        hz_scene_free(d);
        hz_checkpoint_close(ck);
    } else {
        CHECK(0, "open: %s", err.message);
    }
    unlink(ckpt);
    hz_scene_free(ref);
    hz_scene_free(s);
    return tl_finish("test_deep");
}
