/* test_octree: the aggregate octree's bounds are conservative however the build ends a branch
   (the cost model, the threshold rule, the voxel bound, the node budget) and in every
   segment a walk gives (a leaf, a coalesced run of leaves, a stopped descent); the walk tiles
   rays in order; the build is deterministic across thread counts; and the decisions known
   independently of the model hold: a constant box is one leaf, no node splits below the
   finest voxel of the grids it holds, the budget is kept to the byte and a bound budget
   warns. */
#include "accel_scene.h"
#include "octcost.h"

/* ---------------------------------------------------------------- bounds */

/* 1e5 points per class, half of them inside some volume's bounds: the leaf holding each
   bounds the summed extinction there and lists every volume that is non-zero there; and the
   segment a walk through the point puts it in (coalesced, or a stopped descent) does too. */
static void test_bounds(const hz_scene *s, const char *what) {
    const aggregate *a = &s->aggregates[0];
    const oct_tree *t = &a->oct;
    rng g;
    rng_seed(&g, 11, 0, 0, 0);
    for (int c = 0; c < RAY_CLASSES; ++c) {
        int bad_max = 0, bad_min = 0, bad_list = 0, outside = 0, bad_seg = 0, missed = 0, dense = 0;
        for (int n = 0; n < 100000; ++n) {
            vec3 p = random_point(s, t->bounds, &g);
            box3 box;
            uint32_t leaf = oct_locate(t, p, NULL, &box);
            if (leaf == UINT32_MAX || !box_inside(box, p)) {
                ++outside;
                continue;
            }
            float truth = true_extinction(s, p, c);
            dense += truth > 0;
            oct_range r = oct_node_range(t, c, leaf);
            if (!(r.max >= truth)) {
                if (!bad_max)
                    fprintf(stderr, "%s class %d leaf %u: max %g < true %g at (%g %g %g)\n", what, c, leaf, r.max,
                            truth, p.x, p.y, p.z);
                ++bad_max;
            }
            if (!(truth >= r.min)) {
                if (!bad_min)
                    fprintf(stderr, "%s class %d leaf %u: min %g > true %g at (%g %g %g)\n", what, c, leaf, r.min,
                            truth, p.x, p.y, p.z);
                ++bad_min;
            }
            uint32_t nl;
            const uint32_t *l = oct_leaf_list(t, leaf, &nl);
            bad_list += !listed_all(s, p, c, l, nl);
            /* the segment of a walk through the point */
            vec3 d = random_dir(&g);
            float len = 0.1f + 3 * rng_f(&g);
            ray3 ray = {v3_madd(p, d, -len), d, 0.0f};
            vec3 q = ray_at(&ray, len);
            float tq = true_extinction(s, q, c);
            walker w;
            w.include_empty = 0;
            walk_begin(&w, a, &ray, 0.0f, 2 * len, c);
            seg sg;
            int found = 0;
            while (walk_next(&w, &sg))
                if (sg.t0 <= len && sg.t1 >= len) {
                    found = 1;
                    break;
                }
            if (!found) {
                missed += tq > 0;
                continue;
            }
            if (!(sg.maj >= tq && sg.min <= tq) || !listed_all(s, q, c, sg.vols, sg.nvols)) {
                if (!bad_seg)
                    fprintf(stderr, "%s class %d: segment [%g %g] bounds [%g %g] (%u volumes), true %g\n", what, c,
                            sg.t0, sg.t1, sg.min, sg.maj, sg.nvols, tq);
                ++bad_seg;
            }
        }
        CHECK(outside == 0, "%s class %d: %d points not located in a leaf holding them", what, c, outside);
        CHECK(bad_max == 0, "%s class %d: %d of 1e5 points above the leaf majorant", what, c, bad_max);
        CHECK(bad_min == 0, "%s class %d: %d of 1e5 points below the leaf minorant", what, c, bad_min);
        CHECK(bad_list == 0, "%s class %d: %d non-zero volumes missing from leaf lists", what, c, bad_list);
        CHECK(bad_seg == 0, "%s class %d: %d of 1e5 points outside their walk segment's bounds or list", what, c,
              bad_seg);
        CHECK(missed == 0, "%s class %d: %d points with density in no walk segment", what, c, missed);
        CHECK(dense > 20000, "%s class %d: only %d of 1e5 points have density (the test must probe the volumes)",
              what, c, dense);
    }
}

