/* test_scene_load: the JSON scene loader: defaults, transforms, cross references, error
   messages naming the JSON path, overrides, and freeing after failures. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testlib.h"
#include "scene.h"

#define HEAD "{\"format\": \"haze-1\", \"camera\": {}, "
#define BOX "[[-1,-1,-1],[1,1,1]]"
#define CONST_VOLUME "{\"density\": {\"type\": \"constant\", \"bounds\": " BOX "}}"

static hz_error err;

/* Loads json (written under name) into s, which is zeroed first. */
static hz_status load(const char *name, const char *json, hz_scene *s) {
    memset(s, 0, sizeof *s);
    memset(&err, 0, sizeof err);
    return scene_load_json(s, tl_write_scene(name, json), &err);
}

static int is_zeroed(const hz_scene *s) {
    static const hz_scene zero;
    return memcmp(s, &zero, sizeof zero) == 0;
}

/* The load must fail with code and a one-line message holding the scene file's name and
   want; the scene must come back zeroed, and freeing it again must be harmless. */
static void expect_error(const char *name, const char *json, hz_status code, const char *want) {
    hz_scene s;
    hz_status st = load(name, json, &s);
    CHECK(st == code, "%s: status %s, wanted %s (%s)", name, hz_status_name(st), hz_status_name(code), err.message);
    CHECK(strstr(err.message, want) != NULL, "%s: message \"%s\" lacks \"%s\"", name, err.message, want);
    CHECK(strstr(err.message, name) != NULL, "%s: message \"%s\" does not name the file", name, err.message);
    CHECK(strchr(err.message, '\n') == NULL, "%s: message has a newline", name);
    CHECK(is_zeroed(&s), "%s: scene not zeroed after a failed load", name);
    scene_free_contents(&s);
    scene_free_contents(&s);
    CHECK(is_zeroed(&s), "%s: scene not zeroed after freeing twice", name);
}

static int near(float a, float b) { return fabsf(a - b) <= 1e-5f * (1 + fabsf(b)); }
static int near3(vec3 a, vec3 b) { return near(a.x, b.x) && near(a.y, b.y) && near(a.z, b.z); }

static void write_file(const char *path, const void *data, size_t n) {
    FILE *f = fopen(path, "wb");
    if (!f) { perror(path); exit(1); }
    fwrite(data, 1, n, f);
    fclose(f);
}

