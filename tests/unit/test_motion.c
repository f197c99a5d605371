/* test_motion: transformation motion blur. The T·R·U decomposition and slerp, swept bounds
   that hold at every time (not only at the samples), octree time spans that never reject a
   time at which a volume is there, blurred renders equal to the mean of still renders, world
   and camera space alike, and static scenes unchanged by the temporal code. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "testlib.h"
#include "accel.h"
#include "rng.h"
#include "scene.h"
#include "surface.h"
#include "volume.h"

static float uni(rng *g, float a, float b) { return a + (b - a) * rng_f(g); }

static float mat_diff(xform a, xform b) {
    float d = 0;
    for (int i = 0; i < 12; ++i) d = fmaxf(d, fabsf(a.m[i] - b.m[i]));
    return d;
}

static float mat_mag(xform a) {
    float d = 0;
    for (int i = 0; i < 12; ++i) d = fmaxf(d, fabsf(a.m[i]));
    return d;
}

static vec3 random_axis(rng *g) {
    for (;;) {
        vec3 a = v3(uni(g, -1, 1), uni(g, -1, 1), uni(g, -1, 1));
        if (v3_len(a) > 0.1f) return a;
    }
}

/* T · R · S · shear, optionally mirrored */
static xform random_affine(rng *g, int shear, int mirror, float max_deg) {
    xform x = xf_identity();
    if (shear) {
        x.m[1] = uni(g, -0.5f, 0.5f);
        x.m[2] = uni(g, -0.5f, 0.5f);
        x.m[6] = uni(g, -0.5f, 0.5f);
    }
    x = xf_mul(xf_scale(v3(uni(g, 0.3f, 3), uni(g, 0.3f, 3), uni(g, 0.3f, 3) * (mirror ? -1.0f : 1.0f))), x);
    x = xf_mul(xf_rotate(uni(g, -max_deg, max_deg), random_axis(g)), x);
    return xf_mul(xf_translate(v3(uni(g, -5, 5), uni(g, -5, 5), uni(g, -5, 5))), x);
}

static xform random_rigid(rng *g, float max_deg, float reach) {
    xform r = xf_rotate(uni(g, -max_deg, max_deg), random_axis(g));
    return xf_mul(xf_translate(v3(uni(g, -reach, reach), uni(g, -reach, reach), uni(g, -reach, reach))), r);
}

static vec3 in_box(rng *g, box3 b) {
    return v3(uni(g, b.lo.x, b.hi.x), uni(g, b.lo.y, b.hi.y), uni(g, b.lo.z, b.hi.z));
}

/* ---------------------------------------------------------------- decomposition, slerp */

static void test_decompose(void) {
    rng g;
    rng_seed(&g, 1, 0, 0, 0);
    int bad = 0, badq = 0, badu = 0;
    for (int i = 0; i < 2000; ++i) {
        int mirror = i % 3 == 0;
        xform x = random_affine(&g, i % 2, mirror, 180);
        xf_trs d = xf_decompose(&x);
        xform y = xf_compose(&d);
        if (!(mat_diff(x, y) <= 2e-6f * (1 + mat_mag(x)))) {
            if (!bad) fprintf(stderr, "decompose: %g off\n", mat_diff(x, y));
            ++bad;
        }
        float ql = sqrtf(d.q[0] * d.q[0] + d.q[1] * d.q[1] + d.q[2] * d.q[2] + d.q[3] * d.q[3]);
        badq += !(fabsf(ql - 1) < 1e-6f);
        badu += !(d.u[0] > 0 && d.u[3] > 0 && (d.u[5] < 0) == mirror);
    }
    CHECK(bad == 0, "%d of 2000 affine maps not T·R·U again", bad);
    CHECK(badq == 0, "%d quaternions not unit", badq);
    CHECK(badu == 0, "%d stretches with the wrong diagonal signs", badu);
    /* no shear, no mirror: U is the scale, with zero shear */
    xform x = xf_mul(xf_translate(v3(1, 2, 3)), xf_mul(xf_rotate(37, v3(1, 2, 0.5f)), xf_scale(v3(2, 3, 4))));
    xf_trs d = xf_decompose(&x);
    CHECK(fabsf(d.u[0] - 2) < 1e-5f && fabsf(d.u[3] - 3) < 1e-5f && fabsf(d.u[5] - 4) < 1e-5f &&
              fabsf(d.u[1]) < 1e-5f && fabsf(d.u[2]) < 1e-5f && fabsf(d.u[4]) < 1e-5f,
          "scale read back: %g %g %g shear %g %g %g", d.u[0], d.u[3], d.u[5], d.u[1], d.u[2], d.u[4]);
}

static motion two_samples(float t0, xform a, float t1, xform b) {
    motion m;
    memset(&m, 0, sizeof m);
    m.n = 2;
    m.s[0].time = t0;
    m.s[0].x = a;
    m.s[1].time = t1;
    m.s[1].x = b;
    return m;
}