/* ---------------------------------------------------------------- structure */

typedef struct node_ref { uint32_t node; box3 box; int depth; uint32_t c[3]; } node_ref;

/* Every node with its box, by an explicit breadth-first traversal (the test's own): a child
   of the node at integer coordinates c is at 2c + its octant's bits, one level down. */
static node_ref *all_nodes(const oct_tree *t, uint32_t *count) {
    node_ref *v = malloc(t->nnodes * sizeof *v);
    uint32_t head = 0, tail = 0;
    v[tail++] = (node_ref){0, t->bounds, 0, {0, 0, 0}};
    while (head < tail) {
        node_ref r = v[head++];
        uint32_t link = oct_node_link(t, r.node);
        if (link & OCT_LEAF) continue;
        for (int o = 0; o < 8 && tail < t->nnodes; ++o) {
            node_ref ch;
            ch.node = oct_first_child(link) + (uint32_t)o;
            ch.depth = r.depth + 1;
            for (int k = 0; k < 3; ++k) ch.c[k] = 2 * r.c[k] + (uint32_t)((o >> k) & 1);
            ch.box = oct_cell_box(t, ch.c, ch.depth);
            /* children tile their parent */
            if (!box_contains(r.box, ch.box)) fprintf(stderr, "node %u outside its parent\n", ch.node);
            v[tail++] = ch;
        }
    }
    *count = tail;
    return v;
}

/* The finest voxel of a list's volumes when all of them are grids, else 0 (no bound). */
static double list_voxel(const hz_scene *s, const uint32_t *l, uint32_t n) {
    double h = INFINITY;
    for (uint32_t k = 0; k < n; ++k) h = fmin(h, octcost_voxel(&s->volumes[l[k]]));
    return n && isfinite(h) ? h : 0;
}

/* The tree's shape: lists, links, levels, alignment, the voxel bound on every split; with
   the threshold rule (T > 0) also the rule, where neither depth, voxel nor budget ended a
   branch. Returns the number of nodes. */
