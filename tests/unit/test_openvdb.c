/* test_openvdb: the openvdb density type and the grid cache, against numbers known
   independently: the Houdini smoke read from its .vdb renders bitwise as the .nvdb that
   nanovdb_convert made of it (tests/data/README.md), and its facts are vdb_print's; float,
   half and double grids of the same values render bitwise alike; shared grids are read and
   counted once; optical depth scales with the volume (density_scale is per scene unit) as
   e^(-sigma N h s); blackbody kelvin = value * temperature_scale + temperature_offset
   against the exact blackbody colour; a Z-up copy turned upright equals the Y-up original,
   and the Z-up example scene equals the Houdini smoke it was averaged from; level sets,
   duplicate names, empty, truncated and damaged files. Grids are written here with
   openvdb.h's writer (libopenvdb) and nvdb_write.h. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <jansson.h>

#include "density.h"
#include "mem.h"
#include "blackbody.h"
#include "nanovdb.h"
#include "nvdb_write.h"
#include "openvdb.h"
#include "rng.h"
#include "scene.h"
#include "testlib.h"
#include "volume.h"

#define DATA HZ_SOURCE_DIR "/tests/data/"

/* HAZE_TEST_SCALE (default 1; 0.25 under the sanitizers) scales sample counts */
static double test_scale(void) {
    const char *e = getenv("HAZE_TEST_SCALE");
    double v = e ? atof(e) : 1;
    return v > 0 ? v : 1;
}

static vec3 absv(vec3 a) { return v3(fabsf(a.x), fabsf(a.y), fabsf(a.z)); }

static const char *build_path(const char *name) {
    static char buf[8][4096];
    static int k;
    char *p = buf[k++ & 7];
    snprintf(p, 4096, "%s/test_openvdb_%s", HZ_BUILD_DIR, name);
    return p;
}

static hz_scene *load(const char *name, const char *json, hz_error *err) {
    hz_overrides ov;
    hz_overrides_init(&ov);
    hz_scene *s = NULL;
    if (hz_scene_load(tl_write_scene(name, json), &ov, &s, err) != HZ_OK) return NULL;
    return s;
}

static hz_scene *render(const char *name, const char *json) {
    hz_overrides ov;
    hz_overrides_init(&ov);
    ov.threads = 0;
    hz_stats st;
    return tl_render(tl_write_scene(name, json), &ov, &st);
}

/* channel values (means and variances) in which two films differ */
static int film_diff(const hz_scene *a, const hz_scene *b) {
    if (!a || !b) return -1;
    int w = hz_film_width(a), h = hz_film_height(a), diff = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double ma[4], va[4], mb[4], vb[4];
            hz_film_pixel(a, x, y, ma, va);
            hz_film_pixel(b, x, y, mb, vb);
            for (int c = 0; c < 4; ++c) diff += (ma[c] != mb[c]) + (va[c] != vb[c]);
        }
    return diff;
}

/* mean of channel c over the film and its standard error */
static void film_mean(const hz_scene *s, int c, double *mean, double *se) {
    int w = hz_film_width(s), h = hz_film_height(s);
    double sum = 0, var = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double m[4], v[4];
            hz_film_pixel(s, x, y, m, v);
            sum += m[c];
            var += v[c];
        }
    *mean = sum / (w * h);
    *se = sqrt(var) / (w * h);
}

static int has_warning(const hz_scene *s, const char *a, const char *b) {
    for (int i = 0; i < hz_scene_warning_count(s); ++i)
        if (strstr(hz_scene_warning(s, i), a) && (!b || strstr(hz_scene_warning(s, i), b))) return 1;
    return 0;
}

/* a dense block of n^3 voxels of one value */
static float *block(int n, float v) {
    float *p = malloc((size_t)n * n * n * sizeof *p);
    for (int i = 0; i < n * n * n; ++i) p[i] = v;
    return p;
}

static void write_vdb(const char *path, const ovdb_wgrid *g, int n) {
    hz_error err;
    hz_status st = ovdb_write(path, g, n, &err);
    CHECK(st == HZ_OK, "writing %s: %s", path, err.message);
}

/* the map of a cube of voxels of size h centred at the origin, n voxels a side */
static void centred_map(double m[12], int n, double h) {
    memset(m, 0, 12 * sizeof *m);
    m[0] = m[5] = m[10] = h;
    m[3] = m[7] = m[11] = -0.5 * h * (n - 1);
}

/* orthographic, looking down -Z at the origin from z = 10 */
#define ORTHO(height) \
    "\"camera\": {\"type\": \"orthographic\", \"height\": " #height ", \"transform\": [{\"look_at\": {\"eye\": [0, 0, 10], \"target\": [0, 0, 0], \"up\": [0, 1, 0]}}]}"

/* ------------------------------------------------------------ the Houdini smoke, .vdb vs .nvdb */

