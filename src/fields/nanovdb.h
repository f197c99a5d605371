/* nanovdb: NanoVDB grids (.nvdb) read through PNanoVDB: density, temperature/emission and
   velocity grids, with trilinear sampling and conservative range(box) from the tree's
   per-node min/max.

   Files: a sequence of segments (16-byte header, per grid 176 bytes of metadata and its
   name, then the grid blobs), codecs none (memory-mapped, never copied), ZIP (zlib) and
   BLOSC (libblosc); also raw grid buffers (NanoVDB 32.6+). File magics "NanoVDB0" and
   "NanoVDB2", grid magics "NanoVDB0" and "NanoVDB1", any 32.x version.

   Value types: scalar grids of float, double, half, Fp4, Fp8, Fp16 and FpN (the types
   PNanoVDB 32.4 decodes; Fp* leaves are dequantised as PNanoVDB does), and vec3 grids of
   Vec3f and Vec3d. Level sets, int/bool/mask/index/point grids are refused.

   Sampling: voxel (i,j,k) sits at the grid's index-to-world image of (i,j,k); values are
   interpolated trilinearly between voxel centres; an inactive voxel (or any point beyond the
   active voxels) reads 0 whatever the file's background; NaN, infinite and negative values
   read 0 (counted, see nvdb_grid_nonfinite and nvdb_grid_negative; the scene loader warns). Points are in the
   grid's world space, which is the density's local space (volume.c applies the volume
   transform on top).

   Range: walks the tree top-down and takes a node's min/max when the node's active voxels
   lie wholly inside the (index-space, one-voxel-dilated) query box, and always at leaves.
   At load every node's stored min/max is checked against its values and children and
   widened where a file's statistics fail to bound them (quantised Fp leaves round their
   statistics; NaN statistics are replaced), so range() is conservative for any file that
   loads. Loading visits every leaf once (to count NaN and check the statistics); building
   an octree over the grid only reads node statistics.

   All functions are thread-safe on an opened grid; the library never prints. */
#ifndef HZ_NANOVDB_H
#define HZ_NANOVDB_H

#include <stdint.h>
#include "haze/haze.h"
#include "density.h"
#include "vec.h"
#include "xform.h"

typedef struct nvdb_grid nvdb_grid; /* one opened grid (opaque) */

enum { NVDB_SCALAR = 1, NVDB_VEC3 = 2 }; /* what nvdb_grid_open accepts */

/* Opens grid `name` of the file at `path` (the path also starts every error message).
   A grid whose name matches is taken; failing that, when name is "density" and the file
   holds exactly one grid, unnamed, that grid is taken. kind NVDB_SCALAR accepts the scalar
   types above (and refuses level sets), NVDB_VEC3 the vec3 ones. Errors: HZ_ERR_IO (cannot
   open or map), HZ_ERR_INVALID (truncated, bad magic, unknown version or codec, corrupt
   block or tree, grid missing or of the wrong type or class), HZ_ERR_NOMEM. On error *out is
   NULL and err holds one line such as
   `smoke.nvdb: grid "density" not found (grids: "", "temperature")`. */
hz_status nvdb_grid_open(const char *path, const char *name, int kind, nvdb_grid **out, hz_error *err);
void nvdb_grid_close(nvdb_grid *g); /* NULL is fine; drops one reference (see the cache) */

enum { NVDB_FMT_NANOVDB = 0, NVDB_FMT_OPENVDB = 1 };         /* file formats */
enum { NVDB_LEVEL_SET_TO_FOG = 1 };                          /* flags */
enum { NVDB_AT_FILE = 0, NVDB_AT_GRID = 1 };                 /* where an open failed */

/* nvdb_grid_open for either format: fmt NVDB_FMT_OPENVDB reads a .vdb through openvdb.h
   (converted to NanoVDB in memory; flags NVDB_LEVEL_SET_TO_FOG turns a level set into fog
   instead of refusing it). A file of the other format is an error that names the type to
   use ("this is an OpenVDB file, not a NanoVDB one: use type \"openvdb\""). Names: the first
   grid of the name; "name[N]" the N-th of several of one name (0-based, in file order).
   *where (may be NULL) says whether a failure was the file's (cannot open, not the format,
   truncated header) or the grid's (missing, wrong type or class, corrupt data).

   The cache: grids are shared. Opening a grid that is already open (same file as it is now
   on disk, by device, inode, size and modification time; same grid, kind and flags) returns
   the same nvdb_grid with one more reference, so it is held and counted by mem.c once; each
   nvdb_grid_close drops one, the last frees it. Between nvdb_cache_hold and
   nvdb_cache_release, a file once opened stays open (the 32 most recent ones), so all the
   grids a load reads from one file come from one reading of its header (and one mapping);
   outside a hold a file closes as soon as no grid needs it. Thread-safe (one mutex; opening runs under it). */
hz_status nvdb_grid_open_ex(const char *path, const char *name, int kind, int fmt, int flags, nvdb_grid **out,
                            int *where, hz_error *err);
