/* grid: build of the uniform majorant grid baseline (per-cell class ranges and de-duplicated
   volume lists) and its Amanatides-Woo DDA walk, one segment per cell. */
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
#include "volume.h"

static inline float comp(vec3 v, int k) { return k == 0 ? v.x : (k == 1 ? v.y : v.z); }

/* Boundary i (0..res) of axis k. Build, walk and point location all use it, so that a cell's
   t-range in the walk is computed from the very planes its bounds were computed over. */
static inline float plane(const grid_accel *g, int k, int i) {
    float lo = comp(g->bounds.lo, k), hi = comp(g->bounds.hi, k);
    if (i >= g->res) return hi;
    return lo + (hi - lo) * ((float)i / (float)g->res);
}

/* The cell of axis k whose [plane(i), plane(i + 1)) holds x, clamped to the grid. */
static int cell_of(const grid_accel *g, int k, float x) {
    float lo = comp(g->bounds.lo, k), ext = comp(g->bounds.hi, k) - lo;
    float f = ext > 0 ? (x - lo) / ext * (float)g->res : 0.0f;
    int i = f >= 0 ? (f < (float)g->res ? (int)f : g->res - 1) : 0;
    while (i > 0 && x < plane(g, k, i)) --i;
    while (i < g->res - 1 && x >= plane(g, k, i + 1)) ++i;
    return i;
}

static box3 cell_box(const grid_accel *g, int i, int j, int k) {
    box3 b;
    b.lo = v3(plane(g, 0, i), plane(g, 1, j), plane(g, 2, k));
    b.hi = v3(plane(g, 0, i + 1), plane(g, 1, j + 1), plane(g, 2, k + 1));
    return b;
}

/* ---------------------------------------------------------------- build */

typedef struct build_ctx {
    const accel_input *s;
    grid_accel *g;
    const size_t *start;  /* CSR: candidates of cell c are cand[start[c] .. start[c + 1]) */
    uint32_t *cand;       /* filtered in place to the volumes that may be non-zero */
    uint32_t *count;      /* per cell, after filtering */
    atomic_size_t next;
} build_ctx;

enum { CHUNK = 256 };

static void eval_cell(build_ctx *x, size_t c) {
    const grid_accel *g = x->g;
    int r = g->res;
    int i = (int)(c % (size_t)r), j = (int)(c / (size_t)r % (size_t)r), k = (int)(c / ((size_t)r * r));
    box3 b = cell_box(g, i, j, k);
    double lo[RAY_CLASSES] = {0}, hi[RAY_CLASSES] = {0};
    uint32_t *list = x->cand + x->start[c];
    size_t n = x->start[c + 1] - x->start[c], kept = 0;
    for (size_t q = 0; q < n; ++q) {
        const volume *v = &x->s->volumes[list[q]];
        if (!box_overlaps(v->world_bounds, b)) continue;
        float vl, vh;
        vol_range_world(v, b, &vl, &vh);
        if (!(vh > 0)) continue; /* provably 0 here: listing it would only cost evaluations */
        list[kept++] = list[q];
        for (int cl = 0; cl < RAY_CLASSES; ++cl)
            if (v->visibility & (1u << cl)) {
                lo[cl] += vl > 0 ? vl : 0;
                hi[cl] += vh;
            }
    }
    int any = 0;
    for (int cl = 0; cl < RAY_CLASSES; ++cl) {
        x->g->range[cl][c].min = seg_round_down(lo[cl]);
        x->g->range[cl][c].max = seg_round_up(hi[cl]);
        any |= hi[cl] > 0;
    }
    x->count[c] = any ? (uint32_t)kept : 0;
}

static void *worker(void *p) {
    build_ctx *x = p;
    for (;;) {
        size_t c0 = atomic_fetch_add(&x->next, (size_t)CHUNK);
        if (c0 >= x->g->ncells) return NULL;
        size_t c1 = c0 + CHUNK < x->g->ncells ? c0 + CHUNK : x->g->ncells;
        for (size_t c = c0; c < c1; ++c) eval_cell(x, c);
    }
}