static uint32_t test_structure(const hz_scene *s, int max_depth, const char *what) {
    const oct_tree *t = &s->aggregates[0].oct;
    const double T = t->model.automatic ? 0 : t->model.threshold;
    uint32_t count;
    node_ref *v = all_nodes(t, &count);
    uint32_t inner = 0, leaves = 0, bad_rule = 0, bad_inner = 0, bad_list = 0, bad_depth = 0, bad_align = 0,
             bad_voxel = 0;
    for (uint32_t i = 0; i < count; ++i) {
        uint32_t n = v[i].node, link = oct_node_link(t, n);
        if (oct_node_depth(t, n) != v[i].depth) ++bad_depth;
        int any = 0;
        for (int c = 0; c < RAY_CLASSES; ++c) any |= oct_node_range(t, c, n).max > 0;
        double measure = oct_split_measure(t, n, v[i].box);
        /* the stored bounds are bfloat16, rounded outward: a leaf's stored width may pass its
           exact one by 2^-7 of its max */
        double slack = 0;
        for (int c = 0; c < RAY_CLASSES; ++c) slack = fmax(slack, oct_node_range(t, c, n).max);
        slack *= 2 * 0.0079 * box_diag(v[i].box);
        /* this node's own list: a leaf's, or the one an inner node's stopped descents give */
        uint32_t nl;
        const uint32_t *l;
        if (link & OCT_LEAF) {
            l = oct_leaf_list(t, n, &nl);
        } else {
            const uint32_t *gl = t->lists + t->glist[link & OCT_GROUP_MASK];
            nl = gl[0] & OCT_LIST_COUNT;
            l = gl + 1;
        }
        /* the list: exactly the overlapping volumes that may be non-zero here */
        for (int k = 0; k < s->nvolumes; ++k) {
            const volume *vol = &s->volumes[k];
            float lo, hi;
            vol_range_world(vol, v[i].box, &lo, &hi);
            int want = any && box_overlaps(vol->world_bounds, v[i].box) && hi > 0;
            if (want != in_list(l, nl, (uint32_t)k)) ++bad_list;
        }
        for (uint32_t k = 1; k < nl; ++k)
            if (l[k] <= l[k - 1]) ++bad_list;
        double voxel = list_voxel(s, l, nl);
        vec3 ext = box_size(v[i].box);
        int voxel_bound = 0.5 * v3_maxc(ext) < voxel;
        if (link & OCT_LEAF) {
            ++leaves;
            if (T > 0 && !t->model.budget_bound && v[i].depth < max_depth && measure > T + slack && !voxel_bound)
                ++bad_rule;
        } else {
            ++inner;
            if (oct_first_child(link) % 8 != 0) ++bad_align;
            if (voxel_bound) ++bad_voxel;
            if ((T > 0 && !(measure > T)) || v[i].depth >= max_depth) ++bad_inner;
        }
    }
    CHECK(count == 1 + 8 * inner, "%s: nodes %u, inner %u", what, count, inner);
    int aligned = 1;
    for (int c = 0; c < RAY_CLASSES; ++c) aligned &= t->ngroups == 0 || (uintptr_t)t->grp[c] % 64 == 0;
    CHECK(bad_align == 0 && aligned, "%s: %u sibling groups not on a cache line", what, bad_align);
    CHECK(leaves == t->nleaves, "%s: leaves %u vs %u", what, leaves, t->nleaves);
    CHECK(bad_rule == 0, "%s: %u leaves above max depth break the split rule", what, bad_rule);
    CHECK(bad_inner == 0, "%s: %u inner nodes satisfy the split rule or pass the depth", what, bad_inner);
    CHECK(bad_voxel == 0, "%s: %u inner nodes split below the finest voxel of their grids", what, bad_voxel);
    CHECK(bad_list == 0, "%s: %u list entries wrong", what, bad_list);
    CHECK(bad_depth == 0, "%s: %u nodes with a wrong depth", what, bad_depth);
    CHECK(t->depth <= max_depth, "%s: depth %d > %d", what, t->depth, max_depth);

    oct_stats st;
    oct_info(t, &st);
    uint32_t hist = 0;
    for (int d = 0; d <= OCT_MAX_DEPTH; ++d) hist += st.leaves_per_depth[d];
    CHECK(st.nodes == count && st.leaves == t->nleaves && hist == st.leaves, "%s: stats: %u %u %u", what, st.nodes,
          st.leaves, hist);
    CHECK(st.bytes_per_node <= 32, "%s: bytes per node %g", what, st.bytes_per_node);
    CHECK(st.distinct_lists <= count + 1, "%s: distinct lists %u", what, st.distinct_lists);
    printf("%s: %u nodes, %u leaves (%u empty), depth %d, %zu bytes (%g B/node, lists %zu B, %u distinct), "
           "%.2f volumes/leaf; model: %s, explored %llu, pruned %llu, voxel-bound leaves %llu, budget %s, cost %.3f\n",
           what, st.nodes, st.leaves, st.empty_leaves, st.max_depth, st.bytes, st.bytes_per_node, st.list_bytes,
           st.distinct_lists, st.mean_volumes_per_leaf, t->model.automatic ? "auto" : "threshold",
           (unsigned long long)t->model.explored_nodes, (unsigned long long)t->model.pruned_nodes,
           (unsigned long long)t->model.voxel_leaves, t->model.budget_bound ? "bound" : "free",
           t->model.expected_cost);
    free(v);
    return count;
}

