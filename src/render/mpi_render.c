/* mpi_render: one frame across many processes with MPI: agreed failures, a tile share per
   rank, and the sum of the ranks' films onto rank 0. Without HAZE_MPI only the stubs and the
   launcher check are built. */
#define _GNU_SOURCE /* sched_getaffinity, CPU_COUNT */
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "clock.h"
#include "mem.h"
#include "film.h"
#include "render.h"

/* The environment variables MPI launchers set in every process they start: Open MPI's
   mpirun (OMPI_COMM_WORLD_SIZE), MPICH/Intel hydra and Slurm's PMI-2 (PMI_SIZE), and PMIx
   launchers such as srun --mpi=pmix (PMIX_RANK, with SLURM_STEP_NUM_TASKS under Slurm). */
static int env_count(const char *name) {
    const char *v = getenv(name);
    if (!v || !*v) return -1;
    char *end = NULL;
    long n = strtol(v, &end, 10);
    return *end == '\0' && n >= 0 && n <= INT_MAX ? (int)n : -1;
}

int hz_mpi_launched(void) {
    int n = env_count("OMPI_COMM_WORLD_SIZE");
    if (n < 1) n = env_count("PMI_SIZE");
    if (n < 1 && getenv("PMIX_RANK")) {
        n = env_count("SLURM_STEP_NUM_TASKS");
        if (n < 1) n = 1;
    }
    return n > 0 ? n : 0;
}

#ifndef HAZE_MPI

int hz_mpi_built(void) { return 0; }

static hz_status no_mpi(hz_error *err) {
    hz_errorf(err, HZ_ERR_UNSUPPORTED, "this haze was built without MPI (configure with -DHAZE_MPI=ON)");
    return HZ_ERR_UNSUPPORTED;
}

hz_status hz_mpi_init(int *argc, char ***argv, int *rank, int *nranks, hz_error *err) {
    (void)argc;
    (void)argv;
    *rank = 0;
    *nranks = 1;
    return no_mpi(err);
}
void hz_mpi_finalize(void) {}
hz_status hz_mpi_agree(hz_status st, hz_error *err) {
    (void)err;
    return st;
}
hz_status hz_mpi_broadcast_int(int *v, hz_error *err) {
    (void)v;
    (void)err;
    return HZ_OK;
}
hz_status hz_mpi_render(hz_scene *s, hz_progress_fn progress, void *user, hz_stats *stats,
                        double *rank_seconds, hz_error *err) {
    (void)s;
    (void)progress;
    (void)user;
    (void)stats;
    (void)rank_seconds;
    return no_mpi(err);
}

#else

#include <mpi.h>
#include <sched.h>
#include <stdio.h>

static struct {
    int up;          /* hz_mpi_init succeeded and hz_mpi_finalize has not run */
    int owned;       /* hz_mpi_init started MPI (else the caller did, and ends it) */
    int rank, size;  /* in MPI_COMM_WORLD */
    int host_ranks;  /* ranks on this host (sharing memory with this one) */
} mpi;

/* Values per MPI_Reduce call: counts are ints, and a bounded chunk keeps the reduction's
   temporary buffers small. 2^24 floats = 64 MiB. */
#define REDUCE_CHUNK (1 << 24)

int hz_mpi_built(void) { return 1; }

hz_status hz_mpi_init(int *argc, char ***argv, int *rank, int *nranks, hz_error *err) {
    *rank = 0;
    *nranks = 1;
    int provided = MPI_THREAD_SINGLE, was = 0;
    MPI_Initialized(&was);
    if (!was && MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) {
        hz_errorf(err, HZ_ERR_INTERNAL, "MPI_Init_thread failed");
        return HZ_ERR_INTERNAL;
    }
    if (was) MPI_Query_thread(&provided);
    if (provided < MPI_THREAD_FUNNELED) {
        /* render threads exist beside MPI even though only the main thread calls it */
        hz_errorf(err, HZ_ERR_UNSUPPORTED,
                  "the MPI library gives no thread support (MPI_THREAD_FUNNELED is needed)");
        if (!was) MPI_Finalize();
        return HZ_ERR_UNSUPPORTED;
    }
    MPI_Comm_rank(MPI_COMM_WORLD, &mpi.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &mpi.size);
    MPI_Comm host;
    mpi.host_ranks = 1;
    if (MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, mpi.rank, MPI_INFO_NULL, &host) ==
        MPI_SUCCESS) {
        MPI_Comm_size(host, &mpi.host_ranks);
        MPI_Comm_free(&host);
    }
    mpi.up = 1;
    mpi.owned = !was;
    *rank = mpi.rank;
    *nranks = mpi.size;
    return HZ_OK;
}

