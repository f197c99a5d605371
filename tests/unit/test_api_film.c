/* test_api_film: the film in bulk (hz_film_read, hz_film_read_samples). Channel names and order
   are the EXR's; means are bitwise what hz_film_pixel gives and what the EXR holds (read back),
   every AOV included; variances of R, G, B, A are hz_film_pixel's and other channels have none;
   row strides leave the padding untouched; a render stopped before its first sample reads 0
   samples and 0 means. */
#include <stdio.h>
#include <string.h>
#include "api_util.h"
#include "film.h" /* exrio_read, to read the EXR back */

static hz_error err;

static const char SCENE[] =
    "{\"format\": \"haze-1\", \"render\": {\"width\": 13, \"height\": 7, \"spp\": 5, \"seed\": 2, \"threads\": 2,"
    "  \"aovs\": [\"albedo\", \"depth\", \"emission\", \"direct\", \"indirect\", \"density_evals\"]},"
    " \"camera\": {\"transform\": [{\"translate\": [0, 0, 3]}]},"
    " \"lights\": [{\"type\": \"distant\", \"direction\": [0, -1, -1], \"irradiance\": [2, 2, 2]}],"
    " \"volumes\": [{\"density\": {\"type\": \"sphere\", \"value\": 3, \"radius\": 0.9, \"falloff\": 0.4},"
    "              \"emission\": {\"color\": [1, 0.5, 0.25], \"scale\": 0.5}}]}";

static const char *const NAMES[] = {"R", "G", "B", "A", "albedo.R", "albedo.G", "albedo.B", "depth.Z", "emission.R",
                                    "emission.G", "emission.B", "direct.R", "direct.G", "direct.B", "indirect.R",
                                    "indirect.G", "indirect.B", "density_evals.Y"};
#define NCH 18

int main(void) {
    hz_scene *s = NULL;
    CHECK(hz_scene_load_text(NULL, SCENE, HZ_BUILD_DIR, "film.json", NULL, &s, &err) == HZ_OK, "%s", err.message);
    if (!s) return tl_finish("test_api_film");
    CHECK(hz_film_channel_count(s) == NCH, "%d channels", hz_film_channel_count(s));
    for (int c = 0; c < NCH && c < hz_film_channel_count(s); ++c) {
        CHECK(!strcmp(hz_film_channel_name(s, c), NAMES[c]), "channel %d is %s", c, hz_film_channel_name(s, c));
        CHECK(hz_film_channel_index(s, NAMES[c]) == c, "index of %s", NAMES[c]);
    }
    CHECK(hz_film_channel_name(s, NCH) == NULL && hz_film_channel_index(s, "nope") == -1, "out of range");
    au_render(s, NULL);
    int w = hz_film_width(s), h = hz_film_height(s);
    size_t px = (size_t)w * h;
    float *mean = malloc(px * NCH * sizeof *mean), *var = malloc(px * 4 * sizeof *var);
    CHECK(hz_film_read(s, 0, NCH, HZ_FILM_MEAN, mean, 0, &err) == HZ_OK, "%s", err.message);
    CHECK(hz_film_read(s, 0, 4, HZ_FILM_VARIANCE, var, 0, &err) == HZ_OK, "%s", err.message);
    long bad_mean = 0, bad_var = 0;
    double evals = 0, emission = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double m[4], v[4];
            hz_film_pixel(s, x, y, m, v);
            size_t p = (size_t)y * w + x;
            for (int c = 0; c < 4; ++c) {
                bad_mean += mean[p * NCH + c] != (float)m[c];
                bad_var += var[p * 4 + c] != (float)v[c];
            }
            evals += mean[p * NCH + 17];
            emission += mean[p * NCH + 8];
        }
    CHECK(bad_mean == 0 && bad_var == 0, "against hz_film_pixel: %ld means, %ld variances differ", bad_mean, bad_var);
    CHECK(evals > 0 && emission > 0, "AOVs empty: density evaluations %g, emission %g", evals, emission);
    /* the EXR holds the same floats, every channel */
    char path[4096];
    snprintf(path, sizeof path, "%s/test_api_film.exr", HZ_BUILD_DIR);
    CHECK(hz_write_exr(s, path, &err) == HZ_OK, "%s", err.message);
    int ew, eh;
    float *exr = NULL;
    CHECK(exrio_read(path, NAMES, NCH, &ew, &eh, &exr, &err) == HZ_OK, "%s", err.message);
    if (exr) {
        CHECK(ew == w && eh == h, "EXR size");
        CHECK(!memcmp(exr, mean, px * NCH * sizeof *mean), "the EXR and hz_film_read differ");
        free(exr);
    }
    /* one plane with a row stride: the padding stays */
    size_t stride = (size_t)w * sizeof(float) + 12;
    unsigned char *plane = malloc(stride * h);
    memset(plane, 0xab, stride * h);
    CHECK(hz_film_read(s, 7, 1, HZ_FILM_MEAN, (float *)plane, stride, &err) == HZ_OK, "%s", err.message);
    long bad = 0, pad = 0;
    for (int y = 0; y < h; ++y) {
        const float *row = (const float *)(plane + y * stride);
        for (int x = 0; x < w; ++x) bad += memcmp(&row[x], &mean[((size_t)y * w + x) * NCH + 7], 4) != 0;
        for (size_t b = (size_t)w * 4; b < stride; ++b) pad += plane[y * stride + b] != 0xab;
    }
    CHECK(bad == 0 && pad == 0, "strided plane: %ld values wrong, %ld padding bytes written", bad, pad);
    CHECK(hz_film_read(s, 0, 1, HZ_FILM_MEAN, (float *)plane, 2, &err) == HZ_ERR_INVALID && au_one_line(err.message),
          "stride 2: %s", err.message);
    CHECK(hz_film_read(s, 0, 1, HZ_FILM_MEAN, (float *)plane, stride + 2, &err) == HZ_ERR_INVALID, "odd stride");
    CHECK(hz_film_read(s, 4, 1, HZ_FILM_VARIANCE, var, 0, &err) == HZ_ERR_INVALID && strstr(err.message, "albedo.R"),
          "variance of an AOV: %s", err.message);
    CHECK(hz_film_read(s, 17, 2, HZ_FILM_MEAN, mean, 0, &err) == HZ_ERR_INVALID, "channels past the end");
    uint32_t *n = malloc(px * sizeof *n);
    CHECK(hz_film_read_samples(s, n, 0, &err) == HZ_OK, "%s", err.message);
    long wrong = 0;
    for (size_t p = 0; p < px; ++p) wrong += n[p] != 5;
    CHECK(wrong == 0, "%ld pixels without 5 samples", wrong);
    /* stopped before the first sample: nothing */
    hz_request_stop();
    hz_stats st;
    au_render(s, &st);
    hz_clear_stop();
    CHECK(st.stopped && st.spp == 0, "stopped render: stopped %d, spp %d", st.stopped, st.spp);
    hz_film_read_samples(s, n, 0, &err);
    hz_film_read(s, 0, NCH, HZ_FILM_MEAN, mean, 0, &err);
    double any = 0;
    for (size_t p = 0; p < px; ++p) any += n[p];
    for (size_t p = 0; p < px * NCH; ++p) any += mean[p] != 0;
    CHECK(any == 0, "a film without samples reads non-zero");
    free(n);
    free(plane);
    free(mean);
    free(var);
    hz_scene_free(s);
    return tl_finish("test_api_film");
}
