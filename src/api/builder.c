/* builder: scenes built by calls, in the manner of Open VKL (new, set, commit). The setters
   fill a JSON document of the scene format, keyed by its own names, and hz_scene_commit hands
   the document to the loader (scene_load.c), so that a built scene is the JSON scene with
   those keys, bit for bit, and a bad value fails with the message a file would give. The
   handles made here (hz_object_new, hz_scene_object) also serve changes after load, on the
   documents of scene_edit.c. */
#include <jansson.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "api.h"
#include "builder.h"
#include "clock.h"
#include "mem.h"
#include "scene_edit.h"

#define OBJ_LIVE 0x6f626a31u /* "obj1" */
#define OBJ_DEAD 0x64656164u /* "dead": released */

struct hz_object {
    uint32_t magic;            /* OBJ_LIVE, or OBJ_DEAD once released */
    hz_scene *scene;
    hz_kind kind;
    int index;                 /* lights, shapes, volumes: the element; render, camera: 0 */
    char name[HZ_NAME_MAX];    /* materials, aggregates: the member's name */
    struct hz_object *next;    /* every handle of the scene, for hz_scene_free */
};

typedef struct scene_build {
    json_t *doc;               /* the document being built; NULL once committed, or for a
                                  scene that was loaded (only handles for changes then) */
    char *name, *dir;          /* for messages and relative paths (owned) */
    int committed;             /* hz_scene_commit succeeded (a loaded scene: 1) */
    int has_render, has_camera;
    hz_object *objects;        /* every handle made */
    hz_density_callbacks *callbacks; /* per volume index (size 0: none) */
    size_t ncallbacks;
    hz_error failure;          /* the first setter failure since commit or update */
} scene_build;

static const char *const KIND_KEYS[] = {"render", "camera", "lights", "materials", "shapes", "aggregates", "volumes"};
static const char *const KIND_NAMES[] = {"render", "camera", "light", "material", "shape", "aggregate", "volume"};

static int kind_ok(hz_kind k) { return (unsigned)k <= HZ_KIND_VOLUME; }

/* The object's place in the scene format: render, camera, lights[2], materials.glass. */
static void where(const hz_object *o, char *buf, size_t cap) {
    switch (o->kind) {
    case HZ_KIND_RENDER:
    case HZ_KIND_CAMERA: snprintf(buf, cap, "%s", KIND_KEYS[o->kind]); break;
    case HZ_KIND_MATERIAL:
    case HZ_KIND_AGGREGATE: snprintf(buf, cap, "%s.%s", KIND_KEYS[o->kind], o->name); break;
    default: snprintf(buf, cap, "%s[%d]", KIND_KEYS[o->kind], o->index); break;
    }
}

static const char *scene_name(const hz_scene *s) {
    return s->build && s->build->name ? s->build->name : s->path ? s->path : "scene";
}

/* Records a setter's failure: on the context, and as the build's first failure. */
static hz_status obj_fail(const hz_object *o, const char *call, const char *key, hz_status st, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 5, 6)))
#endif
    ;
static hz_status obj_fail(const hz_object *o, const char *call, const char *key, hz_status st, const char *fmt, ...) {
    char msg[600], place[160];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    where(o, place, sizeof place);
    hz_error e;
    hz_errorf(&e, st, "%s: %s: %s(\"%s\"): %s", scene_name(o->scene), place, call, key ? key : "", msg);
    scene_build *b = o->scene->build;
    if (b && b->failure.code == HZ_OK) b->failure = e;
    return ctx_fail(o->scene->ctx, st, &e);
}

/* A handle the caller may use: not NULL, not released. Released handles still point at
   their scene (handles live until hz_scene_free), so the message can go to its context. */
static hz_status check_handle(const hz_object *o, const char *call) {
    if (!o) return ctx_failf(NULL, NULL, HZ_ERR_INVALID, "%s: the object is NULL", call);
    if (o->magic == OBJ_DEAD) {
        char place[160];
        where(o, place, sizeof place);
        hz_error e;
        hz_errorf(&e, HZ_ERR_INVALID, "%s: %s: %s: object used after hz_object_release", scene_name(o->scene), place,
                  call);
        return ctx_fail(o->scene->ctx, HZ_ERR_INVALID, &e);
    }
    if (o->magic != OBJ_LIVE) return ctx_failf(NULL, NULL, HZ_ERR_INVALID, "%s: not an hz_object (freed or never made)", call);
    return HZ_OK;
}

