/* test_api_context: contexts do not interfere. Two contexts with different memory limits load
   and render at the same time in two threads: the one whose limit is below the film fails with
   HZ_ERR_NOMEM, the other succeeds, and each context's count is exact (the bytes a lone load
   holds, to the byte, then 0), and the default context's count and peak never move (the
   threads an octree build starts count their scratch on the context that started them). A
   stop requested on one context stops its render and not the other's; a progress callback
   that returns non-zero stops only its own render. Messages (errors, warnings) reach the
   context's callback; the context's thread count is what render.threads 0 means; a released
   context lives while its scenes do; a grid file read by two contexts is counted by each. */
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <stdio.h>
#include <string.h>
#include "api_util.h"

static hz_error err;

static const char SCENE[] =
    "{\"format\": \"haze-1\", \"render\": {\"width\": 48, \"height\": 48, \"spp\": 2, \"threads\": 2},"
    " \"camera\": {\"transform\": [{\"translate\": [0, 0, 4]}]},"
    " \"lights\": [{\"type\": \"distant\", \"direction\": [0, -1, -1]}],"
    " \"volumes\": [{\"density\": {\"type\": \"noise\", \"bounds\": [[-1, -1, -1], [1, 1, 1]], \"octaves\": 3}},"
    "             {\"density\": {\"type\": \"dense\", \"resolution\": [2, 2, 2], \"bounds\": [[-1, -1, -1], [0, 0, 0]],"
    "              \"values\": [1, 2, 3, 4, 5, 6, 7, 8]}}]}";
/* the film: 48 x 48 pixels x 28 bytes (float sums of RGBA, their bfloat16 spreads, a count)
   = 64512 bytes, over SMALL_LIMIT */
#define FILM_BYTES 64512
#define SMALL_LIMIT 60000

static hz_context *context(size_t limit, int threads) {
    hz_context_desc d;
    hz_context_desc_init(&d);
    d.memory_limit = limit;
    d.threads = threads;
    hz_context *c = NULL;
    CHECK(hz_context_new(&d, &c, &err) == HZ_OK, "context: %s", err.message);
    return c;
}

/* ---------------------------------------------------------------- limits and counts */

typedef struct run {
    hz_context *ctx;
    int rounds;
    size_t expect_in_use;  /* after a load: what a lone load held (0: do not check) */
    int loaded, failed_nomem, rendered, count_wrong, leaked;
    char message[1024];
} run;

static void *load_and_render(void *arg) {
    run *r = arg;
    for (int k = 0; k < r->rounds; ++k) {
        hz_scene *s = NULL;
        hz_error e;
        hz_status st = hz_scene_load_text(r->ctx, SCENE, NULL, "ctx.json", NULL, &s, &e);
        if (st == HZ_OK) {
            ++r->loaded;
            if (r->expect_in_use && hz_context_memory_in_use(r->ctx) != r->expect_in_use) ++r->count_wrong;
            hz_stats stats;
            memset(&stats, 0, sizeof stats);
            stats.size = sizeof stats;
            if (hz_scene_render(s, NULL, &stats, &e) == HZ_OK && !stats.stopped) ++r->rendered;
            if (r->expect_in_use && hz_context_memory_in_use(r->ctx) != r->expect_in_use) ++r->count_wrong;
            hz_scene_free(s);
        } else {
            r->failed_nomem += st == HZ_ERR_NOMEM;
            snprintf(r->message, sizeof r->message, "%s", e.message);
        }
        if (hz_context_memory_in_use(r->ctx) != 0) ++r->leaked;
    }
    return NULL;
}

