/* render: image tiles over a pthread pool. Every sample draws from its own random stream,
   keyed by (seed, pixel, sample, pass), and every pixel is accumulated by one thread in
   sample order, so the image is bitwise the same for any thread count, and for any split of
   the pixels among processes (render_frame_part). */
#include <limits.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include "clock.h"
#include "mem.h"
#include "accel.h"
#include "camera.h"
#include "film.h"
#include "integrator.h"
#include "render.h"
#include "sampling.h"

#define TILE RENDER_TILE
_Static_assert(RENDER_TILE == FILM_TILE, "the film locks the tiles render.c folds");

/* film channel of each AOV's first component, -1 when not requested */
typedef struct aov_slots { int albedo, depth, emission, direct, indirect, density_evals, lightgroup; } aov_slots;

typedef struct job {
    aov_slots aov;
    hz_scene *s;
    film *f;
    int tiles_x, tiles_y;
    int ntiles;                /* tiles of this part */
    int tile0, tile_step;      /* the part's k-th tile is tile0 + k·tile_step (raster order) */
    int pix_mod, pix_rem;      /* of those tiles' pixels, (x, y) with (x + y) mod pix_mod == pix_rem */
    int sample0, sample1;      /* the part's samples of each pixel: [sample0, sample1) */
    /* The samples go in passes over all tiles, so that a render stopped early (a signal, a
       time limit) holds an even image; work item k is pass k / ntiles of tile k mod ntiles,
       and a tile's pass waits for its previous pass, so that every pixel is still summed in
       sample order. Pass k holds samples [pass_start[k], pass_start[k + 1]), cut at the
       boundaries of render_pass_end, which depend on the sample index only: the film's
       floats are rounded at the same samples whatever the target, the stops and resumes. */
    int npasses;
    int *pass_start;           /* [npasses + 1] */
    atomic_int *tile_passes;   /* [ntiles] passes finished */
    double noise_target;       /* adaptive sampling (0: off) */
    uint32_t min_spp;
    double t0, time_limit;     /* seconds; time_limit 0: none */
    atomic_int next_item;
    atomic_int stopped;        /* a worker saw the stop request or the time limit */
    atomic_ullong samples_done;
} job;

typedef struct worker {
    job *j;
    integ_counters c;
    uint64_t camera_rays, alpha_rays, nonfinite;
    double cpu_seconds;        /* the thread's CPU time */
    double *acc;               /* TILE·TILE pixels of (nsums + 4) doubles: one pass of a tile */
    uint32_t *acc_n;           /* TILE·TILE: samples in acc (0: the pixel is not folded) */
    double *deep;              /* deep output: TILE·TILE pixels of deep bins (film.h), one pass */
    uint32_t *deep_n;          /* TILE·TILE: bins in use */
    double *deep_bg;           /* TILE·TILE·3: colour that met nothing */
    pthread_t thread;
} worker;

static double thread_cpu_seconds(void) {
    struct timespec ts;
    if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0;
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int render_default_threads(void) {
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)(n > 256 ? 256 : n) : 1;
}

int render_pass_end(int b) {
    if (b < 8) return b + 1;
    int msb = 0;
    while ((b >> (msb + 1)) != 0) ++msb;
    int64_t len = (int64_t)1 << (msb - 2), end = ((int64_t)b / len + 1) * len;
    return end > INT_MAX ? INT_MAX : (int)end;
}

static int finite3(vec3 v) { return isfinite(v.x) && isfinite(v.y) && isfinite(v.z); }
static void add3(double *d, vec3 v) { d[0] += v.x; d[1] += v.y; d[2] += v.z; }

/* Deep output: a sample's alpha ended opaque at distance ev (alpha a, 0 or 1), and its
   colour L came from its lighting pass's first collision at depth (0: none). The colour
   goes where the light path first collided, else where the alpha ended, else behind
   everything (what met nothing: the environment). */
