/* grid_load: load time and memory of one grid from each of several files, side by side (the
   Houdini smoke as .vdb against its .nvdb conversions, docs/performance.md). Each load runs
   in a fresh child process, so every one starts cold in the library (libopenvdb's
   registration included) though warm in the page cache (a first pass reads every file
   once); rounds interleave the files and the best of them is printed with the ratio to the
   first file. Printed per file: wall seconds to open the grid (read, inflate or convert,
   and the load-time pass over its tree), the bytes src/base/mem.c counts while it is open (held
   or mapped), the growth of the process's peak resident set over the open (transient
   memory included: libopenvdb's tree while a grid converts), and the grid's bytes.

   usage: grid_load [-r ROUNDS] [-g GRID] FILE...    (.vdb files are read as openvdb) */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include "haze/haze.h"
#include "nanovdb.h"

typedef struct sample {
    double seconds;
    long long counted, peak_growth, grid_bytes; /* bytes */
    int ok;
} sample;

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static long long peak_rss(void) {
    struct rusage u;
    getrusage(RUSAGE_SELF, &u);
    return (long long)u.ru_maxrss * 1024; /* kilobytes on Linux */
}

static int is_vdb(const char *path) {
    size_t n = strlen(path);
    return n > 4 && !strcmp(path + n - 4, ".vdb");
}

/* One cold open in a child process. */
static sample measure(const char *path, const char *grid) {
    sample s;
    memset(&s, 0, sizeof s);
    int fd[2];
    if (pipe(fd) != 0) return s;
    pid_t pid = fork();
    if (pid == 0) {
        close(fd[0]);
        sample c;
        memset(&c, 0, sizeof c);
        hz_error err;
        nvdb_grid *g = NULL;
        long long before = peak_rss();
        size_t held = hz_memory_in_use();
        double t0 = now();
        hz_status st = nvdb_grid_open_ex(path, grid, NVDB_SCALAR, is_vdb(path) ? NVDB_FMT_OPENVDB : NVDB_FMT_NANOVDB, 0, &g,
                                         NULL, &err);
        c.seconds = now() - t0;
        if (st == HZ_OK) {
            c.ok = 1;
            c.counted = (long long)(hz_memory_in_use() - held);
            c.peak_growth = peak_rss() - before;
            c.grid_bytes = (long long)nvdb_grid_bytes(g);
        } else {
            fprintf(stderr, "grid_load: %s\n", err.message);
        }
        nvdb_grid_close(g);
        ssize_t w = write(fd[1], &c, sizeof c);
        _exit(w == (ssize_t)sizeof c ? 0 : 1);
    }
    close(fd[1]);
    if (pid > 0) {
        if (read(fd[0], &s, sizeof s) != (ssize_t)sizeof s) s.ok = 0;
        waitpid(pid, NULL, 0);
    }
    close(fd[0]);
    return s;
}

int main(int argc, char **argv) {
    int rounds = 5, first = 1;
    const char *grid = "density";
    while (first < argc && argv[first][0] == '-') {
        if (!strcmp(argv[first], "-r") && first + 1 < argc) rounds = atoi(argv[first + 1]);
        else if (!strcmp(argv[first], "-g") && first + 1 < argc) grid = argv[first + 1];
        else break;
        first += 2;
    }
    int n = argc - first;
    if (n < 1 || rounds < 1) {
        fprintf(stderr, "usage: grid_load [-r ROUNDS] [-g GRID] FILE...\n");
        return 2;
    }
    sample *best = calloc((size_t)n, sizeof *best);
    for (int i = 0; i < n; ++i) { /* warm the page cache; the samples start from here */
        FILE *f = fopen(argv[first + i], "rb");
        char buf[1 << 16];
        while (f && fread(buf, 1, sizeof buf, f) > 0) {}
        if (f) fclose(f);
    }
    for (int r = 0; r < rounds; ++r)
        for (int i = 0; i < n; ++i) {
            sample s = measure(argv[first + i], grid);
            if (!s.ok) return 1;
            if (r == 0 || s.seconds < best[i].seconds) best[i] = s;
        }
    printf("%-44s %10s %8s %12s %12s %12s\n", "file", "load s", "ratio", "counted MiB", "peak+ MiB", "grid MiB");
    for (int i = 0; i < n; ++i)
        printf("%-44s %10.4f %8.2f %12.2f %12.2f %12.2f\n", argv[first + i], best[i].seconds, best[i].seconds / best[0].seconds,
               best[i].counted / 1048576.0, best[i].peak_growth / 1048576.0, best[i].grid_bytes / 1048576.0);
    free(best);
    return 0;
}
