/* api: the public hz_* entry points of scenes: load from a file or text on a context (parse,
   prepare volumes, build aggregates), render, write, and the facts that `haze info` prints. */
#include <jansson.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "clock.h"
#include "mem.h"
#include "api.h"
#include "builder.h"
#include "scene_edit.h"
#include "accel.h"
#include "film.h"
#include "light.h"
#include "nanovdb.h"
#include "surface.h"
#include "render.h"
#include "volume.h"
#include "vlight.h"

void hz_overrides_init(hz_overrides *o) {
    memset(o, 0, sizeof *o);
    o->size = sizeof *o;
    o->spp = -1;
    o->threads = -1;
    o->seed = -1;
    o->width = o->height = -1;
    o->output = NULL;
}

/* The grids of volume i, each with the key that names it (and the name it was asked by). */
static int volume_grids(const volume *v, int i, const struct nvdb_grid *g[4], char keys[4][64], const char *asked[4]) {
    int n = 0;
    if (v->density.vdb) {
        asked[n] = v->density.grid;
        g[n] = v->density.vdb;
        snprintf(keys[n++], 64, "volumes[%d].density", i);
    }
    if (v->density.vel) {
        asked[n] = v->density.vel_grid;
        g[n] = v->density.vel;
        snprintf(keys[n++], 64, "volumes[%d].density.velocity", i);
    }
    if (v->emit_grid) {
        asked[n] = v->emit.grid;
        g[n] = v->emit_grid;
        snprintf(keys[n++], 64, "volumes[%d].emission", i);
    }
    if (v->color_grid) {
        asked[n] = v->color_grid_name;
        g[n] = v->color_grid;
        snprintf(keys[n++], 64, "volumes[%d].color_grid", i);
    }
    return n;
}

/* "name[N]": one of several grids of a name, picked on purpose */
static int picks_one(const char *name) {
    size_t n = strlen(name);
    return n > 3 && name[n - 1] == ']' && strchr(name, '[');
}

/* Whether grid g belongs to a volume before i (its warnings are said once). */
static int seen_before(const hz_scene *s, int i, const struct nvdb_grid *g) {
    for (int j = 0; j < i; ++j) {
        const struct nvdb_grid *h[4];
        char k[4][64];
        const char *q[4];
        int n = volume_grids(&s->volumes[j], j, h, k, q);
        for (int a = 0; a < n; ++a)
            if (h[a] == g) return 1;
    }
    return 0;
}

/* Warnings about volume i's grids: a name that several grids of the file bear, and
   blackbody emission whose hottest voxel is too cold to glow (a 0..1 grid read as kelvin). */
static void warn_grids(hz_scene *s, const char *path, int i) {
    const volume *v = &s->volumes[i];
    const struct nvdb_grid *g[4];
    char keys[4][64];
    const char *asked[4];
    int n = volume_grids(v, i, g, keys, asked);
    for (int a = 0; a < n; ++a) {
        int dups = picks_one(asked[a]) ? 1 : nvdb_grid_duplicates(g[a]);
        if (dups < 2) continue;
        int seen = seen_before(s, i, g[a]); /* quadratic, but only over ambiguous names */
        for (int b = 0; b < a; ++b) seen |= g[b] == g[a];
        if (!seen)
            scene_warn(s, "%s: %s: %s holds %d grids named \"%s\": the first in the file is read (\"%s[1]\" names the second)",
                       path, keys[a], nvdb_grid_path(g[a]), dups, nvdb_grid_name(g[a]), nvdb_grid_name(g[a]));
    }
    if (v->emit.type == EMIT_BLACKBODY && v->emit_grid && nvdb_grid_active_voxels(v->emit_grid) > 0) {
        float lo, hi;
        nvdb_grid_value_range(v->emit_grid, &lo, &hi);
        double kelvin = fmax(hi, 0) * v->emit.temperature_scale + v->emit.temperature_offset;
        if (kelvin < 500)
            scene_warn(s, "%s: volumes[%d].emission: the hottest voxel of grid \"%s\" is %g K (%g x temperature_scale %g "
                       "+ temperature_offset %g), below 500 K: blackbody emission reads kelvin, so a 0..1 grid needs "
                       "temperature_scale and temperature_offset",
                       path, i, v->emit.grid, kelvin, fmax(hi, 0), v->emit.temperature_scale, v->emit.temperature_offset);
    }
}

