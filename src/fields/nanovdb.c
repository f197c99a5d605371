/* nanovdb: reads NanoVDB files (segments, ZIP/BLOSC blobs, memory-mapped raw grids), checks
   the tree once at load, samples grids trilinearly and answers conservative range(box)
   queries from the per-node min/max. */
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <blosc.h>
#include <zlib.h>
#include "mem.h"
#include "nanovdb.h"
#include "openvdb.h"
#include "error.h"
#include "trilinear.h"

/* PNanoVDB reads through this buffer type instead of its own (a uint32_t pointer): reads go
   through memcpy, so a grid may sit at any byte of a memory-mapped file (nanovdb_convert
   writes uncompressed grids at odd offsets), and every read is bounds-checked (a corrupt
   offset reads 0 instead of faulting). The word masking matches PNanoVDB's own buffer. */
#define PNANOVDB_C
#define PNANOVDB_BUF_CUSTOM
typedef struct pnanovdb_buf_t {
    const unsigned char *data;
    uint64_t size;
} pnanovdb_buf_t;
typedef uint32_t pnanovdb_grid_type_t;
#define PNANOVDB_GRID_TYPE_GET(grid_typeIn, nameIn) pnanovdb_grid_type_constants[grid_typeIn].nameIn
static inline uint32_t pnanovdb_buf_read_uint32(pnanovdb_buf_t buf, uint64_t byte_offset) {
    uint64_t o = byte_offset & ~(uint64_t)3;
    uint32_t v = 0;
    if (o < buf.size && buf.size - o >= 4) memcpy(&v, buf.data + o, 4);
    return v;
}
static inline uint64_t pnanovdb_buf_read_uint64(pnanovdb_buf_t buf, uint64_t byte_offset) {
    uint64_t o = byte_offset & ~(uint64_t)7;
    uint64_t v = 0;
    if (o < buf.size && buf.size - o >= 8) memcpy(&v, buf.data + o, 8);
    return v;
}
#include <nanovdb/PNanoVDB.h>

/* ---------------------------------------------------------------- the grid */

/* An upper or lower node, summarised at load. */
typedef struct node_info {
    uint64_t off;    /* byte offset of the node in the grid */
    int32_t bb[6];   /* index bbox of its active voxels and tiles (lo > hi when none) */
    float lo, hi;    /* its stored min/max, widened to bound its (sanitised) values, >= 0 */
    int full;        /* every voxel in it is active */
} node_info;

/* A leaf whose stored statistics do not bound its values (or are not used: vec3 grids). */
typedef struct leaf_fix {
    uint64_t off;
    float lo, hi;
} leaf_fix;

/* What makes two paths the same file, as it is now: a file rewritten since is another. */
typedef struct file_id {
    dev_t dev;
    ino_t ino;
    off_t size;
    long long mtime_ns;
} file_id;

struct gfile; /* an opened file (the cache, below) */

struct nvdb_grid {
    /* the cache: one grid per (file, grid, kind, flags), shared by reference */
    struct nvdb_grid *next;  /* in the list of open grids */
    int refs;                /* holders: nvdb_grid_close drops one */
    file_id id;              /* the file */
    int index;               /* the grid's place among the file's grids */
    int kind, flags;         /* as opened: NVDB_SCALAR / NVDB_VEC3, NVDB_LEVEL_SET_TO_FOG */
    char asked[256];         /* the name it was asked for */
    struct gfile *src;       /* an uncompressed NanoVDB grid: the mapped file it lies in (a reference) */
    mem_account *acct;       /* the memory account that paid for it: grids are shared within one
                                context's account only, so contexts count their own (mem.h) */
    /* facts for haze info */
    int format;              /* NVDB_FMT_* of the file */
    int dups;                /* grids of the file that bear its name (1 when unique) */
    char codec[40];          /* of its blob: "none", "zip", "blosc"; OpenVDB: the file's compression */
    char source_type[64];    /* the value type as the file stores it ("half" for OpenVDB floats saved as halves) */
    int source_class;        /* the grid class as the file says it (PNANOVDB_GRID_CLASS_*; OpenVDB's numbering agrees up to staggered) */
    size_t held_bytes;       /* the grid's bytes (held or mapped) and the load pass's node tables */
    float vmin, vmax;        /* smallest and largest finite active value as stored (vec3: of |v|) */
    char *path;              /* for messages (owned) */
    char name[256];
    size_t reserved; /* bytes of the mapping counted against the memory limit */
    unsigned char *mem;      /* a decompressed or converted grid (owned) */
    pnanovdb_buf_t buf;      /* the grid's bytes, from its header on */
    pnanovdb_grid_type_t type;
    uint32_t cls;
    int vec;                 /* Vec3f / Vec3d */
    int fp_bits;             /* Fp4/8/16: bits per value; FpN: -1; else 0 */
    pnanovdb_root_handle_t root;
    xform to_world, to_index;
    int32_t bb[6];           /* active voxels, index space */
    vec3 ulo, uhi;           /* bb dilated by one voxel, index space: sampling support */
    box3 bounds;             /* grid-world */
    float lo, hi;            /* of the whole grid (widened) */
    vec3 vabs;               /* vec3 grids: per axis the largest |component| of an active value */
    uint64_t active;
    long long nonfinite;
    long long negative;      /* active scalar voxels (and tiles) below 0, read as 0 */
    int widened;
    int nnodes;
    node_info *nodes;        /* sorted by off */
    int nfix;
    leaf_fix *fix;           /* sorted by off */
};

static const char *const type_names[PNANOVDB_GRID_TYPE_END] = {
    "unknown", "float", "double", "int16", "int32", "int64", "vec3f", "vec3d", "mask", "half",
    "uint32", "bool", "rgba8", "fp4", "fp8", "fp16", "fpn", "vec4f", "vec4d", "index"};
static const char *const class_names[PNANOVDB_GRID_CLASS_END] = {
    "unknown", "level set", "fog volume", "staggered", "point index",
    "point data", "topology", "voxel volume", "index"};

