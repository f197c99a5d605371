/* test_surface: spheres, ellipsoids, quads and OBJ/PLY/glTF meshes hit at their analytic
   distances with outward normals; visibility masks; occlusion agrees with intersection; ray
   offsets avoid self-hits; unreadable and empty mesh files are errors naming the file. */
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include "rng.h"
#include "sampling.h"
#include "surface.h"
#include "testlib.h"

#define MESHES HZ_SOURCE_DIR "/tests/scenes/meshes/"

static int near3(vec3 a, vec3 b, float tol) { return v3_len(v3_sub(a, b)) <= tol; }

static shape sphere(vec3 c, float r, xform x, unsigned vis) {
    shape s;
    memset(&s, 0, sizeof s);
    s.type = SHAPE_SPHERE;
    s.center = c;
    s.radius = r;
    s.xf.n = 1;
    s.xf.s[0].x = x;
    s.visibility = vis;
    return s;
}

static shape quad(vec3 corner, vec3 eu, vec3 ev, xform x, unsigned vis) {
    shape s;
    memset(&s, 0, sizeof s);
    s.type = SHAPE_QUAD;
    s.corner = corner;
    s.edge_u = eu;
    s.edge_v = ev;
    s.xf.n = 1;
    s.xf.s[0].x = x;
    s.visibility = vis;
    return s;
}

static shape mesh(const char *file, xform x, unsigned vis) {
    shape s;
    memset(&s, 0, sizeof s);
    s.type = SHAPE_MESH;
    s.file = (char *)file;
    s.xf.n = 1;
    s.xf.s[0].x = x;
    s.visibility = vis;
    return s;
}

static material mats[1];

static hz_scene make_scene(shape *shapes, int n) {
    hz_scene s;
    memset(&s, 0, sizeof s);
    memset(mats, 0, sizeof mats);
    mats[0].type = MAT_DIFFUSE;
    mats[0].reflectance = v3s(0.5f);
    s.nmaterials = 1;
    s.materials = mats;
    s.nshapes = n;
    s.shapes = shapes;
    return s;
}

static ray3 ray(vec3 o, vec3 d) {
    ray3 r = {o, v3_norm(d), 0};
    return r;
}

/* One closest-hit query checked against expectations. */
static void expect_hit(const surf_scene *ss, const char *what, vec3 o, vec3 d, unsigned mask, int shape_i,
                       float t, vec3 ng, int front) {
    ray3 r = ray(o, d);
    surf_hit h;
    int hit = surf_intersect(ss, &r, 0, INFINITY, mask, &h);
    CHECK(hit, "%s: no hit", what);
    if (!hit) return;
    float tol = 2e-5f * (1 + t);
    CHECK(fabsf(h.t - t) <= tol, "%s: t = %.8g, expected %.8g", what, h.t, t);
    CHECK(h.shape == shape_i, "%s: shape %d, expected %d", what, h.shape, shape_i);
    CHECK(near3(h.ng, ng, 1e-5f), "%s: ng = (%g %g %g), expected (%g %g %g)", what, h.ng.x, h.ng.y, h.ng.z,
          ng.x, ng.y, ng.z);
    CHECK(fabsf(v3_len(h.ns) - 1) < 1e-5f && v3_dot(h.ns, h.ng) >= 0, "%s: ns not unit or not on ng's side", what);
    CHECK(h.front == front, "%s: front = %d, expected %d", what, h.front, front);
    CHECK(near3(h.p, ray_at(&r, t), tol), "%s: p = (%g %g %g) off the ray", what, h.p.x, h.p.y, h.p.z);
    CHECK(h.material == 0, "%s: material %d", what, h.material);
    CHECK(surf_occluded(ss, &r, 0, INFINITY, mask), "%s: hit but not occluded", what);
    CHECK(!surf_occluded(ss, &r, 0, t * 0.999f, mask), "%s: occluded before the closest hit", what);
}