static void limits(void) {
    size_t default_before = hz_memory_in_use(), default_peak = hz_memory_peak();
    /* what one load holds, alone */
    hz_context *c = context(0, 0);
    hz_scene *s = NULL;
    CHECK(hz_scene_load_text(c, SCENE, NULL, "ctx.json", NULL, &s, &err) == HZ_OK, "lone load: %s", err.message);
    size_t held = hz_context_memory_in_use(c);
    CHECK(held > FILM_BYTES, "a lone load holds %zu bytes, less than its film", held);
    hz_scene_free(s);
    CHECK(hz_context_memory_in_use(c) == 0, "freed, the context still holds %zu bytes", hz_context_memory_in_use(c));
    hz_context_release(c);

    hz_context *a = context(0, 0), *b = context(SMALL_LIMIT, 0);
    CHECK(hz_context_memory_limit(b) == SMALL_LIMIT, "limit read back");
    run ra = {a, 4, held, 0, 0, 0, 0, 0, ""}, rb = {b, 4, 0, 0, 0, 0, 0, 0, ""};
    pthread_t ta, tb;
    pthread_create(&ta, NULL, load_and_render, &ra);
    pthread_create(&tb, NULL, load_and_render, &rb);
    pthread_join(ta, NULL);
    pthread_join(tb, NULL);
    CHECK(ra.loaded == 4 && ra.rendered == 4, "context without a limit: %d loads, %d renders of 4", ra.loaded, ra.rendered);
    CHECK(ra.count_wrong == 0, "context without a limit: %d counts differ from a lone load's %zu bytes", ra.count_wrong,
          held);
    CHECK(ra.leaked == 0 && rb.leaked == 0, "bytes left on a context after freeing: %d, %d", ra.leaked, rb.leaked);
    CHECK(rb.loaded == 0 && rb.failed_nomem == 4, "limited context: %d loads, %d out-of-memory failures of 4", rb.loaded,
          rb.failed_nomem);
    CHECK(strstr(rb.message, "memory limit") && au_one_line(rb.message), "limited context's message: %s", rb.message);
    CHECK(hz_context_memory_peak(b) <= SMALL_LIMIT, "the limited context peaked at %zu bytes, over its limit",
          hz_context_memory_peak(b));
    CHECK(hz_context_memory_peak(a) >= held, "peak %zu below what a load holds", hz_context_memory_peak(a));
    CHECK(hz_memory_in_use() == default_before, "the default context's count moved: %zu -> %zu", default_before,
          hz_memory_in_use());
    /* the octree builds' threads allocate scratch: it must be counted on the context that
       started them, never on the default one, even for a while */
    CHECK(hz_memory_peak() == default_peak, "the default context's peak moved: %zu -> %zu", default_peak,
          hz_memory_peak());
    hz_error last;
    CHECK(hz_context_last_error(b, &last) == HZ_ERR_NOMEM && !strcmp(last.message, rb.message), "last error: %s",
          last.message);
    CHECK(hz_context_last_error(a, &last) == HZ_OK, "the other context has an error: %s", last.message);
    hz_context_release(a);
    hz_context_release(b);
}

/* ---------------------------------------------------------------- stops */

/* A density whose value waits for a gate: the render it is in cannot finish before its
   progress callback has run, whatever the machine's speed. */
typedef struct gated {
    atomic_int open;
    hz_context *ctx;          /* to stop from the progress callback (or NULL) */
    int return_stop;          /* 1: the callback returns non-zero instead */
    atomic_int calls;
} gated;

static float gated_value(void *user, const float p[3]) {
    gated *g = user;
    while (!atomic_load(&g->open)) sched_yield();
    return p[0] * p[0] + p[1] * p[1] + p[2] * p[2] < 0.5f ? 1.0f : 0.0f;
}

static void gated_range(void *user, const float lo[3], const float hi[3], float *mn, float *mx) {
    (void)user;
    (void)lo;
    (void)hi;
    *mn = 0;
    *mx = 1;
}

static int gated_progress(void *user, uint64_t done, uint64_t total, double seconds) {
    gated *g = user;
    (void)done;
    (void)total;
    (void)seconds;
    atomic_fetch_add(&g->calls, 1);
    if (g->ctx) hz_context_request_stop(g->ctx);
    atomic_store(&g->open, 1);
    return g->return_stop;
}

static hz_scene *gated_scene(hz_context *ctx, gated *g) {
    hz_scene *s = NULL;
    hz_object *r, *c, *l, *v;
    CHECK(hz_scene_new(ctx, NULL, "gated", &s, &err) == HZ_OK, "%s", err.message);
    hz_object_new(s, HZ_KIND_RENDER, NULL, &r, &err);
    hz_set_int(r, "width", 32);
    hz_set_int(r, "height", 32);
    hz_set_int(r, "spp", 32);
    hz_set_int(r, "threads", 2);
    hz_object_new(s, HZ_KIND_CAMERA, NULL, &c, &err);
    hz_set_vec3(c, "transform[0].translate", 0, 0, 4);
    hz_object_new(s, HZ_KIND_LIGHT, NULL, &l, &err);
    hz_set_string(l, "type", "environment");
    hz_object_new(s, HZ_KIND_VOLUME, NULL, &v, &err);
    hz_density_callbacks cb = {sizeof cb, gated_value, gated_range, {-1, -1, -1}, {1, 1, 1}, g};
    hz_set_density_callbacks(v, &cb);
    CHECK(hz_scene_commit(s, NULL, &err) == HZ_OK, "gated commit: %s", err.message);
    return s;
}