/* ---------------------------------------------------------------- scenes on a context */

hz_status api_scene_new(hz_context *ctx, hz_scene **out, hz_error *err) {
    ctx = ctx_or_default(ctx);
    *out = NULL;
    CTX_ENTER(ctx);
    hz_scene *s = mem_calloc(1, sizeof *s);
    CTX_LEAVE();
    if (!s) {
        hz_errorf(err, HZ_ERR_NOMEM, "out of memory making a scene");
        return HZ_ERR_NOMEM;
    }
    ctx_retain(ctx);
    s->ctx = ctx;
    s->account = ctx_mem(ctx);
    s->stop_flag = &ctx->stop;
    atomic_init(&s->stop_render, 0);
    s->default_threads = ctx->threads;
    s->message = ctx->message;
    s->message_user = ctx->message_user;
    *out = s;
    return HZ_OK;
}

int api_build_threads(const hz_scene *s) { return s->render.threads > 0 ? s->render.threads : s->default_threads; }

hz_status api_film_create(const hz_scene *s, int width, int height, film **out, hz_error *err) {
    /* light groups (render.aovs "lightgroup:NAME") are layers lightgroup_NAME of the film */
    char layer_names[HZ_LIGHTGROUPS_MAX][HZ_LIGHTGROUP_NAME + 11];
    const char *layers[HZ_LIGHTGROUPS_MAX];
    for (int g = 0; g < s->render.nlightgroups; ++g) {
        snprintf(layer_names[g], sizeof layer_names[g], "lightgroup_%s", s->render.lightgroups[g]);
        layers[g] = layer_names[g];
    }
    hz_status st = film_create_layers(out, width, height, s->render.aovs, layers, s->render.nlightgroups, err);
    if (st == HZ_OK) (*out)->alpha = s->render.alpha; /* no alpha pass: no A channel either */
    if (st == HZ_OK && s->render.deep && (st = film_add_deep(*out, s->render.deep_samples, err)) != HZ_OK) {
        film_free(*out);
        *out = NULL;
    }
    return st;
}