static void test_interpolation(void) {
    /* rotation by slerp and translation by lerp, separately: at the middle of a 170° turn
       about z the transform is the 85° turn, with the translation halfway (a matrix lerp
       would shrink it) */
    xform a = xf_translate(v3(0, 0, 0)), b = xf_mul(xf_translate(v3(4, 2, 0)), xf_rotate(170, v3(0, 0, 1)));
    motion m = two_samples(0, a, 1, b);
    motion_prepare(&m);
    xform mid = motion_at(&m, 0.5f), want = xf_mul(xf_translate(v3(2, 1, 0)), xf_rotate(85, v3(0, 0, 1)));
    CHECK(mat_diff(mid, want) < 1e-5f, "slerp middle off by %g", mat_diff(mid, want));
    /* the shorter arc: a 190° turn is a −170° one */
    motion m2 = two_samples(0, xf_identity(), 1, xf_rotate(190, v3(0, 0, 1)));
    motion_prepare(&m2);
    mid = motion_at(&m2, 0.5f);
    CHECK(mat_diff(mid, xf_rotate(-85, v3(0, 0, 1))) < 1e-5f, "shorter arc off by %g",
          mat_diff(mid, xf_rotate(-85, v3(0, 0, 1))));
    /* a quarter of the way, scale interpolates linearly */
    motion m3 = two_samples(2, xf_scale(v3(1, 1, 1)), 6, xf_scale(v3(3, 5, 1)));
    motion_prepare(&m3);
    CHECK(mat_diff(motion_at(&m3, 3), xf_scale(v3(1.5f, 2, 1))) < 1e-6f, "scale lerp");
    /* the samples themselves exactly, and clamped outside */
    xform at0 = motion_at(&m, 0), at1 = motion_at(&m, 1), before = motion_at(&m, -3), after = motion_at(&m, 7);
    CHECK(!memcmp(at0.m, a.m, sizeof a.m) && !memcmp(at1.m, b.m, sizeof b.m), "sample times give the samples");
    CHECK(!memcmp(before.m, a.m, sizeof a.m) && !memcmp(after.m, b.m, sizeof b.m), "clamped outside the samples");
    /* identical samples make a static motion */
    motion m4 = two_samples(0, b, 1, b);
    motion_prepare(&m4);
    CHECK(m4.n == 1, "identical samples are static: n = %d", m4.n);
    /* an unprepared motion interpolates the same way */
    motion raw = two_samples(0, a, 1, b);
    CHECK(mat_diff(motion_at(&raw, 0.3f), motion_at(&m, 0.3f)) < 1e-5f, "unprepared motion");

    /* motion_to_local inverts motion_at; motion_frame_at inverts the rigid part */
    rng g;
    rng_seed(&g, 2, 0, 0, 0);
    int bad = 0, badf = 0;
    for (int i = 0; i < 500; ++i) {
        motion r = two_samples(0, random_affine(&g, i % 2, 0, 180), 1, random_affine(&g, i % 2, 0, 180));
        motion_prepare(&r);
        float t = uni(&g, -0.2f, 1.2f);
        xform x = motion_at(&r, t), inv;
        xf_inverse(x, &inv);
        vec3 p = v3(uni(&g, -5, 5), uni(&g, -5, 5), uni(&g, -5, 5));
        vec3 q1 = motion_to_local(&r, t, p), q2 = xf_point(&inv, p);
        bad += !(v3_len(v3_sub(q1, q2)) < 1e-4f * (1 + v3_len(q2)));
        motion f = two_samples(0, random_rigid(&g, 180, 5), 1, random_rigid(&g, 180, 5));
        motion_prepare(&f);
        xform fi = motion_frame_at(&f, t), fx = motion_at(&f, t), id = xf_mul(fi, fx);
        badf += !(mat_diff(id, xf_identity()) < 1e-5f);
    }
    CHECK(bad == 0, "%d of 500 motion_to_local disagree with the inverse of motion_at", bad);
    CHECK(badf == 0, "%d of 500 frames not the inverse of a rigid motion", badf);
}

/* ---------------------------------------------------------------- swept bounds */

static motion random_motion(rng *g, int rigid) {
    motion m;
    memset(&m, 0, sizeof m);
    m.n = 2 + (int)(rng_u32(g) % 3);
    float t = uni(g, -0.1f, 0.2f);
    for (int i = 0; i < m.n; ++i) {
        m.s[i].time = t;
        m.s[i].x = rigid ? random_rigid(g, 180, 4) : random_affine(g, i % 2, 0, 180);
        t += uni(g, 0.1f, 0.6f);
    }
    motion_prepare(&m);
    return m;
}

