/* hall_tool: helper of the hall benchmark: the accel structure's size per aggregate, and
   the RMSE and coverage of a rendered image against a reference. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "haze/haze.h"
#include "accel.h"
#include "scene.h"
#include "film.h"

static int usage(void) {
    fprintf(stderr, "usage: hall_tool accel SCENE.json | hall_tool rmse IMAGE.exr REFERENCE.exr\n");
    return 2;
}

/* One JSON line per aggregate: what its accel holds. */
static int accel_stats(const char *path) {
    hz_overrides ov;
    hz_overrides_init(&ov);
    hz_scene *s;
    hz_error err;
    if (hz_scene_load(path, &ov, &s, &err) != HZ_OK) {
        fprintf(stderr, "hall_tool: %s\n", err.message);
        return 2;
    }
    for (int i = 0; i < s->naggregates; ++i) {
        const aggregate *a = &s->aggregates[i];
        printf("{\"aggregate\":\"%s\",\"volumes\":%d,\"build_seconds\":%.6f", a->name, a->nvolumes, a->build_seconds);
        if (a->accel == ACCEL_OCTREE) {
            oct_stats st;
            oct_info(&a->oct, &st);
            printf(",\"accel\":\"octree\",\"nodes\":%u,\"leaves\":%u,\"empty_leaves\":%u,\"max_depth\":%d,"
                   "\"bytes\":%zu,\"list_bytes\":%zu,\"bytes_per_node\":%g,\"distinct_lists\":%u,"
                   "\"mean_volumes_per_leaf\":%.3f,\"leaves_per_depth\":[",
                   st.nodes, st.leaves, st.empty_leaves, st.max_depth, st.bytes, st.list_bytes, st.bytes_per_node,
                   st.distinct_lists, st.mean_volumes_per_leaf);
            for (int d = 0; d <= st.max_depth; ++d) printf("%s%u", d ? "," : "", st.leaves_per_depth[d]);
            printf("]");
        } else if (a->accel == ACCEL_GRID) {
            grid_stats st;
            grid_info(&a->grid, &st);
            printf(",\"accel\":\"grid\",\"cells\":%u,\"empty_cells\":%u,\"bytes\":%zu,\"distinct_lists\":%u,"
                   "\"mean_volumes_per_cell\":%.3f",
                   st.cells, st.empty_cells, st.bytes, st.distinct_lists, st.mean_volumes_per_cell);
        } else {
            printf(",\"accel\":\"none\",\"bytes\":%zu", (size_t)a->nvolumes * sizeof(uint32_t));
        }
        printf("}\n");
    }
    hz_scene_free(s);
    return 0;
}

/* RMSE over R, G, B against the reference, and the fraction of pixels with alpha > 0.01. */
static int rmse(const char *img, const char *ref) {
    const char *names[4] = {"R", "G", "B", "A"};
    int w0, h0, w1, h1;
    float *a, *b;
    hz_error err;
    if (exrio_read(img, names, 4, &w0, &h0, &a, &err) != HZ_OK ||
        exrio_read(ref, names, 4, &w1, &h1, &b, &err) != HZ_OK) {
        fprintf(stderr, "hall_tool: %s\n", err.message);
        return 2;
    }
    if (w0 != w1 || h0 != h1) {
        fprintf(stderr, "hall_tool: %s is %dx%d, %s is %dx%d\n", img, w0, h0, ref, w1, h1);
        return 2;
    }
    double se = 0, cover = 0;
    size_t n = (size_t)w0 * h0;
    for (size_t i = 0; i < n; ++i) {
        for (int c = 0; c < 3; ++c) {
            double d = (double)a[4 * i + c] - b[4 * i + c];
            se += d * d;
        }
        cover += b[4 * i + 3] > 0.01f;
    }
    printf("{\"rmse\":%.6g,\"coverage\":%.4f}\n", sqrt(se / (3.0 * (double)n)), cover / (double)n);
    free(a);
    free(b);
    return 0;
}

int main(int argc, char **argv) {
    if (argc == 3 && !strcmp(argv[1], "accel")) return accel_stats(argv[2]);
    if (argc == 4 && !strcmp(argv[1], "rmse")) return rmse(argv[2], argv[3]);
    return usage();
}