static hz_status fail(hz_error *err, hz_status code, const char *path, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* "<path>: <message>" */
static hz_status fail(hz_error *err, hz_status code, const char *path, const char *fmt, ...) {
    char msg[900];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    hz_errorf(err, code, "%s: %s", path, msg);
    return code;
}

static float half_to_float(uint16_t h) {
    uint32_t s = (uint32_t)(h >> 15) << 31, e = (h >> 10) & 31u, m = h & 1023u, bits;
    if (e == 0) {
        float f = ldexpf((float)m, -24);
        return s ? -f : f;
    }
    bits = e == 31 ? (s | 0x7f800000u | (m << 13)) : (s | ((e + 112u) << 23) | (m << 13));
    float f;
    memcpy(&f, &bits, 4);
    return f;
}

/* a value as density reads it: NaN, infinities and negatives are 0 */
static inline float clean(float v) { return v > 0 && v <= FLT_MAX ? v : 0.0f; }

/* a double as the float just above / below it: statistics must not round inwards */
static inline float f_up(double v) {
    float f = (float)v;
    return (double)f < v ? nextafterf(f, INFINITY) : f;
}
static inline float f_down(double v) {
    float f = (float)v;
    return (double)f > v ? nextafterf(f, -INFINITY) : f;
}

static inline pnanovdb_address_t addr(uint64_t off) {
    pnanovdb_address_t a = {off};
    return a;
}

/* ---------------------------------------------------------------- reading values */

/* Scalar value at an address found for ijk at a level (0 leaf .. 3 root tile). */
static inline float scalar_at(const nvdb_grid *g, pnanovdb_address_t a, uint32_t level,
                              const pnanovdb_coord_t *ijk) {
    switch (g->type) {
    case PNANOVDB_GRID_TYPE_FLOAT: return pnanovdb_read_float(g->buf, a);
    case PNANOVDB_GRID_TYPE_DOUBLE: return (float)pnanovdb_read_double(g->buf, a);
    case PNANOVDB_GRID_TYPE_HALF: return half_to_float((uint16_t)pnanovdb_read_half(g->buf, a));
    case PNANOVDB_GRID_TYPE_FP4: return pnanovdb_root_fp4_read_float(g->buf, a, ijk, level);
    case PNANOVDB_GRID_TYPE_FP8: return pnanovdb_root_fp8_read_float(g->buf, a, ijk, level);
    case PNANOVDB_GRID_TYPE_FP16: return pnanovdb_root_fp16_read_float(g->buf, a, ijk, level);
    case PNANOVDB_GRID_TYPE_FPN: return pnanovdb_root_fpn_read_float(g->buf, a, ijk, level);
    default: return 0.0f;
    }
}

static inline vec3 vec_at(const nvdb_grid *g, pnanovdb_address_t a) {
    if (g->type == PNANOVDB_GRID_TYPE_VEC3D)
        return v3((float)pnanovdb_read_double(g->buf, a),
                  (float)pnanovdb_read_double(g->buf, pnanovdb_address_offset(a, 8)),
                  (float)pnanovdb_read_double(g->buf, pnanovdb_address_offset(a, 16)));
    return v3(pnanovdb_read_float(g->buf, a), pnanovdb_read_float(g->buf, pnanovdb_address_offset(a, 4)),
              pnanovdb_read_float(g->buf, pnanovdb_address_offset(a, 8)));
}

/* |v| of a vector voxel or tile, in double so that it cannot overflow on the way; NaN when a
   component is not finite or the length passes FLT_MAX (load counts those as non-finite,
   and sampling reads them as 0) */
static inline float vec_len(vec3 v) {
    if (!(isfinite(v.x) && isfinite(v.y) && isfinite(v.z))) return NAN;
    double l = sqrt((double)v.x * v.x + (double)v.y * v.y + (double)v.z * v.z);
    return l <= FLT_MAX ? (float)l : NAN;
}

static inline vec3 clean_vec(vec3 v) { return isfinite(vec_len(v)) ? v : v3s(0); }

/* Looks ijk up; returns 0 when the voxel is inactive (or beyond every tile), else 1 with
   its address and level. */
static inline int lookup(const nvdb_grid *g, pnanovdb_readaccessor_t *acc, const pnanovdb_coord_t *ijk,
                         pnanovdb_address_t *a, uint32_t *level) {
    *a = pnanovdb_readaccessor_get_value_address_and_level(g->type, g->buf, acc, ijk, level);
    switch (*level) {
    case 0: return pnanovdb_leaf_get_value_mask(g->buf, acc->leaf, pnanovdb_leaf_coord_to_offset(ijk));
    case 1: return pnanovdb_lower_get_value_mask(g->buf, acc->lower, pnanovdb_lower_coord_to_offset(ijk));
    case 2: return pnanovdb_upper_get_value_mask(g->buf, acc->upper, pnanovdb_upper_coord_to_offset(ijk));
    case 3: {
        pnanovdb_root_tile_handle_t t = pnanovdb_root_find_tile(g->type, g->buf, g->root, ijk);
        return !pnanovdb_address_is_null(t.address) && pnanovdb_root_tile_get_state(g->buf, t) != 0;
    }
    default: return 0; /* background */
    }
}

static inline float voxel(const nvdb_grid *g, pnanovdb_readaccessor_t *acc, int i, int j, int k) {
    pnanovdb_coord_t ijk = {i, j, k};
    pnanovdb_address_t a;
    uint32_t level;
    if (!lookup(g, acc, &ijk, &a, &level)) return 0.0f;
    if (g->vec) return clean(vec_len(vec_at(g, a)));
    return clean(scalar_at(g, a, level, &ijk));
}

static inline vec3 voxel_vec(const nvdb_grid *g, pnanovdb_readaccessor_t *acc, int i, int j, int k) {
    pnanovdb_coord_t ijk = {i, j, k};
    pnanovdb_address_t a;
    uint32_t level;
    if (!lookup(g, acc, &ijk, &a, &level)) return v3s(0);
    if (g->vec) return clean_vec(vec_at(g, a));
    return v3(clean(scalar_at(g, a, level, &ijk)), 0, 0);
}

/* The 8 voxels (i..i+1, j..j+1, k..k+1) when they lie in one 8^3 leaf block (i, j, k & 7
   below 7), exactly as voxel() reads each: one lookup through the tree, then the leaf's
   mask bits and values by offset; where the block is a tile of a coarser level (or
   background), every corner reads that same tile. The sampler's common case: it spent
   most of a NanoVDB evaluation in 8 accessor lookups (docs/performance.md, issue 14). */
static inline void stencil_in_leaf(const nvdb_grid *g, pnanovdb_readaccessor_t *acc, int i, int j, int k,
                                   float v[8]) {
    pnanovdb_coord_t ijk = {i, j, k};
    pnanovdb_address_t a;
    uint32_t level;
    int on = lookup(g, acc, &ijk, &a, &level);
    if (level != 0) {
        float x = !on ? 0.0f : (g->vec ? clean(vec_len(vec_at(g, a))) : clean(scalar_at(g, a, level, &ijk)));
        for (int n = 0; n < 8; ++n) v[n] = x;
        return;
    }
    const pnanovdb_leaf_handle_t leaf = acc->leaf;
    const uint32_t n0 = pnanovdb_leaf_coord_to_offset(&ijk);
    for (int n = 0; n < 8; ++n) {
        const int dx = n & 1, dy = n >> 1 & 1, dz = n >> 2;
        const uint32_t off = n0 + (uint32_t)(dx << 6) + (uint32_t)(dy << 3) + (uint32_t)dz; /* x·64 + y·8 + z */
        if (!pnanovdb_leaf_get_value_mask(g->buf, leaf, off)) {
            v[n] = 0.0f;
            continue;
        }
        pnanovdb_coord_t c = {i + dx, j + dy, k + dz};
        pnanovdb_address_t va = pnanovdb_leaf_get_table_address(g->type, g->buf, leaf, off);
        v[n] = g->vec ? clean(vec_len(vec_at(g, va))) : clean(scalar_at(g, va, 0, &c));
    }
}

/* ---------------------------------------------------------------- node statistics */

static double stat_at(const nvdb_grid *g, uint64_t off) {
    if (g->type == PNANOVDB_GRID_TYPE_DOUBLE) return pnanovdb_read_double(g->buf, addr(off));
    if (g->type == PNANOVDB_GRID_TYPE_HALF) return half_to_float((uint16_t)pnanovdb_read_half(g->buf, addr(off)));
    return pnanovdb_read_float(g->buf, addr(off));
}

static int leaf_bits(const nvdb_grid *g, uint64_t off) {
    if (g->fp_bits >= 0) return g->fp_bits;
    uint32_t flags = pnanovdb_read_uint32(g->buf, addr(off + PNANOVDB_LEAF_OFF_BBOX_DIF_AND_FLAGS)) >> 24;
    return 1 << (flags >> 5);
}

/* The leaf's stored min/max as numbers. Quantised (Fp) leaves store their statistics as
   16-bit codes rounded to the nearest step (and their voxels may be dithered), so one
   quantisation step is added each way. */
static void leaf_stored(const nvdb_grid *g, uint64_t off, double *lo, double *hi) {
    uint64_t omin = off + PNANOVDB_GRID_TYPE_GET(g->type, leaf_off_min);
    uint64_t omax = off + PNANOVDB_GRID_TYPE_GET(g->type, leaf_off_max);
    if (g->fp_bits == 0) {
        *lo = stat_at(g, omin);
        *hi = stat_at(g, omax);
        return;
    }
    double minimum = pnanovdb_read_float(g->buf, addr(off + PNANOVDB_LEAF_OFF_VALUE_MASK + 64));
    double quantum = pnanovdb_read_float(g->buf, addr(off + PNANOVDB_LEAF_OFF_VALUE_MASK + 68));
    double cmin = (uint16_t)pnanovdb_read_half(g->buf, addr(omin));
    double cmax = (uint16_t)pnanovdb_read_half(g->buf, addr(omax));
    double top = (double)((1u << leaf_bits(g, off)) - 1u);
    *lo = minimum + quantum * fmax(cmin - 1, 0);
    *hi = minimum + quantum * fmin(cmax + 1, top);
    /* PNanoVDB dequantises in float: allow for its rounding */
    *lo -= fabs(*lo) * 1e-6;
    *hi += fabs(*hi) * 1e-6;
}

static int cmp_node(const void *a, const void *b) {
    uint64_t x = ((const node_info *)a)->off, y = ((const node_info *)b)->off;
    return x < y ? -1 : x > y;
}
static int cmp_fix(const void *a, const void *b) {
    uint64_t x = ((const leaf_fix *)a)->off, y = ((const leaf_fix *)b)->off;
    return x < y ? -1 : x > y;
}

static const node_info *find_node(const nvdb_grid *g, uint64_t off) {
    int a = 0, b = g->nnodes - 1;
    while (a <= b) {
        int m = (a + b) >> 1;
        if (g->nodes[m].off == off) return &g->nodes[m];
        if (g->nodes[m].off < off) a = m + 1; else b = m - 1;
    }
    return NULL;
}

/* Query-time [lo, hi] of a leaf: a load-time fix, or the stored statistics. */
static void leaf_range(const nvdb_grid *g, uint64_t off, float *lo, float *hi) {
    int a = 0, b = g->nfix - 1;
    while (a <= b) {
        int m = (a + b) >> 1;
        if (g->fix[m].off == off) {
            *lo = g->fix[m].lo;
            *hi = g->fix[m].hi;
            return;
        }
        if (g->fix[m].off < off) a = m + 1; else b = m - 1;
    }
    double l, h;
    leaf_stored(g, off, &l, &h);
    *lo = clean(f_down(l));
    *hi = clean(f_up(h));
}

static int leaf_full(const nvdb_grid *g, uint64_t off) {
    for (int w = 0; w < 16; ++w)
        if (pnanovdb_read_uint32(g->buf, addr(off + PNANOVDB_LEAF_OFF_VALUE_MASK + 4u * (uint32_t)w)) != 0xffffffffu)
            return 0;
    return 1;
}

/* ---------------------------------------------------------------- the load-time pass */

/* Running summary of a subtree's active values. */
typedef struct summary {
    float lo, hi;
    int32_t bb[6];
    int full;
    uint64_t active;
} summary;

static void sum_init(summary *s) {
    s->lo = FLT_MAX;
    s->hi = 0;
    s->bb[0] = s->bb[1] = s->bb[2] = INT32_MAX;
    s->bb[3] = s->bb[4] = s->bb[5] = INT32_MIN;
    s->full = 1;
    s->active = 0;
}
static void sum_box(summary *s, int32_t x, int32_t y, int32_t z, int32_t dim) {
    int32_t c[3] = {x, y, z};
    for (int a = 0; a < 3; ++a) {
        if (c[a] < s->bb[a]) s->bb[a] = c[a];
        if (c[a] + (dim - 1) > s->bb[a + 3]) s->bb[a + 3] = c[a] + (dim - 1);
    }
}
static void sum_merge(summary *d, const summary *s) {
    d->lo = fminf(d->lo, s->lo);
    d->hi = fmaxf(d->hi, s->hi);
    for (int a = 0; a < 3; ++a) {
        if (s->bb[a] < d->bb[a]) d->bb[a] = s->bb[a];
        if (s->bb[a + 3] > d->bb[a + 3]) d->bb[a + 3] = s->bb[a + 3];
    }
    d->full &= s->full;
    d->active += s->active;
}

typedef struct scanner {
    nvdb_grid *g;
    hz_error *err;
    hz_status st;
    uint64_t count[3], limit[3]; /* leaf, lower, upper nodes visited and allowed */
    int capnodes, capfix;
} scanner;

static int corrupt(scanner *sc, const char *what, uint64_t off) {
    if (sc->st == HZ_OK)
        sc->st = fail(sc->err, HZ_ERR_INVALID, sc->g->path, "grid \"%s\" is corrupt (%s at byte %llu of the grid)",
                      sc->g->name, what, (unsigned long long)off);
    return 0;
}

static int nomem(scanner *sc) {
    if (sc->st == HZ_OK) sc->st = fail(sc->err, HZ_ERR_NOMEM, sc->g->path, "out of memory reading the grid tree");
    return 0;
}

static int fits(const nvdb_grid *g, uint64_t off, uint64_t size) {
    return off >= PNANOVDB_GRID_SIZE + PNANOVDB_TREE_SIZE && off < g->buf.size && g->buf.size - off >= size;
}

static int push_fix(scanner *sc, uint64_t off, float lo, float hi) {
    nvdb_grid *g = sc->g;
    if (g->nfix == sc->capfix) {
        int cap = sc->capfix ? 2 * sc->capfix : 64;
        leaf_fix *p = mem_realloc(g->fix, (size_t)cap * sizeof *p);
        if (!p) return nomem(sc);
        g->fix = p;
        sc->capfix = cap;
    }
    g->fix[g->nfix++] = (leaf_fix){off, lo, hi};
    return 1;
}

static int push_node(scanner *sc, uint64_t off, const summary *s) {
    nvdb_grid *g = sc->g;
    if (g->nnodes == sc->capnodes) {
        int cap = sc->capnodes ? 2 * sc->capnodes : 16;
        node_info *p = mem_realloc(g->nodes, (size_t)cap * sizeof *p);
        if (!p) return nomem(sc);
        g->nodes = p;
        sc->capnodes = cap;
    }
    node_info *n = &g->nodes[g->nnodes++];
    n->off = off;
    memcpy(n->bb, s->bb, sizeof n->bb);
    n->lo = s->active ? s->lo : 0;
    n->hi = s->hi;
    n->full = s->full;
    return 1;
}

/* Widens a summary by a node's stored min/max where they are usable, and counts a node
   whose statistics failed to bound its values. */
static void widen(nvdb_grid *g, summary *s, double slo, double shi) {
    if (!s->active) {
        s->lo = s->hi = 0;
        return;
    }
    int usable = isfinite(slo) && isfinite(shi);
    if (!usable || slo > s->lo || shi < s->hi) ++g->widened;
    if (usable) {
        s->lo = fminf(s->lo, clean(f_down(slo)));
        s->hi = fmaxf(s->hi, clean(f_up(shi)));
    }
}

/* A tile's value as density reads it; *bad is 1 when it is NaN or infinite, 2 when it is
   a negative number. */
static float tile_read(const nvdb_grid *g, uint64_t off, int *bad) {
    pnanovdb_coord_t any = {0, 0, 0};
    if (g->vec) {
        float l = vec_len(vec_at(g, addr(off)));
        if (!isfinite(l)) { *bad = 1; return 0; }
        return l;
    }
    float v = scalar_at(g, addr(off), 1, &any);
    if (!isfinite(v)) { *bad = 1; return 0; }
    if (v < 0) *bad = 2;
    return clean(v);
}

/* per axis max of |x| into g->vabs (vec3 grids, finite values: velocity bounds) */
static void vabs_add(nvdb_grid *g, vec3 x) {
    g->vabs = v3_max(g->vabs, v3(fabsf(x.x), fabsf(x.y), fabsf(x.z)));
}

static float tile_value(nvdb_grid *g, uint64_t off) {
    int bad = 0;
    float v = tile_read(g, off, &bad);
    g->nonfinite += bad == 1;
    g->negative += bad == 2;
    if (bad != 1) {
        pnanovdb_coord_t any = {0, 0, 0};
        float raw = g->vec ? v : scalar_at(g, addr(off), 1, &any);
        g->vmin = fminf(g->vmin, raw);
        g->vmax = fmaxf(g->vmax, raw);
    }
    if (g->vec && !bad) vabs_add(g, vec_at(g, addr(off)));
    return v;
}

static float tile_query(const nvdb_grid *g, uint64_t off) {
    int bad = 0;
    return tile_read(g, off, &bad);
}

static int scan_leaf(scanner *sc, uint64_t off, int32_t ox, int32_t oy, int32_t oz, summary *parent) {
    nvdb_grid *g = sc->g;
    if (++sc->count[0] > sc->limit[0]) return corrupt(sc, "more leaf nodes than the tree header counts", off);
    uint64_t size = PNANOVDB_GRID_TYPE_GET(g->type, leaf_size);
    if (g->fp_bits) {
        if (!fits(g, off, 96)) return corrupt(sc, "a leaf node beyond the grid", off);
        int bits = leaf_bits(g, off);
        if (bits > 16) return corrupt(sc, "a leaf node of more than 16 bits a value", off);
        size = 96 + 64 * (uint64_t)bits;
    }
    if (!fits(g, off, size)) return corrupt(sc, "a leaf node beyond the grid", off);
    uint64_t table = off + PNANOVDB_GRID_TYPE_GET(g->type, leaf_off_table);
    uint32_t stride = PNANOVDB_GRID_TYPE_GET(g->type, value_stride_bits) / 8;
    summary s;
    sum_init(&s);
    for (uint32_t w = 0; w < 16; ++w) {
        uint32_t mask = pnanovdb_read_uint32(g->buf, addr(off + PNANOVDB_LEAF_OFF_VALUE_MASK + 4u * w));
        if (mask != 0xffffffffu) s.full = 0;
        for (uint32_t b = 0; mask && b < 32; ++b) {
            if (!(mask >> b & 1u)) continue;
            uint32_t n = w * 32 + b;
            pnanovdb_coord_t ijk = {ox + (int32_t)(n >> 6), oy + (int32_t)(n >> 3 & 7u), oz + (int32_t)(n & 7u)};
            float v;
            if (g->vec) {
                vec3 x = vec_at(g, addr(table + (uint64_t)stride * n));
                v = vec_len(x);
                if (v == v) vabs_add(g, x);
            } else {
                v = scalar_at(g, g->fp_bits ? addr(table) : addr(table + (uint64_t)stride * n), 0, &ijk);
            }
            if (!isfinite(v)) {
                ++g->nonfinite;
                v = 0;
            } else {
                g->vmin = fminf(g->vmin, v);
                g->vmax = fmaxf(g->vmax, v);
            }
            g->negative += v < 0;
            v = clean(v);
            s.lo = fminf(s.lo, v);
            s.hi = fmaxf(s.hi, v);
            sum_box(&s, ijk.x, ijk.y, ijk.z, 1);
            ++s.active;
        }
    }
    if (g->vec) {
        /* NanoVDB's vector statistics are not bounds of the length: keep our own */
        if (!s.active) s.lo = s.hi = 0;
        if (!push_fix(sc, off, s.lo, s.hi)) return 0;
    } else {
        double slo, shi;
        leaf_stored(g, off, &slo, &shi);
        int usable = isfinite(slo) && isfinite(shi);
        if (!s.active) {
            s.lo = s.hi = 0;
            if (!usable || clean((float)shi) > 0) /* an empty leaf reads 0 whatever it claims */
                if (!push_fix(sc, off, 0, 0)) return 0;
        } else if (!usable || slo > s.lo || shi < s.hi) {
            ++g->widened;
            if (usable) {
                s.lo = fminf(s.lo, clean(f_down(slo)));
                s.hi = fmaxf(s.hi, clean(f_up(shi)));
            }
            if (!push_fix(sc, off, s.lo, s.hi)) return 0;
        } else {
            s.lo = clean(f_down(slo)); /* what leaf_range will answer */
            s.hi = clean(f_up(shi));
        }
    }
    sum_merge(parent, &s);
    return 1;
}

static int scan_lower(scanner *sc, uint64_t off, int32_t ox, int32_t oy, int32_t oz, summary *parent) {
    nvdb_grid *g = sc->g;
    if (++sc->count[1] > sc->limit[1]) return corrupt(sc, "more lower nodes than the tree header counts", off);
    if (!fits(g, off, PNANOVDB_GRID_TYPE_GET(g->type, lower_size))) return corrupt(sc, "a lower node beyond the grid", off);
    pnanovdb_lower_handle_t node = {addr(off)};
    summary s;
    sum_init(&s);
    for (uint32_t n = 0; n < PNANOVDB_LOWER_TABLE_COUNT; ++n) {
        int32_t cx = ox + (int32_t)(n >> 8) * 8, cy = oy + (int32_t)(n >> 4 & 15u) * 8, cz = oz + (int32_t)(n & 15u) * 8;
        if (pnanovdb_lower_get_child_mask(g->buf, node, n)) {
            uint64_t child = off + (uint64_t)pnanovdb_lower_get_table_child(g->type, g->buf, node, n);
            if (!scan_leaf(sc, child, cx, cy, cz, &s)) return 0;
        } else if (pnanovdb_lower_get_value_mask(g->buf, node, n)) {
            float v = tile_value(g, pnanovdb_lower_get_table_address(g->type, g->buf, node, n).byte_offset);
            s.lo = fminf(s.lo, v);
            s.hi = fmaxf(s.hi, v);
            sum_box(&s, cx, cy, cz, 8);
            s.active += 512;
        } else {
            s.full = 0;
        }
    }
    if (!g->vec)
        widen(g, &s, stat_at(g, off + PNANOVDB_GRID_TYPE_GET(g->type, lower_off_min)),
              stat_at(g, off + PNANOVDB_GRID_TYPE_GET(g->type, lower_off_max)));
    else if (!s.active)
        s.lo = s.hi = 0;
    if (!push_node(sc, off, &s)) return 0;
    sum_merge(parent, &s);
    return 1;
}

static int scan_upper(scanner *sc, uint64_t off, int32_t ox, int32_t oy, int32_t oz, summary *parent) {
    nvdb_grid *g = sc->g;
    if (++sc->count[2] > sc->limit[2]) return corrupt(sc, "more upper nodes than the tree header counts", off);
    if (!fits(g, off, PNANOVDB_GRID_TYPE_GET(g->type, upper_size))) return corrupt(sc, "an upper node beyond the grid", off);
    pnanovdb_upper_handle_t node = {addr(off)};
    summary s;
    sum_init(&s);
    for (uint32_t n = 0; n < PNANOVDB_UPPER_TABLE_COUNT; ++n) {
        int32_t cx = ox + (int32_t)(n >> 10) * 128, cy = oy + (int32_t)(n >> 5 & 31u) * 128,
                cz = oz + (int32_t)(n & 31u) * 128;
        if (pnanovdb_upper_get_child_mask(g->buf, node, n)) {
            uint64_t child = off + (uint64_t)pnanovdb_upper_get_table_child(g->type, g->buf, node, n);
            if (!scan_lower(sc, child, cx, cy, cz, &s)) return 0;
        } else if (pnanovdb_upper_get_value_mask(g->buf, node, n)) {
            float v = tile_value(g, pnanovdb_upper_get_table_address(g->type, g->buf, node, n).byte_offset);
            s.lo = fminf(s.lo, v);
            s.hi = fmaxf(s.hi, v);
            sum_box(&s, cx, cy, cz, 128);
            s.active += 128u * 128u * 128u;
        } else {
            s.full = 0;
        }
    }
    if (!g->vec)
        widen(g, &s, stat_at(g, off + PNANOVDB_GRID_TYPE_GET(g->type, upper_off_min)),
              stat_at(g, off + PNANOVDB_GRID_TYPE_GET(g->type, upper_off_max)));
    else if (!s.active)
        s.lo = s.hi = 0;
    if (!push_node(sc, off, &s)) return 0;
    sum_merge(parent, &s);
    return 1;
}

/* origin of a root tile from its key (PNanoVDB's pnanovdb_coord_to_key, inverted) */
static void key_origin(uint64_t key, int32_t o[3]) {
    o[0] = (int32_t)(uint32_t)(((key >> 42) & 0x1fffffu) << 12);
    o[1] = (int32_t)(uint32_t)(((key >> 21) & 0x1fffffu) << 12);
    o[2] = (int32_t)(uint32_t)((key & 0x1fffffu) << 12);
}

/* Validates the tree, counts non-finite values, summarises every internal node. */
static hz_status scan_tree(nvdb_grid *g, hz_error *err) {
    scanner sc = {g, err, HZ_OK, {0, 0, 0}, {0, 0, 0}, 0, 0};
    g->vmin = FLT_MAX;
    g->vmax = -FLT_MAX;
    pnanovdb_grid_handle_t grid = {addr(0)};
    pnanovdb_tree_handle_t tree = pnanovdb_grid_get_tree(g->buf, grid);
    sc.limit[0] = pnanovdb_tree_get_node_count_leaf(g->buf, tree);
    sc.limit[1] = pnanovdb_tree_get_node_count_lower(g->buf, tree);
    sc.limit[2] = pnanovdb_tree_get_node_count_upper(g->buf, tree);
    if (sc.limit[0] > g->buf.size / 96 || sc.limit[1] > g->buf.size / PNANOVDB_GRID_TYPE_GET(g->type, lower_size) ||
        sc.limit[2] > g->buf.size / PNANOVDB_GRID_TYPE_GET(g->type, upper_size)) {
        corrupt(&sc, "node counts larger than the grid", PNANOVDB_GRID_SIZE);
        return sc.st;
    }
    uint64_t root_off = PNANOVDB_GRID_SIZE + pnanovdb_tree_get_node_offset_root(g->buf, tree);
    uint64_t rsize = PNANOVDB_GRID_TYPE_GET(g->type, root_size), tsize = PNANOVDB_GRID_TYPE_GET(g->type, root_tile_size);
    if (!fits(g, root_off, rsize)) {
        corrupt(&sc, "a root node beyond the grid", root_off);
        return sc.st;
    }
    g->root.address = addr(root_off);
    uint32_t tiles = pnanovdb_root_get_tile_count(g->buf, g->root);
    if ((g->buf.size - root_off - rsize) / tsize < tiles) {
        corrupt(&sc, "a root table beyond the grid", root_off);
        return sc.st;
    }
    summary s;
    sum_init(&s);
    for (uint32_t t = 0; t < tiles && sc.st == HZ_OK; ++t) {
        pnanovdb_root_tile_handle_t tile = pnanovdb_root_get_tile(g->type, g->root, t);
        int32_t o[3];
        uint64_t key = pnanovdb_root_tile_get_key(g->buf, tile);
        key_origin(key, o);
        /* lookups match the whole key: one with bits no block's origin sets is never found,
           so its tile would count here (bounds, range) but never be read */
        pnanovdb_coord_t oc = {o[0], o[1], o[2]};
        if (pnanovdb_coord_to_key(&oc) != key) {
            corrupt(&sc, "a root tile key that names no block", tile.address.byte_offset);
            break;
        }
        int64_t child = pnanovdb_root_tile_get_child(g->buf, tile);
        if (child != 0) {
            scan_upper(&sc, root_off + (uint64_t)child, o[0], o[1], o[2], &s);
        } else if (pnanovdb_root_tile_get_state(g->buf, tile)) {
            float v = tile_value(g, pnanovdb_root_tile_get_value_address(g->type, g->buf, tile).byte_offset);
            s.lo = fminf(s.lo, v);
            s.hi = fmaxf(s.hi, v);
            sum_box(&s, o[0], o[1], o[2], 4096);
            s.active += (uint64_t)4096 * 4096 * 4096;
        }
    }
    if (sc.st != HZ_OK) return sc.st;
    if (g->nnodes) qsort(g->nodes, (size_t)g->nnodes, sizeof *g->nodes, cmp_node);
    if (g->nfix) qsort(g->fix, (size_t)g->nfix, sizeof *g->fix, cmp_fix);
    for (int i = 1; i < g->nnodes; ++i)
        if (g->nodes[i].off == g->nodes[i - 1].off) {
            corrupt(&sc, "a node shared by two parents", g->nodes[i].off);
            return sc.st;
        }
    g->active = s.active;
    if (g->vmin > g->vmax) g->vmin = g->vmax = 0; /* no finite active value */
    g->lo = s.active ? s.lo : 0;
    g->hi = s.hi;
    memcpy(g->bb, s.bb, sizeof g->bb);
    return HZ_OK;
}

/* ---------------------------------------------------------------- range queries */

typedef struct query {
    int32_t lo[3], hi[3]; /* voxels, inclusive, index space */
    float vlo, vhi;
    float cap;            /* the grid's max: once reached with vlo == 0 nothing can change */
} query;

static inline int q_done(const query *q) { return q->vlo == 0 && q->vhi >= q->cap; }

static inline void q_add(query *q, float lo, float hi) {
    q->vlo = lo < q->vlo ? lo : q->vlo;
    q->vhi = hi > q->vhi ? hi : q->vhi;
}

/* the query holds every active voxel of the box bb */
static inline int q_holds(const query *q, const int32_t bb[6]) {
    return q->lo[0] <= bb[0] && q->lo[1] <= bb[1] && q->lo[2] <= bb[2] && bb[3] <= q->hi[0] && bb[4] <= q->hi[1] &&
           bb[5] <= q->hi[2];
}
static inline int q_misses(const query *q, const int32_t bb[6]) {
    return bb[0] > q->hi[0] || bb[1] > q->hi[1] || bb[2] > q->hi[2] || bb[3] < q->lo[0] || bb[4] < q->lo[1] ||
           bb[5] < q->lo[2];
}

/* node slot range [s0, s1] per axis of a node at origin o with 2^log2 slots of 2^shift voxels */
static void q_slots(const query *q, const int32_t o[3], int shift, int count, int s0[3], int s1[3]) {
    for (int a = 0; a < 3; ++a) {
        int64_t lo = (int64_t)q->lo[a] - o[a], hi = (int64_t)q->hi[a] - o[a];
        s0[a] = lo < 0 ? 0 : (int)(lo >> shift);
        s1[a] = hi >= ((int64_t)count << shift) ? count - 1 : (int)(hi >> shift);
    }
}

/* Value of voxel n of the leaf at off, as sampling reads it. */
static float leaf_voxel(const nvdb_grid *g, uint64_t off, uint32_t n) {
    if (!pnanovdb_leaf_get_value_mask(g->buf, (pnanovdb_leaf_handle_t){addr(off)}, n)) return 0.0f;
    uint64_t table = off + PNANOVDB_GRID_TYPE_GET(g->type, leaf_off_table);
    if (g->vec) return clean(vec_len(vec_at(g, addr(table + (uint64_t)PNANOVDB_GRID_TYPE_GET(g->type, value_stride_bits) / 8 * n))));
    if (g->fp_bits) {
        pnanovdb_coord_t ijk = {(int32_t)(n >> 6), (int32_t)(n >> 3 & 7u), (int32_t)(n & 7u)};
        return clean(scalar_at(g, addr(table), 0, &ijk));
    }
    return clean(scalar_at(g, addr(table + (uint64_t)PNANOVDB_GRID_TYPE_GET(g->type, value_stride_bits) / 8 * n), 0, NULL));
}

/* Most voxels a leaf query reads one by one; beyond, the leaf's statistics answer. Small
   boxes are what the octree's deep nodes ask, and there a bound on the whole leaf (8^3
   voxels) would stop (max - min) · diag from shrinking with the node, so the octree would
   split to its depth limit wherever the leaf varies. */
#define LEAF_VOXELS_READ 64

static void range_leaf(const nvdb_grid *g, query *q, uint64_t off, const int32_t o[3]) {
    int32_t a0[3], a1[3];
    int64_t n = 1;
    int inside = 1;
    for (int a = 0; a < 3; ++a) {
        a0[a] = q->lo[a] > o[a] ? q->lo[a] - o[a] : 0;
        a1[a] = q->hi[a] < o[a] + 7 ? q->hi[a] - o[a] : 7;
        inside &= a0[a] == 0 && a1[a] == 7;
        n *= a1[a] - a0[a] + 1;
    }
    if (!inside && n <= LEAF_VOXELS_READ) {
        for (int32_t x = a0[0]; x <= a1[0]; ++x)
            for (int32_t y = a0[1]; y <= a1[1]; ++y)
                for (int32_t z = a0[2]; z <= a1[2]; ++z) {
                    float v = leaf_voxel(g, off, (uint32_t)(x << 6 | y << 3 | z));
                    q_add(q, v, v);
                }
        return;
    }
    float lo, hi;
    leaf_range(g, off, &lo, &hi);
    q_add(q, leaf_full(g, off) ? lo : 0, hi);
}

/* common part of lower and upper nodes; returns 1 when the node's summary answered */
static int range_summary(const nvdb_grid *g, query *q, uint64_t off) {
    const node_info *ni = find_node(g, off);
    if (!ni) { /* cannot happen after the load pass; stay conservative */
        q_add(q, 0, g->hi);
        return 1;
    }
    if (ni->bb[0] > ni->bb[3] || q_misses(q, ni->bb)) {
        q->vlo = 0; /* no active voxel of this node in the box */
        return 1;
    }
    if (q_holds(q, ni->bb)) {
        q_add(q, ni->full ? ni->lo : 0, ni->hi);
        return 1;
    }
    return 0;
}

static void range_lower(const nvdb_grid *g, query *q, uint64_t off, const int32_t o[3]) {
    if (range_summary(g, q, off)) return;
    pnanovdb_lower_handle_t node = {addr(off)};
    int s0[3], s1[3];
    q_slots(q, o, 3, 16, s0, s1);
    for (int x = s0[0]; x <= s1[0]; ++x)
        for (int y = s0[1]; y <= s1[1]; ++y)
            for (int z = s0[2]; z <= s1[2]; ++z) {
                uint32_t n = (uint32_t)(x << 8 | y << 4 | z);
                if (pnanovdb_lower_get_child_mask(g->buf, node, n)) {
                    int32_t co[3] = {o[0] + x * 8, o[1] + y * 8, o[2] + z * 8};
                    range_leaf(g, q, off + (uint64_t)pnanovdb_lower_get_table_child(g->type, g->buf, node, n), co);
                } else if (pnanovdb_lower_get_value_mask(g->buf, node, n)) {
                    float v = tile_query(g, pnanovdb_lower_get_table_address(g->type, g->buf, node, n).byte_offset);
                    q_add(q, v, v);
                } else {
                    q->vlo = 0;
                }
                if (q_done(q)) return;
            }
}

static void range_upper(const nvdb_grid *g, query *q, uint64_t off, const int32_t o[3]) {
    if (range_summary(g, q, off)) return;
    pnanovdb_upper_handle_t node = {addr(off)};
    int s0[3], s1[3];
    q_slots(q, o, 7, 32, s0, s1);
    for (int x = s0[0]; x <= s1[0]; ++x)
        for (int y = s0[1]; y <= s1[1]; ++y)
            for (int z = s0[2]; z <= s1[2]; ++z) {
                uint32_t n = (uint32_t)(x << 10 | y << 5 | z);
                if (pnanovdb_upper_get_child_mask(g->buf, node, n)) {
                    int32_t co[3] = {o[0] + x * 128, o[1] + y * 128, o[2] + z * 128};
                    range_lower(g, q, off + (uint64_t)pnanovdb_upper_get_table_child(g->type, g->buf, node, n), co);
                } else if (pnanovdb_upper_get_value_mask(g->buf, node, n)) {
                    float v = tile_query(g, pnanovdb_upper_get_table_address(g->type, g->buf, node, n).byte_offset);
                    q_add(q, v, v);
                } else {
                    q->vlo = 0;
                }
                if (q_done(q)) return;
            }
}

static void range_root(const nvdb_grid *g, query *q) {
    uint32_t tiles = pnanovdb_root_get_tile_count(g->buf, g->root);
    double qvol = 1, covered = 0;
    for (int a = 0; a < 3; ++a) qvol *= (double)q->hi[a] - q->lo[a] + 1;
    for (uint32_t t = 0; t < tiles && !q_done(q); ++t) {
        pnanovdb_root_tile_handle_t tile = pnanovdb_root_get_tile(g->type, g->root, t);
        int32_t o[3];
        key_origin(pnanovdb_root_tile_get_key(g->buf, tile), o);
        double part = 1;
        for (int a = 0; a < 3; ++a) {
            double lo = fmax(q->lo[a], o[a]), hi = fmin(q->hi[a], (double)o[a] + 4095);
            part *= hi >= lo ? hi - lo + 1 : 0;
        }
        if (part == 0) continue;
        covered += part;
        int64_t child = pnanovdb_root_tile_get_child(g->buf, tile);
        if (child != 0) {
            range_upper(g, q, g->root.address.byte_offset + (uint64_t)child, o);
        } else if (pnanovdb_root_tile_get_state(g->buf, tile)) {
            float v = tile_query(g, pnanovdb_root_tile_get_value_address(g->type, g->buf, tile).byte_offset);
            q_add(q, v, v);
        } else {
            q->vlo = 0;
        }
    }
    if (covered < qvol) q->vlo = 0; /* part of the box lies beyond every tile */
}

void nvdb_grid_range(const nvdb_grid *g, box3 b, float *lo, float *hi) {
    *lo = *hi = 0;
    if (!g || g->active == 0 || box_is_empty(b)) return;
    /* the index-space AABB of b: centre and half extent through the affine map */
    const float *m = g->to_index.m;
    vec3 c = box_center(b), e = v3_scale(box_size(b), 0.5f);
    box3 ib;
    float cc[3], ee[3];
    for (int r = 0; r < 3; ++r) {
        cc[r] = m[4 * r] * c.x + m[4 * r + 1] * c.y + m[4 * r + 2] * c.z + m[4 * r + 3];
        ee[r] = fabsf(m[4 * r]) * e.x + fabsf(m[4 * r + 1]) * e.y + fabsf(m[4 * r + 2]) * e.z;
    }
    ib.lo = v3(cc[0] - ee[0], cc[1] - ee[1], cc[2] - ee[2]);
    ib.hi = v3(cc[0] + ee[0], cc[1] + ee[1], cc[2] + ee[2]);
    query q;
    int outside = 0;
    float l[3] = {ib.lo.x, ib.lo.y, ib.lo.z}, h[3] = {ib.hi.x, ib.hi.y, ib.hi.z};
    for (int a = 0; a < 3; ++a) {
        if (!(l[a] <= h[a])) { /* NaN box: claim everything */
            *lo = 0;
            *hi = g->hi;
            return;
        }
        /* a point's lookup uses floor(u) and floor(u) + 1; the margin covers the rounding
           between this box's transform and the sampler's */
        double margin = 1e-3 + 1e-6 * fmax(fabs(l[a]), fabs(h[a]));
        double v0 = floor((double)l[a] - margin), v1 = floor((double)h[a] + margin) + 1;
        if (v0 < g->bb[a]) { v0 = g->bb[a]; outside = 1; }
        if (v1 > g->bb[a + 3]) { v1 = g->bb[a + 3]; outside = 1; }
        if (v0 > v1) return; /* no active voxel reaches the box */
        q.lo[a] = (int32_t)v0;
        q.hi[a] = (int32_t)v1;
    }
    q.vlo = FLT_MAX;
    q.vhi = 0;
    q.cap = g->hi;
    if (outside) q.vlo = 0;
    range_root(g, &q);
    *lo = q.vlo == FLT_MAX ? 0 : q.vlo;
    *hi = q.vhi;
}

/* ---------------------------------------------------------------- sampling */

float nvdb_grid_sample(const nvdb_grid *g, vec3 p) {
    if (!g) return 0.0f;
    vec3 u = xf_point(&g->to_index, p);
    if (!(u.x > g->ulo.x && u.y > g->ulo.y && u.z > g->ulo.z && u.x < g->uhi.x && u.y < g->uhi.y && u.z < g->uhi.z))
        return 0.0f;
    float fx = floorf(u.x), fy = floorf(u.y), fz = floorf(u.z);
    int i = (int)fx, j = (int)fy, k = (int)fz;
    float a = u.x - fx, b = u.y - fy, c = u.z - fz;
    pnanovdb_readaccessor_t acc;
    pnanovdb_readaccessor_init(&acc, g->root);
    float v[8];
    if ((i & 7) != 7 && (j & 7) != 7 && (k & 7) != 7) {
        stencil_in_leaf(g, &acc, i, j, k, v);
    } else {
        for (int n = 0; n < 8; ++n) v[n] = voxel(g, &acc, i + (n & 1), j + (n >> 1 & 1), k + (n >> 2));
    }
    float r = trilinear(v, a, b, c);
    /* a convex combination: clamp the float rounding back inside the corners' range, which
       is what range() bounds (the values are clean: finite, >= 0, so plain compares are
       fminf's and fmaxf's, without their calls) */
    float mn = v[0], mx = v[0];
    for (int n = 1; n < 8; ++n) {
        mn = v[n] < mn ? v[n] : mn;
        mx = v[n] > mx ? v[n] : mx;
    }
    return r < mn ? mn : (r > mx ? mx : r);
}

vec3 nvdb_grid_sample_vec3(const nvdb_grid *g, vec3 p) {
    if (!g) return v3s(0);
    vec3 u = xf_point(&g->to_index, p);
    if (!(u.x > g->ulo.x && u.y > g->ulo.y && u.z > g->ulo.z && u.x < g->uhi.x && u.y < g->uhi.y && u.z < g->uhi.z))
        return v3s(0);
    float fx = floorf(u.x), fy = floorf(u.y), fz = floorf(u.z);
    int i = (int)fx, j = (int)fy, k = (int)fz;
    float a = u.x - fx, b = u.y - fy, c = u.z - fz;
    pnanovdb_readaccessor_t acc;
    pnanovdb_readaccessor_init(&acc, g->root);
    vec3 r = v3s(0);
    for (int n = 0; n < 8; ++n) {
        r = v3_madd(r, voxel_vec(g, &acc, i + (n & 1), j + (n >> 1 & 1), k + (n >> 2)), trilinear_weight(n, a, b, c));
    }
    return r;
}

float nvdb_grid_voxel(const nvdb_grid *g, int i, int j, int k) {
    if (!g) return 0.0f;
    pnanovdb_readaccessor_t acc;
    pnanovdb_readaccessor_init(&acc, g->root);
    return voxel(g, &acc, i, j, k);
}

/* ---------------------------------------------------------------- files */

/* One grid a file declares. */
typedef struct entry {
    const char *name;   /* NUL-terminated, inside the mapped file */
    int codec;          /* 0 none, 1 zip, 2 blosc */
    uint64_t blob;      /* byte offset of its (compressed) bytes */
    uint64_t blob_size;
    uint64_t grid_size; /* bytes once decompressed */
} entry;

#define MAGIC_STEM 0x004244566f6e614eull /* "NanoVDB" and a digit as the 8th byte */

static uint64_t rd64(const unsigned char *p) {
    uint64_t v;
    memcpy(&v, p, 8);
    return v;
}
static uint32_t rd32(const unsigned char *p) {
    uint32_t v;
    memcpy(&v, p, 4);
    return v;
}
static uint16_t rd16(const unsigned char *p) {
    uint16_t v;
    memcpy(&v, p, 2);
    return v;
}

/* the 8th byte of a NanoVDB magic, or 0 when the 7 bytes before it do not spell NanoVDB */
static int magic_digit(uint64_t magic) {
    return (magic & 0x00ffffffffffffffull) == MAGIC_STEM ? (int)(magic >> 56) : 0;
}

static void describe_magic(const unsigned char *p, size_t n, char out[40]) {
    size_t k = 0;
    for (size_t i = 0; i < n && i < 8; ++i) {
        unsigned c = p[i];
        if (c >= 32 && c < 127 && c != '"' && c != '\\') out[k++] = (char)c;
        else k += (size_t)snprintf(out + k, 5, "\\x%02x", c);
    }
    out[k] = 0;
}

typedef struct file_list {
    entry *e;
    int n, cap;
} file_list;

static int list_push(file_list *l, entry e) {
    if (l->n == l->cap) {
        int cap = l->cap ? 2 * l->cap : 8;
        entry *p = mem_realloc(l->e, (size_t)cap * sizeof *p);
        if (!p) return 0;
        l->e = p;
        l->cap = cap;
    }
    l->e[l->n++] = e;
    return 1;
}

static int version_ok(uint32_t v) { return pnanovdb_version_get_major(v) == PNANOVDB_MAJOR_VERSION_NUMBER; }

static hz_status bad_version(hz_error *err, const char *path, uint32_t v, const char *where) {
    return fail(err, HZ_ERR_INVALID, path, "%sunknown NanoVDB version %u.%u.%u (this reader takes %u.x)", where,
                pnanovdb_version_get_major(v), pnanovdb_version_get_minor(v), pnanovdb_version_get_patch(v),
                PNANOVDB_MAJOR_VERSION_NUMBER);
}

/* A raw grid buffer (no segment headers): grids back to back, each with its own header. */
static hz_status list_raw(const unsigned char *d, uint64_t size, const char *path, file_list *l, hz_error *err) {
    uint64_t off = 0;
    while (off < size) {
        if (size - off < PNANOVDB_GRID_SIZE + PNANOVDB_TREE_SIZE)
            return fail(err, HZ_ERR_INVALID, path, "truncated: a grid header at byte %llu needs %d bytes, %llu remain",
                        (unsigned long long)off, PNANOVDB_GRID_SIZE + PNANOVDB_TREE_SIZE,
                        (unsigned long long)(size - off));
        int digit = magic_digit(rd64(d + off));
        if (digit != '0' && digit != '1') {
            char m[40];
            describe_magic(d + off, 8, m);
            return fail(err, HZ_ERR_INVALID, path, "bad grid magic \"%s\" at byte %llu", m, (unsigned long long)off);
        }
        uint32_t v = rd32(d + off + PNANOVDB_GRID_OFF_VERSION);
        if (!version_ok(v)) return bad_version(err, path, v, "");
        uint64_t gs = rd64(d + off + PNANOVDB_GRID_OFF_GRID_SIZE);
        if (gs < PNANOVDB_GRID_SIZE + PNANOVDB_TREE_SIZE || gs > size - off)
            return fail(err, HZ_ERR_INVALID, path, "truncated: the grid at byte %llu needs %llu bytes, %llu remain",
                        (unsigned long long)off, (unsigned long long)gs, (unsigned long long)(size - off));
        const unsigned char *name = d + off + PNANOVDB_GRID_OFF_GRID_NAME;
        if (!memchr(name, 0, 256))
            return fail(err, HZ_ERR_INVALID, path, "corrupt grid header at byte %llu (name without an end)",
                        (unsigned long long)off);
        entry e = {(const char *)name, 0, off, gs, gs};
        if (!list_push(l, e)) return fail(err, HZ_ERR_NOMEM, path, "out of memory listing grids");
        off += gs;
    }
    return HZ_OK;
}

/* Segments: 16-byte header, per grid 176 bytes of metadata and its name, then the blobs. */
static hz_status list_segments(const unsigned char *d, uint64_t size, const char *path, file_list *l,
                               hz_error *err) {
    uint64_t off = 0;
    int seg = 0;
    while (off < size) {
        char where[64] = "";
        if (seg) snprintf(where, sizeof where, "segment %d at byte %llu: ", seg + 1, (unsigned long long)off);
        if (size - off < 16)
            return fail(err, HZ_ERR_INVALID, path, "truncated: %sa segment header needs 16 bytes, %llu remain", where,
                        (unsigned long long)(size - off));
        int digit = magic_digit(rd64(d + off));
        if (digit != '0' && digit != '2') {
            char m[40];
            describe_magic(d + off, 8, m);
            if (seg) return fail(err, HZ_ERR_INVALID, path, "%sbad magic \"%s\"", where, m);
            return fail(err, HZ_ERR_INVALID, path, "not a NanoVDB file (magic \"%s\")", m);
        }
        uint32_t v = rd32(d + off + 8);
        if (!version_ok(v)) return bad_version(err, path, v, where);
        unsigned count = rd16(d + off + 12), codec = rd16(d + off + 14);
        if (codec > 2) return fail(err, HZ_ERR_INVALID, path, "%sunknown codec %u (expected 0 none, 1 zip, 2 blosc)", where, codec);
        uint64_t p = off + 16, blobs = 0;
        int first = l->n;
        for (unsigned i = 0; i < count; ++i) {
            if (size - p < 176)
                return fail(err, HZ_ERR_INVALID, path, "truncated: %sthe metadata of grid %u needs 176 bytes, %llu remain",
                            where, i + 1, (unsigned long long)(size - p));
            const unsigned char *m = d + p;
            uint64_t gsize = rd64(m), fsize = rd64(m + 8);
            uint32_t nsize = rd32(m + 136);
            if (nsize == 0 || nsize > size - p - 176)
                return fail(err, HZ_ERR_INVALID, path, "truncated: %sthe name of grid %u needs %u bytes, %llu remain",
                            where, i + 1, nsize, (unsigned long long)(size - p - 176));
            const char *name = (const char *)(m + 176);
            if (!memchr(name, 0, nsize))
                return fail(err, HZ_ERR_INVALID, path, "%scorrupt metadata (the name of grid %u has no end)", where, i + 1);
            if (fsize > size || blobs > size) /* summed below; keeps the sum from wrapping */
                return fail(err, HZ_ERR_INVALID, path, "truncated: %sgrid \"%s\" needs %llu bytes, the file has %llu",
                            where, name, (unsigned long long)fsize, (unsigned long long)size);
            entry e = {name, (int)codec, blobs, fsize, gsize};
            if (!list_push(l, e)) return fail(err, HZ_ERR_NOMEM, path, "out of memory listing grids");
            blobs += fsize;
            p += 176 + nsize;
        }
        if (blobs > size - p)
            return fail(err, HZ_ERR_INVALID, path, "truncated: %sthe grids need %llu bytes after byte %llu, %llu remain",
                        where, (unsigned long long)blobs, (unsigned long long)p, (unsigned long long)(size - p));
        for (int i = first; i < l->n; ++i) l->e[i].blob += p;
        off = p + blobs;
        ++seg;
    }
    return HZ_OK;
}

/* Inflates or decodes e's blob into g->mem (grid_size bytes). */
static hz_status decompress(nvdb_grid *g, const unsigned char *d, const entry *e, hz_error *err) {
    const unsigned char *src = d + e->blob;
    uint64_t avail = e->blob_size, gs = e->grid_size;
    const char *codec = e->codec == 1 ? "ZIP" : "BLOSC";
    /* neither codec shrinks data more than about 1000 times: a larger claim is corruption,
       and refusing it avoids allocating what a flipped size field asks for */
    if (gs < PNANOVDB_GRID_SIZE + PNANOVDB_TREE_SIZE || gs / 1100 > avail + 1024)
        return fail(err, HZ_ERR_INVALID, g->path, "grid \"%s\": corrupt %s block (it claims %llu bytes from %llu)",
                    g->name, codec, (unsigned long long)gs, (unsigned long long)avail);
    g->mem = mem_alloc(gs);
    if (!g->mem)
        return fail(err, HZ_ERR_NOMEM, g->path, "out of memory decompressing grid \"%s\" (%llu bytes)", g->name,
                    (unsigned long long)gs);
    if (e->codec == 1) {
        if (avail < 8) return fail(err, HZ_ERR_INVALID, g->path, "grid \"%s\": truncated ZIP block", g->name);
        uint64_t cs = rd64(src);
        if (cs > avail - 8)
            return fail(err, HZ_ERR_INVALID, g->path, "grid \"%s\": corrupt ZIP block (size %llu, %llu bytes present)",
                        g->name, (unsigned long long)cs, (unsigned long long)(avail - 8));
        uLongf n = (uLongf)gs;
        int zs = uncompress(g->mem, &n, src + 8, (uLong)cs);
        if (zs != Z_OK || n != gs)
            return fail(err, HZ_ERR_INVALID, g->path, "grid \"%s\": corrupt ZIP block (zlib: %s)", g->name,
                        zs != Z_OK ? zError(zs) : "wrong size");
        return HZ_OK;
    }
    uint64_t done = 0, p = 0;
    const uint64_t chunk_max = (uint64_t)1 << 30; /* NanoVDB writes BLOSC in 1 GiB chunks */
    while (done < gs) {
        uint64_t chunk = gs - done < chunk_max ? gs - done : chunk_max;
        if (avail - p < 8) return fail(err, HZ_ERR_INVALID, g->path, "grid \"%s\": truncated BLOSC block", g->name);
        uint64_t cs = rd64(src + p);
        size_t nbytes = 0;
        if (cs > avail - p - 8 || blosc_cbuffer_validate(src + p + 8, (size_t)cs, &nbytes) != 0 || nbytes != chunk)
            return fail(err, HZ_ERR_INVALID, g->path, "grid \"%s\": corrupt BLOSC block at byte %llu", g->name,
                        (unsigned long long)(e->blob + p));
        int got = blosc_decompress_ctx(src + p + 8, g->mem + done, (size_t)chunk, 1);
        if (got < 0 || (uint64_t)got != chunk)
            return fail(err, HZ_ERR_INVALID, g->path, "grid \"%s\": corrupt BLOSC block at byte %llu (blosc: %d)",
                        g->name, (unsigned long long)(e->blob + p), got);
        done += chunk;
        p += 8 + cs;
    }
    return HZ_OK;
}

static int type_kind(uint32_t t) {
    switch (t) {
    case PNANOVDB_GRID_TYPE_FLOAT: case PNANOVDB_GRID_TYPE_DOUBLE: case PNANOVDB_GRID_TYPE_HALF:
    case PNANOVDB_GRID_TYPE_FP4: case PNANOVDB_GRID_TYPE_FP8: case PNANOVDB_GRID_TYPE_FP16:
    case PNANOVDB_GRID_TYPE_FPN: return NVDB_SCALAR;
    case PNANOVDB_GRID_TYPE_VEC3F: case PNANOVDB_GRID_TYPE_VEC3D: return NVDB_VEC3;
    default: return 0;
    }
}

/* The grid header: magic, version, size, type, class, map. */
static hz_status check_grid(nvdb_grid *g, int kind, hz_error *err) {
    const unsigned char *d = g->buf.data;
    if (g->buf.size < PNANOVDB_GRID_SIZE + PNANOVDB_TREE_SIZE)
        return fail(err, HZ_ERR_INVALID, g->path, "grid \"%s\" is corrupt (%llu bytes)", g->name,
                    (unsigned long long)g->buf.size);
    int digit = magic_digit(rd64(d));
    if (digit != '0' && digit != '1') {
        char m[40];
        describe_magic(d, 8, m);
        return fail(err, HZ_ERR_INVALID, g->path, "grid \"%s\" is corrupt (grid magic \"%s\")", g->name, m);
    }
    uint32_t v = rd32(d + PNANOVDB_GRID_OFF_VERSION);
    if (!version_ok(v)) {
        char where[300];
        snprintf(where, sizeof where, "grid \"%.200s\": ", g->name);
        return bad_version(err, g->path, v, where);
    }
    uint64_t gs = rd64(d + PNANOVDB_GRID_OFF_GRID_SIZE);
    if (gs < PNANOVDB_GRID_SIZE + PNANOVDB_TREE_SIZE || gs > g->buf.size)
        return fail(err, HZ_ERR_INVALID, g->path, "grid \"%s\" is corrupt (it claims %llu bytes, %llu present)",
                    g->name, (unsigned long long)gs, (unsigned long long)g->buf.size);
    g->buf.size = gs;
    g->type = rd32(d + PNANOVDB_GRID_OFF_GRID_TYPE);
    g->cls = rd32(d + PNANOVDB_GRID_OFF_GRID_CLASS);
    int k = type_kind(g->type);
    if (k != kind) {
        char tn[32];
        if (g->type < PNANOVDB_GRID_TYPE_END) snprintf(tn, sizeof tn, "%s", type_names[g->type]);
        else snprintf(tn, sizeof tn, "type %u", g->type);
        if (kind == NVDB_SCALAR)
            return fail(err, HZ_ERR_INVALID, g->path,
                        "grid \"%s\" holds %s values, not scalars (float, double, half, fp4, fp8, fp16 or fpn)", g->name, tn);
        return fail(err, HZ_ERR_INVALID, g->path, "grid \"%s\" holds %s values, not vectors (vec3f or vec3d)", g->name, tn);
    }
    if (g->cls == PNANOVDB_GRID_CLASS_LEVEL_SET)
        return fail(err, HZ_ERR_INVALID, g->path, "grid \"%s\" is a level set, not a fog volume", g->name);
    if (!(g->cls == PNANOVDB_GRID_CLASS_UNKNOWN || g->cls == PNANOVDB_GRID_CLASS_FOG_VOLUME ||
          g->cls == PNANOVDB_GRID_CLASS_STAGGERED || g->cls == PNANOVDB_GRID_CLASS_VOXEL_VOLUME)) {
        if (g->cls < PNANOVDB_GRID_CLASS_END)
            return fail(err, HZ_ERR_INVALID, g->path, "grid \"%s\" is a %s grid, not a fog volume", g->name,
                        class_names[g->cls]);
        return fail(err, HZ_ERR_INVALID, g->path, "grid \"%s\" is corrupt (grid class %u)", g->name, g->cls);
    }
    g->vec = k == NVDB_VEC3;
    switch (g->type) {
    case PNANOVDB_GRID_TYPE_FP4: g->fp_bits = 4; break;
    case PNANOVDB_GRID_TYPE_FP8: g->fp_bits = 8; break;
    case PNANOVDB_GRID_TYPE_FP16: g->fp_bits = 16; break;
    case PNANOVDB_GRID_TYPE_FPN: g->fp_bits = -1; break;
    default: g->fp_bits = 0;
    }
    /* index-to-world: world = M · ijk + t, M row-major (PNanoVDB's pnanovdb_map_apply) */
    pnanovdb_grid_handle_t grid = {addr(0)};
    pnanovdb_map_handle_t map = pnanovdb_grid_get_map(g->buf, grid);
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) g->to_world.m[4 * r + c] = (float)pnanovdb_map_get_matd(g->buf, map, (uint32_t)(3 * r + c));
        g->to_world.m[4 * r + 3] = (float)pnanovdb_map_get_vecd(g->buf, map, (uint32_t)r);
    }
    if (!xf_is_finite(g->to_world) || !xf_inverse(g->to_world, &g->to_index) || !xf_is_finite(g->to_index))
        return fail(err, HZ_ERR_INVALID, g->path, "grid \"%s\" has a singular index-to-world map", g->name);
    return HZ_OK;
}

