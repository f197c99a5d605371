/* mesh: triangle meshes read by Assimp (triangulated, identical vertices joined, node
   transforms applied, every mesh of the file merged), checked first where Assimp 5.2 would
   crash or assert, and copied through the shape transform into the caller's buffers. */
#include <errno.h>
#include <math.h>
#include <string.h>
#include <sys/stat.h>
#include <assimp/cimport.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include "error.h"
#include "mesh.h"
#include "ply.h"

static int v3_finite(vec3 a) { return isfinite(a.x) && isfinite(a.y) && isfinite(a.z); }

static int mesh_has_triangles(const struct aiMesh *m) {
    return (m->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) && m->mVertices && m->mFaces;
}

/* What in a validated scene would fail an assertion of Assimp 5.2's post-processing (NULL
   when nothing): Triangulate asserts that a mesh flagged as holding polygons has a face of
   more than three vertices. */
static const char *assimp_scene_problem(const struct aiScene *as) {
    for (unsigned k = 0; k < as->mNumMeshes; ++k) {
        const struct aiMesh *m = as->mMeshes[k];
        if (!m || !(m->mPrimitiveTypes & aiPrimitiveType_POLYGON)) continue;
        unsigned f = 0;
        while (f < m->mNumFaces && m->mFaces[f].mNumIndices <= 3) ++f;
        if (f == m->mNumFaces) return "a mesh is flagged as holding polygons but has none (corrupt faces)";
    }
    return NULL;
}

hz_status mesh_open(mesh_import *mi, const char *file, hz_error *err) {
    memset(mi, 0, sizeof *mi);
    /* Assimp reads uninitialised memory when handed a folder: check the file first */
    struct stat fst;
    const char *why = NULL;
    if (stat(file, &fst) != 0) why = strerror(errno);
    else if (!S_ISREG(fst.st_mode)) why = "not a regular file";
    else why = ply_check(file);
    if (why) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: cannot read mesh: %s", file, why);
        return HZ_ERR_INVALID;
    }
    /* ValidateDataStructure runs first and rejects out-of-range indices: without it a
       truncated binary PLY crashes Assimp 5.2's later steps. The other steps run apart, once
       the scene passed the checks that those steps assert (Assimp aborts on a failed one). */
    const struct aiScene *as = aiImportFile(file, aiProcess_ValidateDataStructure);
    if (as && (why = assimp_scene_problem(as)) != NULL) {
        aiReleaseImport(as);
        hz_errorf(err, HZ_ERR_INVALID, "%s: cannot read mesh: %s", file, why);
        return HZ_ERR_INVALID;
    }
    if (as) as = aiApplyPostProcessing(as, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                               aiProcess_PreTransformVertices);
    if (!as) {
        why = aiGetErrorString();
        hz_errorf(err, HZ_ERR_INVALID, "%s: cannot read mesh: %s", file, why && *why ? why : "unknown error");
        return HZ_ERR_INVALID;
    }
    /* count what will be kept: the triangles of every mesh, and those meshes' vertices */
    size_t nv = 0, nt = 0;
    int normals = 0;
    for (unsigned k = 0; k < as->mNumMeshes; ++k) {
        const struct aiMesh *m = as->mMeshes[k];
        if (!mesh_has_triangles(m)) continue;
        size_t tris = 0;
        for (unsigned f = 0; f < m->mNumFaces; ++f) tris += m->mFaces[f].mNumIndices == 3;
        if (!tris) continue;
        nt += tris;
        nv += m->mNumVertices;
        normals |= m->mNormals != NULL;
    }
    mi->as = as;
    mi->nv = nv;
    mi->nt = nt;
    mi->normals = normals;
    return HZ_OK;
}

hz_status mesh_fill(const mesh_import *mi, const char *file, const xform *x, const xform *inv, float *vb,
                    unsigned *ib, float *vn, box3 *bounds, hz_error *err) {
    const struct aiScene *as = mi->as;
    *bounds = box_empty();
    size_t vbase = 0, t = 0;
    for (unsigned k = 0; k < as->mNumMeshes; ++k) {
        const struct aiMesh *m = as->mMeshes[k];
        if (!mesh_has_triangles(m)) continue;
        size_t tris = 0;
        for (unsigned f = 0; f < m->mNumFaces; ++f) tris += m->mFaces[f].mNumIndices == 3;
        if (!tris) continue;
        for (unsigned j = 0; j < m->mNumVertices; ++j) {
            const struct aiVector3D *a = &m->mVertices[j];
            vec3 p = xf_point(x, v3(a->x, a->y, a->z));
            if (!v3_finite(p)) {
                hz_errorf(err, HZ_ERR_INVALID, "%s: mesh has a non-finite vertex", file);
                return HZ_ERR_INVALID;
            }
            float *o = vb + 3 * (vbase + j);
            o[0] = p.x; o[1] = p.y; o[2] = p.z;
            *bounds = box_grow(*bounds, p);
            if (vn && m->mNormals) {
                const struct aiVector3D *b = &m->mNormals[j];
                vec3 n = xf_normal(inv, v3(b->x, b->y, b->z));
                float l = v3_len(n);
                if (l > 0 && isfinite(l)) {
                    n = v3_scale(n, 1.0f / l);
                    float *on = vn + 3 * (vbase + j);
                    on[0] = n.x; on[1] = n.y; on[2] = n.z;
                }
            }
        }
        for (unsigned f = 0; f < m->mNumFaces; ++f) {
            const struct aiFace *fc = &m->mFaces[f];
            if (fc->mNumIndices != 3) continue;
            for (int c = 0; c < 3; ++c) {
                if (fc->mIndices[c] >= m->mNumVertices) {
                    hz_errorf(err, HZ_ERR_INVALID, "%s: mesh has a vertex index out of range", file);
                    return HZ_ERR_INVALID;
                }
                ib[3 * t + (size_t)c] = (unsigned)(vbase + fc->mIndices[c]);
            }
            ++t;
        }
        vbase += m->mNumVertices;
    }
    return HZ_OK;
}

void mesh_close(mesh_import *mi) {
    aiReleaseImport(mi->as);
    mi->as = NULL;
}
