/* test_api_walk: the public interval iterator and point sampling. For random rays, classes and
   times over scenes with an octree (world and camera space), a grid and the global majorant,
   with static, moving and class-limited volumes: the iterator yields exactly the segments of
   the internal walk (accel.h walk_begin/walk_next), and against the definition, at random
   points inside every interval the sampled extinction lies in [minorant, majorant], and in the
   gaps between intervals it is 0. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include "api_util.h"
#include "accel.h"
#include "scene.h"

static hz_error err;

static uint64_t state = 0x9e3779b97f4a7c15ull;
static double uniform(void) { /* splitmix64: fixed seed */
    uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return (double)((z ^ (z >> 31)) >> 11) / 9007199254740992.0;
}

static hz_scene *load(const char *accel, const char *space) {
    char json[4096];
    snprintf(json, sizeof json,
             "{\"format\": \"haze-1\", \"render\": {\"width\": 4, \"height\": 4, \"spp\": 1, \"threads\": 2,"
             " \"accel\": \"%s\", \"grid_resolution\": 8, \"octree\": {\"space\": \"%s\", \"threshold\": 0.3, \"max_depth\": 7}},"
             " \"camera\": {\"motion\": [{\"time\": 0, \"transform\": [{\"translate\": [0, 0, 5]}]},"
             "                          {\"time\": 1, \"transform\": [{\"translate\": [0.5, 0, 5]}]}]},"
             " \"volumes\": ["
             "  {\"density\": {\"type\": \"constant\", \"value\": 0.5, \"bounds\": [[-2, -0.5, -1], [2, 0.5, 1]]}},"
             "  {\"density\": {\"type\": \"sphere\", \"value\": 4, \"radius\": 0.75, \"falloff\": 0.5},"
             "   \"visibility\": {\"shadow\": false}, \"transform\": [{\"translate\": [1, 0.5, 0]}]},"
             "  {\"density\": {\"type\": \"noise\", \"bounds\": [[-1, -1, -1], [1, 1, 1]], \"octaves\": 3},"
             "   \"density_scale\": 3, \"visibility\": {\"camera\": false},"
             "   \"motion\": [{\"time\": 0, \"transform\": [{\"translate\": [-1.5, 0, 0]}]},"
             "              {\"time\": 1, \"transform\": [{\"rotate\": [40, 0, 1, 0]}, {\"translate\": [-0.5, 0.5, 0]}]}]},"
             "  {\"density\": {\"type\": \"dense\", \"resolution\": [3, 2, 2], \"bounds\": [[0, -1, -1], [3, 1, 1]],"
             "   \"values\": [0, 1, 2, 3, 4, 5, 5, 4, 3, 2, 1, 0]}, \"density_scale\": 0.5}]}",
             accel, space);
    hz_scene *s = NULL;
    CHECK(hz_scene_load_text(NULL, json, NULL, "walk.json", NULL, &s, &err) == HZ_OK, "load: %s", err.message);
    return s;
}

static void random_ray(hz_ray *r) {
    for (int a = 0; a < 3; ++a) r->org[a] = (float)(uniform() * 8 - 4);
    double d[3], n = 0;
    for (int a = 0; a < 3; ++a) {
        d[a] = uniform() * 2 - 1;
        n += d[a] * d[a];
    }
    for (int a = 0; a < 3; ++a) r->dir[a] = (float)(d[a] / sqrt(n));
    r->tnear = (float)(uniform() * 0.5);
    r->tfar = uniform() < 0.25 ? INFINITY : (float)(2 + uniform() * 8);
    r->time = (float)uniform();
}

static float sample_at(const hz_scene *s, int cls, const hz_ray *r, double t) {
    float p[3] = {(float)(r->org[0] + t * r->dir[0]), (float)(r->org[1] + t * r->dir[1]),
                  (float)(r->org[2] + t * r->dir[2])};
    return hz_sample_extinction(s, 0, (hz_ray_class)cls, p, r->time);
}