/* ---------------------------------------------------------------- files and the cache */

static int same_id(const file_id *a, const file_id *b) {
    return a->dev == b->dev && a->ino == b->ino && a->size == b->size && a->mtime_ns == b->mtime_ns;
}

/* An opened grid file: a NanoVDB file mapped and listed, or an OpenVDB file whose header is
   read. Uncompressed NanoVDB grids point into the mapping and hold a reference to it. */
typedef struct gfile {
    struct gfile *next;
    int refs;           /* grids mapped from it, opens in progress, and the load scope's hold */
    int held;           /* the current hold keeps it open */
    file_id id;
    char *path;         /* for messages (owned) */
    int format;         /* NVDB_FMT_* */
    void *map;          /* nanovdb: the mapped file */
    size_t map_len;
    file_list l;        /* nanovdb: its grids */
    ovdb_file *ov;      /* openvdb */
    mem_account *acct;  /* the account that opened it (as nvdb_grid.acct) */
} gfile;

/* Open grids and files, shared: two volumes (or a density and an emission) that name one
   grid of one file get one nvdb_grid, and while a load holds the cache (nvdb_cache_hold) a
   file's header is read once for all of its grids. One mutex guards both lists and every
   reference count; opening happens under it (loading is sequential anyway). */
#define HELD_FILES_MAX 32
static pthread_mutex_t cache_lock = PTHREAD_MUTEX_INITIALIZER;
static nvdb_grid *open_grids;
static gfile *open_files;
static int holds;
static nvdb_cache_counts counts;

