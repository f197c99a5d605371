/* test_api_edit: changes after load (hz_scene_object, setters, hz_scene_update). After a change
   of camera, shutter, size, spp, seed or lights' intensities a render is bitwise the render of
   the scene loaded fresh with those values; a camera change keeps a world-space octree as it
   was (the very arrays) and rebuilds a camera-space one; a change that cannot be made, or a bad
   value, fails with a one-line message naming the key and leaves the scene as it was. */
#include <stdio.h>
#include <string.h>
#include "api_util.h"
#include "accel.h" /* to see whether an aggregate was rebuilt */
#include "scene.h"

static hz_error err;

typedef struct params {
    const char *space;  /* octree space */
    const char *camera; /* the camera object */
    int width, height, spp, seed;
    const char *bulb, *sun; /* radiance, irradiance */
} params;

#define CAM1 "{\"fov\": 40, \"transform\": [{\"look_at\": {\"eye\": [0, 0.5, 5], \"target\": [0, 0, 0]}}]}"
#define CAM2_XF "[{\"look_at\": {\"eye\": [1, 1, 4.5], \"target\": [0, -0.25, 0]}}]"
#define CAM2 "{\"fov\": 30, \"transform\": " CAM2_XF "}"
#define CAM3 "{\"fov\": 30, \"transform\": " CAM2_XF ", \"shutter\": [0.25, 0.75]}"

static const params BASE = {"world", CAM1, 20, 14, 6, 5, "[6, 5, 4]", "[1.5, 1.5, 1.5]"};

static hz_scene *load(const params *p) {
    char json[4096];
    snprintf(json, sizeof json,
             "{\"format\": \"haze-1\", \"render\": {\"width\": %d, \"height\": %d, \"spp\": %d, \"seed\": %d,"
             " \"threads\": 2, \"octree\": {\"space\": \"%s\"}},"
             " \"camera\": %s,"
             " \"lights\": [{\"type\": \"sphere\", \"name\": \"bulb\", \"center\": [1, 1.5, 1], \"radius\": 0.25,"
             "              \"radiance\": %s},"
             "             {\"type\": \"distant\", \"name\": \"sun\", \"direction\": [0, -1, -0.5], \"irradiance\": %s}],"
             " \"materials\": {\"floor\": {\"type\": \"diffuse\"}},"
             " \"shapes\": [{\"type\": \"quad\", \"corner\": [-3, -1, -3], \"edge_u\": [0, 0, 6], \"edge_v\": [6, 0, 0],"
             "              \"material\": \"floor\"}],"
             " \"volumes\": [{\"density\": {\"type\": \"noise\", \"bounds\": [[-1.5, -1, -1], [1.5, 1, 1]],"
             "                \"frequency\": 1.5, \"octaves\": 3}, \"density_scale\": 2},"
             "             {\"density\": {\"type\": \"sphere\", \"value\": 3, \"radius\": 0.5},"
             "              \"motion\": [{\"time\": 0, \"transform\": [{\"translate\": [-0.5, 0, 0]}]},"
             "                         {\"time\": 1, \"transform\": [{\"translate\": [0.5, 0.25, 0]}]}]}]}",
             p->width, p->height, p->spp, p->seed, p->space, p->camera, p->bulb, p->sun);
    hz_scene *s = NULL;
    CHECK(hz_scene_load_text(NULL, json, NULL, "edit.json", NULL, &s, &err) == HZ_OK, "load: %s", err.message);
    return s;
}

/* s, rendered now, against the scene loaded fresh with p. */
static void same_as_fresh(const char *what, hz_scene *s, const params *p) {
    hz_scene *f = load(p);
    if (s && f && au_render(s, NULL) && au_render(f, NULL)) {
        CHECK(au_film_sum(f) > 0, "%s: black image", what);
        size_t d = au_film_diff(s, f);
        CHECK(d == 0, "%s: the changed scene and the fresh one differ in %zu values", what, d);
    }
    hz_scene_free(f);
}

static hz_object *object(hz_scene *s, hz_kind kind, int index) {
    hz_object *o = NULL;
    CHECK(hz_scene_object(s, kind, index, &o, &err) == HZ_OK, "hz_scene_object: %s", err.message);
    return o;
}

static void camera_change(const char *space) {
    params p = BASE;
    p.space = space;
    hz_scene *s = load(&p);
    if (!s) return;
    au_render(s, NULL); /* a film to be replaced */
    const oct_group *groups = s->aggregates[0].oct.grp[0];
    hz_object *c = object(s, HZ_KIND_CAMERA, 0);
    CHECK(hz_set_float(c, "fov", 30) == HZ_OK && hz_set_json(c, "transform", CAM2_XF) == HZ_OK, "camera setters");
    CHECK(hz_scene_update(s, &err) == HZ_OK, "update: %s", err.message);
    int rebuilt = s->aggregates[0].oct.grp[0] != groups;
    CHECK(rebuilt == !strcmp(space, "camera"), "%s-space octree: %s after a camera change", space,
          rebuilt ? "rebuilt" : "kept");
    p.camera = CAM2;
    same_as_fresh(!strcmp(space, "camera") ? "camera change, camera-space octree" : "camera change, world octree", s,
                  &p);
    hz_scene_free(s);
}

