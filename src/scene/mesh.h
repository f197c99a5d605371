/* mesh: triangle meshes from files through Assimp, for the surfaces' Embree scene. */
#ifndef HZ_MESH_H
#define HZ_MESH_H

#include <stddef.h>
#include "haze/haze.h"
#include "vec.h"
#include "xform.h"

/* An imported file and what it holds: the triangles of every mesh, and those meshes' vertices. */
typedef struct mesh_import {
    const struct aiScene *as; /* Assimp's scene (owned) */
    size_t nv, nt;            /* vertices and triangles kept */
    int normals;              /* some kept mesh has vertex normals */
} mesh_import;

/* Reads file (a regular file, a PLY file checked by ply_check first) and counts what will be
   kept. Errors (HZ_ERR_INVALID): "<file>: cannot read mesh: <reason>". On success the caller
   calls mesh_close. */
hz_status mesh_open(mesh_import *mi, const char *file, hz_error *err);
/* Fills vb (3·nv floats: vertices through x), ib (3·nt indices) and, when vn is not NULL
   (3·nv floats, zeroed), the unit vertex normals through inv's transpose (a zero vector where
   a vertex has none); *bounds becomes the vertices' box. Errors (HZ_ERR_INVALID): a
   non-finite vertex, a vertex index out of range. */
hz_status mesh_fill(const mesh_import *mi, const char *file, const xform *x, const xform *inv, float *vb,
                    unsigned *ib, float *vn, box3 *bounds, hz_error *err);
void mesh_close(mesh_import *mi);

#endif
