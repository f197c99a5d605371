/* openvdb: OpenVDB (.vdb) files through Debian's libopenvdb, behind a C interface. A grid is
   read with libopenvdb and converted in memory to a NanoVDB grid with NanoVDB's OpenVDB
   bridge (OpenToNanoVDB, the converter nanovdb_convert uses, with its default statistics and
   checksum), so nanovdb.c's one PNanoVDB reader samples both formats and a .vdb renders
   bitwise as the .nvdb that nanovdb_convert makes of it. Also writes small .vdb files from
   dense voxel blocks (tests and tools make fixtures with it).

   src/openvdb.cpp is libhaze's only C++ translation unit. Every function here is callable
   from C, catches every C++ exception at the boundary and reports it as hz_status with a
   one-line message that starts with the file's path; libopenvdb's own logging is switched
   off, so the library still never prints. libopenvdb's allocations (the OpenVDB tree while
   a grid converts) are transient and not counted by src/mem.c; the NanoVDB buffer that
   stays is (mem_alloc_aligned). */
#ifndef HZ_OPENVDB_H
#define HZ_OPENVDB_H

#include <stddef.h>
#include <stdint.h>
#include "haze/haze.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ovdb_file ovdb_file; /* an opened .vdb file (opaque) */

/* What the file says of one grid before its tree is read. */
typedef struct ovdb_desc {
    char name[256];    /* the grid's name as written (a duplicate's "[N]" suffix removed) */
    char unique[272];  /* the name libopenvdb reads it by: name, or name[N] for the N-th of
                          several grids of one name (0-based, in the file's order) */
    char type[32];     /* OpenVDB value type: "float", "double", "vec3s", "vec3d", "int32", ... */
    int cls;           /* grid class: 0 unknown, 1 level set, 2 fog volume, 3 staggered */
    int half;          /* float values stored as 16-bit halves */
    char codec[40];    /* "blosc", "zip", "none", with "+ active mask" where the file says so */
} ovdb_desc;

/* Opens the file and reads its header and grid descriptors (no tree). Errors: HZ_ERR_IO
   (cannot open), HZ_ERR_INVALID (not an OpenVDB file, truncated, corrupt), HZ_ERR_NOMEM. */
hz_status ovdb_open(const char *path, ovdb_file **out, hz_error *err);
void ovdb_close(ovdb_file *f); /* NULL is fine */
int ovdb_count(const ovdb_file *f);
const ovdb_desc *ovdb_grid_desc(const ovdb_file *f, int i);

/* Reads grid i and converts it to one NanoVDB grid buffer (32-byte aligned, from
   mem_alloc_aligned; the caller frees it with mem_free). Scalar grids of float (halves
   included) and double, vector grids of vec3s and vec3d; level sets only with
   ls_to_fog = 1, which first turns the signed distance into fog density as OpenVDB's
   sdfToFogVolume does (vdb_tool -ls2fog): 1 inside, 0 outside, falling linearly across the
   inner half of the narrow band. Any other type or class, and a transform that is not
   affine (a frustum), is HZ_ERR_INVALID. */
hz_status ovdb_read_nanovdb(ovdb_file *f, int i, int ls_to_fog, unsigned char **buf, uint64_t *size, hz_error *err);

/* ---- writing (fixtures for tests and tools) */

enum { OVDB_W_FLOAT = 0, OVDB_W_HALF, OVDB_W_DOUBLE, OVDB_W_VEC3S };

/* One grid to write: a dense block of voxels at index [0, res) (x fastest). A voxel is
   active when its value differs from background (vec3: when non-zero). A level set's
   inactive voxels get ±background by sign (OpenVDB's signed flood fill). */
typedef struct ovdb_wgrid {
    const char *name;
    int type;              /* OVDB_W_* (half: float values saved as halves) */
    int level_set;         /* 1: class level set, else fog volume */
    int res[3];            /* voxels per axis */
    const float *values;   /* res[0]·res[1]·res[2] values (vec3: 3 per voxel) */
    float background;      /* value of inactive voxels (vec3: 0) */
    double map[12];        /* index-to-world, row-major 3x4: world = M·ijk + t (column 3) */
} ovdb_wgrid;

/* Writes the grids, in order, to path (blosc-compressed, as libopenvdb writes by default). */
hz_status ovdb_write(const char *path, const ovdb_wgrid *grids, int n, hz_error *err);

#ifdef __cplusplus
}
#endif

#endif
