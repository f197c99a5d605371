/* scene_load: reads a haze-1 scene file (jansson), validates every key against
   docs/scene-format.md and fills the in-memory scene; also CLI overrides and scene freeing. */
#include <ctype.h>
#include <errno.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <jansson.h>

#include "mem.h"
#include "scene.h"
#include "accel.h"
#include "camera.h"
#include "exrio.h"
#include "sampler.h"

#if defined(__GNUC__)
#define PRINTF_LIKE(f, a) __attribute__((format(printf, f, a)))
#else
#define PRINTF_LIKE(f, a)
#endif

/* ---------------------------------------------------------------------------------------
   Loading context: the scene being filled and the JSON path of the value being read
   --------------------------------------------------------------------------------------- */

typedef struct ctx {
    hz_scene *s;
    hz_error *err;
    const char *file;  /* the scene file as given, first in every message */
    char where[512];   /* JSON path, e.g. volumes[2].density.bounds[1][0] */
    size_t len;
    const scene_source *src; /* where the scene comes from (its density callbacks) */
    size_t volume;     /* index of the volume being read */
    int frame;         /* fills the frame patterns of paths; -1: none given */
    int framed;        /* the last path resolved was a pattern, filled for frame */
} ctx;

#define TRY(expr)                           \
    do {                                    \
        hz_status st_ = (expr);             \
        if (st_ != HZ_OK) return st_;       \
    } while (0)

/* Runs expr with the JSON path extended by .key or [index]; restores the path after. */
#define IN_KEY(c, key, expr)                \
    do {                                    \
        size_t mark_ = enter_key(c, key);   \
        hz_status st_ = (expr);             \
        leave(c, mark_);                    \
        if (st_ != HZ_OK) return st_;       \
    } while (0)
#define IN_INDEX(c, i, expr)                \
    do {                                    \
        size_t mark_ = enter_index(c, i);   \
        hz_status st_ = (expr);             \
        leave(c, mark_);                    \
        if (st_ != HZ_OK) return st_;       \
    } while (0)

static size_t enter(ctx *c, const char *fmt, ...) PRINTF_LIKE(2, 3);
static hz_status fail(ctx *c, hz_status code, const char *fmt, ...) PRINTF_LIKE(3, 4);
static hz_status bad(ctx *c, const char *fmt, ...) PRINTF_LIKE(2, 3);

static size_t enter(ctx *c, const char *fmt, ...) {
    size_t old = c->len;
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(c->where + c->len, sizeof c->where - c->len, fmt, ap);
    va_end(ap);
    if (n > 0) c->len += (size_t)n;
    if (c->len >= sizeof c->where) c->len = sizeof c->where - 1; /* truncated, still one line */
    return old;
}

static size_t enter_key(ctx *c, const char *key) { return c->len ? enter(c, ".%s", key) : enter(c, "%s", key); }
static size_t enter_index(ctx *c, size_t i) { return enter(c, "[%zu]", i); }

static void leave(ctx *c, size_t mark) {
    c->len = mark;
    c->where[mark] = '\0';
}

static hz_status vfail(ctx *c, hz_status code, const char *fmt, va_list ap) {
    char msg[768];
    vsnprintf(msg, sizeof msg, fmt, ap);
    if (c->len)
        hz_errorf(c->err, code, "%s: %s: %s", c->file, c->where, msg);
    else
        hz_errorf(c->err, code, "%s: %s", c->file, msg);
    return code;
}

/* Reports "<file>: <json path>: <message>" with the given status. */
static hz_status fail(ctx *c, hz_status code, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    hz_status st = vfail(c, code, fmt, ap);
    va_end(ap);
    return st;
}

/* The common case: the scene is invalid here. */
static hz_status bad(ctx *c, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    hz_status st = vfail(c, HZ_ERR_INVALID, fmt, ap);
    va_end(ap);
    return st;
}

static hz_status nomem(ctx *c) { return fail(c, HZ_ERR_NOMEM, "out of memory"); }

/* ---------------------------------------------------------------------------------------
   Reading plain values at the current path
   --------------------------------------------------------------------------------------- */

#define REQ 1 /* the key must be present */
#define OPT 0 /* absent means the default */

/* Allowed interval of a float: lo and hi, each inclusive unless *_open. */
typedef struct frange {
    float lo, hi;
    unsigned char lo_open, hi_open;
} frange;

static const frange ANY = {-FLT_MAX, FLT_MAX, 0, 0};
static const frange NONNEG = {0, FLT_MAX, 0, 0};
static const frange POSITIVE = {0, FLT_MAX, 1, 0};
static const frange UNIT = {0, 1, 0, 0};

const char *scene_json_kind(const json_t *v) {
    switch (json_typeof(v)) {
    case JSON_OBJECT: return "an object";
    case JSON_ARRAY: return "an array";
    case JSON_STRING: return "a string";
    case JSON_INTEGER:
    case JSON_REAL: return "a number";
    case JSON_TRUE:
    case JSON_FALSE: return "a boolean";
    case JSON_NULL: return "null";
    }
    return "an unknown value";
}
static const char *kind(const json_t *v) { return scene_json_kind(v); }

static hz_status check_range(ctx *c, float f, frange r) {
    if (r.lo_open ? !(f > r.lo) : !(f >= r.lo))
        return bad(c, "must be %s %g, got %g", r.lo_open ? ">" : ">=", r.lo, f);
    if (r.hi_open ? !(f < r.hi) : !(f <= r.hi))
        return bad(c, "must be %s %g, got %g", r.hi_open ? "<" : "<=", r.hi, f);
    return HZ_OK;
}

/* Any JSON number that is a finite 32-bit float within r. */
static hz_status read_number(ctx *c, const json_t *v, frange r, float *out) {
    if (!json_is_number(v)) return bad(c, "expected a number, got %s", kind(v));
    double d = json_number_value(v);
    if (!(fabs(d) <= FLT_MAX)) return bad(c, "must be a finite 32-bit float, got %g", d);
    float f = (float)d;
    TRY(check_range(c, f, r));
    *out = f;
    return HZ_OK;
}

/* An integral JSON number in [lo, hi]; 3.0 is accepted, 3.5 is not. */
static hz_status read_int(ctx *c, const json_t *v, long long lo, long long hi, long long *out) {
    long long x;
    if (json_is_integer(v)) {
        x = (long long)json_integer_value(v);
    } else if (json_is_real(v)) {
        double d = json_real_value(v);
        if (d != floor(d)) return bad(c, "expected an integer, got %.10g", d);
        if (d < (double)lo) return bad(c, "must be >= %lld, got %.10g", lo, d);
        if (d > (double)hi) return bad(c, "must be <= %lld, got %.10g", hi, d);
        x = (long long)d;
    } else {
        return bad(c, "expected an integer, got %s", kind(v));
    }
    if (x < lo) return bad(c, "must be >= %lld, got %lld", lo, x);
    if (x > hi) return bad(c, "must be <= %lld, got %lld", hi, x);
    *out = x;
    return HZ_OK;
}

static hz_status read_bool(ctx *c, const json_t *v, int *out) {
    if (!json_is_boolean(v)) return bad(c, "expected a boolean, got %s", kind(v));
    *out = json_is_true(v);
    return HZ_OK;
}

static hz_status read_string(ctx *c, const json_t *v, int allow_empty, const char **out) {
    if (!json_is_string(v)) return bad(c, "expected a string, got %s", kind(v));
    const char *str = json_string_value(v);
    if (!allow_empty && !*str) return bad(c, "must not be empty");
    *out = str;
    return HZ_OK;
}

/* Copies a name into a fixed HZ_NAME_MAX buffer. */
static hz_status copy_name(ctx *c, char *dst, const char *name) {
    size_t n = strlen(name);
    if (n >= HZ_NAME_MAX) return bad(c, "name \"%.40s...\" is too long (at most %d characters)", name, HZ_NAME_MAX - 1);
    memcpy(dst, name, n + 1);
    return HZ_OK;
}

/* One of names[0..n-1] (indexed by the enum value); expected lists them for the message. */
static hz_status read_enum(ctx *c, const json_t *v, const char *noun, const char *const *names, int n,
                           const char *expected, int *out) {
    const char *str = NULL;
    TRY(read_string(c, v, 1, &str));
    for (int i = 0; i < n; ++i)
        if (!strcmp(names[i], str)) {
            *out = i;
            return HZ_OK;
        }
    return bad(c, "unknown %s \"%s\" (expected %s)", noun, str, expected);
}

/* An array of exactly n numbers within r. */
static hz_status read_floats(ctx *c, const json_t *v, size_t n, frange r, float *out) {
    if (!json_is_array(v)) return bad(c, "expected an array of %zu numbers, got %s", n, kind(v));
    if (json_array_size(v) != n) return bad(c, "expected %zu numbers, got %zu", n, json_array_size(v));
    for (size_t i = 0; i < n; ++i) IN_INDEX(c, i, read_number(c, json_array_get(v, i), r, &out[i]));
    return HZ_OK;
}

static hz_status read_vec3(ctx *c, const json_t *v, frange r, vec3 *out) {
    float a[3];
    TRY(read_floats(c, v, 3, r, a));
    *out = v3(a[0], a[1], a[2]);
    return HZ_OK;
}

/* [[x0,y0,z0],[x1,y1,z1]] with lo < hi on every axis. */
static hz_status read_box(ctx *c, const json_t *v, box3 *out) {
    if (!json_is_array(v)) return bad(c, "expected [[x0,y0,z0],[x1,y1,z1]], got %s", kind(v));
    if (json_array_size(v) != 2) return bad(c, "expected 2 corners [[x0,y0,z0],[x1,y1,z1]], got %zu", json_array_size(v));
    box3 b;
    IN_INDEX(c, 0, read_vec3(c, json_array_get(v, 0), ANY, &b.lo));
    IN_INDEX(c, 1, read_vec3(c, json_array_get(v, 1), ANY, &b.hi));
    static const char axes[] = "xyz";
    for (int a = 0; a < 3; ++a)
        if (!(v3_idx(b.lo, a) < v3_idx(b.hi, a)))
            return bad(c, "empty box: lo must be < hi on every axis, but on %c %g >= %g", axes[a], v3_idx(b.lo, a),
                       v3_idx(b.hi, a));
    *out = b;
    return HZ_OK;
}

/* ---------------------------------------------------------------------------------------
   Reading keys of an object (o may be NULL: every key is then absent)
   --------------------------------------------------------------------------------------- */

/* Fails on the first key of o that is not in allowed (NULL-terminated); what qualifies
   the message, e.g. " for a distant light". */