static void gfile_free(gfile *f) {
    if (!f) return;
    if (f->map) munmap(f->map, f->map_len);
    mem_free(f->l.e);
    ovdb_close(f->ov);
    mem_free(f->path);
    mem_free(f);
}

/* Drops a reference (cache_lock held); the last one unlinks and closes the file. */
static void gfile_unref(gfile *f) {
    if (!f || --f->refs > 0) return;
    for (gfile **p = &open_files; *p; p = &(*p)->next)
        if (*p == f) {
            *p = f->next;
            break;
        }
    gfile_free(f);
}

static const char *format_name(int fmt) { return fmt == NVDB_FMT_OPENVDB ? "openvdb" : "nanovdb"; }

/* OpenVDB files start with the magic 0x56444220 (" BDV" in file order). */
static int is_openvdb_magic(const unsigned char *p) { return p[0] == 0x20 && p[1] == 0x42 && p[2] == 0x44 && p[3] == 0x56; }

static hz_status map_nanovdb(gfile *f, int fd, const struct stat *st, hz_error *err) {
    if (st->st_size < 16)
        return fail(err, HZ_ERR_INVALID, f->path, "truncated: %lld bytes, a NanoVDB file starts with a 16-byte header",
                    (long long)st->st_size);
    f->map_len = (size_t)st->st_size;
    f->map = mmap(NULL, f->map_len, PROT_READ, MAP_PRIVATE, fd, 0);
    if (f->map == MAP_FAILED) {
        f->map = NULL;
        return fail(err, HZ_ERR_IO, f->path, "cannot map: %s", strerror(errno));
    }
    const unsigned char *d = f->map;
    if (is_openvdb_magic(d))
        return fail(err, HZ_ERR_INVALID, f->path, "this is an OpenVDB file, not a NanoVDB one: use type \"openvdb\"");
    uint64_t size = f->map_len;
    int digit = magic_digit(rd64(d));
    /* "NanoVDB1" starts a raw grid buffer; so does an old "NanoVDB0" whose version sits at
       byte 16 (a grid header) rather than byte 8 (a segment header) */
    int raw = digit == '1' || (digit == '0' && !version_ok(rd32(d + 8)) && size >= 20 && version_ok(rd32(d + 16)));
    return raw ? list_raw(d, size, f->path, &f->l, err) : list_segments(d, size, f->path, &f->l, err);
}