hz_status api_scene_finish(hz_scene *s, const hz_overrides *ov, hz_error *err) {
    const char *path = s->path;
    double t0 = now_seconds();
    hz_status st = HZ_OK;
    if (ov) st = scene_apply_overrides(s, ov, err);
    /* every grid the volumes name from one file comes from one reading of it */
    nvdb_cache_hold();
    for (int i = 0; st == HZ_OK && i < s->nvolumes; ++i) {
        volume *v = &s->volumes[i];
        st = vol_prepare(v, err);
        if (st != HZ_OK) {
            char msg[sizeof err->message];
            snprintf(msg, sizeof msg, "%s", err->message);
            hz_errorf(err, st, "%s: volumes[%d]: %s", path, i, msg);
            break;
        }
        if (v->emit.type == EMIT_BLACKBODY || v->emit.type == EMIT_GRID) {
            /* the emission grid comes from the density's own file, in its local space */
            st = dens_open_grid(&v->density, v->emit.grid, NVDB_SCALAR, &v->emit_grid, err);
            if (st != HZ_OK) {
                char msg[sizeof err->message];
                snprintf(msg, sizeof msg, "%s", err->message);
                hz_errorf(err, st, "%s: volumes[%d].emission.grid: %s", path, i, msg);
                break;
            }
        }
        if (v->color_grid_name[0]) {
            st = dens_open_grid(&v->density, v->color_grid_name, NVDB_VEC3, &v->color_grid, err);
            if (st != HZ_OK) {
                char msg[sizeof err->message];
                snprintf(msg, sizeof msg, "%s", err->message);
                hz_errorf(err, st, "%s: volumes[%d].color_grid: %s", path, i, msg);
                break;
            }
        }
        if ((st = vol_prepare_chroma(v, err)) != HZ_OK) {
            char msg[sizeof err->message];
            snprintf(msg, sizeof msg, "%s", err->message);
            hz_errorf(err, st, "%s: volumes[%d]: %s", path, i, msg);
            break;
        }
        s->any_chroma |= v->chroma;
        long long nan = nvdb_nan_count(&v->density);
        if (nan) scene_warn(s, "%s: volumes[%d]: %s: %lld NaN or infinite voxels read as 0", path, i, v->density.file, nan);
        long long neg = nvdb_negative_count(&v->density);
        if (neg) scene_warn(s, "%s: volumes[%d]: %s: %lld negative voxels read as 0", path, i, v->density.file, neg);
        warn_grids(s, path, i);
    }
    nvdb_cache_release();
    for (int i = 0; st == HZ_OK && i < s->nvolumes; ++i) {
        volume *v = &s->volumes[i];
        s->any_matte |= v->matte;
        if (v->nlights < 0) continue;
        s->any_links = 1;
        v->linked = mem_calloc((size_t)(s->nlights > 0 ? s->nlights : 1), 1);
        if (!v->linked) {
            hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory", path);
            st = HZ_ERR_NOMEM;
            break;
        }
        for (int k = 0; k < v->nlights; ++k) v->linked[v->lights[k]] = 1;
    }
    s->load_seconds += now_seconds() - t0;
    if (st == HZ_OK) st = scene_build_aggregates(s, api_build_threads(s), err);
    if (st == HZ_OK && (st = surf_build(&s->surfaces, s, err)) != HZ_OK) {
        char msg[sizeof err->message];
        snprintf(msg, sizeof msg, "%s", err->message);
        hz_errorf(err, st, "%s: shapes: %s", path, msg);
    }
    if (st == HZ_OK) st = vl_prepare(s, err); /* volume lights: after volumes and aggregates */
    if (st == HZ_OK) st = light_prepare(s, err);
    if (st == HZ_OK) light_prepare_selection(s, s->naggregates > 0 ? s->aggregates[0].bounds : box_empty());
    if (st == HZ_OK) st = api_film_create(s, s->render.width, s->render.height, &s->film, err);
    return st;
}

/* Loads a scene from src on ctx, keeping what may change after load (scene_edit.c). */
static hz_status load_source(hz_context *ctx, const scene_source *src_in, const hz_overrides *ov, hz_scene **out,
                             hz_error *err) {
    *out = NULL;
    if (ov && ov->size != sizeof *ov)
        return ctx_failf(ctx, err, HZ_ERR_INVALID, "hz_overrides.size is %zu, expected %zu (hz_overrides_init sets it)",
                         ov->size, sizeof *ov);
    hz_scene *s;
    hz_status st = api_scene_new(ctx, &s, err);
    if (st != HZ_OK) return st;
    CTX_ENTER(s->ctx);
    scene_source src = *src_in;
    json_t *root = NULL;
    src.keep = &root;
    double t0 = now_seconds();
    st = scene_load_source(s, &src, err);
    s->load_seconds = now_seconds() - t0;
    if (st == HZ_OK) st = edit_init(s, root, err);
    json_decref(root);
    if (st == HZ_OK) st = api_scene_finish(s, ov, err);
    CTX_LEAVE();
    if (st != HZ_OK) {
        ctx_fail(s->ctx, st, err);
        hz_scene_free(s);
        return st;
    }
    *out = s;
    return HZ_OK;
}