static hz_status check_keys(ctx *c, const json_t *o, const char *const *allowed, const char *what) {
    const char *key;
    json_t *val;
    json_object_foreach((json_t *)o, key, val) {
        (void)val;
        int known = 0;
        for (const char *const *a = allowed; *a && !known; ++a) known = !strcmp(*a, key);
        if (known) continue;
        char list[512] = "";
        size_t len = 0;
        for (const char *const *a = allowed; *a && len < sizeof list; ++a) {
            int n = snprintf(list + len, sizeof list - len, "%s%s", a == allowed ? "" : ", ", *a);
            if (n > 0) len += (size_t)n;
        }
        enter_key(c, key);
        return bad(c, "unknown key \"%s\"%s (expected %s)", key, what, list);
    }
    return HZ_OK;
}

static hz_status expect_object(ctx *c, const json_t *v) {
    if (!json_is_object(v)) return bad(c, "expected an object, got %s", kind(v));
    return HZ_OK;
}

/* An object holding only the allowed keys. */
static hz_status check_object(ctx *c, const json_t *v, const char *const *allowed, const char *what) {
    TRY(expect_object(c, v));
    return check_keys(c, v, allowed, what);
}

/* *v is o's value for key, NULL when absent (an error when required). */
static hz_status field(ctx *c, const json_t *o, const char *key, int required, json_t **v) {
    *v = o ? json_object_get(o, key) : NULL;
    if (!*v && required) return bad(c, "missing required key \"%s\"", key);
    return HZ_OK;
}

static hz_status get_float(ctx *c, const json_t *o, const char *key, int required, float def, frange r, float *out) {
    json_t *v;
    TRY(field(c, o, key, required, &v));
    *out = def;
    if (v) IN_KEY(c, key, read_number(c, v, r, out));
    return HZ_OK;
}

static hz_status get_ll(ctx *c, const json_t *o, const char *key, long long def, long long lo, long long hi,
                        long long *out) {
    json_t *v;
    TRY(field(c, o, key, OPT, &v));
    *out = def;
    if (v) IN_KEY(c, key, read_int(c, v, lo, hi, out));
    return HZ_OK;
}

static hz_status get_int(ctx *c, const json_t *o, const char *key, int def, int lo, int hi, int *out) {
    long long x;
    TRY(get_ll(c, o, key, def, lo, hi, &x));
    *out = (int)x;
    return HZ_OK;
}

static hz_status get_bool(ctx *c, const json_t *o, const char *key, int def, int *out) {
    json_t *v;
    TRY(field(c, o, key, OPT, &v));
    *out = def;
    if (v) IN_KEY(c, key, read_bool(c, v, out));
    return HZ_OK;
}

/* A string (non-empty unless allow_empty); *out stays def when the key is absent. */
static hz_status get_string(ctx *c, const json_t *o, const char *key, int required, int allow_empty, const char *def,
                            const char **out) {
    json_t *v;
    TRY(field(c, o, key, required, &v));
    *out = def;
    if (v) IN_KEY(c, key, read_string(c, v, allow_empty, out));
    return HZ_OK;
}

static hz_status get_vec3(ctx *c, const json_t *o, const char *key, int required, vec3 def, frange r, vec3 *out) {
    json_t *v;
    TRY(field(c, o, key, required, &v));
    *out = def;
    if (v) IN_KEY(c, key, read_vec3(c, v, r, out));
    return HZ_OK;
}

/* RGB: three finite numbers >= 0, and <= 1 when unit (albedo, reflectance). */
static hz_status get_rgb(ctx *c, const json_t *o, const char *key, vec3 def, int unit, vec3 *out) {
    return get_vec3(c, o, key, OPT, def, unit ? UNIT : NONNEG, out);
}

static hz_status get_enum(ctx *c, const json_t *o, const char *key, int required, int def, const char *const *names,
                          int n, const char *expected, int *out) {
    json_t *v;
    TRY(field(c, o, key, required, &v));
    *out = def;
    if (v) IN_KEY(c, key, read_enum(c, v, key, names, n, expected, out));
    return HZ_OK;
}

static hz_status get_box(ctx *c, const json_t *o, const char *key, box3 *out) {
    json_t *v;
    TRY(field(c, o, key, REQ, &v));
    IN_KEY(c, key, read_box(c, v, out));
    return HZ_OK;
}

/* ---------------------------------------------------------------------------------------
   Files named by the scene
   --------------------------------------------------------------------------------------- */

/* rel resolved against the scene's folder (absolute paths stay as they are), its frame
   pattern, if it holds one, filled for the frame being loaded. */
static hz_status resolve(ctx *c, const char *rel, char **out) {
    const char *dir = c->s->dir;
    char *p, *filled = NULL;
    c->framed = 0;
    if (hz_frame_conversions(rel) > 0) {
        if (c->frame < 0)
            return bad(c, "\"%s\" is a frame pattern: render the sequence with haze render --frames A:B", rel);
        if (!(filled = hz_frame_fill(rel, c->frame))) return nomem(c);
        rel = filled;
        c->framed = 1;
    }
    if (rel[0] == '/' || !strcmp(dir, ".")) {
        p = mem_strdup(rel);
    } else {
        size_t a = strlen(dir), b = strlen(rel);
        p = mem_alloc(a + b + 2);
        if (p) {
            memcpy(p, dir, a);
            if (dir[a - 1] != '/') p[a++] = '/';
            memcpy(p + a, rel, b + 1);
        }
    }
    free(filled); /* hz_frame_fill's */
    if (!p) return nomem(c);
    *out = p;
    return HZ_OK;
}

/* The file must exist, be a regular file (not a folder) and open for reading. */
static hz_status check_readable(ctx *c, const char *path, struct stat *st_out) {
    struct stat st;
    /* a sequence's missing file says which frame wanted it */
    char fr[32] = "";
    if (c->framed) snprintf(fr, sizeof fr, "frame %d: ", c->frame);
    if (stat(path, &st) != 0) return bad(c, "%scannot read \"%s\": %s", fr, path, strerror(errno));
    if (S_ISDIR(st.st_mode)) return bad(c, "%scannot read \"%s\": %s", fr, path, strerror(EISDIR));
    FILE *f = fopen(path, "rb");
    if (!f) return bad(c, "%scannot read \"%s\": %s", fr, path, strerror(errno));
    fclose(f);
    if (st_out) *st_out = st;
    return HZ_OK;
}

/* A file key: a non-empty string, resolved, that names a readable file. */
static hz_status get_file(ctx *c, const json_t *o, const char *key, int required, char **out) {
    const char *rel;
    TRY(get_string(c, o, key, required, 0, NULL, &rel));
    if (!rel) return HZ_OK;
    IN_KEY(c, key, resolve(c, rel, out));
    IN_KEY(c, key, check_readable(c, *out, NULL));
    return HZ_OK;
}

/* ---------------------------------------------------------------------------------------
   TRANSFORM, motion, VISIBILITY
   --------------------------------------------------------------------------------------- */

/* 16 numbers, row-major, affine (last row 0 0 0 1). */
static hz_status read_matrix(ctx *c, const json_t *v, xform *out) {
    float m[16];
    TRY(read_floats(c, v, 16, ANY, m));
    if (m[12] != 0 || m[13] != 0 || m[14] != 0 || m[15] != 1)
        return bad(c, "projective matrices are not supported (the last row must be 0 0 0 1)");
    memcpy(out->m, m, sizeof out->m);
    return HZ_OK;
}

static hz_status read_look_at(ctx *c, const json_t *v, xform *out) {
    static const char *const keys[] = {"eye", "target", "up", NULL};
    TRY(check_object(c, v, keys, ""));
    vec3 eye, target, up;
    TRY(get_vec3(c, v, "eye", REQ, v3s(0), ANY, &eye));
    TRY(get_vec3(c, v, "target", REQ, v3s(0), ANY, &target));
    TRY(get_vec3(c, v, "up", OPT, v3(0, 1, 0), ANY, &up));
    int ok;
    *out = xf_look_at(eye, target, up, &ok);
    if (v3_is_zero(v3_sub(target, eye))) return bad(c, "eye and target are the same point");
    if (!ok) return bad(c, "up must be non-zero and not parallel to the view direction (target - eye)");
    return HZ_OK;
}

static hz_status read_step(ctx *c, const json_t *v, xform *out) {
    static const char *const keys[] = {"translate", "scale", "rotate", "matrix", "look_at", NULL};
    if (!json_is_object(v)) return bad(c, "expected a transform step (an object), got %s", kind(v));
    TRY(check_keys(c, v, keys, ""));
    if (json_object_size(v) != 1)
        return bad(c, "a step must have exactly one of translate, scale, rotate, matrix, look_at; got %zu keys",
                   json_object_size(v));
    void *it = json_object_iter((json_t *)v);
    const char *key = json_object_iter_key(it);
    const json_t *arg = json_object_iter_value(it);
    size_t mark = enter_key(c, key);
    hz_status st = HZ_OK;
    if (!strcmp(key, "translate")) {
        vec3 t;
        st = read_vec3(c, arg, ANY, &t);
        *out = xf_translate(t);
    } else if (!strcmp(key, "scale")) {
        vec3 k;
        float u;
        if (json_is_number(arg)) {
            st = read_number(c, arg, ANY, &u);
            k = v3s(u);
        } else {
            st = read_vec3(c, arg, ANY, &k);
        }
        *out = xf_scale(k);
    } else if (!strcmp(key, "rotate")) {
        float r[4] = {0};
        st = read_floats(c, arg, 4, ANY, r);
        vec3 axis = v3(r[1], r[2], r[3]);
        if (st == HZ_OK && !(v3_len(axis) > 0)) st = bad(c, "rotation axis must be non-zero");
        *out = xf_rotate(r[0], axis);
    } else if (!strcmp(key, "matrix")) {
        st = read_matrix(c, arg, out);
    } else {
        st = read_look_at(c, arg, out);
    }
    leave(c, mark);
    return st;
}

/* A 16-number matrix or a list of steps; the first step applies to the point first.
   invertible: the transform must have an inverse (volumes, shapes, cameras, lights). */