/* Opens (or finds, while held) the file; the caller owns one reference (cache_lock held). */
static hz_status gfile_get(const char *path, const file_id *id, int fmt, gfile **out, hz_error *err) {
    *out = NULL;
    for (gfile *f = open_files; f; f = f->next)
        if (same_id(&f->id, id) && f->acct == mem_current()) {
            if (f->format != fmt)
                return fail(err, HZ_ERR_INVALID, path, "this is %s file: use type \"%s\"",
                            f->format == NVDB_FMT_OPENVDB ? "an OpenVDB" : "a NanoVDB", format_name(f->format));
            ++f->refs;
            *out = f;
            return HZ_OK;
        }
    gfile *f = mem_calloc(1, sizeof *f);
    if (f) f->path = mem_strdup(path);
    if (!f || !f->path) {
        mem_free(f);
        return fail(err, HZ_ERR_NOMEM, path, "out of memory");
    }
    f->id = *id;
    f->format = fmt;
    f->refs = 1;
    f->acct = mem_current();
    hz_status st;
    if (fmt == NVDB_FMT_OPENVDB) {
        st = ovdb_open(path, &f->ov, err);
    } else {
        int fd = open(path, O_RDONLY);
        struct stat sb;
        if (fd < 0) {
            st = fail(err, HZ_ERR_IO, path, "cannot open: %s", strerror(errno));
        } else {
            if (fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode)) st = fail(err, HZ_ERR_IO, path, "not a regular file");
            else st = map_nanovdb(f, fd, &sb, err);
            close(fd);
        }
    }
    if (st != HZ_OK) {
        gfile_free(f);
        return st;
    }
    ++counts.files_opened;
    if (holds > 0) { /* kept for the other grids this load reads from it */
        f->held = 1;
        ++f->refs;
        /* but only so many: an OpenVDB file holds a descriptor while open, and a scene of
           thousands of caches must not run out of them (the oldest held file goes) */
        int held = 0;
        gfile *oldest = NULL;
        for (gfile *o = open_files; o; o = o->next)
            if (o->held) {
                ++held;
                oldest = o;
            }
        if (held >= HELD_FILES_MAX) {
            oldest->held = 0;
            gfile_unref(oldest);
        }
    }
    f->next = open_files;
    open_files = f;
    *out = f;
    return HZ_OK;
}