hz_status hz_scene_load_file(hz_context *ctx, const char *path, const hz_overrides *ov, hz_scene **out,
                             hz_error *err) {
    API_ERR(err);
    if (!out || !path) {
        if (out) *out = NULL;
        return ctx_failf(ctx, err, HZ_ERR_INVALID, "hz_scene_load_file: %s is NULL", !path ? "path" : "out");
    }
    scene_source src;
    memset(&src, 0, sizeof src);
    src.path = path;
    return load_source(ctx, &src, ov, out, err);
}

hz_status hz_scene_load_frame(hz_context *ctx, const char *path, const hz_overrides *ov, int frame, hz_scene **out,
                              hz_error *err) {
    API_ERR(err);
    if (!out || !path || frame < -1 || frame > HZ_MAX_FRAME) {
        if (out) *out = NULL;
        return ctx_failf(ctx, err, HZ_ERR_INVALID, "hz_scene_load_frame: %s",
                         !path ? "path is NULL" : !out ? "out is NULL" : "frame must be -1 or 0 to HZ_MAX_FRAME");
    }
    scene_source src;
    memset(&src, 0, sizeof src);
    src.path = path;
    src.has_frame = frame >= 0;
    src.frame = frame >= 0 ? frame : 0;
    return load_source(ctx, &src, ov, out, err);
}

hz_status hz_scene_load(const char *path, const hz_overrides *ov, hz_scene **out, hz_error *err) {
    return hz_scene_load_file(NULL, path, ov, out, err);
}

hz_status hz_scene_load_text(hz_context *ctx, const char *text, const char *base_dir, const char *name,
                             const hz_overrides *ov, hz_scene **out, hz_error *err) {
    API_ERR(err);
    if (!out || !text) {
        if (out) *out = NULL;
        hz_errorf(err, HZ_ERR_INVALID, "hz_scene_load_text: %s is NULL", !text ? "text" : "out");
        return ctx_fail(ctx, HZ_ERR_INVALID, err);
    }
    scene_source src;
    memset(&src, 0, sizeof src);
    src.text = text;
    src.name = name ? name : "<text>";
    src.dir = base_dir;
    return load_source(ctx, &src, ov, out, err);
}

hz_context *hz_scene_context(const hz_scene *s) { return s ? s->ctx : NULL; }

void api_scene_clear(hz_scene *s) {
    edit_free(s);
    for (int i = 0; i < s->nvolumes; ++i) {
        mem_free(s->volumes[i].linked);
        s->volumes[i].linked = NULL;
        nvdb_grid_close(s->volumes[i].emit_grid);
        s->volumes[i].emit_grid = NULL;
        nvdb_grid_close(s->volumes[i].color_grid);
        s->volumes[i].color_grid = NULL;
    }
    mem_free(s->given_path);
    s->given_path = NULL;
    vl_free(s); /* volume lights */
    light_free_all(s);
    surf_free(s->surfaces);
    s->surfaces = NULL;
    if (s->film) film_free(s->film);
    s->film = NULL;
    scene_free_contents(s); /* keeps the API's fields */
    atomic_store(&s->stop_render, 0);
}

void hz_scene_free(hz_scene *s) {
    if (!s) return;
    hz_context *ctx = s->ctx;
    CTX_ENTER(ctx); /* mapped grids give their bytes back to the account that reserved them */
    api_scene_clear(s);
    build_free(s);
    mem_free(s);
    CTX_LEAVE();
    ctx_release(ctx);
}

/* A scene built by calls renders, writes and reads its film only once committed. */
static hz_status need_film(const hz_scene *s, const char *call, hz_error *err) {
    if (s && s->film) return HZ_OK;
    if (!s) hz_errorf(err, HZ_ERR_INVALID, "%s: the scene is NULL", call);
    else hz_errorf(err, HZ_ERR_INVALID, "%s: %s: the scene is not committed yet (hz_scene_commit)", s->path, call);
    return ctx_fail(s ? s->ctx : NULL, HZ_ERR_INVALID, err);
}

