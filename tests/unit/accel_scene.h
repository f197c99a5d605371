/* accel_scene: the hand-built test scene and the walk checks that test_octree and test_grid
   share (static functions; include from one test file each). */
#ifndef HZ_ACCEL_SCENE_H
#define HZ_ACCEL_SCENE_H

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "testlib.h"
#include "accel.h"
#include "scene.h"
#include "rng.h"
#include "volume.h"

/* ---------------------------------------------------------------- a hand-built scene */

static float uni(rng *g, float a, float b) { return a + (b - a) * rng_f(g); }

static void place(volume *v, xform x, unsigned vis, float scale) {
    v->xf.n = 1;
    v->xf.s[0].time = 0;
    v->xf.s[0].x = x;
    v->visibility = vis;
    v->density_scale = scale;
    v->albedo = v3s(0.8f);
    v->nlights = -1;
}

/* The octree parameters build_scene gives the aggregate (max_depth aside): the defaults a
   scene file gets; tests change them between builds. */
static octree_params scene_octree = {.automatic = 1, .threshold = 1.442f, .max_depth = 12, .max_bytes = 0,
                                     .space = SPACE_WORLD, .time_spans = 1, .coalesce = 1};

/* >= 20 overlapping volumes of every analytic type, some rotated and scaled, some hidden from
   a class; extinction high enough that the tree gets several levels deep. */
static void build_scene(hz_scene *s, int accel, int grid_res, int max_depth, int threads) {
    memset(s, 0, sizeof *s);
    s->path = "test_octree";
    s->cam.shutter[0] = 0;
    s->cam.shutter[1] = 1;
    enum { N = 24 };
    s->nvolumes = N;
    s->volumes = calloc(N, sizeof *s->volumes);
    rng g;
    rng_seed(&g, 7, 0, 0, 0);
    const unsigned vis[6] = {VIS_ALL, VIS_ALL, VIS_ALL & ~VIS_CAMERA, VIS_ALL & ~VIS_SHADOW,
                             VIS_ALL & ~VIS_INDIRECT, VIS_CAMERA};
    for (int i = 0; i < N; ++i) {
        volume *v = &s->volumes[i];
        snprintf(v->name, sizeof v->name, "v%d", i);
        dens_field *f = &v->density;
        vec3 c = v3(uni(&g, -3, 3), uni(&g, -3, 3), uni(&g, -3, 3));
        xform x = xf_translate(c);
        if (i % 3 == 1) x = xf_mul(x, xf_rotate(uni(&g, 0, 360), v3(uni(&g, -1, 1), uni(&g, -1, 1), 1)));
        if (i % 4 == 2) x = xf_mul(x, xf_scale(v3(uni(&g, 0.5f, 2), uni(&g, 0.5f, 2), uni(&g, 0.5f, 2))));
        float scale = uni(&g, 0.5f, 4);
        switch (i % 6) {
        case 0: /* constant box */
        case 5: {
            f->type = DENS_CONSTANT;
            vec3 h = v3(uni(&g, 0.3f, 1.5f), uni(&g, 0.3f, 1.5f), uni(&g, 0.3f, 1.5f));
            f->bounds.lo = v3_scale(h, -1);
            f->bounds.hi = h;
            f->value = uni(&g, 0.2f, 2);
            break;
        }
        case 1: /* hard sphere */
        case 2: { /* sphere with falloff */
            f->type = DENS_SPHERE;
            f->radius = uni(&g, 0.4f, 1.5f);
            f->falloff = i % 6 == 2 ? f->radius * uni(&g, 0.2f, 1) : 0;
            f->value = uni(&g, 0.5f, 3);
            f->bounds.lo = v3s(-f->radius);
            f->bounds.hi = v3s(f->radius);
            break;
        }
        case 3: { /* noise */
            f->type = DENS_NOISE;
            vec3 h = v3(uni(&g, 0.5f, 1.5f), uni(&g, 0.5f, 1.5f), uni(&g, 0.5f, 1.5f));
            f->bounds.lo = v3_scale(h, -1);
            f->bounds.hi = h;
            f->frequency = uni(&g, 0.5f, 3);
            f->octaves = 1 + i % 3;
            f->seed = (uint32_t)i;
            f->coverage = uni(&g, 0.4f, 0.9f);
            f->sharpness = uni(&g, 1, 6);
            break;
        }
        case 4: { /* small dense grid */
            f->type = DENS_DENSE;
            f->res[0] = 6;
            f->res[1] = 5;
            f->res[2] = 4;
            f->bounds.lo = v3(-0.8f, -0.6f, -0.5f);
            f->bounds.hi = v3(0.8f, 0.6f, 0.5f);
            f->values = malloc(6 * 5 * 4 * sizeof(float));
            for (int k = 0; k < 6 * 5 * 4; ++k) f->values[k] = rng_f(&g) < 0.3f ? 0 : uni(&g, 0, 2);
            break;
        }
        }
        place(v, x, vis[i % 6], scale);
        hz_error err;
        if (vol_prepare(v, &err) != HZ_OK) {
            fprintf(stderr, "vol_prepare: %s\n", err.message);
            exit(1);
        }
    }
    s->naggregates = 1;
    s->aggregate_names = calloc(1, sizeof *s->aggregate_names);
    strcpy(s->aggregate_names[0], "global");
    s->aggregate_octree = calloc(1, sizeof *s->aggregate_octree);
    s->aggregate_octree[0] = scene_octree;
    s->aggregate_octree[0].max_depth = max_depth;
    s->render.accel = accel;
    s->render.grid_resolution = grid_res;
    hz_error err;
    if (scene_build_aggregates(s, threads, &err) != HZ_OK) {
        fprintf(stderr, "scene_build_aggregates: %s\n", err.message);
        exit(1);
    }
}