static void shutter_change(void) {
    params p = BASE;
    p.camera = CAM2;
    hz_scene *s = load(&p);
    if (!s) return;
    hz_object *c = object(s, HZ_KIND_CAMERA, 0);
    const float sh[2] = {0.25f, 0.75f};
    CHECK(hz_set_floats(c, "shutter", sh, 2) == HZ_OK, "shutter");
    CHECK(hz_scene_update(s, &err) == HZ_OK, "update: %s", err.message);
    p.camera = CAM3;
    same_as_fresh("shutter change (a moving volume)", s, &p);
    hz_scene_free(s);
}

static void render_and_light_changes(void) {
    params p = BASE;
    hz_scene *s = load(&p);
    if (!s) return;
    au_render(s, NULL);
    const oct_group *groups = s->aggregates[0].oct.grp[0];
    hz_object *r = object(s, HZ_KIND_RENDER, 0), *bulb = object(s, HZ_KIND_LIGHT, 0), *sun = object(s, HZ_KIND_LIGHT, 1);
    int ok = hz_set_int(r, "width", 16) == HZ_OK && hz_set_int(r, "height", 12) == HZ_OK;
    ok &= hz_set_int(r, "spp", 4) == HZ_OK && hz_set_int(r, "seed", 9) == HZ_OK;
    ok &= hz_set_vec3(bulb, "radiance", 2, 3, 4) == HZ_OK && hz_set_vec3(sun, "irradiance", 0.5, 1, 1.5) == HZ_OK;
    CHECK(ok, "setters");
    CHECK(hz_scene_update(s, &err) == HZ_OK, "update: %s", err.message);
    CHECK(s->aggregates[0].oct.grp[0] == groups, "the octree was rebuilt for a change of render and lights");
    p.width = 16;
    p.height = 12;
    p.spp = 4;
    p.seed = 9;
    p.bulb = "[2, 3, 4]";
    p.sun = "[0.5, 1, 1.5]";
    same_as_fresh("size, spp, seed, light intensities", s, &p);
    hz_scene_free(s);
}

/* A change that cannot be made, or a bad value: the scene renders as before. */
static void refused(void) {
    params p = BASE;
    hz_scene *s = load(&p), *before = load(&p);
    if (!s || !before) return;
    hz_object *bulb = object(s, HZ_KIND_LIGHT, 0), *r = object(s, HZ_KIND_RENDER, 0), *c = object(s, HZ_KIND_CAMERA, 0);
    struct {
        const char *what, *key;
        hz_status code;
    } cases[] = {
        {"lights[0]", "center", HZ_ERR_UNSUPPORTED},
        {"render.accel", "accel", HZ_ERR_UNSUPPORTED},
        {"camera.fov", "fov", HZ_ERR_INVALID},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        hz_set_vec3(bulb, "radiance", 1, 1, 1); /* a good change beside: dropped with the bad one */
        if (i == 0) hz_set_vec3(bulb, cases[i].key, 0, 0, 0);
        if (i == 1) hz_set_string(r, cases[i].key, "grid");
        if (i == 2) hz_set_float(c, cases[i].key, 200);
        hz_status st = hz_scene_update(s, &err);
        CHECK(st == cases[i].code && strstr(err.message, cases[i].what) && au_one_line(err.message) &&
                  !strncmp(err.message, "edit.json: ", 11),
              "%s: %s: %s", cases[i].what, hz_status_name(st), err.message);
    }
    CHECK(hz_scene_update(s, &err) == HZ_OK, "an update with nothing pending: %s", err.message);
    if (au_render(s, NULL) && au_render(before, NULL))
        CHECK(au_film_diff(s, before) == 0, "a refused change changed the image");
    hz_object *v;
    CHECK(hz_scene_object(s, HZ_KIND_VOLUME, 0, &v, &err) == HZ_ERR_UNSUPPORTED && au_one_line(err.message),
          "a volume object after load: %s", err.message);
    CHECK(hz_scene_object(s, HZ_KIND_LIGHT, 2, &v, &err) == HZ_ERR_INVALID, "light 2 of 2");
    hz_scene_free(s);
    hz_scene_free(before);
}