static void houdini(void) {
    hz_error err;
    nvdb_grid *v = NULL, *n = NULL;
    CHECK(nvdb_grid_open_ex(DATA "houdini_smoke.vdb", "density", NVDB_SCALAR, NVDB_FMT_OPENVDB, 0, &v, NULL, &err) == HZ_OK,
          "open .vdb: %s", err.message);
    CHECK(nvdb_grid_open(DATA "houdini_smoke.nvdb", "density", NVDB_SCALAR, &n, &err) == HZ_OK, "open .nvdb: %s", err.message);
    if (!v || !n) return;
    /* vdb_print -l houdini_smoke.vdb (tests/data/README.md) */
    int lo[3], hi[3];
    nvdb_grid_index_bbox(v, lo, hi);
    CHECK(lo[0] == 1 && lo[1] == 2 && lo[2] == 1 && hi[0] == 111 && hi[1] == 223 && hi[2] == 112,
          "active bbox [%d %d %d]..[%d %d %d], vdb_print says [1 2 1]..[111 223 112]", lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
    CHECK(nvdb_grid_active_voxels(v) == 1049275, "%llu active voxels, vdb_print says 1,049,275",
          (unsigned long long)nvdb_grid_active_voxels(v));
    float a, b;
    nvdb_grid_value_range(v, &a, &b);
    CHECK(fabsf(a - 1.00136e-05f) < 1e-9f && fabsf(b - 5.71484f) < 1e-4f, "values %g .. %g, vdb_print says 1.00136e-05 .. 5.71484", a, b);
    vec3 vs = nvdb_grid_voxel_size(v);
    CHECK(fabsf(vs.x - 1 / 2.1f) < 1e-6f && fabsf(vs.y - vs.x) < 1e-7f && fabsf(vs.z - vs.x) < 1e-7f, "voxel size %g %g %g",
          vs.x, vs.y, vs.z);
    CHECK(!strcmp(nvdb_grid_source_type(v), "half") && !strcmp(nvdb_grid_type_name(v), "float") &&
              !strcmp(nvdb_grid_class_name(v), "fog volume") && nvdb_grid_format(v) == NVDB_FMT_OPENVDB &&
              !strcmp(nvdb_grid_codec(v), "zip + active mask"),
          "facts: stored as %s, %s in memory, class %s, codec %s", nvdb_grid_source_type(v), nvdb_grid_type_name(v),
          nvdb_grid_class_name(v), nvdb_grid_codec(v));
    CHECK(nvdb_grid_active_voxels(n) == nvdb_grid_active_voxels(v) && nvdb_grid_bytes(n) == nvdb_grid_bytes(v),
          "the .nvdb grid differs: %llu voxels, %zu bytes", (unsigned long long)nvdb_grid_active_voxels(n), nvdb_grid_bytes(n));
    box3 bb = nvdb_grid_bounds(v);
    rng r;
    rng_seed(&r, 17, 0, 0, 0);
    int differ = 0, nonzero = 0;
    for (int t = 0; t < 40000; ++t) {
        vec3 p = v3(bb.lo.x + (bb.hi.x - bb.lo.x) * rng_f(&r), bb.lo.y + (bb.hi.y - bb.lo.y) * rng_f(&r),
                    bb.lo.z + (bb.hi.z - bb.lo.z) * rng_f(&r));
        float x = nvdb_grid_sample(v, p), y = nvdb_grid_sample(n, p);
        differ += x != y;
        nonzero += x > 0;
    }
    CHECK(differ == 0 && nonzero > 10000, "%d of 40000 samples differ (%d non-zero)", differ, nonzero);
    nvdb_grid_close(v);
    nvdb_grid_close(n);

    /* the renders: bitwise the same image */
    const char *fmt =
        "{\"format\": \"haze-1\", \"render\": {\"width\": 40, \"height\": 48, \"spp\": 4, \"max_depth\": 3, \"seed\": 5},"
        " \"camera\": {\"type\": \"perspective\", \"fov\": 40, \"transform\": [{\"look_at\": {\"eye\": [-8, 40, 150], \"target\": [-8, 40, 0], \"up\": [0, 1, 0]}}]},"
        " \"lights\": [{\"type\": \"distant\", \"direction\": [-0.6, -0.5, -0.6], \"irradiance\": [2, 2, 2]},"
        "              {\"type\": \"environment\", \"radiance\": [0.5, 0.6, 0.8]}],"
        " \"volumes\": [{\"density\": {\"type\": \"%s\", \"file\": \"%s\"}, \"density_scale\": 0.5, \"albedo\": [0.8, 0.8, 0.8]}]}";
    char json[2048];
    snprintf(json, sizeof json, fmt, "openvdb", DATA "houdini_smoke.vdb");
    hz_scene *sv = render("houdini_vdb", json);
    snprintf(json, sizeof json, fmt, "nanovdb", DATA "houdini_smoke.nvdb");
    hz_scene *sn = render("houdini_nvdb", json);
    CHECK(sv && sn, "a Houdini render failed");
    if (sv && sn) {
        CHECK(film_diff(sv, sn) == 0, "the .vdb and the converted .nvdb render %d different channel values", film_diff(sv, sn));
        double m, se;
        film_mean(sv, 3, &m, &se);
        CHECK(m > 0.05 && m < 0.9, "mean alpha %g: the plume should fill part of the frame", m);
    }
    hz_scene_free(sv);
    hz_scene_free(sn);
}

/* ------------------------------------------------------------ float, half and double */

static void value_types(void) {
    const int N = 24;
    float *v = malloc((size_t)N * N * N * sizeof *v);
    for (int k = 0; k < N; ++k)
        for (int j = 0; j < N; ++j)
            for (int i = 0; i < N; ++i) {
                int q = (i * 7 + j * 3 + k * 5) % 19; /* multiples of 1/8 up to 2.25: exact in half */
                v[(k * N + j) * N + i] = q < 3 ? 0 : q / 8.0f;
            }
    static const char *const names[3] = {"float", "half", "double"};
    static const int types[3] = {OVDB_W_FLOAT, OVDB_W_HALF, OVDB_W_DOUBLE};
    hz_scene *s[3] = {NULL, NULL, NULL};
    for (int t = 0; t < 3; ++t) {
        ovdb_wgrid g = {"density", types[t], 0, {N, N, N}, v, 0, {0}};
        centred_map(g.map, N, 0.1);
        char file[64];
        snprintf(file, sizeof file, "types_%s.vdb", names[t]);
        write_vdb(build_path(file), &g, 1);
        char json[1024];
        snprintf(json, sizeof json,
                 "{\"format\": \"haze-1\", \"render\": {\"width\": 24, \"height\": 24, \"spp\": 4, \"max_depth\": 3, \"seed\": 2},"
                 " \"camera\": {\"type\": \"perspective\", \"fov\": 30, \"transform\": [{\"look_at\": {\"eye\": [2, 3, 8], \"target\": [0, 0, 0], \"up\": [0, 1, 0]}}]},"
                 " \"lights\": [{\"type\": \"environment\", \"radiance\": [1, 1, 1]}],"
                 " \"volumes\": [{\"density\": {\"type\": \"openvdb\", \"file\": \"%s\"}, \"density_scale\": 3}]}",
                 build_path(file));
        s[t] = render(names[t], json);
        CHECK(s[t] != NULL, "%s grid: no render", names[t]);
    }
    if (s[0] && s[1] && s[2]) {
        const nvdb_grid *g[3] = {s[0]->volumes[0].density.vdb, s[1]->volumes[0].density.vdb, s[2]->volumes[0].density.vdb};
        CHECK(!strcmp(nvdb_grid_source_type(g[0]), "float") && !strcmp(nvdb_grid_source_type(g[1]), "half") &&
                  !strcmp(nvdb_grid_source_type(g[2]), "double") && !strcmp(nvdb_grid_type_name(g[2]), "double"),
              "stored as %s, %s, %s", nvdb_grid_source_type(g[0]), nvdb_grid_source_type(g[1]), nvdb_grid_source_type(g[2]));
        /* voxel (i, j, k) sits at 0.1 (i, j, k) - 1.15 and reads what was written */
        int bad = 0;
        for (int t = 0; t < 3; ++t)
            for (int k = 0; k < N; k += 5)
                for (int j = 0; j < N; j += 3)
                    for (int i = 0; i < N; i += 2) {
                        vec3 p = v3(0.1f * i - 1.15f, 0.1f * j - 1.15f, 0.1f * k - 1.15f);
                        bad += fabsf(dens_eval(&s[t]->volumes[0].density, p) - v[(k * N + j) * N + i]) > 1e-5f;
                    }
        CHECK(bad == 0, "%d voxel centres read other values than were written", bad);
        CHECK(film_diff(s[0], s[1]) == 0, "float and half render %d different values", film_diff(s[0], s[1]));
        CHECK(film_diff(s[0], s[2]) == 0, "float and double render %d different values", film_diff(s[0], s[2]));
    }
    for (int t = 0; t < 3; ++t) hz_scene_free(s[t]);
    free(v);
}

/* ------------------------------------------------------------ one copy per file */

static const char *shared_scene(char *buf, size_t n, int volumes, const char *density, int emission) {
    size_t k = (size_t)snprintf(buf, n,
                                "{\"format\": \"haze-1\", \"render\": {\"width\": 8, \"height\": 8, \"spp\": 1, \"accel\": \"none\"},"
                                " \"camera\": {\"fov\": 40},"
                                " \"volumes\": [");
    for (int i = 0; i < volumes; ++i)
        k += (size_t)snprintf(buf + k, n - k, "%s{\"density\": %s%s, \"transform\": [{\"translate\": [%d, 0, 0]}]}",
                              i ? ", " : "", density,
                              emission ? ", \"emission\": {\"grid\": \"temperature\", \"mode\": \"blackbody\"}" : "", 3 * i);
    snprintf(buf + k, n - k, "]}");
    return buf;
}

static void shared(void) {
    const int N = 48;
    float *d = block(N, 1.0f), *t = block(N, 2000.0f), *vel = calloc((size_t)3 * N * N * N, sizeof *vel);
    for (int i = 0; i < N * N * N; ++i) vel[3 * i] = 0.5f;
    ovdb_wgrid g[3] = {{"density", OVDB_W_FLOAT, 0, {N, N, N}, d, 0, {0}},
                       {"temperature", OVDB_W_FLOAT, 0, {N, N, N}, t, 0, {0}},
                       {"vel", OVDB_W_VEC3S, 0, {N, N, N}, vel, 0, {0}}};
    for (int i = 0; i < 3; ++i) centred_map(g[i].map, N, 0.02);
    const char *file = build_path("shared.vdb");
    write_vdb(file, g, 3);
    char density[512], json[4096];
    snprintf(density, sizeof density, "{\"type\": \"openvdb\", \"file\": \"%s\", \"velocity\": {\"grid\": \"vel\"}}", file);

    hz_error err;
    size_t m0 = hz_memory_in_use();
    nvdb_cache_counts c0 = nvdb_cache_stats();
    hz_scene *one = load("shared1", shared_scene(json, sizeof json, 1, density, 1), &err);
    CHECK(one != NULL, "one volume: %s", err.message);
    nvdb_cache_counts c1 = nvdb_cache_stats();
    size_t m1 = hz_memory_in_use(), grids = c1.bytes_open;
    CHECK(c1.files_opened - c0.files_opened == 1 && c1.grids_read - c0.grids_read == 3 && c1.grids_open == 3,
          "one volume: %lld files opened, %lld grids read, %d open", c1.files_opened - c0.files_opened,
          c1.grids_read - c0.grids_read, c1.grids_open);
    hz_scene_free(one);
    CHECK(hz_memory_in_use() == m0, "freeing the scene keeps %lld bytes", (long long)hz_memory_in_use() - (long long)m0);
    CHECK(nvdb_cache_stats().grids_open == 0 && nvdb_cache_stats().files_open == 0, "grids or files left open");

    hz_scene *three = load("shared3", shared_scene(json, sizeof json, 3, density, 1), &err);
    CHECK(three != NULL, "three volumes: %s", err.message);
    nvdb_cache_counts c3 = nvdb_cache_stats();
    size_t m3 = hz_memory_in_use();
    /* 9 opens: 3 reads (density, temperature, vel) from one reading of the file, 6 shared */
    CHECK(c3.files_opened - c1.files_opened == 1 && c3.grids_read - c1.grids_read == 3 &&
              c3.grids_shared - c1.grids_shared == 6 && c3.grids_open == 3 && c3.bytes_open == grids,
          "three volumes: %lld files opened, %lld grids read, %lld shared, %d open, %zu bytes (one volume: %zu)",
          c3.files_opened - c1.files_opened, c3.grids_read - c1.grids_read, c3.grids_shared - c1.grids_shared, c3.grids_open,
          c3.bytes_open, grids);
    printf("shared .vdb grids: %.2f MiB; memory in use, one volume %.2f MiB, three %.2f MiB\n", grids / 1048576.0,
           (m1 - m0) / 1048576.0, (m3 - m0) / 1048576.0);
    CHECK(grids > 1000000 && m3 - m1 < grids / 10, "three volumes hold %zu bytes more than one (grids: %zu)", m3 - m1, grids);
    if (three) {
        CHECK(three->volumes[0].density.vdb == three->volumes[2].density.vdb &&
                  three->volumes[1].emit_grid == three->volumes[2].emit_grid && three->volumes[0].density.vel == three->volumes[1].density.vel,
              "the volumes do not share their grids");
        /* haze info: one entry per grid, with its users and what was written */
        char *txt = hz_scene_info_json(three, 0);
        json_error_t je;
        json_t *o = txt ? json_loads(txt, 0, &je) : NULL;
        json_t *gs = json_object_get(o, "grids");
        CHECK(json_array_size(gs) == 3, "info lists %zu grids", json_array_size(gs));
        json_t *g0 = json_array_get(gs, 0);
        json_t *ib = json_object_get(g0, "index_bounds");
        CHECK(!strcmp(json_string_value(json_object_get(g0, "grid")), "density") &&
                  !strcmp(json_string_value(json_object_get(g0, "format")), "openvdb") &&
                  !strcmp(json_string_value(json_object_get(g0, "value_type")), "float") &&
                  !strcmp(json_string_value(json_object_get(g0, "class")), "fog volume") &&
                  json_integer_value(json_object_get(g0, "active_voxels")) == N * N * N &&
                  json_integer_value(json_array_get(json_array_get(ib, 1), 2)) == N - 1 &&
                  fabs(json_real_value(json_array_get(json_object_get(g0, "voxel_size"), 0)) - 0.02) < 1e-7 &&
                  json_real_value(json_array_get(json_object_get(g0, "value_range"), 1)) == 1.0 &&
                  (size_t)json_integer_value(json_object_get(g0, "bytes")) == nvdb_grid_bytes(three->volumes[0].density.vdb) &&
                  !strcmp(json_string_value(json_object_get(g0, "used_by")),
                          "volumes[0].density, volumes[1].density, volumes[2].density"),
              "info's density grid: %s", txt ? txt : "(none)");
        json_t *g2 = json_array_get(gs, 2);
        CHECK(!strcmp(json_string_value(json_object_get(g2, "grid")), "temperature") &&
                  json_real_value(json_array_get(json_object_get(g2, "value_range"), 0)) == 2000.0,
              "info's third grid is not the temperature");
        json_decref(o);
        free(txt);
        txt = hz_scene_info_text(three);
        CHECK(txt && strstr(txt, "grid        \"vel\" of ") && strstr(txt, "vec3f in memory, stored as vec3s"),
              "info text: %s", txt ? txt : "(none)");
        free(txt);
    }
    hz_scene_free(three);
    CHECK(hz_memory_in_use() == m0, "freeing three volumes keeps %lld bytes", (long long)hz_memory_in_use() - (long long)m0);

    /* the case: three volumes on one BLOSC/ZIP .nvdb held three inflated copies */
    snprintf(density, sizeof density, "{\"type\": \"nanovdb\", \"file\": \"%s\"}", DATA "houdini_smoke.nvdb");
    one = load("shared_nvdb1", shared_scene(json, sizeof json, 1, density, 0), &err);
    m1 = hz_memory_in_use();
    grids = nvdb_cache_stats().bytes_open;
    hz_scene_free(one);
    three = load("shared_nvdb3", shared_scene(json, sizeof json, 3, density, 0), &err);
    m3 = hz_memory_in_use();
    CHECK(three != NULL, "three .nvdb volumes: %s", err.message);
    printf("shared .nvdb grid: %.2f MiB; memory in use, one volume %.2f MiB, three %.2f MiB\n", grids / 1048576.0,
           (m1 - m0) / 1048576.0, (m3 - m0) / 1048576.0);
    CHECK(grids > 6000000 && m3 - m1 < grids / 10, "three .nvdb volumes hold %zu bytes more than one (grid: %zu)", m3 - m1, grids);
    hz_scene_free(three);
    free(d);
    free(t);
    free(vel);
}

/* ------------------------------------------------------------ density_scale per scene unit */

static void optical_depth(void) {
    const int N = 20;
    const double h = 0.1, sigma = 0.5;
    float *d = block(N, 1.0f);
    ovdb_wgrid g = {"density", OVDB_W_FLOAT, 0, {N, N, N}, d, 0, {0}};
    centred_map(g.map, N, h);
    const char *file = build_path("slab.vdb");
    write_vdb(file, &g, 1);
    /* along z through the voxel rows: density 1 between the outer centres, ramps of half a
       voxel each side, so the line integral is N h; scaled by s it is s N h */
    static const double scales[3] = {0.5, 1, 2};
    double T[3];
    for (int i = 0; i < 3; ++i) {
        char json[1024];
        snprintf(json, sizeof json,
                 "{\"format\": \"haze-1\", \"render\": {\"width\": 16, \"height\": 16, \"spp\": %d, \"seed\": %d, \"alpha_estimator\": \"ratio\"},"
                 " " ORTHO(0.4) ","
                 " \"volumes\": [{\"density\": {\"type\": \"openvdb\", \"file\": \"%s\"}, \"density_scale\": %g,"
                 "   \"transform\": [{\"scale\": %g}]}]}",
                 (int)(128 * test_scale()), 11 + i, file, sigma, scales[i]);
        hz_scene *s = render("slab", json);
        CHECK(s != NULL, "slab render failed");
        if (!s) continue;
        double a, se;
        film_mean(s, 3, &a, &se);
        double want = 1 - exp(-sigma * N * h * scales[i]);
        T[i] = 1 - a;
        printf("slab scaled by %g: alpha %.5f +- %.5f, 1 - e^(-sigma N h s) = %.5f\n", scales[i], a, se, want);
        CHECK(fabs(a - want) < 4 * se + 1e-4, "scaled by %g: alpha %g, want %g (%.1f standard errors)", scales[i], a, want,
              fabs(a - want) / se);
        hz_scene_free(s);
    }
    (void)T;
    free(d);
}

/* ------------------------------------------------------------ blackbody scale and offset */

static void blackbody(void) {
    const int N = 20, M = 26; /* the temperature reaches 3 voxels past the density each side */
    float *d = block(N, 1.0f), *half = block(M, 0.5f), *hot = block(M, 3000.0f), *cold = block(M, 0.9f);
    ovdb_wgrid g[4] = {{"density", OVDB_W_FLOAT, 0, {N, N, N}, d, 0, {0}},
                       {"temperature", OVDB_W_FLOAT, 0, {M, M, M}, half, 0, {0}},
                       {"kelvin", OVDB_W_FLOAT, 0, {M, M, M}, hot, 0, {0}},
                       {"blender", OVDB_W_FLOAT, 0, {M, M, M}, cold, 0, {0}}};
    centred_map(g[0].map, N, 0.1);
    for (int i = 1; i < 4; ++i) centred_map(g[i].map, M, 0.1);
    const char *file = build_path("fire.vdb");
    write_vdb(file, g, 4);
    const char *fmt = "{\"format\": \"haze-1\", \"render\": {\"width\": 8, \"height\": 8, \"spp\": 4, \"seed\": 3,"
                      "   \"volume_light_sampling\": \"collision\"},"
                      " " ORTHO(0.4) ","
                      " \"volumes\": [{\"density\": {\"type\": \"openvdb\", \"file\": \"%s\"}, \"density_scale\": 20,"
                      "   \"albedo\": [0, 0, 0], \"emission\": {\"grid\": \"%s\", \"mode\": \"blackbody\", \"scale\": 2%s}}]}";
    char json[1024];
    snprintf(json, sizeof json, fmt, file, "temperature", ", \"temperature_scale\": 4000, \"temperature_offset\": 1000");
    hz_scene *a = render("bb_scaled", json);
    snprintf(json, sizeof json, fmt, file, "kelvin", "");
    hz_scene *b = render("bb_kelvin", json);
    CHECK(a && b, "blackbody renders failed");
    if (a && b) {
        /* an opaque slab (optical depth 40) of albedo 0: radiance Le = 2 blackbody(3000 K) */
        vec3 le = v3_scale(bb_rgb_exact(3000.0), 2);
        double m[3], se[3];
        for (int c = 0; c < 3; ++c) film_mean(a, c, &m[c], &se[c]);
        CHECK(fabs(m[0] - le.x) < 2e-3 * le.x && fabs(m[1] - le.y) < 2e-3 * le.y && fabs(m[2] - le.z) < 2e-3 * le.z + 1e-4,
              "0.5 x 4000 + 1000 K renders (%g %g %g), 2 blackbody(3000 K) is (%g %g %g)", m[0], m[1], m[2], le.x, le.y, le.z);
        CHECK(film_diff(a, b) == 0, "0.5 x 4000 + 1000 K and a grid of 3000 K render %d different values", film_diff(a, b));
        CHECK(hz_scene_warning_count(a) == 0 && hz_scene_warning_count(b) == 0, "warnings on hot grids");
    }
    hz_scene_free(a);
    hz_scene_free(b);
    /* a 0..1 grid read as kelvin is too cold to glow: warned; scaled to kelvin it is not */
    hz_error err;
    snprintf(json, sizeof json, fmt, file, "blender", "");
    hz_scene *c = load("bb_cold", json, &err);
    CHECK(c && has_warning(c, "volumes[0].emission: the hottest voxel of grid \"blender\" is 0.9 K", "below 500 K"),
          "no warning for a grid of 0.9 K");
    hz_scene_free(c);
    snprintf(json, sizeof json, fmt, file, "blender", ", \"temperature_scale\": 1500, \"temperature_offset\": 1500");
    c = load("bb_blender", json, &err);
    CHECK(c && hz_scene_warning_count(c) == 0, "a warning for 0.9 x 1500 + 1500 K");
    hz_scene_free(c);
    free(d);
    free(half);
    free(hot);
    free(cold);
}

/* ------------------------------------------------------------ Z-up */

/* The Z-up image of Y-up (x, y, z) is (x, -z, y): Blender's caches are Z-up. */
static void z_up(void) {
    hz_error err;
    nvdb_grid *y = NULL;
    CHECK(nvdb_grid_open_ex(DATA "houdini_smoke.vdb", "density", NVDB_SCALAR, NVDB_FMT_OPENVDB, 0, &y, NULL, &err) == HZ_OK,
          "open: %s", err.message);
    if (!y) return;
    int lo[3], hi[3];
    nvdb_grid_index_bbox(y, lo, hi);
    int nx = hi[0] - lo[0] + 1, ny = hi[1] - lo[1] + 1, nz = hi[2] - lo[2] + 1;
    /* Z-up voxel (a, b, c) holds Y-up voxel (lo0 + a, lo1 + c, hi2 - b) */
    float *z = malloc((size_t)nx * ny * nz * sizeof *z);
    for (int c = 0; c < ny; ++c)
        for (int b = 0; b < nz; ++b)
            for (int a = 0; a < nx; ++a)
                z[((size_t)c * nz + b) * nx + a] = nvdb_grid_voxel(y, lo[0] + a, lo[1] + c, hi[2] - b);
    xform m = nvdb_grid_index_to_world(y);
    double h = m.m[0];
    ovdb_wgrid g = {"density", OVDB_W_HALF, 0, {nx, nz, ny}, z, 0,
                    {h, 0, 0, h * lo[0] + m.m[3], 0, h, 0, -(h * hi[2] + m.m[11]), 0, 0, h, h * lo[1] + m.m[7]}};
    const char *file = build_path("zup.vdb");
    write_vdb(file, &g, 1);
    free(z);
    nvdb_grid_close(y);

    const char *fmt =
        "{\"format\": \"haze-1\", \"render\": {\"width\": 24, \"height\": 32, \"spp\": 4, \"max_depth\": 2, \"seed\": 9},"
        " \"camera\": {\"type\": \"perspective\", \"fov\": 40, \"transform\": [{\"look_at\": {\"eye\": [-8, 40, 150], \"target\": [-8, 40, 0], \"up\": [0, 1, 0]}}]},"
        " \"lights\": [{\"type\": \"environment\", \"radiance\": [1, 1, 1]}],"
        " \"volumes\": [{\"density\": {\"type\": \"openvdb\", \"file\": \"%s\"}, \"density_scale\": 0.5%s}]}";
    char json[2048];
    snprintf(json, sizeof json, fmt, DATA "houdini_smoke.vdb", "");
    hz_scene *sy = render("yup", json);
    snprintf(json, sizeof json, fmt, file, ", \"transform\": [{\"rotate\": [-90, 1, 0, 0]}]");
    hz_scene *sz = render("zup", json);
    CHECK(sy && sz, "Z-up renders failed");
    if (sy && sz) {
        box3 a = sy->volumes[0].world_bounds, b = sz->volumes[0].world_bounds;
        CHECK(v3_maxc(absv(v3_sub(a.lo, b.lo))) < 1e-3f && v3_maxc(absv(v3_sub(a.hi, b.hi))) < 1e-3f,
              "Z-up turned upright has bounds (%g %g %g)-(%g %g %g), the Y-up file (%g %g %g)-(%g %g %g)", b.lo.x, b.lo.y,
              b.lo.z, b.hi.x, b.hi.y, b.hi.z, a.lo.x, a.lo.y, a.lo.z, a.hi.x, a.hi.y, a.hi.z);
        rng r;
        rng_seed(&r, 23, 0, 0, 0);
        int bad = 0;
        uint64_t cnt = 0;
        for (int t = 0; t < 20000; ++t) {
            vec3 p = v3(a.lo.x + (a.hi.x - a.lo.x) * rng_f(&r), a.lo.y + (a.hi.y - a.lo.y) * rng_f(&r),
                        a.lo.z + (a.hi.z - a.lo.z) * rng_f(&r));
            float u = vol_extinction(&sy->volumes[0], p, 0, &cnt), w = vol_extinction(&sz->volumes[0], p, 0, &cnt);
            bad += fabsf(u - w) > 1e-4f * u + 1e-5f;
        }
        CHECK(bad == 0, "%d of 20000 points differ between the Y-up file and the Z-up copy turned upright", bad);
        /* the images: within 4 standard errors everywhere */
        int w = hz_film_width(sy), hh = hz_film_height(sy), far = 0, same = 0;
        for (int yy = 0; yy < hh; ++yy)
            for (int x = 0; x < w; ++x) {
                double ma[4], va[4], mb[4], vb[4];
                hz_film_pixel(sy, x, yy, ma, va);
                hz_film_pixel(sz, x, yy, mb, vb);
                for (int c = 0; c < 4; ++c) {
                    double se = sqrt(va[c] + vb[c]);
                    far += fabs(ma[c] - mb[c]) > 4 * se + 1e-6;
                    same += ma[c] == mb[c];
                }
            }
        printf("Z-up copy turned upright: %d of %d channel means bitwise equal to the Y-up file's\n", same, 4 * w * hh);
        CHECK(far == 0, "%d channel means of the Z-up copy lie beyond 4 standard errors of the Y-up file's", far);
    }
    hz_scene_free(sy);
    hz_scene_free(sz);

    /* the example: scenes/blender_zup.json stands upright and is the Houdini smoke
       averaged 2x2x2 (the trilinear value at a block's centre is its mean) */
    hz_overrides ov;
    hz_overrides_init(&ov);
    hz_scene *ex = NULL, *hy = NULL;
    CHECK(hz_scene_load(HZ_SOURCE_DIR "/scenes/blender_zup.json", &ov, &ex, &err) == HZ_OK, "the example: %s", err.message);
    snprintf(json, sizeof json, fmt, DATA "houdini_smoke.vdb", "");
    hy = load("yup_again", json, &err);
    if (ex && hy) {
        CHECK(hz_scene_warning_count(ex) == 0, "the example warns: %s", hz_scene_warning(ex, 0));
        const volume *v = &ex->volumes[0];
        vec3 e = box_size(v->world_bounds);
        CHECK(e.y > 1.5f * e.x && e.y > 1.5f * e.z, "the example is not upright: extent %g %g %g", e.x, e.y, e.z);
        const nvdb_grid *zg = v->density.vdb, *yg = hy->volumes[0].density.vdb;
        xform zm = nvdb_grid_index_to_world(zg);
        int zl[3], zh[3];
        nvdb_grid_index_bbox(zg, zl, zh);
        rng r;
        rng_seed(&r, 29, 0, 0, 0);
        int bad = 0, nonzero = 0;
        for (int t = 0; t < 20000; ++t) {
            int a = zl[0] + (int)(rng_f(&r) * (zh[0] - zl[0] + 1)), b = zl[1] + (int)(rng_f(&r) * (zh[1] - zl[1] + 1)),
                c = zl[2] + (int)(rng_f(&r) * (zh[2] - zl[2] + 1));
            vec3 world = xf_point(&v->to_world, xf_point(&zm, v3((float)a, (float)b, (float)c)));
            float mine = nvdb_grid_voxel(zg, a, b, c), theirs = nvdb_grid_sample(yg, world);
            nonzero += mine > 0;
            if (fabsf(mine - theirs) > 1e-3f * theirs + 2e-6f && bad++ < 4)
                fprintf(stderr, "  example voxel (%d %d %d) = %g, the Houdini smoke at (%g %g %g) = %g\n", a, b, c, mine,
                        world.x, world.y, world.z, theirs);
        }
        CHECK(bad == 0 && nonzero > 3000, "%d example voxels differ from the Houdini smoke they average (%d non-zero)", bad,
              nonzero);
    }
    hz_scene_free(ex);
    hz_scene_free(hy);
}

/* ------------------------------------------------------------ level sets, names, bad files */

static void level_set(void) {
    const int N = 24;
    const double h = 0.25, band = 3 * h, radius = 2.0;
    float *v = malloc((size_t)N * N * N * sizeof *v);
    for (int k = 0; k < N; ++k)
        for (int j = 0; j < N; ++j)
            for (int i = 0; i < N; ++i) {
                double x = h * (i - 0.5 * (N - 1)), y = h * (j - 0.5 * (N - 1)), z = h * (k - 0.5 * (N - 1));
                double sd = sqrt(x * x + y * y + z * z) - radius;
                v[(k * N + j) * N + i] = fabs(sd) < band ? (float)sd : (float)band;
            }
    ovdb_wgrid g = {"surface", OVDB_W_FLOAT, 1, {N, N, N}, v, (float)band, {0}};
    centred_map(g.map, N, h);
    const char *file = build_path("level_set.vdb");
    write_vdb(file, &g, 1);
    free(v);
    const char *fmt = "{\"format\": \"haze-1\", \"render\": {\"width\": 8, \"height\": 8, \"spp\": 1}, \"camera\": {\"fov\": 40},"
                      " \"volumes\": [{\"density\": {\"type\": \"openvdb\", \"file\": \"%s\", \"grid\": \"surface\"%s}}]}";
    char json[1024];
    hz_error err;
    snprintf(json, sizeof json, fmt, file, "");
    hz_scene *s = load("ls_refused", json, &err);
    CHECK(!s && err.code == HZ_ERR_INVALID && strstr(err.message, "volumes[0]: density.grid: ") &&
              strstr(err.message, "grid \"surface\" is a level set, not a fog volume") &&
              strstr(err.message, "vdb_tool -read ") && strstr(err.message, " -ls2fog -write ") &&
              strstr(err.message, "\"level_set\": \"fog\"") && !strchr(err.message, '\n'),
          "a level set: %s", s ? "loaded" : err.message);
    hz_scene_free(s);
    snprintf(json, sizeof json, fmt, file, ", \"level_set\": \"fog\"");
    s = load("ls_fog", json, &err);
    CHECK(s != NULL, "a level set read as fog: %s", err.message);
    if (s) {
        const dens_field *f = &s->volumes[0].density;
        /* sdfToFogVolume: 1 inside, 0 outside, a ramp over the inner half of the band */
        float in = dens_eval(f, v3s(0)), in2 = dens_eval(f, v3(0, 1.0f, 0)), out = dens_eval(f, v3(0, 0, 2.6f));
        float ramp = dens_eval(f, v3(radius - 0.5 * band, 0, 0));
        CHECK(in == 1 && in2 == 1 && out == 0 && ramp > 0.1f && ramp < 0.9f, "fog from a level set: %g %g %g, ramp %g", in, in2,
              out, ramp);
        CHECK(!strcmp(nvdb_grid_class_name(f->vdb), "level set"), "class %s", nvdb_grid_class_name(f->vdb));
    }
    hz_scene_free(s);
}

static void names_and_files(void) {
    hz_error err;
    char json[1024];
    const char *fmt = "{\"format\": \"haze-1\", \"render\": {\"width\": 8, \"height\": 8, \"spp\": 1}, \"camera\": {\"fov\": 40},"
                      " \"volumes\": [{\"density\": {\"type\": \"%s\", \"file\": \"%s\"%s}}]}";
    /* two grids of one name, in both formats: the first is read, with a warning */
    float *one = block(4, 1.0f), *two = block(4, 2.0f);
    ovdb_wgrid g[2] = {{"density", OVDB_W_FLOAT, 0, {4, 4, 4}, one, 0, {0}}, {"density", OVDB_W_FLOAT, 0, {4, 4, 4}, two, 0, {0}}};
    centred_map(g[0].map, 4, 1);
    centred_map(g[1].map, 4, 1);
    const char *dup = build_path("dup.vdb");
    write_vdb(dup, g, 2);
    nw_vox vx[2] = {{1, 1, 1, {1, 0, 0}}, {1, 1, 1, {2, 0, 0}}};
    const double origin[3] = {-1, -1, -1};
    nw_grid ng[2] = {nw_make("density", 0, &vx[0], 1, NULL, 0, 1.0, origin), nw_make("density", 0, &vx[1], 1, NULL, 0, 1.0, origin)};
    const char *ndup = build_path("dup.nvdb");
    CHECK(nw_write(ndup, ng, 2, 0), "writing %s", ndup);
    free(ng[0].data);
    free(ng[1].data);
    struct { const char *type, *file, *grid; float want; int warn; } cases[] = {
        {"openvdb", dup, "", 1, 1}, {"openvdb", dup, ", \"grid\": \"density[1]\"", 2, 0},
        {"openvdb", dup, ", \"grid\": \"density[0]\"", 1, 0}, {"nanovdb", ndup, "", 1, 1},
        {"nanovdb", ndup, ", \"grid\": \"density[1]\"", 2, 0}};
    for (size_t i = 0; i < sizeof cases / sizeof *cases; ++i) {
        snprintf(json, sizeof json, fmt, cases[i].type, cases[i].file, cases[i].grid);
        hz_scene *s = load("dup", json, &err);
        CHECK(s != NULL, "case %zu: %s", i, err.message);
        if (!s) continue;
        float got = dens_eval(&s->volumes[0].density, v3s(0));
        CHECK(got == cases[i].want, "case %zu (%s%s): reads %g, wants %g", i, cases[i].type, cases[i].grid, got, cases[i].want);
        int warned = has_warning(s, "volumes[0].density: ", "holds 2 grids named \"density\": the first in the file is read");
        CHECK(warned == cases[i].warn && (!cases[i].warn || has_warning(s, cases[i].file, NULL)),
              "case %zu: warning %d, wanted %d (%s)", i, warned, cases[i].warn, hz_scene_warning_count(s) ? hz_scene_warning(s, 0) : "none");
        hz_scene_free(s);
    }
    free(one);
    free(two);

    /* an empty grid renders nothing */
    snprintf(json, sizeof json, fmt, "openvdb", DATA "empty_density.vdb", "");
    hz_scene *e = render("empty", json);
    CHECK(e != NULL, "empty_density.vdb does not render");
    if (e) {
        double a, se;
        film_mean(e, 3, &a, &se);
        CHECK(a == 0 && nvdb_grid_active_voxels(e->volumes[0].density.vdb) == 0, "an empty grid: alpha %g", a);
    }
    hz_scene_free(e);

    /* the other format under a type: one line saying which type to use */
    snprintf(json, sizeof json, fmt, "nanovdb", DATA "houdini_smoke.vdb", "");
    hz_scene *s = load("wrong_type", json, &err);
    CHECK(!s && strstr(err.message, "volumes[0]: density.file: ") &&
              strstr(err.message, "houdini_smoke.vdb: this is an OpenVDB file, not a NanoVDB one: use type \"openvdb\""),
          "a .vdb as nanovdb: %s", s ? "loaded" : err.message);
    hz_scene_free(s);
    /* ... also when another volume has the file open as the right type */
    snprintf(json, sizeof json,
             "{\"format\": \"haze-1\", \"render\": {\"width\": 8, \"height\": 8, \"spp\": 1}, \"camera\": {\"fov\": 40},"
             " \"volumes\": [{\"density\": {\"type\": \"openvdb\", \"file\": \"%s\"}},"
             "             {\"density\": {\"type\": \"nanovdb\", \"file\": \"%s\"}}]}",
             DATA "houdini_smoke.vdb", DATA "houdini_smoke.vdb");
    s = load("wrong_type_shared", json, &err);
    CHECK(!s && strstr(err.message, "volumes[1]: density.file: ") && strstr(err.message, "use type \"openvdb\""),
          "a .vdb open as openvdb, then named as nanovdb: %s", s ? "loaded" : err.message);
    hz_scene_free(s);
    snprintf(json, sizeof json, fmt, "openvdb", DATA "houdini_smoke.nvdb", "");
    s = load("wrong_type", json, &err);
    CHECK(!s && strstr(err.message, "houdini_smoke.nvdb: this is a NanoVDB file, not an OpenVDB one: use type \"nanovdb\""),
          "a .nvdb as openvdb: %s", s ? "loaded" : err.message);
    hz_scene_free(s);

    /* truncated copies fail with one line; copies with bytes flipped fail or load, never crash */
    size_t n = 0;
    FILE *f = fopen(DATA "houdini_smoke.vdb", "rb");
    unsigned char *bytes = NULL;
    if (f) {
        fseek(f, 0, SEEK_END);
        n = (size_t)ftell(f);
        rewind(f);
        bytes = malloc(n);
        if (fread(bytes, 1, n, f) != n) n = 0;
        fclose(f);
    }
    CHECK(n > 1000000, "reading houdini_smoke.vdb");
    const char *cut = build_path("cut.vdb");
    static const size_t lengths[] = {0, 7, 40, 150, 250, 5000, 1000000, 2511714};
    for (size_t i = 0; n && i < sizeof lengths / sizeof *lengths; ++i) {
        f = fopen(cut, "wb");
        fwrite(bytes, 1, lengths[i], f);
        fclose(f);
        snprintf(json, sizeof json, fmt, "openvdb", cut, "");
        s = load("cut", json, &err);
        CHECK(!s && err.code == HZ_ERR_INVALID && strstr(err.message, "volumes[0]: density.file: ") &&
                  strstr(err.message, "truncated") && !strchr(err.message, '\n'),
              "cut to %zu bytes: %s", lengths[i], s ? "loaded" : err.message);
        hz_scene_free(s);
    }
    rng r;
    rng_seed(&r, 31, 0, 0, 0);
    int loaded = 0, failed = 0;
    const char *flip = build_path("flip.vdb");
    for (int t = 0; n && t < 24; ++t) {
        size_t at = t < 8 ? (size_t)(rng_f(&r) * 400) : (size_t)(rng_f(&r) * (double)n);
        unsigned char was = bytes[at];
        bytes[at] ^= (unsigned char)(1u << (int)(rng_f(&r) * 8));
        f = fopen(flip, "wb");
        fwrite(bytes, 1, n, f);
        fclose(f);
        bytes[at] = was;
        snprintf(json, sizeof json, fmt, "openvdb", flip, "");
        s = load("flip", json, &err);
        if (s) ++loaded;
        else {
            ++failed;
            CHECK(!strchr(err.message, '\n') && strstr(err.message, "volumes[0]: density."), "a flip at byte %zu: %s", at,
                  err.message);
        }
        hz_scene_free(s);
    }
    printf("bit flips in houdini_smoke.vdb: %d loaded, %d refused with one line\n", loaded, failed);
    free(bytes);
}

int main(void) {
    houdini();
    value_types();
    shared();
    optical_depth();
    blackbody();
    z_up();
    level_set();
    names_and_files();
    CHECK(nvdb_cache_stats().grids_open == 0, "%d grids left open", nvdb_cache_stats().grids_open);
    return tl_finish("test_openvdb");
}
