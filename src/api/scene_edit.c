/* scene_edit: changes after load. The scene keeps its render, camera and lights as the loader
   read them (base) and with the changes the setters made since (pending); hz_scene_update
   reads both through the loader's own readers (scene_load_view), so a changed value means
   what it would in a file, compares them, refuses a change outside what may change, and
   applies the rest, rebuilding only what the change reaches (haze.h, "changes after load"). */
#include <jansson.h>
#include <stddef.h>
#include <string.h>
#include "accel.h"
#include "api.h"
#include "builder.h"
#include "film.h"
#include "light.h"
#include "mem.h"
#include "scene_edit.h"
#include "surface.h"
#include "volume.h"

typedef struct scene_edit {
    json_t *base;    /* {"render", "camera", "lights"} as the scene now is */
    json_t *pending; /* the same with the changes set since */
} scene_edit;

static const char *const PARTS[] = {"render", "camera", "lights"};

hz_status edit_init(hz_scene *s, const json_t *root, hz_error *err) {
    edit_free(s);
    scene_edit *e = mem_calloc(1, sizeof *e);
    json_t *base = json_object();
    int ok = e && base;
    for (int i = 0; ok && i < 3; ++i) {
        json_t *v = json_object_get(root, PARTS[i]);
        if (v) ok = json_object_set_new(base, PARTS[i], json_deep_copy(v)) == 0;
    }
    json_t *pending = ok ? json_deep_copy(base) : NULL;
    if (!pending) {
        json_decref(base);
        mem_free(e);
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory", s->path);
        return HZ_ERR_NOMEM;
    }
    e->base = base;
    e->pending = pending;
    s->edit = e;
    return HZ_OK;
}

void edit_free(hz_scene *s) {
    if (!s->edit) return;
    json_decref(s->edit->base);
    json_decref(s->edit->pending);
    mem_free(s->edit);
    s->edit = NULL;
}

json_t *edit_node(hz_scene *s, hz_kind kind, int index) {
    if (!s->edit) return NULL;
    json_t *p = s->edit->pending;
    if (kind == HZ_KIND_RENDER) {
        json_t *r = json_object_get(p, "render");
        if (!r && json_object_set_new(p, "render", json_object()) == 0) r = json_object_get(p, "render");
        return json_is_object(r) ? r : NULL;
    }
    if (kind == HZ_KIND_CAMERA) return json_object_get(p, "camera");
    if (kind == HZ_KIND_LIGHT) return json_array_get(json_object_get(p, "lights"), (size_t)index);
    return NULL;
}

/* ---------------------------------------------------------------- what changed */

/* render_params fields by their keys; `ok`: may change after load. Fields missing here are
   caught by the masked comparison in render_changes, named generically. */
typedef struct field_key {
    const char *key;
    size_t offset, size;
    int ok;
} field_key;
#define RF(f, key, ok) {key, offsetof(render_params, f), sizeof(((render_params *)0)->f), ok}
static const field_key RENDER_KEYS[] = {
    RF(width, "width", 1),
    RF(height, "height", 1),
    RF(spp, "spp", 1),
    RF(max_depth, "max_depth", 1),
    RF(seed, "seed", 1),
    RF(threads, "threads", 1),
    RF(alpha, "alpha", 0),
    RF(alpha_estimator, "alpha_estimator", 0),
    RF(accel, "accel", 0),
    RF(grid_resolution, "grid_resolution", 0),
    RF(octree, "octree", 0),
    RF(aovs, "aovs", 0),
    RF(light_sampling, "light_sampling", 0),
    RF(volume_light_sampling, "volume_light_sampling", 0),
    RF(volume_light_resolution, "volume_light_resolution", 0),
    RF(equiangular, "equiangular", 0),
    RF(volume_sampling, "volume_sampling", 0),
    RF(vds_candidates, "vds_candidates", 0),
    RF(sampler, "sampler", 0),
    RF(transmittance, "transmittance", 0),
};
#undef RF

static int differs(const void *a, const void *b, size_t off, size_t size) {
    return memcmp((const char *)a + off, (const char *)b + off, size) != 0;
}

static hz_status cannot(const hz_scene *s, const char *place, hz_error *err) {
    hz_errorf(err, HZ_ERR_UNSUPPORTED, "%s: %s: cannot change after load (only the camera, render.width, height, spp, "
              "seed, threads, max_depth, output and the lights' radiance, irradiance and scale): make a new scene",
              s->path, place);
    return HZ_ERR_UNSUPPORTED;
}