static void deep_sample(const film *f, double *bins, uint32_t *n, double *bg, float a, float ev, vec3 L, float depth) {
    int lit = L.x != 0 || L.y != 0 || L.z != 0;
    float at = depth > 0 ? depth : a > 0 ? ev : 0;
    if (a > 0 && (!lit || at == ev)) {
        double v[4] = {1, lit ? L.x : 0, lit ? L.y : 0, lit ? L.z : 0};
        film_deep_insert(bins, n, f->deep, ev, ev, v);
        return;
    }
    if (a > 0) {
        double v[4] = {1, 0, 0, 0};
        film_deep_insert(bins, n, f->deep, ev, ev, v);
    }
    if (!lit) return;
    if (at > 0) {
        double v[4] = {0, L.x, L.y, L.z};
        film_deep_insert(bins, n, f->deep, at, at, v);
    } else {
        bg[0] += L.x;
        bg[1] += L.y;
        bg[2] += L.z;
    }
}

/* Samples [i0, i1) of pixel (x, y), summed in order into sum[nsums] and sq[4] (and with deep
   output into the pixel's deep bins, deep[q], deep_n[q], deep_bg[q]). */
static void render_pixel(worker *w, int x, int y, int q, int i0, int i1, double *sum, double *sq) {
    hz_scene *s = w->j->s;
    const film *f = w->j->f;
    const render_params *rp = &s->render;
    uint64_t pixel = (uint64_t)y * (uint64_t)rp->width + (uint64_t)x;
    float sh0 = s->cam.shutter[0], sh1 = s->cam.shutter[1];
    int lens_on = cam_has_lens(&s->cam);
    for (int i = i0; i < i1; ++i) {
        sampler sp; /* its values are functions of (seed, pixel, i, dimension): sampler.h */
        spl_start(&sp, rp->sampler, rp->seed, pixel, (uint32_t)i);
        /* the camera sample's dimensions, in this order: the pixel filter (2, importance
           sampling a tent of radius 1 pixel), the lens (2, drawn only with depth of field,
           so that a pinhole camera's stream is as it always was), the time (1); the
           integrator's follow */
        float u[2];
        spl_2d(&sp, SPL_PIXEL, u);
        float fx = (float)x + 0.5f + smp_tent(u[0]);
        float fy = (float)y + 0.5f + smp_tent(u[1]);
        float lens[2] = {0, 0};
        if (lens_on) spl_2d(&sp, SPL_LENS, lens);
        float time = sh0 + (sh1 - sh0) * spl_1d(&sp, SPL_TIME);
        ray3 r = cam_ray(&s->cam, rp->width, rp->height, fx, fy, time, lens);
        ++w->camera_rays;
        uint64_t evals0 = integ_density_evals(&w->c);
        integ_result res;
        integ_radiance(s, r, &sp, &w->c, &res);
        vec3 L = res.radiance;
        if (!finite3(L) || !finite3(res.emission) || !finite3(res.direct) || !finite3(res.indirect)) {
            ++w->nonfinite;
            L = res.emission = res.direct = res.indirect = v3s(0);
            for (int k = 0; k < rp->nlightgroups; ++k) res.group[k] = v3s(0);
        }
        float a = 0.0f, ev = 0.0f;
        if (rp->alpha) {
            /* the alpha pass traces the same camera ray with a stream of its own */
            rng ga;
            rng_seed(&ga, rp->seed, pixel, (uint64_t)i, 1);
            ++w->alpha_rays;
            a = integ_alpha_at(s, r, &ga, &w->c, f->deep ? &ev : NULL);
            if (!isfinite(a)) {
                ++w->nonfinite;
                a = 0.0f;
            }
        }
        if (f->deep)
            deep_sample(f, w->deep + (size_t)q * (size_t)(f->deep + 1) * FILM_DEEP_FIELDS, &w->deep_n[q], &w->deep_bg[q * 3], a,
                        ev, L, res.depth);
        sum[0] += L.x; sum[1] += L.y; sum[2] += L.z; sum[3] += a;
        if (f->nsums > FILM_RGBA) {
            const aov_slots *ao = &w->j->aov;
            if (ao->albedo >= 0) add3(sum + ao->albedo, res.albedo);
            if (ao->depth >= 0) sum[ao->depth] += res.depth;
            if (ao->emission >= 0) add3(sum + ao->emission, res.emission);
            if (ao->direct >= 0) add3(sum + ao->direct, res.direct);
            if (ao->indirect >= 0) add3(sum + ao->indirect, res.indirect);
            if (ao->density_evals >= 0) sum[ao->density_evals] += (double)(integ_density_evals(&w->c) - evals0);
            for (int k = 0; ao->lightgroup >= 0 && k < rp->nlightgroups; ++k) add3(sum + ao->lightgroup + 3 * k, res.group[k]);
        }
        sq[0] += (double)L.x * L.x; sq[1] += (double)L.y * L.y; sq[2] += (double)L.z * L.z;
        sq[3] += (double)a * a;
    }
}

