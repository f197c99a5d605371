/* test_grid: the uniform majorant grid baseline's cells bound the extinction they hold, its
   DDA tiles rays in order, and its build does not depend on the thread count. */
#include "accel_scene.h"

static void test_bounds(const hz_scene *s) {
    const grid_accel *g = &s->aggregates[0].grid;
    rng r;
    rng_seed(&r, 12, 0, 0, 0);
    for (int c = 0; c < RAY_CLASSES; ++c) {
        int bad_max = 0, bad_min = 0, bad_list = 0, outside = 0;
        for (int n = 0; n < 100000; ++n) {
            vec3 p = random_point(s, g->bounds, &r);
            box3 box;
            uint32_t cell = grid_locate(g, p, &box);
            if (cell == UINT32_MAX || !box_inside(box, p)) {
                ++outside;
                continue;
            }
            float truth = true_extinction(s, p, c);
            grid_range rg = g->range[c][cell];
            if (!(rg.max >= truth)) {
                if (!bad_max) fprintf(stderr, "class %d cell %u: max %g < true %g\n", c, cell, rg.max, truth);
                ++bad_max;
            }
            if (!(truth >= rg.min)) {
                if (!bad_min) fprintf(stderr, "class %d cell %u: min %g > true %g\n", c, cell, rg.min, truth);
                ++bad_min;
            }
            uint32_t nl;
            const uint32_t *l = grid_cell_list(g, cell, &nl);
            for (int v = 0; v < s->nvolumes; ++v) {
                uint64_t cnt = 0;
                if ((s->volumes[v].visibility & (1u << c)) && vol_extinction(&s->volumes[v], p, 0.0f, &cnt) > 0 &&
                    !in_list(l, nl, (uint32_t)v))
                    ++bad_list;
            }
        }
        CHECK(outside == 0, "class %d: %d points not located in a cell holding them", c, outside);
        CHECK(bad_max == 0, "class %d: %d of 1e5 points above the cell majorant", c, bad_max);
        CHECK(bad_min == 0, "class %d: %d of 1e5 points below the cell minorant", c, bad_min);
        CHECK(bad_list == 0, "class %d: %d non-zero volumes missing from cell lists", c, bad_list);
    }
}

/* Each cell's list: exactly the overlapping volumes that may be non-zero in it. */
static void test_lists(const hz_scene *s) {
    const grid_accel *g = &s->aggregates[0].grid;
    int bad = 0, res = g->res;
    for (int k = 0; k < res; ++k)
        for (int j = 0; j < res; ++j)
            for (int i = 0; i < res; ++i) {
                uint32_t c = (uint32_t)((k * res + j) * res + i);
                /* the cell's box, through point location at its centre */
                vec3 lo = g->bounds.lo, sz = box_size(g->bounds);
                vec3 p = v3(lo.x + sz.x * ((float)i + 0.5f) / (float)res, lo.y + sz.y * ((float)j + 0.5f) / (float)res,
                            lo.z + sz.z * ((float)k + 0.5f) / (float)res);
                box3 box;
                if (grid_locate(g, p, &box) != c) {
                    ++bad;
                    continue;
                }
                int any = 0;
                for (int cl = 0; cl < RAY_CLASSES; ++cl) any |= g->range[cl][c].max > 0;
                uint32_t nl;
                const uint32_t *l = grid_cell_list(g, c, &nl);
                for (int v = 0; v < s->nvolumes; ++v) {
                    float vl, vh;
                    vol_range_world(&s->volumes[v], box, &vl, &vh);
                    int want = any && box_overlaps(s->volumes[v].world_bounds, box) && vh > 0;
                    if (want != in_list(l, nl, (uint32_t)v)) ++bad;
                }
            }
    CHECK(bad == 0, "%d cell list entries wrong", bad);
    grid_stats st;
    grid_info(g, &st);
    CHECK(st.cells == (uint32_t)(res * res * res), "cells %u", st.cells);
    printf("grid %d^3: %u cells (%u empty), %zu bytes, %u distinct lists, %.2f volumes/cell\n", res, st.cells,
           st.empty_cells, st.bytes, st.distinct_lists, st.mean_volumes_per_cell);
}

static void test_deterministic(const hz_scene *a, const hz_scene *b) {
    const grid_accel *x = &a->aggregates[0].grid, *y = &b->aggregates[0].grid;
    int same = x->ncells == y->ncells && x->nlist_words == y->nlist_words;
    if (same) {
        for (int c = 0; c < RAY_CLASSES; ++c)
            same &= !memcmp(x->range[c], y->range[c], x->ncells * sizeof(grid_range));
        same &= !memcmp(x->link, y->link, x->ncells * sizeof *x->link);
        same &= !memcmp(x->lists, y->lists, x->nlist_words * sizeof *x->lists);
    }
    CHECK(same, "grids built with different thread counts differ");
}

int main(void) {
    const int res[3] = {16, 7, 1};
    for (int i = 0; i < 3; ++i) {
        hz_scene s1, s2;
        build_scene(&s1, ACCEL_GRID, res[i], 0, 1);
        build_scene(&s2, ACCEL_GRID, res[i], 0, 2);
        test_deterministic(&s1, &s2);
        free_scene(&s2);
        test_lists(&s1);
        test_bounds(&s1);
        test_walk(&s1, 1, "grid");
        free_scene(&s1);
    }
    return tl_finish("test_grid");
}