/* A built scene's own handles serve its changes after commit. */
static void built_then_changed(void) {
    hz_scene *s = NULL;
    hz_object *r, *c, *bulb, *sun, *m, *q, *v1, *v2;
    CHECK(hz_scene_new(NULL, NULL, "edit.json", &s, &err) == HZ_OK, "%s", err.message);
    int ok = hz_object_new(s, HZ_KIND_RENDER, NULL, &r, &err) == HZ_OK;
    ok &= hz_set_json(r, "width", "20") == HZ_OK && hz_set_json(r, "height", "14") == HZ_OK;
    ok &= hz_set_int(r, "spp", 6) == HZ_OK && hz_set_int(r, "seed", 5) == HZ_OK && hz_set_int(r, "threads", 2) == HZ_OK;
    ok &= hz_set_string(r, "octree.space", "world") == HZ_OK;
    ok &= hz_object_new(s, HZ_KIND_CAMERA, NULL, &c, &err) == HZ_OK;
    ok &= hz_set_float(c, "fov", 40) == HZ_OK;
    ok &= hz_set_json(c, "transform", "[{\"look_at\": {\"eye\": [0, 0.5, 5], \"target\": [0, 0, 0]}}]") == HZ_OK;
    ok &= hz_object_new(s, HZ_KIND_LIGHT, "bulb", &bulb, &err) == HZ_OK;
    ok &= hz_set_json(bulb, "type", "\"sphere\"") == HZ_OK && hz_set_vec3(bulb, "center", 1, 1.5, 1) == HZ_OK;
    ok &= hz_set_float(bulb, "radius", 0.25) == HZ_OK && hz_set_vec3(bulb, "radiance", 6, 5, 4) == HZ_OK;
    ok &= hz_object_new(s, HZ_KIND_LIGHT, "sun", &sun, &err) == HZ_OK;
    ok &= hz_set_string(sun, "type", "distant") == HZ_OK && hz_set_vec3(sun, "direction", 0, -1, -0.5) == HZ_OK;
    ok &= hz_set_vec3(sun, "irradiance", 1.5, 1.5, 1.5) == HZ_OK;
    ok &= hz_object_new(s, HZ_KIND_MATERIAL, "floor", &m, &err) == HZ_OK && hz_set_string(m, "type", "diffuse") == HZ_OK;
    ok &= hz_object_new(s, HZ_KIND_SHAPE, NULL, &q, &err) == HZ_OK;
    ok &= hz_set_json(q, "type", "\"quad\"") == HZ_OK && hz_set_vec3(q, "corner", -3, -1, -3) == HZ_OK;
    ok &= hz_set_vec3(q, "edge_u", 0, 0, 6) == HZ_OK && hz_set_vec3(q, "edge_v", 6, 0, 0) == HZ_OK;
    ok &= hz_set_string(q, "material", "floor") == HZ_OK;
    ok &= hz_object_new(s, HZ_KIND_VOLUME, NULL, &v1, &err) == HZ_OK;
    ok &= hz_set_json(v1, "density", "{\"type\": \"noise\", \"bounds\": [[-1.5, -1, -1], [1.5, 1, 1]], "
                                     "\"frequency\": 1.5, \"octaves\": 3}") == HZ_OK;
    ok &= hz_set_float(v1, "density_scale", 2) == HZ_OK;
    ok &= hz_object_new(s, HZ_KIND_VOLUME, NULL, &v2, &err) == HZ_OK;
    ok &= hz_set_json(v2, "density", "{\"type\": \"sphere\", \"value\": 3, \"radius\": 0.5}") == HZ_OK;
    ok &= hz_set_json(v2, "motion", "[{\"time\": 0, \"transform\": [{\"translate\": [-0.5, 0, 0]}]},"
                                    " {\"time\": 1, \"transform\": [{\"translate\": [0.5, 0.25, 0]}]}]") == HZ_OK;
    CHECK(ok, "setters");
    CHECK(hz_scene_commit(s, NULL, &err) == HZ_OK, "commit: %s", err.message);
    same_as_fresh("built scene", s, &BASE);
    CHECK(hz_set_float(c, "fov", 30) == HZ_OK && hz_set_json(c, "transform", CAM2_XF) == HZ_OK, "camera setters");
    CHECK(hz_set_vec3(bulb, "radiance", 2, 3, 4) == HZ_OK, "light setter");
    CHECK(hz_scene_update(s, &err) == HZ_OK, "update: %s", err.message);
    params p = BASE;
    p.camera = CAM2;
    p.bulb = "[2, 3, 4]";
    same_as_fresh("built scene, camera and light changed", s, &p);
    CHECK(hz_set_float(v1, "density_scale", 3) == HZ_ERR_UNSUPPORTED, "a volume changed after commit");
    hz_scene_free(s);
}

int main(void) {
    camera_change("world");
    camera_change("camera");
    shutter_change();
    render_and_light_changes();
    refused();
    built_then_changed();
    return tl_finish("test_api_edit");
}