static void free_scene(hz_scene *s) {
    for (int i = 0; i < s->naggregates; ++i) accel_free(&s->aggregates[i]);
    free(s->aggregates);
    for (int i = 0; i < s->nvolumes; ++i) dens_free(&s->volumes[i].density);
    free(s->volumes);
    free(s->aggregate_names);
    free(s->aggregate_octree);
}

/* Summed extinction at p of the volumes visible to cls (what a tracker would see). */
static float true_extinction(const hz_scene *s, vec3 p, int cls) {
    uint64_t n = 0;
    float sum = 0;
    for (int i = 0; i < s->nvolumes; ++i)
        if (s->volumes[i].visibility & (1u << cls)) sum += vol_extinction(&s->volumes[i], p, 0.0f, &n);
    return sum;
}

static int in_list(const uint32_t *l, uint32_t n, uint32_t v) {
    for (uint32_t i = 0; i < n; ++i)
        if (l[i] == v) return 1;
    return 0;
}

static vec3 random_point(const hz_scene *s, box3 root, rng *g) {
    /* half uniform in the root, half inside some volume's bounds, where the structure is */
    box3 b = root;
    if (rng_f(g) < 0.5f) b = s->volumes[rng_u32(g) % (uint32_t)s->nvolumes].world_bounds;
    return v3(uni(g, b.lo.x, b.hi.x), uni(g, b.lo.y, b.hi.y), uni(g, b.lo.z, b.hi.z));
}

/* ---------------------------------------------------------------- walk */

/* The ray's overlap with a box, in double, as the reference for tiling. */
static int clip_double(box3 b, const ray3 *r, double tmin, double tmax, double *t0, double *t1) {
    double o[3] = {r->o.x, r->o.y, r->o.z}, d[3] = {r->d.x, r->d.y, r->d.z};
    double lo[3] = {b.lo.x, b.lo.y, b.lo.z}, hi[3] = {b.hi.x, b.hi.y, b.hi.z};
    for (int k = 0; k < 3; ++k) {
        if (d[k] == 0) {
            if (o[k] < lo[k] || o[k] > hi[k]) return 0;
            continue;
        }
        double a = (lo[k] - o[k]) / d[k], c = (hi[k] - o[k]) / d[k];
        if (a > c) {
            double x = a;
            a = c;
            c = x;
        }
        if (a > tmin) tmin = a;
        if (c < tmax) tmax = c;
    }
    *t0 = tmin;
    *t1 = tmax;
    return tmin < tmax;
}

enum { MAXSEG = 1 << 16 };

static int collect(const aggregate *a, const ray3 *r, float tmin, float tmax, int cls, int include_empty,
                   seg *out) {
    walker w;
    w.include_empty = include_empty;
    walk_begin(&w, a, r, tmin, tmax, cls);
    int n = 0;
    while (n < MAXSEG && walk_next(&w, &out[n])) ++n;
    return n;
}

static vec3 random_dir(rng *g) {
    for (;;) {
        vec3 d = v3(uni(g, -1, 1), uni(g, -1, 1), uni(g, -1, 1));
        float l = v3_len(d);
        if (l > 0.05f && l <= 1) return v3_scale(d, 1 / l);
    }
}

/* Ray kinds: 0 random from outside toward the root, 1 starting inside, 2 one zero component,
   3 two zero components, 4 axis-parallel lying exactly on a split plane of the root. */