static void expect_miss(const surf_scene *ss, const char *what, vec3 o, vec3 d, unsigned mask) {
    ray3 r = ray(o, d);
    surf_hit h;
    CHECK(!surf_intersect(ss, &r, 0, INFINITY, mask, &h), "%s: unexpected hit on shape %d at t=%g", what, h.shape, h.t);
    CHECK(!surf_occluded(ss, &r, 0, INFINITY, mask), "%s: occluded but no hit expected", what);
}

enum {
    S_SPHERE, S_SPHERE_XF, S_ELLIPSOID, S_QUAD, S_CUBE, S_CUBE_N, S_CUBE_PLY, S_CUBE_GLTF, S_TWO,
    S_CAM_ONLY, S_SHADOW_QUAD, S_ELL_CAM, S_COUNT
};

/* ---- concurrent queries give the single-threaded answers -------------------------------- */

enum { TRAYS = 4000, TTHREADS = 4 };
typedef struct tjob {
    const surf_scene *ss;
    const ray3 *rays;
    const surf_hit *want;
    const int *want_hit;
    int mismatches;
} tjob;

static void *thread_main(void *arg) {
    tjob *j = arg;
    for (int rep = 0; rep < 5; ++rep)
        for (int i = 0; i < TRAYS; ++i) {
            surf_hit h;
            int hit = surf_intersect(j->ss, &j->rays[i], 0, INFINITY, VIS_ALL, &h);
            if (hit != j->want_hit[i] || (hit && (h.t != j->want[i].t || h.shape != j->want[i].shape)))
                ++j->mismatches;
        }
    return NULL;
}

static void thread_tests(const surf_scene *ss) {
    static ray3 rays[TRAYS];
    static surf_hit want[TRAYS];
    static int want_hit[TRAYS];
    rng g;
    rng_seed(&g, 8, 0, 0, 0);
    for (int i = 0; i < TRAYS; ++i) {
        vec3 o = v3(-5 + 30 * rng_f(&g), -45 + 150 * rng_f(&g), -6 + 12 * rng_f(&g));
        rays[i] = ray(o, smp_uniform_sphere(rng_f(&g), rng_f(&g)));
        want_hit[i] = surf_intersect(ss, &rays[i], 0, INFINITY, VIS_ALL, &want[i]);
    }
    pthread_t th[TTHREADS];
    tjob jobs[TTHREADS];
    int started = 0, mism = 0;
    for (int k = 0; k < TTHREADS; ++k) {
        jobs[k] = (tjob){ss, rays, want, want_hit, 0};
        if (pthread_create(&th[k], NULL, thread_main, &jobs[k]) == 0) ++started;
    }
    for (int k = 0; k < started; ++k) {
        pthread_join(th[k], NULL);
        mism += jobs[k].mismatches;
    }
    CHECK(started == TTHREADS && mism == 0, "threads: %d mismatches over %d threads", mism, started);
}