static int entry_count(const gfile *f) { return f->format == NVDB_FMT_OPENVDB ? ovdb_count(f->ov) : f->l.n; }
static const char *entry_name(const gfile *f, int i) {
    return f->format == NVDB_FMT_OPENVDB ? ovdb_grid_desc(f->ov, i)->name : f->l.e[i].name;
}

/* `grid "x" not found (grids: "a", "b")` */
static hz_status not_found(hz_error *err, const gfile *f, const char *name) {
    char list[600];
    size_t k = 0;
    list[0] = 0;
    int n = entry_count(f);
    for (int i = 0; i < n; ++i) {
        int w = snprintf(list + k, sizeof list - k, "%s\"%.100s\"", i ? ", " : "", entry_name(f, i));
        if (w < 0 || (size_t)w >= sizeof list - k - 8) {
            snprintf(list + k, sizeof list - k, ", ...");
            break;
        }
        k += (size_t)w;
    }
    if (n == 0) return fail(err, HZ_ERR_INVALID, f->path, "grid \"%s\" not found (the file holds no grids)", name);
    return fail(err, HZ_ERR_INVALID, f->path, "grid \"%s\" not found (grids: %s)", name, list);
}

/* The grid a name selects: the first grid of that name; "name[N]" the N-th of several
   (0-based, in the file's order); "density" also the one grid of a file whose only grid is
   unnamed. *dups: how many grids bear the selected one's name. -1 when none matches. */