static ray3 make_ray(const box3 root, int kind, rng *g, float *tmin, float *tmax) {
    ray3 r;
    vec3 c = box_center(root), h = v3_scale(box_size(root), 0.5f);
    vec3 in = v3(uni(g, root.lo.x, root.hi.x), uni(g, root.lo.y, root.hi.y), uni(g, root.lo.z, root.hi.z));
    *tmin = 0;
    *tmax = INFINITY;
    r.time = rng_f(g);
    if (kind == 0) {
        vec3 d = random_dir(g);
        r.o = v3_madd(c, d, 3 * v3_len(h));
        r.d = v3_norm(v3_sub(in, r.o));
    } else if (kind == 1) {
        r.o = in;
        r.d = random_dir(g);
        if (rng_f(g) < 0.5f) {
            *tmin = uni(g, 0, 2);
            *tmax = *tmin + uni(g, 0, 8);
        }
    } else {
        int axis = (int)(rng_u32(g) % 3);
        vec3 d = random_dir(g);
        float dd[3] = {d.x, d.y, d.z};
        if (kind == 2) {
            dd[axis] = rng_f(g) < 0.5f ? 0.0f : -0.0f;
        } else {
            for (int k = 0; k < 3; ++k) dd[k] = k == axis ? (rng_f(g) < 0.5f ? 1.0f : -1.0f) : 0.0f;
        }
        r.d = v3_norm(v3(dd[0], dd[1], dd[2]));
        r.o = v3_madd(in, r.d, -3 * v3_len(h));
        if (kind == 4) {
            /* on the root's mid planes of the axes it does not move along */
            float o[3] = {r.o.x, r.o.y, r.o.z}, m[3] = {c.x, c.y, c.z}, dv[3] = {r.d.x, r.d.y, r.d.z};
            for (int k = 0; k < 3; ++k)
                if (dv[k] == 0) o[k] = m[k];
            r.o = v3(o[0], o[1], o[2]);
        }
    }
    return r;
}

/* Whether every volume non-zero at p for cls is on the list. */
static int listed_all(const hz_scene *s, vec3 p, int cls, const uint32_t *l, uint32_t nl) {
    for (int v = 0; v < s->nvolumes; ++v) {
        uint64_t cnt = 0;
        if ((s->volumes[v].visibility & (1u << cls)) && vol_extinction(&s->volumes[v], p, 0.0f, &cnt) > 0 &&
            !in_list(l, nl, (uint32_t)v))
            return 0;
    }
    return 1;
}

/* The segments trackers get (coalesced, with stopped descents, for an octree) against the
   leaves they stand for: in order, apart, covering every live leaf piece, and conservative
   (bounds and list) at points spread over each. Returns the number of problems. */
static int check_merged(const hz_scene *s, const aggregate *a, box3 root, const ray3 *r, float tmin, float tmax,
                        int cls, const seg *live, int m, seg *merged) {
    int bad = 0;
    float tol = 1e-5f * box_diag(root);
    int q = collect(a, r, tmin, tmax, cls, 0, merged);
    for (int i = 0; i < q; ++i) {
        const seg *g = &merged[i];
        if (!(g->t0 < g->t1) || !(g->maj > 0) || (i > 0 && g->t0 < merged[i - 1].t1)) ++bad;
        for (int k = 0; k < 5; ++k) {
            vec3 p = ray_at(r, g->t0 + (g->t1 - g->t0) * ((float)k + 0.5f) / 5.0f);
            float truth = true_extinction(s, p, cls);
            if (!(truth <= g->maj && truth >= g->min)) ++bad;
            if (!listed_all(s, p, cls, g->vols, g->nvols)) ++bad;
        }
    }
    /* every live leaf piece lies within one merged segment */
    int j = 0;
    for (int i = 0; i < m; ++i) {
        while (j < q && merged[j].t1 < live[i].t1 - tol) ++j;
        if (j >= q || merged[j].t0 > live[i].t0 + tol) ++bad;
    }
    return bad;
}