static scene_build *build_of(hz_scene *s) {
    if (s->build) return s->build;
    scene_build *b = mem_calloc(1, sizeof *b);
    if (b) b->committed = 1; /* a loaded scene: handles for changes only */
    s->build = b;
    return b;
}

static hz_status new_handle(hz_scene *s, hz_kind kind, int index, const char *name, hz_object **out,
                            hz_error *err) {
    hz_object *o = mem_calloc(1, sizeof *o);
    if (!o) {
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory making an object", scene_name(s));
        return HZ_ERR_NOMEM;
    }
    o->magic = OBJ_LIVE;
    o->scene = s;
    o->kind = kind;
    o->index = index;
    if (name) snprintf(o->name, sizeof o->name, "%s", name);
    o->next = s->build->objects;
    s->build->objects = o;
    *out = o;
    return HZ_OK;
}

/* ---------------------------------------------------------------- scenes and objects */

hz_status hz_scene_new(hz_context *ctx, const char *base_dir, const char *name, hz_scene **out, hz_error *err) {
    API_ERR(err);
    if (!out) return ctx_failf(ctx, err, HZ_ERR_INVALID, "hz_scene_new: out is NULL");
    hz_scene *s;
    hz_status st = api_scene_new(ctx, &s, err);
    if (st != HZ_OK) {
        *out = NULL;
        return ctx_fail(ctx, st, err);
    }
    CTX_ENTER(s->ctx);
    scene_build *b = mem_calloc(1, sizeof *b);
    s->build = b;
    if (b) {
        b->name = mem_strdup(name ? name : "built");
        b->dir = mem_strdup(base_dir && *base_dir ? base_dir : ".");
        b->doc = json_pack("{s:s}", "format", "haze-1");
    }
    CTX_LEAVE();
    if (!b || !b->name || !b->dir || !b->doc) {
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory making a scene", name ? name : "built");
        ctx_fail(s->ctx, HZ_ERR_NOMEM, err);
        hz_scene_free(s);
        *out = NULL;
        return HZ_ERR_NOMEM;
    }
    *out = s;
    return HZ_OK;
}

/* The document's container of a kind: an object or an array, made on first use. */
static json_t *container(json_t *doc, hz_kind kind) {
    const char *key = KIND_KEYS[kind];
    json_t *c = json_object_get(doc, key);
    if (c) return c;
    int array = kind == HZ_KIND_LIGHT || kind == HZ_KIND_SHAPE || kind == HZ_KIND_VOLUME;
    c = array ? json_array() : json_object();
    if (!c || json_object_set_new(doc, key, c) != 0) return NULL;
    return c;
}

static hz_status object_new(hz_scene *s, hz_kind kind, const char *name, hz_object **out, hz_error *err) {
    scene_build *b = s->build;
    const char *what = kind_ok(kind) ? KIND_NAMES[kind] : "?";
    if (!kind_ok(kind)) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: hz_object_new: unknown kind %d", scene_name(s), (int)kind);
        return HZ_ERR_INVALID;
    }
    if (!b || !b->doc) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: hz_object_new: the scene %s: objects are made before hz_scene_commit",
                  scene_name(s), b && b->committed && b->doc == NULL && b->name ? "is committed" : "was loaded, not built");
        return HZ_ERR_INVALID;
    }
    int named = kind == HZ_KIND_MATERIAL || kind == HZ_KIND_AGGREGATE;
    int may_name = named || kind == HZ_KIND_LIGHT || kind == HZ_KIND_VOLUME;
    if (name && !may_name) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: hz_object_new: a %s has no name (give NULL)", scene_name(s), what);
        return HZ_ERR_INVALID;
    }
    if (named && (!name || !*name)) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: hz_object_new: a %s needs a name", scene_name(s), what);
        return HZ_ERR_INVALID;
    }
    if (name && strlen(name) >= HZ_NAME_MAX) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: hz_object_new: name \"%.40s...\" is too long (at most %d characters)",
                  scene_name(s), name, HZ_NAME_MAX - 1);
        return HZ_ERR_INVALID;
    }
    if ((kind == HZ_KIND_RENDER && b->has_render) || (kind == HZ_KIND_CAMERA && b->has_camera)) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: hz_object_new: the scene has a %s already (one per scene)", scene_name(s),
                  what);
        return HZ_ERR_INVALID;
    }
    /* render and camera: the container is the object itself */
    json_t *c = container(b->doc, kind);
    int index = 0, ok = c != NULL;
    if (ok && named) {
        if (json_object_get(c, name)) {
            hz_errorf(err, HZ_ERR_INVALID, "%s: hz_object_new: %s \"%s\" exists already", scene_name(s), what, name);
            return HZ_ERR_INVALID;
        }
        ok = json_object_set_new(c, name, json_object()) == 0;
    } else if (ok && json_is_array(c)) {
        json_t *o = json_object();
        index = (int)json_array_size(c);
        ok = o && json_array_append_new(c, o) == 0;
        if (ok && name) ok = json_object_set_new(o, "name", json_string(name)) == 0;
    }
    if (!ok) {
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory making a %s", scene_name(s), what);
        return HZ_ERR_NOMEM;
    }
    if (kind == HZ_KIND_RENDER) b->has_render = 1;
    if (kind == HZ_KIND_CAMERA) b->has_camera = 1;
    return new_handle(s, kind, index, named ? name : NULL, out, err);
}