/* The scene's context asked to stop (hz_request_stop, hz_context_request_stop), this render's
   progress callback did, or the time limit has passed. */
static int should_stop(const job *j) {
    hz_scene *s = j->s;
    return (s->stop_flag && atomic_load(s->stop_flag)) || atomic_load(&s->stop_render) ||
           (j->time_limit > 0 && now_seconds() - j->t0 >= j->time_limit);
}

/* The pixel rectangle of the part's k-th tile. */
static void tile_rect(const job *j, int k, int *x0, int *y0, int *x1, int *y1) {
    const render_params *rp = &j->s->render;
    int t = j->tile0 + k * j->tile_step, tx = t % j->tiles_x, ty = t / j->tiles_x;
    *x0 = tx * TILE;
    *y0 = ty * TILE;
    *x1 = *x0 + TILE < rp->width ? *x0 + TILE : rp->width;
    *y1 = *y0 + TILE < rp->height ? *y0 + TILE : rp->height;
}

static int owned(const job *j, int x, int y) { return j->pix_mod == 1 || (x + y) % j->pix_mod == j->pix_rem; }

/* One pass of one tile: each owned pixel renders its samples of the pass (those it does not
   have yet: a resumed render) unless it met the noise target, summed in double into the
   worker's scratch; then the tile is folded into the film under its lock. Returns the
   samples of the pass now accounted for (rendered or skipped as converged). */
static uint64_t render_tile_pass(worker *w, int kt, int pass) {
    job *j = w->j;
    film *f = j->f;
    const render_params *rp = &j->s->render;
    int i0 = j->pass_start[pass], i1 = j->pass_start[pass + 1];
    int x0, y0, x1, y1;
    tile_rect(j, kt, &x0, &y0, &x1, &y1);
    int stride = f->nsums + FILM_RGBA;
    uint64_t n = 0;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            int q = (y - y0) * TILE + (x - x0);
            w->acc_n[q] = 0;
            if (!owned(j, x, y)) continue;
            size_t p = (size_t)y * (size_t)rp->width + (size_t)x;
            /* the film's count is this part's samples of the pixel: the next is sample0 + count */
            int next = j->sample0 + (int)f->count[p];
            int from = next > i0 ? next : i0;
            if (from >= i1) continue; /* it has the pass already (resumed ahead) */
            /* a pixel left behind, or one that met the noise target, takes no more samples;
               both are decided by its own sums at a pass boundary */
            if (next < i0 || (j->noise_target > 0 && film_converged(f, p, j->noise_target, j->min_spp))) {
                n += (uint64_t)(i1 - from);
                continue;
            }
            double *acc = w->acc + (size_t)q * (size_t)stride;
            memset(acc, 0, sizeof *acc * (size_t)stride);
            if (f->deep) {
                w->deep_n[q] = 0;
                w->deep_bg[q * 3] = w->deep_bg[q * 3 + 1] = w->deep_bg[q * 3 + 2] = 0;
            }
            render_pixel(w, x, y, q, from, i1, acc, acc + f->nsums);
            w->acc_n[q] = (uint32_t)(i1 - from);
            n += (uint64_t)(i1 - from);
        }
    pthread_mutex_t *lock = film_lock(f, x0, y0);
    pthread_mutex_lock(lock);
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            int q = (y - y0) * TILE + (x - x0);
            if (!w->acc_n[q]) continue;
            const double *acc = w->acc + (size_t)q * (size_t)stride;
            size_t p = (size_t)y * (size_t)rp->width + (size_t)x;
            film_fold(f, p, acc, acc + f->nsums, w->acc_n[q]);
            if (f->deep)
                film_deep_fold(f, p, w->deep + (size_t)q * (size_t)(f->deep + 1) * FILM_DEEP_FIELDS, w->deep_n[q], &w->deep_bg[q * 3]);
        }
    pthread_mutex_unlock(lock);
    return n;
}