static void geometry_tests(void) {
    xform id = xf_identity();
    shape sh[S_COUNT];
    sh[S_SPHERE] = sphere(v3(0, 0, 0), 1, id, VIS_ALL);
    /* a similarity (rotation, uniform scale 2, translation): still an analytic sphere */
    xform sim = xf_mul(xf_translate(v3(10, 0, 0)), xf_mul(xf_rotate(30, v3(1, 2, 3)), xf_scale(v3s(2))));
    sh[S_SPHERE_XF] = sphere(v3(0, 0, 0), 1, sim, VIS_ALL);
    /* non-uniform scale: an ellipsoid with semi-axes 2, 1, 1 centred at (0, 10, 0) */
    sh[S_ELLIPSOID] = sphere(v3(0, 0, 0), 1, xf_mul(xf_translate(v3(0, 10, 0)), xf_scale(v3(2, 1, 1))), VIS_ALL);
    /* quad in z = 0 rotated 90° about x into y = 0, moved to x = 20: spans x 19..21, z -1..1,
       normal (0,-1,0) */
    sh[S_QUAD] = quad(v3(-1, -1, 0), v3(2, 0, 0), v3(0, 2, 0), xf_mul(xf_translate(v3(20, 0, 0)), xf_rotate(90, v3(1, 0, 0))), VIS_ALL);
    sh[S_CUBE] = mesh(MESHES "cube.obj", xf_translate(v3(0, 20, 0)), VIS_ALL);
    sh[S_CUBE_N] = mesh(MESHES "cube_normals.obj", xf_translate(v3(0, 40, 0)), VIS_ALL);
    /* mirrored: the symmetric cube must keep outward normals */
    sh[S_CUBE_PLY] = mesh(MESHES "cube.ply", xf_mul(xf_translate(v3(0, 60, 0)), xf_scale(v3(-1, 1, 1))), VIS_ALL);
    /* the glTF node scales by 0.5 and moves by (2,0,0): [1.5,2.5] x [-0.5,0.5]^2, here + (0,80,0) */
    sh[S_CUBE_GLTF] = mesh(MESHES "cube.gltf", xf_translate(v3(0, 80, 0)), VIS_ALL);
    sh[S_TWO] = mesh(MESHES "two_parts.obj", xf_translate(v3(0, 100, 0)), VIS_ALL);
    sh[S_CAM_ONLY] = sphere(v3(0, -20, 0), 1, id, VIS_CAMERA);
    sh[S_SHADOW_QUAD] = quad(v3(-2, -22, -5), v3(4, 0, 0), v3(0, 4, 0), id, VIS_SHADOW | VIS_INDIRECT);
    sh[S_ELL_CAM] = sphere(v3(0, 0, 0), 1, xf_mul(xf_translate(v3(0, -40, 0)), xf_scale(v3(1, 3, 1))), VIS_CAMERA);
    hz_scene s = make_scene(sh, S_COUNT);
    hz_error err;
    surf_scene *ss = NULL;
    hz_status st = surf_build(&ss, &s, &err);
    CHECK(st == HZ_OK, "build: %s", err.message);
    if (st != HZ_OK) return;
    CHECK(surf_count(ss) == S_COUNT, "count %d", surf_count(ss));
    unsigned cam = VIS_CAMERA;

    /* sphere */
    expect_hit(ss, "sphere head-on", v3(0, 0, -5), v3(0, 0, 1), cam, S_SPHERE, 4, v3(0, 0, -1), 1);
    expect_hit(ss, "sphere off-centre", v3(0.6f, 0, -5), v3(0, 0, 1), cam, S_SPHERE, 4.2f, v3(0.6f, 0, -0.8f), 1);
    expect_hit(ss, "sphere from inside", v3(0, 0, 0), v3(1, 0, 0), cam, S_SPHERE, 1, v3(1, 0, 0), 0);
    {
        /* far side through tmin; nothing within tmax short of the surface */
        ray3 r = ray(v3(0, 0, -5), v3(0, 0, 1));
        surf_hit h;
        CHECK(!surf_intersect(ss, &r, 0, 3.99f, cam, &h), "sphere: hit beyond tmax");
        CHECK(surf_intersect(ss, &r, 4.01f, INFINITY, cam, &h) && fabsf(h.t - 6) < 1e-4f && !h.front,
              "sphere: tmin skips to the far side (t=%g)", h.t);
        CHECK(!surf_occluded(ss, &r, 0, 3.99f, cam) && surf_occluded(ss, &r, 0, 4.01f, cam), "sphere: occlusion range");
    }
    expect_hit(ss, "transformed sphere", v3(10, 0, -10), v3(0, 0, 1), cam, S_SPHERE_XF, 8, v3(0, 0, -1), 1);
    expect_hit(ss, "transformed sphere, side", v3(10 + 2 * 0.6f, 0, -10), v3(0, 0, 1), cam, S_SPHERE_XF,
               10 - 2 * 0.8f, v3(0.6f, 0, -0.8f), 1);
    /* ellipsoid x²/4 + (y-10)² + z² = 1 */
    expect_hit(ss, "ellipsoid along x", v3(-10, 10, 0), v3(1, 0, 0), cam, S_ELLIPSOID, 8, v3(-1, 0, 0), 1);
    expect_hit(ss, "ellipsoid along z", v3(0, 10, -5), v3(0, 0, 1), cam, S_ELLIPSOID, 4, v3(0, 0, -1), 1);
    {
        float z = -sqrtf(0.75f);
        expect_hit(ss, "ellipsoid oblique", v3(1, 10, -5), v3(0, 0, 1), cam, S_ELLIPSOID, 5 + z,
                   v3_norm(v3(0.25f, 0, z)), 1);
        expect_hit(ss, "ellipsoid from inside", v3(0, 10, 0), v3(1, 0, 0), cam, S_ELLIPSOID, 2, v3(1, 0, 0), 0);
    }
    /* quad */
    expect_hit(ss, "quad from above", v3(20.5f, 5, 0.25f), v3(0, -1, 0), cam, S_QUAD, 5, v3(0, -1, 0), 0);
    expect_hit(ss, "quad from below", v3(20.5f, -3, 0.25f), v3(0, 1, 0), cam, S_QUAD, 3, v3(0, -1, 0), 1);
    expect_hit(ss, "quad oblique", v3(19.5f, 2, -0.5f), v3(1, -2, 1), cam, S_QUAD, sqrtf(6), v3(0, -1, 0), 0);
    expect_miss(ss, "beside the quad", v3(21.5f, 5, 0), v3(0, -1, 0), cam);
    /* meshes */
    expect_hit(ss, "obj cube", v3(0.5f, 20.25f, 5), v3(0, 0, -1), cam, S_CUBE, 4, v3(0, 0, 1), 1);
    expect_hit(ss, "obj cube from inside", v3(0, 20, 0), v3(1, 0, 0), cam, S_CUBE, 1, v3(1, 0, 0), 0);
    expect_hit(ss, "obj cube -y face", v3(0.3f, 15, -0.7f), v3(0, 1, 0), cam, S_CUBE, 4, v3(0, -1, 0), 1);
    expect_hit(ss, "mirrored ply cube", v3(5, 60.3f, 0.2f), v3(-1, 0, 0), cam, S_CUBE_PLY, 4, v3(1, 0, 0), 1);
    expect_hit(ss, "mirrored ply cube, other side", v3(-5, 60.3f, 0.2f), v3(1, 0, 0), cam, S_CUBE_PLY, 4, v3(-1, 0, 0), 1);
    expect_hit(ss, "gltf cube (node transform)", v3(2, 80.1f, 5), v3(0, 0, -1), cam, S_CUBE_GLTF, 4.5f, v3(0, 0, 1), 1);
    expect_hit(ss, "gltf cube from its centre", v3(2, 80, 0), v3(1, 0, 0), cam, S_CUBE_GLTF, 0.5f, v3(1, 0, 0), 0);
    expect_hit(ss, "two-part obj, first part", v3(0, 100, 5), v3(0, 0, -1), cam, S_TWO, 4, v3(0, 0, 1), 1);
    expect_hit(ss, "two-part obj, second part", v3(4, 100, 5), v3(0, 0, -1), cam, S_TWO, 4, v3(0, 0, 1), 1);
    {
        /* interpolated shading normals: on the +z face n ∝ (x, y, 1) */
        ray3 r = ray(v3(0.5f, 40.25f, 5), v3(0, 0, -1));
        surf_hit h;
        CHECK(surf_intersect(ss, &r, 0, INFINITY, cam, &h), "normals cube: no hit");
        vec3 want = v3_norm(v3(0.5f, 0.25f, 1));
        CHECK(near3(h.ns, want, 1e-5f), "normals cube: ns = (%g %g %g), expected (%g %g %g)", h.ns.x, h.ns.y,
              h.ns.z, want.x, want.y, want.z);
        CHECK(near3(h.ng, v3(0, 0, 1), 1e-6f), "normals cube: ng (%g %g %g)", h.ng.x, h.ng.y, h.ng.z);
        r = ray(v3(0, 20.25f, 5), v3(0, 0, -1));
        CHECK(surf_intersect(ss, &r, 0, INFINITY, cam, &h) && near3(h.ns, h.ng, 1e-6f),
              "cube without normals: ns == ng");
    }
    /* visibility: a camera-only sphere in front of a shadow/indirect-only quad */
    expect_hit(ss, "camera-only sphere, camera ray", v3(0, -20, 5), v3(0, 0, -1), VIS_CAMERA, S_CAM_ONLY, 4, v3(0, 0, 1), 1);
    expect_hit(ss, "camera-only sphere, shadow ray sees the quad", v3(0, -20, 5), v3(0, 0, -1), VIS_SHADOW,
               S_SHADOW_QUAD, 10, v3(0, 0, 1), 1);
    expect_hit(ss, "either class", v3(0, -20, 5), v3(0, 0, -1), VIS_SHADOW | VIS_CAMERA, S_CAM_ONLY, 4, v3(0, 0, 1), 1);
    expect_miss(ss, "quad invisible to camera", v3(1.5f, -21.5f, 5), v3(0, 0, -1), VIS_CAMERA);
    expect_hit(ss, "quad seen by indirect", v3(1.5f, -21.5f, 5), v3(0, 0, -1), VIS_INDIRECT, S_SHADOW_QUAD, 10, v3(0, 0, 1), 1);
    expect_miss(ss, "mask 0 sees nothing", v3(0, 0, -5), v3(0, 0, 1), 0);
    expect_hit(ss, "camera-only ellipsoid", v3(0, -40, 5), v3(0, 0, -1), VIS_CAMERA, S_ELL_CAM, 4, v3(0, 0, 1), 1);
    expect_miss(ss, "camera-only ellipsoid, shadow ray", v3(0, -40, 5), v3(0, 0, -1), VIS_SHADOW);
    expect_miss(ss, "camera-only ellipsoid, indirect ray", v3(0, -42, 5), v3(0, 0, -1), VIS_INDIRECT);

    /* bounds: the union of every shape */
    box3 b = surf_bounds(ss);
    CHECK(b.lo.x <= -2 && b.hi.x >= 21 && b.lo.y <= -43 && b.hi.y >= 101 && b.lo.z <= -5 && b.hi.z >= 1 &&
              b.hi.y < 102 && b.lo.y > -44,
          "bounds (%g %g %g)-(%g %g %g)", b.lo.x, b.lo.y, b.lo.z, b.hi.x, b.hi.y, b.hi.z);

    /* occlusion agrees with intersection over random rays, in every class */
    rng g;
    rng_seed(&g, 5, 0, 0, 0);
    int disagree = 0, hits = 0;
    for (int i = 0; i < 20000; ++i) {
        vec3 o = v3(-5 + 30 * rng_f(&g), -45 + 150 * rng_f(&g), -6 + 12 * rng_f(&g));
        vec3 d = smp_uniform_sphere(rng_f(&g), rng_f(&g));
        unsigned mask = 1u << (rng_u32(&g) % 3);
        ray3 r = ray(o, d);
        surf_hit h;
        int hit = surf_intersect(ss, &r, 0, INFINITY, mask, &h);
        hits += hit;
        if (surf_occluded(ss, &r, 0, INFINITY, mask) != hit) ++disagree;
        if (hit && surf_occluded(ss, &r, 0, h.t * (1 - 1e-5f), mask)) ++disagree;
        if (hit && !surf_occluded(ss, &r, 0, h.t * (1 + 1e-5f), mask)) ++disagree;
    }
    CHECK(disagree == 0 && hits > 100, "occlusion disagrees with intersection %d times (%d hits)", disagree, hits);
    thread_tests(ss);
    surf_free(ss);
}

