/* octree_costs: measures the octree cost model's constants on this machine (src/accel/octcost.c
   compiles them in; docs/performance.md has the run), in the model's unit, one walk item: a
   leaf segment (the walk's pop and the tracker's step over it) or an inner node's descent,
   which cost about the same (their time is the walk's). Measured: the seconds of one
   density evaluation of each type at points along rays (as a tracker's collisions fall;
   points drawn independently are shown beside, every one a cache miss); of a list entry
   whose bounds miss the point; of a collision's own work (the next exponential depth, the
   uniforms, the point); and, on the trees of the scenes given (cost model and the threshold
   rule at several T), of walk items: raw walks (every leaf a segment) of camera rays in
   render order and of random rays through the root, each segment stepped over as free flight
   steps over it.

   usage: octree_costs NVDB SCENE.json...     (NVDB: a float grid, e.g. scenes/data/smoke1_blosc.nvdb)
   One thread; best of 3 of every timing. A render-level check of the result: the T sweeps
   of docs/performance.md, whose seconds per camera ray fit evaluations and items. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "accel.h"
#include "camera.h"
#include "clock.h"
#include "rng.h"
#include "volume.h"

static const char *write_scene(const char *name, const char *json) {
    static char path[4096];
    snprintf(path, sizeof path, "/tmp/octree_costs_%s.json", name);
    FILE *f = fopen(path, "w");
    if (!f || fputs(json, f) < 0 || fclose(f) != 0) {
        fprintf(stderr, "octree_costs: cannot write %s\n", path);
        exit(2);
    }
    return path;
}

static hz_scene *load(const char *path) {
    hz_overrides ov;
    hz_overrides_init(&ov);
    hz_scene *s;
    hz_error err;
    if (hz_scene_load(path, &ov, &s, &err) != HZ_OK) {
        fprintf(stderr, "octree_costs: %s\n", err.message);
        exit(2);
    }
    return s;
}

/* Seconds per vol_extinction of volume v over points inside box b: 64 points a step apart
   along each of 1024 random lines through the box, as a tracker's collisions fall along a
   ray (coherent, as in a render), or drawn independently (every one a cache miss). */
static double eval_seconds(const volume *v, box3 b, int coherent, double *sink) {
    enum { N = 1 << 16, PER_LINE = 64 };
    static vec3 pts[N];
    rng g;
    rng_seed(&g, 5, 0, 0, 0);
    vec3 sz = box_size(b);
    for (int i = 0; i < N; ++i) {
        vec3 p = v3(b.lo.x + sz.x * rng_f(&g), b.lo.y + sz.y * rng_f(&g), b.lo.z + sz.z * rng_f(&g));
        if (coherent && i % PER_LINE) {
            /* the next collision along the line: a step of about a 64th of the box */
            vec3 d = v3_sub(pts[i - 1], pts[i - i % PER_LINE]);
            float l = v3_len(d);
            vec3 dir = l > 0 ? v3_scale(d, 1 / l) : v3(0.577f, 0.577f, 0.577f);
            p = v3_madd(pts[i - 1], dir, box_diag(b) / PER_LINE);
            if (i % PER_LINE == 1) p = v3_madd(pts[i - 1], v3(0.48f, 0.6f, 0.64f), box_diag(b) / PER_LINE);
            if (!box_inside(b, p)) p = pts[i - i % PER_LINE];
        }
        pts[i] = p;
    }
    double best = INFINITY;
    for (int round = 0; round < 3; ++round) {
        uint64_t n = 0;
        float acc = 0;
        double t0 = now_seconds();
        for (int rep = 0; rep < 8; ++rep)
            for (int i = 0; i < N; ++i) acc += vol_extinction(v, pts[i], 0.5f, &n);
        double t = (now_seconds() - t0) / (8.0 * N);
        *sink += acc;
        best = t < best ? t : best;
    }
    return best;
}

/* ---------------------------------------------------------------- walks */

typedef struct sample { double seconds, leaves, descents, rays; } sample;

/* Raw walks of the rays, each segment stepped over as free flight steps over it (an optical
   depth that outlives every segment). Camera rays come in the order a render traces them
   (16x16 tiles, scanlines within), so that consecutive walks share the top of the tree. */
static sample walk_rays(const aggregate *a, const ray3 *rays, int n, int cls, double *sink) {
    sample best = {INFINITY, 0, 0, n};
    for (int round = 0; round < 3; ++round) {
        double leaves = 0, descents = 0, acc = 0;
        double t0 = now_seconds();
        for (int i = 0; i < n; ++i) {
            walker w;
            w.include_empty = WALK_LEAVES;
            walk_begin(&w, a, &rays[i], 0.0f, INFINITY, cls);
            seg sg;
            float tau = 1e30f;
            while (walk_next(&w, &sg)) {
                float left = (sg.t1 - sg.t0) * sg.maj;
                if (tau >= left) tau -= left;
                leaves += 1;
            }
            descents += w.u.oct.descents;
            acc += tau;
        }
        double t = now_seconds() - t0;
        *sink += acc;
        if (t < best.seconds) best = (sample){t, leaves, descents, n};
    }
    return best;
}