static void test_deterministic(const hz_scene *a, const hz_scene *b, const char *what) {
    const oct_tree *x = &a->aggregates[0].oct, *y = &b->aggregates[0].oct;
    CHECK(x->nnodes == y->nnodes && x->nleaves == y->nleaves, "%s: nodes %u/%u leaves %u/%u", what, x->nnodes,
          y->nnodes, x->nleaves, y->nleaves);
    if (x->nnodes != y->nnodes) return;
    int same = !memcmp(x->root, y->root, sizeof x->root);
    same &= x->nlines == y->nlines;
    for (int c = 0; c < RAY_CLASSES; ++c) same &= !memcmp(x->grp[c], y->grp[c], x->ngroups * sizeof(oct_group));
    same &= !memcmp(x->span, y->span, x->nnodes * sizeof *x->span);
    same &= !memcmp(x->glist, y->glist, x->ngroups * sizeof *x->glist);
    same &= x->nlist_words == y->nlist_words && !memcmp(x->lists, y->lists, x->nlist_words * sizeof *x->lists);
    CHECK(same, "%s: trees built with different thread counts differ", what);
}

/* ---------------------------------------------------------------- walk variants */

/* The segments of coalesced runs and stopped descents, made frequent by thresholds far
   above the compiled-in ones (merge a few evaluations' worth of null collisions, stop any
   descent of a node whose width over the chord is below 4): still conservative at 1e5
   points per class, still in order and covering every live leaf. */
static void test_walk_variants(hz_scene *s, const char *what) {
    oct_tree *t = &s->aggregates[0].oct;
    float merge[8], stop[8];
    memcpy(merge, t->tau_merge, sizeof merge);
    memcpy(stop, t->tau_stop, sizeof stop);
    for (int variant = 0; variant < 2; ++variant) {
        for (int k = 0; k < 8; ++k) {
            t->tau_merge[k] = variant == 0 ? 3.0f : 0.0f;
            t->tau_stop[k] = 4.0f;
        }
        char name[96];
        snprintf(name, sizeof name, "%s, %s", what, variant == 0 ? "coalesced and stopped" : "stopped");
        /* they do happen: fewer segments than leaves on rays through the root */
        rng g;
        rng_seed(&g, 3, (uint64_t)variant, 0, 0);
        long raw = 0, merged = 0;
        seg *buf = malloc(MAXSEG * sizeof *buf);
        for (int n = 0; n < 2000; ++n) {
            float tmin, tmax;
            ray3 r = make_ray(t->bounds, 0, &g, &tmin, &tmax);
            raw += collect(&s->aggregates[0], &r, tmin, tmax, RAY_CAMERA, WALK_LEAVES, buf);
            merged += collect(&s->aggregates[0], &r, tmin, tmax, RAY_CAMERA, 0, buf);
        }
        free(buf);
        CHECK(merged < raw, "%s: %ld segments for %ld leaves", name, merged, raw);
        test_bounds(s, name);
        test_walk(s, 0, name);
    }
    memcpy(t->tau_merge, merge, sizeof merge);
    memcpy(t->tau_stop, stop, sizeof stop);
}

/* ---------------------------------------------------------------- a constant box */

/* A single constant box: its segments along a ray through it all carry its extinction; the
   box covers the root exactly (axis-aligned bounds are exact), so the root is one leaf with
   min = max whatever the rule (the cost model: no split can save an evaluation; the rule: a
   width of 0), and residual ratio tracking spends no evaluation in it. */
static void test_single_box(int automatic) {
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
    s.aggregate_octree[0] = scene_octree;
    s.aggregate_octree[0].automatic = automatic;
    s.render.accel = ACCEL_OCTREE;
    CHECK(scene_build_aggregates(&s, 0, &err) == HZ_OK, "%s", err.message);
    const oct_tree *t = &s.aggregates[0].oct;
    CHECK(t->nnodes == 1, "a constant box is never split (%s): %u nodes", automatic ? "auto" : "threshold",
          t->nnodes);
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
    CHECK(n == 1 && tight == 1, "a constant box is one tight leaf: %d tight of %d segments", tight, n);
    for (int i = 0; i < RAY_CLASSES; ++i)
        CHECK(oct_node_range(t, i, 0).max == (i == RAY_SHADOW ? 0 : 6), "root max %g", oct_node_range(t, i, 0).max);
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
    CHECK(scene_build_aggregates(&s, 0, &err) == HZ_OK, "%s", err.message);
    CHECK(s.aggregates[0].oct.nnodes == 1, "max_depth 0 gives %u nodes", s.aggregates[0].oct.nnodes);
    free_scene(&s);
}