hz_status hz_object_new(hz_scene *s, hz_kind kind, const char *name, hz_object **out, hz_error *err) {
    API_ERR(err);
    if (!out) return ctx_failf(s ? s->ctx : NULL, err, HZ_ERR_INVALID, "hz_object_new: out is NULL");
    *out = NULL;
    if (!s) return ctx_failf(NULL, err, HZ_ERR_INVALID, "hz_object_new: the scene is NULL");
    CTX_ENTER(s->ctx);
    hz_status st = object_new(s, kind, name, out, err);
    CTX_LEAVE();
    return ctx_fail(s->ctx, st, err);
}

void hz_object_release(hz_object *o) {
    if (o && o->magic == OBJ_LIVE) o->magic = OBJ_DEAD;
}

hz_status hz_scene_object(hz_scene *s, hz_kind kind, int index, hz_object **out, hz_error *err) {
    API_ERR(err);
    if (!out) return ctx_failf(s ? s->ctx : NULL, err, HZ_ERR_INVALID, "hz_scene_object: out is NULL");
    *out = NULL;
    if (!s) return ctx_failf(NULL, err, HZ_ERR_INVALID, "hz_scene_object: the scene is NULL");
    hz_status st = HZ_OK;
    if (!s->edit || (s->build && !s->build->committed)) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: hz_scene_object: the scene is not committed yet (use the handles of "
                  "hz_object_new)", scene_name(s));
        st = HZ_ERR_INVALID;
    } else if (kind != HZ_KIND_RENDER && kind != HZ_KIND_CAMERA && kind != HZ_KIND_LIGHT) {
        hz_errorf(err, HZ_ERR_UNSUPPORTED, "%s: hz_scene_object: only the render, the camera and the lights can "
                  "change after load, not a %s", scene_name(s), kind_ok(kind) ? KIND_NAMES[kind] : "?");
        st = HZ_ERR_UNSUPPORTED;
    } else if (kind == HZ_KIND_LIGHT ? index < 0 || index >= s->nlights : index != 0) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: hz_scene_object: no %s %d (the scene has %d)", scene_name(s),
                  KIND_NAMES[kind], index, kind == HZ_KIND_LIGHT ? s->nlights : 1);
        st = HZ_ERR_INVALID;
    }
    if (st == HZ_OK) {
        CTX_ENTER(s->ctx);
        if (!build_of(s)) {
            hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory making an object", scene_name(s));
            st = HZ_ERR_NOMEM;
        } else {
            st = new_handle(s, kind, index, NULL, out, err);
        }
        CTX_LEAVE();
    }
    return ctx_fail(s->ctx, st, err);
}

/* ---------------------------------------------------------------- setters */

/* The JSON object a handle stands for: in the document being built, or after commit (and in
   a loaded scene) in the pending changes. */