static hz_status read_transform(ctx *c, const json_t *v, int invertible, xform *out) {
    if (!json_is_array(v))
        return bad(c, "expected a transform (a 16-number matrix or an array of steps), got %s", kind(v));
    xform x = xf_identity();
    size_t n = json_array_size(v);
    if (n > 0 && json_is_number(json_array_get(v, 0))) {
        TRY(read_matrix(c, v, &x));
    } else {
        for (size_t i = 0; i < n; ++i) {
            xform step;
            IN_INDEX(c, i, read_step(c, json_array_get(v, i), &step));
            x = xf_mul(step, x); /* S_i · (S_i-1 · ... · S_1) */
        }
    }
    if (!xf_is_finite(x)) return bad(c, "transform is not finite");
    xform inv;
    if (invertible && !xf_inverse(x, &inv)) return bad(c, "transform is singular");
    *out = x;
    return HZ_OK;
}

static hz_status read_motion_sample(ctx *c, const json_t *v, size_t i, motion *m) {
    static const char *const keys[] = {"time", "transform", NULL};
    TRY(check_object(c, v, keys, ""));
    float t;
    TRY(get_float(c, v, "time", REQ, 0, ANY, &t));
    if (i > 0 && !(t > m->s[i - 1].time)) {
        enter_key(c, "time");
        return bad(c, "times must increase: must be > %g (the previous sample's), got %g", m->s[i - 1].time, t);
    }
    json_t *tv;
    TRY(field(c, v, "transform", REQ, &tv));
    m->s[i].time = t;
    IN_KEY(c, "transform", read_transform(c, tv, 1, &m->s[i].x));
    return HZ_OK;
}

static hz_status read_motion(ctx *c, const json_t *v, motion *m) {
    if (!json_is_array(v)) return bad(c, "expected an array of {time, transform} objects, got %s", kind(v));
    size_t n = json_array_size(v);
    if (n < 2) return bad(c, "needs at least 2 samples, got %zu", n);
    if (n > HZ_MAX_MOTION) return bad(c, "at most %d samples are allowed, got %zu", HZ_MAX_MOTION, n);
    for (size_t i = 0; i < n; ++i) IN_INDEX(c, i, read_motion_sample(c, json_array_get(v, i), i, m));
    m->n = (int)n;
    return HZ_OK;
}

/* transform and motion keys of o into m (static identity when both are absent). */
static hz_status get_placement(ctx *c, const json_t *o, motion *m) {
    json_t *t, *mv;
    TRY(field(c, o, "transform", OPT, &t));
    TRY(field(c, o, "motion", OPT, &mv));
    m->n = 1;
    m->s[0].time = 0;
    m->s[0].x = xf_identity();
    if (t) IN_KEY(c, "transform", read_transform(c, t, 1, &m->s[0].x));
    if (mv) IN_KEY(c, "motion", read_motion(c, mv, m)); /* motion replaces transform */
    return HZ_OK;
}

static hz_status read_visibility(ctx *c, const json_t *v, unsigned *out) {
    static const char *const keys[] = {"camera", "shadow", "indirect", NULL};
    TRY(check_object(c, v, keys, ""));
    int cam, shadow, indirect;
    TRY(get_bool(c, v, "camera", 1, &cam));
    TRY(get_bool(c, v, "shadow", 1, &shadow));
    TRY(get_bool(c, v, "indirect", 1, &indirect));
    *out = (cam ? VIS_CAMERA : 0u) | (shadow ? VIS_SHADOW : 0u) | (indirect ? VIS_INDIRECT : 0u);
    return HZ_OK;
}

static hz_status get_visibility(ctx *c, const json_t *o, unsigned *out) {
    json_t *v;
    TRY(field(c, o, "visibility", OPT, &v));
    *out = VIS_ALL;
    if (v) IN_KEY(c, "visibility", read_visibility(c, v, out));
    return HZ_OK;
}

/* ---------------------------------------------------------------------------------------
   render
   --------------------------------------------------------------------------------------- */

static const char *const SPACE_NAMES[] = {"world", "camera"};

/* An octree object over base: each key present overrides base's. */
static hz_status read_octree(ctx *c, const json_t *v, octree_params *p) {
    static const char *const keys[] = {"threshold", "max_depth", "max_bytes", "space", "time_spans", "coalesce", NULL};
    TRY(check_object(c, v, keys, ""));
    /* "auto": the cost model (docs/scene-format-extensions.md); a number: the rule with that T */
    json_t *th;
    TRY(field(c, v, "threshold", OPT, &th));
    if (th && json_is_string(th)) {
        if (strcmp(json_string_value(th), "auto") != 0) {
            enter_key(c, "threshold");
            return bad(c, "expected \"auto\" or a number > 0, got \"%s\"", json_string_value(th));
        }
        p->automatic = 1;
    } else if (th) {
        TRY(get_float(c, v, "threshold", OPT, p->threshold, POSITIVE, &p->threshold));
        p->automatic = 0;
    }
    TRY(get_int(c, v, "max_depth", p->max_depth, 0, 20, &p->max_depth));
    long long mb;
    TRY(get_ll(c, v, "max_bytes", (long long)p->max_bytes, 1, (long long)1 << 50, &mb));
    p->max_bytes = (size_t)mb;
    TRY(get_bool(c, v, "coalesce", p->coalesce, &p->coalesce)); /* docs/scene-format-extensions.md */
    TRY(get_enum(c, v, "space", OPT, p->space, SPACE_NAMES, 2, "camera, world", &p->space));
    TRY(get_bool(c, v, "time_spans", p->time_spans, &p->time_spans)); /* docs/scene-format-extensions.md */
    return HZ_OK;
}

/* A light group's name (render.aovs "lightgroup:NAME", a light's "group"): it names an EXR
   layer, so letters, digits and '_' only. */
static hz_status check_group_name(ctx *c, const char *name) {
    size_t n = strlen(name);
    if (n == 0 || n >= HZ_LIGHTGROUP_NAME) return bad(c, "a light group's name has 1 to %d characters, got \"%s\"", HZ_LIGHTGROUP_NAME - 1, name);
    for (size_t i = 0; i < n; ++i)
        if (!isalnum((unsigned char)name[i]) && name[i] != '_')
            return bad(c, "a light group's name has letters, digits and '_' only, got \"%s\"", name);
    return HZ_OK;
}

/* One "lightgroup:NAME" AOV (docs/scene-format-extensions.md): the group joins the table. */
static hz_status read_lightgroup_aov(ctx *c, const char *name, int index, render_params *r) {
    TRY(check_group_name(c, name));
    for (int g = 0; g < r->nlightgroups; ++g)
        if (!strcmp(r->lightgroups[g], name)) return bad(c, "AOV \"lightgroup:%s\" is listed twice", name);
    if (r->nlightgroups >= HZ_LIGHTGROUPS_MAX) return bad(c, "at most %d light groups", HZ_LIGHTGROUPS_MAX);
    snprintf(r->lightgroups[r->nlightgroups], HZ_LIGHTGROUP_NAME, "%s", name);
    r->lightgroup_aov[r->nlightgroups++] = index;
    return HZ_OK;
}

static hz_status read_aovs(ctx *c, const json_t *v, render_params *r) {
    static const char *const names[] = {"albedo", "depth", "emission", "direct", "indirect", "density_evals", "spp"};
    static const char expected[] = "albedo, density_evals, depth, direct, emission, indirect, spp, lightgroup:NAME";
    if (!json_is_array(v)) return bad(c, "expected an array of AOV names, got %s", kind(v));
    unsigned *out = &r->aovs;
    *out = 0;
    r->nlightgroups = 0;
    for (size_t i = 0; i < json_array_size(v); ++i) {
        const char *str = json_string_value(json_array_get(v, i));
        if (str && !strncmp(str, "lightgroup:", 11)) {
            IN_INDEX(c, i, read_lightgroup_aov(c, str + 11, (int)i, r));
            continue;
        }
        int a = 0;
        IN_INDEX(c, i, read_enum(c, json_array_get(v, i), "AOV", names, 7, expected, &a));
        if (*out & (1u << a)) {
            enter_index(c, i);
            return bad(c, "AOV \"%s\" is listed twice", names[a]);
        }
        *out |= 1u << a;
    }
    return HZ_OK;
}

/* render.exr (docs/scene-format-extensions.md): the EXR's pixel type and compression */
static hz_status read_exr_options(ctx *c, const json_t *v, render_params *r) {
    static const char *const keys[] = {"type", "compression", NULL};
    static const char *const types[] = {"float", "half"}; /* EXRIO_FLOAT, EXRIO_HALF */
    TRY(check_object(c, v, keys, ""));
    TRY(get_enum(c, v, "type", OPT, EXRIO_FLOAT, types, 2, "float, half", &r->exr_type));
    TRY(get_enum(c, v, "compression", OPT, EXRIO_ZIP, exrio_compression_names, EXRIO_COMPRESSIONS,
                 "b44, b44a, dwaa, dwab, none, piz, pxr24, rle, zip, zips", &r->exr_compression));
    char version[32];
    if (!exrio_compression_available(r->exr_compression, version)) {
        enter_key(c, "compression");
        return fail(c, HZ_ERR_UNSUPPORTED, "\"%s\" is not available: this OpenEXRCore (%s) writes no DWA (3.1.10 and later do)",
                    exrio_compression_names[r->exr_compression], version);
    }
    /* B44 packs half channels only; OpenEXRCore 3.1.5's B44 files without a half colour
       channel read back wrong in the C++ library (OpenImageIO, Nuke) */
    if ((r->exr_compression == EXRIO_B44 || r->exr_compression == EXRIO_B44A) && r->exr_type != EXRIO_HALF) {
        enter_key(c, "compression");
        return bad(c, "\"%s\" compresses half channels only: give render.exr.type \"half\"",
                   exrio_compression_names[r->exr_compression]);
    }
    return HZ_OK;
}