/* ---------------------------------------------------------------- the voxel bound */

/* Dense grids only, dense enough that both rules want to split far below their voxels: no
   node splits into children smaller than the finest voxel of the grids it holds, and the
   bound, not the rule, ends the branches that reach it. */
static void grid_scene(hz_scene *s, int automatic, float T, int threads) {
    memset(s, 0, sizeof *s);
    s->path = "voxel";
    s->cam.shutter[1] = 1;
    enum { N = 5 };
    s->nvolumes = N;
    s->volumes = calloc(N, sizeof *s->volumes);
    rng g;
    rng_seed(&g, 23, 0, 0, 0);
    for (int i = 0; i < N; ++i) {
        volume *v = &s->volumes[i];
        snprintf(v->name, sizeof v->name, "grid%d", i);
        dens_field *f = &v->density;
        f->type = DENS_DENSE;
        f->res[0] = 12 + 2 * i;
        f->res[1] = 10;
        f->res[2] = 8 + i;
        f->bounds.lo = v3(-1, -0.8f, -0.7f);
        f->bounds.hi = v3(1, 0.8f, 0.7f);
        size_t nv = (size_t)f->res[0] * f->res[1] * f->res[2];
        f->values = malloc(nv * sizeof(float));
        for (size_t k = 0; k < nv; ++k) f->values[k] = rng_f(&g) < 0.3f ? 0 : uni(&g, 0, 3);
        xform x = xf_translate(v3(uni(&g, -1.5f, 1.5f), uni(&g, -1.5f, 1.5f), uni(&g, -1.5f, 1.5f)));
        if (i % 2) x = xf_mul(x, xf_rotate(uni(&g, 0, 360), v3(uni(&g, -1, 1), 1, uni(&g, -1, 1))));
        if (i % 3 == 2) x = xf_mul(x, xf_scale(v3(uni(&g, 0.5f, 1.5f), uni(&g, 0.5f, 1.5f), uni(&g, 0.5f, 1.5f))));
        place(v, x, VIS_ALL, 40);
        hz_error err;
        if (vol_prepare(v, &err) != HZ_OK) {
            fprintf(stderr, "vol_prepare: %s\n", err.message);
            exit(1);
        }
    }
    s->naggregates = 1;
    s->aggregate_names = calloc(1, sizeof *s->aggregate_names);
    s->aggregate_octree = calloc(1, sizeof *s->aggregate_octree);
    s->aggregate_octree[0] = scene_octree;
    s->aggregate_octree[0].automatic = automatic;
    s->aggregate_octree[0].threshold = T;
    s->aggregate_octree[0].max_depth = 20;
    s->render.accel = ACCEL_OCTREE;
    hz_error err;
    if (scene_build_aggregates(s, threads, &err) != HZ_OK) {
        fprintf(stderr, "scene_build_aggregates: %s\n", err.message);
        exit(1);
    }
}

static void test_voxel_bound(void) {
    for (int automatic = 1; automatic >= 0; --automatic) {
        hz_scene s, s2;
        /* T 0.01: the rule would split some 8 levels below the voxels */
        grid_scene(&s, automatic, 0.01f, 1);
        const oct_tree *t = &s.aggregates[0].oct;
        const char *what = automatic ? "voxel-bound tree (auto)" : "voxel-bound tree (T 0.01)";
        test_structure(&s, 20, what);
        CHECK(t->model.voxel_leaves > 0, "%s: the voxel bound never ended a branch", what);
        /* the finest voxel here is 1.6 / 10 · 0.5 = 0.08 at the least; the root is about 5
           across, so no level below 7 can hold a split */
        CHECK(t->depth <= 8, "%s: depth %d", what, t->depth);
        test_bounds(&s, what);
        grid_scene(&s2, automatic, 0.01f, 2);
        test_deterministic(&s, &s2, what);
        free_scene(&s2);
        free_scene(&s);
    }
}