hz_status hz_render(hz_scene *s, hz_progress_fn progress, void *user, hz_stats *stats, hz_error *err) {
    API_ERR(err);
    hz_status st = need_film(s, "hz_render", err);
    if (st != HZ_OK) return st;
    double before = s->film_resumed ? s->resumed_seconds : 0;
    st = render_frame(s, progress, user, stats, err);
    if (st == HZ_OK) s->last_render_seconds = before + stats->render_seconds;
    return ctx_fail(s->ctx, st, err);
}

void hz_render_desc_init(hz_render_desc *d) {
    memset(d, 0, sizeof *d);
    d->size = sizeof *d;
}

/* The caller's progress, and its answer turned into this render's stop. */
typedef struct stop_progress {
    hz_scene *s;
    hz_progress_stop_fn fn;
    void *user;
} stop_progress;

static void progress_or_stop(void *u, uint64_t done, uint64_t total, double seconds) {
    stop_progress *p = u;
    if (p->fn(p->user, done, total, seconds)) atomic_store(&p->s->stop_render, 1);
}

hz_status hz_scene_render(hz_scene *s, const hz_render_desc *d, hz_stats *stats, hz_error *err) {
    API_ERR(err);
    hz_status st = need_film(s, "hz_scene_render", err);
    if (st != HZ_OK) return st;
    if (d && (st = ctx_check_size("hz_render_desc", d->size, sizeof *d, err)) != HZ_OK) return ctx_fail(s->ctx, st, err);
    if (!stats) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: hz_scene_render: stats is NULL", s->path);
        return ctx_fail(s->ctx, HZ_ERR_INVALID, err);
    }
    if ((st = ctx_check_size("hz_stats", stats->size, sizeof *stats, err)) != HZ_OK) return ctx_fail(s->ctx, st, err);
    stop_progress p = {s, d ? d->progress : NULL, d ? d->user : NULL};
    atomic_store(&s->stop_render, 0);
    st = hz_render(s, p.fn ? progress_or_stop : NULL, &p, stats, err);
    atomic_store(&s->stop_render, 0);
    return st;
}

void hz_set_time_limit(hz_scene *s, double seconds) { s->time_limit = seconds > 0 ? seconds : 0; }
void hz_set_deadline(hz_scene *s, double monotonic_seconds) {
    s->deadline = monotonic_seconds > 0 ? monotonic_seconds : 0;
}

static image_meta meta_of(const hz_scene *s, double seconds) {
    image_meta m;
    m.scene = hz_scene_name(s);
    m.seed = (unsigned long long)s->render.seed;
    m.spp = s->film->spp;
    m.spp_target = s->render.spp;
    m.render_seconds = seconds;
    m.stopped = !s->film->complete;
    m.exr_type = s->render.exr_type;
    m.compression = s->render.exr_compression;
    m.noise_target = s->render.noise_target;
    return m;
}

hz_status hz_write_exr(const hz_scene *s, const char *path, hz_error *err) {
    API_ERR(err);
    hz_status st = need_film(s, "hz_write_exr", err);
    if (st != HZ_OK) return st;
    image_meta m = meta_of(s, s->last_render_seconds);
    CTX_ENTER(s->ctx);
    st = film_write_exr(s->film, &m, path ? path : s->render.output, err);
    CTX_LEAVE();
    return ctx_fail(s->ctx, st, err);
}

hz_status hz_write_png(const hz_scene *s, const char *path, hz_error *err) {
    API_ERR(err);
    hz_status st = need_film(s, "hz_write_png", err);
    if (st != HZ_OK) return st;
    if (!path) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: hz_write_png: path is NULL", s->path);
        return ctx_fail(s->ctx, HZ_ERR_INVALID, err);
    }
    CTX_ENTER(s->ctx);
    st = film_write_png(s->film, path, err);
    CTX_LEAVE();
    return ctx_fail(s->ctx, st, err);
}

int hz_scene_deep(const hz_scene *s) { return s && s->film && s->film->deep > 0; }

