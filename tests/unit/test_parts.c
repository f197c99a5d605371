/* test_parts: a frame rendered in parts (hz_render_part, as MPI ranks do) and added back
   together (hz_film_add) is bitwise the frame of one hz_render, for 2, 3 and 5 parts. */
#include <string.h>
#include "testlib.h"

int main(void) {
    const char *json =
        "{\"format\":\"haze-1\",\"render\":{\"width\":23,\"height\":17,\"spp\":4,\"aovs\":[\"depth\",\"direct\"]},"
        "\"camera\":{\"fov\":50,\"transform\":[{\"translate\":[0,0,4]}]},"
        "\"lights\":[{\"type\":\"distant\",\"direction\":[0.3,-1,-0.5],\"irradiance\":[2,2,2]},"
        "{\"type\":\"environment\",\"radiance\":[0.2,0.3,0.4]}],"
        "\"volumes\":[{\"density\":{\"type\":\"noise\",\"bounds\":[[-1.5,-1,-1],[1.5,1,1]]},\"density_scale\":4}]}";
    const char *path = tl_write_scene("parts", json);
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