static hz_status read_render(ctx *c, const json_t *o) {
    static const char *const keys[] = {"width", "height", "spp", "max_depth", "seed", "threads", "output", "alpha",
                                       "alpha_estimator", "accel", "grid_resolution", "octree", "aovs",
                                       "light_sampling", "volume_light_sampling", "volume_light_resolution",
                                       "equiangular", "volume_sampling", "vds_candidates", "noise_target",
                                       "min_spp", "exr", "deep", "deep_samples", "sampler",
                                       "transmittance", NULL};
    static const char *const estimators[] = {"delta", "ratio"};
    static const char *const samplings[] = {"mis", "light", "phase"};
    static const char *const vsamplings[] = {"collision", "nee", "visibility"}; /* VLIGHTS_* (vlight.h) */
    static const char *const volsamplings[] = {"delta", "vds"};                  /* VSAMPLING_* (vds.h) */
    static const char *const accels[] = {"octree", "grid", "none"};
    render_params *r = &c->s->render;
    if (o) TRY(check_object(c, o, keys, ""));
    long long seed;
    const char *output;
    TRY(get_int(c, o, "width", 640, 1, 65536, &r->width));
    TRY(get_int(c, o, "height", 360, 1, 65536, &r->height));
    TRY(get_int(c, o, "spp", 64, 1, INT_MAX, &r->spp));
    TRY(get_int(c, o, "max_depth", 32, 0, 100000, &r->max_depth));
    TRY(get_ll(c, o, "seed", 0, 0, LLONG_MAX, &seed));
    r->seed = (uint64_t)seed;
    TRY(get_int(c, o, "threads", 0, 0, 4096, &r->threads));
    TRY(get_string(c, o, "output", OPT, 0, "out.exr", &output));
    IN_KEY(c, "output", resolve(c, output, &r->output));
    TRY(get_bool(c, o, "alpha", 1, &r->alpha));
    TRY(get_enum(c, o, "alpha_estimator", OPT, ALPHA_DELTA, estimators, 2, "delta, ratio", &r->alpha_estimator));
    TRY(get_enum(c, o, "accel", OPT, ACCEL_OCTREE, accels, 3, "grid, none, octree", &r->accel));
    TRY(get_int(c, o, "grid_resolution", 16, 1, 1024, &r->grid_resolution));
    TRY(get_enum(c, o, "light_sampling", OPT, LIGHTS_MIS, samplings, 3, "light, mis, phase", &r->light_sampling));
    /* volume lights (vlight.h, docs/rendering.md) */
    TRY(get_enum(c, o, "volume_light_sampling", OPT, VLIGHTS_VISIBILITY, vsamplings, 3, "collision, nee, visibility",
                 &r->volume_light_sampling));
    TRY(get_int(c, o, "volume_light_resolution", 16, 1, 64, &r->volume_light_resolution)); /* vlight.c: cost ∝ n³ */
    TRY(get_bool(c, o, "equiangular", 0, &r->equiangular)); /* integrator.c, docs/rendering.md */
    /* virtual-density-segment sampling (vds.h, docs/rendering.md) */
    TRY(get_enum(c, o, "volume_sampling", OPT, VSAMPLING_DELTA, volsamplings, 2, "delta, vds", &r->volume_sampling));
    TRY(get_int(c, o, "vds_candidates", 4, 1, 256, &r->vds_candidates));
    /* the low-discrepancy sampler and the ray-marching transmittance (docs/rendering.md) */
    static const char *const samplers[] = {"independent", "sobol"};     /* SAMPLER_* (sampler.h) */
    static const char *const transmittances[] = {"ratio", "march"};    /* TRANS_* */
    TRY(get_enum(c, o, "sampler", OPT, SAMPLER_SOBOL, samplers, 2, "independent, sobol", &r->sampler));
    TRY(get_enum(c, o, "transmittance", OPT, TRANS_RATIO, transmittances, 2, "march, ratio", &r->transmittance));
    r->octree.automatic = 1;
    /* adaptive sampling (render.c, film_converged; docs/rendering.md) */
    float target;
    TRY(get_float(c, o, "noise_target", OPT, 0, (frange){0, 1, 0, 0}, &target));
    r->noise_target = target;
    TRY(get_int(c, o, "min_spp", 16, 1, INT_MAX, &r->min_spp));
    r->exr_type = EXRIO_FLOAT;
    r->exr_compression = EXRIO_ZIP;
    json_t *ex;
    TRY(field(c, o, "exr", OPT, &ex));
    if (ex) IN_KEY(c, "exr", read_exr_options(c, ex, r));
    /* deep output (film.h, docs/scene-format-extensions.md): it bins each sample by where
       its alpha pass ended, which takes the alpha pass with delta tracking */
    TRY(get_bool(c, o, "deep", 0, &r->deep));
    TRY(get_int(c, o, "deep_samples", 8, 1, HZ_DEEP_MAX, &r->deep_samples));
    if (r->deep && !r->alpha) {
        enter_key(c, "deep");
        return bad(c, "a deep image needs the alpha pass (render.alpha true)");
    }
    if (r->deep && r->alpha_estimator != ALPHA_DELTA) {
        enter_key(c, "deep");
        return bad(c, "a deep image needs alpha_estimator \"delta\" (each sample's alpha ends at one depth)");
    }
    r->octree.threshold = 1.442f;
    r->octree.max_depth = 12;
    r->octree.max_bytes = 0;
    r->octree.coalesce = 1;
    r->octree.space = SPACE_WORLD;
    r->octree.time_spans = 1;
    json_t *v;
    TRY(field(c, o, "octree", OPT, &v));
    if (v) IN_KEY(c, "octree", read_octree(c, v, &r->octree));
    r->aovs = 0;
    r->nlightgroups = 0;
    TRY(field(c, o, "aovs", OPT, &v));
    if (v) IN_KEY(c, "aovs", read_aovs(c, v, r));
    return HZ_OK;
}

/* ---------------------------------------------------------------------------------------
   camera
   --------------------------------------------------------------------------------------- */

static hz_status read_shutter(ctx *c, const json_t *v, float sh[2]) {
    TRY(read_floats(c, v, 2, ANY, sh));
    if (!(sh[0] <= sh[1])) return bad(c, "open must be <= close, got [%g, %g]", sh[0], sh[1]);
    return HZ_OK;
}

/* A perspective camera's lens keys (docs/scene-format-extensions.md): focal_length and the
   sensor instead of fov; depth of field by fstop or aperture_radius with focus_distance. */
static hz_status read_lens(ctx *c, const json_t *o, camera *cam) {
    static const char *const fits[] = {"auto", "horizontal", "vertical"};
    json_t *fov, *focal, *fstop, *radius, *focus;
    TRY(field(c, o, "fov", OPT, &fov));
    TRY(field(c, o, "focal_length", OPT, &focal));
    TRY(field(c, o, "fstop", OPT, &fstop));
    TRY(field(c, o, "aperture_radius", OPT, &radius));
    TRY(field(c, o, "focus_distance", OPT, &focus));
    if (fov && focal) return bad(c, "give fov or focal_length, not both");
    if (fstop && radius) return bad(c, "give fstop or aperture_radius, not both");
    if (!focal) {
        static const char *const sensor_keys[] = {"sensor_width", "sensor_height", "sensor_fit", NULL};
        for (const char *const *k = sensor_keys; *k; ++k)
            if (json_object_get(o, *k)) {
                enter_key(c, *k);
                return bad(c, "applies with focal_length only");
            }
    }
    if (fstop && !focal) {
        enter_key(c, "fstop");
        return bad(c, "needs focal_length (or give aperture_radius in scene units)");
    }
    TRY(get_float(c, o, "fov", OPT, 40, (frange){0, 180, 1, 1}, &cam->fov));
    TRY(get_float(c, o, "focal_length", OPT, 0, POSITIVE, &cam->focal_length));
    TRY(get_float(c, o, "sensor_width", OPT, 36, POSITIVE, &cam->sensor[0]));
    TRY(get_float(c, o, "sensor_height", OPT, 24, POSITIVE, &cam->sensor[1]));
    TRY(get_enum(c, o, "sensor_fit", OPT, FIT_AUTO, fits, 3, "auto, horizontal, vertical", &cam->sensor_fit));
    float n = 0;
    TRY(get_float(c, o, "fstop", OPT, 0, POSITIVE, &n));
    TRY(get_float(c, o, "aperture_radius", OPT, 0, NONNEG, &cam->aperture));
    /* f/N is the aperture's diameter in mm; scene units are metres (as Blender's) */
    if (n > 0) cam->aperture = cam->focal_length / (2.0f * n) / 1000.0f;
    TRY(get_float(c, o, "focus_distance", OPT, 0, POSITIVE, &cam->focus));
    if (cam->aperture > 0 && !focus) return bad(c, "depth of field (%s) needs focus_distance", fstop ? "fstop" : "aperture_radius");
    if (focal) {
        /* the view must stay narrower than 180 degrees, as fov is */
        camera probe = *cam;
        float tx, ty;
        cam_tan_half(&probe, 1, 1, &tx, &ty);
        if (!isfinite(tx) || !isfinite(ty)) {
            enter_key(c, "focal_length");
            return bad(c, "too short for the sensor (the view would be 180 degrees)");
        }
    }
    return HZ_OK;
}

static hz_status read_camera(ctx *c, const json_t *o) {
    static const char *const types[] = {"perspective", "orthographic"};
    static const char *const persp_keys[] = {"type", "fov", "transform", "motion", "shutter", "focal_length",
                                             "sensor_width", "sensor_height", "sensor_fit", "fstop", "aperture_radius",
                                             "focus_distance", NULL};
    static const char *const ortho_keys[] = {"type", "height", "transform", "motion", "shutter", NULL};
    camera *cam = &c->s->cam;
    TRY(expect_object(c, o));
    TRY(get_enum(c, o, "type", OPT, CAM_PERSPECTIVE, types, 2, "orthographic, perspective", &cam->type));
    if (cam->type == CAM_PERSPECTIVE)
        TRY(check_keys(c, o, persp_keys, " for a perspective camera"));
    else
        TRY(check_keys(c, o, ortho_keys, " for an orthographic camera"));
    if (cam->type == CAM_PERSPECTIVE) TRY(read_lens(c, o, cam));
    else cam->fov = 40;
    TRY(get_float(c, o, "height", OPT, 2, POSITIVE, &cam->height));
    TRY(get_placement(c, o, &cam->xf));
    json_t *v;
    cam->shutter[0] = 0;
    cam->shutter[1] = 1;
    TRY(field(c, o, "shutter", OPT, &v));
    if (v) IN_KEY(c, "shutter", read_shutter(c, v, cam->shutter));
    return HZ_OK;
}

/* ---------------------------------------------------------------------------------------
   lights
   --------------------------------------------------------------------------------------- */

