/* test_alloc_fail: the failing-allocator sweep. For every allocation k that loading a scene
   (parsing, grids, meshes, environment map, octree and grid builds), rendering it, writing
   its EXR or a checkpoint asks of src/base/mem.c, make exactly that one fail: the call must
   return HZ_ERR_NOMEM with a one-line message (or cope and succeed), never crash, and give
   back every byte it took (mem_balance, the raw count, returns to where it was; under AddressSanitizer the
   leak checker also sees memory of the libraries). */
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "mem.h"
#include "testlib.h"

#ifndef HZ_SOURCE_DIR
#define HZ_SOURCE_DIR "."
#endif
#ifndef HZ_BUILD_DIR
#define HZ_BUILD_DIR "."
#endif

typedef struct sweep_result {
    long steps, failed_cleanly, coped;
} sweep_result;

static int one_line(const char *m) { return m[0] && !strchr(m, '\n'); }

/* Loads path with allocation k failing (k = 0: none); returns the status. */
static hz_status load_failing(const char *path, long k, hz_scene **out, hz_error *err, int *fired) {
    hz_overrides ov;
    hz_overrides_init(&ov);
    memset(err, 0, sizeof *err);
    mem_fail_after(k);
    hz_status st = hz_scene_load(path, &ov, out, err);
    *fired = k > 0 && mem_fail_pending() == 0;
    mem_fail_after(0);
    return st;
}

static void sweep_load(const char *name, const char *path) {
    long long before = mem_balance();
    hz_scene *s = NULL;
    hz_error err;
    int fired = 0;
    long r0 = mem_requests();
    hz_status st = load_failing(path, 0, &s, &err, &fired);
    long n = mem_requests() - r0;
    CHECK(st == HZ_OK, "%s: the scene does not load: %s", name, err.message);
    if (st != HZ_OK) return;
    hz_scene_free(s);
    CHECK(mem_balance() == before, "%s: loading and freeing keeps %lld bytes", name, mem_balance() - before);
    sweep_result r = {0, 0, 0};
    /* a few more than the count: the octree's threads may ask in another order */
    for (long k = 1; k <= n + 8; ++k) {
        s = NULL;
        st = load_failing(path, k, &s, &err, &fired);
        ++r.steps;
        if (st == HZ_OK) {
            r.coped += fired;
            hz_scene_free(s);
        } else {
            ++r.failed_cleanly;
            CHECK(fired && st == HZ_ERR_NOMEM && one_line(err.message),
                  "%s: allocation %ld of %ld: status %s (%s)", name, k, n, hz_status_name(st), err.message);
            CHECK(s == NULL, "%s: allocation %ld: a failed load handed out a scene", name, k);
        }
        CHECK(mem_balance() == before, "%s: allocation %ld of %ld failing leaks %lld bytes", name, k, n,
              mem_balance() - before);
    }
    printf("%s: load sweep over %ld allocations: %ld failed cleanly, %ld coped\n", name, n, r.failed_cleanly,
           r.coped);
    CHECK(r.failed_cleanly > n / 2, "%s: only %ld of %ld failures reported", name, r.failed_cleanly, n);
}

/* Render, EXR and checkpoint with allocation k failing. */
static void sweep_render(const char *name, const char *path) {
    hz_scene *s = NULL;
    hz_error err;
    int fired = 0;
    if (load_failing(path, 0, &s, &err, &fired) != HZ_OK) return;
    char exr[1024], ckpt[1040];
    snprintf(exr, sizeof exr, "%s/alloc_fail_%s.exr", HZ_BUILD_DIR, name);
    snprintf(ckpt, sizeof ckpt, "%s.ckpt", exr);
    long long before = mem_balance();
    long failures = 0;
    for (long k = 1; k <= 64; ++k) {
        hz_stats st;
        memset(&err, 0, sizeof err);
        mem_fail_after(k);
        hz_status a = hz_render(s, NULL, NULL, &st, &err);
        hz_status b = a == HZ_OK ? hz_write_exr(s, exr, &err) : a;
        hz_status c = b == HZ_OK ? hz_checkpoint_write(s, ckpt, NULL, &err) : b;
        fired = mem_fail_pending() == 0;
        mem_fail_after(0);
        if (c != HZ_OK) {
            ++failures;
            CHECK(fired && c == HZ_ERR_NOMEM && one_line(err.message), "%s: render step, allocation %ld: %s (%s)",
                  name, k, hz_status_name(c), err.message);
            if (b != HZ_OK) CHECK(access(exr, F_OK) != 0 || a == HZ_OK, "%s: a failed write left %s", name, exr);
        }
        CHECK(mem_balance() == before, "%s: render step, allocation %ld failing leaks %lld bytes", name, k,
              mem_balance() - before);
        unlink(exr);
        unlink(ckpt);
        if (!fired) break; /* every allocation of the step has been failed once */
    }
    printf("%s: render/EXR/checkpoint sweep: %ld failures reported\n", name, failures);
    CHECK(failures > 0, "%s: no allocation of the render step was made to fail", name);
    hz_scene_free(s);
}

static void write_file(const char *path, const void *data, size_t n) {
    FILE *f = fopen(path, "wb");
    if (f) {
        fwrite(data, 1, n, f);
        fclose(f);
    }
}

