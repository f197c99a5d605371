/* test_nanovdb: NanoVDB grids against an independent reference (stock PNanoVDB on the ZIP
   file inflated here), file facts against tests/data/README.md, hand-built grids (map, tiles, NaN,
   names, vec3, wrong types), conservative range(), blackbody colours, and renders: nanovdb
   vs the same voxels as a dense grid, and blosc vs zip vs fp16. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <blosc.h>
#include <zlib.h>
#include "density.h"
#include "blackbody.h"
#include "nanovdb.h"
#include "rng.h"
#include "testlib.h"

#define PNANOVDB_C
#include <nanovdb/PNanoVDB.h>

/* the smoke1 grid as BLOSC (the example scenes' copy), ZIP and Fp16 (tests/data/README.md) */
#define BLOSC HZ_SOURCE_DIR "/scenes/data/smoke1_blosc.nvdb"
#define DATA HZ_SOURCE_DIR "/tests/data/"

static unsigned char *read_all(const char *path, size_t *n) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    fseek(f, 0, SEEK_SET);
    unsigned char *p = malloc((size_t)len + 1);
    if (p && fread(p, 1, (size_t)len, f) != (size_t)len) {
        free(p);
        p = NULL;
    }
    fclose(f);
    *n = (size_t)len;
    return p;
}

static void write_all(const char *path, const void *p, size_t n) {
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(p, 1, n, f) != n) {
        perror(path);
        exit(1);
    }
    fclose(f);
}

static const char *build_path(const char *name) {
    static char buf[8][4096];
    static int k;
    char *p = buf[k++ & 7];
    snprintf(p, 4096, "%s/test_nanovdb_%s", HZ_BUILD_DIR, name);
    return p;
}

static uint64_t rd64(const unsigned char *p) { uint64_t v; memcpy(&v, p, 8); return v; }
static void wr64(unsigned char *p, uint64_t v) { memcpy(p, &v, 8); }
static void wr32(unsigned char *p, uint32_t v) { memcpy(p, &v, 4); }
static void wrf(unsigned char *p, float v) { memcpy(p, &v, 4); }
static void wrd(unsigned char *p, double v) { memcpy(p, &v, 8); }

/* ------------------------------------------------------------ the reference: stock PNanoVDB */

typedef struct ref_grid {
    uint32_t *words; /* the inflated grid, 8-byte aligned as PNanoVDB's own buffer wants */
    uint64_t size;
    pnanovdb_buf_t buf;
    pnanovdb_grid_handle_t grid;
    pnanovdb_root_handle_t root;
    pnanovdb_grid_type_t type;
} ref_grid;

/* Inflates the first grid of a ZIP-coded single-grid file with zlib, independently of the
   reader under test. */
static int ref_load_zip(const char *path, ref_grid *r) {
    size_t n;
    unsigned char *d = read_all(path, &n);
    if (!d || n < 16 + 176) return 0;
    uint64_t gsize = rd64(d + 16);
    uint32_t nsize;
    memcpy(&nsize, d + 16 + 136, 4);
    const unsigned char *blob = d + 16 + 176 + nsize;
    uint64_t csize = rd64(blob);
    r->words = malloc(gsize + 8);
    uLongf out = (uLongf)gsize;
    int ok = uncompress((Bytef *)r->words, &out, blob + 8, (uLong)csize) == Z_OK && out == gsize;
    free(d);
    if (!ok) return 0;
    r->size = gsize;
    r->buf = pnanovdb_make_buf(r->words, gsize / 4);
    r->grid.address.byte_offset = 0;
    r->type = pnanovdb_grid_get_grid_type(r->buf, r->grid);
    r->root = pnanovdb_tree_get_root(r->buf, pnanovdb_grid_get_tree(r->buf, r->grid));
    return 1;
}

/* a float voxel as the reference reads it: 0 when inactive or negative */
static float ref_voxel(ref_grid *r, pnanovdb_readaccessor_t *acc, int i, int j, int k) {
    pnanovdb_coord_t ijk = {i, j, k};
    if (!pnanovdb_readaccessor_is_active(r->type, r->buf, acc, &ijk)) return 0;
    float v = pnanovdb_read_float(r->buf, pnanovdb_readaccessor_get_value_address(r->type, r->buf, acc, &ijk));
    return v > 0 ? v : 0;
}

/* ------------------------------------------------------------ hand-built grids (NanoVDB 32.4) */

typedef struct vox { int i, j, k; float v[3]; } vox;
typedef struct tile { int slot; float v; } tile; /* an active tile of the lower node */

/* A grid of one root tile, one upper, one lower node and the leaves the voxels need, all
   voxels in [0, 128)^3; world = mat · ijk + vec. Statistics are computed like NanoVDB's. */