static hz_status read_light(ctx *c, const json_t *o, light *l) {
    static const char *const types[] = {"distant", "sphere", "quad", "environment"};
    static const char *const keys[][9] = {
        {"type", "name", "direction", "irradiance", "angle", "group", "camera_visible", NULL},
        {"type", "name", "center", "radius", "radiance", "group", "camera_visible", NULL},
        {"type", "name", "corner", "edge_u", "edge_v", "radiance", "group", "camera_visible", NULL},
        {"type", "name", "radiance", "map", "scale", "transform", "group", "camera_visible", NULL},
    };
    static const char *const what[] = {" for a distant light", " for a sphere light", " for a quad light",
                                       " for an environment light"};
    const vec3 one = v3s(1);
    TRY(expect_object(c, o));
    TRY(get_enum(c, o, "type", REQ, 0, types, 4, "distant, environment, quad, sphere", &l->type));
    TRY(check_keys(c, o, keys[l->type], what[l->type]));
    const char *name;
    TRY(get_string(c, o, "name", OPT, 0, "", &name));
    IN_KEY(c, "name", copy_name(c, l->name, name));
    /* light groups and camera visibility (docs/scene-format-extensions.md): a group no AOV
       asks for is valid and unused */
    const char *group;
    TRY(get_string(c, o, "group", OPT, 0, "", &group));
    l->group = -1;
    if (group[0]) {
        IN_KEY(c, "group", check_group_name(c, group));
        for (int g = 0; g < c->s->render.nlightgroups; ++g)
            if (!strcmp(c->s->render.lightgroups[g], group)) l->group = g;
    }
    int visible;
    TRY(get_bool(c, o, "camera_visible", 1, &visible));
    l->camera_hidden = !visible;
    l->scale = 1;
    l->xf = xf_identity();
    switch (l->type) {
    case LIGHT_DISTANT: {
        vec3 d;
        TRY(get_vec3(c, o, "direction", REQ, v3s(0), ANY, &d));
        float m = fmaxf(fabsf(d.x), fmaxf(fabsf(d.y), fabsf(d.z)));
        if (!(m > 0)) {
            enter_key(c, "direction");
            return bad(c, "must be non-zero");
        }
        l->direction = v3_norm(v3_scale(d, 1.0f / m)); /* pre-scaled so the length cannot overflow */
        TRY(get_rgb(c, o, "irradiance", one, 0, &l->irradiance));
        TRY(get_float(c, o, "angle", OPT, 0.53f, (frange){0, 180, 0, 1}, &l->angle));
        break;
    }
    case LIGHT_SPHERE:
        TRY(get_vec3(c, o, "center", OPT, v3s(0), ANY, &l->center));
        TRY(get_float(c, o, "radius", REQ, 0, POSITIVE, &l->radius));
        TRY(get_rgb(c, o, "radiance", one, 0, &l->radiance));
        break;
    case LIGHT_QUAD: {
        TRY(get_vec3(c, o, "corner", REQ, v3s(0), ANY, &l->corner));
        TRY(get_vec3(c, o, "edge_u", REQ, v3s(0), ANY, &l->edge_u));
        TRY(get_vec3(c, o, "edge_v", REQ, v3s(0), ANY, &l->edge_v));
        vec3 n = v3_cross(l->edge_u, l->edge_v);
        if (!(v3_len(n) > 0) || !isfinite(v3_len(n)))
            return bad(c, "edge_u x edge_v must be non-zero and finite (the quad is degenerate)");
        TRY(get_rgb(c, o, "radiance", one, 0, &l->radiance));
        break;
    }
    default: { /* LIGHT_ENVIRONMENT */
        json_t *radiance, *map, *scale, *t;
        TRY(field(c, o, "radiance", OPT, &radiance));
        TRY(field(c, o, "map", OPT, &map));
        TRY(field(c, o, "scale", OPT, &scale));
        if (radiance && map) return bad(c, "give radiance or map, not both");
        if (scale && !map) {
            enter_key(c, "scale");
            return bad(c, "scale applies to a map only");
        }
        TRY(get_rgb(c, o, "radiance", one, 0, &l->radiance));
        TRY(get_file(c, o, "map", OPT, &l->map));
        TRY(get_float(c, o, "scale", OPT, 1, NONNEG, &l->scale));
        TRY(field(c, o, "transform", OPT, &t));
        if (t) {
            IN_KEY(c, "transform", read_transform(c, t, 1, &l->xf));
            l->has_xf = 1;
        }
        break;
    }
    }
    return HZ_OK;
}

static hz_status read_lights(ctx *c, const json_t *v) {
    hz_scene *s = c->s;
    if (!json_is_array(v)) return bad(c, "expected an array of lights, got %s", kind(v));
    size_t n = json_array_size(v);
    if (n > INT_MAX) return bad(c, "too many lights");
    s->lights = mem_calloc(n ? n : 1, sizeof *s->lights);
    if (!s->lights) return nomem(c);
    for (size_t i = 0; i < n; ++i) {
        light *l = &s->lights[i];
        s->nlights = (int)i + 1;
        IN_INDEX(c, i, read_light(c, json_array_get(v, i), l));
        for (size_t j = 0; l->name[0] && j < i; ++j)
            if (!strcmp(s->lights[j].name, l->name)) {
                enter_index(c, i);
                enter_key(c, "name");
                return bad(c, "duplicate light name \"%s\" (also lights[%zu])", l->name, j);
            }
    }
    return HZ_OK;
}

/* ---------------------------------------------------------------------------------------
   aggregates and materials
   --------------------------------------------------------------------------------------- */

static int find_aggregate(const hz_scene *s, const char *name) {
    for (int i = 0; i < s->naggregates; ++i)
        if (!strcmp(s->aggregate_names[i], name)) return i;
    return -1;
}

static hz_status read_aggregate(ctx *c, const char *name, const json_t *v, int index) {
    static const char *const keys[] = {"octree", NULL};
    hz_scene *s = c->s;
    TRY(copy_name(c, s->aggregate_names[index], name));
    TRY(check_object(c, v, keys, ""));
    s->aggregate_octree[index] = s->render.octree;
    json_t *o;
    TRY(field(c, v, "octree", OPT, &o));
    if (o) IN_KEY(c, "octree", read_octree(c, o, &s->aggregate_octree[index]));
    return HZ_OK;
}

/* "global" is always index 0; the others follow in file order. v may be NULL. */
static hz_status read_aggregates(ctx *c, const json_t *v) {
    hz_scene *s = c->s;
    if (v && !json_is_object(v)) return bad(c, "expected an object of named aggregates, got %s", kind(v));
    size_t n = 1 + (v ? json_object_size(v) : 0) - (v && json_object_get(v, "global") ? 1 : 0);
    if (n > INT_MAX) return bad(c, "too many aggregates");
    s->aggregate_names = mem_calloc(n, sizeof *s->aggregate_names);
    s->aggregate_octree = mem_calloc(n, sizeof *s->aggregate_octree);
    if (!s->aggregate_names || !s->aggregate_octree) return nomem(c);
    s->naggregates = (int)n;
    strcpy(s->aggregate_names[0], "global");
    s->aggregate_octree[0] = s->render.octree;
    if (!v) return HZ_OK;
    int next = 1;
    const char *key;
    json_t *val;
    json_object_foreach((json_t *)v, key, val) {
        int index = strcmp(key, "global") ? next++ : 0;
        if (!*key) return bad(c, "aggregate names must not be empty");
        IN_KEY(c, key, read_aggregate(c, key, val, index));
    }
    return HZ_OK;
}

static hz_status read_material(ctx *c, const char *name, const json_t *o, material *m) {
    static const char *const types[] = {"diffuse", "dielectric", "conductor", "matte"};
    static const char *const keys[][5] = {
        {"type", "reflectance", NULL},
        {"type", "ior", "roughness", "interior_aggregate", NULL},
        {"type", "reflectance", "roughness", NULL},
        {"type", NULL},
    };
    static const char *const what[] = {" for a diffuse material", " for a dielectric material",
                                       " for a conductor material", " for a matte material"};
    TRY(copy_name(c, m->name, name));
    TRY(expect_object(c, o));
    TRY(get_enum(c, o, "type", REQ, 0, types, 4, "conductor, dielectric, diffuse, matte", &m->type));
    TRY(check_keys(c, o, keys[m->type], what[m->type]));
    m->interior = -1;
    switch (m->type) {
    case MAT_DIFFUSE:
        TRY(get_rgb(c, o, "reflectance", v3s(0.8f), 1, &m->reflectance));
        break;
    case MAT_DIELECTRIC: {
        TRY(get_float(c, o, "ior", OPT, 1.33f, POSITIVE, &m->ior));
        TRY(get_float(c, o, "roughness", OPT, 0, UNIT, &m->roughness));
        const char *agg;
        TRY(get_string(c, o, "interior_aggregate", OPT, 0, NULL, &agg));
        if (agg) {
            enter_key(c, "interior_aggregate");
            if (!strcmp(agg, "global")) return bad(c, "\"global\" cannot be an interior aggregate");
            m->interior = find_aggregate(c->s, agg);
            if (m->interior < 0) return bad(c, "unknown aggregate \"%s\" (declare it under aggregates)", agg);
        }
        break;
    }
    case MAT_CONDUCTOR:
        TRY(get_rgb(c, o, "reflectance", v3s(0.9f), 1, &m->reflectance));
        TRY(get_float(c, o, "roughness", OPT, 0, UNIT, &m->roughness));
        break;
    default: /* MAT_MATTE: no keys */
        break;
    }
    return HZ_OK;
}

static hz_status read_materials(ctx *c, const json_t *v) {
    hz_scene *s = c->s;
    if (!json_is_object(v)) return bad(c, "expected an object of named materials, got %s", kind(v));
    size_t n = json_object_size(v);
    if (n > INT_MAX) return bad(c, "too many materials");
    s->materials = mem_calloc(n ? n : 1, sizeof *s->materials);
    if (!s->materials) return nomem(c);
    const char *key;
    json_t *val;
    json_object_foreach((json_t *)v, key, val) {
        if (!*key) return bad(c, "material names must not be empty");
        material *m = &s->materials[s->nmaterials++];
        IN_KEY(c, key, read_material(c, key, val, m));
    }
    return HZ_OK;
}

/* Every aggregate but global must be the inside of some dielectric. */
static hz_status check_aggregates_seen(ctx *c) {
    const hz_scene *s = c->s;
    for (int a = 1; a < s->naggregates; ++a) {
        int seen = 0;
        for (int m = 0; m < s->nmaterials && !seen; ++m)
            seen = s->materials[m].type == MAT_DIELECTRIC && s->materials[m].interior == a;
        if (!seen) {
            enter_key(c, "aggregates");
            enter_key(c, s->aggregate_names[a]);
            return bad(c, "aggregate \"%s\" is not the interior_aggregate of any dielectric, so it could never be seen",
                       s->aggregate_names[a]);
        }
    }
    return HZ_OK;
}

static int find_material(const hz_scene *s, const char *name) {
    for (int i = 0; i < s->nmaterials; ++i)
        if (!strcmp(s->materials[i].name, name)) return i;
    return -1;
}

/* ---------------------------------------------------------------------------------------
   shapes
   --------------------------------------------------------------------------------------- */