static void test_sweeps(void) {
    rng g;
    rng_seed(&g, 3, 0, 0, 0);
    int bad = 0, badi = 0, nofit = 0, pairs = 0;
    double loose = 0;
    for (int trial = 0; trial < 200; ++trial) {
        motion m = random_motion(&g, 0), f = random_motion(&g, 1);
        const motion *frame = trial % 2 ? &f : NULL;
        vec3 c = v3(uni(&g, -1, 1), uni(&g, -1, 1), uni(&g, -1, 1));
        vec3 h = v3(uni(&g, 0.05f, 1), uni(&g, 0.05f, 1), uni(&g, 0.05f, 1));
        box3 b = {v3_sub(c, h), v3_add(c, h)};
        float t0 = uni(&g, -0.2f, 1.0f), t1 = t0 + uni(&g, 0, 0.8f);
        if (trial % 7 == 0) t1 = t0; /* an instant */
        box3 sw = motion_sweep(&m, frame, b, t0, t1);
        box3 hull = box_empty();
        for (int k = 0; k < 500; ++k, ++pairs) {
            float t = uni(&g, t0, t1);
            vec3 x = in_box(&g, b);
            vec3 y = xf_point((xform[]){motion_at(&m, t)}, x);
            if (frame) y = xf_point((xform[]){motion_frame_at(frame, t)}, y);
            hull = box_grow(hull, y);
            if (!box_inside(sw, y)) {
                if (!bad) fprintf(stderr, "sweep: trial %d misses a point at t %g\n", trial, t);
                ++bad;
            }
        }
        loose += box_diag(sw) / (box_diag(hull) + 1e-3f);
        /* the reverse: a frame box around the sweep's middle */
        vec3 cc = box_center(sw), hh = v3_scale(box_size(sw), uni(&g, 0.05f, 0.5f));
        box3 fb = {v3_sub(cc, hh), v3_add(cc, hh)}, lb;
        if (!motion_sweep_inverse(&m, frame, fb, t0, t1, &lb)) {
            ++nofit;
            continue;
        }
        for (int k = 0; k < 500; ++k) {
            float t = uni(&g, t0, t1);
            vec3 y = in_box(&g, fb);
            if (frame) {
                xform fi = motion_frame_at(frame, t), fw;
                xf_inverse(fi, &fw);
                y = xf_point(&fw, y);
            }
            vec3 z = motion_to_local(&m, t, y);
            if (!box_inside(lb, z)) {
                if (!badi) fprintf(stderr, "inverse sweep: trial %d misses a point at t %g\n", trial, t);
                ++badi;
            }
        }
    }
    CHECK(bad == 0, "%d of %d (point, time) pairs outside the swept bounds", bad, pairs);
    CHECK(badi == 0, "%d (point, time) pairs outside the inverse swept bounds", badi);
    CHECK(nofit == 0, "%d inverse sweeps found no bound", nofit);
    loose /= 200;
    CHECK(loose < 1.6, "swept boxes are loose: diagonal %.2f times the sampled hull's", loose);
    fprintf(stderr, "sweeps: mean diagonal %.3f of the sampled hull's\n", loose);

    /* a half turn about z of a box off the axis: between the samples the box passes
       through points neither sample's box holds, and the sweep must contain them */
    motion spin = two_samples(0, xf_identity(), 1, xf_rotate(180, v3(0, 0, 1)));
    motion_prepare(&spin);
    box3 b = {v3(2, -0.1f, -0.1f), v3(2.2f, 0.1f, 0.1f)};
    box3 sw = motion_sweep(&spin, NULL, b, 0, 1);
    CHECK(sw.hi.y >= 2.2f && box_inside(sw, v3(0, 2.1f, 0)), "half turn: y reaches %g", sw.hi.y);
    /* a frame that moves with the volume cancels: the sweep stays the box */
    motion mv = two_samples(0, xf_translate(v3(0, 0, 0)), 1, xf_translate(v3(10, 0, 0)));
    motion_prepare(&mv);
    box3 rel = motion_sweep(&mv, &mv, b, 0, 1);
    CHECK(box_diag(rel) < 1.01f * box_diag(b) + 1e-3f, "co-moving frame: diagonal %g for %g", box_diag(rel),
          box_diag(b));
}

/* ---------------------------------------------------------------- scenes */

static const char *scene_accel = "octree"; /* render.accel of the scenes below */

/* A moving scene: a moving, turning camera and n volumes of every analytic type, most of
   them moving (translation, turns up to 180°, changing scale), some static. */
static const char *motion_scene(const char *name, int n, const char *space, int spans, float sh0, float sh1,
                                int spp, int seed, int size, float dens) {
    static char json[65536];
    rng g;
    rng_seed(&g, 77, (uint64_t)n, 0, 0);
    int k = snprintf(json, sizeof json,
                     "{\"format\": \"haze-1\", \"render\": {\"width\": %d, \"height\": %d, \"spp\": %d, \"seed\": %d,"
                     " \"max_depth\": 3, \"alpha\": false, \"threads\": 2, \"accel\": \"%s\","
                     " \"octree\": {\"space\": \"%s\", \"time_spans\": %s}},"
                     " \"camera\": {\"fov\": 45, \"shutter\": [%g, %g], \"motion\": ["
                     "{\"time\": 0, \"transform\": [{\"look_at\": {\"eye\": [0, 0.5, 9], \"target\": [0, 0, 0]}}]},"
                     "{\"time\": 1, \"transform\": [{\"look_at\": {\"eye\": [2.5, 0.2, 8.5], \"target\": [1, 0.3, 0]}}]}]},"
                     " \"lights\": [{\"type\": \"environment\", \"radiance\": [0.3, 0.35, 0.4]},"
                     " {\"type\": \"distant\", \"direction\": [-1, -2, -1], \"irradiance\": [2, 2, 2]}],"
                     " \"volumes\": [",
                     3 * size / 2, size, spp, seed, scene_accel, space, spans ? "true" : "false", sh0, sh1);
    for (int i = 0; i < n; ++i) {
        char dbuf[256];
        switch (i % 3) {
        case 0:
            snprintf(dbuf, sizeof dbuf, "{\"type\": \"sphere\", \"value\": %g, \"radius\": %g, \"falloff\": %g}",
                     dens * uni(&g, 1, 3), uni(&g, 0.5f, 1), uni(&g, 0.2f, 0.5f));
            break;
        case 1:
            snprintf(dbuf, sizeof dbuf,
                     "{\"type\": \"noise\", \"bounds\": [[-0.8, -0.6, -0.7], [0.8, 0.6, 0.7]], \"frequency\": %g,"
                     " \"seed\": %d}, \"density_scale\": %g",
                     uni(&g, 0.8f, 2), i, 2 * dens);
            break;
        default:
            snprintf(dbuf, sizeof dbuf, "{\"type\": \"constant\", \"value\": %g, \"bounds\": [[-0.4, -0.3, -0.5], [0.4, 0.3, 0.5]]}",
                     dens * uni(&g, 0.3f, 1.5f));
        }
        k += snprintf(json + k, sizeof json - (size_t)k, "%s{\"density\": %s, \"albedo\": [0.8, 0.7, 0.6], ",
                      i ? ", " : "", dbuf);
        vec3 c = v3(uni(&g, -3, 3), uni(&g, -1.5f, 1.5f), uni(&g, -2, 1));
        if (i % 5 == 4) {
            k += snprintf(json + k, sizeof json - (size_t)k, "\"transform\": [{\"translate\": [%g, %g, %g]}]}", c.x,
                          c.y, c.z);
            continue;
        }
        int ns = 2 + (i % 2);
        k += snprintf(json + k, sizeof json - (size_t)k, "\"motion\": [");
        float t = 0;
        for (int j = 0; j < ns; ++j) {
            vec3 ax = random_axis(&g);
            k += snprintf(json + k, sizeof json - (size_t)k,
                          "%s{\"time\": %g, \"transform\": [{\"scale\": [%g, %g, %g]}, {\"rotate\": [%g, %g, %g, %g]},"
                          " {\"translate\": [%g, %g, %g]}]}",
                          j ? ", " : "", t, uni(&g, 0.7f, 1.3f), uni(&g, 0.7f, 1.3f), uni(&g, 0.7f, 1.3f),
                          uni(&g, -180, 180), ax.x, ax.y, ax.z, c.x, c.y, c.z);
            c = v3_add(c, v3(uni(&g, -2, 2), uni(&g, -1, 1), uni(&g, -1, 1)));
            t = j + 2 == ns ? 1.0f : uni(&g, 0.2f, 0.7f);
        }
        k += snprintf(json + k, sizeof json - (size_t)k, "]}");
    }
    snprintf(json + k, sizeof json - (size_t)k, "]}");
    return tl_write_scene(name, json);
}