static unsigned char *make_grid(const char *name, uint32_t type, uint32_t cls, const vox *vx, int nv,
                                const tile *tl, int nt, const double mat[9], const double vec[3], size_t *out_size) {
    const pnanovdb_grid_type_constants_t *C = &pnanovdb_grid_type_constants[type];
    int vec3 = type == PNANOVDB_GRID_TYPE_VEC3F;
    int leaf_slot[4096], nleaf = 0;
    for (int s = 0; s < 4096; ++s) leaf_slot[s] = -1;
    for (int n = 0; n < nv; ++n) {
        int s = (vx[n].i >> 3) << 8 | (vx[n].j >> 3) << 4 | (vx[n].k >> 3);
        if (leaf_slot[s] < 0) leaf_slot[s] = nleaf++;
    }
    size_t root_off = PNANOVDB_GRID_SIZE + PNANOVDB_TREE_SIZE, upper_off = root_off + C->root_size + C->root_tile_size;
    size_t lower_off = upper_off + C->upper_size, leaf_off = lower_off + C->lower_size;
    size_t size = leaf_off + (size_t)nleaf * C->leaf_size;
    unsigned char *g = calloc(1, size);
    /* grid header */
    wr64(g, PNANOVDB_MAGIC_NUMBER);
    wr32(g + PNANOVDB_GRID_OFF_VERSION, 32u << 21 | 4u << 10 | 2u);
    wr32(g + PNANOVDB_GRID_OFF_FLAGS, PNANOVDB_GRID_FLAGS_HAS_BBOX | PNANOVDB_GRID_FLAGS_HAS_MIN_MAX);
    wr32(g + PNANOVDB_GRID_OFF_GRID_COUNT, 1);
    wr64(g + PNANOVDB_GRID_OFF_GRID_SIZE, size);
    snprintf((char *)g + PNANOVDB_GRID_OFF_GRID_NAME, 256, "%s", name);
    unsigned char *map = g + PNANOVDB_GRID_OFF_MAP;
    for (int a = 0; a < 9; ++a) {
        wrf(map + PNANOVDB_MAP_OFF_MATF + 4 * a, (float)mat[a]);
        wrd(map + PNANOVDB_MAP_OFF_MATD + 8 * a, mat[a]);
    }
    /* the inverse of a diagonal matrix (the only kind the tests build) */
    for (int a = 0; a < 3; ++a) {
        wrf(map + PNANOVDB_MAP_OFF_INVMATF + 16 * a, (float)(1 / mat[4 * a]));
        wrd(map + PNANOVDB_MAP_OFF_INVMATD + 32 * a, 1 / mat[4 * a]);
        wrf(map + PNANOVDB_MAP_OFF_VECF + 4 * a, (float)vec[a]);
        wrd(map + PNANOVDB_MAP_OFF_VECD + 8 * a, vec[a]);
        wrd(g + PNANOVDB_GRID_OFF_VOXEL_SIZE + 8 * a, mat[4 * a]);
    }
    wrf(map + PNANOVDB_MAP_OFF_TAPERF, 1);
    wrd(map + PNANOVDB_MAP_OFF_TAPERD, 1);
    wr32(g + PNANOVDB_GRID_OFF_GRID_CLASS, cls);
    wr32(g + PNANOVDB_GRID_OFF_GRID_TYPE, type);
    /* tree */
    unsigned char *t = g + PNANOVDB_GRID_SIZE;
    wr64(t + PNANOVDB_TREE_OFF_NODE_OFFSET_LEAF, leaf_off - PNANOVDB_GRID_SIZE);
    wr64(t + PNANOVDB_TREE_OFF_NODE_OFFSET_LOWER, lower_off - PNANOVDB_GRID_SIZE);
    wr64(t + PNANOVDB_TREE_OFF_NODE_OFFSET_UPPER, upper_off - PNANOVDB_GRID_SIZE);
    wr64(t + PNANOVDB_TREE_OFF_NODE_OFFSET_ROOT, root_off - PNANOVDB_GRID_SIZE);
    wr32(t + PNANOVDB_TREE_OFF_NODE_COUNT_LEAF, (uint32_t)nleaf);
    wr32(t + PNANOVDB_TREE_OFF_NODE_COUNT_LOWER, 1);
    wr32(t + PNANOVDB_TREE_OFF_NODE_COUNT_UPPER, 1);
    wr32(t + PNANOVDB_TREE_OFF_TILE_COUNT_LEAF, (uint32_t)nt);
    wr64(t + PNANOVDB_TREE_OFF_VOXEL_COUNT, (uint64_t)nv + 512u * (uint64_t)nt);
    /* values: a scalar or a vector, written at p */
    float gmin = INFINITY, gmax = -INFINITY;
#define PUT(p, val)                                                                                 \
    do {                                                                                            \
        if (vec3) { wrf((p), (val)[0]); wrf((p) + 4, (val)[1]); wrf((p) + 8, (val)[2]); }           \
        else if (type == PNANOVDB_GRID_TYPE_INT32) wr32((p), (uint32_t)(int32_t)(val)[0]);          \
        else wrf((p), (val)[0]);                                                                    \
    } while (0)
    /* leaves */
    for (int s = 0; s < 4096; ++s) {
        if (leaf_slot[s] < 0) continue;
        unsigned char *l = g + leaf_off + (size_t)leaf_slot[s] * C->leaf_size;
        int o[3] = {(s >> 8) * 8, (s >> 4 & 15) * 8, (s & 15) * 8};
        float mn = INFINITY, mx = -INFINITY;
        int bb[6] = {999, 999, 999, -1, -1, -1};
        for (int n = 0; n < nv; ++n) {
            int c[3] = {vx[n].i, vx[n].j, vx[n].k};
            if ((c[0] >> 3 << 8 | c[1] >> 3 << 4 | c[2] >> 3) != s) continue;
            uint32_t idx = (uint32_t)((c[0] & 7) << 6 | (c[1] & 7) << 3 | (c[2] & 7));
            l[PNANOVDB_LEAF_OFF_VALUE_MASK + idx / 8] |= (unsigned char)(1u << (idx % 8));
            PUT(l + C->leaf_off_table + (size_t)(C->value_stride_bits / 8) * idx, vx[n].v);
            float key = vec3 ? sqrtf(vx[n].v[0] * vx[n].v[0] + vx[n].v[1] * vx[n].v[1] + vx[n].v[2] * vx[n].v[2]) : vx[n].v[0];
            if (key < mn) mn = key; /* NaN never compares: skipped as NanoVDB's statistics do */
            if (key > mx) mx = key;
            for (int a = 0; a < 3; ++a) {
                if (c[a] < bb[a]) bb[a] = c[a];
                if (c[a] > bb[a + 3]) bb[a + 3] = c[a];
            }
        }
        for (int a = 0; a < 3; ++a) wr32(l + 4 * a, (uint32_t)bb[a]);
        uint32_t dif = (uint32_t)(bb[3] - bb[0]) | (uint32_t)(bb[4] - bb[1]) << 8 | (uint32_t)(bb[5] - bb[2]) << 16 | 2u << 24;
        wr32(l + PNANOVDB_LEAF_OFF_BBOX_DIF_AND_FLAGS, dif);
        if (!vec3 && type != PNANOVDB_GRID_TYPE_INT32) {
            wrf(l + C->leaf_off_min, mn);
            wrf(l + C->leaf_off_max, mx);
        }
        (void)o;
        gmin = fminf(gmin, mn);
        gmax = fmaxf(gmax, mx);
    }
    /* lower node */
    unsigned char *lo = g + lower_off;
    for (int s = 0; s < 4096; ++s) {
        unsigned char *entry = lo + C->lower_off_table + (size_t)C->table_stride * s;
        if (leaf_slot[s] >= 0) {
            lo[PNANOVDB_LOWER_OFF_CHILD_MASK + s / 8] |= (unsigned char)(1u << (s % 8));
            wr64(entry, leaf_off + (size_t)leaf_slot[s] * C->leaf_size - lower_off);
        }
    }
    for (int n = 0; n < nt; ++n) {
        unsigned char *entry = lo + C->lower_off_table + (size_t)C->table_stride * tl[n].slot;
        lo[PNANOVDB_LOWER_OFF_VALUE_MASK + tl[n].slot / 8] |= (unsigned char)(1u << (tl[n].slot % 8));
        float v3v[3] = {tl[n].v, 0, 0};
        PUT(entry, v3v);
        gmin = fminf(gmin, tl[n].v);
        gmax = fmaxf(gmax, tl[n].v);
    }
#undef PUT
    int bbmax = 127;
    for (int a = 0; a < 3; ++a) {
        wr32(lo + 4 * a, 0);
        wr32(lo + 12 + 4 * a, (uint32_t)bbmax);
    }
    if (!vec3 && type != PNANOVDB_GRID_TYPE_INT32) {
        wrf(lo + C->lower_off_min, gmin);
        wrf(lo + C->lower_off_max, gmax);
    }
    /* upper node: one child, the lower node, in slot 0 */
    unsigned char *up = g + upper_off;
    up[PNANOVDB_UPPER_OFF_CHILD_MASK] = 1;
    wr64(up + C->upper_off_table, lower_off - upper_off);
    for (int a = 0; a < 3; ++a) wr32(up + 12 + 4 * a, (uint32_t)bbmax);
    if (!vec3 && type != PNANOVDB_GRID_TYPE_INT32) {
        wrf(up + C->upper_off_min, gmin);
        wrf(up + C->upper_off_max, gmax);
    }
    /* root: one tile, key 0 (the block at the origin), child = the upper node */
    unsigned char *r = g + root_off;
    for (int a = 0; a < 3; ++a) wr32(r + 12 + 4 * a, (uint32_t)bbmax);
    wr32(r + PNANOVDB_ROOT_OFF_TABLE_SIZE, 1);
    if (!vec3 && type != PNANOVDB_GRID_TYPE_INT32) {
        wrf(r + C->root_off_min, gmin);
        wrf(r + C->root_off_max, gmax);
    }
    unsigned char *rt = r + C->root_size;
    wr64(rt + PNANOVDB_ROOT_TILE_OFF_CHILD, upper_off - root_off);
    *out_size = size;
    return g;
}