/* Checks one walk: tiling, order, values; returns the number of problems. */
static int check_walk(const hz_scene *s, const aggregate *a, box3 root, const ray3 *r, float tmin, float tmax,
                      int cls, seg *all, seg *live, int use_grid, int *nsegs) {
    int bad = 0;
    float tol = 1e-5f * box_diag(root);
    int n = collect(a, r, tmin, tmax, cls, 1, all);
    int m = collect(a, r, tmin, tmax, cls, WALK_LEAVES, live);
    *nsegs = n;
    double t0, t1;
    int hit = clip_double(root, r, tmin, tmax, &t0, &t1) && t1 - t0 > tol;
    if (!hit) return n > 1 || (n == 1 && all[0].t1 - all[0].t0 > tol); /* at most a sliver */
    if (n == 0) return 1;
    if (fabs(all[0].t0 - t0) > tol || fabs(all[n - 1].t1 - t1) > tol) ++bad;
    int k = 0;
    for (int i = 0; i < n; ++i) {
        const seg *g = &all[i];
        if (!(g->t0 < g->t1)) ++bad;
        if (i > 0 && fabsf(g->t0 - all[i - 1].t1) > tol) ++bad; /* no gap, no overlap */
        if (g->maj > 0) {
            /* the walk without include_empty yields exactly these */
            if (k >= m || live[k].t0 != g->t0 || live[k].t1 != g->t1 || live[k].maj != g->maj ||
                live[k].min != g->min || live[k].vols != g->vols || live[k].nvols != g->nvols)
                ++bad;
            ++k;
            /* values: those of the leaf (cell) holding the middle of the segment */
            if (g->t1 - g->t0 > 1e-3f * box_diag(root)) {
                vec3 p = ray_at(r, 0.5f * (g->t0 + g->t1));
                uint32_t nl;
                const uint32_t *l;
                float mx, mn;
                if (use_grid) {
                    uint32_t c = grid_locate(&a->grid, p, NULL);
                    if (c == UINT32_MAX) { ++bad; continue; }
                    mx = a->grid.range[cls][c].max;
                    mn = a->grid.range[cls][c].min;
                    l = grid_cell_list(&a->grid, c, &nl);
                } else {
                    uint32_t leaf = oct_locate(&a->oct, p, NULL, NULL);
                    if (leaf == UINT32_MAX) { ++bad; continue; }
                    oct_range rg = oct_node_range(&a->oct, cls, leaf);
                    mx = rg.max;
                    mn = rg.min;
                    l = oct_leaf_list(&a->oct, leaf, &nl);
                }
                if (mx != g->maj || mn != g->min || l != g->vols || nl != g->nvols) ++bad;
                float truth = true_extinction(s, p, cls);
                if (!(truth <= g->maj && truth >= g->min)) ++bad;
            }
        } else {
            /* a skipped piece: nothing the class sees is there */
            if (g->nvols != 0 || g->min != 0) ++bad;
            for (int q = 1; q <= 3; ++q) {
                vec3 p = ray_at(r, g->t0 + (g->t1 - g->t0) * (float)q / 4.0f);
                if (true_extinction(s, p, cls) > 0) ++bad;
            }
        }
    }
    if (k != m) ++bad;
    for (int i = 0; i < m; ++i)
        if (!(live[i].maj > 0) || (i > 0 && live[i].t0 < live[i - 1].t1)) ++bad;
    /* the segments trackers see: the live pieces after coalescing (all + n is free room) */
    bad += check_merged(s, a, root, r, tmin, tmax, cls, live, m, all + n);
    return bad;
}

static void test_walk(const hz_scene *s, int use_grid, const char *what) {
    const aggregate *a = &s->aggregates[0];
    box3 root = a->bounds;
    seg *all = malloc(2 * MAXSEG * sizeof *all), *live = malloc(MAXSEG * sizeof *live);
    rng g;
    rng_seed(&g, 99, (uint64_t)use_grid, 0, 0);
    const char *names[5] = {"outside", "inside", "one zero component", "two zero components", "on a split plane"};
    for (int kind = 0; kind < 5; ++kind) {
        int bad_rays = 0, first = 1;
        long total = 0;
        for (int n = 0; n < 3000; ++n) {
            float tmin, tmax;
            ray3 r = make_ray(root, kind, &g, &tmin, &tmax);
            for (int cls = 0; cls < RAY_CLASSES; ++cls) {
                int nseg;
                int bad = check_walk(s, a, root, &r, tmin, tmax, cls, all, live, use_grid, &nseg);
                total += nseg;
                if (bad) {
                    ++bad_rays;
                    if (first)
                        fprintf(stderr, "%s %s: ray o (%g %g %g) d (%g %g %g) [%g %g] class %d: %d problems\n",
                                what, names[kind], r.o.x, r.o.y, r.o.z, r.d.x, r.d.y, r.d.z, tmin, tmax, cls, bad);
                    first = 0;
                }
            }
        }
        CHECK(bad_rays == 0, "%s walk, rays %s: %d of 9000 walks wrong", what, names[kind], bad_rays);
        CHECK(total > 0, "%s walk, rays %s: no segments at all", what, names[kind]);
    }
    free(all);
    free(live);
}

#endif