static void *worker_main(void *arg) {
    worker *w = arg;
    job *j = w->j;
    double cpu0 = thread_cpu_seconds();
    for (;;) {
        /* a stop takes no new item; the items in flight finish */
        if (should_stop(j)) {
            atomic_store(&j->stopped, 1);
            break;
        }
        int k = atomic_fetch_add(&j->next_item, 1);
        if (k >= j->ntiles * j->npasses) break;
        int pass = k / j->ntiles, kt = k % j->ntiles;
        /* the item of the tile's previous pass was taken before this one: it ends soon */
        while (atomic_load(&j->tile_passes[kt]) < pass) sched_yield();
        uint64_t n = render_tile_pass(w, kt, pass);
        atomic_store(&j->tile_passes[kt], pass + 1);
        atomic_fetch_add(&j->samples_done, n);
    }
    w->cpu_seconds = thread_cpu_seconds() - cpu0;
    return NULL;
}

/* Calls f(user, pixel) for every pixel of tile k of the part. */
static void for_tile_pixels(const job *j, int k, void (*f)(void *, size_t), void *user) {
    const render_params *rp = &j->s->render;
    int x0, y0, x1, y1;
    tile_rect(j, k, &x0, &y0, &x1, &y1);
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x)
            if (owned(j, x, y)) f(user, (size_t)y * rp->width + x);
}

typedef struct count_ctx {
    const job *j;
    uint64_t sum;     /* samples still to render */
    uint32_t fewest;  /* the fewest samples of a pixel of the part */
} count_ctx;

static void add_remaining(void *u, size_t p) {
    count_ctx *c = u;
    uint32_t n = (uint32_t)(c->j->sample1 - c->j->sample0), have = c->j->f->count[p];
    c->sum += have < n ? n - have : 0;
}

static void fewest(void *u, size_t p) {
    count_ctx *c = u;
    if (c->j->f->count[p] < c->fewest) c->fewest = c->j->f->count[p];
}

/* The pixels and samples of one part: which tiles (tile0 + k·step for k < ntiles), which of
   their pixels, and which samples of each. */
static void part_range(const hz_scene *s, const render_part *p, job *j) {
    const render_params *rp = &s->render;
    int all = j->tiles_x * j->tiles_y;
    j->tile0 = 0;
    j->tile_step = 1;
    j->ntiles = all;
    j->pix_mod = 1;
    j->pix_rem = 0;
    j->sample0 = 0;
    j->sample1 = rp->spp;
    if (p->split == RENDER_SPLIT_PIXELS) {
        j->pix_mod = p->count;
        j->pix_rem = p->index;
    } else if (p->split == RENDER_SPLIT_TILES) {
        j->tile0 = p->index;
        j->tile_step = p->count;
        j->ntiles = all > p->index ? (all - p->index + p->count - 1) / p->count : 0;
    } else if (p->split == RENDER_SPLIT_BLOCKS) {
        int a = (int)((int64_t)all * p->index / p->count);
        int b = (int)((int64_t)all * (p->index + 1) / p->count);
        j->tile0 = a;
        j->ntiles = b - a;
    } else {
        j->sample0 = (int)((int64_t)rp->spp * p->index / p->count);
        j->sample1 = (int)((int64_t)rp->spp * (p->index + 1) / p->count);
    }
}

uint64_t render_part_samples(const hz_scene *s, const render_part *part) {
    const render_params *rp = &s->render;
    job j;
    j.tiles_x = (rp->width + TILE - 1) / TILE;
    j.tiles_y = (rp->height + TILE - 1) / TILE;
    part_range(s, part, &j);
    uint64_t n = 0;
    if (j.pix_mod > 1) {
        /* in each row the owned pixels are every pix_mod-th, from the first x with
           (x + y) mod pix_mod == pix_rem */
        for (int y = 0; y < rp->height; ++y) {
            int x = ((j.pix_rem - y) % j.pix_mod + j.pix_mod) % j.pix_mod;
            if (x < rp->width) n += (uint64_t)((rp->width - 1 - x) / j.pix_mod + 1);
        }
    } else {
        j.s = (hz_scene *)s;
        for (int k = 0; k < j.ntiles; ++k) {
            int x0, y0, x1, y1;
            tile_rect(&j, k, &x0, &y0, &x1, &y1);
            n += (uint64_t)(x1 - x0) * (uint64_t)(y1 - y0);
        }
    }
    return n * (uint64_t)(j.sample1 - j.sample0);
}

