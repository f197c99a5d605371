/* test_octree: the aggregate octree's bounds are conservative, its walk tiles rays in order,
   its build is deterministic across thread counts and follows the split rule. */
#include "accel_scene.h"

/* ---------------------------------------------------------------- bounds */

static void test_bounds(const hz_scene *s) {
    const oct_tree *t = &s->aggregates[0].oct;
    rng g;
    rng_seed(&g, 11, 0, 0, 0);
    for (int c = 0; c < RAY_CLASSES; ++c) {
        int bad_max = 0, bad_min = 0, bad_list = 0, outside = 0;
        for (int n = 0; n < 100000; ++n) {
            vec3 p = random_point(s, t->bounds, &g);
            box3 box;
            uint32_t leaf = oct_locate(t, p, NULL, &box);
            if (leaf == UINT32_MAX || !box_inside(box, p)) {
                ++outside;
                continue;
            }
            float truth = true_extinction(s, p, c);
            oct_range r = t->range[c][leaf];
            if (!(r.max >= truth)) {
                if (!bad_max)
                    fprintf(stderr, "class %d leaf %u: max %g < true %g at (%g %g %g)\n", c, leaf, r.max,
                            truth, p.x, p.y, p.z);
                ++bad_max;
            }
            if (!(truth >= r.min)) {
                if (!bad_min)
                    fprintf(stderr, "class %d leaf %u: min %g > true %g at (%g %g %g)\n", c, leaf, r.min,
                            truth, p.x, p.y, p.z);
                ++bad_min;
            }
            /* every volume non-zero at p must be on the leaf's list, or a tracker misses it */
            uint32_t nl;
            const uint32_t *l = oct_leaf_list(t, leaf, &nl);
            for (int v = 0; v < s->nvolumes; ++v) {
                uint64_t cnt = 0;
                if (vol_extinction(&s->volumes[v], p, 0.0f, &cnt) > 0 && (s->volumes[v].visibility & (1u << c)) &&
                    !in_list(l, nl, (uint32_t)v))
                    ++bad_list;
            }
        }
        CHECK(outside == 0, "class %d: %d points not located in a leaf holding them", c, outside);
        CHECK(bad_max == 0, "class %d: %d of 1e5 points above the leaf majorant", c, bad_max);
        CHECK(bad_min == 0, "class %d: %d of 1e5 points below the leaf minorant", c, bad_min);
        CHECK(bad_list == 0, "class %d: %d non-zero volumes missing from leaf lists", c, bad_list);
    }
}

/* ---------------------------------------------------------------- structure */

typedef struct node_ref { uint32_t node; box3 box; int depth; } node_ref;

/* Every node with its box, by an explicit breadth-first traversal (the test's own). */
static node_ref *all_nodes(const oct_tree *t, uint32_t *count) {
    node_ref *v = malloc(t->nnodes * sizeof *v);
    uint32_t head = 0, tail = 0;
    v[tail++] = (node_ref){0, t->bounds, 0};
    while (head < tail) {
        node_ref r = v[head++];
        if (t->link[r.node] & OCT_LEAF) continue;
        vec3 m = v3(0.5f * (r.box.lo.x + r.box.hi.x), 0.5f * (r.box.lo.y + r.box.hi.y),
                    0.5f * (r.box.lo.z + r.box.hi.z));
        for (int o = 0; o < 8; ++o) {
            box3 b;
            b.lo = v3((o & 1) ? m.x : r.box.lo.x, (o & 2) ? m.y : r.box.lo.y, (o & 4) ? m.z : r.box.lo.z);
            b.hi = v3((o & 1) ? r.box.hi.x : m.x, (o & 2) ? r.box.hi.y : m.y, (o & 4) ? r.box.hi.z : m.z);
            if (tail < t->nnodes) v[tail++] = (node_ref){t->link[r.node] + (uint32_t)o, b, r.depth + 1};
        }
    }
    *count = tail;
    return v;
}