int main(int argc, char **argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: octree_costs NVDB SCENE.json...\n");
        return 2;
    }
    double sink = 0;
    /* ------------------------------------------------------------ evaluations */
    char json[8192];
    snprintf(json, sizeof json,
             "{\"format\":\"haze-1\",\"camera\":{},\"volumes\":["
             "{\"name\":\"constant\",\"density\":{\"type\":\"constant\",\"value\":1,\"bounds\":[[-1,-1,-1],[1,1,1]]},"
             "\"transform\":[{\"rotate\":[30,1,1,0]}]},"
             "{\"name\":\"sphere\",\"density\":{\"type\":\"sphere\",\"radius\":1,\"falloff\":0.5},"
             "\"transform\":[{\"rotate\":[30,1,1,0]}]},"
             "{\"name\":\"dense\",\"density\":{\"type\":\"dense\",\"resolution\":[2,2,2],\"bounds\":[[-1,-1,-1],[1,1,1]],"
             "\"values\":[1,2,3,4,5,6,7,8]},\"transform\":[{\"rotate\":[30,1,1,0]}]},"
             "{\"name\":\"nanovdb\",\"density\":{\"type\":\"nanovdb\",\"file\":\"%s\"},\"transform\":[{\"scale\":0.02}]},"
             "{\"name\":\"noise1\",\"density\":{\"type\":\"noise\",\"bounds\":[[-1,-1,-1],[1,1,1]],\"frequency\":2,\"octaves\":1}},"
             "{\"name\":\"noise2\",\"density\":{\"type\":\"noise\",\"bounds\":[[-1,-1,-1],[1,1,1]],\"frequency\":2,\"octaves\":2}},"
             "{\"name\":\"noise3\",\"density\":{\"type\":\"noise\",\"bounds\":[[-1,-1,-1],[1,1,1]],\"frequency\":2,\"octaves\":3}},"
             "{\"name\":\"noise4\",\"density\":{\"type\":\"noise\",\"bounds\":[[-1,-1,-1],[1,1,1]],\"frequency\":2,\"octaves\":4}},"
             "{\"name\":\"moving\",\"density\":{\"type\":\"constant\",\"value\":1,\"bounds\":[[-1,-1,-1],[1,1,1]]},"
             "\"motion\":[{\"time\":0,\"transform\":[{\"translate\":[0,0,0]}]},"
             "{\"time\":1,\"transform\":[{\"rotate\":[40,0,1,0]},{\"translate\":[0.3,0,0]}]}]}"
             "],\"render\":{\"accel\":\"none\"}}",
             argv[1]);
    hz_scene *s = load(write_scene("evals", json));
    printf("one density evaluation (vol_extinction at points inside the volume's bounds), ns:\n"
           "  %-10s %10s %12s\n", "", "along rays", "independent");
    double ns[16];
    for (int i = 0; i < s->nvolumes; ++i) {
        const volume *v = &s->volumes[i];
        ns[i] = 1e9 * eval_seconds(v, v->world_bounds, 1, &sink);
        printf("  %-10s %10.1f %12.1f\n", v->name, ns[i], 1e9 * eval_seconds(v, v->world_bounds, 0, &sink));
    }
    /* a list entry the point is not in: the bounds test alone */
    box3 away = {v3(50, 50, 50), v3(51, 51, 51)};
    double miss = 1e9 * eval_seconds(&s->volumes[0], away, 1, &sink);
    printf("  %-10s %10.1f  (a point outside the volume's bounds)\n", "list entry", miss);
    hz_scene_free(s);
    /* a collision's own work: an exponential depth, the uniform that picks real or null,
       the point on the ray (what trk_free_flight does per collision beside evaluating) */
    double coll = INFINITY;
    for (int round = 0; round < 3; ++round) {
        rng g;
        rng_seed(&g, 9, 0, 0, 0);
        ray3 r = {v3(0.1f, 0.2f, 0.3f), v3(0.48f, 0.6f, 0.64f), 0.0f};
        float t = 0, acc = 0;
        enum { NC = 1 << 20 };
        double t0 = now_seconds();
        for (int i = 0; i < NC; ++i) {
            float tau = -logf(1.0f - rng_f(&g));
            t += tau * 0.01f;
            vec3 p = ray_at(&r, t);
            acc += rng_f(&g) * p.x;
        }
        double dt = (now_seconds() - t0) / NC;
        sink += acc;
        coll = dt < coll ? dt : coll;
    }
    printf("  %-10s %10.1f  (a collision's own work: exponential depth, uniforms, point)\n", "collision",
           1e9 * coll);

    /* ------------------------------------------------------------ walks */
    enum { NRAYS = 20000, NS = 64 };
    sample all[NS];
    int ns_all = 0;
    ray3 *rays = malloc(2 * NRAYS * sizeof *rays);
    for (int k = 2; k < argc; ++k) {
        hz_scene *sc = load(argv[k]);
        aggregate *a = &sc->aggregates[0];
        if (a->accel != ACCEL_OCTREE) {
            fprintf(stderr, "octree_costs: %s: not an octree\n", argv[k]);
            continue;
        }
        rng g;
        rng_seed(&g, 17, (uint64_t)k, 0, 0);
        int w = sc->render.width, h = sc->render.height;
        /* the scene's camera rays, a pixel each in render order (16x16 tiles) */
        int n = 0, tx = (w + 15) / 16, ty = (h + 15) / 16;
        for (int pass = 0; n < NRAYS; ++pass)
            for (int t = 0; t < tx * ty && n < NRAYS; ++t)
                for (int y = (t / tx) * 16; y < (t / tx) * 16 + 16 && y < h && n < NRAYS; ++y)
                    for (int x = (t % tx) * 16; x < (t % tx) * 16 + 16 && x < w && n < NRAYS; ++x)
                        rays[n++] = cam_ray(&sc->cam, w, h, (float)x + rng_f(&g), (float)y + rng_f(&g), 0.0f, NULL);
        vec3 c = box_center(a->bounds), hs = v3_scale(box_size(a->bounds), 0.5f);
        for (int i = 0; i < NRAYS; ++i) { /* random rays through the root: shadow and indirect rays' kind */
            vec3 p = v3(c.x + hs.x * (2 * rng_f(&g) - 1), c.y + hs.y * (2 * rng_f(&g) - 1), c.z + hs.z * (2 * rng_f(&g) - 1));
            float z = 2 * rng_f(&g) - 1, phi = 6.2831853f * rng_f(&g), r = sqrtf(fmaxf(0, 1 - z * z));
            vec3 d = v3(r * cosf(phi), r * sinf(phi), z);
            rays[NRAYS + i] = (ray3){v3_madd(p, d, -2 * v3_len(hs)), d, 0.0f};
        }
        const float Ts[] = {0, 0.25f, 0.5f, 1, 2, 4, 8, 16};
        for (size_t ti = 0; ti < sizeof Ts / sizeof Ts[0]; ++ti) {
            octree_params p = sc->aggregate_octree[0];
            p.automatic = Ts[ti] == 0;
            p.threshold = Ts[ti] > 0 ? Ts[ti] : p.threshold;
            hz_error err;
            oct_free(&a->oct);
            accel_input in = {sc->volumes, sc->nvolumes, {sc->cam.shutter[0], sc->cam.shutter[1]}, sc->path};
            if (oct_build(&a->oct, &in, a, &p, 0, &err) != HZ_OK) {
                fprintf(stderr, "octree_costs: %s\n", err.message);
                continue;
            }
            oct_stats st;
            oct_info(&a->oct, &st);
            for (int kind = 0; kind < 2 && ns_all < NS; ++kind) {
                sample sm = walk_rays(a, rays + kind * NRAYS, NRAYS, kind ? RAY_SHADOW : RAY_CAMERA, &sink);
                all[ns_all++] = sm;
                char rule[32];
                if (p.automatic) snprintf(rule, sizeof rule, "auto");
                else snprintf(rule, sizeof rule, "T %g", (double)p.threshold);
                printf("%s %-7s: %8u nodes, %s rays: %6.2f leaves, %6.2f descents a ray, %6.1f ns a ray\n", argv[k],
                       rule, st.nodes, kind ? "random" : "camera", sm.leaves / sm.rays, sm.descents / sm.rays,
                       1e9 * sm.seconds / sm.rays);
            }
        }
        hz_scene_free(sc);
    }
    free(rays);
    /* leaves and descents come about one for one and cost the walk alike: the unit is the
       mean over the runs per item (a leaf or a descent) */
    double items = 0, secs = 0;
    for (int i = 0; i < ns_all; ++i) {
        items += all[i].leaves + all[i].descents;
        secs += all[i].seconds;
    }
    double item = items > 0 ? 1e9 * secs / items : 1;
    printf("\nwalk: %.1f ns an item (a leaf or a descent), the mean over %d runs\n", item, ns_all);
    printf("\nin walk items (the model's unit; src/accel/octcost.c):\n  segment 1 (a leaf), node 1 (a descent)\n"
           "  collision  %.2f\n  list entry %.2f\n", 1e9 * coll / item, miss / item);
    const char *names[] = {"constant", "sphere", "dense", "nanovdb", "noise 1", "noise 2", "noise 3", "noise 4", "moving"};
    for (int i = 0; i < 9; ++i) printf("  %-10s %.2f\n", names[i], ns[i] / item);
    printf("  noise: %.2f + %.2f per octave; moving: +%.2f\n", (ns[4] - (ns[7] - ns[4]) / 3) / item,
           (ns[7] - ns[4]) / 3 / item, (ns[8] - ns[0]) / item);
    if (sink == 1.2345) printf(" ");
    return 0;
}
