/* test_interiors: surfaces and interior aggregates — an ior-1 dielectric holding a volume
   equals that volume in the global aggregate, white furnaces through smooth and rough
   dielectrics, global volumes hidden inside dielectrics, nesting 8 deep and past the stack,
   a camera-invisible volume's shadow on a floor, and bad mesh files. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "testlib.h"

typedef struct img { int w, h; double m[64 * 64][4], v[64 * 64][4]; } img;
static img A, B;

static int render_img(const char *name, const char *json, img *out, hz_stats *st) {
    const char *path = tl_write_scene(name, json);
    hz_stats local;
    hz_scene *s = tl_render(path, NULL, st ? st : &local);
    CHECK(s != NULL, "%s: failed to render", name);
    if (!s) return 0;
    out->w = hz_film_width(s);
    out->h = hz_film_height(s);
    for (int y = 0; y < out->h; ++y)
        for (int x = 0; x < out->w; ++x) hz_film_pixel(s, x, y, out->m[y * out->w + x], out->v[y * out->w + x]);
    hz_scene_free(s);
    return 1;
}

/* images agree: each pixel channel within k standard errors, and the image means within 4 */
static int compare(const char *what, const img *a, const img *b, int channels, double k) {
    int bad = 0;
    double da[4] = {0}, va[4] = {0};
    for (int i = 0; i < a->w * a->h; ++i)
        for (int c = 0; c < channels; ++c) {
            double d = a->m[i][c] - b->m[i][c], se = sqrt(a->v[i][c] + b->v[i][c]);
            if (fabs(d) > k * se + 1e-6) ++bad;
            da[c] += d;
            va[c] += a->v[i][c] + b->v[i][c];
        }
    CHECK(bad == 0, "%s: %d pixel channels differ by more than %g standard errors", what, bad, k);
    for (int c = 0; c < channels; ++c)
        CHECK(fabs(da[c]) <= 4 * sqrt(va[c]) + 1e-6, "%s: channel %d image means differ (%g, se %g)", what, c,
              da[c] / (a->w * a->h), sqrt(va[c]) / (a->w * a->h));
    return bad;
}

#define ORTHO "\"camera\":{\"type\":\"orthographic\",\"height\":2.4,\"transform\":[{\"translate\":[0,0,5]}]},"
#define LIGHTS                                                                                     \
    "\"lights\":[{\"type\":\"distant\",\"direction\":[0.5,-1,-0.3],\"irradiance\":[3,3,3]},"      \
    "{\"type\":\"environment\",\"radiance\":[0.2,0.25,0.3]}],"
#define CLOUD                                                                                      \
    "\"density\":{\"type\":\"noise\",\"bounds\":[[-0.7,-0.7,-0.7],[0.7,0.7,0.7]],\"frequency\":2}," \
    "\"density_scale\":4,\"albedo\":[0.9,0.8,0.7],\"anisotropy\":0.3"

static void index_matched_equivalence(void) {
    const char *inside =
        "{\"format\":\"haze-1\",\"render\":{\"width\":20,\"height\":20,\"spp\":128},"
        ORTHO LIGHTS
        "\"materials\":{\"air\":{\"type\":\"dielectric\",\"ior\":1,\"interior_aggregate\":\"water\"}},"
        "\"shapes\":[{\"type\":\"sphere\",\"center\":[0,0,0],\"radius\":0.95,\"material\":\"air\"}],"
        "\"aggregates\":{\"water\":{}},"
        "\"volumes\":[{\"aggregate\":\"water\"," CLOUD "}]}";
    const char *global =
        "{\"format\":\"haze-1\",\"render\":{\"width\":20,\"height\":20,\"spp\":128},"
        ORTHO LIGHTS "\"volumes\":[{" CLOUD "}]}";
    if (render_img("ior1_inside", inside, &A, NULL) && render_img("ior1_global", global, &B, NULL))
        compare("ior-1 dielectric holding V vs V in the global aggregate", &A, &B, 4, 5.0);
}