static json_t *node_of(hz_object *o, const char *call, const char *key, hz_status *st) {
    hz_scene *s = o->scene;
    scene_build *b = s->build;
    if (b && b->doc) {
        json_t *c = json_object_get(b->doc, KIND_KEYS[o->kind]);
        json_t *n = o->kind == HZ_KIND_MATERIAL || o->kind == HZ_KIND_AGGREGATE ? json_object_get(c, o->name)
                    : json_is_array(c) ? json_array_get(c, (size_t)o->index)
                                       : c;
        if (n) return n;
        *st = obj_fail(o, call, key, HZ_ERR_INTERNAL, "the object is missing from the document");
        return NULL;
    }
    json_t *n = o->kind == HZ_KIND_RENDER || o->kind == HZ_KIND_CAMERA || o->kind == HZ_KIND_LIGHT
                    ? edit_node(s, o->kind, o->index)
                    : NULL;
    if (n) return n;
    *st = obj_fail(o, call, key, HZ_ERR_UNSUPPORTED,
                   "a %s cannot change after load (only the render, the camera and the lights: make a new scene)",
                   KIND_NAMES[o->kind]);
    return NULL;
}

/* One step of a key path: a name, or an index into an array. */
typedef struct step {
    int is_index;
    size_t index;
    char name[64];
} step;
#define MAX_STEPS 16

/* "a.b[2].c" into steps; 0 with *why on a malformed path. */
static int parse_path(const char *key, step *steps, int *n, const char **why) {
    *n = 0;
    const char *p = key;
    if (!*p) return *why = "the key is empty", 0;
    for (;;) {
        if (*n == MAX_STEPS) return *why = "more than 16 steps", 0;
        step *st = &steps[(*n)++];
        size_t len = strcspn(p, ".[]");
        if (len == 0) return *why = "a name is empty", 0;
        if (len >= sizeof st->name) return *why = "a name is too long", 0;
        st->is_index = 0;
        memcpy(st->name, p, len);
        st->name[len] = '\0';
        p += len;
        while (*p == '[') {
            char *end;
            if (!(p[1] >= '0' && p[1] <= '9')) return *why = "an index must be a number in [ ]", 0;
            unsigned long long i = strtoull(p + 1, &end, 10);
            if (*end != ']' || i > 1000000000ull) return *why = "an index must be a number in [ ]", 0;
            if (*n == MAX_STEPS) return *why = "more than 16 steps", 0;
            step *ix = &steps[(*n)++];
            ix->is_index = 1;
            ix->index = (size_t)i;
            ix->name[0] = '\0';
            p = end + 1;
        }
        if (!*p) return 1;
        if (*p != '.') return *why = "expected '.' or '[' after a name", 0;
        ++p;
    }
}

/* Puts value (a new reference, consumed; NULL: out of memory making it) at key under the
   object's node; remove: takes the key away instead (value NULL). */
static hz_status put_or_remove(hz_object *o, const char *call, const char *key, json_t *value, int remove) {
    hz_status st = check_handle(o, call);
    if (st != HZ_OK) {
        json_decref(value);
        return st;
    }
    if (!key) {
        json_decref(value);
        return obj_fail(o, call, key, HZ_ERR_INVALID, "the key is NULL");
    }
    step steps[MAX_STEPS];
    int n;
    const char *why = NULL;
    if (!parse_path(key, steps, &n, &why)) {
        json_decref(value);
        return obj_fail(o, call, key, HZ_ERR_INVALID, "malformed key: %s", why);
    }
    json_t *node = node_of(o, call, key, &st);
    if (!node) {
        json_decref(value);
        return st;
    }
    if (!value && !remove) return obj_fail(o, call, key, HZ_ERR_NOMEM, "out of memory");
    for (int i = 0; i < n; ++i) {
        const step *sp = &steps[i];
        int last = i == n - 1;
        json_t *child = sp->is_index ? json_array_get(node, sp->index) : json_object_get(node, sp->name);
        size_t size = sp->is_index ? json_array_size(node) : 0;
        if (sp->is_index && sp->index > size) {
            json_decref(value);
            return obj_fail(o, call, key, HZ_ERR_INVALID, "index %zu is past the end (the array has %zu elements)",
                            sp->index, size);
        }
        if (last) {
            int rc;
            if (remove)
                rc = child ? (sp->is_index ? json_array_remove(node, sp->index) : json_object_del(node, sp->name)) : 0;
            else if (sp->is_index)
                rc = child ? json_array_set_new(node, sp->index, value) : json_array_append_new(node, value);
            else
                rc = json_object_set_new(node, sp->name, value);
            return rc == 0 ? HZ_OK : obj_fail(o, call, key, HZ_ERR_NOMEM, "out of memory");
        }
        int want_array = steps[i + 1].is_index;
        if (!child) {
            if (remove) return HZ_OK; /* nothing there to take away */
            child = want_array ? json_array() : json_object();
            int rc = !child ? -1 : sp->is_index ? json_array_append_new(node, child) : json_object_set_new(node, sp->name, child);
            if (rc != 0) {
                json_decref(value);
                return obj_fail(o, call, key, HZ_ERR_NOMEM, "out of memory");
            }
        } else if (want_array ? !json_is_array(child) : !json_is_object(child)) {
            json_decref(value);
            char upto[256];
            size_t len = 0;
            upto[0] = '\0';
            for (int k = 0; k <= i && len < sizeof upto; ++k) {
                if (steps[k].is_index)
                    len += (size_t)snprintf(upto + len, sizeof upto - len, "[%zu]", steps[k].index);
                else
                    len += (size_t)snprintf(upto + len, sizeof upto - len, k ? ".%s" : "%s", steps[k].name);
            }
            return obj_fail(o, call, key, HZ_ERR_INVALID, "%s holds %s, not %s (unset it first)", upto,
                            scene_json_kind(child), want_array ? "an array" : "an object");
        }
        node = child;
    }
    return HZ_OK;
}