static uint64_t name_hash(const char *s) { /* NanoVDB's io::stringHash */
    uint64_t h = 0;
    for (const unsigned char *p = (const unsigned char *)s; *p; ++p) {
        uint64_t overflow = h >> 56;
        h *= 67;
        h += *p + overflow;
    }
    return h;
}

typedef struct file_grid { const char *name; const unsigned char *data; size_t size; } file_grid;

/* Writes the grids as one segment with the codec (0 none, 1 zip, 2 blosc). */
static void append_segment(FILE *f, const file_grid *gr, int n, int codec) {
    unsigned char hdr[16] = {0};
    wr64(hdr, PNANOVDB_MAGIC_NUMBER);
    wr32(hdr + 8, 32u << 21 | 4u << 10 | 2u);
    hdr[12] = (unsigned char)n;
    hdr[14] = (unsigned char)codec;
    unsigned char **blobs = calloc((size_t)n, sizeof *blobs);
    size_t *bsize = calloc((size_t)n, sizeof *bsize);
    for (int i = 0; i < n; ++i) {
        size_t cap = gr[i].size + gr[i].size / 100 + 1024;
        blobs[i] = malloc(cap + 8);
        if (codec == 0) {
            memcpy(blobs[i], gr[i].data, gr[i].size);
            bsize[i] = gr[i].size;
        } else if (codec == 1) {
            uLongf cs = (uLongf)cap;
            compress2(blobs[i] + 8, &cs, gr[i].data, (uLong)gr[i].size, 6);
            wr64(blobs[i], cs);
            bsize[i] = cs + 8;
        } else {
            int cs = blosc_compress_ctx(9, 1, 4, gr[i].size, gr[i].data, blobs[i] + 8, cap, "lz4", 1 << 18, 1);
            wr64(blobs[i], (uint64_t)cs);
            bsize[i] = (size_t)cs + 8;
        }
    }
    fwrite(hdr, 1, 16, f);
    for (int i = 0; i < n; ++i) {
        unsigned char m[176] = {0};
        wr64(m, gr[i].size);
        wr64(m + 8, bsize[i]);
        wr64(m + 16, name_hash(gr[i].name));
        memcpy(m + 32, gr[i].data + PNANOVDB_GRID_OFF_GRID_TYPE, 4);
        memcpy(m + 36, gr[i].data + PNANOVDB_GRID_OFF_GRID_CLASS, 4);
        wr32(m + 136, (uint32_t)strlen(gr[i].name) + 1);
        m[168] = (unsigned char)codec;
        wr32(m + 172, 32u << 21 | 4u << 10 | 2u);
        fwrite(m, 1, 176, f);
        fwrite(gr[i].name, 1, strlen(gr[i].name) + 1, f);
    }
    for (int i = 0; i < n; ++i) {
        fwrite(blobs[i], 1, bsize[i], f);
        free(blobs[i]);
    }
    free(blobs);
    free(bsize);
}

static float uni(rng *g, float a, float b) { return a + (b - a) * rng_f(g); }

/* lo <= sample <= hi at random points of random boxes; returns how many ranges were tight
   (hi within twice the largest value sampled in the box) */
static int check_ranges(const char *what, const nvdb_grid *g, box3 dom, int nboxes, uint64_t seed) {
    rng r;
    rng_seed(&r, seed, 1, 2, 3);
    int bad = 0, tight = 0;
    for (int i = 0; i < nboxes; ++i) {
        vec3 a = v3(uni(&r, dom.lo.x, dom.hi.x), uni(&r, dom.lo.y, dom.hi.y), uni(&r, dom.lo.z, dom.hi.z));
        float s = powf(10.0f, uni(&r, -2.5f, 0.0f)) * box_diag(dom);
        box3 b = {a, v3_add(a, v3(s * rng_f(&r), s * rng_f(&r), s * rng_f(&r)))};
        float lo, hi, seen = 0;
        nvdb_grid_range(g, b, &lo, &hi);
        for (int k = 0; k < 24; ++k) {
            vec3 p = v3(uni(&r, b.lo.x, b.hi.x), uni(&r, b.lo.y, b.hi.y), uni(&r, b.lo.z, b.hi.z));
            if (k == 0) p = b.lo;
            if (k == 1) p = b.hi;
            float d = nvdb_grid_sample(g, p);
            seen = fmaxf(seen, d);
            if (d > hi || d < lo) {
                if (bad++ < 5)
                    fprintf(stderr, "  %s: density %.9g at (%g %g %g) outside range [%.9g, %.9g] of box (%g %g %g)-(%g %g %g)\n",
                            what, d, p.x, p.y, p.z, lo, hi, b.lo.x, b.lo.y, b.lo.z, b.hi.x, b.hi.y, b.hi.z);
            }
        }
        tight += seen > 0 && hi <= 2 * seen;
    }
    CHECK(bad == 0, "%s: %d points outside their box's range", what, bad);
    return tight;
}