void hz_mpi_finalize(void) {
    if (!mpi.up) return;
    mpi.up = 0;
    if (mpi.owned) MPI_Finalize();
}

static hz_status not_up(hz_error *err) {
    hz_errorf(err, HZ_ERR_INTERNAL, "MPI is not initialized (call hz_mpi_init first)");
    return HZ_ERR_INTERNAL;
}

hz_status hz_mpi_agree(hz_status st, hz_error *err) {
    if (!mpi.up) return not_up(err);
    int mine = st != HZ_OK ? mpi.rank : mpi.size, first = mpi.size;
    int failed = st != HZ_OK, nfailed = 0;
    MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    if (first == mpi.size) return HZ_OK;
    MPI_Allreduce(&failed, &nfailed, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
    struct {
        int code;
        char message[sizeof err->message];
    } msg;
    memset(&msg, 0, sizeof msg);
    if (mpi.rank == first) {
        msg.code = (int)st;
        snprintf(msg.message, sizeof msg.message, "%s", err->message[0] ? err->message : hz_status_name(st));
    }
    MPI_Bcast(&msg, (int)sizeof msg, MPI_BYTE, first, MPI_COMM_WORLD);
    msg.message[sizeof msg.message - 1] = '\0';
    if (nfailed < mpi.size)
        hz_errorf(err, (hz_status)msg.code, "rank %d: %s", first, msg.message);
    else
        hz_errorf(err, (hz_status)msg.code, "%s", msg.message);
    return (hz_status)msg.code;
}

hz_status hz_mpi_broadcast_int(int *v, hz_error *err) {
    if (!mpi.up) return not_up(err);
    MPI_Bcast(v, 1, MPI_INT, 0, MPI_COMM_WORLD);
    return HZ_OK;
}

/* Render threads of this rank when the scene asks for all cores (threads 0): the cores the
   launcher bound the rank to, else, when it is unbound, its share of the host's cores (so
   that two unbound ranks on one host do not each start a thread per core). */
static int rank_threads(const hz_scene *s) {
    if (s->render.threads > 0) return s->render.threads;
    int online = render_default_threads(), bound = 0;
#ifdef CPU_COUNT
    cpu_set_t set;
    if (sched_getaffinity(0, sizeof set, &set) == 0) bound = CPU_COUNT(&set);
#endif
    if (bound > 0 && bound < online) return bound;
    int share = online / (mpi.host_ranks > 0 ? mpi.host_ranks : 1);
    return share > 0 ? share : 1;
}

/* The split among ranks: pixels interleaved, unless HAZE_MPI_SPLIT names another (tiles,
   blocks or samples), kept to measure balance against; see docs/cluster.md. Rank 0's
   choice holds. */
static hz_status split_of(render_split *out, hz_error *err) {
    int v = RENDER_SPLIT_PIXELS;
    if (mpi.rank == 0) {
        const char *e = getenv("HAZE_MPI_SPLIT");
        if (!e || !*e || !strcmp(e, "pixels")) v = RENDER_SPLIT_PIXELS;
        else if (!strcmp(e, "tiles")) v = RENDER_SPLIT_TILES;
        else if (!strcmp(e, "blocks")) v = RENDER_SPLIT_BLOCKS;
        else if (!strcmp(e, "samples")) v = RENDER_SPLIT_SAMPLES;
        else v = -1;
    }
    MPI_Bcast(&v, 1, MPI_INT, 0, MPI_COMM_WORLD);
    if (v < 0) {
        hz_errorf(err, HZ_ERR_INVALID,
                  "HAZE_MPI_SPLIT: unknown split (expected pixels, tiles, blocks or samples)");
        return HZ_ERR_INVALID;
    }
    *out = (render_split)v;
    return HZ_OK;
}

/* Rank 0's progress: its own share, scaled to the whole frame. */
typedef struct scaled_progress {
    hz_progress_fn fn;
    void *user;
    uint64_t own, frame; /* samples of rank 0's share and of the frame */
} scaled_progress;

static void on_share_progress(void *user, uint64_t done, uint64_t total, double seconds) {
    scaled_progress *p = user;
    (void)total;
    uint64_t d = done >= p->own ? p->frame : (uint64_t)((double)done / (double)p->own * (double)p->frame);
    if (d > p->frame) d = p->frame;
    p->fn(p->user, d, p->frame, seconds);
}

/* Every rank must hold the same frame: its film is summed pixel by pixel with the others. */
static hz_status check_same_frame(const hz_scene *s, hz_error *err) {
    const film *f = s->film;
    long long mine[6] = {f->width, f->height, f->nchannels, s->render.spp, (long long)s->render.seed,
                         s->render.alpha};
    long long root[6];
    memcpy(root, mine, sizeof root);
    MPI_Bcast(root, 6, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
    hz_status st = HZ_OK;
    if (memcmp(root, mine, sizeof root) != 0) {
        hz_errorf(err, HZ_ERR_INVALID,
                  "%s: the frame differs from rank 0's (%lldx%lld, %lld channels, %lld spp, seed %lld "
                  "here; %lldx%lld, %lld channels, %lld spp, seed %lld on rank 0)",
                  s->path, mine[0], mine[1], mine[2], mine[3], mine[4], root[0], root[1], root[2],
                  root[3], root[4]);
        st = HZ_ERR_INVALID;
    }
    return hz_mpi_agree(st, err);
}

/* Sums n values (floats, 32-bit counts, or bfloat16 spreads as integers) of every rank onto
   rank 0, in place there. Each pixel's sums are non-zero on one rank only (all splits but
   samples), and x + 0 == x exactly (the sums start at +0 and so are never -0), so rank 0
   ends with the bits of a single-process render. */
static void reduce_values(void *v, size_t n, MPI_Datatype type, size_t size) {
    unsigned char *b = v;
    for (size_t at = 0; at < n; at += REDUCE_CHUNK) {
        int c = (int)(n - at < REDUCE_CHUNK ? n - at : REDUCE_CHUNK);
        if (mpi.rank == 0) MPI_Reduce(MPI_IN_PLACE, b + at * size, c, type, MPI_SUM, 0, MPI_COMM_WORLD);
        else MPI_Reduce(b + at * size, NULL, c, type, MPI_SUM, 0, MPI_COMM_WORLD);
    }
}

hz_status hz_mpi_render(hz_scene *s, hz_progress_fn progress, void *user, hz_stats *stats,
                        double *rank_seconds, hz_error *err) {
    if (!mpi.up) return not_up(err);
    hz_status st = check_same_frame(s, err);
    render_split split = RENDER_SPLIT_PIXELS;
    if (st == HZ_OK) st = hz_mpi_agree(split_of(&split, err), err);
    if (st != HZ_OK) return st;

    render_part part = {split, mpi.rank, mpi.size};
    render_part whole = {RENDER_SPLIT_PIXELS, 0, 1};
    scaled_progress sp = {progress, user, render_part_samples(s, &part), render_part_samples(s, &whole)};
    int show = mpi.rank == 0 && progress && sp.own > 0;
    double t0 = now_seconds();
    st = render_frame_part(s, &part, rank_threads(s), show ? on_share_progress : NULL, show ? &sp : NULL,
                           stats, err);
    st = hz_mpi_agree(st, err);
    if (st != HZ_OK) return st;

    film *f = s->film;
    size_t npix = (size_t)f->width * (size_t)f->height;
    /* the spreads: under a pixel split one rank has a pixel's and the others 0, so their
       bfloat16 bits sum as integers to its own; under the samples split each rank's become
       sums of squares (in float, as the sums), summed, and back on rank 0 */
    float *sumsq = NULL;
    if (split == RENDER_SPLIT_SAMPLES) {
        sumsq = mem_alloc(npix * FILM_RGBA * sizeof *sumsq);
        if (!sumsq) hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory summing the ranks' films", s->path);
        st = hz_mpi_agree(sumsq ? HZ_OK : HZ_ERR_NOMEM, err);
        if (st != HZ_OK) {
            mem_free(sumsq);
            return st;
        }
        for (size_t p = 0; p < npix; ++p)
            for (int c = 0; c < FILM_RGBA; ++c) sumsq[p * FILM_RGBA + (size_t)c] = (float)film_sumsq(f, p, c);
        reduce_values(sumsq, npix * FILM_RGBA, MPI_FLOAT, sizeof(float));
    } else {
        reduce_values(f->m2, npix * FILM_RGBA, MPI_UINT16_T, sizeof(uint16_t));
    }
    reduce_values(f->sum, npix * (size_t)f->nsums, MPI_FLOAT, sizeof(float));
    reduce_values(f->count, npix, MPI_UINT32_T, sizeof(uint32_t));
    if (sumsq && mpi.rank == 0)
        for (size_t p = 0; p < npix; ++p)
            for (int c = 0; c < FILM_RGBA; ++c) film_set_sumsq(f, p, c, sumsq[p * FILM_RGBA + (size_t)c]);
    mem_free(sumsq);
    if (f->deep) { /* a pixel's bins are all on the rank that rendered it */
        reduce_values(f->deep_bins, npix * (size_t)f->deep * FILM_DEEP_FIELDS, MPI_FLOAT, sizeof(float));
        reduce_values(f->deep_n, npix, MPI_UINT32_T, sizeof(uint32_t));
        reduce_values(f->deep_bg, npix * 3, MPI_FLOAT, sizeof(float));
    }
    int complete = f->complete, all_complete = complete;
    MPI_Reduce(&complete, &all_complete, 1, MPI_INT, MPI_MIN, 0, MPI_COMM_WORLD);
    if (mpi.rank == 0) {
        /* the frame's fewest samples, and whether every rank finished */
        uint32_t fewest = UINT32_MAX;
        for (size_t p = 0; p < npix; ++p)
            if (f->count[p] < fewest) fewest = f->count[p];
        f->spp = fewest == UINT32_MAX ? 0 : (int)fewest;
        f->complete = all_complete;
        stats->spp = f->spp;
    }

    /* the per-kind counters, then the dropped samples; the totals follow from them */
    enum { PER_KIND = sizeof(hz_ray_counts) / sizeof(uint64_t), NC = HZ_RAY_KINDS * PER_KIND + 1 };
    uint64_t c[NC], sum[NC];
    memcpy(c, stats->by_kind, sizeof stats->by_kind);
    c[NC - 1] = stats->nonfinite_samples;
    MPI_Reduce(c, sum, NC, MPI_UINT64_T, MPI_SUM, 0, MPI_COMM_WORLD);
    double own = stats->render_seconds, build = stats->build_seconds, build_max = build;
    MPI_Reduce(&build, &build_max, 1, MPI_DOUBLE, MPI_MAX, 0, MPI_COMM_WORLD);
    double cpu = stats->render_cpu_seconds, cpu_sum = cpu;
    MPI_Reduce(&cpu, &cpu_sum, 1, MPI_DOUBLE, MPI_SUM, 0, MPI_COMM_WORLD);
    int threads = stats->threads, threads_sum = threads;
    MPI_Reduce(&threads, &threads_sum, 1, MPI_INT, MPI_SUM, 0, MPI_COMM_WORLD);
    double *each = mpi.rank == 0 ? mem_alloc(sizeof *each * (size_t)mpi.size) : NULL;
    int have = mpi.rank != 0 || each;
    /* every rank calls the same collectives; a failed allocation on rank 0 only loses the
       per-rank seconds, never the image */
    MPI_Bcast(&have, 1, MPI_INT, 0, MPI_COMM_WORLD);
    if (have) MPI_Gather(&own, 1, MPI_DOUBLE, each, 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
    if (rank_seconds && mpi.rank == 0)
        for (int r = 0; r < mpi.size; ++r) rank_seconds[r] = each ? each[r] : -1.0;
    mem_free(each);
    if (mpi.rank == 0) {
        memcpy(stats->by_kind, sum, sizeof stats->by_kind);
        stats->nonfinite_samples = sum[NC - 1];
        stats->render_cpu_seconds = cpu_sum;
        render_stats_totals(stats);
        stats->build_seconds = build_max;
        stats->threads = threads_sum;
        /* the job's wall time: the slowest rank, then the reduction */
        stats->render_seconds = now_seconds() - t0;
        stats->samples_per_second =
            stats->render_seconds > 0 ? (double)sp.frame / stats->render_seconds : 0;
    }
    s->last_render_seconds = stats->render_seconds;
    return HZ_OK;
}

#endif