hz_status hz_write_deep_exr(const hz_scene *s, const char *path, hz_error *err) {
    API_ERR(err);
    hz_status st = need_film(s, "hz_write_deep_exr", err);
    if (st != HZ_OK) return st;
    if (!path || !s->film->deep) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: hz_write_deep_exr: %s", s->path,
                  !path ? "path is NULL" : "the scene has no deep image (render.deep)");
        return ctx_fail(s->ctx, HZ_ERR_INVALID, err);
    }
    image_meta m = meta_of(s, s->last_render_seconds);
    CTX_ENTER(s->ctx);
    st = film_write_deep_exr(s->film, &m, path, err);
    CTX_LEAVE();
    return ctx_fail(s->ctx, st, err);
}

hz_status hz_write_preview(const hz_scene *s, const char *exr, const char *png, hz_error *err) {
    API_ERR(err);
    hz_status st = need_film(s, "hz_write_preview", err);
    if (st != HZ_OK) return st;
    image_meta m = meta_of(s, 0);
    m.stopped = 1;
    m.spp = (int)film_fewest(s->film);
    CTX_ENTER(s->ctx);
    st = exr ? film_write_exr(s->film, &m, exr, err) : HZ_OK;
    if (st == HZ_OK && png) st = film_write_png(s->film, png, err);
    CTX_LEAVE();
    return ctx_fail(s->ctx, st, err);
}

const char *hz_scene_output(const hz_scene *s) { return s->render.output; }
const char *hz_scene_name(const hz_scene *s) { return s->given_path ? s->given_path : s->path; }
int hz_scene_warning_count(const hz_scene *s) { return s->nwarnings; }
const char *hz_scene_warning(const hz_scene *s, int i) {
    return i >= 0 && i < s->nwarnings ? s->warnings[i] : NULL;
}
int hz_film_width(const hz_scene *s) { return s->film ? s->film->width : 0; }
int hz_film_height(const hz_scene *s) { return s->film ? s->film->height : 0; }

void hz_film_pixel(const hz_scene *s, int x, int y, double mean[4], double var_of_mean[4]) {
    const film *f = s->film;
    size_t p = (size_t)y * f->width + x;
    double n = film_samples(f, p) > 0 ? film_samples(f, p) : 1;
    for (int c = 0; c < 4; ++c) {
        mean[c] = f->sum[p * (size_t)f->nsums + (size_t)c] / n;
        var_of_mean[c] = film_var_of_mean(f, p, c);
    }
}

/* ---------------------------------------------------------------- info */

static const char *accel_name(int a) {
    return a == ACCEL_OCTREE ? "octree" : (a == ACCEL_GRID ? "grid" : "none");
}

static json_t *box_json(box3 b) {
    if (box_is_empty(b)) return json_null();
    return json_pack("[[fff][fff]]", b.lo.x, b.lo.y, b.lo.z, b.hi.x, b.hi.y, b.hi.z);
}

/* The distinct grids of the scene, in the order volumes first name them, and who uses each. */
typedef struct grid_use {
    const struct nvdb_grid *g;
    char users[512]; /* "volumes[0].density, volumes[1].density" */
} grid_use;

static int scene_grids(const hz_scene *s, grid_use **out) {
    int cap = 4 * (s->nvolumes > 0 ? s->nvolumes : 1), n = 0;
    grid_use *u = mem_calloc((size_t)cap, sizeof *u);
    *out = u;
    if (!u) return 0;
    for (int i = 0; i < s->nvolumes; ++i) {
        const struct nvdb_grid *g[4];
        char keys[4][64];
        const char *asked[4];
        int k = volume_grids(&s->volumes[i], i, g, keys, asked);
        for (int a = 0; a < k; ++a) {
            int j = 0;
            while (j < n && u[j].g != g[a]) ++j;
            if (j == n) u[n++].g = g[a];
            size_t len = strlen(u[j].users);
            if (len + 80 < sizeof u[j].users)
                snprintf(u[j].users + len, sizeof u[j].users - len, "%s%s", len ? ", " : "", keys[a]);
            else if (!strstr(u[j].users, ", ..."))
                snprintf(u[j].users + len, sizeof u[j].users - len, ", ...");
        }
    }
    return n;
}