/* Rays leaving convex shapes by reflection never hit them again; rays that enter hit the far
   side at a proper distance. Includes a huge sphere and quad far from the origin, where a
   fixed epsilon of a few ulps of p is not enough. */
static void offset_tests(void) {
    xform id = xf_identity();
    shape sh[4];
    sh[0] = sphere(v3(0, 0, 0), 1, id, VIS_ALL);
    sh[1] = sphere(v3(0, -1000, 0), 1000, xf_translate(v3(3000, 0, 0)), VIS_ALL); /* a ground "plane" */
    sh[2] = quad(v3(-5000, 0, -5000), v3(0, 0, 10000), v3(10000, 0, 0), xf_translate(v3(0, 0, 20000)), VIS_ALL);
    sh[3] = sphere(v3(0, 0, 0), 1, xf_mul(xf_translate(v3(-10, 0, 0)), xf_scale(v3(3, 0.5f, 1))), VIS_ALL);
    hz_scene s = make_scene(sh, 4);
    hz_error err;
    surf_scene *ss = NULL;
    CHECK(surf_build(&ss, &s, &err) == HZ_OK, "offset scene: %s", err.message);
    if (!ss) return;
    rng g;
    rng_seed(&g, 11, 0, 0, 0);
    vec3 targets[4] = {v3(0, 0, 0), v3(3000, -1000, 0), v3(0, 0, 20000), v3(-10, 0, 0)};
    float reach[4] = {1.2f, 1000, 5000, 3};
    int self = 0, inside_bad = 0, tried = 0;
    for (int k = 0; k < 4; ++k) {
        for (int i = 0; i < 5000; ++i) {
            /* aim from outside at a random point near the shape */
            vec3 d = smp_uniform_sphere(rng_f(&g), rng_f(&g));
            vec3 aim = v3_add(targets[k], v3_scale(smp_uniform_sphere(rng_f(&g), rng_f(&g)), 0.5f * reach[k] * rng_f(&g)));
            if (k == 1) aim = v3(3000 + 20 * (rng_f(&g) - 0.5f), 0, 20 * (rng_f(&g) - 0.5f)); /* near the top */
            if (k == 2) aim = v3(2000 * (rng_f(&g) - 0.5f), 0, 20000 + 2000 * (rng_f(&g) - 0.5f));
            ray3 r = ray(v3_sub(aim, v3_scale(d, 3 * reach[k] + 10)), d);
            surf_hit h;
            if (!surf_intersect(ss, &r, 0, INFINITY, VIS_ALL, &h) || h.shape != k) continue;
            if (!h.front && k != 2) continue; /* started inside: a reflection would come back */
            ++tried;
            /* reflect about ng */
            vec3 n = h.front ? h.ng : v3_scale(h.ng, -1);
            vec3 refl = v3_norm(v3_sub(r.d, v3_scale(n, 2 * v3_dot(r.d, n))));
            ray3 r2 = {surf_spawn(&h, refl), refl, 0};
            surf_hit h2;
            if (surf_intersect(ss, &r2, 0, INFINITY, VIS_ALL, &h2) && h2.shape == k) ++self;
            if (k == 2) continue; /* a quad has no inside */
            /* continue into the shape: the exit must be well past the entry */
            ray3 r3 = {surf_spawn(&h, r.d), r.d, 0};
            surf_hit h3;
            if (!surf_intersect(ss, &r3, 0, INFINITY, VIS_ALL, &h3) || h3.shape != k || h3.front ||
                h3.t < 1e-4f * reach[k] * fabsf(v3_dot(r.d, h.ng)))
                ++inside_bad;
        }
    }
    CHECK(tried > 10000, "offset tests: only %d hits", tried);
    CHECK(self == 0, "offset: %d reflected rays hit their own convex shape again (of %d)", self, tried);
    CHECK(inside_bad == 0, "offset: %d entering rays did not reach the far side (of %d)", inside_bad, tried);
    /* surf_offset moves to the side of dir */
    vec3 p = v3(1, 2, 3), ng = v3(0, 0, 1);
    CHECK(surf_offset(p, ng, v3(0, 0, 1)).z > 3 && surf_offset(p, ng, v3(0, 0, -1)).z < 3 &&
              surf_offset(v3(0, 0, 0), ng, v3(0, 1, -1)).z < 0,
          "surf_offset picks the side of dir");
    surf_free(ss);
}