static void test_defaults(void) {
    hz_scene s;
    hz_status st = load("defaults", "{\"format\": \"haze-1\", \"camera\": {}, \"volumes\": [" CONST_VOLUME "]}", &s);
    CHECK(st == HZ_OK, "defaults: %s", err.message);
    if (st != HZ_OK) return;
    CHECK(s.render.width == 640 && s.render.height == 360, "size %dx%d", s.render.width, s.render.height);
    CHECK(s.render.spp == 64, "spp %d", s.render.spp);
    CHECK(s.render.max_depth == 32, "max_depth %d", s.render.max_depth);
    CHECK(s.render.seed == 0 && s.render.threads == 0, "seed/threads");
    CHECK(s.render.alpha == 1 && s.render.alpha_estimator == ALPHA_DELTA, "alpha defaults");
    CHECK(s.render.accel == ACCEL_OCTREE && s.render.grid_resolution == 16, "accel defaults");
    CHECK(s.render.octree.automatic && near(s.render.octree.threshold, 1.442f), "auto, T %g",
          s.render.octree.threshold);
    CHECK(s.render.octree.max_bytes == 0 && s.render.octree.coalesce, "budget and coalescing defaults");
    CHECK(s.render.octree.max_depth == 12 && s.render.octree.space == SPACE_WORLD, "octree defaults");
    CHECK(s.render.aovs == 0, "aovs %u", s.render.aovs);
    /* output is relative to the scene's folder (the build folder, where testlib writes) */
    char want[4096];
    snprintf(want, sizeof want, "%s/out.exr", HZ_BUILD_DIR);
    CHECK(s.render.output && !strcmp(s.render.output, want), "output \"%s\", wanted \"%s\"", s.render.output, want);
    CHECK(!strcmp(s.dir, HZ_BUILD_DIR), "dir \"%s\"", s.dir);
    CHECK(s.cam.type == CAM_PERSPECTIVE && near(s.cam.fov, 40) && near(s.cam.height, 2), "camera defaults");
    CHECK(s.cam.xf.n == 1 && s.cam.xf.s[0].time == 0, "camera static");
    CHECK(s.cam.shutter[0] == 0 && s.cam.shutter[1] == 1, "shutter");
    CHECK(s.naggregates == 1 && !strcmp(s.aggregate_names[0], "global"), "global aggregate");
    CHECK(near(s.aggregate_octree[0].threshold, 1.442f) && s.aggregate_octree[0].max_depth == 12, "aggregate octree");
    CHECK(s.nvolumes == 1, "nvolumes %d", s.nvolumes);
    const volume *v = &s.volumes[0];
    CHECK(near3(v->albedo, v3s(0.9f)), "albedo %g %g %g", v->albedo.x, v->albedo.y, v->albedo.z);
    CHECK(v->density_scale == 1 && v->anisotropy == 0, "density_scale / anisotropy");
    CHECK(v->emit.type == EMIT_NONE && v->visibility == VIS_ALL && !v->matte, "emission / visibility / matte");
    CHECK(v->nlights == -1 && v->aggregate == 0 && v->name[0] == '\0', "lights / aggregate / name");
    CHECK(v->density.type == DENS_CONSTANT && v->density.value == 1, "density value %g", v->density.value);
    CHECK(near3(v->density.bounds.lo, v3s(-1)) && near3(v->density.bounds.hi, v3s(1)), "bounds");
    CHECK(v->xf.n == 1, "volume static");
    vec3 p = xf_point(&v->to_world, v3(1, 2, 3));
    CHECK(near3(p, v3(1, 2, 3)), "identity transform");
    scene_free_contents(&s);
    CHECK(is_zeroed(&s), "freed scene not zeroed");
}

static vec3 volume_map(const char *name, const char *transform, vec3 p, int *ok) {
    char json[2048];
    snprintf(json, sizeof json,
             HEAD "\"volumes\": [{\"density\": {\"type\": \"constant\", \"bounds\": " BOX "}, \"transform\": %s}]}",
             transform);
    hz_scene s;
    *ok = load(name, json, &s) == HZ_OK;
    CHECK(*ok, "%s: %s", name, err.message);
    vec3 r = *ok ? xf_point(&s.volumes[0].xf.s[0].x, p) : v3s(0);
    if (*ok) {
        vec3 back = xf_point(&s.volumes[0].to_local, r);
        CHECK(near3(back, p), "%s: to_local is not the inverse", name);
    }
    scene_free_contents(&s);
    return r;
}

