/* fuzz_mesh: libFuzzer harness for mesh loading (src/scene/mesh.c through Assimp, then
   src/scene/surface.c into Embree). Each input becomes a mesh file whose extension follows its
   first bytes ("ply" .ply, "glTF" .glb, "{" .gltf, anything else .obj), named by a tiny scene
   (a rotated, scaled mesh shape with a diffuse material) loaded with hz_scene_load on one
   thread; a loaded scene's surfaces are hit with rays toward their bounds. A failure must be an
   error status with a one-line message; hits must be finite; memory in use must come back to
   where it was. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "fuzz_util.h"
#include "scene.h"
#include "surface.h"

static const char *extension(const uint8_t *d, size_t n) {
    if (n >= 3 && !memcmp(d, "ply", 3)) return "ply";
    if (n >= 4 && !memcmp(d, "glTF", 4)) return "glb";
    size_t i = 0;
    while (i < n && (d[i] == ' ' || d[i] == '\t' || d[i] == '\r' || d[i] == '\n')) ++i;
    if (i < n && d[i] == '{') return "gltf";
    return "obj";
}

static void write_scene(const char *ext) {
    char json[1024], name[64], path[4096];
    snprintf(json, sizeof json,
             "{\"format\": \"haze-1\", \"render\": {\"width\": 4, \"height\": 4, \"threads\": 1},\n"
             " \"camera\": {\"transform\": [{\"translate\": [0, 0, 10]}]},\n"
             " \"materials\": {\"m\": {\"type\": \"diffuse\"}},\n"
             " \"shapes\": [{\"type\": \"mesh\", \"file\": \"mesh.%s\", \"material\": \"m\",\n"
             "             \"transform\": [{\"rotate\": [30, 1, 1, 0]}, {\"scale\": [1, 2, -1]}]}]}\n",
             ext);
    snprintf(name, sizeof name, "mesh_%s.json", ext);
    fz_write(name, (const uint8_t *)json, strlen(json), path, sizeof path);
}

static void check_hit(const surf_hit *h) {
    FZ_ASSERT(isfinite(h->t) && isfinite(h->p.x) && isfinite(h->p.y) && isfinite(h->p.z), "hit not finite");
    FZ_ASSERT(isfinite(h->ng.x) && isfinite(h->ng.y) && isfinite(h->ng.z), "geometric normal not finite");
    FZ_ASSERT(isfinite(h->ns.x) && isfinite(h->ns.y) && isfinite(h->ns.z), "shading normal not finite");
    FZ_ASSERT(isfinite(h->err) && h->err >= 0, "hit error bound %g", h->err);
    FZ_ASSERT(h->shape == 0 && h->material == 0, "hit shape %d material %d", h->shape, h->material);
}

static void shoot(const hz_scene *s, uint64_t seed) {
    box3 b = surf_bounds(s->surfaces);
    if (box_is_empty(b)) return;
    vec3 c = box_center(b);
    float r = box_diag(b);
    if (!isfinite(r) || !isfinite(c.x) || !isfinite(c.y) || !isfinite(c.z)) return;
    uint64_t rng = seed;
    for (int n = 0; n < 16; ++n) {
        double u = fz_unit(&rng) * 2 - 1, phi = fz_unit(&rng) * 6.283185307179586;
        double sxy = sqrt(1 - u * u);
        vec3 d = v3((float)(sxy * cos(phi)), (float)(sxy * sin(phi)), (float)u);
        ray3 ray = {v3_sub(c, v3_scale(d, r + 1)), d, 0.5f};
        surf_hit h;
        if (surf_intersect(s->surfaces, &ray, 0, INFINITY, VIS_ALL, &h)) {
            check_hit(&h);
            vec3 o = surf_spawn(&h, d);
            FZ_ASSERT(isfinite(o.x) && isfinite(o.y) && isfinite(o.z), "spawned origin not finite");
            ray3 next = {o, d, 0.5f};
            if (surf_intersect(s->surfaces, &next, 0, INFINITY, VIS_CAMERA, &h)) check_hit(&h);
        }
        (void)surf_occluded(s->surfaces, &ray, 0, 2 * r + 2, VIS_SHADOW);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    fz_keep(data, size);
    static int ready;
    if (!ready) {
        write_scene("obj");
        write_scene("ply");
        write_scene("gltf");
        write_scene("glb");
        ready = 1;
    }
    const char *ext = extension(data, size);
    char name[32], mesh[4096], scene[4096];
    snprintf(name, sizeof name, "mesh.%s", ext);
    fz_write(name, data, size, mesh, sizeof mesh);
    snprintf(scene, sizeof scene, "%s/mesh_%s.json", fz_dir(), ext);
    size_t before = hz_memory_in_use();
    hz_overrides ov;
    hz_overrides_init(&ov);
    ov.threads = 1;
    hz_scene *s = (hz_scene *)1;
    hz_error err;
    memset(&err, 0, sizeof err);
    hz_status st = hz_scene_load(scene, &ov, &s, &err);
    if (st != HZ_OK) {
        fz_check_error("hz_scene_load", st, &err);
        FZ_ASSERT(s == NULL, "a failed load left *out set");
    } else {
        if (fz_verbose()) fprintf(stderr, "hz_scene_load: loaded mesh.%s\n", ext);
        FZ_ASSERT(surf_count(s->surfaces) == 1, "%d shapes", surf_count(s->surfaces));
        shoot(s, fz_hash(data, size));
        hz_scene_free(s);
    }
    unlink(mesh);
    FZ_ASSERT(hz_memory_in_use() == before, "memory in use %zu after, %zu before", hz_memory_in_use(), before);
    return 0;
}