static void expect_error(const char *file, const char *name, const char *words) {
    shape sh[2];
    sh[0] = sphere(v3(0, 0, 0), 1, xf_identity(), VIS_ALL);
    sh[1] = mesh(file, xf_identity(), VIS_ALL);
    hz_scene s = make_scene(sh, 2);
    hz_error err;
    memset(&err, 0, sizeof err);
    surf_scene *ss = (surf_scene *)&err; /* must be reset to NULL */
    hz_status st = surf_build(&ss, &s, &err);
    CHECK(st == HZ_ERR_INVALID && ss == NULL, "%s: status %d", name, (int)st);
    CHECK(strstr(err.message, name) != NULL, "%s: message does not name the file: %s", name, err.message);
    CHECK(strstr(err.message, words) != NULL, "%s: message lacks \"%s\": %s", name, words, err.message);
    CHECK(!strchr(err.message, '\n'), "%s: message spans lines", name);
}

static void error_tests(void) {
    expect_error(MESHES "nonexistent.obj", "nonexistent.obj", "cannot read mesh: ");
    expect_error(MESHES "empty.obj", "empty.obj", "mesh holds no triangles");
    expect_error(MESHES "garbage.obj", "garbage.obj", "cannot read mesh: ");
    expect_error(MESHES "corrupt.ply", "corrupt.ply", "cannot read mesh: ");
    expect_error(MESHES, "meshes", "cannot read mesh: "); /* a folder */

    /* other invalid shapes */
    shape sh[1];
    hz_error err;
    surf_scene *ss;
    sh[0] = quad(v3(0, 0, 0), v3(1, 0, 0), v3(2, 0, 0), xf_identity(), VIS_ALL);
    hz_scene s = make_scene(sh, 1);
    CHECK(surf_build(&ss, &s, &err) == HZ_ERR_INVALID && strstr(err.message, "shapes[0]"), "degenerate quad: %s", err.message);
    sh[0] = sphere(v3(0, 0, 0), 1, xf_scale(v3(1, 0, 1)), VIS_ALL);
    CHECK(surf_build(&ss, &s, &err) == HZ_ERR_INVALID && strstr(err.message, "singular"), "singular transform: %s", err.message);
    sh[0] = sphere(v3(0, 0, 0), 1, xf_identity(), VIS_ALL);
    sh[0].material = 3;
    CHECK(surf_build(&ss, &s, &err) == HZ_ERR_INVALID && strstr(err.message, "material"), "material index: %s", err.message);

    /* no shapes: a valid scene nothing hits */
    s = make_scene(NULL, 0);
    CHECK(surf_build(&ss, &s, &err) == HZ_OK && ss, "empty scene builds");
    ray3 r = ray(v3(0, 0, 0), v3(0, 0, 1));
    surf_hit h;
    CHECK(!surf_intersect(ss, &r, 0, INFINITY, VIS_ALL, &h) && !surf_occluded(ss, &r, 0, INFINITY, VIS_ALL),
          "empty scene hits nothing");
    CHECK(box_is_empty(surf_bounds(ss)), "empty scene has empty bounds");
    surf_free(ss);
    CHECK(!surf_intersect(NULL, &r, 0, INFINITY, VIS_ALL, &h) && !surf_occluded(NULL, &r, 0, INFINITY, VIS_ALL),
          "NULL scene hits nothing");
    surf_free(NULL);
}

int main(void) {
    geometry_tests();
    offset_tests();
    error_tests();
    return tl_finish("test_surface");
}