static json_t *grid_json(const grid_use *u) {
    const struct nvdb_grid *g = u->g;
    int lo[3], hi[3];
    nvdb_grid_index_bbox(g, lo, hi);
    float vlo, vhi;
    nvdb_grid_value_range(g, &vlo, &vhi);
    vec3 vs = nvdb_grid_voxel_size(g);
    uint64_t active = nvdb_grid_active_voxels(g);
    json_t *ib = active ? json_pack("[[iii][iii]]", lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]) : json_null();
    json_t *wb = active ? box_json(nvdb_grid_bounds(g)) : json_null();
    return json_pack("{s:s,s:s,s:s,s:s,s:s,s:s,s:[fff],s:o,s:o,s:I,s:[ff],s:s,s:I,s:s}", "file", nvdb_grid_path(g), "grid",
                     nvdb_grid_name(g), "format", nvdb_grid_format(g) == NVDB_FMT_OPENVDB ? "openvdb" : "nanovdb",
                     "value_type", nvdb_grid_type_name(g), "stored_as", nvdb_grid_source_type(g), "class",
                     nvdb_grid_class_name(g), "voxel_size", vs.x, vs.y, vs.z, "index_bounds", ib, "world_bounds", wb,
                     "active_voxels", (json_int_t)active, "value_range", (double)vlo, (double)vhi, "codec",
                     nvdb_grid_codec(g), "bytes", (json_int_t)nvdb_grid_bytes(g), "used_by", u->users);
}

static size_t grid_text(const grid_use *u, char *buf, size_t cap) {
    const struct nvdb_grid *g = u->g;
    int lo[3], hi[3];
    nvdb_grid_index_bbox(g, lo, hi);
    float vlo, vhi;
    nvdb_grid_value_range(g, &vlo, &vhi);
    vec3 vs = nvdb_grid_voxel_size(g);
    box3 w = nvdb_grid_bounds(g);
    uint64_t active = nvdb_grid_active_voxels(g);
    size_t n = 0;
#define GOUT(...) n += (size_t)snprintf(buf + n, n < cap ? cap - n : 0, __VA_ARGS__)
    GOUT("grid        \"%s\" of %s (%s, codec %s): %s in memory, stored as %s, %s\n", nvdb_grid_name(g), nvdb_grid_path(g),
         nvdb_grid_format(g) == NVDB_FMT_OPENVDB ? "openvdb" : "nanovdb", nvdb_grid_codec(g), nvdb_grid_type_name(g),
         nvdb_grid_source_type(g), nvdb_grid_class_name(g));
    GOUT("              voxel %g x %g x %g", vs.x, vs.y, vs.z);
    if (active)
        GOUT(", index [%d %d %d] .. [%d %d %d], world [%g %g %g] .. [%g %g %g]\n", lo[0], lo[1], lo[2], hi[0], hi[1], hi[2],
             w.lo.x, w.lo.y, w.lo.z, w.hi.x, w.hi.y, w.hi.z);
    else
        GOUT(", empty\n");
    GOUT("              %llu active voxels, values %g .. %g, %.2f MiB in memory\n", (unsigned long long)active, vlo, vhi,
         (double)nvdb_grid_bytes(g) / (1024.0 * 1024.0));
    GOUT("              used by %s\n", u->users);
#undef GOUT
    return n;
}

