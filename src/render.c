/* render: image tiles over a pthread pool. Every sample draws from its own random stream,
   keyed by (seed, pixel, sample, pass), and every pixel is accumulated by one thread in
   sample order, so the image is bitwise the same for any thread count. */
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include "accel.h"
#include "camera.h"
#include "film.h"
#include "integrator.h"
#include "render.h"
#include "sampling.h"

#define TILE 16

/* film channel of each AOV's first component, -1 when not requested */
typedef struct aov_slots { int albedo, depth, emission, direct, indirect, density_evals; } aov_slots;

typedef struct job {
    aov_slots aov;
    hz_scene *s;
    film *f;
    int tiles_x, tiles_y, ntiles;
    atomic_int next_tile;
    atomic_ullong samples_done;
} job;

typedef struct worker {
    job *j;
    integ_counters c;
    uint64_t camera_rays, alpha_rays, nonfinite;
    pthread_t thread;
} worker;

static double now_seconds(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int render_default_threads(void) {
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)(n > 256 ? 256 : n) : 1;
}

static int finite3(vec3 v) { return isfinite(v.x) && isfinite(v.y) && isfinite(v.z); }
static void add3(double *d, vec3 v) { d[0] += v.x; d[1] += v.y; d[2] += v.z; }

static void render_pixel(worker *w, int x, int y) {
    hz_scene *s = w->j->s;
    film *f = w->j->f;
    const render_params *rp = &s->render;
    uint64_t pixel = (uint64_t)y * (uint64_t)rp->width + (uint64_t)x;
    double *sum = &f->sum[pixel * (uint64_t)f->nchannels];
    double *sq = &f->sumsq[pixel * 4];
    float sh0 = s->cam.shutter[0], sh1 = s->cam.shutter[1];
    for (int i = 0; i < rp->spp; ++i) {
        rng g;
        rng_seed(&g, rp->seed, pixel, (uint64_t)i, 0);
        /* the pixel filter by importance sampling: a tent of radius 1 pixel */
        float fx = (float)x + 0.5f + smp_tent(rng_f(&g));
        float fy = (float)y + 0.5f + smp_tent(rng_f(&g));
        float time = sh0 + (sh1 - sh0) * rng_f(&g);
        ray3 r = cam_ray(&s->cam, rp->width, rp->height, fx, fy, time);
        ++w->camera_rays;
        uint64_t evals0 = w->c.trk.density_evals;
        integ_result res;
        integ_radiance(s, r, &g, &w->c, &res);
        vec3 L = res.radiance;
        if (!finite3(L) || !finite3(res.emission) || !finite3(res.direct) || !finite3(res.indirect)) {
            ++w->nonfinite;
            L = res.emission = res.direct = res.indirect = v3s(0);
        }
        float a = 0.0f;
        if (rp->alpha) {
            /* the alpha pass traces the same camera ray with a stream of its own */
            rng ga;
            rng_seed(&ga, rp->seed, pixel, (uint64_t)i, 1);
            ++w->alpha_rays;
            a = integ_alpha(s, r, &ga, &w->c);
            if (!isfinite(a)) {
                ++w->nonfinite;
                a = 0.0f;
            }
        }
        sum[0] += L.x; sum[1] += L.y; sum[2] += L.z; sum[3] += a;
        if (f->nchannels > FILM_RGBA) {
            const aov_slots *ao = &w->j->aov;
            if (ao->albedo >= 0) add3(sum + ao->albedo, res.albedo);
            if (ao->depth >= 0) sum[ao->depth] += res.depth;
            if (ao->emission >= 0) add3(sum + ao->emission, res.emission);
            if (ao->direct >= 0) add3(sum + ao->direct, res.direct);
            if (ao->indirect >= 0) add3(sum + ao->indirect, res.indirect);
            if (ao->density_evals >= 0) sum[ao->density_evals] += (double)(w->c.trk.density_evals - evals0);
        }
        sq[0] += (double)L.x * L.x; sq[1] += (double)L.y * L.y; sq[2] += (double)L.z * L.z;
        sq[3] += (double)a * a;
    }
}

