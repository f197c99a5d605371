/* fuzz_nvdb: libFuzzer harness for the NanoVDB reader (src/fields/nanovdb.c). Each input is written
   as a .nvdb file and opened as a scalar grid ("density", "temperature") and as a vector grid
   ("velocity", "density"); an opened grid is sampled at points and queried over boxes drawn
   from a hash of the input, and checked: samples finite and >= 0, 0 outside the bounds, and
   inside every range() answer for a box holding the point (range is documented conservative
   for any file that loads). A failed open must give a one-line error; memory in use must
   come back to where it was. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "fuzz_util.h"
#include "nanovdb.h"

static int finite_box(box3 b) {
    return isfinite(b.lo.x) && isfinite(b.lo.y) && isfinite(b.lo.z) && isfinite(b.hi.x) && isfinite(b.hi.y) &&
           isfinite(b.hi.z) && !box_is_empty(b);
}

static float lerpf(float a, float b, double u) {
    float v = (float)(a + (b - a) * u);
    return v < a ? a : (v > b ? b : v);
}

static vec3 point_in(box3 b, uint64_t *rng) {
    double u = fz_unit(rng), v = fz_unit(rng), w = fz_unit(rng);
    return v3(lerpf(b.lo.x, b.hi.x, u), lerpf(b.lo.y, b.hi.y, v), lerpf(b.lo.z, b.hi.z, w));
}

static box3 box_in(box3 b, uint64_t *rng) {
    vec3 p = point_in(b, rng), q = point_in(b, rng);
    box3 r = {v3_min(p, q), v3_max(p, q)};
    return r;
}

static void check_sample(const nvdb_grid *g, vec3 p, float lo, float hi, const char *what) {
    float v = nvdb_grid_sample(g, p);
    FZ_ASSERT(isfinite(v) && v >= 0, "%s: sample %g at (%g %g %g)", what, v, p.x, p.y, p.z);
    FZ_ASSERT(v >= lo && v <= hi, "%s: sample %.9g at (%.9g %.9g %.9g) outside range [%.9g, %.9g]", what, v, p.x, p.y,
              p.z, lo, hi);
    vec3 w = nvdb_grid_sample_vec3(g, p);
    FZ_ASSERT(isfinite(w.x) && isfinite(w.y) && isfinite(w.z), "%s: vector sample not finite", what);
}

static void exercise(const nvdb_grid *g, uint64_t seed) {
    FZ_ASSERT(nvdb_grid_name(g) != NULL && nvdb_grid_type_name(g) != NULL, "names");
    FZ_ASSERT(nvdb_grid_nonfinite(g) >= 0, "negative non-finite count");
    FZ_ASSERT(nvdb_grid_widened_nodes(g) >= 0, "negative widened count");
    (void)nvdb_grid_type(g);
    (void)nvdb_grid_active_voxels(g);
    (void)nvdb_grid_index_to_world(g);
    float smin, smax;
    nvdb_grid_stored_minmax(g, &smin, &smax);
    int lo[3], hi[3];
    nvdb_grid_index_bbox(g, lo, hi);
    /* voxels at and around the corners of the active box */
    for (int n = 0; n < 8; ++n) {
        int i = (n & 1) ? hi[0] : lo[0], j = (n & 2) ? hi[1] : lo[1], k = (n & 4) ? hi[2] : lo[2];
        float v = nvdb_grid_voxel(g, i, j, k);
        FZ_ASSERT(isfinite(v) && v >= 0, "voxel (%d %d %d) = %g", i, j, k, v);
    }
    box3 b = nvdb_grid_bounds(g);
    float glo, ghi;
    nvdb_grid_range(g, b, &glo, &ghi);
    FZ_ASSERT(isfinite(glo) && isfinite(ghi) && glo >= 0 && glo <= ghi, "whole range [%g, %g]", glo, ghi);
    uint64_t rng = seed;
    if (!finite_box(b)) return;
    for (int n = 0; n < 24; ++n) check_sample(g, point_in(b, &rng), 0, ghi, "whole grid");
    /* beyond the bounds every sample is 0 */
    vec3 size = box_size(b);
    vec3 far = v3_add(b.hi, v3_add(v3_scale(size, 0.5f), v3s(1)));
    if (isfinite(far.x) && isfinite(far.y) && isfinite(far.z)) check_sample(g, far, 0, 0, "beyond the bounds");
    for (int n = 0; n < 8; ++n) {
        box3 q = box_in(b, &rng);
        float qlo, qhi;
        nvdb_grid_range(g, q, &qlo, &qhi);
        FZ_ASSERT(isfinite(qlo) && isfinite(qhi) && qlo >= 0 && qlo <= qhi, "range [%g, %g] of a box", qlo, qhi);
        for (int m = 0; m < 6; ++m) check_sample(g, point_in(q, &rng), qlo, qhi, "sub-box");
        /* a box around one voxel centre: what the octree's deepest nodes ask */
        vec3 c = point_in(q, &rng);
        xform w = nvdb_grid_index_to_world(g);
        vec3 e = v3(fabsf(w.m[0]) + fabsf(w.m[1]) + fabsf(w.m[2]), fabsf(w.m[4]) + fabsf(w.m[5]) + fabsf(w.m[6]),
                    fabsf(w.m[8]) + fabsf(w.m[9]) + fabsf(w.m[10]));
        box3 t = {v3_sub(c, v3_scale(e, 0.25f)), v3_add(c, v3_scale(e, 0.25f))};
        if (!finite_box(t)) continue;
        nvdb_grid_range(g, t, &qlo, &qhi);
        FZ_ASSERT(isfinite(qlo) && isfinite(qhi) && qlo >= 0 && qlo <= qhi, "small range [%g, %g]", qlo, qhi);
        for (int m = 0; m < 4; ++m) check_sample(g, point_in(t, &rng), qlo, qhi, "voxel box");
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    fz_keep(data, size);
    static const struct {
        int kind;
        const char *name;
    } tries[] = {{NVDB_SCALAR, "density"}, {NVDB_SCALAR, "temperature"}, {NVDB_VEC3, "velocity"}, {NVDB_VEC3, "density"}};
    char path[4096];
    fz_write("grid.nvdb", data, size, path, sizeof path);
    size_t before = hz_memory_in_use();
    uint64_t seed = fz_hash(data, size);
    for (size_t t = 0; t < sizeof tries / sizeof tries[0]; ++t) {
        nvdb_grid *g = (nvdb_grid *)1;
        hz_error err;
        memset(&err, 0, sizeof err);
        hz_status st = nvdb_grid_open(path, tries[t].name, tries[t].kind, &g, &err);
        if (st != HZ_OK) {
            fz_check_error("nvdb_grid_open", st, &err);
            FZ_ASSERT(g == NULL, "a failed open left *out set");
            FZ_ASSERT(strstr(err.message, path) == err.message, "the message does not start with the path: %s",
                      err.message);
            continue;
        }
        if (fz_verbose())
            fprintf(stderr, "nvdb_grid_open(\"%s\"): %s grid \"%s\", %llu active voxels\n", tries[t].name,
                    nvdb_grid_type_name(g), nvdb_grid_name(g), (unsigned long long)nvdb_grid_active_voxels(g));
        exercise(g, seed + t);
        nvdb_grid_close(g);
    }
    unlink(path);
    FZ_ASSERT(hz_memory_in_use() == before, "memory in use %zu after, %zu before", hz_memory_in_use(), before);
    return 0;
}