static hz_status read_shape(ctx *c, const json_t *o, shape *sh) {
    static const char *const types[] = {"sphere", "quad", "mesh"};
    static const char *const keys[][10] = {
        {"type", "center", "radius", "material", "transform", "motion", "visibility", NULL},
        {"type", "corner", "edge_u", "edge_v", "material", "transform", "motion", "visibility", NULL},
        {"type", "file", "material", "transform", "motion", "visibility", NULL},
    };
    static const char *const what[] = {" for a sphere shape", " for a quad shape", " for a mesh shape"};
    TRY(expect_object(c, o));
    TRY(get_enum(c, o, "type", REQ, 0, types, 3, "mesh, quad, sphere", &sh->type));
    TRY(check_keys(c, o, keys[sh->type], what[sh->type]));
    switch (sh->type) {
    case SHAPE_SPHERE:
        TRY(get_vec3(c, o, "center", OPT, v3s(0), ANY, &sh->center));
        TRY(get_float(c, o, "radius", REQ, 0, POSITIVE, &sh->radius));
        break;
    case SHAPE_QUAD: {
        TRY(get_vec3(c, o, "corner", REQ, v3s(0), ANY, &sh->corner));
        TRY(get_vec3(c, o, "edge_u", REQ, v3s(0), ANY, &sh->edge_u));
        TRY(get_vec3(c, o, "edge_v", REQ, v3s(0), ANY, &sh->edge_v));
        vec3 n = v3_cross(sh->edge_u, sh->edge_v);
        if (!(v3_len(n) > 0) || !isfinite(v3_len(n)))
            return bad(c, "edge_u x edge_v must be non-zero and finite (the quad is degenerate)");
        break;
    }
    default: /* SHAPE_MESH */
        TRY(get_file(c, o, "file", REQ, &sh->file));
        break;
    }
    const char *mat;
    TRY(get_string(c, o, "material", REQ, 0, NULL, &mat));
    sh->material = find_material(c->s, mat);
    if (sh->material < 0) {
        enter_key(c, "material");
        return bad(c, "unknown material \"%s\"", mat);
    }
    TRY(get_placement(c, o, &sh->xf));
    TRY(get_visibility(c, o, &sh->visibility));
    return HZ_OK;
}

static hz_status read_shapes(ctx *c, const json_t *v) {
    hz_scene *s = c->s;
    if (!json_is_array(v)) return bad(c, "expected an array of shapes, got %s", kind(v));
    size_t n = json_array_size(v);
    if (n > INT_MAX) return bad(c, "too many shapes");
    s->shapes = mem_calloc(n ? n : 1, sizeof *s->shapes);
    if (!s->shapes) return nomem(c);
    for (size_t i = 0; i < n; ++i) {
        s->nshapes = (int)i + 1;
        IN_INDEX(c, i, read_shape(c, json_array_get(v, i), &s->shapes[i]));
    }
    return HZ_OK;
}

/* ---------------------------------------------------------------------------------------
   DENSITY
   --------------------------------------------------------------------------------------- */

#define DENSE_MAX_CELLS (1ull << 30)

/* Raw little-endian float32, exactly n values; NaN, infinite and negative values become 0
   and are counted in one warning. */
