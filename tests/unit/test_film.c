/* test_film: the float film. Its pass schedule (boundaries of at most 3 significant bits,
   whatever the target); its precision at 65536 samples a pixel, against a double reference
   for a heavy-tailed stream folded pass by pass, and end to end against an analytic mean
   with no noise at all (a sky of radiance 0.1, whose per-sample float sum would be off by
   about 1e-3), and of the variance the bfloat16 spreads give; its size: at most 40 bytes a
   pixel for RGBA with variance and count (28), and an 8K frame with four AOVs (albedo,
   depth, emission, spp) under 2 GB, as the memory counter measures it: the film loading
   under a 2·10^9 byte limit, and the peak of a whole frame (load, render, EXR and PNG)
   extrapolated to 8K from three small ones. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "film.h"
#include "render.h"
#include "rng.h"
#include "scene.h"
#include "testlib.h"

static int significant_bits(int b) {
    while (b && !(b & 1)) b >>= 1;
    int n = 0;
    for (; b; b >>= 1) ++n;
    return n;
}

static int passes_to(int n) {
    int k = 0;
    for (int b = 0; b < n; b = render_pass_end(b)) ++k;
    return k;
}

static void schedule(void) {
    int bad = 0, prev = 0;
    for (int b = 0; b < 1 << 20; b = render_pass_end(b)) {
        int e = render_pass_end(b);
        bad += e <= b || significant_bits(e) > 3 || (b >= 8 && e - b < (b - prev));
        prev = b;
    }
    CHECK(bad == 0, "%d pass ends are not increasing boundaries of at most 3 significant bits", bad);
    CHECK(passes_to(64) == 20 && passes_to(1024) == 36 && passes_to(65536) == 60,
          "passes to 64, 1024, 65536: %d, %d, %d", passes_to(64), passes_to(1024), passes_to(65536));
    /* a start between boundaries ends at the next one (a resumed pixel, a split of samples) */
    CHECK(render_pass_end(9) == 10 && render_pass_end(33) == 40 && render_pass_end(100) == 112,
          "rounding up: %d %d %d", render_pass_end(9), render_pass_end(33), render_pass_end(100));
    CHECK(render_pass_end(INT32_MAX - 1) == INT32_MAX, "capped at INT_MAX");
}

/* 65536 samples of an exponential with rare fireflies, folded pass by pass (the sums of a
   pass in double, as render.c does), against a double reference and against a float sum
   taken one sample at a time. */
static void fold_precision(void) {
    film *f = NULL;
    hz_error err;
    CHECK(film_create(&f, 1, 1, 0, &err) == HZ_OK, "%s", err.message);
    if (!f) return;
    const int n = 65536;
    rng g;
    rng_seed(&g, 7, 0, 0, 0);
    double ref = 0, ref_sq = 0, m2_bound = 0;
    float naive = 0;
    int folds = 0;
    for (int b = 0; b < n; b = render_pass_end(b)) {
        int e = render_pass_end(b) < n ? render_pass_end(b) : n;
        double sum[4] = {0}, sq[4] = {0};
        for (int i = b; i < e; ++i) {
            double u = (rng_u32(&g) + 0.5) * 0x1p-32;
            double x = -log(u) * 0.37;
            if (rng_u32(&g) % 1000 == 0) x *= 200; /* a firefly */
            float xf = (float)x;
            sum[0] += xf;
            sq[0] += (double)xf * xf;
            ref += xf;
            ref_sq += (double)xf * xf;
            naive += xf;
        }
        film_fold(f, 0, sum, sq, (uint32_t)(e - b));
        ++folds;
        m2_bound += 0x1p-9 * (ref_sq - ref * ref / e);
    }
    double mean = film_value(f, 0, 0), want = ref / n;
    /* each fold rounds a non-negative partial sum no larger than the total: relative error at
       most folds·2^-24 */
    double bound = folds * 0x1p-24;
    double rel = fabs(mean - want) / want, rel_naive = fabs((double)naive / n - want) / want;
    CHECK(f->count[0] == (uint32_t)n && folds == 60, "%u samples in %d folds", f->count[0], folds);
    CHECK(rel <= bound, "folded mean %.9g, double %.9g: relative error %.3g > %.3g", mean, want, rel, bound);
    /* the variance of the mean: each fold rounds the spread M2 to bfloat16, at most 2^-9 of
       the M2 of the samples so far (the exact running M2_k), so the error is at most
       Σ_k 2^-9·M2_k over the final M2 (1% slack for the float means the merge reads) */
    double var = film_var_of_mean(f, 0, 0), want_var = (ref_sq - ref * ref / n) / ((double)(n - 1) * n);
    double var_rel = fabs(var - want_var) / want_var, var_bound = 1.01 * m2_bound / (ref_sq - ref * ref / n);
    CHECK(var_rel <= var_bound && var_bound < 0.02, "variance of the mean %.6g, double %.6g: relative error %.3g > %.3g",
          var, want_var, var_rel, var_bound);
    /* the standard error of the mean at 65536 samples is far above that rounding */
    double se = sqrt((ref_sq / n - want * want) / (n - 1)) / want;
    CHECK(rel < se / 1000, "rounding %.3g against a relative standard error of %.3g", rel, se);
    printf("fold: relative error %.3g (bound %.3g), per-sample float sum %.3g, standard error %.3g; variance of the "
           "mean: relative error %.3g (bound %.3g)\n",
           rel, bound, rel_naive, se, var_rel, var_bound);
    film_free(f);
}

