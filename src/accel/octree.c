/* octree: build of the implicit aggregate octree (level by level, in parallel, with
   de-duplicated lists; split where the cost model says a ray pays less for the children,
   above the data's finest voxel, best-first under a node budget), its ray-order walk with
   coalesced segments and stopped descents, point location and statistics. */
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "mem.h"
#include "error.h"
#include "accel.h"
#include "listpool.h"
#include "octcost.h"
#include "volume.h"

/* ---------------------------------------------------------------- shared geometry */

static inline float comp(vec3 v, int k) { return k == 0 ? v.x : (k == 1 ? v.y : v.z); }

/* 2^-d for the depths a tree may have, and one more for a deepest node's mid planes */
static const float POW2_NEG[OCT_MAX_DEPTH + 2] = {
    0x1p-0f,  0x1p-1f,  0x1p-2f,  0x1p-3f,  0x1p-4f,  0x1p-5f,  0x1p-6f,  0x1p-7f,
    0x1p-8f,  0x1p-9f,  0x1p-10f, 0x1p-11f, 0x1p-12f, 0x1p-13f, 0x1p-14f, 0x1p-15f,
    0x1p-16f, 0x1p-17f, 0x1p-18f, 0x1p-19f, 0x1p-20f, 0x1p-21f};

/* The one place a split plane is computed: build, walk and point location all call it, so a
   node's box in the walk is bit for bit the box its bounds were computed over. */
static inline float plane_at(const oct_tree *t, int k, uint32_t x, int d) {
    /* x <= 2^21: exact as an int and as a float (the signed conversion is the cheap one) */
    return t->org[k] + t->ext[k] * ((float)(int32_t)x * POW2_NEG[d]);
}

box3 oct_cell_box(const oct_tree *t, const uint32_t c[3], int d) {
    box3 b;
    b.lo = v3(plane_at(t, 0, c[0], d), plane_at(t, 1, c[1], d), plane_at(t, 2, c[2], d));
    b.hi = v3(plane_at(t, 0, c[0] + 1, d), plane_at(t, 1, c[1] + 1, d), plane_at(t, 2, c[2] + 1, d));
    return b;
}

/* bfloat16 of a bound >= 0: the float's upper 16 bits, rounded up (a majorant) or down (a
   minorant; truncation, the bits being those of a positive number). */