static void test_transforms(void) {
    int ok;
    vec3 p;
    /* the first step applies to the point first: scale then translate */
    p = volume_map("xf_scale_translate", "[{\"scale\": 2}, {\"translate\": [1, 0, 0]}]", v3(1, 0, 0), &ok);
    CHECK(!ok || near3(p, v3(3, 0, 0)), "scale then translate: (%g %g %g), wanted (3 0 0)", p.x, p.y, p.z);
    p = volume_map("xf_translate_scale", "[{\"translate\": [1, 0, 0]}, {\"scale\": 2}]", v3(1, 0, 0), &ok);
    CHECK(!ok || near3(p, v3(4, 0, 0)), "translate then scale: (%g %g %g), wanted (4 0 0)", p.x, p.y, p.z);
    p = volume_map("xf_rotate", "[{\"rotate\": [90, 0, 0, 1]}, {\"translate\": [0, 0, 5]}]", v3(1, 0, 0), &ok);
    CHECK(!ok || near3(p, v3(0, 1, 5)), "rotate 90 about z: (%g %g %g), wanted (0 1 5)", p.x, p.y, p.z);
    p = volume_map("xf_scale3", "[{\"scale\": [1, 2, 3]}]", v3(1, 1, 1), &ok);
    CHECK(!ok || near3(p, v3(1, 2, 3)), "per-axis scale: (%g %g %g)", p.x, p.y, p.z);
    p = volume_map("xf_matrix", "[2,0,0,1, 0,3,0,2, 0,0,4,3, 0,0,0,1]", v3(1, 1, 1), &ok);
    CHECK(!ok || near3(p, v3(3, 5, 7)), "row-major matrix: (%g %g %g), wanted (3 5 7)", p.x, p.y, p.z);
    p = volume_map("xf_matrix_step", "[{\"matrix\": [1,0,0,0, 0,1,0,0, 0,0,1,-2, 0,0,0,1]}, {\"scale\": 3}]",
                   v3(0, 0, 1), &ok);
    CHECK(!ok || near3(p, v3(0, 0, -3)), "matrix step then scale: (%g %g %g), wanted (0 0 -3)", p.x, p.y, p.z);
    p = volume_map("xf_empty", "[]", v3(1, 2, 3), &ok);
    CHECK(!ok || near3(p, v3(1, 2, 3)), "empty step list is the identity");

    /* look_at: the camera sits at eye and its -Z points at target, +Y towards up */
    hz_scene s;
    hz_status st = load("look_at",
                        "{\"format\": \"haze-1\", \"camera\": {\"transform\": [{\"look_at\": "
                        "{\"eye\": [1, 2, 3], \"target\": [4, 6, 3]}}]}}",
                        &s);
    CHECK(st == HZ_OK, "look_at: %s", err.message);
    if (st == HZ_OK) {
        const xform *x = &s.cam.xf.s[0].x;
        vec3 eye = xf_point(x, v3(0, 0, 0));
        vec3 fwd = xf_vector(x, v3(0, 0, -1));
        vec3 up = xf_vector(x, v3(0, 1, 0));
        CHECK(near3(eye, v3(1, 2, 3)), "look_at eye (%g %g %g)", eye.x, eye.y, eye.z);
        CHECK(near3(fwd, v3(0.6f, 0.8f, 0)), "look_at forward (%g %g %g), wanted (0.6 0.8 0)", fwd.x, fwd.y, fwd.z);
        CHECK(fabsf(v3_dot(up, fwd)) < 1e-5f && up.y > 0, "look_at up (%g %g %g)", up.x, up.y, up.z);
        CHECK(near(v3_len(up), 1), "look_at keeps unit length");
    }
    scene_free_contents(&s);
    st = load("look_at_down_z",
              "{\"format\": \"haze-1\", \"camera\": {\"transform\": [{\"look_at\": "
              "{\"eye\": [0, 1, 5], \"target\": [0, 1, 0], \"up\": [0, 1, 0]}}]}}",
              &s);
    CHECK(st == HZ_OK, "look_at_down_z: %s", err.message);
    if (st == HZ_OK) {
        vec3 fwd = xf_vector(&s.cam.xf.s[0].x, v3(0, 0, -1));
        vec3 right = xf_vector(&s.cam.xf.s[0].x, v3(1, 0, 0));
        CHECK(near3(fwd, v3(0, 0, -1)), "looking down -z: forward (%g %g %g)", fwd.x, fwd.y, fwd.z);
        CHECK(near3(right, v3(1, 0, 0)), "looking down -z: right (%g %g %g)", right.x, right.y, right.z);
    }
    scene_free_contents(&s);
}