/* ------------------------------------------------------------ renders */

static hz_scene *render_file(const char *name, const char *json) {
    hz_overrides ov;
    hz_overrides_init(&ov);
    ov.threads = 0;
    hz_stats st;
    return tl_render(tl_write_scene(name, json), &ov, &st);
}

/* Per-pixel means within k standard errors of each other; two or so pixels may stray (at
   4 sigma one channel in 16000 does by chance, and a pixel's three channels stray
   together), none far. Sampling smoke1 half a voxel off gives 11 strays here. */
static void compare_images(const char *what, const hz_scene *a, const hz_scene *b, double k) {
    int w = hz_film_width(a), h = hz_film_height(a), stray = 0, far = 0, diff = 0;
    double worst = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double ma[4], va[4], mb[4], vb[4];
            hz_film_pixel(a, x, y, ma, va);
            hz_film_pixel(b, x, y, mb, vb);
            for (int c = 0; c < 3; ++c) {
                double d = fabs(ma[c] - mb[c]), se = sqrt(va[c] + vb[c]);
                if (d > 0) ++diff;
                double z = se > 0 ? d / se : (d > 1e-6 ? 1e9 : 0);
                if (z > worst) worst = z;
                if (z > k) ++stray;
                if (z > 1.5 * k) ++far;
            }
        }
    printf("%s: %d of %d channel means differ, worst by %.2f standard errors\n", what, diff, 3 * w * h, worst);
    CHECK(stray <= 6 + w * h * 3 / 4000 && far == 0, "%s: %d channel means beyond %.0f standard errors, %d beyond %.0f (worst %.1f)",
          what, stray, k, far, 1.5 * k, worst);
    CHECK(diff > 0, "%s: the two images are identical (the comparison tests nothing)", what);
}

/* smoke1 at 0.02 units a voxel; a sun and a sky; albedo 0.5 keeps paths short */
static const char *volume_scene(char *buf, size_t n, int spp, const char *density_json, const char *camera) {
    snprintf(buf, n,
             "{\"format\": \"haze-1\","
             " \"render\": {\"width\": 48, \"height\": 48, \"spp\": %d, \"max_depth\": 2, \"seed\": 7},"
             " \"camera\": %s,"
             " \"lights\": [{\"type\": \"distant\", \"direction\": [-0.6, -0.5, -0.6], \"irradiance\": [2, 2, 2]},"
             "              {\"type\": \"environment\", \"radiance\": [1, 1, 1]}],"
             " \"volumes\": [{\"density\": %s, \"density_scale\": 12, \"albedo\": [0.5, 0.5, 0.5],"
             "   \"transform\": [{\"translate\": [-56, -112.5, -56.5]}, {\"scale\": 0.02}]}]}",
             spp, camera, density_json);
    return buf;
}

/* a close view of the dense base of the plume (index y 20..60): 1.8 pixels a voxel, so
   that sampling half a voxel off would show */
#define ORTHO "{\"type\": \"orthographic\", \"height\": 0.55, \"transform\": [{\"look_at\": {\"eye\": [0, -1.45, 6], \"target\": [0, -1.45, 0], \"up\": [0, 1, 0]}}]}"