typedef struct render_job {
    hz_scene *s;
    gated *g; /* progress through it, or NULL */
    hz_stats stats;
    hz_status st;
} render_job;

static void *render_thread(void *arg) {
    render_job *j = arg;
    hz_render_desc d;
    hz_render_desc_init(&d);
    if (j->g) {
        d.progress = gated_progress;
        d.user = j->g;
    }
    memset(&j->stats, 0, sizeof j->stats);
    j->stats.size = sizeof j->stats;
    hz_error e;
    j->st = hz_scene_render(j->s, &d, &j->stats, &e);
    return NULL;
}

static void stops(void) {
    hz_context *a = context(0, 0), *b = context(0, 0);
    /* b stops itself from its progress callback while a renders */
    gated g;
    atomic_init(&g.open, 0);
    atomic_init(&g.calls, 0);
    g.ctx = b;
    g.return_stop = 0;
    hz_scene *sa = NULL, *sb = gated_scene(b, &g);
    CHECK(hz_scene_load_text(a, SCENE, NULL, "ctx.json", NULL, &sa, &err) == HZ_OK, "%s", err.message);
    if (!sa || !sb) return;
    render_job ja = {sa, NULL, {0}, HZ_OK}, jb = {sb, &g, {0}, HZ_OK};
    pthread_t ta, tb;
    pthread_create(&tb, NULL, render_thread, &jb);
    pthread_create(&ta, NULL, render_thread, &ja);
    pthread_join(ta, NULL);
    pthread_join(tb, NULL);
    CHECK(jb.st == HZ_OK && jb.stats.stopped == 1, "the stopped context's render: %s, stopped %d", hz_status_name(jb.st),
          jb.stats.stopped);
    CHECK(ja.st == HZ_OK && ja.stats.stopped == 0 && ja.stats.spp == ja.stats.spp_target,
          "the other context's render: %s, stopped %d, %d of %d spp", hz_status_name(ja.st), ja.stats.stopped,
          ja.stats.spp, ja.stats.spp_target);
    CHECK(hz_context_stop_requested(b) && !hz_context_stop_requested(a), "stop flags: a %d, b %d",
          hz_context_stop_requested(a), hz_context_stop_requested(b));
    /* the request stays until cleared: the next render on b stops at once */
    render_job again = {sb, NULL, {0}, HZ_OK};
    render_thread(&again);
    CHECK(again.stats.stopped == 1 && again.stats.spp == 0, "a render after the request: stopped %d, %d spp",
          again.stats.stopped, again.stats.spp);
    hz_context_clear_stop(b);
    /* the default context's stop (the CLI's signal handler) reaches neither */
    hz_request_stop();
    render_job ja2 = {sa, NULL, {0}, HZ_OK};
    render_thread(&ja2);
    CHECK(ja2.stats.stopped == 0, "hz_request_stop stopped a render on another context");
    CHECK(hz_stop_was_requested() && !hz_context_stop_requested(a), "default stop flag");
    hz_clear_stop();
    hz_scene_free(sb);

    /* a progress callback that returns non-zero stops its own render only, and not the next */
    gated h;
    atomic_init(&h.open, 0);
    atomic_init(&h.calls, 0);
    h.ctx = NULL;
    h.return_stop = 1;
    hz_scene *sh = gated_scene(b, &h);
    render_job jh = {sh, &h, {0}, HZ_OK};
    render_thread(&jh);
    CHECK(jh.st == HZ_OK && jh.stats.stopped == 1 && atomic_load(&h.calls) >= 1, "callback stop: %s, stopped %d",
          hz_status_name(jh.st), jh.stats.stopped);
    CHECK(!hz_context_stop_requested(b), "a callback's stop became the context's");
    render_job jh2 = {sh, NULL, {0}, HZ_OK};
    render_thread(&jh2);
    CHECK(jh2.stats.stopped == 0 && jh2.stats.spp == 32, "the render after a callback stop: stopped %d, %d spp",
          jh2.stats.stopped, jh2.stats.spp);
    hz_scene_free(sh);
    hz_scene_free(sa);
    hz_context_release(a);
    hz_context_release(b);
}

/* ---------------------------------------------------------------- messages, threads, lifetime */

typedef struct inbox {
    int errors, warnings;
    char last[1024];
} inbox;

static void collect(void *user, hz_message_level level, hz_status code, const char *message) {
    inbox *in = user;
    if (level == HZ_MESSAGE_ERROR && code != HZ_OK) ++in->errors;
    if (level == HZ_MESSAGE_WARNING && code == HZ_OK) ++in->warnings;
    snprintf(in->last, sizeof in->last, "%s", message);
}