static void test_supported(void) {
    hz_scene s;
    hz_status st = load("supported",
                        "{\"format\": \"haze-1\","
                        " \"render\": {\"width\": 32, \"height\": 16.0, \"spp\": 4, \"seed\": 9007199254740993,"
                        "   \"alpha\": false, \"alpha_estimator\": \"ratio\", \"accel\": \"grid\","
                        "   \"grid_resolution\": 8, \"output\": \"/tmp/x.exr\", \"octree\": {\"threshold\": 2}},"
                        " \"camera\": {\"type\": \"orthographic\", \"height\": 3, \"shutter\": [0.25, 0.5]},"
                        " \"lights\": [{\"type\": \"distant\", \"direction\": [0, -3, 4], \"name\": \"key\"},"
                        "   {\"type\": \"sphere\", \"radius\": 0.5, \"radiance\": [2, 3, 4]},"
                        "   {\"type\": \"environment\", \"transform\": [{\"rotate\": [10, 0, 1, 0]}]}],"
                        " \"aggregates\": {\"water\": {\"octree\": {\"max_depth\": 3, \"threshold\": \"auto\","
                        "   \"max_bytes\": 1048576, \"coalesce\": false}}, \"global\": {}},"
                        " \"materials\": {\"glass\": {\"type\": \"dielectric\", \"interior_aggregate\": \"water\"},"
                        "   \"floor\": {\"type\": \"diffuse\"}, \"metal\": {\"type\": \"conductor\", \"roughness\": 0.5},"
                        "   \"hold\": {\"type\": \"matte\"}},"
                        " \"volumes\": [{\"name\": \"w\", \"aggregate\": \"water\", \"anisotropy\": -0.5,"
                        "   \"density\": {\"type\": \"sphere\", \"radius\": 2, \"falloff\": 0.5},"
                        "   \"emission\": {\"color\": [1, 0.5, 0], \"scale\": 4},"
                        "   \"visibility\": {\"shadow\": false}, \"albedo\": [0, 0.5, 1]},"
                        "  {\"density\": {\"type\": \"noise\", \"bounds\": " BOX ", \"seed\": 4294967295}},"
                        "  {\"density\": {\"type\": \"dense\", \"resolution\": [2, 1, 1], \"bounds\": " BOX
                        ", \"values\": [0.5, 3]}}]}",
                        &s);
    CHECK(st == HZ_OK, "supported features: %s", err.message);
    if (st != HZ_OK) return;
    CHECK(s.render.width == 32 && s.render.height == 16, "integral real accepted");
    CHECK(s.render.seed == 9007199254740993ull, "seed kept exactly: %llu", (unsigned long long)s.render.seed);
    CHECK(!s.render.alpha && s.render.alpha_estimator == ALPHA_RATIO && s.render.accel == ACCEL_GRID, "render enums");
    CHECK(s.render.grid_resolution == 8 && !strcmp(s.render.output, "/tmp/x.exr"), "absolute output kept");
    CHECK(s.cam.type == CAM_ORTHOGRAPHIC && s.cam.height == 3, "orthographic");
    CHECK(s.cam.shutter[0] == 0.25f && s.cam.shutter[1] == 0.5f, "shutter");
    CHECK(s.nlights == 3, "nlights %d", s.nlights);
    CHECK(near3(s.lights[0].direction, v3(0, -0.6f, 0.8f)), "direction normalised");
    CHECK(near(s.lights[0].angle, 0.53f) && near3(s.lights[0].irradiance, v3s(1)), "distant defaults");
    CHECK(!strcmp(s.lights[0].name, "key") && s.lights[1].name[0] == '\0', "light names");
    CHECK(near3(s.lights[1].radiance, v3(2, 3, 4)) && near3(s.lights[1].center, v3s(0)), "sphere light");
    CHECK(s.lights[2].has_xf && !s.lights[0].has_xf && !s.lights[2].map && s.lights[2].scale == 1, "environment");
    CHECK(s.naggregates == 2 && !strcmp(s.aggregate_names[1], "water"), "aggregates");
    CHECK(s.aggregate_octree[1].automatic && s.aggregate_octree[1].max_depth == 3, "aggregate override");
    CHECK(s.aggregate_octree[1].max_bytes == 1048576 && !s.aggregate_octree[1].coalesce, "max_bytes, coalesce");
    CHECK(!s.aggregate_octree[0].automatic && near(s.aggregate_octree[0].threshold, 2) &&
              s.aggregate_octree[0].max_depth == 12 && s.aggregate_octree[0].max_bytes == 0 &&
              s.aggregate_octree[0].coalesce,
          "global inherits");
    CHECK(s.nmaterials == 4, "nmaterials %d", s.nmaterials);
    CHECK(s.materials[0].type == MAT_DIELECTRIC && s.materials[0].interior == 1, "interior index");
    CHECK(near(s.materials[0].ior, 1.33f) && s.materials[0].roughness == 0, "dielectric defaults");
    CHECK(near3(s.materials[1].reflectance, v3s(0.8f)) && s.materials[1].interior == -1, "diffuse defaults");
    CHECK(near3(s.materials[2].reflectance, v3s(0.9f)) && s.materials[2].roughness == 0.5f, "conductor");
    CHECK(s.materials[3].type == MAT_MATTE, "matte material");
    const volume *v = &s.volumes[0];
    CHECK(!strcmp(v->name, "w") && v->aggregate == 1 && v->anisotropy == -0.5f, "volume keys");
    CHECK(v->density.type == DENS_SPHERE && v->density.radius == 2 && v->density.falloff == 0.5f, "sphere");
    CHECK(near3(v->density.bounds.lo, v3s(-2)) && near3(v->density.bounds.hi, v3s(2)), "sphere bounds are its cube");
    CHECK(v->emit.type == EMIT_COLOR && near3(v->emit_radiance, v3(4, 2, 0)), "emission colour x scale");
    CHECK(v->visibility == (VIS_CAMERA | VIS_INDIRECT), "visibility %u", v->visibility);
    CHECK(near3(v->albedo, v3(0, 0.5f, 1)), "albedo");
    const dens_field *n = &s.volumes[1].density;
    CHECK(n->type == DENS_NOISE && n->frequency == 1 && n->octaves == 5 && n->seed == 4294967295u, "noise");
    CHECK(n->coverage == 0.5f && n->sharpness == 4, "noise defaults");
    const dens_field *d = &s.volumes[2].density;
    CHECK(d->type == DENS_DENSE && d->res[0] == 2 && d->res[1] == 1 && d->res[2] == 1, "dense res");
    CHECK(d->values && d->values[0] == 0.5f && d->values[1] == 3, "dense values");
    scene_free_contents(&s);
    CHECK(is_zeroed(&s), "freed scene not zeroed");
}

