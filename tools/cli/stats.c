/* stats: the --stats JSON file of a render's statistics. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <jansson.h>

#include "cli.h"

static json_t *json_count(uint64_t v) {
    return json_integer(v > (uint64_t)INT64_MAX ? INT64_MAX : (json_int_t)v);
}

/* jansson refuses NaN and infinities: write them as null. */
static json_t *json_number(double v) {
    return isfinite(v) ? json_real(v) : json_null();
}

/* Writes the statistics. nranks > 0 (an MPI job) adds "ranks" and, when rank_seconds is given, each rank's own
   render seconds. */
int write_stats(const char *path, const char *scene_path, const hz_stats *st, int nranks,
                       const double *rank_seconds) {
    json_t *root = json_pack(
        "{s:s, s:o, s:o, s:o, s:o, s:o, s:o, s:o, s:o, s:o, s:o, s:o, s:o}",
        "scene", scene_path,
        "camera_rays", json_count(st->camera_rays),
        "alpha_rays", json_count(st->alpha_rays),
        "shadow_rays", json_count(st->shadow_rays),
        "indirect_rays", json_count(st->indirect_rays),
        "density_evaluations", json_count(st->density_evaluations),
        "segments", json_count(st->segments),
        "real_collisions", json_count(st->real_collisions),
        "null_collisions", json_count(st->null_collisions),
        "nonfinite_samples", json_count(st->nonfinite_samples),
        "build_seconds", json_number(st->build_seconds),
        "render_seconds", json_number(st->render_seconds),
        "samples_per_second", json_number(st->samples_per_second));
    if (!root) return errorf("cannot build the statistics JSON (out of memory?)");

    /* after the totals: the same counters per kind of ray, with tracking efficiency (real
       collisions per free-flight density evaluation; null when free flight evaluated nothing) */
    json_object_set_new(root, "render_cpu_seconds", json_number(st->render_cpu_seconds));
    json_object_set_new(root, "descents", json_count(st->descents));
    json_object_set_new(root, "ratio_tracking_steps", json_count(st->ratio_tracking_steps));
    static const char *const kinds[HZ_RAY_KINDS] = {"camera", "alpha", "shadow", "indirect"};
    json_t *by = json_object();
    for (int k = 0; by && k < HZ_RAY_KINDS; ++k) {
        const hz_ray_counts *c = &st->by_kind[k];
        json_t *o = json_pack("{s:o, s:o, s:o, s:o, s:o, s:o, s:o, s:o, s:o}", "rays", json_count(c->rays),
                              "segments", json_count(c->segments), "descents", json_count(c->descents),
                              "density_evaluations", json_count(c->density_evaluations),
                              "free_flight_evaluations", json_count(c->free_flight_evaluations),
                              "real_collisions", json_count(c->real_collisions), "null_collisions",
                              json_count(c->null_collisions), "ratio_tracking_steps",
                              json_count(c->ratio_tracking_steps), "tracking_efficiency",
                              c->free_flight_evaluations
                                  ? json_real((double)c->real_collisions / (double)c->free_flight_evaluations)
                                  : json_null());
        if (o) json_object_set_new(by, kinds[k], o);
    }
    if (by) json_object_set_new(root, "classes", by);
    json_object_set_new(root, "width", json_integer(st->width));
    json_object_set_new(root, "height", json_integer(st->height));
    json_object_set_new(root, "spp", json_integer(st->spp));
    json_object_set_new(root, "threads", json_integer(st->threads));
    json_object_set_new(root, "seed", json_integer((json_int_t)st->seed));
    /* the most bytes the memory counter saw in use (this process: the scene, the film and
       the writers' buffers, which have run by now) */
    json_object_set_new(root, "memory_peak_bytes", json_count(hz_memory_peak()));
    if (nranks > 0) {
        json_object_set_new(root, "ranks", json_integer(nranks));
        if (rank_seconds) {
            json_t *each = json_array();
            for (int r = 0; r < nranks; ++r) json_array_append_new(each, json_number(rank_seconds[r]));
            json_object_set_new(root, "rank_render_seconds", each);
        }
    }

    /* written as every output is: through a temporary beside the real file, or in place */
    char *text = json_dumps(root, JSON_INDENT(2) | JSON_ENSURE_ASCII);
    json_decref(root);
    size_t n = text ? strlen(text) : 0;
    char *line = text ? realloc(text, n + 2) : NULL;
    if (!line) {
        free(text);
        return errorf("cannot build the statistics JSON (out of memory?)");
    }
    line[n] = '\n';
    line[n + 1] = '\0';
    hz_error err;
    memset(&err, 0, sizeof err);
    int rc = hz_write_file(path, "statistics", line, n + 1, &err) == HZ_OK ? EXIT_OK : errorf("%s", err.message);
    free(line);
    return rc;
}