int main(void) {
    hz_error err;
    size_t n;
    unsigned char *probe = read_all(BLOSC, &n);
    if (!probe) {
        fprintf(stderr, "test_nanovdb: the test data is missing: expected %s\n", BLOSC);
        return 1;
    }
    free(probe);

    /* ---- smoke1 (BLOSC) against the reference reading the ZIP file */
    nvdb_grid *blosc = NULL, *zip = NULL, *fp16 = NULL;
    CHECK(nvdb_grid_open(BLOSC, "density", NVDB_SCALAR, &blosc, &err) == HZ_OK, "open blosc: %s", err.message);
    CHECK(nvdb_grid_open(DATA "smoke1_zip.nvdb", "density", NVDB_SCALAR, &zip, &err) == HZ_OK, "open zip: %s", err.message);
    CHECK(nvdb_grid_open(DATA "smoke1_fp16.nvdb", "density", NVDB_SCALAR, &fp16, &err) == HZ_OK, "open fp16: %s", err.message);
    ref_grid ref;
    memset(&ref, 0, sizeof ref);
    CHECK(ref_load_zip(DATA "smoke1_zip.nvdb", &ref), "reference: inflating smoke1_zip.nvdb failed");
    if (!blosc || !zip || !fp16 || !ref.words) return tl_finish("test_nanovdb");

    /* the data README: 111x222x112 voxels, 1.05 M active, values 1e-5 .. 5.71, voxel size 1 */
    int lo[3], hi[3];
    nvdb_grid_index_bbox(blosc, lo, hi);
    CHECK(hi[0] - lo[0] + 1 == 111 && hi[1] - lo[1] + 1 == 222 && hi[2] - lo[2] + 1 == 112,
          "smoke1 active bbox %dx%dx%d, README says 111x222x112", hi[0] - lo[0] + 1, hi[1] - lo[1] + 1, hi[2] - lo[2] + 1);
    uint64_t act = nvdb_grid_active_voxels(blosc);
    CHECK(act > 1040000 && act < 1060000, "smoke1 has %llu active voxels, README says 1.05 M", (unsigned long long)act);
    CHECK(act == pnanovdb_tree_get_voxel_count(ref.buf, pnanovdb_grid_get_tree(ref.buf, ref.grid)),
          "active voxels counted at load (%llu) differ from the tree header's", (unsigned long long)act);
    float smin, smax;
    nvdb_grid_stored_minmax(blosc, &smin, &smax);
    CHECK(smin > 0.5e-5f && smin < 2e-5f && smax > 5.70f && smax < 5.72f, "smoke1 stored min/max %g %g, README says 1e-5 .. 5.71",
          smin, smax);
    CHECK(nvdb_grid_widened_nodes(blosc) == 0, "smoke1 (float) needed %d nodes' statistics widened", nvdb_grid_widened_nodes(blosc));
    CHECK(nvdb_grid_nonfinite(blosc) == 0, "smoke1 has %lld non-finite voxels", nvdb_grid_nonfinite(blosc));
    CHECK(!strcmp(nvdb_grid_type_name(blosc), "float") && !strcmp(nvdb_grid_type_name(fp16), "fp16"), "type names %s %s",
          nvdb_grid_type_name(blosc), nvdb_grid_type_name(fp16));
    box3 bb = nvdb_grid_bounds(blosc);
    CHECK(fabsf(bb.lo.x - 0) < 1e-4f && fabsf(bb.lo.y - 1) < 1e-4f && fabsf(bb.hi.x - 112) < 1e-4f && fabsf(bb.hi.y - 224) < 1e-4f,
          "bounds (%g %g %g)-(%g %g %g): the active bbox dilated by one voxel", bb.lo.x, bb.lo.y, bb.lo.z, bb.hi.x, bb.hi.y, bb.hi.z);

    {
        rng r;
        rng_seed(&r, 5, 0, 0, 0);
        pnanovdb_readaccessor_t acc;
        pnanovdb_readaccessor_init(&acc, ref.root);
        int bad = 0, nonzero = 0;
        for (int t = 0; t < 40000; ++t) {
            int i = lo[0] - 2 + (int)(rng_f(&r) * (hi[0] - lo[0] + 5)), j = lo[1] - 2 + (int)(rng_f(&r) * (hi[1] - lo[1] + 5));
            int k = lo[2] - 2 + (int)(rng_f(&r) * (hi[2] - lo[2] + 5));
            float want = ref_voxel(&ref, &acc, i, j, k);
            float got = nvdb_grid_sample(blosc, v3((float)i, (float)j, (float)k));
            float vox = nvdb_grid_voxel(zip, i, j, k);
            nonzero += want > 0;
            if (got != want || vox != want) {
                if (bad++ < 5) fprintf(stderr, "  voxel (%d %d %d): reference %.9g, sampled %.9g, voxel %.9g\n", i, j, k, want, got, vox);
            }
        }
        CHECK(bad == 0, "%d voxel centres disagree with the reference", bad);
        CHECK(nonzero > 5000, "only %d of the probed voxels are non-zero", nonzero);

        /* a hand-checked interpolation: the midpoint of two voxels, then a general point */
        int found = 0;
        for (int t = 0; t < 100000 && !found; ++t) {
            int i = lo[0] + (int)(rng_f(&r) * (hi[0] - lo[0])), j = lo[1] + (int)(rng_f(&r) * (hi[1] - lo[1]));
            int k = lo[2] + (int)(rng_f(&r) * (hi[2] - lo[2]));
            float a = ref_voxel(&ref, &acc, i, j, k), b = ref_voxel(&ref, &acc, i + 1, j, k);
            if (a > 0.5f && b > 0.5f && fabsf(a - b) > 0.05f) {
                found = 1;
                float mid = nvdb_grid_sample(blosc, v3(i + 0.5f, (float)j, (float)k));
                CHECK(fabsf(mid - 0.5f * (a + b)) < 1e-5f, "midpoint of voxels %g and %g sampled %g", a, b, mid);
                float fx = 0.3f, fy = 0.6f, fz = 0.85f, v[8];
                for (int c = 0; c < 8; ++c) v[c] = ref_voxel(&ref, &acc, i + (c & 1), j + (c >> 1 & 1), k + (c >> 2));
                float want = 0;
                for (int c = 0; c < 8; ++c)
                    want += v[c] * ((c & 1) ? fx : 1 - fx) * ((c >> 1 & 1) ? fy : 1 - fy) * ((c >> 2) ? fz : 1 - fz);
                float got = nvdb_grid_sample(blosc, v3(i + fx, j + fy, k + fz));
                CHECK(fabsf(got - want) < 1e-5f * (1 + want), "trilinear at (%d+%g, %d+%g, %d+%g): %g, by hand %g", i, fx, j, fy, k, fz, got, want);
            }
        }
        CHECK(found, "found no pair of dense neighbouring voxels to interpolate between");

        /* blosc == zip exactly; fp16 within its quantisation (1/65535 of a leaf's spread,
           dithered: two steps) */
        int differ = 0, far = 0;
        float worst = 0;
        for (int t = 0; t < 50000; ++t) {
            vec3 p = v3(uni(&r, bb.lo.x, bb.hi.x), uni(&r, bb.lo.y, bb.hi.y), uni(&r, bb.lo.z, bb.hi.z));
            float a = nvdb_grid_sample(blosc, p), b = nvdb_grid_sample(zip, p), c = nvdb_grid_sample(fp16, p);
            differ += a != b;
            float e = fabsf(a - c);
            if (e > worst) worst = e;
            far += e > 2 * 5.72f / 65535;
        }
        CHECK(differ == 0, "blosc and zip differ at %d points", differ);
        CHECK(far == 0, "fp16 differs from float beyond its quantisation at %d points (worst %g)", far, worst);
    }

    /* range(): conservative on random boxes, tight somewhere, 0 outside */
    {
        box3 dom = {v3_sub(bb.lo, v3s(4)), v3_add(bb.hi, v3s(4))};
        int tight = check_ranges("smoke1 float", blosc, dom, 6000, 11);
        CHECK(tight > 100, "smoke1: only %d tight ranges", tight);
        check_ranges("smoke1 fp16", fp16, dom, 3000, 12);
        float l, h;
        nvdb_grid_range(blosc, bb, &l, &h);
        CHECK(l == 0 && h >= smax, "range of the whole grid [%g, %g], max %g", l, h, smax);
        box3 away = {v3(200, 0, 0), v3(210, 10, 10)};
        nvdb_grid_range(blosc, away, &l, &h);
        CHECK(l == 0 && h == 0, "range beyond the grid [%g, %g]", l, h);
        /* through density.c: a nanovdb dens_field */
        dens_field f;
        memset(&f, 0, sizeof f);
        f.type = DENS_NANOVDB;
        f.file = strdup(DATA "smoke1_zip.nvdb");
        snprintf(f.grid, sizeof f.grid, "density");
        CHECK(dens_prepare(&f, &err) == HZ_OK, "dens_prepare: %s", err.message);
        CHECK(box_contains(f.bounds, bb) && box_contains(bb, f.bounds), "dens_field bounds differ from the grid's");
        CHECK(dens_eval(&f, v3(56, 100, 56)) == nvdb_grid_sample(blosc, v3(56, 100, 56)), "dens_eval differs");
        dens_range(&f, (box3){v3(50, 90, 50), v3(60, 110, 60)}, &l, &h);
        CHECK(h > 0 && h <= smax, "dens_range of an inner box [%g, %g]", l, h);
        CHECK(nvdb_nan_count(&f) == 0, "nvdb_nan_count %lld", nvdb_nan_count(&f));
        dens_free(&f);
        CHECK(f.vdb == NULL, "dens_free left the grid open");
    }

    /* ---- hand-built grids: map, tiles, NaN, negatives, names, vec3, wrong types */
    {
        const double mat[9] = {0.5, 0, 0, 0, 0.25, 0, 0, 0, 2}, vec[3] = {10, -3, 1};
        vox vx[64];
        int nv = 0;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 2; ++j)
                for (int k = 0; k < 2; ++k) vx[nv++] = (vox){20 + i, 30 + j, 40 + k, {1.0f + i + 2 * j + 4 * k, 0, 0}};
        vx[nv++] = (vox){60, 60, 60, {NAN, 0, 0}};
        vx[nv++] = (vox){61, 60, 60, {3, 0, 0}};
        vx[nv++] = (vox){70, 70, 70, {-2, 0, 0}};
        vx[nv++] = (vox){71, 70, 70, {4, 0, 0}};
        tile tl[1] = {{(100 >> 3) << 8 | (100 >> 3) << 4 | (100 >> 3), 2.5f}}; /* voxels 96..103 each axis */
        size_t sd, st, sv, si, sl;
        unsigned char *gd = make_grid("density", PNANOVDB_GRID_TYPE_FLOAT, PNANOVDB_GRID_CLASS_FOG_VOLUME, vx, nv, tl, 1, mat, vec, &sd);
        vox tv[2] = {{5, 5, 5, {1500, 0, 0}}, {6, 5, 5, {2500, 0, 0}}};
        unsigned char *gt = make_grid("temperature", PNANOVDB_GRID_TYPE_FLOAT, PNANOVDB_GRID_CLASS_FOG_VOLUME, tv, 2, NULL, 0, mat, vec, &st);
        vox vv[2] = {{5, 5, 5, {1, 2, 3}}, {6, 5, 5, {3, -2, 1}}};
        unsigned char *gv = make_grid("vel", PNANOVDB_GRID_TYPE_VEC3F, PNANOVDB_GRID_CLASS_STAGGERED, vv, 2, NULL, 0, mat, vec, &sv);
        unsigned char *gi = make_grid("flags", PNANOVDB_GRID_TYPE_INT32, PNANOVDB_GRID_CLASS_UNKNOWN, tv, 2, NULL, 0, mat, vec, &si);
        unsigned char *gl = make_grid("sdf", PNANOVDB_GRID_TYPE_FLOAT, PNANOVDB_GRID_CLASS_LEVEL_SET, tv, 2, NULL, 0, mat, vec, &sl);
        const char *multi = build_path("multi.nvdb");
        FILE *f = fopen(multi, "wb");
        file_grid one[1] = {{"density", gd, sd}};
        file_grid two[2] = {{"temperature", gt, st}, {"vel", gv, sv}};
        file_grid three[2] = {{"flags", gi, si}, {"sdf", gl, sl}};
        append_segment(f, one, 1, 0);
        append_segment(f, two, 2, 2);
        append_segment(f, three, 2, 1);
        fclose(f);

        nvdb_grid *g = NULL;
        CHECK(nvdb_grid_open(multi, "density", NVDB_SCALAR, &g, &err) == HZ_OK, "hand-built density: %s", err.message);
        if (g) {
            /* voxel (i,j,k) sits at mat·(i,j,k) + vec */
            float got = nvdb_grid_sample(g, v3(0.5f * 21 + 10, 0.25f * 31 - 3, 2.0f * 41 + 1));
            CHECK(got == 1.0f + 1 + 2 + 4, "voxel (21,31,41) through the map reads %g, wants 8", got);
            got = nvdb_grid_sample(g, v3(0.5f * 20.5f + 10, 0.25f * 30 - 3, 2.0f * 40 + 1));
            CHECK(fabsf(got - 1.5f) < 1e-6f, "half-way between voxels 1 and 2 reads %g", got);
            got = nvdb_grid_sample(g, v3(0.5f * 19.5f + 10, 0.25f * 30 - 3, 2.0f * 40 + 1));
            CHECK(fabsf(got - 0.5f) < 1e-6f, "half a voxel beyond the last active one reads %g, wants 0.5", got);
            CHECK(nvdb_grid_nonfinite(g) == 1, "%lld NaN voxels counted, wants 1", nvdb_grid_nonfinite(g));
            CHECK(nvdb_grid_negative(g) == 1, "%lld negative voxels counted, wants 1", nvdb_grid_negative(g));
            CHECK(nvdb_grid_voxel(g, 60, 60, 60) == 0 && nvdb_grid_voxel(g, 61, 60, 60) == 3, "NaN voxel reads %g (wants 0)",
                  nvdb_grid_voxel(g, 60, 60, 60));
            CHECK(nvdb_grid_voxel(g, 70, 70, 70) == 0, "a negative voxel reads %g (wants 0)", nvdb_grid_voxel(g, 70, 70, 70));
            CHECK(nvdb_grid_voxel(g, 100, 97, 103) == 2.5f && nvdb_grid_voxel(g, 104, 100, 100) == 0, "tile voxels read %g %g",
                  nvdb_grid_voxel(g, 100, 97, 103), nvdb_grid_voxel(g, 104, 100, 100));
            CHECK(nvdb_grid_active_voxels(g) == (uint64_t)nv + 512, "active voxels %llu", (unsigned long long)nvdb_grid_active_voxels(g));
            float l, h;
            vec3 t0 = v3(0.5f * 97 + 10, 0.25f * 97 - 3, 2.0f * 97 + 1), t1 = v3(0.5f * 102 + 10, 0.25f * 102 - 3, 2.0f * 102 + 1);
            nvdb_grid_range(g, (box3){t0, t1}, &l, &h);
            CHECK(l == 2.5f && h == 2.5f, "range inside an active tile [%g, %g], wants [2.5, 2.5]", l, h);
            box3 gb = nvdb_grid_bounds(g);
            CHECK(check_ranges("hand-built", g, gb, 4000, 21) > 0, "hand-built grid: no tight range");
            nvdb_grid_close(g);
        }
        /* the scene loader says once, at load, how many voxels it sanitised */
        {
            char json[2048];
            snprintf(json, sizeof json,
                     "{\"format\":\"haze-1\",\"render\":{\"width\":4,\"height\":4,\"spp\":1},"
                     "\"camera\":{\"transform\":[{\"translate\":[0,0,500]}]},"
                     "\"volumes\":[{\"density\":{\"type\":\"nanovdb\",\"file\":\"%s\"}}]}", multi);
            hz_scene *sc = NULL;
            hz_overrides ov;
            hz_overrides_init(&ov);
            CHECK(hz_scene_load(tl_write_scene("nvdb_sanitised", json), &ov, &sc, &err) == HZ_OK, "load: %s", err.message);
            int nan_warned = 0, neg_warned = 0;
            for (int i = 0; sc && i < hz_scene_warning_count(sc); ++i) {
                nan_warned |= strstr(hz_scene_warning(sc, i), "1 NaN or infinite voxels read as 0") != NULL;
                neg_warned |= strstr(hz_scene_warning(sc, i), "1 negative voxels read as 0") != NULL;
            }
            CHECK(nan_warned && neg_warned, "warnings about the NaN and the negative voxel: %d %d", nan_warned, neg_warned);
            hz_scene_free(sc);
        }
        /* statistics that lie: NaN in the leaf max, a too-small max in the lower node */
        {
            const pnanovdb_grid_type_constants_t *C = &pnanovdb_grid_type_constants[PNANOVDB_GRID_TYPE_FLOAT];
            unsigned char *bad = malloc(sd);
            memcpy(bad, gd, sd);
            uint64_t leaf = PNANOVDB_GRID_SIZE + rd64(bad + PNANOVDB_GRID_SIZE + PNANOVDB_TREE_OFF_NODE_OFFSET_LEAF);
            uint64_t lower = PNANOVDB_GRID_SIZE + rd64(bad + PNANOVDB_GRID_SIZE + PNANOVDB_TREE_OFF_NODE_OFFSET_LOWER);
            wrf(bad + leaf + C->leaf_off_max, NAN);
            wrf(bad + lower + C->lower_off_max, 0.5f);
            const char *liar = build_path("liar.nvdb");
            FILE *lf = fopen(liar, "wb");
            file_grid lg[1] = {{"density", bad, sd}};
            append_segment(lf, lg, 1, 0);
            fclose(lf);
            nvdb_grid *gg = NULL;
            CHECK(nvdb_grid_open(liar, "density", NVDB_SCALAR, &gg, &err) == HZ_OK, "lying statistics: %s", err.message);
            if (gg) {
                CHECK(nvdb_grid_widened_nodes(gg) >= 2, "only %d nodes widened", nvdb_grid_widened_nodes(gg));
                check_ranges("lying statistics", gg, nvdb_grid_bounds(gg), 4000, 22);
                float l, h;
                nvdb_grid_range(gg, nvdb_grid_bounds(gg), &l, &h);
                CHECK(h >= 9, "whole-grid max %g, the voxels reach 9", h);
                nvdb_grid_close(gg);
            }
            free(bad);
        }
        CHECK(nvdb_grid_open(multi, "temperature", NVDB_SCALAR, &g, &err) == HZ_OK, "temperature: %s", err.message);
        if (g) {
            float t = nvdb_grid_sample(g, v3(0.5f * 5.5f + 10, 0.25f * 5 - 3, 2.0f * 5 + 1));
            CHECK(fabsf(t - 2000) < 1e-3f, "temperature midway reads %g, wants 2000", t);
            nvdb_grid_close(g);
        }
        CHECK(nvdb_grid_open(multi, "vel", NVDB_VEC3, &g, &err) == HZ_OK, "vel: %s", err.message);
        if (g) {
            vec3 v = nvdb_grid_sample_vec3(g, v3(0.5f * 5.5f + 10, 0.25f * 5 - 3, 2.0f * 5 + 1));
            CHECK(fabsf(v.x - 2) < 1e-6f && fabsf(v.y) < 1e-6f && fabsf(v.z - 2) < 1e-6f, "vel midway (%g %g %g), wants (2 0 2)", v.x, v.y, v.z);
            float l, h;
            nvdb_grid_range(g, nvdb_grid_bounds(g), &l, &h);
            CHECK(h >= sqrtf(14) && h < sqrtf(14) + 1e-4f, "vel range max %g, wants |(1,2,3)| = %g", h, sqrtf(14));
            check_ranges("vel", g, nvdb_grid_bounds(g), 2000, 23);
            nvdb_grid_close(g);
        }
        struct { const char *name; int kind; const char *want; } errs[] = {
            {"nope", NVDB_SCALAR, "grid \"nope\" not found (grids: \"density\", \"temperature\", \"vel\", \"flags\", \"sdf\")"},
            {"vel", NVDB_SCALAR, "grid \"vel\" holds vec3f values, not scalars"},
            {"density", NVDB_VEC3, "grid \"density\" holds float values, not vectors"},
            {"flags", NVDB_SCALAR, "grid \"flags\" holds int32 values, not scalars"},
            {"sdf", NVDB_SCALAR, "grid \"sdf\" is a level set, not a fog volume"},
        };
        for (size_t e = 0; e < sizeof errs / sizeof errs[0]; ++e) {
            g = NULL;
            hz_status s = nvdb_grid_open(multi, errs[e].name, errs[e].kind, &g, &err);
            CHECK(s == HZ_ERR_INVALID && g == NULL && strstr(err.message, errs[e].want) && !strncmp(err.message, multi, strlen(multi)),
                  "opening \"%s\": %s (wants \"%s\")", errs[e].name, err.message, errs[e].want);
        }
        /* an unnamed grid alone in a file answers to "density" only */
        const char *unnamed = build_path("unnamed.nvdb");
        f = fopen(unnamed, "wb");
        file_grid un[1] = {{"", gt, st}};
        append_segment(f, un, 1, 1);
        fclose(f);
        CHECK(nvdb_grid_open(unnamed, "density", NVDB_SCALAR, &g, &err) == HZ_OK, "unnamed as density: %s", err.message);
        nvdb_grid_close(g);
        CHECK(nvdb_grid_open(unnamed, "temperature", NVDB_SCALAR, &g, &err) == HZ_ERR_INVALID &&
                  strstr(err.message, "grid \"temperature\" not found (grids: \"\")"),
              "unnamed as temperature: %s", err.message);
        free(gd);
        free(gt);
        free(gv);
        free(gi);
        free(gl);
    }

    /* ---- blackbody: unit luminance; 6500 K near white; 2000 K reddish; table == exact */
    {
        vec3 w = bb_rgb(6500), r2 = bb_rgb(2000), b = bb_rgb(20000);
        CHECK(fabsf(v3_lum(w) - 1) < 1e-3f && fabsf(v3_lum(r2) - 1) < 1e-3f && fabsf(v3_lum(b) - 1) < 1e-3f,
              "luminances %g %g %g", v3_lum(w), v3_lum(r2), v3_lum(b));
        CHECK(fabsf(w.x - 1) < 0.06f && fabsf(w.y - 1) < 0.06f && fabsf(w.z - 1) < 0.06f, "6500 K is (%g %g %g), not near white", w.x, w.y, w.z);
        CHECK(r2.x > r2.y && r2.y > r2.z, "2000 K is (%g %g %g), not reddish", r2.x, r2.y, r2.z);
        CHECK(b.z > b.y && b.y > b.x, "20000 K is (%g %g %g), not bluish", b.x, b.y, b.z);
        vec3 z = bb_rgb(0), zn = bb_rgb(-5), nn = bb_rgb(NAN);
        CHECK(v3_is_zero(z) && v3_is_zero(zn) && v3_is_zero(nn), "T <= 0 is not black");
        float worst = 0;
        for (float t = 1000; t <= 40000; t *= 1.0137f) {
            vec3 a = bb_rgb(t), e = bb_rgb_exact(t);
            worst = fmaxf(worst, fmaxf(fabsf(a.x - e.x), fmaxf(fabsf(a.y - e.y), fabsf(a.z - e.z))));
        }
        CHECK(worst < 5e-3f, "blackbody table off the exact integral by %g", worst);
    }

    /* ---- renders: nanovdb vs the same voxels as a dense grid; blosc, zip, fp16 */
    {
        /* dense: voxels [0,112] x [1,224] x [0,113] (a zero margin around the active bbox),
           bounds reaching half a voxel past the outermost centres */
        int x0 = lo[0] - 1, y0 = lo[1] - 1, z0 = lo[2] - 1, nx = hi[0] - lo[0] + 3, ny = hi[1] - lo[1] + 3, nz = hi[2] - lo[2] + 3;
        float *vals = malloc((size_t)nx * ny * nz * sizeof *vals);
        pnanovdb_readaccessor_t acc;
        pnanovdb_readaccessor_init(&acc, ref.root);
        for (int k = 0; k < nz; ++k)
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i) vals[((size_t)k * ny + j) * nx + i] = ref_voxel(&ref, &acc, x0 + i, y0 + j, z0 + k);
        const char *raw = build_path("smoke1_dense.raw");
        write_all(raw, vals, (size_t)nx * ny * nz * sizeof *vals);
        free(vals);
        char dj[1024], buf[4096];
        snprintf(dj, sizeof dj,
                 "{\"type\": \"dense\", \"resolution\": [%d, %d, %d], \"bounds\": [[%g, %g, %g], [%g, %g, %g]], \"file\": \"%s\"}",
                 nx, ny, nz, x0 - 0.5, y0 - 0.5, z0 - 0.5, x0 + nx - 0.5, y0 + ny - 0.5, z0 + nz - 0.5, raw);
        /* 128 samples: enough that sampling half a voxel off fails the comparison */
        hz_scene *dense = render_file("nvdb_dense", volume_scene(buf, sizeof buf, 128, dj, ORTHO));
        hz_scene *sd = render_file("nvdb_blosc128", volume_scene(buf, sizeof buf, 128, "{\"type\": \"nanovdb\", \"file\": \"" BLOSC "\"}", ORTHO));
        hz_scene *sb = render_file("nvdb_blosc", volume_scene(buf, sizeof buf, 16, "{\"type\": \"nanovdb\", \"file\": \"" BLOSC "\"}", ORTHO));
        hz_scene *sz = render_file("nvdb_zip", volume_scene(buf, sizeof buf, 16, "{\"type\": \"nanovdb\", \"file\": \"" DATA "smoke1_zip.nvdb\"}", ORTHO));
        hz_scene *sf = render_file("nvdb_fp16", volume_scene(buf, sizeof buf, 16, "{\"type\": \"nanovdb\", \"file\": \"" DATA "smoke1_fp16.nvdb\", \"grid\": \"density\"}", ORTHO));
        CHECK(dense && sd && sb && sz && sf, "a render failed");
        if (dense && sd && sb && sz && sf) {
            compare_images("nanovdb vs dense", sd, dense, 4);
            compare_images("fp16 vs float", sf, sb, 4);
            int same = 1;
            for (int y = 0; y < hz_film_height(sb); ++y)
                for (int x = 0; x < hz_film_width(sb); ++x) {
                    double ma[4], va[4], mb[4], vb[4];
                    hz_film_pixel(sb, x, y, ma, va);
                    hz_film_pixel(sz, x, y, mb, vb);
                    for (int c = 0; c < 4; ++c) same &= ma[c] == mb[c];
                }
            CHECK(same, "blosc and zip render differently (the same grid, the same seed)");
            double m[4], v[4], sum = 0;
            for (int x = 0; x < hz_film_width(sb); ++x) {
                hz_film_pixel(sb, x, hz_film_height(sb) / 2, m, v);
                sum += m[3];
            }
            CHECK(sum > 1, "the smoke is missing from the image (alpha along the middle row %g)", sum);
        }
        hz_scene_free(dense);
        hz_scene_free(sd);
        hz_scene_free(sb);
        hz_scene_free(sz);
        hz_scene_free(sf);
    }

    free(ref.words);
    nvdb_grid_close(blosc);
    nvdb_grid_close(zip);
    nvdb_grid_close(fp16);
    return tl_finish("test_nanovdb");
}