/* Fails on a change of a render key that may not change. */
static hz_status render_changes(const hz_scene *s, const render_params *a, const render_params *b, hz_error *err) {
    for (size_t i = 0; i < sizeof RENDER_KEYS / sizeof RENDER_KEYS[0]; ++i) {
        const field_key *k = &RENDER_KEYS[i];
        if (!k->ok && differs(a, b, k->offset, k->size)) {
            char place[64];
            snprintf(place, sizeof place, "render.%s", k->key);
            return cannot(s, place, err);
        }
    }
    /* any field the table does not know: compared with the allowed ones masked */
    render_params x = *a, y = *b;
    for (size_t i = 0; i < sizeof RENDER_KEYS / sizeof RENDER_KEYS[0]; ++i)
        if (RENDER_KEYS[i].ok) memcpy((char *)&y + RENDER_KEYS[i].offset, (char *)&x + RENDER_KEYS[i].offset, RENDER_KEYS[i].size);
    y.output = x.output;
    if (memcmp(&x, &y, sizeof x) != 0) return cannot(s, "render", err);
    return HZ_OK;
}

/* Fails on a change of a light other than its intensity. */
static hz_status light_changes(const hz_scene *s, const hz_scene *a, const hz_scene *b, hz_error *err) {
    if (a->nlights != b->nlights) return cannot(s, "lights (their number)", err);
    for (int i = 0; i < a->nlights; ++i) {
        light x = a->lights[i], y = b->lights[i];
        char place[64];
        snprintf(place, sizeof place, "lights[%d]", i);
        if ((x.map == NULL) != (y.map == NULL) || (x.map && strcmp(x.map, y.map))) {
            snprintf(place, sizeof place, "lights[%d].map", i);
            return cannot(s, place, err);
        }
        y.map = x.map;
        y.radiance = x.radiance;
        y.irradiance = x.irradiance;
        y.scale = x.scale;
        if (memcmp(&x, &y, sizeof x) != 0) return cannot(s, place, err);
    }
    return HZ_OK;
}

/* ---------------------------------------------------------------- applying */

/* Rebuilds the aggregates that need it (all: after a shutter change; else the camera-space
   octrees) into new structs, and swaps them in only when every build succeeded. */
static hz_status rebuild_aggregates(hz_scene *s, int all, hz_error *err) {
    int n = s->naggregates;
    aggregate *fresh = mem_calloc((size_t)(n > 0 ? n : 1), sizeof *fresh);
    unsigned char *redo = mem_calloc((size_t)(n > 0 ? n : 1), 1);
    hz_status st = fresh && redo ? HZ_OK : HZ_ERR_NOMEM;
    if (st != HZ_OK) hz_errorf(err, st, "%s: out of memory rebuilding aggregates", s->path);
    for (int i = 0; st == HZ_OK && i < n; ++i) {
        redo[i] = all || s->aggregates[i].frame != NULL;
        if (redo[i]) st = scene_build_aggregate(s, i, api_build_threads(s), &fresh[i], err);
    }
    for (int i = 0; fresh && redo && i < n; ++i) {
        if (!redo[i]) continue;
        if (st == HZ_OK) {
            accel_free(&s->aggregates[i]);
            s->aggregates[i] = fresh[i];
        } else {
            accel_free(&fresh[i]);
        }
    }
    mem_free(fresh);
    mem_free(redo);
    return st;
}

/* Moving volumes over the shutter [t0, t1], as a load with that shutter sets them up. */
static void set_shutter(hz_scene *s, float t0, float t1) {
    for (int i = 0; i < s->nvolumes; ++i) {
        volume *v = &s->volumes[i];
        vol_set_shutter(v, t0, t1);
        if (v->density.vel) { /* its bounds follow the window: so does its largest value */
            float lo, hi;
            dens_range(&v->density, v->density.bounds, &lo, &hi);
            v->max_extinction = hi * v->density_scale;
        }
    }
}

/* The camera of b into s, and what follows it. On failure s keeps its camera. */
static hz_status apply_camera(hz_scene *s, const camera *to, hz_error *err) {
    camera was = s->cam;
    int shutter = was.shutter[0] != to->shutter[0] || was.shutter[1] != to->shutter[1];
    s->cam = *to;
    motion_prepare(&s->cam.xf);
    if (shutter) set_shutter(s, s->cam.shutter[0], s->cam.shutter[1]);
    hz_status st = rebuild_aggregates(s, shutter, err);
    int swapped = st == HZ_OK;
    struct surf_scene *surfaces = NULL;
    if (st == HZ_OK && shutter && s->nshapes > 0) { /* Embree's motion maps the shutter to [0, 1] */
        st = surf_build(&surfaces, s, err);
        if (st != HZ_OK) {
            surf_free(surfaces);
            surfaces = NULL;
        }
    }
    if (st != HZ_OK) { /* back to the old camera, and its aggregates where they were rebuilt */
        s->cam = was;
        if (shutter) set_shutter(s, was.shutter[0], was.shutter[1]);
        hz_error ignored;
        if (swapped) rebuild_aggregates(s, shutter, &ignored);
        return st;
    }
    if (surfaces) {
        surf_free(s->surfaces);
        s->surfaces = surfaces;
    }
    return HZ_OK;
}

static int same3(vec3 a, vec3 b) { return a.x == b.x && a.y == b.y && a.z == b.z; }