static void *worker_main(void *arg) {
    worker *w = arg;
    job *j = w->j;
    const render_params *rp = &j->s->render;
    for (;;) {
        int t = atomic_fetch_add(&j->next_tile, 1);
        if (t >= j->ntiles) break;
        int tx = t % j->tiles_x, ty = t / j->tiles_x;
        int x0 = tx * TILE, y0 = ty * TILE;
        int x1 = x0 + TILE < rp->width ? x0 + TILE : rp->width;
        int y1 = y0 + TILE < rp->height ? y0 + TILE : rp->height;
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x) render_pixel(w, x, y);
        atomic_fetch_add(&j->samples_done, (unsigned long long)(x1 - x0) * (y1 - y0) * rp->spp);
    }
    return NULL;
}

hz_status render_frame(hz_scene *s, hz_progress_fn progress, void *user, hz_stats *stats, hz_error *err) {
    film *f = s->film;
    const render_params *rp = &s->render;
    memset(f->sum, 0, sizeof(double) * (size_t)f->width * f->height * f->nchannels);
    memset(f->sumsq, 0, sizeof(double) * (size_t)f->width * f->height * 4);
    f->spp = 0;
    int nthreads = rp->threads > 0 ? rp->threads : render_default_threads();
    job j;
    j.s = s;
    j.f = f;
    j.tiles_x = (rp->width + TILE - 1) / TILE;
    j.tiles_y = (rp->height + TILE - 1) / TILE;
    j.ntiles = j.tiles_x * j.tiles_y;
    j.aov.albedo = film_channel(f, "albedo.R");
    j.aov.depth = film_channel(f, "depth.Z");
    j.aov.emission = film_channel(f, "emission.R");
    j.aov.direct = film_channel(f, "direct.R");
    j.aov.indirect = film_channel(f, "indirect.R");
    j.aov.density_evals = film_channel(f, "density_evals.Y");
    atomic_init(&j.next_tile, 0);
    atomic_init(&j.samples_done, 0);
    worker *ws = calloc((size_t)nthreads, sizeof *ws);
    if (!ws) {
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory starting %d render threads", s->path, nthreads);
        return HZ_ERR_NOMEM;
    }
    uint64_t total = (uint64_t)rp->width * rp->height * rp->spp;
    double t0 = now_seconds();
    int started = 0;
    for (int i = 0; i < nthreads; ++i) {
        ws[i].j = &j;
        if (pthread_create(&ws[i].thread, NULL, worker_main, &ws[i]) != 0) break;
        ++started;
    }
    if (started == 0) {
        free(ws);
        hz_errorf(err, HZ_ERR_INTERNAL, "%s: could not start a render thread", s->path);
        return HZ_ERR_INTERNAL;
    }
    /* the calling thread reports progress while the workers render */
    for (;;) {
        uint64_t done = atomic_load(&j.samples_done);
        if (progress) progress(user, done, total, now_seconds() - t0);
        if (done >= total) break;
        struct timespec ts = {0, 100 * 1000 * 1000};
        nanosleep(&ts, NULL);
    }
    memset(stats, 0, sizeof *stats);
    for (int i = 0; i < started; ++i) {
        pthread_join(ws[i].thread, NULL);
        stats->camera_rays += ws[i].camera_rays;
        stats->alpha_rays += ws[i].alpha_rays;
        stats->shadow_rays += ws[i].c.shadow_rays;
        stats->indirect_rays += ws[i].c.indirect_rays;
        stats->density_evaluations += ws[i].c.trk.density_evals;
        stats->segments += ws[i].c.trk.segments;
        stats->real_collisions += ws[i].c.trk.real_collisions;
        stats->null_collisions += ws[i].c.trk.null_collisions;
        stats->nonfinite_samples += ws[i].nonfinite;
    }
    free(ws);
    stats->render_seconds = now_seconds() - t0;
    stats->build_seconds = s->build_seconds;
    stats->samples_per_second = stats->render_seconds > 0 ? (double)total / stats->render_seconds : 0;
    stats->spp = rp->spp;
    stats->threads = started;
    stats->width = rp->width;
    stats->height = rp->height;
    stats->seed = rp->seed;
    f->spp = rp->spp;
    return HZ_OK;
}