static hz_scene *load(const char *path) {
    hz_scene *s = NULL;
    hz_error err;
    if (hz_scene_load(path, NULL, &s, &err) != HZ_OK) {
        fprintf(stderr, "load %s: %s\n", path, err.message);
        return NULL;
    }
    return s;
}

/* ---------------------------------------------------------------- bounds in time */

/* At 1e5 random (point, time) pairs: a walk of a short ray through the point at that time
   yields a segment there that lists every volume with density at the point and whose
   majorant (minorant) is at least (at most) their sum. The walk applies the spans, so a
   node rejecting a time at which a volume is there shows as a missing segment. */
static void test_bounds_in_time(const char *space, int spans) {
    hz_scene *s = load(motion_scene("bounds", 18, space, spans, 0, 1, 1, 0, 16, 1));
    CHECK(s != NULL, "bounds scene loads");
    if (!s) return;
    const aggregate *a = &s->aggregates[0];
    CHECK(a->accel == ACCEL_OCTREE && (a->frame != NULL) == !strcmp(space, "camera"), "octree in %s space", space);
    rng g;
    rng_seed(&g, 5, 0, 0, 0);
    int missing = 0, unlisted = 0, below = 0, above = 0, dense = 0;
    for (int n = 0; n < 100000; ++n) {
        float time = rng_f(&g);
        const volume *v = &s->volumes[rng_u32(&g) % (uint32_t)s->nvolumes];
        vec3 p;
        if (n % 2 == 0) {
            xform x = motion_at(&v->xf, time);
            p = xf_point(&x, in_box(&g, v->density.bounds));
        } else {
            p = in_box(&g, a->bounds);
        }
        vec3 d = v3_norm(random_axis(&g));
        ray3 r = {v3_sub(p, d), d, time};
        vec3 q = ray_at(&r, 1.0f);
        int cls = n % 7 == 0 ? RAY_SHADOW : RAY_CAMERA;
        float truth = 0;
        uint64_t evals = 0;
        for (int i = 0; i < s->nvolumes; ++i) truth += vol_extinction(&s->volumes[i], q, time, &evals);
        dense += truth > 0;
        walker w;
        w.include_empty = 0;
        walk_begin(&w, a, &r, 0.0f, 2.0f, cls);
        seg sg;
        int found = 0;
        while (walk_next(&w, &sg))
            if (sg.t0 <= 1.0f && sg.t1 >= 1.0f) {
                found = 1;
                break;
            }
        if (!found) {
            if (truth > 0) {
                if (!missing) fprintf(stderr, "%s: no segment at t %g where extinction is %g\n", space, time, truth);
                ++missing;
            }
            continue;
        }
        for (int i = 0; i < s->nvolumes; ++i) {
            uint64_t e = 0;
            if (!(vol_extinction(&s->volumes[i], q, time, &e) > 0)) continue;
            int in = 0;
            for (uint32_t j = 0; j < sg.nvols; ++j) in |= sg.vols[j] == (uint32_t)i;
            unlisted += !in;
        }
        if (!(sg.maj >= truth * (1 - 1e-6f))) {
            if (!below) fprintf(stderr, "%s: majorant %g below extinction %g\n", space, sg.maj, truth);
            ++below;
        }
        if (!(sg.min <= truth * (1 + 1e-6f))) ++above;
    }
    CHECK(dense > 30000, "%s: %d of 1e5 pairs have density (the test must probe the volumes)", space, dense);
    CHECK(missing == 0, "%s: %d pairs with density rejected by the walk (time spans or bounds)", space, missing);
    CHECK(unlisted == 0, "%s: %d non-zero volumes missing from segment lists", space, unlisted);
    CHECK(below == 0, "%s: %d pairs above the segment majorant", space, below);
    CHECK(above == 0, "%s: %d pairs below the segment minorant", space, above);
    /* the spans do something: many nodes are occupied for part of the shutter only */
    const oct_tree *t = &a->oct;
    uint32_t partial = 0, live = 0;
    for (uint32_t i = 0; i < t->nnodes; ++i) {
        if (i > 0 && i < OCT_FIRST_CHILD) continue;
        if (!(oct_node_range(t, RAY_CAMERA, i).max > 0)) continue;
        ++live;
        partial += t->span[i][1] - t->span[i][0] < 255;
    }
    if (spans)
        CHECK(partial > live / 10, "%s: only %u of %u live nodes have a partial time span", space, partial, live);
    else
        CHECK(partial == 0 && t->full_spans, "%s: spans off, yet %u partial spans", space, partial);
    fprintf(stderr, "bounds in time (%s, spans %s): %u nodes, %u of %u live ones partial in time\n", space,
            spans ? "on" : "off", t->nnodes, partial, live);
    hz_scene_free(s);
}