static hz_status put(hz_object *o, const char *call, const char *key, json_t *value) {
    return put_or_remove(o, call, key, value, 0);
}

/* JSON has no NaN or infinity: such a value cannot be set (the document's memory is
   jansson's, outside the context's account). */
static int all_finite(const double *v, size_t n) {
    for (size_t i = 0; i < n; ++i)
        if (!isfinite(v[i])) return 0;
    return 1;
}

hz_status hz_set_float(hz_object *o, const char *key, double v) {
    hz_status st = check_handle(o, "hz_set_float");
    if (st != HZ_OK) return st;
    if (!isfinite(v)) return obj_fail(o, "hz_set_float", key, HZ_ERR_INVALID, "%g is not a finite number", v);
    return put(o, "hz_set_float", key, json_real(v));
}

hz_status hz_set_int(hz_object *o, const char *key, int64_t v) {
    hz_status st = check_handle(o, "hz_set_int");
    return st != HZ_OK ? st : put(o, "hz_set_int", key, json_integer((json_int_t)v));
}

hz_status hz_set_bool(hz_object *o, const char *key, int v) {
    hz_status st = check_handle(o, "hz_set_bool");
    return st != HZ_OK ? st : put(o, "hz_set_bool", key, json_boolean(v));
}

hz_status hz_set_string(hz_object *o, const char *key, const char *v) {
    hz_status st = check_handle(o, "hz_set_string");
    if (st != HZ_OK) return st;
    if (!v) return obj_fail(o, "hz_set_string", key, HZ_ERR_INVALID, "the value is NULL");
    json_t *j = json_string(v);
    if (!j) return obj_fail(o, "hz_set_string", key, HZ_ERR_INVALID, "the value is not UTF-8");
    return put(o, "hz_set_string", key, j);
}

hz_status hz_set_vec3(hz_object *o, const char *key, double x, double y, double z) {
    hz_status st = check_handle(o, "hz_set_vec3");
    if (st != HZ_OK) return st;
    double v[3] = {x, y, z};
    if (!all_finite(v, 3)) return obj_fail(o, "hz_set_vec3", key, HZ_ERR_INVALID, "[%g, %g, %g] is not finite", x, y, z);
    return put(o, "hz_set_vec3", key, json_pack("[fff]", x, y, z));
}

/* n floats as a JSON array; *bad: the first that is not finite (n when all are). */
static json_t *float_array(const float *v, size_t n, size_t *bad) {
    *bad = n;
    for (size_t i = 0; i < n; ++i)
        if (!isfinite(v[i])) {
            *bad = i;
            return NULL;
        }
    json_t *a = json_array();
    for (size_t i = 0; a && i < n; ++i)
        if (json_array_append_new(a, json_real(v[i])) != 0) {
            json_decref(a);
            return NULL;
        }
    return a;
}