/* ---------------------------------------------------------------- the budget */

/* A quarter of the unbounded tree's bytes: the tree keeps to them exactly, says so (the
   scene warns), stays conservative and valid, and is the same for any thread count. A
   budget below one sibling group leaves the root alone. */
static void test_budget(void) {
    const int depth = 12;
    hz_scene s0, s1, s2;
    build_scene(&s0, ACCEL_OCTREE, 0, depth, 0);
    oct_stats st0;
    oct_info(&s0.aggregates[0].oct, &st0);
    CHECK(!s0.aggregates[0].oct.model.budget_bound && s0.nwarnings == 0, "the default budget binds the test scene");
    size_t budget = st0.bytes / 4;
    scene_octree.max_bytes = budget;
    build_scene(&s1, ACCEL_OCTREE, 0, depth, 1);
    build_scene(&s2, ACCEL_OCTREE, 0, depth, 2);
    const oct_tree *t = &s1.aggregates[0].oct;
    oct_stats st;
    oct_info(t, &st);
    CHECK(st.bytes <= budget, "budget %zu bytes, tree %zu", budget, st.bytes);
    CHECK(st.bytes + OCT_GROUP_BYTES(t->nlines) * 64 > budget, "budget %zu bytes, yet only %zu used", budget, st.bytes);
    CHECK(t->model.budget_bound && t->model.wanted_nodes > st.nodes, "the budget bound: %d, wanted %llu, kept %u",
          t->model.budget_bound, (unsigned long long)t->model.wanted_nodes, st.nodes);
    CHECK(s1.nwarnings == 1 && strstr(s1.warnings[0], "octree.max_bytes"), "one warning naming octree.max_bytes: %s",
          s1.nwarnings ? s1.warnings[0] : "(none)");
    if (s1.nwarnings) printf("warning: %s\n", s1.warnings[0]);
    test_deterministic(&s1, &s2, "budget-bound tree");
    test_structure(&s1, depth, "budget-bound tree");
    test_bounds(&s1, "budget-bound tree");
    test_walk(&s1, 0, "budget-bound octree");
    free_scene(&s2);
    free_scene(&s1);
    /* the root's line and its list of the 24 volumes: 192 + 4 · 26 bytes; a group more is 212 */
    scene_octree.max_bytes = 400;
    build_scene(&s1, ACCEL_OCTREE, 0, depth, 0);
    CHECK(s1.aggregates[0].oct.nnodes == 1, "a budget of 400 bytes keeps %u nodes", s1.aggregates[0].oct.nnodes);
    test_bounds(&s1, "root-only tree");
    free_scene(&s1);
    scene_octree.max_bytes = 0;
    free_scene(&s0);
}

int main(void) {
    test_single_box(1);
    test_single_box(0);
    const int depth = 7;
    for (int automatic = 1; automatic >= 0; --automatic) {
        const char *what = automatic ? "octree (auto)" : "octree (T 1.442)";
        scene_octree.automatic = automatic;
        hz_scene s1, s2;
        build_scene(&s1, ACCEL_OCTREE, 0, depth, 1);
        build_scene(&s2, ACCEL_OCTREE, 0, depth, 2);
        test_deterministic(&s1, &s2, what);
        free_scene(&s2);
        build_scene(&s2, ACCEL_OCTREE, 0, depth, 0);
        test_deterministic(&s1, &s2, what);
        free_scene(&s2);
        test_structure(&s1, depth, what);
        CHECK(s1.aggregates[0].oct.depth >= 3, "%s: the test scene should make a tree of some depth, got %d", what,
              s1.aggregates[0].oct.depth);
        test_bounds(&s1, what);
        test_walk(&s1, 0, what);
        if (!automatic) test_walk_variants(&s1, what); /* the deeper tree: more to coalesce */
        free_scene(&s1);
    }
    scene_octree.automatic = 1;
    test_voxel_bound();
    test_budget();
    return tl_finish("test_octree");
}