/* ---------------------------------------------------------------- renders */

/* Pixel channels whose variance of the mean is below this fraction of the squared mean are
   constant (background): their variance is the rounding of the film's sums, not noise. */
#define TINY_VAR 1e-12

/* z statistics of a − b per pixel and channel, from both images' variances of the mean. */
static void compare(const char *what, const hz_scene *a, const hz_scene *b, double *ratio, double *max_z, double *total_z) {
    int w = hz_film_width(a), h = hz_film_height(a), n = 0;
    double z2 = 0, zmax = 0, d2 = 0, vs = 0, ds = 0, vg = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double ma[4], va[4], mb[4], vb[4];
            hz_film_pixel(a, x, y, ma, va);
            hz_film_pixel(b, x, y, mb, vb);
            for (int c = 0; c < 3; ++c) {
                double v = va[c] + vb[c];
                if (!(v > TINY_VAR * (ma[c] * ma[c] + 1e-6))) continue;
                double z = (ma[c] - mb[c]) / sqrt(v);
                z2 += z * z;
                d2 += (ma[c] - mb[c]) * (ma[c] - mb[c]);
                vs += v;
                if (c == 1) ds += ma[c] - mb[c], vg += v;
                zmax = fmax(zmax, fabs(z));
                ++n;
            }
        }
    *ratio = vs > 0 ? d2 / vs : 0;
    *max_z = zmax;
    *total_z = vg > 0 ? ds / sqrt(vg) : 0; /* one channel: R, G and B go together */
    fprintf(stderr,
            "%s: squared differences %.3f of their expected sum, mean z^2 %.3f, max |z| %.2f, green image sum z %.2f"
            " over %d pixel channels\n",
            what, *ratio, n ? z2 / n : 0, zmax, *total_z, n);
}

/* The mean of K stills with the film's variance of that mean, in a scene owned by the caller
   (the first still's, overwritten). */
typedef struct stack { int w, h; double *m, *v; } stack;

static void stack_add(stack *st, const hz_scene *s, int k, int K) {
    int w = hz_film_width(s), h = hz_film_height(s);
    if (k == 0) {
        st->w = w;
        st->h = h;
        st->m = calloc((size_t)w * h * 3, sizeof *st->m);
        st->v = calloc((size_t)w * h * 3, sizeof *st->v);
    }
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double m[4], v[4];
            hz_film_pixel(s, x, y, m, v);
            for (int c = 0; c < 3; ++c) {
                st->m[(y * w + x) * 3 + c] += m[c] / K;
                st->v[(y * w + x) * 3 + c] += v[c] / ((double)K * K);
            }
        }
}

static void compare_stack(const char *what, const hz_scene *a, const stack *st, double *ratio, double *max_z, double *total_z) {
    int n = 0;
    double z2 = 0, zmax = 0, d2 = 0, vs = 0, ds = 0, vg = 0;
    for (int y = 0; y < st->h; ++y)
        for (int x = 0; x < st->w; ++x) {
            double ma[4], va[4];
            hz_film_pixel(a, x, y, ma, va);
            for (int c = 0; c < 3; ++c) {
                double v = va[c] + st->v[(y * st->w + x) * 3 + c];
                if (!(v > TINY_VAR * (ma[c] * ma[c] + 1e-6))) continue;
                double d = ma[c] - st->m[(y * st->w + x) * 3 + c], z = d / sqrt(v);
                z2 += z * z;
                d2 += d * d;
                vs += v;
                if (c == 1) ds += d, vg += v;
                zmax = fmax(zmax, fabs(z));
                ++n;
            }
        }
    *ratio = vs > 0 ? d2 / vs : 0;
    *max_z = zmax;
    *total_z = vg > 0 ? ds / sqrt(vg) : 0; /* one channel: R, G and B go together */
    fprintf(stderr,
            "%s: squared differences %.3f of their expected sum, mean z^2 %.3f, max |z| %.2f, green image sum z %.2f"
            " over %d pixel channels\n",
            what, *ratio, n ? z2 / n : 0, zmax, *total_z, n);
}

/* Two images agree within their standard errors: the sum of squared differences is near
   its expectation, the sum of the variances of the means (this ratio spreads by about ±0.15
   between seeds for two renders of one scene), the image sums agree, and no pixel is far
   out. */
#define AGREE(ratio, zmax, ztot) ((ratio) < 1.5 && (zmax) < 6 && fabs(ztot) < 4)

enum { K_STILLS = 32, SPP_BLUR = 512 };

/* Blurred = the mean of K stills at the middles of K equal parts of the shutter (shutters of
   zero width [t, t]); the midpoint rule's own error is well below the noise here. */
static void test_blur_vs_stills(void) {
    hz_stats st;
    hz_scene *blur = tl_render(motion_scene("blur", 6, "world", 1, 0, 1, SPP_BLUR, 1, 32, 2.5f), NULL, &st);
    CHECK(blur != NULL, "blurred render");
    if (!blur) return;
    stack sk = {0};
    for (int k = 0; k < K_STILLS; ++k) {
        float t = ((float)k + 0.5f) / K_STILLS;
        hz_scene *still = tl_render(motion_scene("still", 6, "world", 1, t, t, SPP_BLUR / K_STILLS, 100 + k, 32, 2.5f),
                                    NULL, &st);
        CHECK(still != NULL, "still %d", k);
        if (!still) break;
        stack_add(&sk, still, k, K_STILLS);
        hz_scene_free(still);
    }
    double z2, zmax, zt;
    compare_stack("volumes: blurred vs mean of stills", blur, &sk, &z2, &zmax, &zt);
    CHECK(AGREE(z2, zmax, zt), "volumes: blurred render differs from the mean of stills (squared differences %.3f of expected, max |z| %.2f)",
          z2, zmax);
    free(sk.m);
    free(sk.v);
    hz_scene_free(blur);
}