/* A sky of radiance 0.1 seen at 65536 samples a pixel: every sample is 0.1f, so the mean has
   no noise and any rounding shows. */
static void sky_precision(void) {
    int spp = 65536;
    char json[512];
    snprintf(json, sizeof json,
             "{\"format\":\"haze-1\",\"render\":{\"width\":4,\"height\":4,\"spp\":%d,\"alpha\":false,\"threads\":2},"
             "\"camera\":{\"fov\":30},\"lights\":[{\"type\":\"environment\",\"radiance\":[0.1,0.3,0.7]}]}",
             spp);
    const char *path = tl_write_scene("film_sky", json);
    hz_stats st;
    hz_scene *s = tl_render(path, NULL, &st);
    CHECK(s && st.spp == spp, "render at %d spp", spp);
    if (!s) return;
    const float L[3] = {0.1f, 0.3f, 0.7f};
    double worst = 0, worst_var = 0;
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 4; ++x) {
            double m[4], v[4];
            hz_film_pixel(s, x, y, m, v);
            for (int c = 0; c < 3; ++c) {
                double rel = fabs(m[c] - L[c]) / L[c];
                if (rel > worst) worst = rel;
                if (sqrt(v[c]) / L[c] > worst_var) worst_var = sqrt(v[c]) / L[c];
            }
        }
    double bound = passes_to(spp) * 0x1p-24;
    CHECK(worst <= bound, "sky at %d spp: relative error %.3g > %.3g", spp, worst, bound);
    CHECK(worst_var <= 1e-5, "sky at %d spp: relative standard error %.3g of a constant", spp, worst_var);
    printf("sky at %d spp: relative error %.3g (bound %.3g), standard error %.3g\n", spp, worst, bound, worst_var);
    hz_scene_free(s);
}

/* Bytes the memory counter sees for a scene's film: loads it and returns (in use after −
   before) / pixels, or -1 when the load fails. */
static double bytes_per_pixel(int w, int h, const char *aovs, size_t limit, char *msg, size_t msg_size) {
    char json[1024];
    snprintf(json, sizeof json,
             "{\"format\":\"haze-1\",\"render\":{\"width\":%d,\"height\":%d,\"aovs\":[%s]},\"camera\":{\"fov\":30},"
             "\"volumes\":[{\"density\":{\"type\":\"constant\",\"bounds\":[[-1,-1,-1],[1,1,1]]},\"density_scale\":1}]}",
             w, h, aovs);
    const char *path = tl_write_scene("film_size", json);
    size_t before = hz_memory_in_use();
    hz_set_memory_limit(limit);
    hz_scene *s = NULL;
    hz_error err;
    hz_status st = hz_scene_load(path, NULL, &s, &err);
    double per = st == HZ_OK ? (double)(hz_memory_in_use() - before) / ((double)w * h) : -1;
    snprintf(msg, msg_size, "%s", st == HZ_OK ? "" : err.message);
    hz_scene_free(s);
    hz_set_memory_limit(0);
    return per;
}

/* The most bytes a context's memory counter saw over a whole frame: the scene loaded with
   the four AOVs on a fresh context, rendered at 1 sample a pixel, its EXR and PNG written. */
