/* test_parts: a frame rendered in parts (hz_render_part, as MPI ranks do) and added back
   together (hz_film_add) is bitwise the frame of one hz_render, for 2, 3 and 5 parts; and
   the partition itself, for every split (pixels, tiles, blocks, samples): each pixel sample
   is rendered by exactly one part, the pixels a part renders are the ones its rule names,
   and each part's sample count is what its progress counts to. */
#include <string.h>
#include "film.h"
#include "render.h"
#include "scene.h"
#include "testlib.h"

/* The partition itself, on a frame of 40×35 pixels (3×3 tiles) that sees only a sky of
   radiance 1, so that a pixel's red sum in a part's film is the number of samples the part
   rendered there: for every split and 2, 3, 5 and 7 parts, each part renders exactly the
   samples its rule names (all spp of its pixels; or its share of every pixel's samples), the
   parts together render every sample of every pixel once, and a part's camera rays are
   render_part_samples, what its progress counts to. */
static void partition(void) {
    const char *path = tl_write_scene("parts_sky",
                                      "{\"format\":\"haze-1\",\"render\":{\"width\":40,\"height\":35,\"spp\":6},"
                                      "\"camera\":{\"fov\":50},"
                                      "\"lights\":[{\"type\":\"environment\",\"radiance\":[1,1,1]}]}");
    const char *names[4] = {"pixels", "tiles", "blocks", "samples"};
    const int counts[4] = {2, 3, 5, 7};
    hz_error err;
    hz_scene *s = NULL;
    CHECK(hz_scene_load(path, NULL, &s, &err) == HZ_OK, "load: %s", err.message);
    if (!s) return;
    const int w = s->render.width, h = s->render.height, spp = s->render.spp;
    const int tiles_x = (w + RENDER_TILE - 1) / RENDER_TILE, ntiles = tiles_x * ((h + RENDER_TILE - 1) / RENDER_TILE);
    static int total[40 * 35];
    for (int split = 0; split < 4; ++split)
        for (int k = 0; k < 4; ++k) {
            int n = counts[k], bad_rule = 0, bad_total = 0;
            memset(total, 0, sizeof total);
            for (int p = 0; p < n; ++p) {
                render_part part = {(render_split)split, p, n};
                hz_stats st;
                CHECK(render_frame_part(s, &part, 2, NULL, NULL, &st, &err) == HZ_OK, "%s %d/%d: %s", names[split], p,
                      n, err.message);
                uint64_t rendered = 0;
                for (int y = 0; y < h; ++y)
                    for (int x = 0; x < w; ++x) {
                        size_t i = (size_t)y * w + x;
                        int tile = (y / RENDER_TILE) * tiles_x + x / RENDER_TILE, want;
                        if (split == RENDER_SPLIT_PIXELS) want = (x + y) % n == p ? spp : 0;
                        else if (split == RENDER_SPLIT_TILES) want = tile % n == p ? spp : 0;
                        else if (split == RENDER_SPLIT_BLOCKS)
                            want = tile >= ntiles * p / n && tile < ntiles * (p + 1) / n ? spp : 0;
                        else want = spp * (p + 1) / n - spp * p / n;
                        double got = s->film->sum[i * s->film->nsums]; /* samples × radiance 1 */
                        bad_rule += got != want;
                        total[i] += (int)got;
                        rendered += (uint64_t)got;
                    }
                uint64_t expect = render_part_samples(s, &part);
                CHECK(st.camera_rays == expect && rendered == expect,
                      "%s %d/%d: %llu camera rays and %llu samples in the film, render_part_samples says %llu",
                      names[split], p, n, (unsigned long long)st.camera_rays, (unsigned long long)rendered,
                      (unsigned long long)expect);
            }
            for (int i = 0; i < w * h; ++i) bad_total += total[i] != spp;
            CHECK(bad_rule == 0, "%s split in %d parts: %d pixels of a part hold other samples than its rule names",
                  names[split], n, bad_rule);
            CHECK(bad_total == 0, "%s split in %d parts: %d pixels whose samples are not rendered exactly once",
                  names[split], n, bad_total);
        }
    hz_scene_free(s);
}

int main(void) {
    const char *json =
        "{\"format\":\"haze-1\",\"render\":{\"width\":23,\"height\":17,\"spp\":4,\"aovs\":[\"depth\",\"direct\"]},"
        "\"camera\":{\"fov\":50,\"transform\":[{\"translate\":[0,0,4]}]},"
        "\"lights\":[{\"type\":\"distant\",\"direction\":[0.3,-1,-0.5],\"irradiance\":[2,2,2]},"
        "{\"type\":\"environment\",\"radiance\":[0.2,0.3,0.4]}],"
        "\"volumes\":[{\"density\":{\"type\":\"noise\",\"bounds\":[[-1.5,-1,-1],[1.5,1,1]]},\"density_scale\":4}]}";
    const char *path = tl_write_scene("parts", json);
    partition();
    hz_scene *whole = tl_render(path, NULL, NULL);
    CHECK(whole != NULL, "the whole frame renders");
    if (!whole) return tl_finish("test_parts");
    const int counts[3] = {2, 3, 5};
    for (int k = 0; k < 3; ++k) {
        int n = counts[k];
        hz_scene *sum = NULL;
        hz_error err;
        hz_overrides ov;
        hz_overrides_init(&ov);
        for (int p = 0; p < n; ++p) {
            hz_scene *part = NULL;
            hz_stats st;
            CHECK(hz_scene_load(path, &ov, &part, &err) == HZ_OK, "load: %s", err.message);
            if (!part) break;
            CHECK(hz_render_part(part, p, n, NULL, NULL, &st, &err) == HZ_OK, "part %d/%d: %s", p, n, err.message);
            if (!sum) {
                sum = part;
                continue;
            }
            CHECK(hz_film_add(sum, part, &err) == HZ_OK, "add: %s", err.message);
            hz_scene_free(part);
        }
        if (!sum) continue;
        int diff = 0;
        for (int y = 0; y < hz_film_height(whole); ++y)
            for (int x = 0; x < hz_film_width(whole); ++x) {
                double ma[4], va[4], mb[4], vb[4];
                hz_film_pixel(whole, x, y, ma, va);
                hz_film_pixel(sum, x, y, mb, vb);
                diff += memcmp(ma, mb, sizeof ma) != 0 || memcmp(va, vb, sizeof va) != 0;
            }
        CHECK(diff == 0, "%d parts: %d pixels differ from the whole frame", n, diff);
        hz_scene_free(sum);
    }
    hz_scene_free(whole);
    return tl_finish("test_parts");
}