static void test_world_vs_camera(void) {
    hz_stats st;
    hz_scene *w = tl_render(motion_scene("world", 6, "world", 1, 0, 1, SPP_BLUR, 2, 32, 2.5f), NULL, &st);
    hz_scene *c = tl_render(motion_scene("camera", 6, "camera", 1, 0, 1, SPP_BLUR, 3, 32, 2.5f), NULL, &st);
    hz_scene *o = tl_render(motion_scene("nospans", 6, "world", 0, 0, 1, SPP_BLUR, 4, 32, 2.5f), NULL, &st);
    scene_accel = "grid";
    hz_scene *gr = tl_render(motion_scene("grid", 6, "world", 1, 0, 1, SPP_BLUR, 5, 32, 2.5f), NULL, &st);
    scene_accel = "none";
    hz_scene *no = tl_render(motion_scene("none", 6, "world", 1, 0, 1, SPP_BLUR, 6, 32, 2.5f), NULL, &st);
    scene_accel = "octree";
    CHECK(w && c && o && gr && no, "world, camera, span-less, grid and none renders");
    if (w && gr && no) {
        /* the baselines see moving volumes through swept bounds and ranges too */
        double z2, zmax, zt;
        compare("octree vs grid", w, gr, &z2, &zmax, &zt);
        CHECK(AGREE(z2, zmax, zt), "octree and grid differ (squared differences %.3f of expected, max |z| %.2f)", z2,
              zmax);
        compare("octree vs none", w, no, &z2, &zmax, &zt);
        CHECK(AGREE(z2, zmax, zt), "octree and none differ (squared differences %.3f of expected, max |z| %.2f)", z2,
              zmax);
    }
    hz_scene_free(gr);
    hz_scene_free(no);
    if (w && c && o) {
        double z2, zmax, zt;
        compare("world vs camera space", w, c, &z2, &zmax, &zt);
        CHECK(AGREE(z2, zmax, zt), "world and camera space differ (squared differences %.3f of expected, max |z| %.2f)", z2, zmax);
        compare("spans on vs off", w, o, &z2, &zmax, &zt);
        CHECK(AGREE(z2, zmax, zt), "spans on and off differ (squared differences %.3f of expected, max |z| %.2f)", z2, zmax);
    }
    hz_scene_free(w);
    hz_scene_free(c);
    hz_scene_free(o);
}

/* Surfaces: a sphere sliding, a mesh cube turning with uneven sample times (one Embree
   instance per piece), a quad floor tilting; under a moving camera. */
static const char *surface_scene(const char *name, float sh0, float sh1, int spp, int seed) {
    static char json[8192];
    snprintf(json, sizeof json,
             "{\"format\": \"haze-1\", \"render\": {\"width\": 48, \"height\": 32, \"spp\": %d, \"seed\": %d,"
             " \"max_depth\": 2, \"alpha\": false, \"threads\": 2},"
             " \"camera\": {\"fov\": 50, \"shutter\": [%g, %g], \"motion\": ["
             "{\"time\": 0, \"transform\": [{\"look_at\": {\"eye\": [0, 1, 7], \"target\": [0, 0, 0]}}]},"
             "{\"time\": 1, \"transform\": [{\"look_at\": {\"eye\": [0.8, 1.2, 7], \"target\": [0.3, 0, 0]}}]}]},"
             " \"lights\": [{\"type\": \"environment\", \"radiance\": [0.4, 0.45, 0.5]},"
             " {\"type\": \"distant\", \"direction\": [-1, -2, -1], \"irradiance\": [2, 2, 2]}],"
             " \"materials\": {\"red\": {\"type\": \"diffuse\", \"reflectance\": [0.8, 0.2, 0.2]},"
             " \"grey\": {\"type\": \"diffuse\", \"reflectance\": [0.5, 0.5, 0.5]}},"
             " \"shapes\": ["
             "{\"type\": \"sphere\", \"center\": [0, 0, 0], \"radius\": 0.7, \"material\": \"red\", \"motion\": ["
             "{\"time\": 0, \"transform\": [{\"translate\": [-2, 0.3, 0]}]},"
             "{\"time\": 1, \"transform\": [{\"scale\": [1, 0.6, 1]}, {\"translate\": [1.5, 0.6, 0.5]}]}]},"
             "{\"type\": \"mesh\", \"file\": \"%s/tests/scenes/meshes/cube.obj\", \"material\": \"grey\", \"motion\": ["
             "{\"time\": 0, \"transform\": [{\"scale\": 0.6}, {\"translate\": [1, -0.4, -1]}]},"
             "{\"time\": 0.3, \"transform\": [{\"scale\": 0.6}, {\"rotate\": [60, 0, 1, 0.3]}, {\"translate\": [0.8, -0.2, -1]}]},"
             "{\"time\": 1, \"transform\": [{\"scale\": 0.7}, {\"rotate\": [200, 0, 1, 0.3]}, {\"translate\": [-0.5, 0.2, -1]}]}]},"
             "{\"type\": \"quad\", \"corner\": [-4, -1, -3], \"edge_u\": [0, 0, 6], \"edge_v\": [8, 0, 0], \"material\": \"grey\","
             " \"motion\": [{\"time\": 0, \"transform\": []}, {\"time\": 1, \"transform\": [{\"rotate\": [8, 0, 0, 1]}]}]}]}",
             spp, seed, sh0, sh1, HZ_SOURCE_DIR);
    return tl_write_scene(name, json);
}

