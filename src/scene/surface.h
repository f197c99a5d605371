/* surface: the scene's surface shapes (spheres, quads, triangle meshes) in one Embree BVH,
   with closest-hit and occlusion queries filtered by ray class. */
#ifndef HZ_SURFACE_H
#define HZ_SURFACE_H

#include "scene.h"

/* Opaque: an Embree device and scene plus the per-shape data that shading reads. */
typedef struct surf_scene surf_scene;

/* One closest hit. Normals are outward as the shape stores them, never flipped toward the
   ray; `front` says which side the ray came from. */
typedef struct surf_hit {
    float t;        /* ray parameter of the hit (world units, r->d is unit) */
    vec3 p;         /* hit point, world; recomputed on the surface (barycentrics, or
                       reprojected onto the sphere), not o + t·d */
    vec3 ng;        /* unit geometric normal, world, outward (see surf_build for each type) */
    vec3 ns;        /* unit shading normal, world: the interpolated vertex normal of a mesh
                       that has normals, else ng; always dot(ns, ng) >= 0 */
    int shape;      /* index into the scene's shapes */
    int material;   /* index into the scene's materials (the shape's material) */
    int prim;       /* triangle index within a mesh shape, else 0 */
    int front;      /* 1 when dot(r->d, ng) < 0: the ray arrived on the side ng points to */
    float err;      /* bound on the error of p and of re-intersecting the shape near p, world
                       units (grows with the coordinates' magnitude); surf_spawn uses it */
} surf_hit;

/* Builds one Embree scene for s->shapes. A shape whose transform does not change while the
   shutter (s->cam.shutter) is open is built in place, with its transform at shutter open
   (the one sample xf.s[0] of a static shape; xf.n == 0 means identity). A moving shape is
   built in shape space and instanced with Embree motion blur: quaternion-decomposed steps
   (T, slerped R, U: xform.h) at the sample times inside the shutter; a ray's time maps to
   Embree's [0, 1] over the shutter, and hits report the point and normals at that time.
   Motion samples that differ in handedness are HZ_ERR_INVALID (the transform would turn
   singular between them). Outward normals by type:
   - sphere: (p - centre)/radius. A sphere under a similarity transform (rotation, uniform
     scale, translation, mirror) stays an analytic Embree sphere with the transformed centre
     and radius · scale; under any other affine transform it becomes an exact ellipsoid (an
     Embree user geometry intersected in the sphere's local space), normal by the inverse
     transpose.
   - quad: the transformed edge_u × edge_v (the lit side of a quad light); the four corners
     are corner, corner+edge_u, corner+edge_u+edge_v, corner+edge_v.
   - mesh: the file read by Assimp (triangulated, identical vertices joined, node transforms
     applied, every mesh of the file merged into one triangle geometry); normal by the
     counter-clockwise winding, carried as a normal through the shape transform (a mirroring
     transform does not turn the mesh inside out), and where the file has vertex normals
     turned to the side of the interpolated vertex normal (pbrt's rule: the normals the file
     gives define its outside).
   Errors (HZ_ERR_INVALID, message names the file as s->shapes[i].file holds it):
   "<file>: cannot read mesh: <reason>" (missing, a folder, or Assimp's message, which
   includes a failed validation of the file's indices), "<file>: mesh holds no triangles"
   (only points or lines), "<file>: mesh has a non-finite vertex"; a singular shape transform or a material
   index out of range is HZ_ERR_INVALID naming shapes[i]; Embree failures are reported with
   Embree's message. No shapes gives a valid scene that nothing hits (no Embree device is
   made). On failure *out is NULL. */
hz_status surf_build(surf_scene **out, const hz_scene *s, hz_error *err);
void surf_free(surf_scene *ss);

/* Bounds of every shape, world space, swept over the shutter (empty box when there are none). */
box3 surf_bounds(const surf_scene *ss);
int surf_count(const surf_scene *ss); /* shapes in the scene, 0 for NULL */

/* Closest hit with t in [max(tmin, 0), tmax] (ends included, as Embree tests) among the shapes whose visibility shares a bit with
   vis_mask (VIS_CAMERA, VIS_SHADOW, VIS_INDIRECT: pass the ray's class bit). Returns 1 and
   fills *hit, or 0. ss may be NULL (no surfaces). Thread-safe; allocates nothing. */
int surf_intersect(const surf_scene *ss, const ray3 *r, float tmin, float tmax, unsigned vis_mask,
                   surf_hit *hit);
/* 1 when any such shape is hit with t in [tmin, tmax] (any hit, cheaper than the closest). */
int surf_occluded(const surf_scene *ss, const ray3 *r, float tmin, float tmax, unsigned vis_mask);

/* A ray origin nudged off the surface at p (geometric normal ng, either orientation) to the
   side that dir points to, by a few hundred float ulps of p's coordinates (Wächter & Binder,
   Ray Tracing Gems ch. 6), so it is scale-aware: leave tmin at 0 for the spawned ray. For
   a shadow ray toward a point on another surface, offset both ends. */
vec3 surf_offset(vec3 p, vec3 ng, vec3 dir);
/* The origin for a ray leaving hit h along dir (reflected or transmitted): p moved off the
   surface by h->err along ±ng, then surf_offset. Prefer this to surf_offset at a hit: far
   from the world origin, or on a huge sphere or quad, the re-intersection error exceeds a
   few ulps of p. */
vec3 surf_spawn(const surf_hit *h, vec3 dir);

#endif