static void test_dense_file(void) {
    char raw[4096], json[8192];
    snprintf(raw, sizeof raw, "%s/test_scene_load_grid.raw", HZ_BUILD_DIR);
    /* 2x2x1 little-endian floats: 1, NaN, -2, 0.25 */
    const unsigned char bytes[16] = {0x00, 0x00, 0x80, 0x3f, 0x00, 0x00, 0xc0, 0x7f,
                                     0x00, 0x00, 0x00, 0xc0, 0x00, 0x00, 0x80, 0x3e};
    write_file(raw, bytes, sizeof bytes);
    snprintf(json, sizeof json,
             HEAD "\"volumes\": [{\"density\": {\"type\": \"dense\", \"resolution\": [2, 2, 1], \"bounds\": " BOX
                  ", \"file\": \"test_scene_load_grid.raw\"}}]}");
    hz_scene s;
    hz_status st = load("dense_file", json, &s);
    CHECK(st == HZ_OK, "dense file: %s", err.message);
    if (st == HZ_OK) {
        const float *v = s.volumes[0].density.values;
        CHECK(v[0] == 1 && v[1] == 0 && v[2] == 0 && v[3] == 0.25f, "values %g %g %g %g", v[0], v[1], v[2], v[3]);
        CHECK(s.nwarnings == 1, "nwarnings %d", s.nwarnings);
        CHECK(s.nwarnings < 1 || (strstr(s.warnings[0], "2 NaN") && strstr(s.warnings[0], "test_scene_load_grid.raw")),
              "warning \"%s\"", s.warnings[0]);
        CHECK(s.volumes[0].density.file && strstr(s.volumes[0].density.file, HZ_BUILD_DIR), "file resolved");
    }
    scene_free_contents(&s);
    /* one float short */
    write_file(raw, bytes, 12);
    expect_error("dense_file_short", json, HZ_ERR_INVALID, "volumes[0].density.file: ");
    CHECK(strstr(err.message, "12 bytes, expected 16"), "size message: %s", err.message);
}

