/* test_stats: the render statistics per kind of ray (camera, alpha, shadow, indirect) add up
   to the totals, and count what each tracker does: in a constant box that fills its
   aggregate every free-flight collision is one density evaluation (real + null = free-
   flight evaluations), shadow rays' ratio tracking makes steps and no collisions, and the
   ray counts are the ones the renderer knows independently (one camera and one alpha ray a
   sample). For every accel. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "testlib.h"

static void stats_case(const char *accel, const char *alpha) {
    char json[2048];
    snprintf(json, sizeof json,
             "{\"format\":\"haze-1\","
             "\"render\":{\"width\":12,\"height\":10,\"spp\":16,\"max_depth\":8,\"accel\":\"%s\","
             "\"alpha_estimator\":\"%s\"},"
             "\"camera\":{\"fov\":40,\"transform\":[{\"translate\":[0,0,6]}]},"
             "\"lights\":[{\"type\":\"distant\",\"direction\":[0.3,-1,-0.2],\"irradiance\":[2,2,2]}],"
             "\"volumes\":[{\"density\":{\"type\":\"constant\",\"value\":0.7,"
             "\"bounds\":[[-1.5,-1,-1],[1.5,1,1]]},\"albedo\":[0.8,0.8,0.8]}]}",
             accel, alpha);
    hz_stats st;
    hz_scene *s = tl_render(tl_write_scene("stats", json), NULL, &st);
    CHECK(s != NULL, "%s renders", accel);
    if (!s) return;
    const hz_ray_counts *k = st.by_kind;
    uint64_t samples = 12 * 10 * 16, evals = 0, segs = 0, real = 0, null = 0, ratio = 0, desc = 0;
    for (int i = 0; i < HZ_RAY_KINDS; ++i) {
        evals += k[i].density_evaluations;
        segs += k[i].segments;
        real += k[i].real_collisions;
        null += k[i].null_collisions;
        ratio += k[i].ratio_tracking_steps;
        desc += k[i].descents;
        CHECK(k[i].free_flight_evaluations <= k[i].density_evaluations, "%s kind %d: free-flight evaluations %llu > %llu",
              accel, i, (unsigned long long)k[i].free_flight_evaluations, (unsigned long long)k[i].density_evaluations);
    }
    CHECK(evals == st.density_evaluations && segs == st.segments && real == st.real_collisions &&
              null == st.null_collisions && ratio == st.ratio_tracking_steps && desc == st.descents,
          "%s: per-kind counters do not add up to the totals", accel);
    CHECK(k[HZ_RAYS_CAMERA].rays == samples && st.camera_rays == samples, "%s: %llu camera rays for %llu samples",
          accel, (unsigned long long)k[HZ_RAYS_CAMERA].rays, (unsigned long long)samples);
    CHECK(k[HZ_RAYS_ALPHA].rays == samples, "%s: %llu alpha rays", accel, (unsigned long long)k[HZ_RAYS_ALPHA].rays);
    CHECK(k[HZ_RAYS_SHADOW].rays == st.shadow_rays && k[HZ_RAYS_INDIRECT].rays == st.indirect_rays,
          "%s: shadow and indirect ray counts", accel);
    /* every free-flight collision in the box evaluates its one volume once */
    for (int i = 0; i < HZ_RAY_KINDS; ++i) {
        if (i == HZ_RAYS_SHADOW || (i == HZ_RAYS_ALPHA && strcmp(alpha, "ratio") == 0)) continue;
        CHECK(k[i].free_flight_evaluations == k[i].real_collisions + k[i].null_collisions,
              "%s kind %d: %llu free-flight evaluations, %llu real + %llu null collisions", accel, i,
              (unsigned long long)k[i].free_flight_evaluations, (unsigned long long)k[i].real_collisions,
              (unsigned long long)k[i].null_collisions);
        CHECK(k[i].ratio_tracking_steps == 0, "%s kind %d: ratio tracking steps", accel, i);
    }
    /* a camera ray collides at most once; an indirect ray is spawned at each of its collisions */
    CHECK(k[HZ_RAYS_CAMERA].real_collisions > 0 && k[HZ_RAYS_CAMERA].real_collisions <= samples,
          "%s: %llu camera real collisions", accel, (unsigned long long)k[HZ_RAYS_CAMERA].real_collisions);
    /* shadow rays estimate transmittance by ratio tracking: steps, no collisions */
    CHECK(k[HZ_RAYS_SHADOW].real_collisions == 0 && k[HZ_RAYS_SHADOW].null_collisions == 0 &&
              k[HZ_RAYS_SHADOW].free_flight_evaluations == 0,
          "%s: shadow rays made free-flight collisions", accel);
    if (strcmp(accel, "none") == 0) /* no minorant: every step evaluates */
        CHECK(k[HZ_RAYS_SHADOW].ratio_tracking_steps > 0 &&
                  k[HZ_RAYS_SHADOW].ratio_tracking_steps == k[HZ_RAYS_SHADOW].density_evaluations,
              "%s: %llu shadow ratio steps, %llu evaluations", accel,
              (unsigned long long)k[HZ_RAYS_SHADOW].ratio_tracking_steps,
              (unsigned long long)k[HZ_RAYS_SHADOW].density_evaluations);
    if (strcmp(alpha, "ratio") == 0)
        CHECK(k[HZ_RAYS_ALPHA].ratio_tracking_steps > 0 && k[HZ_RAYS_ALPHA].real_collisions == 0,
              "%s: the ratio alpha pass made %llu steps, %llu real collisions", accel,
              (unsigned long long)k[HZ_RAYS_ALPHA].ratio_tracking_steps,
              (unsigned long long)k[HZ_RAYS_ALPHA].real_collisions);
    /* only an octree descends; its walks do, whenever the box is split at all */
    CHECK(strcmp(accel, "octree") == 0 || st.descents == 0, "%s: %llu descents", accel,
          (unsigned long long)st.descents);
    hz_scene_free(s);
}

int main(void) {
    const char *accels[3] = {"octree", "grid", "none"};
    for (int a = 0; a < 3; ++a) {
        stats_case(accels[a], "delta");
        stats_case(accels[a], "ratio");
    }
    return tl_finish("test_stats");
}