static int select_entry(const gfile *f, const char *name, int *dups) {
    int n = entry_count(f), pick = -1;
    *dups = 0;
    for (int i = 0; i < n && pick < 0; ++i)
        if (!strcmp(entry_name(f, i), name)) pick = i;
    if (pick < 0) { /* name[N] */
        const char *open = strrchr(name, '[');
        size_t len = strlen(name);
        char *end = NULL;
        long want = open && len > 2 && name[len - 1] == ']' && open[1] >= '0' && open[1] <= '9'
                        ? strtol(open + 1, &end, 10) : -1;
        if (want >= 0 && end == name + len - 1)
            for (int i = 0, seen = 0; i < n && pick < 0; ++i)
                if (!strncmp(entry_name(f, i), name, (size_t)(open - name)) && entry_name(f, i)[open - name] == 0 &&
                    seen++ == want)
                    pick = i;
    }
    if (pick < 0 && n == 1 && entry_name(f, 0)[0] == 0 && !strcmp(name, "density")) pick = 0;
    if (pick >= 0)
        for (int i = 0; i < n; ++i) *dups += !strcmp(entry_name(f, i), entry_name(f, pick));
    return pick;
}

/* The OpenVDB descriptor says what the grid is before its tree is read. */
static hz_status check_openvdb_desc(const gfile *f, const ovdb_desc *d, int kind, int flags, hz_error *err) {
    int scalar = !strcmp(d->type, "float") || !strcmp(d->type, "double") || !strcmp(d->type, "half");
    int vector = !strcmp(d->type, "vec3s") || !strcmp(d->type, "vec3d");
    if (kind == NVDB_SCALAR && !scalar)
        return fail(err, HZ_ERR_INVALID, f->path, "grid \"%s\" holds %s values, not scalars (float, half or double)",
                    d->name, d->type);
    if (kind == NVDB_VEC3 && !vector)
        return fail(err, HZ_ERR_INVALID, f->path, "grid \"%s\" holds %s values, not vectors (vec3s or vec3d)", d->name,
                    d->type);
    if (d->cls == 1 && !(flags & NVDB_LEVEL_SET_TO_FOG))
        return fail(err, HZ_ERR_INVALID, f->path,
                    "grid \"%s\" is a level set, not a fog volume: convert it (vdb_tool -read %s -ls2fog -write fog.vdb) "
                    "or read it as fog with \"level_set\": \"fog\"", d->name, f->path);
    return HZ_OK;
}

/* Reads grid i of f into g: its bytes (mapped, inflated or converted), checked and scanned. */
static hz_status load_grid(nvdb_grid *g, gfile *f, int i, int kind, int flags, hz_error *err) {
    hz_status st = HZ_OK;
    if (f->format == NVDB_FMT_OPENVDB) {
        const ovdb_desc *d = ovdb_grid_desc(f->ov, i);
        snprintf(g->name, sizeof g->name, "%s", d->name);
        snprintf(g->codec, sizeof g->codec, "%s", d->codec);
        snprintf(g->source_type, sizeof g->source_type, "%s", d->half ? "half" : d->type);
        g->source_class = d->cls;
        st = check_openvdb_desc(f, d, kind, flags, err);
        uint64_t size = 0;
        if (st == HZ_OK) st = ovdb_read_nanovdb(f->ov, i, (flags & NVDB_LEVEL_SET_TO_FOG) != 0, &g->mem, &size, err);
        if (st != HZ_OK) return st;
        g->buf.data = g->mem;
        g->buf.size = size;
        g->held_bytes = (size_t)size;
    } else {
        const entry *e = &f->l.e[i];
        snprintf(g->name, sizeof g->name, "%s", e->name);
        snprintf(g->codec, sizeof g->codec, "%s", e->codec == 0 ? "none" : (e->codec == 1 ? "zip" : "blosc"));
        if (e->codec == 0) {
            if (e->grid_size > e->blob_size)
                return fail(err, HZ_ERR_INVALID, f->path, "truncated: grid \"%s\" needs %llu bytes, %llu present", g->name,
                            (unsigned long long)e->grid_size, (unsigned long long)e->blob_size);
            /* a mapped grid is read all over while rendering: count it as held */
            if (!mem_reserve(e->grid_size))
                return fail(err, HZ_ERR_NOMEM, f->path, "mapping grid \"%s\" (%llu bytes)", g->name,
                            (unsigned long long)e->grid_size);
            g->reserved = e->grid_size;
            g->buf.data = (const unsigned char *)f->map + e->blob;
            g->buf.size = e->grid_size;
            g->src = f;
            ++f->refs;
        } else {
            st = decompress(g, f->map, e, err);
            if (st != HZ_OK) return st;
            g->buf.data = g->mem;
            g->buf.size = e->grid_size;
        }
        g->held_bytes = (size_t)e->grid_size;
    }
    st = check_grid(g, kind, err);
    if (st == HZ_OK) st = scan_tree(g, err);
    if (st != HZ_OK) return st;
    if (g->source_type[0] == 0) snprintf(g->source_type, sizeof g->source_type, "%s", nvdb_grid_type_name(g));
    if (f->format != NVDB_FMT_OPENVDB) g->source_class = (int)g->cls;
    if (g->active == 0) { /* an empty grid: density 0, bounds a point */
        for (int a = 0; a < 3; ++a) g->bb[a] = g->bb[a + 3] = 0;
        g->ulo = g->uhi = v3s(0);
    } else {
        g->ulo = v3((float)g->bb[0] - 1, (float)g->bb[1] - 1, (float)g->bb[2] - 1);
        g->uhi = v3((float)g->bb[3] + 1, (float)g->bb[4] + 1, (float)g->bb[5] + 1);
    }
    box3 ib = {g->ulo, g->uhi};
    g->bounds = xf_box(&g->to_world, ib);
    g->held_bytes += (size_t)g->nnodes * sizeof *g->nodes + (size_t)g->nfix * sizeof *g->fix;
    return HZ_OK;
}