/* white furnace: every pixel 1 through an ior-1.33 sphere filled with an albedo-1 medium */
static void furnace(double roughness) {
    char json[2048];
    snprintf(json, sizeof json,
             "{\"format\":\"haze-1\",\"render\":{\"width\":12,\"height\":12,\"spp\":256,\"max_depth\":100000},"
             "\"camera\":{\"fov\":40,\"transform\":[{\"translate\":[0,0,4]}]},"
             "\"lights\":[{\"type\":\"environment\",\"radiance\":[1,1,1]}],"
             "\"materials\":{\"water\":{\"type\":\"dielectric\",\"ior\":1.33,\"roughness\":%g,"
             "\"interior_aggregate\":\"inside\"}},"
             "\"shapes\":[{\"type\":\"sphere\",\"radius\":1,\"material\":\"water\"}],"
             "\"aggregates\":{\"inside\":{}},"
             "\"volumes\":[{\"aggregate\":\"inside\",\"density\":{\"type\":\"sphere\",\"value\":2,\"radius\":0.9,"
             "\"falloff\":0.3},\"albedo\":[1,1,1],\"anisotropy\":0.4}]}",
             roughness);
    if (!render_img("furnace_dielectric", json, &A, NULL)) return;
    int bad = 0;
    double sum = 0, var = 0;
    for (int i = 0; i < A.w * A.h; ++i) {
        for (int c = 0; c < 3; ++c)
            if (fabs(A.m[i][c] - 1) > 4 * sqrt(A.v[i][c]) + 1e-4) ++bad;
        sum += A.m[i][1];
        var += A.v[i][1];
    }
    int n = A.w * A.h;
    CHECK(bad == 0, "furnace, roughness %g: %d pixel channels off 1 by > 4 standard errors", roughness, bad);
    CHECK(fabs(sum / n - 1) <= 4 * sqrt(var) / n + 1e-4, "furnace, roughness %g: mean %.5f (se %.2g)", roughness,
          sum / n, sqrt(var) / n);
}

/* A global fog crossing an ior-1 dielectric with an empty interior: the fog inside is not
   walked, so the alpha through the centre is 1 − e^(−σ(L − 2R)). */
static void global_hidden_inside(void) {
    const char *json =
        "{\"format\":\"haze-1\",\"render\":{\"width\":9,\"height\":9,\"spp\":1024},"
        "\"camera\":{\"type\":\"orthographic\",\"height\":0.02,\"transform\":[{\"translate\":[0,0,5]}]},"
        "\"materials\":{\"bubble\":{\"type\":\"dielectric\",\"ior\":1,\"interior_aggregate\":\"empty\"}},"
        "\"shapes\":[{\"type\":\"sphere\",\"radius\":1,\"material\":\"bubble\"}],"
        "\"aggregates\":{\"empty\":{}},"
        "\"volumes\":[{\"density\":{\"type\":\"constant\",\"value\":0.5,\"bounds\":[[-3,-3,-2],[3,3,2]]},"
        "\"albedo\":[0,0,0]}]}";
    if (!render_img("hidden_inside", json, &A, NULL)) return;
    double sum = 0;
    for (int i = 0; i < A.w * A.h; ++i) sum += A.m[i][3];
    double n = A.w * A.h, mean = sum / n;
    /* the view is 0.02 wide: chords are 2R within 1e-4 */
    double expect = 1 - exp(-0.5 * (4 - 2)), se = sqrt(expect * (1 - expect) / (n * 1024));
    double seen = 1 - exp(-0.5 * 4);
    CHECK(fabs(mean - expect) <= 4 * se + 1e-3, "fog inside the bubble: alpha %.4f, expected %.4f (fog walked: %.4f)",
          mean, expect, seen);
}

/* Concentric ior-1 shells, each binding the next aggregate; the innermost holds a black
   constant sphere of extinction 2. Nested `depth` deep: alpha through the centre is
   1 − e^(−2·chord); past the stack, a ray that would nest deeper ends as opaque. */
static void nesting(int depth, int expect_opaque) {
    char json[16384];
    int n = snprintf(json, sizeof json,
                     "{\"format\":\"haze-1\",\"render\":{\"width\":5,\"height\":5,\"spp\":1024},"
                     "\"camera\":{\"type\":\"orthographic\",\"height\":0.01,\"transform\":[{\"translate\":[0,0,5]}]},"
                     "\"materials\":{");
    for (int i = 0; i < depth; ++i)
        n += snprintf(json + n, sizeof json - n, "%s\"m%d\":{\"type\":\"dielectric\",\"ior\":1,\"interior_aggregate\":\"a%d\"}",
                      i ? "," : "", i, i);
    n += snprintf(json + n, sizeof json - n, "},\"shapes\":[");
    for (int i = 0; i < depth; ++i)
        n += snprintf(json + n, sizeof json - n, "%s{\"type\":\"sphere\",\"radius\":%g,\"material\":\"m%d\"}", i ? "," : "",
                      2.0 - 0.1 * i, i);
    n += snprintf(json + n, sizeof json - n, "],\"aggregates\":{");
    for (int i = 0; i < depth; ++i) n += snprintf(json + n, sizeof json - n, "%s\"a%d\":{}", i ? "," : "", i);
    snprintf(json + n, sizeof json - n,
             "},\"volumes\":[{\"aggregate\":\"a%d\",\"density\":{\"type\":\"sphere\",\"value\":2,\"radius\":0.5},"
             "\"albedo\":[0,0,0]}]}",
             depth - 1);
    if (!render_img("nesting", json, &A, NULL)) return;
    double sum = 0;
    for (int i = 0; i < A.w * A.h; ++i) sum += A.m[i][3];
    double cnt = A.w * A.h, mean = sum / cnt;
    double expect = expect_opaque ? 1.0 : 1 - exp(-2.0 * 1.0);
    double se = sqrt(expect * (1 - expect) / (cnt * 1024)) + 1e-4;
    CHECK(fabs(mean - expect) <= 4 * se + 2e-3, "nesting %d deep: alpha %.4f, expected %.4f", depth, mean, expect);
}