int main(void) {
    /* an environment map: any EXR haze writes will do */
    const char *sky_scene = tl_write_scene("alloc_sky",
        "{\"format\":\"haze-1\",\"render\":{\"width\":16,\"height\":8,\"spp\":1},"
        "\"camera\":{\"fov\":40,\"transform\":[{\"translate\":[0,0,5]}]},"
        "\"lights\":[{\"type\":\"environment\",\"radiance\":[0.4,0.5,0.9]}],"
        "\"volumes\":[{\"density\":{\"type\":\"sphere\",\"radius\":1,\"value\":3}}]}");
    hz_stats st;
    hz_overrides ov;
    hz_overrides_init(&ov);
    hz_scene *sky = tl_render(sky_scene, &ov, &st);
    char map[1024];
    snprintf(map, sizeof map, "%s/alloc_fail_sky.exr", HZ_BUILD_DIR);
    hz_error err;
    CHECK(sky && hz_write_exr(sky, map, &err) == HZ_OK, "sky map");
    hz_scene_free(sky);

    /* a raw float32 dense grid */
    float vals[4 * 4 * 4];
    for (int i = 0; i < 64; ++i) vals[i] = (float)(i % 7) * 0.3f;
    char raw[1024];
    snprintf(raw, sizeof raw, "%s/alloc_fail_dense.raw", HZ_BUILD_DIR);
    write_file(raw, vals, sizeof vals);

    char json[16384];
    snprintf(json, sizeof json,
             "{\"format\":\"haze-1\",\"render\":{\"width\":12,\"height\":8,\"spp\":2,\"max_depth\":4,\"threads\":2,"
             "\"aovs\":[\"albedo\",\"depth\",\"direct\"],\"octree\":{\"max_depth\":5}},"
             "\"camera\":{\"fov\":40,\"transform\":[{\"translate\":[0,0,8]}],"
             "\"motion\":[{\"time\":0,\"transform\":[{\"translate\":[0,0,8]}]},{\"time\":1,\"transform\":[{\"translate\":[0.2,0,8]}]}]},"
             "\"lights\":[{\"type\":\"environment\",\"map\":\"%s\"},"
             "{\"type\":\"sphere\",\"center\":[2,2,2],\"radius\":0.3,\"radiance\":[9,9,9]},"
             "{\"type\":\"quad\",\"corner\":[-1,3,-1],\"edge_u\":[2,0,0],\"edge_v\":[0,0,2],\"radiance\":[2,2,2]},"
             "{\"type\":\"distant\",\"direction\":[0,-1,0],\"irradiance\":[1,1,1]}],"
             "\"materials\":{\"glass\":{\"type\":\"dielectric\",\"ior\":1.33,\"interior_aggregate\":\"inner\"},"
             "\"floor\":{\"type\":\"diffuse\",\"reflectance\":[0.5,0.5,0.5]}},"
             "\"shapes\":[{\"type\":\"sphere\",\"center\":[1.5,0,0],\"radius\":0.8,\"material\":\"glass\"},"
             "{\"type\":\"mesh\",\"file\":\"%s/tests/scenes/meshes/cube.obj\",\"material\":\"floor\","
             "\"transform\":[{\"translate\":[0,-2,0]}]}],"
             "\"aggregates\":{\"inner\":{}},"
             "\"volumes\":["
             "{\"aggregate\":\"inner\",\"density\":{\"type\":\"constant\",\"value\":1.5,\"bounds\":[[0.7,-0.8,-0.8],[2.3,0.8,0.8]]}},"
             "{\"density\":{\"type\":\"noise\",\"bounds\":[[-2,-1,-1],[0,1,1]],\"frequency\":1.5,\"octaves\":2},"
             "\"motion\":[{\"time\":0,\"transform\":[{\"translate\":[0,0,0]}]},{\"time\":1,\"transform\":[{\"translate\":[0.5,0,0]}]}]},"
             "{\"density\":{\"type\":\"dense\",\"resolution\":[4,4,4],\"bounds\":[[-1,1,-1],[1,2,1]],\"file\":\"%s\"}},"
             "{\"density\":{\"type\":\"dense\",\"resolution\":[2,1,1],\"bounds\":[[-3,-1,-1],[-2,0,0]],\"values\":[1,2]}},"
             "{\"density\":{\"type\":\"sphere\",\"radius\":0.5,\"value\":2},\"emission\":{\"color\":[1,0.5,0.2],\"scale\":3},"
             "\"transform\":[{\"translate\":[0,-1,1]}]},"
             "{\"density\":{\"type\":\"nanovdb\",\"file\":\"%s/scenes/data/smoke1_blosc.nvdb\"},"
             "\"transform\":[{\"scale\":[0.01,0.01,0.01]}]}"
             "]}",
             map, HZ_SOURCE_DIR, raw, HZ_SOURCE_DIR);
    const char *rich = tl_write_scene("alloc_rich", json);
    sweep_load("rich", rich);
    sweep_render("rich", rich);

    /* the same scene through the other accelerations and the camera-space octree */
    char *p = strstr(json, "\"octree\":{\"max_depth\":5}");
    if (p) {
        char alt[16384 + 64];
        size_t head = (size_t)(p - json);
        snprintf(alt, sizeof alt, "%.*s\"accel\":\"grid\"%s", (int)head, json, p + strlen("\"octree\":{\"max_depth\":5}"));
        sweep_load("grid", tl_write_scene("alloc_grid", alt));
        snprintf(alt, sizeof alt, "%.*s\"octree\":{\"max_depth\":5,\"space\":\"camera\"}%s", (int)head, json,
                 p + strlen("\"octree\":{\"max_depth\":5}"));
        sweep_load("camera_space", tl_write_scene("alloc_camera", alt));
    }
    unlink(map);
    unlink(raw);
    return tl_finish("test_alloc_fail");
}