static void grid_free(nvdb_grid *g) {
    if (!g) return;
    mem_release_to(g->acct ? g->acct : mem_current(), g->reserved); /* whichever context frees it */
    mem_free(g->mem);
    mem_free(g->nodes);
    mem_free(g->fix);
    mem_free(g->path);
    mem_free(g);
}

hz_status nvdb_grid_open_ex(const char *path, const char *name, int kind, int fmt, int flags, nvdb_grid **out,
                            int *where, hz_error *err) {
    *out = NULL;
    int dummy;
    if (!where) where = &dummy;
    *where = NVDB_AT_FILE;
    if (!name) name = "density";
    struct stat sb;
    if (stat(path, &sb) != 0) return fail(err, HZ_ERR_IO, path, "cannot open: %s", strerror(errno));
    if (!S_ISREG(sb.st_mode)) return fail(err, HZ_ERR_IO, path, "not a regular file");
    file_id id = {sb.st_dev, sb.st_ino, sb.st_size, (long long)sb.st_mtim.tv_sec * 1000000000LL + sb.st_mtim.tv_nsec};
    flags &= NVDB_LEVEL_SET_TO_FOG;
    pthread_mutex_lock(&cache_lock);
    nvdb_grid *g = NULL;
    for (nvdb_grid *c = open_grids; c && !g; c = c->next)
        if (same_id(&c->id, &id) && c->format == fmt && c->kind == kind && c->flags == flags && !strcmp(c->asked, name) &&
            c->acct == mem_current())
            g = c;
    if (g) {
        ++g->refs;
        ++counts.grids_shared;
        pthread_mutex_unlock(&cache_lock);
        *out = g;
        return HZ_OK;
    }
    gfile *f;
    hz_status st = gfile_get(path, &id, fmt, &f, err);
    if (st != HZ_OK) {
        pthread_mutex_unlock(&cache_lock);
        return st;
    }
    *where = NVDB_AT_GRID;
    int dups, i = select_entry(f, name, &dups);
    if (i < 0) st = not_found(err, f, name);
    /* another name for a grid already open ("density[0]", or the unnamed one) */
    for (nvdb_grid *c = open_grids; st == HZ_OK && c && !g; c = c->next)
        if (same_id(&c->id, &id) && c->index == i && c->kind == kind && c->flags == flags && c->acct == mem_current()) g = c;
    if (g) {
        ++g->refs;
        ++counts.grids_shared;
    } else if (st == HZ_OK) {
        g = mem_calloc(1, sizeof *g);
        if (g) g->path = mem_strdup(path);
        if (!g || !g->path) {
            mem_free(g);
            g = NULL;
            st = fail(err, HZ_ERR_NOMEM, path, "out of memory");
        }
        if (st == HZ_OK) {
            g->refs = 1;
            g->acct = mem_current();
            g->id = id;
            g->kind = kind;
            g->flags = flags;
            g->index = i;
            g->dups = dups;
            g->format = fmt;
            snprintf(g->asked, sizeof g->asked, "%s", name);
            st = load_grid(g, f, i, kind, flags, err);
            if (st != HZ_OK) {
                gfile_unref(g->src);
                grid_free(g);
                g = NULL;
            } else {
                ++counts.grids_read;
                g->next = open_grids;
                open_grids = g;
            }
        }
    }
    gfile_unref(f);
    pthread_mutex_unlock(&cache_lock);
    *out = g;
    return st;
}

hz_status nvdb_grid_open(const char *path, const char *name, int kind, nvdb_grid **out, hz_error *err) {
    return nvdb_grid_open_ex(path, name, kind, NVDB_FMT_NANOVDB, 0, out, NULL, err);
}

void nvdb_grid_close(nvdb_grid *g) {
    if (!g) return;
    pthread_mutex_lock(&cache_lock);
    if (--g->refs > 0) {
        pthread_mutex_unlock(&cache_lock);
        return;
    }
    for (nvdb_grid **p = &open_grids; *p; p = &(*p)->next)
        if (*p == g) {
            *p = g->next;
            break;
        }
    gfile_unref(g->src);
    pthread_mutex_unlock(&cache_lock);
    grid_free(g);
}

void nvdb_cache_hold(void) {
    pthread_mutex_lock(&cache_lock);
    ++holds;
    pthread_mutex_unlock(&cache_lock);
}

void nvdb_cache_release(void) {
    pthread_mutex_lock(&cache_lock);
    if (holds > 0 && --holds == 0) {
        gfile *f = open_files;
        while (f) { /* gfile_unref may unlink f: step first */
            gfile *next = f->next;
            if (f->held) {
                f->held = 0;
                gfile_unref(f);
            }
            f = next;
        }
    }
    pthread_mutex_unlock(&cache_lock);
}

nvdb_cache_counts nvdb_cache_stats(void) {
    pthread_mutex_lock(&cache_lock);
    nvdb_cache_counts c = counts;
    c.grids_open = 0;
    c.bytes_open = 0;
    for (nvdb_grid *g = open_grids; g; g = g->next) {
        ++c.grids_open;
        c.bytes_open += g->held_bytes;
    }
    c.files_open = 0;
    for (gfile *f = open_files; f; f = f->next) ++c.files_open;
    pthread_mutex_unlock(&cache_lock);
    return c;
}

box3 nvdb_grid_bounds(const nvdb_grid *g) { return g ? g->bounds : box_empty(); }
const char *nvdb_grid_name(const nvdb_grid *g) { return g ? g->name : ""; }
int nvdb_grid_type(const nvdb_grid *g) { return g ? (int)g->type : 0; }
const char *nvdb_grid_type_name(const nvdb_grid *g) { return g && g->type < PNANOVDB_GRID_TYPE_END ? type_names[g->type] : "unknown"; }
long long nvdb_grid_nonfinite(const nvdb_grid *g) { return g ? g->nonfinite : 0; }
long long nvdb_grid_negative(const nvdb_grid *g) { return g ? g->negative : 0; }
uint64_t nvdb_grid_active_voxels(const nvdb_grid *g) { return g ? g->active : 0; }
int nvdb_grid_widened_nodes(const nvdb_grid *g) { return g ? g->widened : 0; }
xform nvdb_grid_index_to_world(const nvdb_grid *g) { return g ? g->to_world : xf_identity(); }
int nvdb_grid_format(const nvdb_grid *g) { return g ? g->format : NVDB_FMT_NANOVDB; }
const char *nvdb_grid_path(const nvdb_grid *g) { return g ? g->path : ""; }
const char *nvdb_grid_codec(const nvdb_grid *g) { return g ? g->codec : ""; }
const char *nvdb_grid_source_type(const nvdb_grid *g) { return g ? g->source_type : ""; }
int nvdb_grid_duplicates(const nvdb_grid *g) { return g ? g->dups : 0; }
size_t nvdb_grid_bytes(const nvdb_grid *g) { return g ? g->held_bytes : 0; }

const char *nvdb_grid_class_name(const nvdb_grid *g) {
    if (!g) return "";
    return g->source_class >= 0 && g->source_class < PNANOVDB_GRID_CLASS_END ? class_names[g->source_class] : "unknown";
}

vec3 nvdb_grid_voxel_size(const nvdb_grid *g) {
    if (!g) return v3s(0);
    const float *m = g->to_world.m;
    float c[3];
    for (int a = 0; a < 3; ++a) c[a] = sqrtf(m[a] * m[a] + m[4 + a] * m[4 + a] + m[8 + a] * m[8 + a]);
    return v3(c[0], c[1], c[2]);
}

void nvdb_grid_value_range(const nvdb_grid *g, float *lo, float *hi) {
    *lo = g ? g->vmin : 0;
    *hi = g ? g->vmax : 0;
}

void nvdb_grid_index_bbox(const nvdb_grid *g, int lo[3], int hi[3]) {
    for (int a = 0; a < 3; ++a) {
        lo[a] = g ? g->bb[a] : 0;
        hi[a] = g ? g->bb[a + 3] : -1;
    }
}

vec3 nvdb_grid_vec_absmax(const nvdb_grid *g) { return g && g->vec ? g->vabs : v3s(0); }

void nvdb_grid_stored_minmax(const nvdb_grid *g, float *mn, float *mx) {
    *mn = *mx = 0;
    if (!g || g->vec) return;
    uint64_t r = g->root.address.byte_offset;
    *mn = (float)stat_at(g, r + PNANOVDB_GRID_TYPE_GET(g->type, root_off_min));
    *mx = (float)stat_at(g, r + PNANOVDB_GRID_TYPE_GET(g->type, root_off_max));
}

/* ---------------------------------------------------------------- the density type */

hz_status nvdb_dens_open(dens_field *f, hz_error *err) {
    nvdb_grid *g;
    int where;
    int fmt = f->type == DENS_OPENVDB ? NVDB_FMT_OPENVDB : NVDB_FMT_NANOVDB;
    hz_status st = nvdb_grid_open_ex(f->file ? f->file : "", f->grid, NVDB_SCALAR, fmt, f->level_set_fog ? NVDB_LEVEL_SET_TO_FOG : 0,
                                     &g, &where, err);
    if (st != HZ_OK) {
        char msg[sizeof err->message];
        snprintf(msg, sizeof msg, "%s", err->message);
        hz_errorf(err, st, "density.%s: %s", where == NVDB_AT_GRID ? "grid" : "file", msg);
        return st;
    }
    nvdb_dens_close(f);
    f->vdb = g;
    f->bounds = g->bounds;
    return HZ_OK;
}

void nvdb_dens_close(dens_field *f) {
    nvdb_grid_close(f->vdb);
    f->vdb = NULL;
}

long long nvdb_nan_count(const dens_field *f) {
    return f && dens_is_grid(f) ? nvdb_grid_nonfinite(f->vdb) : 0;
}

long long nvdb_negative_count(const dens_field *f) {
    return f && dens_is_grid(f) ? nvdb_grid_negative(f->vdb) : 0;
}