static hz_status put_floats(hz_object *o, const char *call, const char *key, const float *v, size_t n) {
    size_t bad;
    json_t *a = float_array(v, n, &bad);
    if (bad < n) return obj_fail(o, call, key, HZ_ERR_INVALID, "value %zu (%g) is not finite", bad, (double)v[bad]);
    return put(o, call, key, a);
}

hz_status hz_set_floats(hz_object *o, const char *key, const float *v, size_t n) {
    hz_status st = check_handle(o, "hz_set_floats");
    if (st != HZ_OK) return st;
    if (!v && n) return obj_fail(o, "hz_set_floats", key, HZ_ERR_INVALID, "the values are NULL");
    return put_floats(o, "hz_set_floats", key, v, n);
}

hz_status hz_set_matrix(hz_object *o, const char *key, const float m[16]) {
    hz_status st = check_handle(o, "hz_set_matrix");
    if (st != HZ_OK) return st;
    if (!m) return obj_fail(o, "hz_set_matrix", key, HZ_ERR_INVALID, "the matrix is NULL");
    return put_floats(o, "hz_set_matrix", key, m, 16);
}

hz_status hz_set_box(hz_object *o, const char *key, const float lo[3], const float hi[3]) {
    hz_status st = check_handle(o, "hz_set_box");
    if (st != HZ_OK) return st;
    if (!lo || !hi) return obj_fail(o, "hz_set_box", key, HZ_ERR_INVALID, "a corner is NULL");
    double v[6] = {lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]};
    if (!all_finite(v, 6)) return obj_fail(o, "hz_set_box", key, HZ_ERR_INVALID, "a corner is not finite");
    return put(o, "hz_set_box", key, json_pack("[[fff][fff]]", v[0], v[1], v[2], v[3], v[4], v[5]));
}

hz_status hz_set_strings(hz_object *o, const char *key, const char *const *v, size_t n) {
    hz_status st = check_handle(o, "hz_set_strings");
    if (st != HZ_OK) return st;
    if (!v && n) return obj_fail(o, "hz_set_strings", key, HZ_ERR_INVALID, "the strings are NULL");
    json_t *a = json_array();
    for (size_t i = 0; a && i < n; ++i) {
        json_t *e = v[i] ? json_string(v[i]) : NULL;
        if (!e) {
            json_decref(a);
            return obj_fail(o, "hz_set_strings", key, HZ_ERR_INVALID, "string %zu is NULL or not UTF-8", i);
        }
        json_array_append_new(a, e);
    }
    return put(o, "hz_set_strings", key, a);
}

hz_status hz_set_json(hz_object *o, const char *key, const char *text) {
    hz_status st = check_handle(o, "hz_set_json");
    if (st != HZ_OK) return st;
    if (!text) return obj_fail(o, "hz_set_json", key, HZ_ERR_INVALID, "the text is NULL");
    json_error_t jerr;
    json_t *v = json_loads(text, JSON_DECODE_ANY | JSON_REJECT_DUPLICATES, &jerr);
    if (!v) return obj_fail(o, "hz_set_json", key, HZ_ERR_PARSE, "%d:%d: %s", jerr.line, jerr.column, jerr.text);
    return put(o, "hz_set_json", key, v);
}

hz_status hz_unset(hz_object *o, const char *key) { return put_or_remove(o, "hz_unset", key, NULL, 1); }