static hz_status update(hz_scene *s, hz_error *err) {
    scene_edit *e = s->edit;
    if (!e || !s->film) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: hz_scene_update: the scene is not committed yet (hz_scene_commit)",
                  s->path ? s->path : "scene");
        return HZ_ERR_INVALID;
    }
    hz_scene a, b;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    a.dir = b.dir = s->dir; /* borrowed: relative paths as the load took them */
    a.frame = b.frame = s->frame; /* and frame patterns filled as it filled them */
    hz_status st = HZ_OK;
    const hz_error *f = build_failure(s);
    if (f && f->code != HZ_OK) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: hz_scene_update: an earlier call failed: %s", s->path, f->message);
        st = HZ_ERR_INVALID;
    }
    if (st == HZ_OK) st = scene_load_view(&a, e->base, s->path, err);
    if (st == HZ_OK) st = scene_load_view(&b, e->pending, s->path, err);
    if (st == HZ_OK) st = render_changes(s, &a.render, &b.render, err);
    if (st == HZ_OK) st = light_changes(s, &a, &b, err);
    /* the fallible steps first: a new film, the camera's rebuilds, the maps */
    film *nf = NULL;
    int resized = a.render.width != b.render.width || a.render.height != b.render.height;
    if (st == HZ_OK && resized) {
        st = api_film_create(s, b.render.width, b.render.height, &nf, err);
    }
    char *output = NULL;
    int new_output = a.render.output && b.render.output && strcmp(a.render.output, b.render.output);
    if (st == HZ_OK && new_output && !(output = mem_strdup(b.render.output))) {
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory", s->path);
        st = HZ_ERR_NOMEM;
    }
    int camera = memcmp(&a.cam, &b.cam, sizeof a.cam) != 0;
    if (st == HZ_OK && camera) st = apply_camera(s, &b.cam, err);
    int lights = 0, maps = 0;
    for (int i = 0; st == HZ_OK && i < s->nlights; ++i) {
        light *l = &s->lights[i];
        const light *x = &a.lights[i], *y = &b.lights[i];
        if (same3(x->radiance, y->radiance) && same3(x->irradiance, y->irradiance) && x->scale == y->scale) continue;
        lights = 1;
        maps |= l->map && x->scale != y->scale;
        l->radiance = y->radiance;
        l->irradiance = y->irradiance;
        l->scale = y->scale;
    }
    if (st == HZ_OK && maps && (st = light_prepare(s, err)) != HZ_OK) {
        /* the map as it was */
        for (int i = 0; i < s->nlights; ++i) s->lights[i].scale = a.lights[i].scale;
        hz_error ignored;
        light_prepare(s, &ignored);
    }
    if (st == HZ_OK) {
        const render_params *x = &a.render, *y = &b.render;
        render_params *r = &s->render;
        if (resized) {
            film_free(s->film);
            s->film = nf;
            nf = NULL;
            r->width = y->width;
            r->height = y->height;
            s->film_resumed = 0;
        }
        if (x->spp != y->spp) r->spp = y->spp;
        if (x->seed != y->seed) {
            r->seed = y->seed;
            s->film_resumed = 0; /* a checkpoint's samples are of the old seed */
        }
        if (x->threads != y->threads) r->threads = y->threads;
        if (x->max_depth != y->max_depth) r->max_depth = y->max_depth;
        if (output) {
            mem_free(r->output);
            r->output = output;
            output = NULL;
        }
        if (lights || (camera && (a.cam.shutter[0] != b.cam.shutter[0] || a.cam.shutter[1] != b.cam.shutter[1])))
            light_prepare_selection(s, s->naggregates > 0 ? s->aggregates[0].bounds : box_empty());
    }
    film_free(nf);
    mem_free(output);
    a.dir = b.dir = NULL;
    scene_free_contents(&a);
    scene_free_contents(&b);
    return st;
}

/* After an update the scene is as the pending document says (st HZ_OK) or as it was: the
   documents follow, and the changes that failed are dropped. */
static void follow(hz_scene *s, hz_status st) {
    scene_edit *e = s->edit;
    if (!e) return;
    json_t *keep = json_deep_copy(st == HZ_OK ? e->pending : e->base);
    if (!keep) return; /* out of memory: both stay; the next update compares them again */
    json_t **dst = st == HZ_OK ? &e->base : &e->pending;
    json_decref(*dst);
    *dst = keep;
}

hz_status hz_scene_update(hz_scene *s, hz_error *err) {
    API_ERR(err);
    if (!s) return ctx_failf(NULL, err, HZ_ERR_INVALID, "hz_scene_update: the scene is NULL");
    CTX_ENTER(s->ctx);
    hz_status st = update(s, err);
    follow(s, st);
    if (st != HZ_OK) build_clear_failure(s); /* the failed changes are dropped with it */
    CTX_LEAVE();
    return ctx_fail(s->ctx, st, err);
}