static double frame_peak(int w, int h) {
    char json[1024];
    snprintf(json, sizeof json,
             "{\"format\":\"haze-1\",\"render\":{\"width\":%d,\"height\":%d,\"spp\":1,\"threads\":2,"
             "\"aovs\":[\"albedo\",\"depth\",\"emission\",\"spp\"]},\"camera\":{\"fov\":30},"
             "\"lights\":[{\"type\":\"environment\",\"radiance\":[0.2,0.3,0.5]}],"
             "\"volumes\":[{\"density\":{\"type\":\"constant\",\"bounds\":[[-1,-1,-1],[1,1,1]]},\"density_scale\":1}]}",
             w, h);
    hz_context *c = NULL;
    hz_scene *sc = NULL;
    hz_error err;
    hz_stats st;
    memset(&st, 0, sizeof st);
    st.size = sizeof st;
    char exr[4096], png[4096];
    snprintf(exr, sizeof exr, "%s/test_film_peak.exr", HZ_BUILD_DIR);
    snprintf(png, sizeof png, "%s/test_film_peak.png", HZ_BUILD_DIR);
    int ok = hz_context_new(NULL, &c, &err) == HZ_OK &&
             hz_scene_load_text(c, json, NULL, "film_peak.json", NULL, &sc, &err) == HZ_OK &&
             hz_scene_render(sc, NULL, &st, &err) == HZ_OK && hz_write_exr(sc, exr, &err) == HZ_OK &&
             hz_write_png(sc, png, &err) == HZ_OK;
    CHECK(ok, "frame %dx%d: %s", w, h, err.message);
    double peak = ok ? (double)hz_context_memory_peak(c) : -1;
    hz_scene_free(sc);
    hz_context_release(c);
    remove(exr);
    remove(png);
    return peak;
}

static void sizes(void) {
    char msg[1024];
    /* the beauty with its variance: 28 bytes (R, G, B, A float sums, their bfloat16 spreads, a
       count; the bound is 40), the scene itself and the film's locks a fraction of a
       byte a pixel at this size */
    double beauty = bytes_per_pixel(2000, 1000, "", 0, msg, sizeof msg);
    CHECK(beauty >= 28 && beauty <= 29, "beauty: %.2f bytes a pixel (%s)", beauty, msg);
    /* 8K with four AOVs: 7 summed channels (albedo 3, depth 1, emission 3) at 4 bytes, spp
       from the counts: 56 bytes a pixel, 1.86 GB; it loads under a limit of 2 GB (10^9) */
    size_t limit = 2000000000;
    double eight = bytes_per_pixel(7680, 4320, "\"albedo\",\"depth\",\"emission\",\"spp\"", limit, msg, sizeof msg);
    CHECK(eight > 0 && eight <= 56.5, "8K with four AOVs under %zu bytes: %.2f bytes a pixel (%s)", limit, eight, msg);
    printf("film: %.2f bytes a pixel for the beauty; 8K with albedo, depth, emission and spp: %.2f bytes a pixel, "
           "%.3f GB\n", beauty, eight, eight * 7680 * 4320 / 1e9);
    /* and a film over the limit says what it needs */
    double over = bytes_per_pixel(7680, 4320, "\"albedo\",\"depth\",\"emission\",\"direct\"", limit, msg, sizeof msg);
    char want[128];
    snprintf(want, sizeof want, "film: 7680x4320 pixels with 14 channels need %.1f MiB (68 bytes a pixel",
             7680.0 * 4320 * 68 / (1 << 20));
    CHECK(over < 0 && strstr(msg, want), "over the limit: %s (expected %s)", msg, want);

    /* The whole frame, the writers included, without rendering 8K: the counter's peak over
       load, render and the EXR and PNG writes is peak(w, h) = a·w·h + r·w + k (the film and
       per-tile state per pixel; the writers' rows, which go by bands of rows, per column;
       the scene and the libraries' state fixed). Three small frames give a, r and k:
       a·w·h = peak(w, 2h) − peak(w, h), r·w = peak(2w, h) − peak(w, h) − a·w·h; then
       peak(7680, 4320) = a·7680·4320 + r·7680 + k must be under 2 GB. A height term (a
       table per row of chunks) would show in a and be extrapolated as a pixel's: more, not
       less. */
    int w = 512, h = 128;
    double p0 = frame_peak(w, h), ph = frame_peak(w, 2 * h), pw = frame_peak(2 * w, h);
    if (p0 > 0 && ph > 0 && pw > 0) {
        double a = (ph - p0) / ((double)w * h), r = (pw - p0 - a * w * h) / w, k = p0 - a * w * h - r * w;
        double at8k = a * 7680 * 4320 + r * 7680 + k;
        CHECK(a >= 56 && a <= 56.5, "per pixel %.2f bytes: not the film's 56", a);
        CHECK(at8k < 2e9, "8K frame with four AOVs: peak %.4g bytes (%.2f a pixel, %.0f a column, %.0f fixed)", at8k, a, r, k);
        printf("frame peak: %.2f bytes a pixel, %.0f a column, %.0f fixed: 8K with four AOVs %.4g bytes (%.3f GB)\n", a,
               r, k, at8k, at8k / 1e9);
    }
}

int main(void) {
    schedule();
    fold_precision();
    sky_precision();
    sizes();
    return tl_finish("test_film");
}