static void check_scene(const char *what, const char *accel, const char *space) {
    hz_scene *s = load(accel, space);
    if (!s) return;
    long rays = 0, intervals = 0, nonzero = 0, same = 1, above = 0, below = 0, gaps = 0, points = 0;
    for (int k = 0; k < 3000; ++k) {
        hz_ray r;
        random_ray(&r);
        int cls = k % 3;
        hz_interval_iter it;
        it.size = sizeof it;
        if (hz_interval_iter_begin(&it, s, 0, (hz_ray_class)cls, &r, &err) != HZ_OK) {
            CHECK(0, "%s: begin: %s", what, err.message);
            break;
        }
        ++rays;
        /* the internal walk of the same ray */
        walker w;
        w.include_empty = 0;
        ray3 rr = {v3(r.org[0], r.org[1], r.org[2]), v3(r.dir[0], r.dir[1], r.dir[2]), r.time};
        walk_begin(&w, &s->aggregates[0], &rr, r.tnear, r.tfar, cls);
        hz_interval iv;
        seg sg;
        double prev = r.tnear;
        for (;;) {
            int a = hz_interval_iter_next(&it, &iv), b = walk_next(&w, &sg);
            if (a != b || (a && (iv.t0 != sg.t0 || iv.t1 != sg.t1 || iv.majorant != sg.maj || iv.minorant != sg.min))) {
                same = 0;
                break;
            }
            if (!a) break;
            ++intervals;
            nonzero += iv.majorant > 0;
            for (int q = 0; q < 4; ++q) {
                double t = iv.t0 + (iv.t1 - iv.t0) * uniform();
                float e = sample_at(s, cls, &r, t);
                above += e > iv.majorant;
                below += e < iv.minorant;
                ++points;
            }
            /* a gap before this interval: surely empty */
            if (iv.t0 > prev && isfinite(iv.t0)) {
                float e = sample_at(s, cls, &r, prev + (iv.t0 - prev) * (0.05 + 0.9 * uniform()));
                gaps += e != 0;
            }
            prev = iv.t1;
        }
    }
    printf("%s: %ld rays, %ld intervals (%ld with a majorant > 0), %ld points\n", what, rays, intervals, nonzero, points);
    CHECK(same, "%s: the iterator and the internal walk differ", what);
    CHECK(nonzero > rays / 10, "%s: only %ld intervals with a majorant: the test proves little", what, nonzero);
    CHECK(above == 0, "%s: %ld of %ld points have extinction above the majorant", what, above, points);
    CHECK(below == 0, "%s: %ld of %ld points have extinction below the minorant", what, below, points);
    CHECK(gaps == 0, "%s: %ld points in skipped gaps have extinction", what, gaps);
    hz_scene_free(s);
}

static void bad_queries(void) {
    hz_scene *s = load("octree", "world");
    if (!s) return;
    hz_interval_iter it;
    it.size = sizeof it;
    hz_ray r = {{0, 0, 0}, {1, 0, 0}, 0, 10, 0};
    CHECK(hz_aggregate_count(s) == 1 && hz_aggregate_index(s, "global") == 0 && hz_aggregate_index(s, "x") == -1,
          "aggregate names");
    CHECK(hz_interval_iter_begin(&it, s, 1, HZ_RAY_CAMERA, &r, &err) == HZ_ERR_INVALID && au_one_line(err.message),
          "aggregate 1: %s", err.message);
    CHECK(hz_interval_iter_begin(&it, s, 0, (hz_ray_class)3, &r, &err) == HZ_ERR_INVALID, "class 3");
    r.tnear = 11;
    CHECK(hz_interval_iter_begin(&it, s, 0, HZ_RAY_CAMERA, &r, &err) == HZ_ERR_INVALID, "tnear > tfar");
    r.tnear = 0;
    r.org[0] = NAN;
    CHECK(hz_interval_iter_begin(&it, s, 0, HZ_RAY_CAMERA, &r, &err) == HZ_ERR_INVALID, "NaN origin");
    float p[3] = {0, 0, 0};
    CHECK(isnan(hz_sample_extinction(s, 3, HZ_RAY_CAMERA, p, 0)), "sample of aggregate 3");
    /* inside the constant slab only (the sphere is at x = 1, the noise hidden from cameras) */
    float q[3] = {-1.75f, 0, 0};
    CHECK(hz_sample_extinction(s, 0, HZ_RAY_CAMERA, q, 0) == 0.5f, "constant slab: %g",
          hz_sample_extinction(s, 0, HZ_RAY_CAMERA, q, 0));
    hz_scene_free(s);
}

int main(void) {
    check_scene("octree, world space", "octree", "world");
    check_scene("octree, camera space", "octree", "camera");
    check_scene("grid", "grid", "world");
    check_scene("global majorant", "none", "world");
    bad_queries();
    return tl_finish("test_api_walk");
}