static void test_structure(const hz_scene *s, int max_depth) {
    const oct_tree *t = &s->aggregates[0].oct;
    uint32_t count;
    node_ref *v = all_nodes(t, &count);
    uint32_t inner = 0, leaves = 0, bad_rule = 0, bad_inner = 0, bad_list = 0, bad_depth = 0, bad_align = 0;
    const double T = s->aggregate_octree[0].threshold;
    for (uint32_t i = 0; i < count; ++i) {
        uint32_t n = v[i].node;
        if (oct_node_depth(t, n) != v[i].depth) ++bad_depth;
        double w = 0;
        int any = 0;
        for (int c = 0; c < RAY_CLASSES; ++c) {
            double d = (double)t->range[c][n].max - (double)t->range[c][n].min;
            if (d > w) w = d;
            any |= t->range[c][n].max > 0;
        }
        double span = (t->span[n][1] - t->span[n][0]) / 255.0;
        double measure = w * (double)box_diag(v[i].box) * span;
        if (t->link[n] & OCT_LEAF) {
            ++leaves;
            if (v[i].depth < max_depth && measure > T) ++bad_rule;
            /* the list: exactly the overlapping volumes that may be non-zero here */
            uint32_t nl;
            const uint32_t *l = oct_leaf_list(t, n, &nl);
            for (int k = 0; k < s->nvolumes; ++k) {
                const volume *vol = &s->volumes[k];
                float lo, hi;
                vol_range_world(vol, v[i].box, &lo, &hi);
                int want = any && box_overlaps(vol->world_bounds, v[i].box) && hi > 0;
                if (want != in_list(l, nl, (uint32_t)k)) ++bad_list;
            }
            for (uint32_t k = 1; k < nl; ++k)
                if (l[k] <= l[k - 1]) ++bad_list;
        } else {
            ++inner;
            if (t->link[n] % 8 != 0) ++bad_align;
            if (!(measure > T) || v[i].depth >= max_depth) ++bad_inner;
        }
    }
    CHECK(count == 1 + 8 * inner, "nodes %u, inner %u", count, inner);
    CHECK(bad_align == 0 && (uintptr_t)t->range[0] % 64 == 0, "%u sibling groups not on a cache line", bad_align);
    CHECK(leaves == t->nleaves, "leaves %u vs %u", leaves, t->nleaves);
    CHECK(bad_rule == 0, "%u leaves above max depth break the split rule", bad_rule);
    CHECK(bad_inner == 0, "%u inner nodes satisfy the split rule", bad_inner);
    CHECK(bad_list == 0, "%u leaf list entries wrong", bad_list);
    CHECK(bad_depth == 0, "%u nodes with a wrong depth", bad_depth);
    CHECK(t->depth <= max_depth, "depth %d > %d", t->depth, max_depth);
    CHECK(t->depth >= 3, "the test scene should make a tree of some depth, got %d", t->depth);

    oct_stats st;
    oct_info(t, &st);
    uint32_t hist = 0;
    for (int d = 0; d <= OCT_MAX_DEPTH; ++d) hist += st.leaves_per_depth[d];
    CHECK(st.nodes == count && st.leaves == t->nleaves && hist == st.leaves, "stats: %u %u %u", st.nodes,
          st.leaves, hist);
    CHECK(st.bytes_per_node <= 32, "bytes per node %g", st.bytes_per_node);
    CHECK(st.distinct_lists <= st.leaves + 1, "distinct lists %u", st.distinct_lists);
    printf("octree: %u nodes, %u leaves (%u empty), depth %d, %zu bytes (%g B/node, lists %zu B, %u distinct), "
           "%.2f volumes/leaf\n",
           st.nodes, st.leaves, st.empty_leaves, st.max_depth, st.bytes, st.bytes_per_node, st.list_bytes,
           st.distinct_lists, st.mean_volumes_per_leaf);
    free(v);
}

static void test_deterministic(const hz_scene *a, const hz_scene *b) {
    const oct_tree *x = &a->aggregates[0].oct, *y = &b->aggregates[0].oct;
    CHECK(x->nnodes == y->nnodes && x->nleaves == y->nleaves, "nodes %u/%u leaves %u/%u", x->nnodes, y->nnodes,
          x->nleaves, y->nleaves);
    if (x->nnodes != y->nnodes) return;
    int same = 1;
    for (int c = 0; c < RAY_CLASSES; ++c) same &= !memcmp(x->range[c], y->range[c], x->nnodes * sizeof(oct_range));
    same &= !memcmp(x->link, y->link, x->nnodes * sizeof *x->link);
    same &= !memcmp(x->span, y->span, x->nnodes * sizeof *x->span);
    same &= x->nlist_words == y->nlist_words && !memcmp(x->lists, y->lists, x->nlist_words * sizeof *x->lists);
    CHECK(same, "trees built with different thread counts differ");
}

/* A single constant box: its segments along a ray through it all carry its extinction, and
   away from its boundary the minorant equals the majorant (nodes it covers need no split).
   (vol_range_world pads the boxes it transforms, so nodes on the boundary itself never count
   as covered and split down to where 6·diag <= T.) */