void render_stats_totals(hz_stats *st) {
    const hz_ray_counts *k = st->by_kind;
    st->camera_rays = k[HZ_RAYS_CAMERA].rays;
    st->alpha_rays = k[HZ_RAYS_ALPHA].rays;
    st->shadow_rays = k[HZ_RAYS_SHADOW].rays;
    st->indirect_rays = k[HZ_RAYS_INDIRECT].rays;
    st->density_evaluations = st->segments = st->real_collisions = st->null_collisions = 0;
    st->ratio_tracking_steps = st->descents = 0;
    for (int i = 0; i < HZ_RAY_KINDS; ++i) {
        st->density_evaluations += k[i].density_evaluations;
        st->segments += k[i].segments;
        st->descents += k[i].descents;
        st->real_collisions += k[i].real_collisions;
        st->null_collisions += k[i].null_collisions;
        st->ratio_tracking_steps += k[i].ratio_tracking_steps;
    }
}

hz_status render_frame(hz_scene *s, hz_progress_fn progress, void *user, hz_stats *stats, hz_error *err) {
    render_part whole = {RENDER_SPLIT_PIXELS, 0, 1};
    return render_frame_part(s, &whole, 0, progress, user, stats, err);
}

static void free_workers(worker *ws, int n) {
    for (int i = 0; ws && i < n; ++i) {
        mem_free(ws[i].acc);
        mem_free(ws[i].acc_n);
        mem_free(ws[i].deep);
        mem_free(ws[i].deep_n);
        mem_free(ws[i].deep_bg);
    }
    mem_free(ws);
}

static hz_status frame_part(hz_scene *s, const render_part *part, int threads, hz_progress_fn progress, void *user,
                            hz_stats *stats, hz_error *err);

/* Every render runs on the scene's memory account, its worker threads too. */
hz_status render_frame_part(hz_scene *s, const render_part *part, int threads, hz_progress_fn progress,
                            void *user, hz_stats *stats, hz_error *err) {
    mem_account *prev = mem_enter(s->account);
    hz_status st = frame_part(s, part, threads, progress, user, stats, err);
    mem_enter(prev);
    return st;
}