static void test_errors(void) {
    expect_error("syntax", "{\"format\": \"haze-1\",\n \"camera\": {}\n \"x\": 1}", HZ_ERR_PARSE, ".json:3:");
    expect_error("duplicate", "{\"format\": \"haze-1\",\n \"camera\": {},\n \"camera\": {}}", HZ_ERR_PARSE, ":3:");
    expect_error("top_array", "[1, 2]", HZ_ERR_INVALID, "top level");
    expect_error("format", "{\"format\": \"haze-2\", \"camera\": {}}", HZ_ERR_INVALID, ": format: ");
    expect_error("no_camera", "{\"format\": \"haze-1\"}", HZ_ERR_INVALID, "\"camera\"");
    expect_error("top_key", HEAD "\"lighting\": []}", HZ_ERR_INVALID, ": lighting: unknown key \"lighting\"");
    expect_error("nested_key", HEAD "\"render\": {\"octree\": {\"foo\": 1}}}", HZ_ERR_INVALID,
                 ": render.octree.foo: unknown key \"foo\"");
    expect_error("spp_string", HEAD "\"render\": {\"spp\": \"64\"}}", HZ_ERR_INVALID,
                 "render.spp: expected an integer, got a string");
    expect_error("spp_fraction", HEAD "\"render\": {\"spp\": 1.5}}", HZ_ERR_INVALID,
                 "render.spp: expected an integer, got 1.5");
    expect_error("width_negative", HEAD "\"render\": {\"width\": -3}}", HZ_ERR_INVALID,
                 "render.width: must be >= 1, got -3");
    expect_error("accel_number", HEAD "\"render\": {\"accel\": 1}}", HZ_ERR_INVALID,
                 "render.accel: expected a string, got a number");
    expect_error("fov", "{\"format\": \"haze-1\", \"camera\": {\"fov\": 180}}", HZ_ERR_INVALID,
                 "camera.fov: must be < 180, got 180");
    expect_error("huge_float", HEAD "\"render\": {\"octree\": {\"threshold\": 1e39}}}", HZ_ERR_INVALID,
                 "render.octree.threshold: must be a finite");
    expect_error("nosie", HEAD "\"volumes\": [" CONST_VOLUME ", " CONST_VOLUME ", {\"density\": {\"type\": \"nosie\"}}]}",
                 HZ_ERR_INVALID,
                 "volumes[2].density.type: unknown type \"nosie\" (expected constant, dense, nanovdb, noise, openvdb, sphere)");
    expect_error("bounds_element", HEAD "\"volumes\": [{\"density\": {\"type\": \"noise\", \"bounds\": [[0,0,0],[\"1\",1,1]]}}]}",
                 HZ_ERR_INVALID, "volumes[0].density.bounds[1][0]: expected a number");
    expect_error("bounds_empty", HEAD "\"volumes\": [{\"density\": {\"type\": \"constant\", \"bounds\": [[0,0,0],[1,0,1]]}}]}",
                 HZ_ERR_INVALID, "volumes[0].density.bounds: empty box");
    expect_error("albedo", HEAD "\"volumes\": [{\"albedo\": [0.5, 1.5, 0], \"density\": {\"type\": \"constant\", \"bounds\": " BOX "}}]}",
                 HZ_ERR_INVALID, "volumes[0].albedo[1]: must be <= 1, got 1.5");
    expect_error("ior", HEAD "\"materials\": {\"glass\": {\"type\": \"dielectric\", \"ior\": -3}}}", HZ_ERR_INVALID,
                 "materials.glass.ior: must be > 0, got -3");
    expect_error("aggregate_threshold",
                 HEAD "\"aggregates\": {\"water\": {\"octree\": {\"threshold\": 0}}},"
                      " \"materials\": {\"glass\": {\"type\": \"dielectric\", \"interior_aggregate\": \"water\"}}}",
                 HZ_ERR_INVALID, "aggregates.water.octree.threshold: must be > 0, got 0");
    expect_error("aggregate_unseen", HEAD "\"aggregates\": {\"water\": {}}}", HZ_ERR_INVALID,
                 "aggregates.water: aggregate \"water\" is not the interior_aggregate of any dielectric");
    expect_error("interior_unknown", HEAD "\"materials\": {\"glass\": {\"type\": \"dielectric\", \"interior_aggregate\": \"sea\"}}}",
                 HZ_ERR_INVALID, "materials.glass.interior_aggregate: unknown aggregate \"sea\"");
    expect_error("dense_count",
                 HEAD "\"volumes\": [{\"density\": {\"type\": \"dense\", \"resolution\": [2,2,2], \"bounds\": " BOX
                      ", \"values\": [1,2,3,4,5,6,7]}}]}",
                 HZ_ERR_INVALID, "volumes[0].density.values: expected 8 values");
    expect_error("motion_times",
                 "{\"format\": \"haze-1\", \"camera\": {\"motion\": [{\"time\": 0, \"transform\": []},"
                 " {\"time\": 0, \"transform\": []}]}}",
                 HZ_ERR_INVALID, "camera.motion[1].time: times must increase");
    expect_error("singular", HEAD "\"volumes\": [{\"transform\": [{\"scale\": [1, 0, 1]}], \"density\": {\"type\": \"constant\", \"bounds\": " BOX "}}]}",
                 HZ_ERR_INVALID, "volumes[0].transform: transform is singular");
    expect_error("projective", "{\"format\": \"haze-1\", \"camera\": {\"transform\": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,1,1]}}",
                 HZ_ERR_INVALID, "camera.transform: projective matrices are not supported");
    expect_error("step_two_keys", "{\"format\": \"haze-1\", \"camera\": {\"transform\": [{\"scale\": 1}, {\"scale\": 1, \"translate\": [0,0,0]}]}}",
                 HZ_ERR_INVALID, "camera.transform[1]: a step must have exactly one");
    expect_error("look_at_same", "{\"format\": \"haze-1\", \"camera\": {\"transform\": [{\"look_at\": {\"eye\": [1,1,1], \"target\": [1,1,1]}}]}}",
                 HZ_ERR_INVALID, "camera.transform[0].look_at: eye and target");
    expect_error("light_dup", HEAD "\"lights\": [{\"type\": \"sphere\", \"radius\": 1, \"name\": \"a\"},"
                              " {\"type\": \"distant\", \"direction\": [0,0,1], \"name\": \"a\"}]}",
                 HZ_ERR_INVALID, "lights[1].name: duplicate light name \"a\"");
    expect_error("light_key", HEAD "\"lights\": [{\"type\": \"distant\", \"direction\": [0,0,1], \"radius\": 1}]}",
                 HZ_ERR_INVALID, "lights[0].radius: unknown key \"radius\" for a distant light");
    expect_error("volume_light", HEAD "\"lights\": [{\"type\": \"sphere\", \"radius\": 1, \"name\": \"a\"}],"
                                 " \"volumes\": [{\"lights\": [\"a\", \"b\"], \"density\": {\"type\": \"constant\", \"bounds\": " BOX "}}]}",
                 HZ_ERR_INVALID, "volumes[0].lights[1]: unknown light \"b\"");
    expect_error("falloff", HEAD "\"volumes\": [{\"density\": {\"type\": \"sphere\", \"radius\": 1, \"falloff\": 2}}]}",
                 HZ_ERR_INVALID, "volumes[0].density.falloff: must be <= 1, got 2");
    expect_error("seed_negative", HEAD "\"render\": {\"seed\": -1}}", HZ_ERR_INVALID, "render.seed: must be >= 0");
    expect_error("aov_twice", HEAD "\"render\": {\"aovs\": [\"depth\", \"depth\"]}}", HZ_ERR_INVALID,
                 "render.aovs[1]: AOV \"depth\" is listed twice");
    expect_error("shape_material", HEAD "\"shapes\": [{\"type\": \"sphere\", \"radius\": 1, \"material\": \"x\"}]}",
                 HZ_ERR_INVALID, "shapes[0].material: unknown material \"x\"");
    expect_error("env_both", HEAD "\"lights\": [{\"type\": \"environment\", \"radiance\": [1,1,1], \"map\": \"sky.exr\"}]}",
                 HZ_ERR_INVALID, "lights[0]: give radiance or map, not both");
    expect_error("dense_missing_file",
                 HEAD "\"volumes\": [{\"density\": {\"type\": \"dense\", \"resolution\": [1,1,1], \"bounds\": " BOX
                      ", \"file\": \"no_such_grid.raw\"}}]}",
                 HZ_ERR_INVALID, "volumes[0].density.file: cannot read");

    /* a scene file that is not there */
    hz_scene s;
    memset(&s, 0, sizeof s);
    hz_status st = scene_load_json(&s, HZ_BUILD_DIR "/no_such_scene.json", &err);
    CHECK(st == HZ_ERR_IO && strstr(err.message, "no_such_scene.json: cannot read scene: "), "missing: %s", err.message);
    CHECK(is_zeroed(&s), "missing: scene not zeroed");
    scene_free_contents(&s);
}