void nvdb_cache_hold(void);
void nvdb_cache_release(void);
typedef struct nvdb_cache_counts {
    long long files_opened;   /* files opened (headers read) since the process started */
    long long grids_read;     /* grids read (mapped, inflated or converted) since then */
    long long grids_shared;   /* opens answered by a grid already open */
    int grids_open, files_open; /* now */
    size_t bytes_open;        /* nvdb_grid_bytes summed over the open grids */
} nvdb_cache_counts;
nvdb_cache_counts nvdb_cache_stats(void);

/* Trilinear value at grid-world point p (0 outside); vec3 grids: trilinear in |v|. */
float nvdb_grid_sample(const nvdb_grid *g, vec3 p);
/* Trilinear vector at p (vec3 grids; scalar grids give (v, 0, 0)). */
vec3 nvdb_grid_sample_vec3(const nvdb_grid *g, vec3 p);
/* Conservative [lo, hi] of nvdb_grid_sample over the grid-world box b (vec3: of |v|). */
void nvdb_grid_range(const nvdb_grid *g, box3 b, float *lo, float *hi);
/* Support of the grid in grid-world space: the active voxels' index bbox dilated by one
   voxel and mapped through index-to-world, as an AABB (0 is read outside). */
box3 nvdb_grid_bounds(const nvdb_grid *g);

/* Facts about the grid. */
const char *nvdb_grid_name(const nvdb_grid *g);
int nvdb_grid_type(const nvdb_grid *g);           /* PNANOVDB_GRID_TYPE_* */
const char *nvdb_grid_type_name(const nvdb_grid *g); /* "float", "fp16", "vec3f", ... */
long long nvdb_grid_nonfinite(const nvdb_grid *g); /* active NaN/inf voxels (and tiles) read as 0 */
long long nvdb_grid_negative(const nvdb_grid *g);  /* active negative scalar voxels (and tiles) read as 0 */
uint64_t nvdb_grid_active_voxels(const nvdb_grid *g); /* counted at load, tiles included */
void nvdb_grid_index_bbox(const nvdb_grid *g, int lo[3], int hi[3]); /* of active voxels */
xform nvdb_grid_index_to_world(const nvdb_grid *g);
/* vec3 grids: per axis the largest |component| over the active values (voxels and tiles)
   that sampling reads (non-finite vectors read 0), so |nvdb_grid_sample_vec3(g, p)| per axis
   is at most this up to rounding; found at load. Scalar grids: 0. */
vec3 nvdb_grid_vec_absmax(const nvdb_grid *g);
/* The root's stored min/max (as in the file, for scalar grids; may be NaN in a bad file). */
void nvdb_grid_stored_minmax(const nvdb_grid *g, float *mn, float *mx);
/* The value of voxel (i,j,k) as sampling reads it (0 when inactive, NaN or negative). */
float nvdb_grid_voxel(const nvdb_grid *g, int i, int j, int k);
/* Nodes whose stored statistics load had to widen (0 for a well-formed float grid). */
int nvdb_grid_widened_nodes(const nvdb_grid *g);
/* For haze info and warnings. */
int nvdb_grid_format(const nvdb_grid *g);              /* NVDB_FMT_* of its file */
const char *nvdb_grid_path(const nvdb_grid *g);        /* the path it was first opened by */
const char *nvdb_grid_codec(const nvdb_grid *g);       /* "none", "zip", "blosc" (OpenVDB: "blosc + active mask", ...) */
const char *nvdb_grid_source_type(const nvdb_grid *g); /* as the file stores it: "float", "half", "double", "fp16", "vec3s", ... */
const char *nvdb_grid_class_name(const nvdb_grid *g);  /* as the file says: "fog volume", "level set", "unknown", ... */
int nvdb_grid_duplicates(const nvdb_grid *g);          /* grids of its file with its name (1: unique) */
size_t nvdb_grid_bytes(const nvdb_grid *g);            /* its bytes in memory (mapped or held) and its node tables */
vec3 nvdb_grid_voxel_size(const nvdb_grid *g);         /* lengths of the index-to-world map's columns */
/* Smallest and largest finite active value as stored, before negatives read as 0 (vec3:
   of |v|); 0, 0 for an empty grid. */
void nvdb_grid_value_range(const nvdb_grid *g, float *lo, float *hi);

/* ---- the nanovdb density type (density.c calls these) */

/* Opens f->file, grid f->grid (NVDB_SCALAR; the file's format by f->type, DENS_NANOVDB or
   DENS_OPENVDB), into f->vdb and sets f->bounds. Errors name the key: "density.grid: " or
   "density.file: " before the reader's "<file>: <problem>". */
hz_status nvdb_dens_open(dens_field *f, hz_error *err);
void nvdb_dens_close(dens_field *f);
/* NaN/infinite voxels of f's grid that read as 0; the loader warns when > 0. */
long long nvdb_nan_count(const dens_field *f);
long long nvdb_negative_count(const dens_field *f);

#endif