static void test_surfaces(void) {
    hz_stats st;
    hz_scene *blur = tl_render(surface_scene("sblur", 0, 1, SPP_BLUR, 1), NULL, &st);
    CHECK(blur != NULL, "blurred surfaces");
    if (!blur) return;
    stack sk = {0};
    for (int k = 0; k < K_STILLS; ++k) {
        float t = ((float)k + 0.5f) / K_STILLS;
        hz_scene *still = tl_render(surface_scene("sstill", t, t, SPP_BLUR / K_STILLS, 100 + k), NULL, &st);
        CHECK(still != NULL, "still %d", k);
        if (!still) break;
        stack_add(&sk, still, k, K_STILLS);
        hz_scene_free(still);
    }
    double z2, zmax, zt;
    compare_stack("surfaces: blurred vs mean of stills", blur, &sk, &z2, &zmax, &zt);
    CHECK(AGREE(z2, zmax, zt), "surfaces: blurred differs from the mean of stills (squared differences %.3f of expected, max |z| %.2f)", z2,
          zmax);
    free(sk.m);
    free(sk.v);
    hz_scene_free(blur);
}

/* Hits on moving shapes at given times: a sphere sliding in x with uneven sample times (one
   instance per piece), and a mirrored cube turning: points on the moved surface, normals
   outward (the mirror keeps the cube's outside), the shape's index from the instance. */
static void test_surface_hits(void) {
    char json[4096];
    snprintf(json, sizeof json,
             "{\"format\": \"haze-1\", \"camera\": {\"shutter\": [0, 2]},"
             " \"materials\": {\"m\": {\"type\": \"diffuse\"}},"
             " \"shapes\": [{\"type\": \"sphere\", \"center\": [0, 0, 0], \"radius\": 0.5, \"material\": \"m\","
             " \"motion\": [{\"time\": 0, \"transform\": [{\"translate\": [-2, 0, 0]}]},"
             " {\"time\": 0.5, \"transform\": [{\"translate\": [-1, 0, 0]}]},"
             " {\"time\": 2, \"transform\": [{\"translate\": [2, 0, 0]}]}]},"
             " {\"type\": \"mesh\", \"file\": \"%s/tests/scenes/meshes/cube.obj\", \"material\": \"m\","
             " \"motion\": [{\"time\": 0, \"transform\": [{\"scale\": [-0.5, 0.5, 0.5]}, {\"translate\": [0, 3, 0]}]},"
             " {\"time\": 2, \"transform\": [{\"scale\": [-0.5, 0.5, 0.5]}, {\"rotate\": [90, 0, 1, 0]},"
             " {\"translate\": [0, 3, 0]}]}]}]}",
             HZ_SOURCE_DIR);
    hz_scene *s = load(tl_write_scene("surfhits", json));
    CHECK(s != NULL && s->surfaces, "moving shapes load");
    if (!s) return;
    int bad = 0, badn = 0, badc = 0;
    for (int k = 0; k <= 20; ++k) {
        float t = 2.0f * (float)k / 20;
        /* the sphere's centre at t: x = -2 + 2t up to 0.5, then -1 + 2 (t - 0.5) */
        float cx = t <= 0.5f ? -2 + 2 * t : -1 + 2 * (t - 0.5f);
        ray3 r = {v3(cx + 0.1f, 0.2f, 10), v3(0, 0, -1), t};
        surf_hit h;
        int hit = surf_intersect(s->surfaces, &r, 0, INFINITY, VIS_CAMERA, &h);
        vec3 c = v3(cx, 0, 0);
        bad += !hit || h.shape != 0 || fabsf(v3_len(v3_sub(h.p, c)) - 0.5f) > 1e-4f;
        badn += hit && v3_dot(h.ng, v3_norm(v3_sub(h.p, c))) < 0.999f;
        /* the cube: turned by 90 t / 2 degrees about y, seen from +z; the normal points out */
        ray3 q = {v3(0.05f, 3.1f, 10), v3(0, 0, -1), t};
        hit = surf_intersect(s->surfaces, &q, 0, INFINITY, VIS_CAMERA, &h);
        badc += !hit || h.shape != 1 || v3_dot(h.ng, v3(0, 0, 1)) <= 0 || !h.front;
        if (hit) {
            /* the point lies on the turned cube's surface: its largest local coordinate is 0.5 */
            xform x = motion_at(&s->shapes[1].xf, t), inv;
            xf_inverse(x, &inv);
            vec3 l = xf_point(&inv, h.p);
            float m = fmaxf(fabsf(l.x), fmaxf(fabsf(l.y), fabsf(l.z)));
            badc += fabsf(m - 1) > 1e-3f; /* cube.obj spans [-1, 1] */
        }
    }
    CHECK(bad == 0, "%d of 21 sphere hits off the moved sphere", bad);
    CHECK(badn == 0, "%d sphere normals not radial", badn);
    CHECK(badc == 0, "%d cube hits wrong (shape, outward normal, or off the turned cube)", badc);
    box3 sb = surf_bounds(s->surfaces);
    CHECK(sb.lo.x <= -2.5f && sb.hi.x >= 2.5f, "swept surface bounds [%g, %g] in x", sb.lo.x, sb.hi.x);
    hz_scene_free(s);
}

/* ---------------------------------------------------------------- static scenes */

/* A static scene rendered through every temporal switch gives the same bits: spans off, a
   zero-width shutter elsewhere, motion samples that do not move (camera, shapes, volumes),
   and a camera-space octree's build with a static camera is not among them (its tree is
   another tree). */