hz_status grid_build(grid_accel *g, const accel_input *s, const aggregate *a, int resolution, int threads,
                     hz_error *err) {
    memset(g, 0, sizeof *g);
    g->bounds = a->bounds;
    g->res = resolution < 1 ? 1 : (resolution > GRID_MAX_RES ? GRID_MAX_RES : resolution);
    size_t r = (size_t)g->res, nc = r * r * r;
    g->ncells = (uint32_t)nc;
    int nthreads = threads > 0 ? threads : (int)sysconf(_SC_NPROCESSORS_ONLN);
    if (nthreads < 1) nthreads = 1;
    if (nthreads > 64) nthreads = 64;

    hz_status st = HZ_OK;
    ubuf pl = {0};
    intern_tab tab = {0};
    size_t *start = mem_calloc(nc + 1, sizeof *start);
    uint32_t *count = mem_calloc(nc, sizeof *count), *cand = NULL;
    for (int c = 0; c < RAY_CLASSES; ++c) g->range[c] = mem_alloc(nc * sizeof *g->range[c]);
    g->link = mem_alloc(nc * sizeof *g->link);
    if (!start || !count || !g->range[0] || !g->range[1] || !g->range[2] || !g->link) goto nomem;

    /* candidates per cell: each volume goes to the cells its bounds reach, widened by one
       cell against rounding; the exact overlap test comes with the ranges */
    for (int pass = 0; pass < 2; ++pass) {
        for (int m = 0; m < a->nvolumes; ++m) {
            const volume *v = &s->volumes[a->volumes[m]];
            int i0[3], i1[3];
            for (int k = 0; k < 3; ++k) {
                i0[k] = cell_of(g, k, comp(v->world_bounds.lo, k)) - 1;
                i1[k] = cell_of(g, k, comp(v->world_bounds.hi, k)) + 1;
                if (i0[k] < 0) i0[k] = 0;
                if (i1[k] > g->res - 1) i1[k] = g->res - 1;
            }
            for (int k = i0[2]; k <= i1[2]; ++k)
                for (int j = i0[1]; j <= i1[1]; ++j)
                    for (int i = i0[0]; i <= i1[0]; ++i) {
                        size_t c = ((size_t)k * r + (size_t)j) * r + (size_t)i;
                        if (pass == 0) ++start[c + 1];
                        else cand[start[c] + count[c]++] = a->volumes[m];
                    }
        }
        if (pass == 0) {
            for (size_t c = 0; c < nc; ++c) start[c + 1] += start[c];
            cand = mem_alloc((start[nc] ? start[nc] : 1) * sizeof *cand);
            if (!cand) goto nomem;
        }
    }

    build_ctx x;
    x.s = s;
    x.g = g;
    x.start = start;
    x.cand = cand;
    x.count = count;
    atomic_init(&x.next, 0);
    pthread_t th[64];
    int started = 0;
    for (int k = 1; k < nthreads && (size_t)k * CHUNK < nc; ++k) {
        if (mem_thread_create(&th[k], worker, &x) != 0) break; /* on the caller's memory account */
        started = k;
    }
    worker(&x);
    for (int k = 1; k <= started; ++k) pthread_join(th[k], NULL);

    /* serial interning in cell order: offsets do not depend on the thread count */
    if (!ubuf_reserve(&pl, 1)) goto nomem;
    pl.v[pl.n++] = 0; /* offset 0: the empty list */
    g->distinct_lists = 1;
    for (size_t c = 0; c < nc; ++c) {
        uint32_t off = lp_intern(&tab, &pl, cand + start[c], count[c], UINT32_MAX, &g->distinct_lists);
        if (off == UINT32_MAX) goto nomem;
        g->link[c] = off;
    }
    g->lists = ubuf_take(&pl, &g->nlist_words);
    g->built = 1;
    goto done;

nomem:
    st = HZ_ERR_NOMEM;
    hz_errorf(err, st, "%s: aggregate \"%s\": out of memory building a %d^3 majorant grid",
              s->path ? s->path : "scene", a->name, g->res);
    mem_free(pl.v);
    grid_free(g);
done:
    mem_free(start);
    mem_free(count);
    mem_free(cand);
    mem_free(tab.slot);
    return st;
}

void grid_free(grid_accel *g) {
    for (int c = 0; c < RAY_CLASSES; ++c) mem_free(g->range[c]);
    mem_free(g->link);
    mem_free(g->lists);
    memset(g, 0, sizeof *g);
}

/* ---------------------------------------------------------------- DDA walk */

static inline float t_of(const grid_walk *w, int k, float x) { return (x - w->o[k]) * w->inv[k]; }