static hz_status frame_part(hz_scene *s, const render_part *part, int threads, hz_progress_fn progress, void *user,
                            hz_stats *stats, hz_error *err) {
    film *f = s->film;
    const render_params *rp = &s->render;
    if (part->count < 1 || part->index < 0 || part->index >= part->count ||
        (unsigned)part->split > RENDER_SPLIT_SAMPLES) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: invalid frame part %d of %d", s->path, part->index, part->count);
        return HZ_ERR_INVALID;
    }
    if (f->deep && part->split == RENDER_SPLIT_SAMPLES) {
        hz_errorf(err, HZ_ERR_UNSUPPORTED, "%s: render.deep needs each pixel rendered by one part (not the samples split)",
                  s->path);
        return HZ_ERR_UNSUPPORTED;
    }
    int resume = s->film_resumed;
    s->film_resumed = 0;
    if (!resume) film_reset(f);
    f->complete = 0;
    int nthreads = threads > 0            ? threads
                   : rp->threads > 0      ? rp->threads
                   : s->default_threads > 0 ? s->default_threads /* the context's */
                                          : render_default_threads();
    job j;
    memset(&j, 0, sizeof j);
    j.s = s;
    j.f = f;
    j.tiles_x = (rp->width + TILE - 1) / TILE;
    j.tiles_y = (rp->height + TILE - 1) / TILE;
    part_range(s, part, &j);
    j.aov.albedo = film_channel(f, "albedo.R");
    j.aov.depth = film_channel(f, "depth.Z");
    j.aov.emission = film_channel(f, "emission.R");
    j.aov.direct = film_channel(f, "direct.R");
    j.aov.indirect = film_channel(f, "indirect.R");
    j.aov.density_evals = film_channel(f, "density_evals.Y");
    char lg[64];
    snprintf(lg, sizeof lg, "lightgroup_%s.R", rp->nlightgroups > 0 ? rp->lightgroups[0] : "");
    j.aov.lightgroup = rp->nlightgroups > 0 ? film_channel(f, lg) : -1; /* the groups' layers follow in order */
    j.noise_target = rp->noise_target;
    j.min_spp = (uint32_t)(rp->min_spp > 0 ? rp->min_spp : 0);
    j.npasses = 0;
    for (int b = j.sample0; b < j.sample1; b = render_pass_end(b)) ++j.npasses;
    j.time_limit = s->time_limit;
    atomic_init(&j.next_item, 0);
    atomic_init(&j.stopped, 0);
    atomic_init(&j.samples_done, 0);
    worker *ws = mem_calloc((size_t)nthreads, sizeof *ws);
    j.tile_passes = mem_calloc((size_t)(j.ntiles > 0 ? j.ntiles : 1), sizeof *j.tile_passes);
    j.pass_start = mem_alloc(sizeof *j.pass_start * (size_t)(j.npasses + 1));
    int ok = ws && j.tile_passes && j.pass_start;
    for (int i = 0; ok && i < nthreads; ++i) {
        ws[i].acc = mem_alloc(sizeof *ws[i].acc * TILE * TILE * (size_t)(f->nsums + FILM_RGBA));
        ws[i].acc_n = mem_alloc(sizeof *ws[i].acc_n * TILE * TILE);
        ok = ws[i].acc && ws[i].acc_n;
        if (ok && f->deep) {
            /* one bin more than the film's: film_deep_insert merges down from there */
            ws[i].deep = mem_alloc(sizeof *ws[i].deep * TILE * TILE * (size_t)(f->deep + 1) * FILM_DEEP_FIELDS);
            ws[i].deep_n = mem_alloc(sizeof *ws[i].deep_n * TILE * TILE);
            ws[i].deep_bg = mem_alloc(sizeof *ws[i].deep_bg * TILE * TILE * 3);
            ok = ws[i].deep && ws[i].deep_n && ws[i].deep_bg;
        }
    }
    if (!ok) {
        free_workers(ws, nthreads);
        mem_free(j.tile_passes);
        mem_free(j.pass_start);
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory starting %d render threads", s->path, nthreads);
        return HZ_ERR_NOMEM;
    }
    int npass = 0;
    for (int b = j.sample0; b < j.sample1; b = render_pass_end(b)) j.pass_start[npass++] = b;
    j.pass_start[npass] = j.sample1;
    for (int k = 0; k < npass; ++k)
        if (j.pass_start[k + 1] > j.sample1) j.pass_start[k + 1] = j.sample1;
    for (int k = 0; k < j.ntiles; ++k) atomic_init(&j.tile_passes[k], 0);
    count_ctx cc = {&j, 0, UINT32_MAX};
    uint64_t total = render_part_samples(s, part);
    if (resume) {
        for (int k = 0; k < j.ntiles; ++k) for_tile_pixels(&j, k, add_remaining, &cc);
        total = cc.sum;
    }
    j.t0 = now_seconds();
    if (s->deadline > 0) { /* a deadline also counts what came before this render */
        double left = s->deadline - j.t0 > 1e-9 ? s->deadline - j.t0 : 1e-9;
        if (!(j.time_limit > 0) || left < j.time_limit) j.time_limit = left;
    }
    double t0 = j.t0;
    int started = 0;
    for (int i = 0; i < nthreads; ++i) {
        ws[i].j = &j;
        if (mem_thread_create(&ws[i].thread, worker_main, &ws[i]) != 0) break; /* on the caller's account */
        ++started;
    }
    if (started == 0) {
        free_workers(ws, nthreads);
        mem_free(j.tile_passes);
        mem_free(j.pass_start);
        hz_errorf(err, HZ_ERR_INTERNAL, "%s: could not start a render thread", s->path);
        return HZ_ERR_INTERNAL;
    }
    /* the calling thread reports progress while the workers render (without a callback it
       only waits for them, so that the render time has no polling delay) */
    while (progress) {
        uint64_t done = atomic_load(&j.samples_done);
        progress(user, done, total, now_seconds() - t0);
        if (done >= total || atomic_load(&j.stopped)) break;
        struct timespec ts = {0, 100 * 1000 * 1000};
        nanosleep(&ts, NULL);
    }
    memset(stats, 0, sizeof *stats);
    stats->size = sizeof *stats;
    for (int i = 0; i < started; ++i) {
        pthread_join(ws[i].thread, NULL);
        const uint64_t rays[HZ_RAY_KINDS] = {ws[i].camera_rays, ws[i].alpha_rays, ws[i].c.shadow_rays,
                                             ws[i].c.indirect_rays};
        for (int k = 0; k < HZ_RAY_KINDS; ++k) {
            const trk_counters *t = &ws[i].c.trk[k];
            hz_ray_counts *o = &stats->by_kind[k];
            o->rays += rays[k];
            o->segments += t->segments;
            o->descents += t->descents;
            o->density_evaluations += t->density_evals;
            o->free_flight_evaluations += t->ff_evals;
            o->real_collisions += t->real_collisions;
            o->null_collisions += t->null_collisions;
            o->ratio_tracking_steps += t->ratio_steps;
        }
        stats->nonfinite_samples += ws[i].nonfinite;
        stats->render_cpu_seconds += ws[i].cpu_seconds;
    }
    render_stats_totals(stats);
    free_workers(ws, nthreads);
    uint64_t done = atomic_load(&j.samples_done);
    stats->render_seconds = now_seconds() - t0;
    stats->build_seconds = s->build_seconds;
    stats->samples_per_second = stats->render_seconds > 0 ? (double)done / stats->render_seconds : 0;
    stats->threads = started;
    stats->width = rp->width;
    stats->height = rp->height;
    stats->seed = rp->seed;
    stats->spp_target = rp->spp;
    int finished = 1;
    for (int k = 0; k < j.ntiles; ++k) finished &= atomic_load(&j.tile_passes[k]) == j.npasses;
    /* every pixel keeps the samples it has; the film's spp is the fewest (the target when
       every pixel took all its samples) */
    for (int k = 0; k < j.ntiles; ++k) for_tile_pixels(&j, k, fewest, &cc);
    f->spp = cc.fewest == UINT32_MAX ? 0 : (int)cc.fewest;
    if (finished && !(j.noise_target > 0)) f->spp = rp->spp;
    f->complete = finished;
    stats->stopped = !finished;
    stats->spp = f->spp;
    mem_free(j.tile_passes);
    mem_free(j.pass_start);
    return HZ_OK;
}