static const char *static_scene(const char *name, int variant) {
    static char json[8192];
    const char *still = variant == 3 ? "\"motion\": [{\"time\": 0, \"transform\": [{\"translate\": [0.3, 0, 0]}]},"
                                       " {\"time\": 1, \"transform\": [{\"translate\": [0.3, 0, 0]}]}]"
                                     : "\"transform\": [{\"translate\": [0.3, 0, 0]}]";
    const char *cam = variant == 3 ? "\"motion\": [{\"time\": 0, \"transform\": [{\"look_at\": {\"eye\": [0, 0.5, 6], \"target\": [0, 0, 0]}}]},"
                                     " {\"time\": 1, \"transform\": [{\"look_at\": {\"eye\": [0, 0.5, 6], \"target\": [0, 0, 0]}}]}]"
                                   : "\"transform\": [{\"look_at\": {\"eye\": [0, 0.5, 6], \"target\": [0, 0, 0]}}]";
    snprintf(json, sizeof json,
             "{\"format\": \"haze-1\", \"render\": {\"width\": 20, \"height\": 14, \"spp\": 16, \"seed\": 9,"
             " \"max_depth\": 4, \"threads\": 2, \"octree\": {\"time_spans\": %s}},"
             " \"camera\": {%s, \"shutter\": %s},"
             " \"lights\": [{\"type\": \"environment\", \"radiance\": [0.3, 0.35, 0.4]},"
             " {\"type\": \"distant\", \"direction\": [-1, -2, -1], \"irradiance\": [2, 2, 2]}],"
             " \"materials\": {\"m\": {\"type\": \"diffuse\"}},"
             " \"shapes\": [{\"type\": \"sphere\", \"center\": [1.5, -0.5, -1], \"radius\": 0.6, \"material\": \"m\", %s}],"
             " \"volumes\": [{\"density\": {\"type\": \"noise\", \"bounds\": [[-1, -1, -1], [1, 1, 1]]},"
             " \"density_scale\": 3, %s},"
             " {\"density\": {\"type\": \"sphere\", \"radius\": 0.8, \"falloff\": 0.3, \"value\": 2},"
             " \"transform\": [{\"translate\": [-1.2, 0.4, 0]}]}]}",
             variant == 1 ? "false" : "true", cam, variant == 2 ? "[0.4, 0.4]" : "[0, 1]", still, still);
    return tl_write_scene(name, json);
}

static void test_static_bitwise(void) {
    hz_stats st;
    hz_scene *ref = tl_render(static_scene("static0", 0), NULL, &st);
    CHECK(ref != NULL, "static scene renders");
    if (!ref) return;
    const char *names[4] = {"", "time_spans off", "zero-width shutter", "motion samples that stand still"};
    for (int variant = 1; variant < 4; ++variant) {
        char nm[32];
        snprintf(nm, sizeof nm, "static%d", variant);
        hz_scene *s = tl_render(static_scene(nm, variant), NULL, &st);
        CHECK(s != NULL, "static variant %d renders", variant);
        if (!s) continue;
        int diff = 0;
        for (int y = 0; y < hz_film_height(s); ++y)
            for (int x = 0; x < hz_film_width(s); ++x) {
                double ma[4], va[4], mb[4], vb[4];
                hz_film_pixel(ref, x, y, ma, va);
                hz_film_pixel(s, x, y, mb, vb);
                diff += memcmp(ma, mb, sizeof ma) != 0 || memcmp(va, vb, sizeof va) != 0;
            }
        CHECK(diff == 0, "static scene with %s: %d pixels differ", names[variant], diff);
        if (variant == 1) {
            const oct_tree *a = &ref->aggregates[0].oct, *b = &s->aggregates[0].oct;
            CHECK(a->full_spans && b->full_spans && a->nnodes == b->nnodes, "static trees: full spans, same size");
        }
        hz_scene_free(s);
    }
    hz_scene_free(ref);
}

/* ---------------------------------------------------------------- loading */

static void test_loading(void) {
    const char *head = "{\"format\": \"haze-1\", \"camera\": {\"shutter\": [0.5, 0.5]}, \"render\": {\"octree\": ";
    char json[512];
    snprintf(json, sizeof json, "%s{\"time_spans\": false, \"space\": \"camera\"}}}", head);
    hz_scene *s = load(tl_write_scene("load1", json));
    CHECK(s != NULL, "a zero-width shutter, camera space and time_spans load");
    if (s) {
        CHECK(s->cam.shutter[0] == 0.5f && s->cam.shutter[1] == 0.5f, "shutter [0.5, 0.5]");
        CHECK(s->render.octree.space == SPACE_CAMERA && !s->render.octree.time_spans,
              "space camera, spans off");
        hz_scene_free(s);
    }
    snprintf(json, sizeof json, "%s{\"time_spans\": 1}}}", head);
    hz_scene *bad = NULL;
    hz_error err;
    hz_status st = hz_scene_load(tl_write_scene("load2", json), NULL, &bad, &err);
    CHECK(st == HZ_ERR_INVALID && strstr(err.message, "render.octree.time_spans"), "time_spans must be a bool: %s",
          err.message);
    hz_scene_free(bad);
    /* a moving volume that mirrors at one sample and not the other is refused */
    snprintf(json, sizeof json,
             "{\"format\": \"haze-1\", \"camera\": {}, \"volumes\": [{\"density\": {\"type\": \"sphere\", \"radius\": 1}, \"motion\": ["
             "{\"time\": 0, \"transform\": [{\"scale\": [1, 1, 1]}]}, {\"time\": 1, \"transform\": [{\"scale\": [-1, 1, 1]}]}]}]}");
    st = hz_scene_load(tl_write_scene("load3", json), NULL, &bad, &err);
    CHECK(st == HZ_ERR_INVALID && strstr(err.message, "handedness"), "mirror flip refused: %s", err.message);
    hz_scene_free(bad);
}

int main(void) {
    test_decompose();
    test_interpolation();
    test_sweeps();
    test_loading();
    test_bounds_in_time("world", 1);
    test_bounds_in_time("camera", 1);
    test_bounds_in_time("world", 0);
    test_static_bitwise();
    test_blur_vs_stills();
    test_world_vs_camera();
    test_surfaces();
    test_surface_hits();
    return tl_finish("test_motion");
}