/* A camera-invisible volume still shadows a diffuse floor, exactly as a visible one does. */
static void invisible_shadow(void) {
    const char *fmt =
        "{\"format\":\"haze-1\",\"render\":{\"width\":16,\"height\":16,\"spp\":64},"
        "\"camera\":{\"type\":\"orthographic\",\"height\":3,\"transform\":[{\"look_at\":{\"eye\":[0,5,0],"
        "\"target\":[0,0,0],\"up\":[0,0,-1]}}]},"
        "\"lights\":[{\"type\":\"distant\",\"direction\":[0,-1,0],\"irradiance\":[2,2,2],\"angle\":0}],"
        "\"materials\":{\"floor\":{\"type\":\"diffuse\",\"reflectance\":[0.5,0.5,0.5]}},"
        "\"shapes\":[{\"type\":\"quad\",\"corner\":[-5,0,5],\"edge_u\":[10,0,0],\"edge_v\":[0,0,-10],\"material\":\"floor\"}],"
        "\"volumes\":[{\"density\":{\"type\":\"constant\",\"value\":1,\"bounds\":[[-0.5,1,-0.5],[0.5,2,0.5]]},"
        "\"albedo\":[0,0,0]%s}]}";
    char vis[4096], inv[4096];
    snprintf(vis, sizeof vis, fmt, "");
    snprintf(inv, sizeof inv, fmt, ",\"visibility\":{\"camera\":false}");
    if (!render_img("shadow_visible", vis, &A, NULL) || !render_img("shadow_invisible", inv, &B, NULL)) return;
    /* seen from above, the floor under the box: visible box covers it (black, alpha 1);
       invisible box: the floor shows its shadow: 0.5/π·2·e^(−1) */
    int w = A.w, c = (w / 2) * w + w / 2, corner = 0;
    double shadowed = 0.5 / 3.14159265 * 2 * exp(-1.0), lit = 0.5 / 3.14159265 * 2;
    CHECK(fabs(B.m[c][0] - shadowed) <= 4 * sqrt(B.v[c][0]) + 1e-4, "shadow of the invisible box %.4f, expected %.4f",
          B.m[c][0], shadowed);
    CHECK(fabs(B.m[corner][0] - lit) <= 4 * sqrt(B.v[corner][0]) + 1e-4, "lit floor %.4f, expected %.4f",
          B.m[corner][0], lit);
    CHECK(fabs(A.m[corner][0] - lit) <= 4 * sqrt(A.v[corner][0]) + 1e-4, "lit floor (visible box) %.4f", A.m[corner][0]);
    CHECK(B.m[c][3] == 1.0, "the floor is opaque under the invisible box (alpha %g)", B.m[c][3]);
}

static void bad_meshes(void) {
    const char *files[] = {"empty.obj", "corrupt.ply", "garbage.obj"};
    for (int i = 0; i < 3; ++i) {
        char json[2048];
        snprintf(json, sizeof json,
                 "{\"format\":\"haze-1\",\"camera\":{},\"materials\":{\"m\":{\"type\":\"diffuse\"}},"
                 "\"shapes\":[{\"type\":\"mesh\",\"file\":\"%s/tests/scenes/meshes/%s\",\"material\":\"m\"}]}",
                 HZ_SOURCE_DIR, files[i]);
        const char *path = tl_write_scene("bad_mesh", json);
        hz_scene *s = NULL;
        hz_error err;
        hz_overrides ov;
        hz_overrides_init(&ov);
        hz_status st = hz_scene_load(path, &ov, &s, &err);
        CHECK(st != HZ_OK && s == NULL, "%s: a bad mesh must fail to load", files[i]);
        CHECK(st == HZ_OK || (strstr(err.message, files[i]) && !strchr(err.message, '\n')),
              "%s: message names the file on one line: %s", files[i], err.message);
        hz_scene_free(s);
    }
}

int main(void) {
    index_matched_equivalence();
    furnace(0.0);
    furnace(0.1);
    global_hidden_inside();
    nesting(8, 0);
    nesting(16, 1);
    invisible_shadow();
    bad_meshes();
    return tl_finish("test_interiors");
}