static inline uint16_t bf16_up(float x) {
    if (!(x > 0)) return 0;
    uint32_t u;
    memcpy(&u, &x, sizeof u);
    return (uint16_t)((u >> 16) + ((u & 0xFFFFu) != 0));
}
static inline uint16_t bf16_down(float x) {
    if (!(x > 0)) return 0;
    uint32_t u;
    memcpy(&u, &x, sizeof u);
    return (uint16_t)(u >> 16);
}
static inline float bf16_float(uint16_t h) {
    uint32_t u = (uint32_t)h << 16;
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

/* The line holding node id n for class c (the root's is t->root), and n's slot in it. */
static inline oct_group *line_of(oct_tree *t, int c, uint32_t n) {
    return n < OCT_FIRST_CHILD ? &t->root[c] : &t->grp[c][n / 8 - 1];
}
static inline const oct_group *cline_of(const oct_tree *t, int c, uint32_t n) {
    return n < OCT_FIRST_CHILD ? &t->root[c] : &t->grp[c][n / 8 - 1];
}
static inline int slot_of(uint32_t n) { return (int)(n & 7u); }

static void set_link(oct_tree *t, uint32_t n, uint32_t link) {
    for (int c = 0; c < RAY_CLASSES; ++c) line_of(t, c, n)->link[slot_of(n)] = link;
}

oct_range oct_node_range(const oct_tree *t, int c, uint32_t node) {
    const oct_group *g = cline_of(t, c, node);
    oct_range r = {bf16_float(g->min[slot_of(node)]), bf16_float(g->max[slot_of(node)])};
    return r;
}

uint32_t oct_node_link(const oct_tree *t, uint32_t node) { return cline_of(t, 0, node)->link[slot_of(node)]; }

double oct_split_measure(const oct_tree *t, uint32_t node, box3 box) {
    double w = 0;
    /* Largest over the classes: the node is shared by every class that walks it, and a leaf
       is only good when each class's null-collision depth (max - min)·diag is below T; a
       class seeing less (say, shadow rays with a volume hidden from them) then gets a finer
       subdivision than it needs, which costs it segments but never evaluations. */
    for (int c = 0; c < RAY_CLASSES; ++c) {
        oct_range r = oct_node_range(t, c, node);
        double d = (double)r.max - (double)r.min;
        if (d > w) w = d;
    }
    double span = ((double)t->span[node][1] - (double)t->span[node][0]) / 255.0;
    if (span < 0) span = 0;
    return w * (double)box_diag(box) * span;
}

size_t oct_default_max_bytes(void) {
    /* a sixteenth: the build's own level arrays take a few times the tree's bytes while it
       runs, and the limit must hold them beside the grids and films */
    size_t cap = (size_t)256 << 20, lim = mem_limit();
    return lim && lim / 16 < cap ? lim / 16 : cap;
}

/* ---------------------------------------------------------------- members in time */

/* A moving member's occupancy is tracked over TBINS equal bins of the shutter: a heap of
   swept boxes (node 1 the whole shutter, node j's children 2j and 2j + 1, leaf k at
   TBINS + k), so a node finds the first and last bins a volume can touch it in by a short
   descent. 128 bins are two span bytes each: finer bins would buy little, the spans being
   one byte. Ranges are taken per range bin (a heap level of at most RANGE_BINS_MAX bins,
   moving_range), each from the union of SUB_BINS sub-bins one to two levels down. On the
   motion bench (bench/run_motion.sh) SUB_BINS = 4 built the swarm 30% faster than 16 (one
   box per leaf) for 7% more density evaluations, and 1 cost 27% more evaluations. */
enum { TBINS = 128, RANGE_BINS_MAX = 64, RANGE_BINS_PER_NODE = 8, SUB_BINS = 4 };

/* heap levels with an inverse bound: the range bins' and their sub-bins' */
#define INV_BINS (RANGE_BINS_MAX * SUB_BINS < TBINS ? RANGE_BINS_MAX * SUB_BINS : TBINS)

/* What the build knows of one member volume in the octree's space. */
typedef struct member {
    box3 bounds;   /* support in build space, swept over the shutter */
    int moving;    /* its placement in build space changes during the shutter */
    float travel;  /* moving: how far it goes over the shutter (build-space units) */
    box3 *bins;    /* moving: 2 · TBINS swept boxes, the heap above (slot 0 unused) */
    xf_inv_bound *inv; /* moving: how build-space boxes map to local space over the heap's
                          nodes down to INV_BINS bins (slots 1 .. 2 · INV_BINS − 1) */
} member;

static float bin_time(float sh0, float sh1, int k) {
    return k >= TBINS ? sh1 : sh0 + (sh1 - sh0) * ((float)k / (float)TBINS);
}

/* First (last when `last`) leaf bin under heap node j whose box meets b, or -1. */
static int edge_bin(const box3 *bins, box3 b, int j, int last) {
    if (!box_overlaps(bins[j], b)) return -1;
    if (j >= TBINS) return j - TBINS;
    int r = edge_bin(bins, b, 2 * j + last, last);
    return r >= 0 ? r : edge_bin(bins, b, 2 * j + 1 - last, last);
}

enum { CHUNK = 32 };

/* Range of a moving member over node box b during its occupied bins [k0, k1]. The shutter
   is cut into nb range bins, more when the volume travels far compared with the node (up to
   RANGE_BINS_MAX), so that a small node sees the density near where the volume is while it
   is there rather than all that its preimage sweeps through in the whole shutter; but never
   so many that more than about RANGE_BINS_PER_NODE of them cover the occupied bins (a small
   node that a large volume crosses would otherwise cost a range query per bin of a long
   crossing). Each range bin's local box comes from its heap node's inverse bound. The
   minorant is kept only when the volume is there for the whole shutter. */
static void moving_range(const volume *v, const member *mb, box3 b, int k0, int k1, float *lo, float *hi) {
    int nb = 1, occupied = k1 - k0 + 1;
    float d = box_diag(b);
    while (nb < RANGE_BINS_MAX && mb->travel > (float)nb * 0.5f * d &&
           2 * nb * occupied <= (RANGE_BINS_PER_NODE - 1) * TBINS)
        nb *= 2;
    int w = TBINS / nb, all = k0 == 0 && k1 == TBINS - 1;
    float l = INFINITY, h = 0;
    for (int j = k0 / w; j <= k1 / w; ++j) {
        if (!box_overlaps(mb->bins[nb + j], b)) { /* not near the node during this bin */
            all = 0;
            continue;
        }
        /* the range bin's local box: the union of its SUB_BINS sub-bins' (those near the node),
           each dilated for a SUB_BINS-th of the bin's motion, so that it follows the path of
           the node through local space instead of a ball around its middle */
        int sub = SUB_BINS;
        while (nb * sub > INV_BINS) sub /= 2;
        box3 lb = box_empty();
        int ok = 1;
        for (int q = 0; q < sub && ok; ++q) {
            int hn = nb * sub + j * sub + q;
            if (sub > 1 && !box_overlaps(mb->bins[hn], b)) {
                all = 0; /* away from the node for a while: no minorant */
                continue;
            }
            ok = mb->inv[hn].ok;
            if (ok) lb = box_union(lb, xf_inv_bound_box(&mb->inv[hn], b));
        }
        float bl, bh;
        if (ok) {
            dens_range(&v->density, lb, &bl, &bh);
        } else {
            dens_range(&v->density, v->density.bounds, &bl, &bh); /* anywhere in the volume */
            bl = 0;
        }
        bl *= v->density_scale;
        bh *= v->density_scale;
        l = bl < l ? bl : l;
        h = bh > h ? bh : h;
    }
    *lo = all && l < INFINITY ? l : 0;
    *hi = h;
}

/* A velocity-blurred volume's width leaves the split rule in nodes whose diagonal is below
   this fraction of the diagonal of the growth its ranges take (vol_blur_reach). On the
   velocity bench (docs/performance.md: smoke1 in a swirling flow of up to 10 voxels a
   frame) fractions 1/16, 1/8, 1/4, 1/2 and 1 gave 8.1, 8.4, 9.1, 10.9 and 13.2 density
   evaluations per camera ray from trees of 6.7, 1.6, 0.46, 0.17 and 0.07 s of build; without
   the rule the tree grew to 17.6 M nodes (31 to 49 s of build, 1.2 GB) for 7.9. */
#define BLUR_SPLIT_FRACTION 0.25f

/* ---------------------------------------------------------------- level evaluation */

/* A node of the level being evaluated: its box, the candidates its parent passed down, its
   id, and its parent's split priority (a child's never exceeds it). */
typedef struct lvl_node {
    uint32_t c[3];            /* integer coordinates at the level's depth (its box: oct_cell_box) */
    const uint32_t *cand;
    uint32_t ncand;
    uint32_t node;
    float ppr;
} lvl_node;

/* What evaluating it produced beside what it wrote into the tree (its bounds in its
   parent's lines, its span, its cost as a leaf: each node its own slots). */
typedef struct lvl_out {
    size_t off;                        /* its list: in thread buffer buf, from off, n long */
    uint32_t n;
    uint16_t buf;
    uint8_t want;                      /* the rule (and depth, voxel bound) would split it */
    uint8_t voxel;                     /* the voxel bound refused a split the rule wanted */
    uint8_t cls;                       /* cost class of its list (octcost_class) */
    float icost;                       /* a ray crossing it pays this to descend it */
    float reach;                       /* the share of its chord a ray crossing it gets through
                                          before tracking stops it: its children's weight */
    float pr;                          /* split priority: reach · what splitting may save */
    uint32_t list;                     /* its list's pool offset (the serial pass) */
} lvl_out;

typedef struct build_ctx {
    const accel_input *s;
    oct_tree *t;              /* the nodes' bounds and spans go straight into it */
    float *lcost;             /* per node id: cost as a leaf (bstate.lcost) */
    const member *mem;        /* per scene volume (members filled) */
    const double *veval;      /* per scene volume: cost of one evaluation (octcost_eval) */
    const double *vvox;       /* per scene volume: its finest voxel in build space, 0: analytic */
    const motion *frame;      /* build space: NULL = world, else the camera's rigid frame */
    float sh0, sh1;           /* shutter */
    float pad;                /* camera space: node boxes grow by this for ranges (rounding
                                 of the world-to-frame map in walks) */
    int spans;                /* fill time spans (0: every node the whole shutter) */
    const lvl_node *in;
    lvl_out *out;
    size_t n;                 /* nodes in the level */
    ubuf *bufs;               /* one per thread, this level's lists */
    int automatic;            /* the cost model; else the threshold rule */
    double threshold;
    double reach;             /* chance that a ray crossing the root crosses a node of this
                                 level: area ratio, 4^-depth */
    int depth, max_depth;
    atomic_size_t next;       /* next node to hand out */
    atomic_int failed;
} build_ctx;

/* Classes weigh alike in the cost model: a scattering path walks a camera ray, then about as
   many shadow rays as indirect ones (docs/performance.md has the counts). */
#define CLASS_WEIGHT (1.0 / RAY_CLASSES)

/* Volume of a ∩ b over the volume of a (a non-empty). */
static double overlap_fraction(box3 a, box3 b) {
    box3 c = box_intersect(a, b);
    if (box_is_empty(c)) return 0;
    vec3 sa = box_size(a), sc = box_size(c);
    double va = (double)sa.x * sa.y * sa.z;
    return va > 0 ? fmin(1.0, (double)sc.x * sc.y * sc.z / va) : 1.0;
}

/* How far a ray is expected to get through a node of chord c whose extinction is at least m:
   tracking stops at a real collision (delta tracking) or by Russian roulette (ratio
   tracking) once the transmittance is small. */
static double effective_chord(double c, double m) {
    return m * c > 1e-6 ? -expm1(-m * c) / m : c;
}

static int eval_node(build_ctx *x, int tid, size_t i) {
    const lvl_node *nd = &x->in[i];
    const accel_input *s = x->s;
    oct_tree *t = x->t;
    const box3 box = oct_cell_box(t, nd->c, x->depth);
    ubuf *b = &x->bufs[tid];
    if (!ubuf_reserve(b, nd->ncand)) return 0;
    size_t off = b->n;
    double lo[RAY_CLASSES] = {0}, hi[RAY_CLASSES] = {0};
    double fixed[RAY_CLASSES] = {0}; /* width of velocity-blurred volumes no split can narrow */
    int any_fixed = 0;
    float diag = box_diag(box);
    box3 rb = x->pad > 0 ? (box3){v3_sub(box.lo, v3s(x->pad)), v3_add(box.hi, v3s(x->pad))} : box;
    int kmin = TBINS, kmax = -1; /* occupied time bins, over the listed volumes */
    double ceval = octcost_k.collision, clist = octcost_k.collision, voxel = INFINITY;
    for (uint32_t k = 0; k < nd->ncand; ++k) {
        uint32_t vi = nd->cand[k];
        const volume *v = &s->volumes[vi];
        const member *mb = &x->mem[vi];
        if (!box_overlaps(mb->bounds, rb)) continue;
        float vl, vh;
        int k0 = 0, k1 = TBINS - 1;
        if (!mb->moving) {
            vol_range_frame(v, x->frame, rb, x->sh0, x->sh1, &vl, &vh);
        } else {
            k0 = edge_bin(mb->bins, rb, 1, 0);
            k1 = edge_bin(mb->bins, rb, 1, 1);
            if (k0 < 0 || k1 < 0) continue; /* never there during the shutter */
            moving_range(v, mb, rb, k0, k1, &vl, &vh);
        }
        /* a volume that is provably 0 over the node would only cost the tracker evaluations
           that read 0 (and the segment contract lists volumes that may be non-zero) */
        if (!(vh > 0)) continue;
        kmin = k0 < kmin ? k0 : kmin;
        kmax = k1 > kmax ? k1 : kmax;
        b->v[b->n++] = vi;
        /* a point of the node costs every listed volume its bounds test, and the ones whose
           bounds hold it an evaluation */
        ceval += octcost_k.list + overlap_fraction(box, mb->bounds) * x->veval[vi];
        clist += octcost_k.list + x->veval[vi];
        voxel = fmin(voxel, x->vvox[vi]);
        /* a velocity-blurred density's range over a node is taken over the node grown by the
           displacement: once the node is smaller than that growth, its children's ranges are
           its own, and the split rule leaves the volume's width out */
        int fix = v->density.vel && diag < BLUR_SPLIT_FRACTION * vol_blur_reach(v, x->frame, rb, x->sh0, x->sh1);
        any_fixed |= fix;
        for (int c = 0; c < RAY_CLASSES; ++c)
            if (v->visibility & (1u << c)) {
                lo[c] += vl > 0 ? vl : 0;
                hi[c] += vh;
                if (fix) fixed[c] += (double)vh - (vl > 0 ? vl : 0);
            }
    }
    lvl_out *o = &x->out[i];
    o->buf = (uint16_t)tid;
    o->off = off;
    o->want = o->voxel = 0;
    o->icost = o->pr = 0;
    o->reach = 1;
    o->list = 0;
    const uint32_t node = nd->node;
    const int sl = slot_of(node);
    float flo[RAY_CLASSES], fhi[RAY_CLASSES]; /* the bounds rounded outward to float */
    int any = 0;
    for (int c = 0; c < RAY_CLASSES; ++c) {
        flo[c] = seg_round_down(lo[c]);
        fhi[c] = seg_round_up(hi[c]);
        any |= hi[c] > 0;
        oct_group *l = line_of(t, c, node);
        l->max[sl] = bf16_up(fhi[c]);
        l->min[sl] = bf16_down(flo[c]);
        /* a bfloat16 majorant 0 must mean nothing there: a tiny positive one rounds up */
        if (fhi[c] > 0 && !l->max[sl]) l->max[sl] = 1;
    }
    /* the occupied bins [kmin, kmax] cover shutter fractions [kmin, kmax + 1] / TBINS:
       rounded outward to bytes of 255ths, so a time is rejected only when surely outside */
    uint8_t *span = t->span[node];
    span[0] = 0;
    span[1] = 255;
    if (x->spans && kmax >= kmin && any) {
        span[0] = (uint8_t)(255 * kmin / TBINS);
        span[1] = (uint8_t)((255 * (kmax + 1) + TBINS - 1) / TBINS);
    }
    x->lcost[node] = 0;
    o->cls = (uint8_t)octcost_class(clist);
    if (!any) {
        b->n = off; /* nothing any class sees: an empty leaf */
        o->n = 0;
        o->cls = 0;
        return 1;
    }
    o->n = (uint32_t)(b->n - off);

    /* The cost model, per ray crossing the node: as a leaf, a segment and the density
       evaluations its majorant makes along the expected chord (delta tracking evaluates at
       rate max, residual ratio tracking, the shadow rays', at max − min); as an inner node,
       the descent, then its children (each crossed with chance 1/4, octcost_chord). Classes
       that see nothing here, and times outside the node's span, pay nothing. */
    double chord = octcost_chord(box), f = ((double)span[1] - (double)span[0]) / 255.0, pot = 0, lcost = 0;
    double mlive = INFINITY; /* the least minorant of a class that sees something here */
    for (int c = 0; c < RAY_CLASSES; ++c) {
        if (!(hi[c] > 0)) continue;
        double w = CLASS_WEIGHT * f, l = effective_chord(chord, lo[c]);
        mlive = fmin(mlive, lo[c]);
        double rate = c == RAY_SHADOW ? hi[c] - lo[c] : hi[c];
        lcost += w * (octcost_k.seg + ceval * rate * l);
        o->icost += (float)(w * octcost_k.node);
        /* at best the children's bounds are tight: no split saves more than the width's
           evaluations, and one that leaves every child live (min > 0) adds a segment */
        double width = hi[c] - lo[c] - fixed[c];
        pot += w * (ceval * (width > 0 ? width : 0) * l - octcost_k.node - (lo[c] > 0 ? octcost_k.seg : 0));
    }
    o->reach = (float)(chord > 0 && isfinite(mlive) ? effective_chord(chord, mlive) / chord : 1);
    double measure = 0;
    if (x->automatic) {
        o->want = pot > 0;
    } else {
        double w = 0;
        for (int c = 0; c < RAY_CLASSES; ++c) {
            double d = (double)fhi[c] - (double)flo[c] - (any_fixed ? fixed[c] : 0);
            if (d > w) w = d;
        }
        measure = w * (double)diag * f;
        o->want = measure > x->threshold;
    }
    o->want &= x->depth < x->max_depth;
    /* the data's bound: no child smaller than the finest voxel of the grids it holds
       (voxel is 0, no bound, when an analytic density is listed) */
    x->lcost[node] = (float)lcost;
    vec3 ext = box_size(box);
    if (o->want && 0.5 * v3_maxc(ext) < voxel) {
        o->want = 0;
        o->voxel = 1;
    }
    if (o->want) {
        double pr = x->reach * (x->automatic ? pot : measure);
        o->pr = (float)(pr < nd->ppr ? pr : nd->ppr);
    }
    return 1;
}

static void run_chunks(build_ctx *x, int tid) {
    for (;;) {
        if (atomic_load(&x->failed)) return;
        size_t i0 = atomic_fetch_add(&x->next, (size_t)CHUNK);
        if (i0 >= x->n) return;
        size_t i1 = i0 + CHUNK < x->n ? i0 + CHUNK : x->n;
        for (size_t i = i0; i < i1; ++i)
            if (!eval_node(x, tid, i)) {
                atomic_store(&x->failed, 1);
                return;
            }
    }
}

typedef struct worker_arg { build_ctx *x; int tid; } worker_arg;

static void *worker(void *p) {
    worker_arg *w = p;
    run_chunks(w->x, w->tid);
    return NULL;
}

/* Evaluates every node of the level. Each node's result depends only on its own inputs and
   is written to its own slot, so the tree is the same whatever the thread count. */
static int eval_level(build_ctx *x, int nthreads) {
    atomic_init(&x->next, 0);
    atomic_init(&x->failed, 0);
    int want = nthreads;
    if ((size_t)want > x->n / CHUNK) want = (int)(x->n / CHUNK); /* small levels: no threads */
    if (want < 1) want = 1;
    pthread_t th[64];
    worker_arg args[64];
    int started = 0;
    for (int k = 1; k < want; ++k) {
        args[k].x = x;
        args[k].tid = k;
        if (mem_thread_create(&th[k], worker, &args[k]) != 0) break; /* fewer threads is fine; on the caller's memory account */
        started = k;
    }
    run_chunks(x, 0);
    for (int k = 1; k <= started; ++k) pthread_join(th[k], NULL);
    return !atomic_load(&x->failed);
}

/* ---------------------------------------------------------------- the tree being built */

/* What the build keeps per group beside the tree, for the budget and the cost model's
   bottom-up pass. */
typedef struct bstate {
    size_t cap;               /* groups the arrays hold */
    float *lcost;             /* per node id: cost as a leaf; an inner node's best cost once
                                 the bottom-up pass has been there */
    float *gprio;             /* per group: its parent's split priority */
    float *gicost;            /* per group: its parent's descent cost */
    float *greach;            /* per group: its parent's reach (lvl_out.reach) */
    uint32_t *gparent;        /* per group: its parent's node id */
    uint8_t *gdepth;          /* per group: its nodes' depth */
    uint8_t *gfail;           /* per group: levels in a row, ending at its parent's split,
                                 whose split did not pay at its first level (lookahead) */
    ubuf pool;                /* the list pool */
    intern_tab tab;
} bstate;

/* Moves an aligned array to a larger aligned block (mem_realloc keeps no alignment). */
static void *grow_aligned(void *old, size_t used, size_t n) {
    void *p = mem_alloc_aligned(64, n);
    if (!p) return NULL;
    if (old) memcpy(p, old, used);
    mem_free(old);
    return p;
}

/* Room for n groups (and node ids up to 8·(n + 1)). */
static int reserve_groups(oct_tree *t, bstate *b, size_t n) {
    if (n <= b->cap) return 1;
    size_t c = b->cap ? b->cap : 64;
    while (c < n) c *= 2;
    for (int k = 0; k < t->nlines; ++k) {
        oct_group *g = grow_aligned(t->grp[k], b->cap * sizeof *g, c * sizeof *g);
        if (!g) return 0;
        t->grp[k] = g;
    }
    for (int k = t->nlines; k < RAY_CLASSES; ++k) t->grp[k] = t->grp[0];
    size_t ids = 8 * (c + 1), old_ids = 8 * (b->cap + 1);
    uint8_t(*sp)[2] = mem_realloc(t->span, ids * sizeof *sp);
    if (!sp) return 0;
    if (!b->cap) memset(sp, 0, 8 * sizeof *sp); /* the root and its padding */
    t->span = sp;
    float *lc = mem_realloc(b->lcost, ids * sizeof *lc);
    if (!lc) return 0;
    if (!b->cap) memset(lc, 0, 8 * sizeof *lc);
    b->lcost = lc;
    (void)old_ids;
    uint32_t *gl = mem_realloc(t->glist, c * sizeof *gl);
    if (!gl) return 0;
    t->glist = gl;
    float *gp = mem_realloc(b->gprio, c * sizeof *gp);
    if (!gp) return 0;
    b->gprio = gp;
    float *gi = mem_realloc(b->gicost, c * sizeof *gi);
    if (!gi) return 0;
    b->gicost = gi;
    float *gr = mem_realloc(b->greach, c * sizeof *gr);
    if (!gr) return 0;
    b->greach = gr;
    uint32_t *pa = mem_realloc(b->gparent, c * sizeof *pa);
    if (!pa) return 0;
    b->gparent = pa;
    uint8_t *gd = mem_realloc(b->gdepth, c * sizeof *gd);
    if (!gd) return 0;
    b->gdepth = gd;
    uint8_t *gf = mem_realloc(b->gfail, c * sizeof *gf);
    if (!gf) return 0;
    b->gfail = gf;
    b->cap = c;
    return 1;
}

static size_t tree_bytes(const oct_tree *t, size_t groups, size_t pool_words) {
    return sizeof t->root + groups * OCT_GROUP_BYTES(t->nlines) + pool_words * sizeof(uint32_t);
}

/* Pool offset of v[0..n) with cost class cls in its count word. */
static uint32_t intern(bstate *b, const uint32_t *v, uint32_t n, int cls, uint32_t *distinct) {
    uint32_t off = lp_intern(&b->tab, &b->pool, v, n, OCT_LEAF, distinct);
    if (off != UINT32_MAX && n) b->pool.v[off] |= (uint32_t)cls << OCT_LIST_CLASS_SHIFT;
    return off;
}

/* Rebuilds the pool from the lists still referenced (leaves' links, the groups' stop lists,
   and `extra`), so that what pruning left unreferenced is not counted. 0: out of memory. */
static int repool(oct_tree *t, bstate *b, uint32_t *extra, size_t nextra) {
    ubuf pool = {0};
    intern_tab tab = {0};
    uint32_t distinct = 1;
    int ok = ubuf_reserve(&pool, 1);
    if (ok) pool.v[pool.n++] = 0;
    /* old pool offset to new, for the references below */
#define REMAP(off)                                                                                     \
    do {                                                                                               \
        const uint32_t *l_ = b->pool.v + (off);                                                        \
        uint32_t n_ = l_[0] & OCT_LIST_COUNT, c_ = l_[0] >> OCT_LIST_CLASS_SHIFT;                      \
        uint32_t o_ = n_ ? lp_intern(&tab, &pool, l_ + 1, n_, OCT_LEAF, &distinct) : 0;                \
        if (o_ == UINT32_MAX) ok = 0;                                                                  \
        else {                                                                                         \
            if (n_) pool.v[o_] |= c_ << OCT_LIST_CLASS_SHIFT;                                          \
            (off) = o_;                                                                                \
        }                                                                                              \
    } while (0)
    for (uint32_t n = 0; ok && n < (t->ngroups ? 8 * (t->ngroups + 1) : 1); ++n) {
        if (n > 0 && n < OCT_FIRST_CHILD) continue;
        uint32_t link = oct_node_link(t, n);
        if (!(link & OCT_LEAF)) continue;
        uint32_t off = link & ~OCT_LEAF;
        REMAP(off);
        if (ok) set_link(t, n, OCT_LEAF | off);
    }
    for (uint32_t g = 0; ok && g < t->ngroups; ++g) REMAP(t->glist[g]);
    for (size_t i = 0; ok && i < nextra; ++i) REMAP(extra[i]);
#undef REMAP
    if (!ok) {
        mem_free(pool.v);
        mem_free(tab.slot);
        return 0;
    }
    mem_free(b->pool.v);
    mem_free(b->tab.slot);
    b->pool = pool;
    b->tab = tab;
    t->distinct_lists = distinct;
    return 1;
}

/* Removes the groups marked in cut (their parents become leaves holding their own lists)
   and every group below them, keeping breadth-first order; newidx gets each group's new
   index, or UINT32_MAX. */
static void compact(oct_tree *t, bstate *b, const uint8_t *cut, uint32_t *newidx) {
    uint32_t n = 0;
    for (uint32_t g = 0; g < t->ngroups; ++g) {
        uint32_t p = b->gparent[g];
        uint32_t pg = p / 8 - 1;
        if (p >= OCT_FIRST_CHILD && newidx[pg] == UINT32_MAX) { /* an ancestor went */
            newidx[g] = UINT32_MAX;
            continue;
        }
        uint32_t np = p < OCT_FIRST_CHILD ? p : 8 * (newidx[pg] + 1) + (p & 7);
        uint32_t old = oct_node_link(t, np);
        if (cut[g]) {
            newidx[g] = UINT32_MAX;
            set_link(t, np, OCT_LEAF | t->glist[g]);
            continue;
        }
        newidx[g] = n;
        if (n != g) {
            for (int c = 0; c < t->nlines; ++c) t->grp[c][n] = t->grp[c][g];
            memcpy(t->span[8 * (n + 1)], t->span[8 * (g + 1)], 8 * sizeof *t->span);
            memcpy(b->lcost + 8 * (n + 1), b->lcost + 8 * (g + 1), 8 * sizeof *b->lcost);
            t->glist[n] = t->glist[g];
            b->gprio[n] = b->gprio[g];
            b->gicost[n] = b->gicost[g];
            b->greach[n] = b->greach[g];
            b->gdepth[n] = b->gdepth[g];
            b->gfail[n] = b->gfail[g];
        }
        b->gparent[n] = np;
        set_link(t, np, (old & ~OCT_GROUP_MASK) | n);
        ++n;
    }
    t->ngroups = n;
}

static int cmp_desc(const void *a, const void *b) {
    float x = *(const float *)a, y = *(const float *)b;
    return x < y ? 1 : (x > y ? -1 : 0);
}

/* The lowest priority p such that no more than k of the n priorities v are >= p (v is
   sorted in place, descending); INFINITY when even the first must go. Ties at the cut go
   together, so that the result depends only on the values. */
static float priority_floor(float *v, size_t n, size_t k) {
    qsort(v, n, sizeof *v, cmp_desc);
    if (k >= n) return 0;
    size_t i = k; /* v[k] is the first left out; keep only what is above it */
    while (i > 0 && !(v[i - 1] > v[k])) --i;
    return i > 0 ? v[i - 1] : INFINITY;
}

/* Bottom-up pass of the cost model: an inner node whose descent (and its children's best)
   costs a ray more than walking it as one leaf becomes that leaf. Children come before their
   parents in reverse breadth-first order. With prune 0 only the costs are computed. */
static uint64_t settle_costs(oct_tree *t, bstate *b, uint8_t *cut, int prune) {
    uint64_t cuts = 0;
    for (uint32_t g = t->ngroups; g-- > 0;) {
        double sum = 0;
        for (int o = 0; o < 8; ++o) sum += b->lcost[8 * (g + 1) + (uint32_t)o];
        /* each child is crossed with chance 1/4, and reached only as far as tracking goes */
        double sub = b->gicost[g] + 0.25 * b->greach[g] * sum;
        uint32_t p = b->gparent[g];
        cut[g] = 0;
        if (prune && b->lcost[p] <= sub) {
            cut[g] = 1;
            ++cuts;
        } else {
            b->lcost[p] = (float)sub;
        }
    }
    return cuts;
}
/* The cost model's look-ahead, once a level's nodes are evaluated: where a node's 8 children
   as leaves would cost a ray no less than the node as one leaf, the split did not pay at
   its first level, and the children are not split further (the bottom-up pass then makes
   the node a leaf again). Without it the build explores every node whose bound on the
   saving (lvl_out.pot) stays positive, which for ranges that cannot narrow (a moving
   volume's sweep, noise's octave bounds) is every node down to the depth limit: 13.8 M
   nodes explored for 309 k kept on the demo scene. Greedy like a SAH build: a split that
   pays only two levels down is missed. Siblings are consecutive in a level (8 per group). */
#ifndef LOOKAHEAD_LEVELS
#define LOOKAHEAD_LEVELS 4
#endif
static void lookahead(bstate *b, const lvl_node *in, lvl_out *out, size_t n, oct_model *md) {
    for (size_t i = 0; i + 8 <= n; i += 8) {
        uint32_t g = in[i].node / 8 - 1;
        double sum = 0;
        for (int c = 0; c < 8; ++c) sum += b->lcost[in[i + (size_t)c].node];
        double sub = b->gicost[g] + 0.25 * b->greach[g] * sum;
        uint32_t p = b->gparent[g];
        uint8_t up = p >= OCT_FIRST_CHILD ? b->gfail[p / 8 - 1] : 0;
        b->gfail[g] = sub < b->lcost[p] ? 0 : (uint8_t)(up + 1);
        if (b->gfail[g] < LOOKAHEAD_LEVELS) continue;
        for (int c = 0; c < 8; ++c) {
            md->lookahead_stops += out[i + (size_t)c].want;
            out[i + (size_t)c].want = 0;
        }
    }
}

/* Each member's support in build space over the shutter and, when it moves there, its
   heap of per-bin swept boxes; the root box (their union) through *root. 0: out of memory. */
static int prepare_members(const accel_input *s, const aggregate *a, const motion *frame, member *mem, box3 *root) {
    float sh0 = s->shutter[0], sh1 = s->shutter[1];
    *root = box_empty();
    for (int m = 0; m < a->nvolumes; ++m) {
        const volume *v = &s->volumes[a->volumes[m]];
        member *mb = &mem[a->volumes[m]];
        mb->moving = sh1 > sh0 && (v->xf.n > 1 || (frame && frame->n > 1));
        if (!mb->moving) {
            mb->bounds = vol_bounds_frame(v, frame, sh0, sh1);
        } else {
            mb->bins = mem_alloc(2 * TBINS * sizeof *mb->bins);
            mb->inv = mem_alloc(2 * INV_BINS * sizeof *mb->inv);
            if (!mb->bins || !mb->inv) return 0;
            mb->bins[0] = box_empty();
            for (int k = 0; k < TBINS; ++k)
                mb->bins[TBINS + k] = vol_bounds_frame(v, frame, bin_time(sh0, sh1, k), bin_time(sh0, sh1, k + 1));
            for (int nb = 1; nb <= INV_BINS; nb *= 2)
                for (int j = 0; j < nb; ++j) {
                    int w = TBINS / nb;
                    motion_inverse_bound(&v->xf, frame, bin_time(sh0, sh1, j * w), bin_time(sh0, sh1, (j + 1) * w),
                                         &mb->inv[nb + j]);
                }
            for (int j = TBINS - 1; j >= 1; --j) mb->bins[j] = box_union(mb->bins[2 * j], mb->bins[2 * j + 1]);
            mb->bounds = mb->bins[1];
            /* path length of the bins' centres, plus the growth of their size */
            float dmin = INFINITY, dmax = 0;
            for (int k = 0; k < TBINS; ++k) {
                box3 bk = mb->bins[TBINS + k];
                if (k > 0) mb->travel += v3_len(v3_sub(box_center(bk), box_center(mb->bins[TBINS + k - 1])));
                dmin = minf(dmin, box_diag(bk));
                dmax = maxf(dmax, box_diag(bk));
            }
            mb->travel += dmax - dmin;
        }
        *root = box_union(*root, mb->bounds);
    }
    return 1;
}

static void free_members(const aggregate *a, member *mem) {
    if (!mem) return;
    for (int m = 0; m < a->nvolumes; ++m) {
        mem_free(mem[a->volumes[m]].bins);
        mem_free(mem[a->volumes[m]].inv);
    }
    mem_free(mem);
}

/* Out of memory in the build: what would help comes first, then (hz_errorf) the limit. */
#define NOMEM_HINT "out of memory (a smaller octree.max_bytes or octree.max_depth needs less)"
#define TOO_MANY "too many nodes (more than 2^31); lower octree.max_bytes or octree.max_depth"

hz_status oct_build(oct_tree *t, const accel_input *s, const aggregate *a, const octree_params *p, int threads,
                    hz_error *err) {
    memset(t, 0, sizeof *t);
    t->shutter[0] = s->shutter[0];
    t->shutter[1] = s->shutter[1];
    const motion *frame = a->frame;
    size_t nv = (size_t)(s->nvolumes > 0 ? s->nvolumes : 1);
    member *mem = mem_calloc(nv, sizeof *mem);
    double *veval = mem_calloc(nv, sizeof *veval), *vvox = mem_calloc(nv, sizeof *vvox);
    box3 root = a->bounds;
    if (!mem || !veval || !vvox || !prepare_members(s, a, frame, mem, &root)) {
        free_members(a, mem);
        mem_free(veval);
        mem_free(vvox);
        hz_errorf(err, HZ_ERR_NOMEM, "%s: aggregate \"%s\": octree build: " NOMEM_HINT, s->path ? s->path : "scene",
                  a->name);
        return HZ_ERR_NOMEM;
    }
    for (int m = 0; m < a->nvolumes; ++m) {
        uint32_t vi = a->volumes[m];
        veval[vi] = octcost_eval(&s->volumes[vi]);
        vvox[vi] = octcost_voxel(&s->volumes[vi]);
    }
    /* the root box: org + ext·[0, 1], ext rounded up until it holds the members */
    float rlo[3] = {root.lo.x, root.lo.y, root.lo.z}, rhi[3] = {root.hi.x, root.hi.y, root.hi.z};
    for (int k = 0; k < 3; ++k) {
        t->org[k] = rlo[k];
        t->ext[k] = rhi[k] > rlo[k] ? rhi[k] - rlo[k] : 0;
        while (t->org[k] + t->ext[k] < rhi[k]) t->ext[k] = nextafterf(t->ext[k], INFINITY);
    }
    t->bounds.lo = v3(t->org[0], t->org[1], t->org[2]);
    t->bounds.hi = v3(plane_at(t, 0, 1, 0), plane_at(t, 1, 1, 0), plane_at(t, 2, 1, 0));
    root = t->bounds;
    /* one line serves every class when every member is visible to all three: the summed
       bounds are then the same (a third of the memory, and of the cache lines walks use) */
    t->nlines = 1;
    for (int m = 0; m < a->nvolumes; ++m)
        if ((s->volumes[a->volumes[m]].visibility & VIS_ALL) != VIS_ALL) t->nlines = RAY_CLASSES;
    float pad = 0;
    if (frame) {
        /* walks map world rays into the frame; a point of the ray may land a few ulps of its
           world coordinates away from where the frame's planes put it */
        float tmax = 0;
        for (int k = 0; k < frame->n; ++k) tmax = maxf(tmax, v3_len(frame->s[k].d.t));
        vec3 far = v3_max(v3(fabsf(root.lo.x), fabsf(root.lo.y), fabsf(root.lo.z)),
                          v3(fabsf(root.hi.x), fabsf(root.hi.y), fabsf(root.hi.z)));
        pad = 1e-5f * (v3_maxc(far) + tmax) + 1e-30f;
    }
    int nthreads = threads > 0 ? threads : (int)sysconf(_SC_NPROCESSORS_ONLN);
    if (nthreads < 1) nthreads = 1;
    if (nthreads > 64) nthreads = 64;
    int max_depth = p->max_depth < 0 ? 0 : (p->max_depth > OCT_MAX_DEPTH ? OCT_MAX_DEPTH : p->max_depth);
    oct_model *md = &t->model;
    md->automatic = p->automatic;
    md->threshold = p->automatic ? 0 : p->threshold;
    md->max_bytes = p->max_bytes ? p->max_bytes : oct_default_max_bytes();
    md->default_budget = !p->max_bytes;
    for (int k = 0; k < OCTCOST_CLASSES; ++k) {
        t->tau_merge[k] = (float)octcost_tau_merge(k);
        t->tau_stop[k] = (float)octcost_tau_stop(k);
    }
    t->coalesce = p->coalesce;

    hz_status st = HZ_OK;
    const char *what = NOMEM_HINT;
    bstate b;
    memset(&b, 0, sizeof b);
    ubuf sets[2][64];
    memset(sets, 0, sizeof sets);
    lvl_node *in = mem_alloc(sizeof *in), *next = NULL;
    lvl_out *out = NULL;
    float *prios = NULL;
    uint8_t *cut = NULL;
    uint32_t *newidx = NULL, *extra = NULL;
    if (!in || !ubuf_reserve(&b.pool, 1) || !reserve_groups(t, &b, 1)) goto nomem;
    b.pool.v[b.pool.n++] = 0; /* offset 0: the empty list */
    t->distinct_lists = 1;
    in[0].c[0] = in[0].c[1] = in[0].c[2] = 0;
    in[0].cand = a->volumes;
    in[0].ncand = (uint32_t)a->nvolumes;
    in[0].node = 0;
    in[0].ppr = INFINITY;
    float floor_pr = 0; /* best-first: only splits of at least this priority fit the budget */

    size_t n = 1;
    for (int depth = 0; n > 0; ++depth) {
        mem_free(out);
        out = mem_alloc(n * sizeof *out);
        if (!out) goto nomem;
        ubuf *bufs = sets[depth & 1];
        for (int k = 0; k < nthreads; ++k) bufs[k].n = 0; /* lists of two levels up: done with */
        build_ctx x;
        x.s = s;
        x.t = t;
        x.lcost = b.lcost;
        x.mem = mem;
        x.veval = veval;
        x.vvox = vvox;
        x.frame = frame;
        x.sh0 = t->shutter[0];
        x.sh1 = t->shutter[1];
        x.pad = pad;
        x.spans = p->time_spans;
        x.in = in;
        x.out = out;
        x.n = n;
        x.bufs = bufs;
        x.automatic = p->automatic;
        x.threshold = p->threshold;
        x.reach = ldexp(1.0, -2 * depth);
        x.depth = depth;
        x.max_depth = max_depth;
        if (!eval_level(&x, nthreads)) goto nomem;
        md->explored_nodes += n;
        if (p->automatic && depth > 0) lookahead(&b, in, out, n, md);

        /* serial passes in node order: pool offsets, group indices and the budget's
           decisions come out the same for any thread count */
        size_t splits = 0;
        for (size_t i = 0; i < n; ++i) {
            lvl_out *o = &out[i];
            o->list = intern(&b, bufs[o->buf].v + o->off, o->n, o->cls, &t->distinct_lists);
            if (o->list == UINT32_MAX) goto nomem;
            splits += o->want && o->pr >= floor_pr;
        }
        if (tree_bytes(t, t->ngroups + splits, b.pool.n) > md->max_bytes) {
            /* The budget binds: keep the splits of highest priority, those already made
               included. Priorities never grow from a node to its children, so the splits
               above a floor are a subtree: the tree best-first splitting would build. */
            if (!md->budget_bound) md->wanted_nodes = 1 + 8 * ((uint64_t)t->ngroups + splits);
            md->budget_bound = 1;
            mem_free(prios);
            prios = mem_alloc((t->ngroups + splits + 1) * sizeof *prios);
            if (!prios) goto nomem;
            size_t np = 0;
            for (uint32_t g = 0; g < t->ngroups; ++g) prios[np++] = b.gprio[g];
            for (size_t i = 0; i < n; ++i)
                if (out[i].want && out[i].pr >= floor_pr) prios[np++] = out[i].pr;
            size_t room = tree_bytes(t, 0, b.pool.n) < md->max_bytes
                              ? (md->max_bytes - tree_bytes(t, 0, b.pool.n)) / OCT_GROUP_BYTES(t->nlines)
                              : 0;
            float fl = priority_floor(prios, np, room);
            floor_pr = fl > floor_pr ? fl : floor_pr;
            mem_free(cut);
            mem_free(newidx);
            cut = mem_calloc(t->ngroups + 1, 1);
            newidx = mem_alloc((t->ngroups + 1) * sizeof *newidx);
            if (!cut || !newidx) goto nomem;
            for (uint32_t g = 0; g < t->ngroups; ++g) cut[g] = !(b.gprio[g] >= floor_pr);
            uint32_t before = t->ngroups;
            compact(t, &b, cut, newidx);
            /* this level's nodes under a removed group go with it */
            size_t k = 0;
            for (size_t i = 0; i < n; ++i) {
                uint32_t node = in[i].node;
                if (node >= OCT_FIRST_CHILD) {
                    uint32_t g = newidx[node / 8 - 1];
                    if (g == UINT32_MAX) continue;
                    node = 8 * (g + 1) + (node & 7);
                }
                in[k] = in[i];
                in[k].node = node;
                out[k++] = out[i];
            }
            n = k;
            (void)before;
            mem_free(extra);
            extra = mem_alloc((n ? n : 1) * sizeof *extra);
            if (!extra) goto nomem;
            for (size_t i = 0; i < n; ++i) extra[i] = out[i].list;
            if (!repool(t, &b, extra, n)) goto nomem;
            for (size_t i = 0; i < n; ++i) out[i].list = extra[i];
            splits = 0;
            for (size_t i = 0; i < n; ++i) splits += out[i].want && out[i].pr >= floor_pr;
            /* ties at the floor may leave less than the room; never more */
        }
        if ((uint64_t)t->ngroups + splits > OCT_MAX_GROUPS) {
            what = TOO_MANY;
            goto nomem;
        }
        if (!reserve_groups(t, &b, t->ngroups + splits)) goto nomem;
        if (splits) {
            mem_free(next);
            next = mem_alloc(8 * splits * sizeof *next);
            if (!next) goto nomem;
        }
        size_t k = 0;
        for (size_t i = 0; i < n; ++i) {
            const lvl_out *o = &out[i];
            uint32_t node = in[i].node;
            md->voxel_leaves += o->voxel;
            if (o->want && o->pr >= floor_pr) {
                uint32_t g = t->ngroups++;
                set_link(t, node, g | (uint32_t)o->cls << OCT_CLASS_SHIFT);
                t->glist[g] = o->list;
                b.gprio[g] = o->pr;
                b.gicost[g] = o->icost;
                b.greach[g] = o->reach;
                b.gparent[g] = node;
                b.gdepth[g] = (uint8_t)(depth + 1);
                b.gfail[g] = 0;
                /* until the next level writes them, its nodes are empty leaves (a prune there
                   reads every link) */
                for (int c = 0; c < 8; ++c) set_link(t, 8 * (g + 1) + (uint32_t)c, OCT_LEAF);
                for (int c = 0; c < 8; ++c) {
                    lvl_node *ch = &next[8 * k + (size_t)c];
                    for (int k = 0; k < 3; ++k) ch->c[k] = 2 * in[i].c[k] + (uint32_t)((c >> k) & 1);
                    ch->cand = bufs[o->buf].v + o->off;
                    ch->ncand = o->n;
                    ch->node = 8 * (g + 1) + (uint32_t)c;
                    ch->ppr = o->pr;
                }
                ++k;
            } else {
                set_link(t, node, OCT_LEAF | o->list);
            }
        }
        mem_free(in);
        in = next;
        next = NULL;
        n = 8 * splits;
    }

    /* the cost model's bottom-up pass: splits that do not pay go */
    mem_free(cut);
    mem_free(newidx);
    cut = mem_calloc(t->ngroups + 1, 1);
    newidx = mem_alloc((t->ngroups + 1) * sizeof *newidx);
    if (!cut || !newidx) goto nomem;
    uint64_t cuts = settle_costs(t, &b, cut, p->automatic);
    md->expected_cost = b.lcost[0];
    if (cuts) {
        uint32_t before = t->ngroups;
        compact(t, &b, cut, newidx);
        md->pruned_nodes = 8 * (uint64_t)(before - t->ngroups);
    }
    if (!repool(t, &b, NULL, 0)) goto nomem;
    md->priority_floor = floor_pr;

    /* levels, leaves, spans */
    t->nnodes = t->ngroups ? 8 * (t->ngroups + 1) : 1;
    t->depth = 0;
    for (int d = 0; d <= OCT_MAX_DEPTH + 1; ++d) t->level_start[d] = t->nnodes;
    t->level_start[0] = 0;
    for (uint32_t g = t->ngroups; g-- > 0;) {
        int d = b.gdepth[g];
        t->level_start[d] = 8 * (g + 1);
        if (d > t->depth) t->depth = d;
    }
    for (int d = t->depth + 1; d <= OCT_MAX_DEPTH + 1; ++d) t->level_start[d] = t->nnodes;
    for (uint32_t i = 1; i < OCT_FIRST_CHILD && i < t->nnodes; ++i) t->span[i][0] = t->span[i][1] = 0;
    t->full_spans = 1;
    t->nleaves = 0;
    for (uint32_t i = 0; i < t->nnodes; ++i) {
        if (i > 0 && i < OCT_FIRST_CHILD) continue; /* padding */
        t->full_spans &= t->span[i][0] == 0 && t->span[i][1] == 255;
        t->nleaves += (oct_node_link(t, i) & OCT_LEAF) != 0;
    }
    /* shrink to fit: the groups stay on cache lines */
    for (int c = 0; c < t->nlines; ++c) {
        oct_group *g = t->ngroups ? grow_aligned(NULL, 0, t->ngroups * sizeof *g) : NULL;
        if (g) memcpy(g, t->grp[c], t->ngroups * sizeof *g);
        if (g || !t->ngroups) {
            mem_free(t->grp[c]);
            t->grp[c] = g;
        }
    }
    for (int c = t->nlines; c < RAY_CLASSES; ++c) t->grp[c] = t->grp[0];
    uint8_t(*sp)[2] = mem_realloc(t->span, t->nnodes * sizeof *sp);
    if (sp) t->span = sp;
    if (t->ngroups) {
        uint32_t *gl = mem_realloc(t->glist, t->ngroups * sizeof *gl);
        if (gl) t->glist = gl;
    }
    t->lists = ubuf_take(&b.pool, &t->nlist_words);
    t->built = 1;
    goto done;

nomem:
    st = HZ_ERR_NOMEM;
    hz_errorf(err, st, "%s: aggregate \"%s\": octree build: %s", s->path ? s->path : "scene", a->name, what);
    oct_free(t);
done:
    free_members(a, mem);
    mem_free(veval);
    mem_free(vvox);
    mem_free(in);
    mem_free(next);
    mem_free(out);
    mem_free(prios);
    mem_free(cut);
    mem_free(newidx);
    mem_free(extra);
    mem_free(b.pool.v);
    mem_free(b.tab.slot);
    mem_free(b.lcost);
    mem_free(b.gprio);
    mem_free(b.gicost);
    mem_free(b.greach);
    mem_free(b.gparent);
    mem_free(b.gdepth);
    mem_free(b.gfail);
    for (int k = 0; k < 2; ++k)
        for (int j = 0; j < 64; ++j) mem_free(sets[k][j].v);
    return st;
}

void oct_free(oct_tree *t) {
    for (int c = 0; c < (t->nlines ? t->nlines : RAY_CLASSES); ++c) mem_free(t->grp[c]);
    mem_free(t->span);
    mem_free(t->glist);
    mem_free(t->lists);
    memset(t, 0, sizeof *t);
}

/* ---------------------------------------------------------------- walk */

/* A parametric top-down walk in the spirit of Revelles et al. 2000: a node's children are
   visited in the order the ray crosses the node's three mid planes. Instead of mirroring the
   ray into the positive octant, each axis keeps its sign and the octant bit of the half the
   ray enters first (0 if the component is positive, 1 if negative). A child's t-range is cut
   from its parent's at the sorted mid-plane crossings, each computed once from the plane
   coordinate, so consecutive segments share their boundary t exactly: no gap, no overlap.
   Axes along which the ray does not move take no part in t; they pick the one child half
   that holds the origin. A descent reads one cache line, the node's children's group for
   the walk's class, and pushes the live children it crosses, farthest first, each with its
   bounds and link: a child is never read again. */

_Static_assert(OCT_STACK >= 3 * OCT_MAX_DEPTH + 1, "a descent leaves at most 3 siblings pending a level");
_Static_assert(sizeof(oct_group) == 64, "a group is one cache line");

/* The class has something in node n at the ray's time (its majorant's bits are not 0). */
static inline int live_at(const oct_walk *w, const oct_tree *t, uint16_t maxbits, uint32_t n) {
    if (!maxbits) return 0;
    return !w->timed || (t->span[n][0] <= w->qhi && t->span[n][1] >= w->qlo);
}

void oct_walk_begin(oct_walk *w, const oct_tree *t, const ray3 *r, float tmin, float tmax, int cls,
                    int include_empty, int raw) {
    w->sp = 0;
    w->held = 0;
    w->descents = 0;
    w->cls = cls;
    w->include_empty = include_empty;
    w->raw = (uint8_t)(raw || include_empty || !t->coalesce);
    if (!t->built || t->nnodes == 0 || cls < 0 || cls >= RAY_CLASSES) return;
    float o[3] = {r->o.x, r->o.y, r->o.z}, d[3] = {r->d.x, r->d.y, r->d.z};
    float lo[3] = {t->bounds.lo.x, t->bounds.lo.y, t->bounds.lo.z};
    float hi[3] = {t->bounds.hi.x, t->bounds.hi.y, t->bounds.hi.z};
    float a = tmin, b = tmax;
    for (int k = 0; k < 3; ++k) {
        w->org[k] = t->org[k];
        w->ext[k] = t->ext[k];
        float inv = 1.0f / d[k];
        w->o[k] = o[k];
        w->flat[k] = (uint8_t)!isfinite(inv); /* 0, or so small that 1/d overflows */
        w->neg[k] = !w->flat[k] && d[k] < 0;
        w->inv[k] = w->flat[k] ? 0.0f : inv;
        if (w->flat[k]) {
            if (!(o[k] >= lo[k] && o[k] <= hi[k])) return; /* beside the root, parallel to it */
            continue;
        }
        float ta = (lo[k] - o[k]) * inv, tb = (hi[k] - o[k]) * inv;
        a = maxf(a, w->neg[k] ? tb : ta);
        b = minf(b, w->neg[k] ? ta : tb);
    }
    if (!(a < b)) return;
    /* quantised outward so a node is rejected only when the ray's time is surely outside;
       a tree whose spans are all full needs no time test at all */
    float len = t->shutter[1] - t->shutter[0];
    float q = len > 0 ? (r->time - t->shutter[0]) / len * 255.0f : NAN;
    w->timed = 0;
    w->qlo = 0;
    w->qhi = 255;
    if (q == q && !t->full_spans) {
        float fl = floorf(q), ce = ceilf(q);
        w->qlo = (uint8_t)(fl < 0 ? 0 : (fl > 255 ? 255 : fl));
        w->qhi = (uint8_t)(ce < 0 ? 0 : (ce > 255 ? 255 : ce));
        w->timed = 1;
    }
    const oct_group *rt = &t->root[cls];
    int live = live_at(w, t, rt->max[0], 0);
    if (!live && !include_empty) return;
    oct_entry *e = &w->stack[w->sp++];
    e->link = rt->link[0];
    e->maj = live ? bf16_float(rt->max[0]) : 0.0f;
    e->min = live ? bf16_float(rt->min[0]) : 0.0f;
    e->t0 = a;
    e->t1 = b;
    e->c[0] = e->c[1] = e->c[2] = 0;
    e->depth = 0;
}

/* The next piece in ray order: a leaf, or (unless raw) an inner node whose bounds are tight
   enough over this ray's chord through it that descending would cost more than the null
   collisions it saves. 0 when the walk is over.

   A descent replaces the inner node on top of the stack by the children the ray crosses
   (those that are live, unless empty pieces are wanted), farthest first so that the nearest
   is on top. It is written with selects and compare-and-swaps rather than branches where it
   can be: the crossing order of a ray is as good as random to the branch predictor (this
   measured about 7% faster per segment on the hall scenes than the branchy insertion sort);
   and the ray and the tree's frame are held in locals for the whole loop, since the stores
   to the stack would otherwise make the compiler reload them after each one. */
static int next_piece(oct_walk *w, const oct_tree *t, seg *s) {
    int sp = w->sp;
    oct_entry *const stack = w->stack;
    const oct_group *const grps = t->grp[w->cls];
    const float o[3] = {w->o[0], w->o[1], w->o[2]}, inv[3] = {w->inv[0], w->inv[1], w->inv[2]};
    const float org[3] = {w->org[0], w->org[1], w->org[2]}, ext[3] = {w->ext[0], w->ext[1], w->ext[2]};
    const int flat[3] = {w->flat[0], w->flat[1], w->flat[2]}, neg[3] = {w->neg[0], w->neg[1], w->neg[2]};
    const int all = w->include_empty, raw = w->raw, timed = w->timed;
    uint32_t descents = 0;
    while (sp > 0) {
        const oct_entry *e = &stack[sp - 1];
        const uint32_t link = e->link;
        const uint32_t *l;
        if (!(e->maj > 0)) { /* include_empty: a piece nothing of the class is in */
            l = t->lists;
        } else if (link & OCT_LEAF) {
            l = t->lists + (link & ~OCT_LEAF);
        } else if (!raw && (e->maj - e->min) * (e->t1 - e->t0) <= t->tau_stop[(link >> OCT_CLASS_SHIFT) & 7u]) {
            l = t->lists + t->glist[link & OCT_GROUP_MASK];
        } else {
            /* descend: the entry's fields go to locals, and its slot to the first child pushed */
            --sp;
            ++descents;
            const uint32_t g = link & OCT_GROUP_MASK, first = 8u * (g + 1u);
            const oct_group *grp = &grps[g];
            const float t0 = e->t0, t1 = e->t1;
            const int depth = e->depth + 1;
            const float scale = POW2_NEG[depth];
            uint32_t c2[3];
            float cr[3], tc[5];
            int ax[3] = {0, 1, 2}, bits = 0;
            for (int k = 0; k < 3; ++k) {
                c2[k] = 2 * e->c[k];
                const float mid = org[k] + ext[k] * ((float)(int32_t)(c2[k] + 1) * scale); /* plane_at */
                float tm = (mid - o[k]) * inv[k];
                int past = tm <= t0; /* already beyond the mid plane on entry */
                int b = flat[k] ? o[k] >= mid : (neg[k] ^ past);
                bits |= b << k;
                /* a crossing inside (t0, t1), else +inf; flat axes never cross */
                cr[k] = (flat[k] | past | !(tm < t1)) ? INFINITY : tm;
            }
            /* sort the three crossings, and their axes with them */
#define CSWAP(i, j)                                               \
    do {                                                          \
        int sw = cr[j] < cr[i];                                   \
        float lo_ = sw ? cr[j] : cr[i], hi_ = sw ? cr[i] : cr[j]; \
        int al = sw ? ax[j] : ax[i], ah = sw ? ax[i] : ax[j];     \
        cr[i] = lo_;                                              \
        cr[j] = hi_;                                              \
        ax[i] = al;                                               \
        ax[j] = ah;                                               \
    } while (0)
            CSWAP(0, 1);
            CSWAP(1, 2);
            CSWAP(0, 1);
#undef CSWAP
            int nc = (cr[0] < INFINITY) + (cr[1] < INFINITY) + (cr[2] < INFINITY);
            /* child j of the sequence spans [tc[j], tc[j + 1]] and flips one more axis */
            tc[0] = t0;
            tc[1] = cr[0];
            tc[2] = cr[1];
            tc[3] = cr[2];
            tc[nc + 1] = t1;
            int seq[4];
            seq[0] = bits;
            seq[1] = bits ^ (1 << ax[0]);
            seq[2] = seq[1] ^ (1 << ax[1]);
            seq[3] = seq[2] ^ (1 << ax[2]);
            for (int j = nc; j >= 0; --j) {
                if (!(tc[j] < tc[j + 1])) continue; /* two planes crossed at once: zero length */
                const int c = seq[j];
                const uint16_t mb = grp->max[c];
                int live = mb != 0;
                if (timed && live) {
                    const uint8_t *sn = t->span[first + (uint32_t)c];
                    live = sn[0] <= w->qhi && sn[1] >= w->qlo;
                }
                if (!all && !live) continue;
                oct_entry *x = &stack[sp++];
                x->link = grp->link[c];
                /* a walk's time goes to waiting for its children's lines: ask for each inner
                   child's now, so that the siblings' loads overlap */
                if (!(x->link & OCT_LEAF)) __builtin_prefetch(&grps[x->link & OCT_GROUP_MASK]);
                x->maj = live ? bf16_float(mb) : 0.0f;
                x->min = live ? bf16_float(grp->min[c]) : 0.0f;
                x->t0 = tc[j];
                x->t1 = tc[j + 1];
                x->c[0] = c2[0] + (uint32_t)(c & 1);
                x->c[1] = c2[1] + (uint32_t)((c >> 1) & 1);
                x->c[2] = c2[2] + (uint32_t)((c >> 2) & 1);
                x->depth = depth;
            }
            continue;
        }
        --sp;
        s->t0 = e->t0;
        s->t1 = e->t1;
        s->maj = e->maj;
        s->min = e->maj > 0 ? e->min : 0.0f;
        s->nvols = l[0] & OCT_LIST_COUNT;
        s->vols = l + 1;
        w->sp = sp;
        w->descents += descents;
        return 1;
    }
    w->sp = 0;
    w->descents += descents;
    return 0;
}

/* Coalescing: consecutive pieces with the same list become one segment (max of the
   majorants, min of the minorants, across any empty gap between them) while the null-
   collision depth that adds, ∫ (merged max − min) − Σ ∫ (max_i − min_i), stays within
   tau_merge of the list's cost class. The bounds hold over every piece (and are 0 in the
   gaps), so the merged segment's are conservative. A merge saves the tracker's step over a
   segment only (the walk still visits every leaf), which measured smaller than the extra
   evaluations and the merging itself on every bench scene (docs/performance.md), so the
   compiled-in octcost_k.merge is 0 and walks skip this loop; it stays for scenes whose
   trackers' per-segment work is larger. */
int oct_walk_next(oct_walk *w, const oct_tree *t, seg *s) {
    if (w->raw || !(t->tau_merge[0] > 0)) return next_piece(w, t, s);
    seg p;
    while (next_piece(w, t, &p)) {
        if (!w->held) {
            w->held = 1;
            w->hold_t0 = p.t0;
            w->hold_t1 = p.t1;
            w->hold_maj = p.maj;
            w->hold_min = p.min;
            w->hold_area = (p.maj - p.min) * (p.t1 - p.t0);
            w->hold_list = p.vols;
            continue;
        }
        float area = w->hold_area + (p.maj - p.min) * (p.t1 - p.t0);
        float maj = maxf(w->hold_maj, p.maj), mn = minf(w->hold_min, p.min);
        if (p.vols == w->hold_list &&
            (maj - mn) * (p.t1 - w->hold_t0) - area <= t->tau_merge[(p.vols[-1] >> OCT_LIST_CLASS_SHIFT) & 7u]) {
            w->hold_t1 = p.t1;
            w->hold_maj = maj;
            w->hold_min = mn;
            w->hold_area = area;
            continue;
        }
        s->t0 = w->hold_t0;
        s->t1 = w->hold_t1;
        s->maj = w->hold_maj;
        s->min = w->hold_min;
        s->vols = w->hold_list;
        s->nvols = w->hold_list[-1] & OCT_LIST_COUNT;
        w->hold_t0 = p.t0;
        w->hold_t1 = p.t1;
        w->hold_maj = p.maj;
        w->hold_min = p.min;
        w->hold_area = (p.maj - p.min) * (p.t1 - p.t0);
        w->hold_list = p.vols;
        return 1;
    }
    if (!w->held) return 0;
    w->held = 0;
    s->t0 = w->hold_t0;
    s->t1 = w->hold_t1;
    s->maj = w->hold_maj;
    s->min = w->hold_min;
    s->vols = w->hold_list;
    s->nvols = w->hold_list[-1] & OCT_LIST_COUNT;
    return 1;
}

/* ---------------------------------------------------------------- queries */

uint32_t oct_locate(const oct_tree *t, vec3 p, int *depth, box3 *box) {
    if (!t->built || t->nnodes == 0 || !box_inside(t->bounds, p)) return UINT32_MAX;
    uint32_t c[3] = {0, 0, 0};
    uint32_t i = 0, link = t->root[0].link[0];
    int d = 0;
    while (!(link & OCT_LEAF)) {
        int oct = 0;
        for (int k = 0; k < 3; ++k) {
            c[k] *= 2;
            if (comp(p, k) >= plane_at(t, k, c[k] + 1, d + 1)) {
                oct |= 1 << k;
                ++c[k];
            }
        }
        i = oct_first_child(link) + (uint32_t)oct;
        link = t->grp[0][link & OCT_GROUP_MASK].link[oct];
        ++d;
    }
    if (depth) *depth = d;
    if (box) *box = oct_cell_box(t, c, d);
    return i;
}

const uint32_t *oct_leaf_list(const oct_tree *t, uint32_t node, uint32_t *n) {
    uint32_t link = oct_node_link(t, node);
    if (!(link & OCT_LEAF)) {
        *n = 0;
        return t->lists + 1;
    }
    const uint32_t *l = t->lists + (link & ~OCT_LEAF);
    *n = l[0] & OCT_LIST_COUNT;
    return l + 1;
}

int oct_node_depth(const oct_tree *t, uint32_t i) {
    int d = 0;
    while (d < t->depth && i >= t->level_start[d + 1]) ++d;
    return d;
}

void oct_info(const oct_tree *t, oct_stats *out) {
    memset(out, 0, sizeof *out);
    if (!t->built) return;
    out->nodes = t->nnodes > 1 ? t->nnodes - (OCT_FIRST_CHILD - 1) : t->nnodes; /* padding left out */
    out->max_depth = t->depth;
    out->distinct_lists = t->distinct_lists;
    out->list_bytes = t->nlist_words * sizeof(uint32_t);
    out->bytes_per_node = (double)OCT_GROUP_BYTES(t->nlines) / 8.0;
    out->bytes = tree_bytes(t, t->ngroups, t->nlist_words);
    double vols = 0;
    for (int d = 0; d <= t->depth; ++d)
        for (uint32_t i = t->level_start[d]; i < t->level_start[d + 1]; ++i) {
            if (d == 0 && i > 0) break; /* padding */
            uint32_t link = oct_node_link(t, i);
            if (!(link & OCT_LEAF)) continue;
            uint32_t n = t->lists[link & ~OCT_LEAF] & OCT_LIST_COUNT;
            ++out->leaves;
            ++out->leaves_per_depth[d];
            out->empty_leaves += n == 0;
            vols += n;
        }
    out->mean_volumes_per_leaf = out->leaves ? vols / out->leaves : 0;
}