void grid_walk_begin(grid_walk *w, const grid_accel *g, const ray3 *r, float tmin, float tmax, int cls,
                     int include_empty) {
    w->done = 1;
    w->cls = cls;
    w->include_empty = include_empty;
    if (!g->built || cls < 0 || cls >= RAY_CLASSES) return;
    float o[3] = {r->o.x, r->o.y, r->o.z}, d[3] = {r->d.x, r->d.y, r->d.z};
    float ta = tmin, tb = tmax;
    for (int k = 0; k < 3; ++k) {
        float inv = 1.0f / d[k];
        w->o[k] = o[k];
        w->flat[k] = (uint8_t)!isfinite(inv);
        w->inv[k] = w->flat[k] ? 0.0f : inv;
        float lo = plane(g, k, 0), hi = plane(g, k, g->res);
        if (w->flat[k]) {
            if (!(o[k] >= lo && o[k] <= hi)) return;
            continue;
        }
        float t0 = t_of(w, k, lo), t1 = t_of(w, k, hi);
        if (d[k] < 0) {
            float x = t0;
            t0 = t1;
            t1 = x;
        }
        ta = fmaxf(ta, t0);
        tb = fminf(tb, t1);
    }
    if (!(ta < tb)) return;
    for (int k = 0; k < 3; ++k) {
        if (w->flat[k]) {
            w->cell[k] = cell_of(g, k, o[k]);
            w->step[k] = 0;
            w->tnext[k] = INFINITY;
            continue;
        }
        int i = cell_of(g, k, o[k] + d[k] * ta);
        /* settle the entry cell on the planes' own t values, so rounding in the entry point
           can neither skip a cell nor repeat one */
        if (d[k] > 0) {
            while (i < g->res - 1 && t_of(w, k, plane(g, k, i + 1)) <= ta) ++i;
            while (i > 0 && t_of(w, k, plane(g, k, i)) > ta) --i;
            w->step[k] = 1;
            w->tnext[k] = t_of(w, k, plane(g, k, i + 1));
        } else {
            while (i > 0 && t_of(w, k, plane(g, k, i)) <= ta) --i;
            while (i < g->res - 1 && t_of(w, k, plane(g, k, i + 1)) > ta) ++i;
            w->step[k] = -1;
            w->tnext[k] = t_of(w, k, plane(g, k, i));
        }
        w->cell[k] = i;
    }
    w->t = ta;
    w->tend = tb;
    w->done = 0;
}

int grid_walk_next(grid_walk *w, const grid_accel *g, seg *s) {
    while (!w->done) {
        int k = w->tnext[0] <= w->tnext[1] ? (w->tnext[0] <= w->tnext[2] ? 0 : 2)
                                           : (w->tnext[1] <= w->tnext[2] ? 1 : 2);
        float t0 = w->t, t1 = w->tnext[k] < w->tend ? w->tnext[k] : w->tend; /* no NaN here: no fminf call */
        size_t c = ((size_t)w->cell[2] * (size_t)g->res + (size_t)w->cell[1]) * (size_t)g->res + (size_t)w->cell[0];
        if (!(w->tnext[k] < w->tend)) {
            w->done = 1;
        } else {
            int i = w->cell[k] + w->step[k];
            if (i < 0 || i >= g->res) {
                w->done = 1; /* the boundary plane's t is >= tend, so this is rounding's edge */
            } else {
                w->cell[k] = i;
                w->tnext[k] = t_of(w, k, plane(g, k, w->step[k] > 0 ? i + 1 : i));
            }
        }
        if (t1 > w->t) w->t = t1;
        if (!(t1 > t0)) continue; /* two planes crossed at once: a zero-length cell */
        grid_range rg = g->range[w->cls][c];
        if (!(rg.max > 0) && !w->include_empty) continue;
        const uint32_t *l = g->lists + g->link[c];
        s->t0 = t0;
        s->t1 = t1;
        s->maj = rg.max > 0 ? rg.max : 0;
        s->min = rg.max > 0 ? rg.min : 0;
        s->nvols = rg.max > 0 ? l[0] : 0;
        s->vols = l + 1;
        return 1;
    }
    return 0;
}

/* ---------------------------------------------------------------- queries */

uint32_t grid_locate(const grid_accel *g, vec3 p, box3 *box) {
    if (!g->built || !box_inside(g->bounds, p)) return UINT32_MAX;
    int i = cell_of(g, 0, p.x), j = cell_of(g, 1, p.y), k = cell_of(g, 2, p.z);
    if (box) *box = cell_box(g, i, j, k);
    return (uint32_t)(((size_t)k * (size_t)g->res + (size_t)j) * (size_t)g->res + (size_t)i);
}

const uint32_t *grid_cell_list(const grid_accel *g, uint32_t cell, uint32_t *n) {
    const uint32_t *l = g->lists + g->link[cell];
    *n = l[0];
    return l + 1;
}

void grid_info(const grid_accel *g, grid_stats *out) {
    memset(out, 0, sizeof *out);
    if (!g->built) return;
    out->cells = g->ncells;
    out->distinct_lists = g->distinct_lists;
    out->bytes = (size_t)g->ncells * GRID_BYTES_PER_CELL + g->nlist_words * sizeof(uint32_t);
    double vols = 0;
    for (uint32_t c = 0; c < g->ncells; ++c) {
        uint32_t n = g->lists[g->link[c]];
        out->empty_cells += n == 0;
        vols += n;
    }
    out->mean_volumes_per_cell = g->ncells ? vols / g->ncells : 0;
}