static json_t *info_object(const hz_scene *s) {
    box3 all = box_empty();
    for (int i = 0; i < s->nvolumes; ++i) all = box_union(all, s->volumes[i].world_bounds);
    json_t *aggs = json_array();
    for (int i = 0; i < s->naggregates; ++i) {
        const aggregate *a = &s->aggregates[i];
        json_t *o = json_pack("{s:s,s:i,s:o,s:s,s:f}", "name", a->name, "volumes", a->nvolumes, "bounds",
                              box_json(a->bounds), "accel", accel_name(a->accel), "build_seconds",
                              a->build_seconds);
        accel_info_json(a, o);
        json_array_append_new(aggs, o);
    }
    json_t *grids = json_array();
    grid_use *u;
    int ng = scene_grids(s, &u);
    for (int i = 0; i < ng; ++i) json_array_append_new(grids, grid_json(&u[i]));
    mem_free(u);
    const char *cam = s->cam.type == CAM_ORTHOGRAPHIC ? "orthographic" : "perspective";
    return json_pack("{s:s,s:{s:i,s:i,s:i,s:i,s:s},s:s,s:{s:i,s:i,s:i,s:i,s:i},s:o,s:o,s:o,s:f,s:f}",
                     "scene", s->path, "render", "width", s->render.width, "height", s->render.height, "spp",
                     s->render.spp, "max_depth", s->render.max_depth, "accel", accel_name(s->render.accel),
                     "camera", cam, "counts", "volumes", s->nvolumes, "lights", s->nlights, "shapes",
                     s->nshapes, "materials", s->nmaterials, "aggregates", s->naggregates, "bounds",
                     box_json(all), "grids", grids, "aggregates", aggs, "load_seconds", s->load_seconds,
                     "build_seconds", s->build_seconds);
}

char *hz_scene_info_json(const hz_scene *s, int pretty) {
    if (!s || !s->film) return NULL; /* not committed yet */
    json_t *o = info_object(s);
    char *txt = json_dumps(o, pretty ? JSON_INDENT(2) | JSON_PRESERVE_ORDER : JSON_COMPACT | JSON_PRESERVE_ORDER);
    json_decref(o);
    return txt;
}

char *hz_scene_info_text(const hz_scene *s) {
    if (!s || !s->film) return NULL; /* not committed yet */
    grid_use *u;
    int ng = scene_grids(s, &u);
    size_t cap = 4096 + (size_t)s->naggregates * 2048 + (size_t)ng * 2048;
    char *buf = malloc(cap) /* the caller frees it with free() */;
    if (!buf) {
        mem_free(u);
        return NULL;
    }
    size_t n = 0;
#define OUT(...) n += (size_t)snprintf(buf + n, n < cap ? cap - n : 0, __VA_ARGS__)
    OUT("scene       %s\n", s->path);
    OUT("image       %dx%d, %d spp, max depth %d, accel %s\n", s->render.width, s->render.height,
        s->render.spp, s->render.max_depth, accel_name(s->render.accel));
    OUT("camera      %s\n", s->cam.type == CAM_ORTHOGRAPHIC ? "orthographic" : "perspective");
    OUT("counts      %d volumes, %d lights, %d shapes, %d materials, %d aggregates\n", s->nvolumes,
        s->nlights, s->nshapes, s->nmaterials, s->naggregates);
    OUT("load        %.3f s, build %.3f s\n", s->load_seconds, s->build_seconds);
    for (int i = 0; i < ng && n < cap; ++i) n += grid_text(&u[i], buf + n, cap - n);
    mem_free(u);
    for (int i = 0; i < s->naggregates && n < cap; ++i) {
        const aggregate *a = &s->aggregates[i];
        OUT("aggregate   \"%s\": %d volumes, accel %s", a->name, a->nvolumes, accel_name(a->accel));
        if (!box_is_empty(a->bounds))
            OUT(", bounds [%g %g %g] .. [%g %g %g]", a->bounds.lo.x, a->bounds.lo.y, a->bounds.lo.z,
                a->bounds.hi.x, a->bounds.hi.y, a->bounds.hi.z);
        OUT("\n");
        n += accel_info_text(a, buf + n, n < cap ? cap - n : 0);
    }
#undef OUT
    if (n >= cap) buf[cap - 1] = '\0';
    return buf;
}