hz_status hz_set_density_callbacks(hz_object *o, const hz_density_callbacks *cb) {
    static const char call[] = "hz_set_density_callbacks";
    hz_status st = check_handle(o, call);
    if (st != HZ_OK) return st;
    hz_error e;
    if (!cb) return obj_fail(o, call, "density", HZ_ERR_INVALID, "the callbacks are NULL");
    if (ctx_check_size("hz_density_callbacks", cb->size, sizeof *cb, &e) != HZ_OK)
        return obj_fail(o, call, "density", HZ_ERR_INVALID, "%s", e.message);
    if (o->kind != HZ_KIND_VOLUME) return obj_fail(o, call, "density", HZ_ERR_INVALID, "only a volume has a density");
    if (!cb->value || !cb->range)
        return obj_fail(o, call, "density", HZ_ERR_INVALID, "both value and range are required");
    scene_build *b = o->scene->build;
    if (!b || !b->doc) return obj_fail(o, call, "density", HZ_ERR_UNSUPPORTED, "a volume cannot change after commit");
    if ((size_t)o->index >= b->ncallbacks) {
        size_t n = (size_t)o->index + 1;
        CTX_ENTER(o->scene->ctx);
        hz_density_callbacks *p = mem_realloc(b->callbacks, n * sizeof *p);
        CTX_LEAVE();
        if (!p) return obj_fail(o, call, "density", HZ_ERR_NOMEM, "out of memory");
        memset(p + b->ncallbacks, 0, (n - b->ncallbacks) * sizeof *p);
        b->callbacks = p;
        b->ncallbacks = n;
    }
    double bv[6] = {cb->bounds_lo[0], cb->bounds_lo[1], cb->bounds_lo[2],
                    cb->bounds_hi[0], cb->bounds_hi[1], cb->bounds_hi[2]};
    if (!all_finite(bv, 6)) return obj_fail(o, call, "density", HZ_ERR_INVALID, "the bounds are not finite");
    json_t *d = json_pack("{s:s,s:[[fff][fff]]}", "type", "callback", "bounds", bv[0], bv[1], bv[2], bv[3], bv[4], bv[5]);
    st = put(o, call, "density", d);
    if (st == HZ_OK) b->callbacks[o->index] = *cb;
    return st;
}

/* ---------------------------------------------------------------- commit */

const hz_error *build_failure(const hz_scene *s) { return s->build ? &s->build->failure : NULL; }
void build_clear_failure(hz_scene *s) {
    if (s->build) memset(&s->build->failure, 0, sizeof s->build->failure);
}

static hz_status commit(hz_scene *s, const hz_overrides *ov, hz_error *err) {
    scene_build *b = s->build;
    if (!b || !b->doc) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: hz_scene_commit: the scene %s", scene_name(s),
                  b && b->name ? "is committed already" : "was loaded, not built: it needs no commit");
        return HZ_ERR_INVALID;
    }
    if (b->failure.code != HZ_OK) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: hz_scene_commit: an earlier call failed: %s", scene_name(s),
                  b->failure.message);
        return HZ_ERR_INVALID;
    }
    /* per volume its callbacks, where it has them: pointers into b->callbacks */
    size_t nv = json_array_size(json_object_get(b->doc, "volumes"));
    const hz_density_callbacks **cbs = mem_calloc(nv ? nv : 1, sizeof *cbs);
    if (!cbs) {
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory", scene_name(s));
        return HZ_ERR_NOMEM;
    }
    for (size_t i = 0; i < nv && i < b->ncallbacks; ++i)
        if (b->callbacks[i].value) cbs[i] = &b->callbacks[i];
    scene_source src;
    memset(&src, 0, sizeof src);
    src.root = b->doc;
    src.name = b->name;
    src.dir = b->dir;
    src.callbacks = cbs;
    src.ncallbacks = nv;
    double t0 = now_seconds();
    hz_status st = scene_load_source(s, &src, err);
    s->load_seconds = now_seconds() - t0;
    mem_free(cbs);
    if (st == HZ_OK) st = edit_init(s, b->doc, err);
    if (st == HZ_OK) st = api_scene_finish(s, ov, err);
    if (st != HZ_OK) {
        api_scene_clear(s); /* as before the commit: the document stays, to be fixed */
        return st;
    }
    json_decref(b->doc); /* the scene holds it all now; what may change is in s->edit */
    b->doc = NULL;
    b->committed = 1;
    return HZ_OK;
}

hz_status hz_scene_commit(hz_scene *s, const hz_overrides *ov, hz_error *err) {
    API_ERR(err);
    if (!s) return ctx_failf(NULL, err, HZ_ERR_INVALID, "hz_scene_commit: the scene is NULL");
    CTX_ENTER(s->ctx);
    hz_status st = commit(s, ov, err);
    CTX_LEAVE();
    return ctx_fail(s->ctx, st, err);
}

void build_free(hz_scene *s) {
    scene_build *b = s->build;
    if (!b) return;
    for (hz_object *o = b->objects, *next; o; o = next) {
        next = o->next;
        o->magic = 0;
        mem_free(o);
    }
    json_decref(b->doc);
    mem_free(b->callbacks);
    mem_free(b->name);
    mem_free(b->dir);
    mem_free(b);
    s->build = NULL;
}