static void test_overrides(void) {
    hz_scene s;
    hz_status st = load("overrides", HEAD "\"render\": {\"spp\": 16, \"seed\": 3}}", &s);
    CHECK(st == HZ_OK, "overrides: %s", err.message);
    if (st != HZ_OK) return;
    hz_overrides ov = {sizeof(hz_overrides), -1, -1, -1, -1, -1, NULL};
    CHECK(scene_apply_overrides(&s, &ov, &err) == HZ_OK, "no overrides: %s", err.message);
    CHECK(s.render.spp == 16 && s.render.seed == 3 && s.render.width == 640, "defaults kept");
    hz_overrides ov2 = {sizeof(hz_overrides), 8, 2, 11, 100, 50, "elsewhere.exr"};
    CHECK(scene_apply_overrides(&s, &ov2, &err) == HZ_OK, "overrides: %s", err.message);
    CHECK(s.render.spp == 8 && s.render.threads == 2 && s.render.seed == 11, "spp/threads/seed");
    CHECK(s.render.width == 100 && s.render.height == 50, "size");
    CHECK(!strcmp(s.render.output, "elsewhere.exr"), "output %s", s.render.output);
    hz_overrides ov3 = {sizeof(hz_overrides), -1, 5000, -1, -1, -1, NULL};
    CHECK(scene_apply_overrides(&s, &ov3, &err) == HZ_ERR_INVALID && strstr(err.message, "--threads"), "threads: %s",
          err.message);
    CHECK(s.render.threads == 2, "failed override changed the scene");
    scene_free_contents(&s);
    scene_free_contents(&s);
    CHECK(is_zeroed(&s), "freed scene not zeroed");
    /* the loaders check the size: a struct of another build (or never initialised) fails */
    const char *path = tl_write_scene("overrides_size", HEAD "\"render\": {\"spp\": 4, \"width\": 8, \"height\": 8}}");
    hz_overrides bad;
    hz_overrides_init(&bad);
    CHECK(bad.size == sizeof bad, "hz_overrides_init sets size");
    bad.size = sizeof bad - 8;
    hz_scene *ps = NULL;
    st = hz_scene_load(path, &bad, &ps, &err);
    CHECK(st == HZ_ERR_INVALID && !ps && strstr(err.message, "hz_overrides.size"), "wrong size: %d %s", st,
          err.message);
    bad.size = sizeof bad;
    st = hz_scene_load(path, &bad, &ps, &err);
    CHECK(st == HZ_OK && ps, "right size: %s", err.message);
    hz_scene_free(ps);
}

int main(void) {
    hz_scene z;
    memset(&z, 0, sizeof z);
    scene_free_contents(&z); /* a zeroed scene frees cleanly */
    CHECK(is_zeroed(&z), "zeroed scene changed by freeing");
    test_defaults();
    test_transforms();
    test_supported();
    test_dense_file();
    test_errors();
    test_overrides();
    return tl_finish("test_scene_load");
}