static void test_single_box(void) {
    hz_scene s;
    memset(&s, 0, sizeof s);
    s.path = "single";
    s.cam.shutter[1] = 1;
    s.nvolumes = 1;
    s.volumes = calloc(1, sizeof *s.volumes);
    volume *v = &s.volumes[0];
    v->density.type = DENS_CONSTANT;
    v->density.bounds.lo = v3s(-1);
    v->density.bounds.hi = v3s(1);
    v->density.value = 3;
    place(v, xf_identity(), VIS_ALL & ~VIS_SHADOW, 2);
    hz_error err;
    vol_prepare(v, &err);
    s.naggregates = 1;
    s.aggregate_names = calloc(1, sizeof *s.aggregate_names);
    s.aggregate_octree = calloc(1, sizeof *s.aggregate_octree);
    s.aggregate_octree[0].threshold = 1.442f;
    s.aggregate_octree[0].max_depth = 12;
    s.render.accel = ACCEL_OCTREE;
    CHECK(accel_build_all(&s, 0, &err) == HZ_OK, "%s", err.message);
    const oct_tree *t = &s.aggregates[0].oct;
    ray3 r = {v3(-5, 0.25f, 0.5f), v3(1, 0, 0), 0};
    seg sg[256];
    int n = collect(&s.aggregates[0], &r, 0, INFINITY, RAY_CAMERA, 0, sg);
    int ok = n > 0 && fabsf(sg[0].t0 - 4) < 1e-5f && fabsf(sg[n - 1].t1 - 6) < 1e-5f, tight = 0;
    for (int i = 0; i < n; ++i) {
        ok &= sg[i].maj == 6 && sg[i].nvols == 1 && sg[i].vols[0] == 0;
        ok &= i == 0 || sg[i].t0 == sg[i - 1].t1;
        tight += sg[i].min == 6;
    }
    CHECK(ok, "%d segments of a constant box", n);
    /* the box covers the root exactly (axis-aligned bounds are exact), so the root is one
       leaf with min = max: no split, and residual ratio tracking spends no evaluation */
    CHECK(n == 1 && tight == 1, "a constant box is one tight leaf: %d tight of %d segments", tight, n);
    for (int i = 0; i < RAY_CLASSES; ++i)
        CHECK(t->range[i][0].max == (i == RAY_SHADOW ? 0 : 6), "root max %g", t->range[i][0].max);
    n = collect(&s.aggregates[0], &r, 0, INFINITY, RAY_SHADOW, 0, sg);
    CHECK(n == 0, "shadow rays do not see it: %d segments", n);
    n = collect(&s.aggregates[0], &r, 0, INFINITY, RAY_SHADOW, 1, sg);
    CHECK(n >= 1 && sg[0].maj == 0 && fabsf(sg[0].t0 - 4) < 1e-5f && fabsf(sg[n - 1].t1 - 6) < 1e-5f,
          "include_empty yields the skipped pieces: %d", n);
    ray3 miss = {v3(-5, 3, 0), v3(1, 0, 0), 0};
    CHECK(collect(&s.aggregates[0], &miss, 0, INFINITY, RAY_CAMERA, 1, sg) == 0, "a miss yields nothing");
    /* time spans: a tree occupied only over bytes [100, 150] of the shutter [0, 1] */
    oct_tree *tt = &s.aggregates[0].oct;
    for (uint32_t i = 0; i < tt->nnodes; ++i) {
        tt->span[i][0] = 100;
        tt->span[i][1] = 150;
    }
    tt->full_spans = 0;
    const float times[6] = {0.2f, 0.5f, 100.0f / 255, 99.5f / 255, 98.9f / 255, 150.9f / 255};
    const int seen[6] = {0, 1, 1, 1, 0, 1};
    for (int k = 0; k < 6; ++k) {
        r.time = times[k];
        int nlive = collect(&s.aggregates[0], &r, 0, INFINITY, RAY_CAMERA, 0, sg);
        int nall = collect(&s.aggregates[0], &r, 0, INFINITY, RAY_CAMERA, 1, sg);
        CHECK((nlive > 0) == seen[k] && nall > 0, "time %g: %d live segments, %d in all", times[k], nlive, nall);
    }
    /* max_depth 0: the root alone */
    accel_free(&s.aggregates[0]);
    free(s.aggregates);
    s.aggregate_octree[0].max_depth = 0;
    CHECK(accel_build_all(&s, 0, &err) == HZ_OK, "%s", err.message);
    CHECK(s.aggregates[0].oct.nnodes == 1, "max_depth 0 gives %u nodes", s.aggregates[0].oct.nnodes);
    free_scene(&s);
}

int main(void) {
    test_single_box();
    const int depth = 7;
    hz_scene s1, s2;
    build_scene(&s1, ACCEL_OCTREE, 0, depth, 1);
    build_scene(&s2, ACCEL_OCTREE, 0, depth, 2);
    test_deterministic(&s1, &s2);
    free_scene(&s2);
    build_scene(&s2, ACCEL_OCTREE, 0, depth, 0);
    test_deterministic(&s1, &s2);
    free_scene(&s2);
    test_structure(&s1, depth);
    test_bounds(&s1);
    test_walk(&s1, 0, "octree");
    free_scene(&s1);
    return tl_finish("test_octree");
}