static void messages_threads_lifetime(void) {
    inbox in = {0, 0, ""};
    hz_context_desc d;
    hz_context_desc_init(&d);
    d.message = collect;
    d.message_user = &in;
    d.threads = 3;
    hz_context *c = NULL;
    CHECK(hz_context_new(&d, &c, &err) == HZ_OK, "%s", err.message);
    hz_scene *s = NULL;
    CHECK(hz_scene_load_text(c, "{\"format\": \"haze-2\"}", NULL, "bad.json", NULL, &s, &err) == HZ_ERR_INVALID, "bad");
    CHECK(in.errors == 1 && !strcmp(in.last, err.message), "error message to the callback: %d, \"%s\"", in.errors,
          in.last);
    /* a warning: a raw dense file with a NaN */
    char raw[4096];
    snprintf(raw, sizeof raw, "%s/test_api_context_nan.raw", HZ_BUILD_DIR);
    FILE *f = fopen(raw, "wb");
    float vals[8] = {1, 1, 1, NAN, 1, 1, 1, 1};
    if (f) {
        fwrite(vals, sizeof vals, 1, f);
        fclose(f);
    }
    char json[1024];
    snprintf(json, sizeof json,
             "{\"format\": \"haze-1\", \"render\": {\"width\": 8, \"height\": 8, \"spp\": 1}, \"camera\": {},"
             " \"volumes\": [{\"density\": {\"type\": \"dense\", \"resolution\": [2, 2, 2],"
             " \"bounds\": [[-1, -1, -1], [1, 1, 1]], \"file\": \"test_api_context_nan.raw\"}}]}");
    CHECK(hz_scene_load_text(c, json, HZ_BUILD_DIR, "nan.json", NULL, &s, &err) == HZ_OK, "nan scene: %s", err.message);
    CHECK(in.warnings == 1 && strstr(in.last, "NaN") && hz_scene_warning_count(s) == 1, "warning: %d, \"%s\"",
          in.warnings, in.last);
    /* render.threads 0 means the context's 3 */
    hz_stats st;
    if (s && au_render(s, &st)) CHECK(st.threads == 3, "render threads %d, the context says 3", st.threads);
    /* released while its scene lives: the scene still renders, the context goes with it */
    hz_context_release(c);
    if (s) CHECK(au_render(s, &st) && st.threads == 3, "render after the context was released");
    CHECK(hz_scene_context(s) == c, "the scene's context");
    hz_scene_free(s);
}

/* A grid file read by two contexts: each reads and counts its own copy (the grid cache is per
   context), and freeing one context's scene leaves the other's count alone. */
static void grids(void) {
    char json[1024];
    snprintf(json, sizeof json,
             "{\"format\": \"haze-1\", \"render\": {\"width\": 8, \"height\": 8, \"spp\": 1}, \"camera\": {},"
             " \"volumes\": [{\"density\": {\"type\": \"nanovdb\", \"file\": \"%s/tests/data/houdini_smoke.nvdb\"}},"
             "             {\"density\": {\"type\": \"nanovdb\", \"file\": \"%s/tests/data/houdini_smoke.nvdb\"},"
             "              \"transform\": [{\"translate\": [1, 0, 0]}]}]}",
             HZ_SOURCE_DIR, HZ_SOURCE_DIR);
    hz_context *a = context(0, 0), *b = context(0, 0);
    hz_scene *sa = NULL, *sb = NULL;
    CHECK(hz_scene_load_text(a, json, NULL, "grid.json", NULL, &sa, &err) == HZ_OK, "%s", err.message);
    size_t held = hz_context_memory_in_use(a);
    CHECK(hz_scene_load_text(b, json, NULL, "grid.json", NULL, &sb, &err) == HZ_OK, "%s", err.message);
    CHECK(held > 2000000 && hz_context_memory_in_use(b) == held && hz_context_memory_in_use(a) == held,
          "each context counts its own grid once: %zu and %zu bytes", hz_context_memory_in_use(a),
          hz_context_memory_in_use(b));
    hz_scene_free(sa);
    hz_context_release(a); /* its account stays valid for anything still counted on it */
    CHECK(hz_context_memory_in_use(b) == held, "freeing the other context's scene moved this count: %zu",
          hz_context_memory_in_use(b));
    if (sb) CHECK(au_render(sb, NULL), "the second context's scene renders after the first went");
    hz_scene_free(sb);
    CHECK(hz_context_memory_in_use(b) == 0, "left: %zu", hz_context_memory_in_use(b));
    hz_context_release(b);
}

int main(void) {
    limits();
    grids();
    stops();
    messages_threads_lifetime();
    return tl_finish("test_api_context");
}