/* ---------------------------------------------------------------------------------------
   Public entry points for frames rendered in parts and for sequences
   --------------------------------------------------------------------------------------- */

hz_status hz_render_part(hz_scene *s, int part, int nparts, hz_progress_fn progress, void *user,
                         hz_stats *stats, hz_error *err) {
    render_part p = {RENDER_SPLIT_PIXELS, part, nparts};
    hz_status st = render_frame_part(s, &p, 0, progress, user, stats, err);
    if (st == HZ_OK) s->last_render_seconds = stats->render_seconds;
    return st;
}

hz_status hz_film_add(hz_scene *dst, const hz_scene *src, hz_error *err) {
    film *d = dst->film;
    const film *f = src->film;
    if (d->width != f->width || d->height != f->height || d->nchannels != f->nchannels ||
        dst->render.spp != src->render.spp) {
        hz_errorf(err, HZ_ERR_INVALID,
                  "%s: cannot add a %dx%d film with %d channels and %d spp to a %dx%d one with %d "
                  "channels and %d spp",
                  src->path, f->width, f->height, f->nchannels, src->render.spp, d->width, d->height,
                  d->nchannels, dst->render.spp);
        return HZ_ERR_INVALID;
    }
    film_add(d, f);
    /* the sum holds every pixel's samples once both parts did: its fewest, its completeness */
    size_t n = (size_t)d->width * (size_t)d->height;
    uint32_t fewest = UINT32_MAX;
    for (size_t p = 0; p < n; ++p)
        if (d->count[p] < fewest) fewest = d->count[p];
    d->spp = fewest == UINT32_MAX ? 0 : (int)fewest;
    d->complete = d->complete && f->complete;
    return HZ_OK;
}

hz_status hz_exr_check(const char *path, hz_error *err) {
    hz_status st = exrio_check(path, err);
    int spp, target, complete;
    if (st == HZ_OK) st = exrio_progress(path, &spp, &target, &complete, err);
    if (st == HZ_OK && !complete) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: a render stopped early: %d of %d samples per pixel", path, spp, target);
        st = HZ_ERR_INVALID;
    }
    return st;
}