static hz_status read_raw(ctx *c, dens_field *f, size_t n) {
    struct stat st;
    TRY(check_readable(c, f->file, &st));
    if ((unsigned long long)st.st_size != 4ull * n)
        return bad(c, "\"%s\" is %lld bytes, expected %llu (4 x %d x %d x %d)", f->file, (long long)st.st_size,
                   4ull * n, f->res[0], f->res[1], f->res[2]);
    f->values = mem_alloc(n * sizeof *f->values);
    if (!f->values) return nomem(c);
    FILE *fp = fopen(f->file, "rb");
    if (!fp) return bad(c, "cannot read \"%s\": %s", f->file, strerror(errno));
    size_t got = fread(f->values, sizeof *f->values, n, fp);
    int read_err = ferror(fp);
    fclose(fp);
    if (got != n)
        return fail(c, HZ_ERR_IO, "cannot read \"%s\": %s", f->file, read_err ? strerror(EIO) : "file shrank");
    unsigned long long dropped = 0;
    for (size_t i = 0; i < n; ++i) {
        const unsigned char *b = (const unsigned char *)&f->values[i];
        uint32_t u = (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
        float x;
        memcpy(&x, &u, sizeof x);
        if (!(x >= 0) || isinf(x)) {
            x = 0;
            ++dropped;
        }
        f->values[i] = x;
    }
    if (dropped)
        scene_warn(c->s, "%s: %s: %llu NaN, infinite or negative values in \"%s\" were set to 0", c->file, c->where,
                   dropped, f->file);
    return HZ_OK;
}

static hz_status read_values(ctx *c, const json_t *v, dens_field *f, size_t n) {
    if (!json_is_array(v)) return bad(c, "expected an array of numbers, got %s", kind(v));
    if (json_array_size(v) != n)
        return bad(c, "expected %zu values (%d x %d x %d), got %zu", n, f->res[0], f->res[1], f->res[2],
                   json_array_size(v));
    f->values = mem_alloc(n * sizeof *f->values);
    if (!f->values) return nomem(c);
    for (size_t i = 0; i < n; ++i) {
        const json_t *e = json_array_get(v, i);
        double d = json_is_number(e) ? json_number_value(e) : -1;
        if (d >= 0 && d <= FLT_MAX) { /* the fast path; anything else explains itself below */
            f->values[i] = (float)d;
            continue;
        }
        IN_INDEX(c, i, read_number(c, e, NONNEG, &f->values[i]));
    }
    return HZ_OK;
}

static hz_status read_dense(ctx *c, const json_t *o, dens_field *f) {
    json_t *res, *values, *file;
    TRY(field(c, o, "resolution", REQ, &res));
    size_t mark = enter_key(c, "resolution");
    if (!json_is_array(res) || json_array_size(res) != 3)
        return json_is_array(res) ? bad(c, "expected 3 integers [nx, ny, nz], got %zu", json_array_size(res))
                                  : bad(c, "expected an array of 3 integers [nx, ny, nz], got %s", kind(res));
    for (size_t i = 0; i < 3; ++i) {
        long long r = 0;
        IN_INDEX(c, i, read_int(c, json_array_get(res, i), 1, (long long)DENSE_MAX_CELLS, &r));
        f->res[i] = (int)r;
    }
    unsigned long long cells = (unsigned long long)f->res[0] * (unsigned long long)f->res[1] * (unsigned long long)f->res[2];
    if (cells > DENSE_MAX_CELLS) return bad(c, "%d x %d x %d is %llu cells, more than 2^30", f->res[0], f->res[1], f->res[2], cells);
    leave(c, mark);
    TRY(get_box(c, o, "bounds", &f->bounds));
    TRY(field(c, o, "values", OPT, &values));
    TRY(field(c, o, "file", OPT, &file));
    if (values && file) return bad(c, "give values or file, not both");
    if (!values && !file) return bad(c, "missing required key \"values\" or \"file\"");
    if (values) {
        IN_KEY(c, "values", read_values(c, values, f, (size_t)cells));
    } else {
        const char *rel;
        TRY(get_string(c, o, "file", REQ, 0, NULL, &rel));
        IN_KEY(c, "file", resolve(c, rel, &f->file));
        IN_KEY(c, "file", read_raw(c, f, (size_t)cells));
    }
    return HZ_OK;
}

/* density.velocity (an extension): {"grid": "vel", "scale": 1, "time": 0}; the grid itself
   is opened with the density (dens_prepare). The camera is read before the volumes: its
   shutter is the window the bounds grow for until scene_build_aggregates sets it again. */
static hz_status read_velocity(ctx *c, const json_t *o, dens_field *f) {
    static const char *const keys[] = {"grid", "scale", "time", NULL};
    const char *grid;
    TRY(check_object(c, o, keys, ""));
    TRY(get_string(c, o, "grid", OPT, 0, "vel", &grid));
    IN_KEY(c, "grid", copy_name(c, f->vel_grid, grid));
    TRY(get_float(c, o, "scale", OPT, 1, ANY, &f->vel_scale));
    TRY(get_float(c, o, "time", OPT, 0, ANY, &f->vel_time));
    f->vel_window[0] = c->s->cam.shutter[0];
    f->vel_window[1] = c->s->cam.shutter[1];
    return HZ_OK;
}

/* A "callback" density (DENS_CALLBACK): only a scene built by calls has one, its functions
   kept beside the document (hz_set_density_callbacks); in a file the type is unknown. */
static hz_status read_callback(ctx *c, const json_t *o, dens_field *f) {
    TRY(get_box(c, o, "bounds", &f->bounds));
    const scene_source *src = c->src;
    const hz_density_callbacks *cb = c->volume < src->ncallbacks ? src->callbacks[c->volume] : NULL;
    if (!cb) return bad(c, "a \"callback\" density needs its functions: hz_set_density_callbacks on this volume");
    f->cb_value = cb->value;
    f->cb_range = cb->range;
    f->cb_user = cb->user;
    return HZ_OK;
}

static hz_status read_density(ctx *c, const json_t *o, dens_field *f) {
    static const char *const types[] = {"constant", "sphere", "dense", "nanovdb", "noise", "openvdb", "callback"};
    static const char *const keys[][8] = {
        {"type", "value", "bounds", NULL},
        {"type", "value", "radius", "falloff", NULL},
        {"type", "resolution", "bounds", "values", "file", NULL},
        {"type", "file", "grid", "velocity", NULL},
        {"type", "bounds", "frequency", "octaves", "seed", "coverage", "sharpness", NULL},
        {"type", "file", "grid", "velocity", "level_set", NULL},
        {"type", "bounds", NULL},
    };
    static const char *const what[] = {" for a constant density", " for a sphere density", " for a dense density",
                                       " for a nanovdb density", " for a noise density", " for an openvdb density",
                                       " for a callback density"};
    static const char *const level_sets[] = {"refuse", "fog"};
    int api = c->src->callbacks != NULL; /* a scene built by calls may have callback densities */
    TRY(expect_object(c, o));
    TRY(get_enum(c, o, "type", REQ, 0, types, api ? 7 : 6,
                 api ? "callback, constant, dense, nanovdb, noise, openvdb, sphere"
                     : "constant, dense, nanovdb, noise, openvdb, sphere",
                 &f->type));
    TRY(check_keys(c, o, keys[f->type], what[f->type]));
    switch (f->type) {
    case DENS_CONSTANT:
        TRY(get_float(c, o, "value", OPT, 1, NONNEG, &f->value));
        TRY(get_box(c, o, "bounds", &f->bounds));
        break;
    case DENS_SPHERE:
        TRY(get_float(c, o, "value", OPT, 1, NONNEG, &f->value));
        TRY(get_float(c, o, "radius", REQ, 0, POSITIVE, &f->radius));
        TRY(get_float(c, o, "falloff", OPT, 0, (frange){0, f->radius, 0, 0}, &f->falloff));
        f->bounds.lo = v3s(-f->radius);
        f->bounds.hi = v3s(f->radius);
        break;
    case DENS_DENSE:
        TRY(read_dense(c, o, f));
        break;
    case DENS_CALLBACK:
        TRY(read_callback(c, o, f));
        break;
    case DENS_NANOVDB:
    case DENS_OPENVDB: {
        const char *grid;
        json_t *vel;
        TRY(get_file(c, o, "file", REQ, &f->file));
        if (f->type == DENS_OPENVDB) TRY(get_enum(c, o, "level_set", OPT, 0, level_sets, 2, "fog, refuse", &f->level_set_fog));
        TRY(get_string(c, o, "grid", OPT, 0, "density", &grid));
        IN_KEY(c, "grid", copy_name(c, f->grid, grid));
        TRY(field(c, o, "velocity", OPT, &vel));
        if (vel) IN_KEY(c, "velocity", read_velocity(c, vel, f));
        break;
    }
    default: { /* DENS_NOISE */
        long long seed;
        TRY(get_box(c, o, "bounds", &f->bounds));
        TRY(get_float(c, o, "frequency", OPT, 1, POSITIVE, &f->frequency));
        TRY(get_int(c, o, "octaves", 5, 1, 12, &f->octaves));
        TRY(get_ll(c, o, "seed", 0, 0, UINT32_MAX, &seed));
        f->seed = (uint32_t)seed;
        TRY(get_float(c, o, "coverage", OPT, 0.5f, UNIT, &f->coverage));
        TRY(get_float(c, o, "sharpness", OPT, 4, POSITIVE, &f->sharpness));
        break;
    }
    }
    return HZ_OK;
}

/* ---------------------------------------------------------------------------------------
   volumes
   --------------------------------------------------------------------------------------- */

/* {color, scale}, {grid: "temperature", scale, mode: "blackbody", temperature_scale,
   temperature_offset} or {grid, color, scale}. */
static hz_status read_emission(ctx *c, const json_t *o, volume *v) {
    static const char *const keys[][6] = {
        {"color", "scale", NULL},                                                  /* EMIT_COLOR */
        {"grid", "scale", "mode", "temperature_scale", "temperature_offset", NULL}, /* EMIT_BLACKBODY */
        {"grid", "color", "scale", NULL},                                          /* EMIT_GRID */
    };
    static const char *const what[] = {" for colour emission", " for blackbody emission", " for grid emission"};
    emission *e = &v->emit;
    const char *grid, *mode;
    json_t *color;
    TRY(expect_object(c, o));
    TRY(get_string(c, o, "grid", OPT, 0, NULL, &grid));
    TRY(get_string(c, o, "mode", OPT, 0, NULL, &mode));
    TRY(field(c, o, "color", OPT, &color));
    if (mode) {
        if (strcmp(mode, "blackbody")) {
            enter_key(c, "mode");
            return bad(c, "unknown mode \"%s\" (expected blackbody)", mode);
        }
        e->type = EMIT_BLACKBODY;
    } else if (grid) {
        e->type = !strcmp(grid, "temperature") && !color ? EMIT_BLACKBODY : EMIT_GRID;
    } else {
        e->type = EMIT_COLOR;
    }
    TRY(check_keys(c, o, keys[e->type - 1], what[e->type - 1]));
    if (e->type != EMIT_COLOR) {
        if (!grid) grid = "temperature";
        IN_KEY(c, "grid", copy_name(c, e->grid, grid));
        if (!dens_is_grid(&v->density)) {
            if (json_object_get(o, "grid")) enter_key(c, "grid");
            return bad(c, "emission from a grid needs a nanovdb or openvdb density");
        }
    }
    TRY(get_rgb(c, o, "color", v3s(1), 0, &e->color));
    TRY(get_float(c, o, "scale", OPT, 1, NONNEG, &e->scale));
    /* kelvin = grid value · temperature_scale + temperature_offset */
    TRY(get_float(c, o, "temperature_scale", OPT, 1, NONNEG, &e->temperature_scale));
    TRY(get_float(c, o, "temperature_offset", OPT, 0, ANY, &e->temperature_offset));
    if (e->type == EMIT_COLOR) {
        v->emit_radiance = v3_scale(e->color, e->scale);
        if (!isfinite(v3_maxc(v->emit_radiance))) return bad(c, "color x scale is not finite");
    }
    return HZ_OK;
}

static hz_status read_volume_lights(ctx *c, const json_t *a, volume *v) {
    const hz_scene *s = c->s;
    if (!json_is_array(a)) return bad(c, "expected an array of light names, got %s", kind(a));
    size_t n = json_array_size(a);
    if (n > INT_MAX) return bad(c, "too many lights");
    v->lights = mem_alloc((n ? n : 1) * sizeof *v->lights);
    if (!v->lights) return nomem(c);
    for (size_t i = 0; i < n; ++i) {
        const char *name = NULL;
        size_t mark = enter_index(c, i);
        TRY(read_string(c, json_array_get(a, i), 0, &name));
        int l = 0;
        while (l < s->nlights && strcmp(s->lights[l].name, name)) ++l;
        if (l == s->nlights) return bad(c, "unknown light \"%s\" (lights are linked by their name)", name);
        for (size_t j = 0; j < i; ++j)
            if (v->lights[j] == l) return bad(c, "light \"%s\" is listed twice", name);
        v->lights[i] = l;
        leave(c, mark);
    }
    v->nlights = (int)n;
    return HZ_OK;
}

/* albedo (one extinction, split per channel), or scattering and absorption (an extinction per
   channel, docs/scene-format-extensions.md), and the colour grid that multiplies scattering. */
static hz_status read_coefficients(ctx *c, const json_t *o, volume *v) {
    json_t *albedo, *scat, *absorb, *grid;
    TRY(field(c, o, "albedo", OPT, &albedo));
    TRY(field(c, o, "scattering", OPT, &scat));
    TRY(field(c, o, "absorption", OPT, &absorb));
    TRY(field(c, o, "color_grid", OPT, &grid));
    if (albedo && (scat || absorb)) {
        enter_key(c, scat ? "scattering" : "absorption");
        return bad(c, "give albedo, or scattering and absorption, not both");
    }
    TRY(get_rgb(c, o, "albedo", v3s(0.9f), 1, &v->albedo));
    v->chroma = scat || absorb;
    if (!v->chroma) {
        if (grid) {
            enter_key(c, "color_grid");
            return bad(c, "a colour grid multiplies scattering: give scattering (and absorption) instead of albedo");
        }
        return HZ_OK;
    }
    TRY(get_rgb(c, o, "scattering", v3s(0), 0, &v->scattering));
    TRY(get_rgb(c, o, "absorption", v3s(0), 0, &v->absorption));
    vec3 k = v3_add(v->scattering, v->absorption);
    v->albedo = v3(k.x > 0 ? v->scattering.x / k.x : 0, k.y > 0 ? v->scattering.y / k.y : 0,
                   k.z > 0 ? v->scattering.z / k.z : 0);
    if (grid) {
        const char *name;
        TRY(get_string(c, o, "color_grid", REQ, 0, NULL, &name));
        if (!dens_is_grid(&v->density)) {
            enter_key(c, "color_grid");
            return bad(c, "a colour grid comes from the density's file: the density must be of type nanovdb or openvdb");
        }
        IN_KEY(c, "color_grid", copy_name(c, v->color_grid_name, name));
    }
    return HZ_OK;
}

static hz_status read_volume(ctx *c, const json_t *o, volume *v) {
    static const char *const keys[] = {"name",       "aggregate", "density",   "density_scale", "albedo",
                                       "anisotropy", "emission",  "transform", "motion",        "visibility",
                                       "matte",      "lights",    "scattering", "absorption",   "color_grid",
                                       NULL};
    hz_scene *s = c->s;
    v->nlights = -1;
    TRY(check_object(c, o, keys, ""));
    const char *name, *agg;
    TRY(get_string(c, o, "name", OPT, 1, "", &name));
    IN_KEY(c, "name", copy_name(c, v->name, name));
    TRY(get_string(c, o, "aggregate", OPT, 0, "global", &agg));
    v->aggregate = find_aggregate(s, agg);
    if (v->aggregate < 0) {
        enter_key(c, "aggregate");
        return bad(c, "unknown aggregate \"%s\" (declare it under aggregates)", agg);
    }
    json_t *d, *e, *l;
    TRY(field(c, o, "density", REQ, &d));
    IN_KEY(c, "density", read_density(c, d, &v->density));
    TRY(get_float(c, o, "density_scale", OPT, 1, NONNEG, &v->density_scale));
    TRY(read_coefficients(c, o, v));
    TRY(get_float(c, o, "anisotropy", OPT, 0, (frange){-1, 1, 1, 1}, &v->anisotropy));
    TRY(field(c, o, "emission", OPT, &e));
    v->emit.type = EMIT_NONE;
    if (e) IN_KEY(c, "emission", read_emission(c, e, v));
    TRY(get_placement(c, o, &v->xf));
    v->to_world = v->xf.s[0].x;
    xf_inverse(v->to_world, &v->to_local); /* get_placement checked it is invertible */
    TRY(get_visibility(c, o, &v->visibility));
    TRY(get_bool(c, o, "matte", 0, &v->matte));
    if (v->matte && v->chroma) {
        enter_key(c, "matte");
        return bad(c, "a matte volume holds out with one extinction: give it albedo, not scattering and absorption");
    }
    TRY(field(c, o, "lights", OPT, &l));
    if (l) IN_KEY(c, "lights", read_volume_lights(c, l, v));
    return HZ_OK;
}

static hz_status read_volumes(ctx *c, const json_t *v) {
    hz_scene *s = c->s;
    if (!json_is_array(v)) return bad(c, "expected an array of volumes, got %s", kind(v));
    size_t n = json_array_size(v);
    if (n > INT_MAX) return bad(c, "too many volumes");
    s->volumes = mem_calloc(n ? n : 1, sizeof *s->volumes);
    if (!s->volumes) return nomem(c);
    for (size_t i = 0; i < n; ++i) {
        s->nvolumes = (int)i + 1;
        c->volume = i;
        IN_INDEX(c, i, read_volume(c, json_array_get(v, i), &s->volumes[i]));
    }
    return HZ_OK;
}


/* ---------------------------------------------------------------------------------------
   The scene
   --------------------------------------------------------------------------------------- */

/* Every "lightgroup:NAME" AOV names a group some light is in (else it is a typo). */
static hz_status check_lightgroups(ctx *c) {
    const hz_scene *s = c->s;
    for (int g = 0; g < s->render.nlightgroups; ++g) {
        int used = 0;
        for (int i = 0; i < s->nlights; ++i) used |= s->lights[i].group == g;
        if (used) continue;
        enter_key(c, "render");
        enter_key(c, "aovs");
        enter_index(c, (size_t)s->render.lightgroup_aov[g]);
        return bad(c, "no light has \"group\": \"%s\"", s->render.lightgroups[g]);
    }
    return HZ_OK;
}

static hz_status read_scene(ctx *c, const json_t *root) {
    static const char *const keys[] = {"format", "render", "camera", "lights", "materials",
                                       "shapes", "aggregates", "volumes", NULL};
    if (!json_is_object(root)) return bad(c, "expected a JSON object at the top level, got %s", kind(root));
    /* the format first: another version's keys would only confuse the messages below */
    const char *format;
    TRY(get_string(c, root, "format", REQ, 1, NULL, &format));
    if (strcmp(format, "haze-1")) {
        enter_key(c, "format");
        return bad(c, "unsupported format \"%s\" (expected \"haze-1\")", format);
    }
    TRY(check_keys(c, root, keys, ""));
    json_t *v;
    TRY(field(c, root, "render", OPT, &v));
    IN_KEY(c, "render", read_render(c, v));
    TRY(field(c, root, "camera", REQ, &v));
    IN_KEY(c, "camera", read_camera(c, v));
    TRY(field(c, root, "lights", OPT, &v));
    if (v) IN_KEY(c, "lights", read_lights(c, v));
    TRY(check_lightgroups(c));
    TRY(field(c, root, "aggregates", OPT, &v));
    IN_KEY(c, "aggregates", read_aggregates(c, v));
    TRY(field(c, root, "materials", OPT, &v));
    if (v) IN_KEY(c, "materials", read_materials(c, v));
    TRY(check_aggregates_seen(c));
    TRY(field(c, root, "shapes", OPT, &v));
    if (v) IN_KEY(c, "shapes", read_shapes(c, v));
    TRY(field(c, root, "volumes", OPT, &v));
    if (v) IN_KEY(c, "volumes", read_volumes(c, v));
    return HZ_OK;
}

/* s->path and s->dir: the file as given and its folder ("." when it has none). */
static hz_status set_paths(ctx *c, const char *path) {
    hz_scene *s = c->s;
    const char *slash = strrchr(path, '/');
    s->path = mem_strdup(path);
    if (!slash)
        s->dir = mem_strdup(".");
    else if (slash == path)
        s->dir = mem_strdup("/");
    else if ((s->dir = mem_alloc((size_t)(slash - path) + 1)) != NULL) { /* freed by mem_free: not strndup */
        memcpy(s->dir, path, (size_t)(slash - path));
        s->dir[slash - path] = '\0';
    }
    if (!s->path || !s->dir) return nomem(c);
    return HZ_OK;
}

/* s->path and s->dir of a scene read from text or a document: its name and base folder. */
static hz_status set_names(ctx *c, const char *name, const char *dir) {
    hz_scene *s = c->s;
    s->path = mem_strdup(name);
    s->dir = mem_strdup(dir && *dir ? dir : ".");
    if (!s->path || !s->dir) return nomem(c);
    return HZ_OK;
}

/* Reads the document root, keeping a reference to it where the source asks. */
static hz_status read_root(ctx *c, json_t *root) {
    hz_status st = read_scene(c, root);
    if (st == HZ_OK && c->src->keep) *c->src->keep = json_incref(root);
    return st;
}

static hz_status load_text(ctx *c, const char *text) {
    json_error_t jerr;
    json_t *root = json_loads(text, JSON_REJECT_DUPLICATES, &jerr);
    if (!root) {
        if (json_error_code(&jerr) == json_error_out_of_memory) return nomem(c);
        hz_errorf(c->err, HZ_ERR_PARSE, "%s:%d:%d: %s", c->file, jerr.line, jerr.column, jerr.text);
        return HZ_ERR_PARSE;
    }
    hz_status st = read_root(c, root);
    json_decref(root);
    return st;
}

static hz_status load(ctx *c, const char *path) {
    TRY(set_paths(c, path));
    /* jansson's own open error has no errno: look first, so the message says why */
    struct stat st;
    if (stat(path, &st) != 0) return fail(c, HZ_ERR_IO, "cannot read scene: %s", strerror(errno));
    if (S_ISDIR(st.st_mode)) return fail(c, HZ_ERR_IO, "cannot read scene: %s", strerror(EISDIR));
    FILE *f = fopen(path, "rb");
    if (!f) return fail(c, HZ_ERR_IO, "cannot read scene: %s", strerror(errno));
    fclose(f);
    json_error_t jerr;
    json_t *root = json_load_file(path, JSON_REJECT_DUPLICATES, &jerr);
    if (!root) {
        if (json_error_code(&jerr) == json_error_cannot_open_file)
            return fail(c, HZ_ERR_IO, "cannot read scene: %s", jerr.text);
        if (json_error_code(&jerr) == json_error_out_of_memory) return nomem(c);
        hz_errorf(c->err, HZ_ERR_PARSE, "%s:%d:%d: %s", path, jerr.line, jerr.column, jerr.text);
        return HZ_ERR_PARSE;
    }
    hz_status st_scene = read_root(c, root);
    json_decref(root);
    return st_scene;
}

hz_status scene_load_source(hz_scene *s, const scene_source *src, hz_error *err) {
    ctx c;
    memset(&c, 0, sizeof c);
    c.s = s;
    c.err = err;
    c.src = src;
    c.frame = src->has_frame ? src->frame : -1;
    hz_status st;
    if (src->path) {
        c.file = src->path;
        st = load(&c, src->path);
    } else {
        c.file = src->name ? src->name : "<text>";
        st = set_names(&c, c.file, src->dir);
        if (st == HZ_OK) st = src->text ? load_text(&c, src->text) : read_root(&c, (json_t *)src->root);
    }
    if (st != HZ_OK) scene_free_contents(s);
    else s->frame = c.frame;
    return st;
}

hz_status scene_load_json(hz_scene *s, const char *path, hz_error *err) {
    scene_source src;
    memset(&src, 0, sizeof src);
    src.path = path;
    return scene_load_source(s, &src, err);
}

hz_status scene_load_view(hz_scene *s, const json_t *root, const char *name, hz_error *err) {
    scene_source src;
    memset(&src, 0, sizeof src);
    ctx c;
    memset(&c, 0, sizeof c);
    c.s = s;
    c.err = err;
    c.src = &src;
    c.file = name;
    c.frame = s->frame; /* the loaded scene's, which the caller copies in */
    json_t *v;
    /* as read_scene reads them, in its order */
    TRY(field(&c, root, "render", OPT, &v));
    IN_KEY(&c, "render", read_render(&c, v));
    TRY(field(&c, root, "camera", REQ, &v));
    IN_KEY(&c, "camera", read_camera(&c, v));
    TRY(field(&c, root, "lights", OPT, &v));
    if (v) IN_KEY(&c, "lights", read_lights(&c, v));
    return HZ_OK;
}

/* ---------------------------------------------------------------------------------------
   Overrides and freeing
   --------------------------------------------------------------------------------------- */

hz_status scene_apply_overrides(hz_scene *s, const hz_overrides *ov, hz_error *err) {
    render_params *r = &s->render;
    if (ov->threads > 4096) {
        hz_errorf(err, HZ_ERR_INVALID, "--threads: must be <= 4096, got %d", ov->threads);
        return HZ_ERR_INVALID;
    }
    if (ov->width > 65536 || ov->height > 65536) {
        hz_errorf(err, HZ_ERR_INVALID, "--resolution: width and height must be <= 65536, got %dx%d", ov->width,
                  ov->height);
        return HZ_ERR_INVALID;
    }
    if (ov->output && !*ov->output) {
        hz_errorf(err, HZ_ERR_INVALID, "--output: must not be empty");
        return HZ_ERR_INVALID;
    }
    if (ov->output) {
        char *out = mem_strdup(ov->output); /* relative to the working folder, as a command-line path */
        if (!out) {
            hz_errorf(err, HZ_ERR_NOMEM, "--output: out of memory");
            return HZ_ERR_NOMEM;
        }
        mem_free(r->output);
        r->output = out;
    }
    if (ov->spp > 0) r->spp = ov->spp;
    if (ov->threads >= 0) r->threads = ov->threads;
    if (ov->seed >= 0) r->seed = (uint64_t)ov->seed;
    if (ov->width > 0) r->width = ov->width;
    if (ov->height > 0) r->height = ov->height;
    return HZ_OK;
}

void scene_free_contents(hz_scene *s) {
    if (!s) return;
    mem_free(s->path);
    mem_free(s->dir);
    mem_free(s->render.output);
    for (int i = 0; s->lights && i < s->nlights; ++i) mem_free(s->lights[i].map);
    mem_free(s->lights);
    mem_free(s->materials);
    for (int i = 0; s->shapes && i < s->nshapes; ++i) mem_free(s->shapes[i].file);
    mem_free(s->shapes);
    if (s->aggregates) {
        for (int i = 0; i < s->naggregates; ++i) accel_free(&s->aggregates[i]);
        mem_free(s->aggregates);
    }
    mem_free(s->aggregate_names);
    mem_free(s->aggregate_octree);
    for (int i = 0; s->volumes && i < s->nvolumes; ++i) {
        dens_free(&s->volumes[i].density);
        mem_free(s->volumes[i].lights);
    }
    mem_free(s->volumes);
    /* the API's fields (scene.h) are not the scene's contents: they stay */
    struct hz_context *ctx = s->ctx;
    struct mem_account *account = s->account;
    atomic_int *stop_flag = s->stop_flag;
    int threads = s->default_threads;
    hz_message_fn message = s->message;
    void *message_user = s->message_user;
    struct scene_build *build = s->build;
    struct scene_edit *edit = s->edit;
    memset(s, 0, sizeof *s);
    s->ctx = ctx;
    s->account = account;
    s->stop_flag = stop_flag;
    s->default_threads = threads;
    s->message = message;
    s->message_user = message_user;
    s->build = build;
    s->edit = edit;
}
