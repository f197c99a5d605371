/* haze: the command-line renderer; the only code of the project that prints to the user and exits. */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <jansson.h>

#include "haze/haze.h"

/* Exit statuses: 0 success; 2 bad input, bad options or any other failure; 3 stopped by
   --time-limit; 128 + N stopped by signal N (SIGINT 130, SIGTERM 143). A stopped render
   leaves a valid EXR of the samples done and a checkpoint to resume from. */
#define EXIT_OK 0
#define EXIT_ERR 2
#define EXIT_TIME_LIMIT 3

/* Option limits: generous, but small enough that no product of them overflows an int64. */
#define MAX_SPP INT_MAX
#define MAX_THREADS 4096
#define MAX_SIDE 65536

/* ---------------------------------------------------------------------------------------
   Messages
   --------------------------------------------------------------------------------------- */

/* In an MPI job, errors are not printed where they happen: the first one a rank meets in a
   step is kept here, the ranks agree on the step's outcome (agree_step), and rank 0 prints
   the message of the lowest failing rank, once. */
static struct {
    int on;         /* keep messages instead of printing them */
    char msg[1024]; /* the first message kept ("" when none), the size of hz_error.message */
} captured;

/* Prints the one-line error "haze: <message>" and returns the exit status for errors. */
static int errorf(const char *fmt, ...) {
    char msg[1400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    /* the contract is one line: a stray newline would break scripts that read it */
    for (char *p = msg; *p; ++p)
        if (*p == '\n' || *p == '\r') *p = ' ';
    if (captured.on) {
        if (!captured.msg[0]) {
            size_t n = strlen(msg) < sizeof captured.msg ? strlen(msg) : sizeof captured.msg - 1;
            memcpy(captured.msg, msg, n);
            captured.msg[n] = '\0';
        }
        return EXIT_ERR;
    }
    fprintf(stderr, "haze: %s\n", msg);
    return EXIT_ERR;
}

static const char usage_main[] =
    "usage: haze COMMAND [OPTIONS]\n"
    "\n"
    "haze is a volume path tracer. Commands:\n"
    "  render SCENE   render a scene file to an OpenEXR image (and a PNG preview)\n"
    "  info SCENE     print what a scene holds\n"
    "  help [COMMAND] print this help, or the help of one command\n"
    "\n"
    "Global options:\n"
    "  -h, --help     print this help and exit\n"
    "  --version      print the version and exit\n"
    "\n"
    "render options:\n"
    "  -o, --output OUT.exr   output EXR path (default: the scene's render.output)\n"
    "  --spp N                samples per pixel (positive integer)\n"
    "  --threads N            worker threads; 0 = all cores\n"
    "  --seed N               base seed, 0 to 9223372036854775807\n"
    "  --resolution WxH       image size in pixels, e.g. 1280x720\n"
    "  --png                  also write an sRGB PNG preview beside the EXR (.exr -> .png)\n"
    "  --preview SECONDS      while rendering, rewrite OUT.preview.png and OUT.exr\n"
    "                         (haze:complete 0) at most every SECONDS\n"
    "  --stats STATS.json     write render statistics as JSON\n"
    "  --frames A:B           render frames A to B of a sequence: SCENE is a pattern\n"
    "                         such as shot.%04d.json, or one scene whose paths hold\n"
    "                         patterns (smoke.%04d.vdb); complete frames are skipped\n"
    "  --time-limit SECONDS   stop cleanly once SECONDS have passed since haze started\n"
    "                         (exit 3), leaving a partial EXR and a checkpoint\n"
    "  --memory-limit SIZE    fail before rendering when haze's data would pass SIZE\n"
    "                         (such as 8G or 50%; 0 for none; default 90%)\n"
    "  --checkpoint FILE      where a stopped render saves its checkpoint\n"
    "                         (default: OUT.exr.ckpt)\n"
    "  --resume FILE          finish a stopped render from its checkpoint\n"
    "  -q, --quiet            print no progress and no summary\n"
    "\n"
    "Outputs (EXR, PNG, statistics, checkpoint) follow symbolic links; a device such as\n"
    "/dev/null or a FIFO with a reader is written in place; a directory is refused.\n"
    "\n"
    "Under an MPI launcher (mpirun -np N haze render ...), a haze built with\n"
    "-DHAZE_MPI=ON shares each frame among the N processes; rank 0 writes the image.\n"
    "\n"
    "info options:\n"
    "  --json                 print the facts as JSON\n"
    "  --frame N              the frame that fills the frame patterns of the paths\n"
    "\n"
    "Exit status: 0 on success, 2 on bad input or any error (one line on stderr),\n"
    "3 stopped by --time-limit, 128 + N stopped by signal N (a partial EXR and a\n"
    "checkpoint are written).\n";

static const char usage_render[] =
    "usage: haze render SCENE [OPTIONS]\n"
    "       haze render --resume CHECKPOINT [OPTIONS]\n"
    "\n"
    "Loads SCENE (a haze-1 JSON file), renders it and writes an OpenEXR image.\n"
    "Options override the scene's render block:\n"
    "  -o, --output OUT.exr   output EXR path (default: the scene's render.output)\n"
    "  --spp N                samples per pixel (positive integer)\n"
    "  --threads N            worker threads; 0 = all cores\n"
    "  --seed N               base seed, 0 to 9223372036854775807; the image depends only\n"
    "                         on scene and seed, whatever the thread count\n"
    "  --resolution WxH       image size in pixels, e.g. 1280x720\n"
    "  --png                  also write an sRGB PNG preview: OUT.exr -> OUT.png\n"
    "  --preview SECONDS      a live preview: after a tile finishes a pass, at most\n"
    "                         every SECONDS, rewrite OUT.preview.png and OUT.exr (with\n"
    "                         haze:complete 0) from the image so far, each whole (a\n"
    "                         temporary renamed onto it), so a viewer that reloads\n"
    "                         shows the render converging; OUT must be a file\n"
    "  --stats STATS.json     write render statistics (rays, density evaluations,\n"
    "                         segments, collisions, timings) as JSON\n"
    "  --frames A:B           render frames A to B (inclusive) of a sequence: the\n"
    "                         frame fills every frame pattern (%d, %4d, %04d; %%\n"
    "                         is a literal %) of SCENE (shot.%04d.json, one file\n"
    "                         per frame) and of the file paths inside it (grids,\n"
    "                         meshes, maps, render.output: smoke.%04d.vdb), so one\n"
    "                         scene can render a shot; each frame goes to its\n"
    "                         scene's render.output, or to -o and --stats written the\n"
    "                         same way (they need a pattern when A < B); frames whose\n"
    "                         EXR is complete are skipped, so a rerun after a\n"
    "                         failure redoes only what is missing\n"
    "  --time-limit SECONDS   stop cleanly once SECONDS have passed since haze started\n"
    "                         (loading counts; writing the EXR and checkpoint after the\n"
    "                         stop does not) (exit 3); with --frames, for the whole range\n"
    "  --memory-limit SIZE    fail before rendering when haze's data would pass SIZE:\n"
    "                         bytes with K, M, G or T, a percentage of physical memory\n"
    "                         such as 50%, or 0 for none (default: 90%)\n"
    "  --checkpoint FILE      where a stopped render saves its checkpoint\n"
    "                         (default: OUT.exr.ckpt; none when OUT is a device or FIFO)\n"
    "  --resume FILE          finish a stopped render from its checkpoint (give no\n"
    "                         SCENE): it writes the files the first run asked for (EXR,\n"
    "                         PNG, statistics); -o, --spp (a higher target), --threads,\n"
    "                         --png, --stats, --time-limit and --checkpoint may change\n"
    "  -q, --quiet            print no progress and no summary\n"
    "  -h, --help             print this help and exit\n";

/* The rest of render's help: C11 promises string literals of 4095 characters only. */
static const char usage_render_notes[] =
    "\n"
    "Outputs: every file written (EXR, PNG, statistics, checkpoint) goes to a temporary\n"
    "beside its real target, renamed when whole; symbolic links are followed and kept.\n"
    "A character device (/dev/null discards) or a FIFO that a process reads is written\n"
    "in place; a directory, a block device or a FIFO without a reader is refused.\n"
    "--png needs OUT to be a file.\n"
    "\n"
    "SIGINT (Ctrl-C) or SIGTERM stops a render cleanly: the samples in flight finish, the\n"
    "EXR holds the image so far (haze:spp reached, haze:complete 0) and the checkpoint\n"
    "the rest; exit 128 + signal. haze render --resume then gives bitwise the image of an\n"
    "uninterrupted render. A second signal kills at once.\n"
    "\n"
    "Progress goes to stderr: an updating bar on a terminal, else one line per 10%.\n"
    "Values may also be written as --spp=N.\n"
    "\n"
    "Many processes: built with -DHAZE_MPI=ON and started by an MPI launcher\n"
    "(mpirun -np N haze render SCENE, or srun), haze shares each frame's pixels\n"
    "among the N ranks; rank 0 writes the image, bitwise the image one process\n"
    "renders. A rank that fails fails the job, with that rank's message.\n"
    "--threads counts per rank.\n";

static const char usage_info[] =
    "usage: haze info SCENE [--json] [--frame N]\n"
    "\n"
    "Loads SCENE and prints a summary of it on stdout.\n"
    "  --json       print the facts as (indented) JSON\n"
    "  --frame N    the frame that fills the frame patterns (%04d) of SCENE and its paths\n"
    "  -h, --help   print this help and exit\n";

/* Writes text to stdout and reports a failed write (a closed pipe, a full disk). */
static int print_stdout(const char *text) {
    fputs(text, stdout);
    size_t n = strlen(text);
    if (n == 0 || text[n - 1] != '\n') fputc('\n', stdout);
    if (fflush(stdout) != 0 || ferror(stdout))
        return errorf("cannot write to standard output: %s", strerror(errno));
    return EXIT_OK;
}

static int print_render_help(void) {
    fputs(usage_render, stdout);
    return print_stdout(usage_render_notes);
}

/* ---------------------------------------------------------------------------------------
   Option parsing
   --------------------------------------------------------------------------------------- */

/* Does arg name the option `name`, as "--name" (value in the next argument) or
   "--name=value"? On a match *inline_val is the value after '=' or NULL. */
static int is_opt(const char *arg, const char *name, const char **inline_val) {
    size_t n = strlen(name);
    if (strncmp(arg, name, n) != 0) return 0;
    if (arg[n] == '\0') {
        *inline_val = NULL;
        return 1;
    }
    if (arg[n] == '=' && name[1] == '-') { /* only long options take "=value" */
        *inline_val = arg + n + 1;
        return 1;
    }
    return 0;
}

/* The value of an option: inline ("--spp=4") or the next argument ("--spp 4"). */
static int opt_value(int argc, char **argv, int *i, const char *name, const char *inline_val,
                     const char **val) {
    if (inline_val) {
        *val = inline_val;
        return EXIT_OK;
    }
    if (*i + 1 >= argc) return errorf("%s: missing value", name);
    *val = argv[++*i];
    return EXIT_OK;
}

/* Parses a decimal integer strictly: digits only (no sign, no spaces), within [lo, hi]. */
static int parse_int(const char *s, long long lo, long long hi, long long *out) {
    if (s[0] < '0' || s[0] > '9') return 0;
    for (const char *p = s; *p; ++p)
        if (*p < '0' || *p > '9') return 0;
    errno = 0;
    char *end = NULL;
    long long v = strtoll(s, &end, 10);
    if (errno == ERANGE || *end != '\0' || v < lo || v > hi) return 0;
    *out = v;
    return 1;
}

static int int_option(const char *name, const char *val, long long lo, long long hi,
                      const char *what, long long *out) {
    if (!parse_int(val, lo, hi, out))
        return errorf("%s: expected %s, got \"%s\"", name, what, val);
    return EXIT_OK;
}

/* "WIDTHxHEIGHT", both positive and at most MAX_SIDE. */
static int resolution_option(const char *name, const char *val, int *w, int *h) {
    const char *x = strchr(val, 'x');
    if (!x) x = strchr(val, 'X');
    long long lw = 0, lh = 0;
    int ok = 0;
    if (x && x != val && (size_t)(x - val) < 32) {
        char wbuf[32];
        memcpy(wbuf, val, (size_t)(x - val));
        wbuf[x - val] = '\0';
        ok = parse_int(wbuf, 1, MAX_SIDE, &lw) && parse_int(x + 1, 1, MAX_SIDE, &lh);
    }
    if (!ok)
        return errorf("%s: expected WIDTHxHEIGHT with integers from 1 to %d, got \"%s\"",
                      name, MAX_SIDE, val);
    *w = (int)lw;
    *h = (int)lh;
    return EXIT_OK;
}

/* ---------------------------------------------------------------------------------------
   Progress
   --------------------------------------------------------------------------------------- */

enum { PROGRESS_OFF = 0, PROGRESS_BAR, PROGRESS_LINES };

/* The state of the progress display. The library may call back from any worker thread,
   so every callback takes the lock. */
typedef struct progress {
    pthread_mutex_t lock;
    int mode;          /* PROGRESS_* */
    int drawn;         /* at least one bar drawn */
    int bar_open;      /* a bar is on screen without its newline */
    double start;      /* monotonic clock at the start of the render, seconds */
    double last_draw;  /* monotonic clock at the last bar drawn, seconds */
    int last_pct;      /* percent of the last bar drawn */
    int next_decile;   /* lines mode: the next multiple of 10% to report */
    uint64_t last_done;
    /* --preview: the film rewritten as OUT.exr (haze:complete 0) and OUT.preview.png */
    double preview_every;    /* seconds between previews; 0: none */
    double preview_last;     /* monotonic clock at the last one (the render's start at first) */
    uint64_t preview_done;   /* samples done at the last one */
    const hz_scene *scene;
    const char *exr, *preview_png;
    int previews;            /* previews written */
    int preview_failed;      /* a preview failed (warned once; no more are tried) */
} progress;

static double now_seconds(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The monotonic clock when main started: --time-limit counts from here. */
static double process_start;

static void format_rate(char *buf, size_t n, double rate) {
    if (!(rate >= 0) || !isfinite(rate)) snprintf(buf, n, "-");
    else if (rate < 1e4) snprintf(buf, n, "%.0f", rate);
    else if (rate < 1e6) snprintf(buf, n, "%.1f k", rate / 1e3);
    else if (rate < 1e9) snprintf(buf, n, "%.2f M", rate / 1e6);
    else snprintf(buf, n, "%.2f G", rate / 1e9);
}

static void format_eta(char *buf, size_t n, double secs) {
    if (!(secs >= 0) || !isfinite(secs) || secs > 1e8) {
        snprintf(buf, n, "-");
        return;
    }
    long s = (long)(secs + 0.5);
    if (s < 60) snprintf(buf, n, "%ld s", s);
    else if (s < 3600) snprintf(buf, n, "%ld min %02ld s", s / 60, s % 60);
    else snprintf(buf, n, "%ld h %02ld min", s / 3600, (s / 60) % 60);
}

static void draw_bar(progress *p, double frac, double rate, double eta) {
    enum { WIDTH = 30 };
    char bar[WIDTH + 1];
    int fill = (int)(frac * WIDTH);
    for (int k = 0; k < WIDTH; ++k) bar[k] = k < fill ? '#' : '.';
    bar[WIDTH] = '\0';
    char r[32], e[32];
    format_rate(r, sizeof r, rate);
    format_eta(e, sizeof e, eta);
    /* trailing spaces wipe what a longer previous line left */
    fprintf(stderr, "\rhaze: [%s] %3d%%  %s samples/s  ETA %s      ", bar, (int)(frac * 100.0), r, e);
    fflush(stderr);
    p->drawn = 1;
    p->bar_open = 1;
}

/* --preview: after a tile finished a pass since the last preview (done grew), at most every
   preview_every seconds; written from this, the rendering thread's own, callback while the
   workers go on, and never a tile in the middle of its fold (hz_write_preview). */
static void preview(progress *p, uint64_t done, double now) {
    if (p->preview_every <= 0 || p->preview_failed || done <= p->preview_done ||
        now - p->preview_last < p->preview_every)
        return;
    hz_error err;
    memset(&err, 0, sizeof err);
    if (hz_write_preview(p->scene, p->exr, p->preview_png, &err) != HZ_OK) {
        p->preview_failed = 1;
        if (p->bar_open) fputc('\n', stderr);
        p->bar_open = 0;
        fprintf(stderr, "haze: warning: --preview: %s (no more previews)\n", err.message);
    } else {
        ++p->previews;
    }
    p->preview_done = done;
    p->preview_last = now_seconds();
}

static void on_progress(void *user, uint64_t done, uint64_t total, double seconds) {
    progress *p = user;
    if (!p || total == 0) return;
    pthread_mutex_lock(&p->lock);
    preview(p, done, now_seconds());
    if (p->mode == PROGRESS_OFF) {
        pthread_mutex_unlock(&p->lock);
        return;
    }
    if (done > total) done = total;
    if (done < p->last_done) p->next_decile = 1; /* a new pass started over */
    p->last_done = done;
    double now = now_seconds();
    if (!(seconds > 0)) seconds = now - p->start; /* the library's clock, else ours */
    double frac = (double)done / (double)total;
    double rate = seconds > 0 ? (double)done / seconds : 0.0;
    double eta = rate > 0 ? (double)(total - done) / rate : -1.0;
    int pct = (int)(frac * 100.0);
    if (p->mode == PROGRESS_BAR) {
        /* at most ~10 redraws a second, but always the last step */
        if (!p->drawn || now - p->last_draw >= 0.1 || (done == total && p->last_pct != 100)) {
            draw_bar(p, frac, rate, eta);
            p->last_draw = now;
            p->last_pct = pct;
        }
    } else if (pct / 10 >= p->next_decile) {
        char e[32];
        format_eta(e, sizeof e, eta);
        fprintf(stderr, "haze: %d%% (%llu samples, %.0f samples/s, ETA %s)\n", pct,
                (unsigned long long)done, rate, e);
        fflush(stderr);
        p->next_decile = pct / 10 + 1;
    }
    pthread_mutex_unlock(&p->lock);
}

/* Ends an open bar line so that what follows starts on a line of its own. */
static void progress_close(progress *p) {
    pthread_mutex_lock(&p->lock);
    if (p->bar_open) {
        fputc('\n', stderr);
        p->bar_open = 0;
    }
    pthread_mutex_unlock(&p->lock);
}

/* ---------------------------------------------------------------------------------------
   Files
   --------------------------------------------------------------------------------------- */

/* Fails early, before hours of rendering, when a file could not be written where path leads
   (the rules of every output: hz_output_check). Creates nothing. *is_file (may be NULL): 1
   for a file, 0 for a device or FIFO written in place. */
static int check_writable(const char *path, const char *what, int *is_file) {
    hz_error err;
    memset(&err, 0, sizeof err);
    if (hz_output_check(path, what, is_file, &err) != HZ_OK) return errorf("%s", err.message);
    return EXIT_OK;
}

/* Removes what this run wrote at path (the file a link leads to; never a device or FIFO). */
static void remove_output(const char *path) {
    hz_error err;
    hz_output_remove(path, &err);
}

/* OUT.exr -> OUT.SUFFIX (any case of ".exr"); otherwise OUT -> OUT.SUFFIX. Caller frees. */
static char *path_beside(const char *exr, const char *suffix) {
    size_t n = strlen(exr);
    const char *slash = strrchr(exr, '/');
    size_t base = slash ? (size_t)(slash - exr) + 1 : 0;
    size_t keep = n;
    if (n >= base + 5) { /* a name, not just ".exr" */
        const char *ext = exr + n - 4;
        if (ext[0] == '.' && (ext[1] | 0x20) == 'e' && (ext[2] | 0x20) == 'x' &&
            (ext[3] | 0x20) == 'r')
            keep = n - 4;
    }
    size_t k = strlen(suffix);
    char *png = malloc(keep + k + 1);
    if (!png) return NULL;
    memcpy(png, exr, keep);
    memcpy(png + keep, suffix, k + 1);
    return png;
}

static char *png_path_for(const char *exr) { return path_beside(exr, ".png"); }

/* ---------------------------------------------------------------------------------------
   Statistics
   --------------------------------------------------------------------------------------- */

static json_t *json_count(uint64_t v) {
    return json_integer(v > (uint64_t)INT64_MAX ? INT64_MAX : (json_int_t)v);
}

/* jansson refuses NaN and infinities: write them as null. */
static json_t *json_number(double v) {
    return isfinite(v) ? json_real(v) : json_null();
}

/* Writes the statistics. nranks > 0 (an MPI job) adds "ranks" and, when rank_seconds is given, each rank's own
   render seconds. */
static int write_stats(const char *path, const char *scene_path, const hz_stats *st, int nranks,
                       const double *rank_seconds) {
    json_t *root = json_pack(
        "{s:s, s:o, s:o, s:o, s:o, s:o, s:o, s:o, s:o, s:o, s:o, s:o, s:o}",
        "scene", scene_path,
        "camera_rays", json_count(st->camera_rays),
        "alpha_rays", json_count(st->alpha_rays),
        "shadow_rays", json_count(st->shadow_rays),
        "indirect_rays", json_count(st->indirect_rays),
        "density_evaluations", json_count(st->density_evaluations),
        "segments", json_count(st->segments),
        "real_collisions", json_count(st->real_collisions),
        "null_collisions", json_count(st->null_collisions),
        "nonfinite_samples", json_count(st->nonfinite_samples),
        "build_seconds", json_number(st->build_seconds),
        "render_seconds", json_number(st->render_seconds),
        "samples_per_second", json_number(st->samples_per_second));
    if (!root) return errorf("cannot build the statistics JSON (out of memory?)");

    /* after the totals: the same counters per kind of ray, with tracking efficiency (real
       collisions per free-flight density evaluation; null when free flight evaluated nothing) */
    json_object_set_new(root, "render_cpu_seconds", json_number(st->render_cpu_seconds));
    json_object_set_new(root, "descents", json_count(st->descents));
    json_object_set_new(root, "ratio_tracking_steps", json_count(st->ratio_tracking_steps));
    static const char *const kinds[HZ_RAY_KINDS] = {"camera", "alpha", "shadow", "indirect"};
    json_t *by = json_object();
    for (int k = 0; by && k < HZ_RAY_KINDS; ++k) {
        const hz_ray_counts *c = &st->by_kind[k];
        json_t *o = json_pack("{s:o, s:o, s:o, s:o, s:o, s:o, s:o, s:o, s:o}", "rays", json_count(c->rays),
                              "segments", json_count(c->segments), "descents", json_count(c->descents),
                              "density_evaluations", json_count(c->density_evaluations),
                              "free_flight_evaluations", json_count(c->free_flight_evaluations),
                              "real_collisions", json_count(c->real_collisions), "null_collisions",
                              json_count(c->null_collisions), "ratio_tracking_steps",
                              json_count(c->ratio_tracking_steps), "tracking_efficiency",
                              c->free_flight_evaluations
                                  ? json_real((double)c->real_collisions / (double)c->free_flight_evaluations)
                                  : json_null());
        if (o) json_object_set_new(by, kinds[k], o);
    }
    if (by) json_object_set_new(root, "classes", by);
    json_object_set_new(root, "width", json_integer(st->width));
    json_object_set_new(root, "height", json_integer(st->height));
    json_object_set_new(root, "spp", json_integer(st->spp));
    json_object_set_new(root, "threads", json_integer(st->threads));
    json_object_set_new(root, "seed", json_integer((json_int_t)st->seed));
    /* the most bytes the memory counter saw in use (this process: the scene, the film and
       the writers' buffers, which have run by now) */
    json_object_set_new(root, "memory_peak_bytes", json_count(hz_memory_peak()));
    if (nranks > 0) {
        json_object_set_new(root, "ranks", json_integer(nranks));
        if (rank_seconds) {
            json_t *each = json_array();
            for (int r = 0; r < nranks; ++r) json_array_append_new(each, json_number(rank_seconds[r]));
            json_object_set_new(root, "rank_render_seconds", each);
        }
    }

    /* written as every output is: through a temporary beside the real file, or in place */
    char *text = json_dumps(root, JSON_INDENT(2) | JSON_ENSURE_ASCII);
    json_decref(root);
    size_t n = text ? strlen(text) : 0;
    char *line = text ? realloc(text, n + 2) : NULL;
    if (!line) {
        free(text);
        return errorf("cannot build the statistics JSON (out of memory?)");
    }
    line[n] = '\n';
    line[n + 1] = '\0';
    hz_error err;
    memset(&err, 0, sizeof err);
    int rc = hz_write_file(path, "statistics", line, n + 1, &err) == HZ_OK ? EXIT_OK : errorf("%s", err.message);
    free(line);
    return rc;
}

/* ---------------------------------------------------------------------------------------
   Commands
   --------------------------------------------------------------------------------------- */

typedef struct render_args {
    const char *scene; /* the scene, or with --frames its pattern */
    const char *stats;
    const char *resume;     /* --resume CHECKPOINT */
    const char *checkpoint; /* --checkpoint PATH (default: OUT.exr.ckpt, or the resumed one) */
    double time_limit;      /* --time-limit seconds, 0 = none */
    double preview;         /* --preview seconds, 0 = none */
    int memory_limit_set;   /* --memory-limit given */
    size_t memory_limit;    /* its bytes (0 = none) */
    int png, quiet;
    int frames;        /* --frames given */
    int first, last;   /* its range, inclusive */
    int frame;         /* the frame being rendered (fills the scene's file patterns); -1: none */
    hz_overrides ov;
} render_args;

/* ---------------------------------------------------------------------------------------
   Sequences: file name patterns with one integer conversion
   --------------------------------------------------------------------------------------- */

#define MAX_FRAME HZ_MAX_FRAME

/* The grammar of patterns (%d, %Nd, %0Nd; %% a literal %) is the library's
   (hz_frame_conversions, hz_frame_fill), so that a pattern given here means what one inside
   a scene means. */

/* --frames FIRST:LAST, both from 0 to MAX_FRAME, FIRST <= LAST. */
static int frames_option(const char *val, int *first, int *last) {
    const char *colon = strchr(val, ':');
    long long a = 0, b = 0;
    int ok = 0;
    if (colon && colon != val && (size_t)(colon - val) < 32) {
        char abuf[32];
        memcpy(abuf, val, (size_t)(colon - val));
        abuf[colon - val] = '\0';
        ok = parse_int(abuf, 0, MAX_FRAME, &a) && parse_int(colon + 1, 0, MAX_FRAME, &b) && a <= b;
    }
    if (!ok)
        return errorf("--frames: expected FIRST:LAST, integers from 0 to %d with FIRST <= LAST, got \"%s\"",
                      MAX_FRAME, val);
    *first = (int)a;
    *last = (int)b;
    return EXIT_OK;
}

/* -o and --stats under --frames: conversions, or none when the range is one frame. */
static int check_frame_file(const render_args *a, const char *name, const char *val) {
    int k = hz_frame_conversions(val);
    if (k < 0)
        return errorf("%s: expected a file name whose only %% are frame conversions (%%d, %%4d, %%04d) "
                      "or %%%%, got \"%s\"", name, val);
    if (k == 0 && a->first < a->last)
        return errorf("%s: with --frames %d:%d every frame needs its own file: give a pattern such as "
                      "out.%%04d.exr, got \"%s\"", name, a->first, a->last, val);
    return EXIT_OK;
}

/* The output a scene file names for frame (render.output, else "out.exr"), resolved as the
   loader resolves it: its frame pattern filled, relative to the scene's folder. NULL when
   the file does not read as such JSON (loading it then says why). Caller frees. */
static char *scene_output_of(const char *scene, int frame) {
    json_error_t je;
    json_t *root = json_load_file(scene, 0, &je);
    if (!root) return NULL;
    const char *rel = "out.exr";
    json_t *render = json_object_get(root, "render");
    json_t *out = render ? json_object_get(render, "output") : NULL;
    char *path = NULL;
    if (render && !json_is_object(render)) goto done;
    if (out) {
        if (!json_is_string(out) || !json_string_value(out)[0]) goto done;
        rel = json_string_value(out);
    }
    char *filled = NULL;
    if (hz_frame_conversions(rel) > 0) {
        if (!(filled = hz_frame_fill(rel, frame))) goto done;
        rel = filled;
    }
    const char *slash = strrchr(scene, '/');
    if (rel[0] == '/' || !slash) {
        path = strdup(rel);
    } else {
        size_t d = slash == scene ? 1 : (size_t)(slash - scene), r = strlen(rel);
        path = malloc(d + r + 2);
        if (path) {
            memcpy(path, scene, d);
            if (path[d - 1] != '/') path[d++] = '/';
            memcpy(path + d, rel, r + 1);
        }
    }
    free(filled);
done:
    json_decref(root);
    return path;
}

/* A sequence's frames so far: their outputs, which must all differ. */
typedef struct frame_ctx {
    int frame;     /* this frame's number */
    int index;     /* 1-based place in the range, for messages */
    int count;     /* frames in the range */
    char **outs;   /* [count] outputs of the frames done or skipped (NULL: not yet) */
} frame_ctx;

/* Fails when out is the output of an earlier frame of this run. */
static int check_unique_output(const frame_ctx *fc, const char *out) {
    for (int k = 0; k < fc->index - 1; ++k)
        if (fc->outs[k] && strcmp(fc->outs[k], out) == 0)
            return errorf("frame %d: its output %s is frame %d's too: give every frame its own "
                          "render.output, or -o with a pattern such as out.%%04d.exr",
                          fc->frame, out, fc->frame - (fc->index - 1 - k));
    return EXIT_OK;
}

/* ---------------------------------------------------------------------------------------
   Running alone or as one rank of an MPI job
   --------------------------------------------------------------------------------------- */

typedef struct job_ctx {
    int mpi;          /* one rank of an MPI job (messages captured and agreed) */
    int rank, nranks; /* 0 and 1 when alone */
} job_ctx;

/* Prints an agreed message: once, on rank 0. */
static int report(const job_ctx *jc, const char *msg) {
    if (jc->rank != 0) return EXIT_ERR;
    int was = captured.on;
    captured.on = 0;
    errorf("%s", msg);
    captured.on = was;
    return EXIT_ERR;
}

/* The end of a step every rank takes: alone, rc as it is (its message already printed); in
   an MPI job, every rank's rc and captured message agreed, and on failure the message of the
   lowest failing rank printed by rank 0. Every rank gets the same result. */
static int agree_step(const job_ctx *jc, int rc) {
    if (!jc->mpi) return rc;
    hz_error e;
    memset(&e, 0, sizeof e);
    if (rc) snprintf(e.message, sizeof e.message, "%s", captured.msg[0] ? captured.msg : "failed");
    captured.msg[0] = '\0';
    if (hz_mpi_agree(rc ? HZ_ERR_INVALID : HZ_OK, &e) == HZ_OK) return EXIT_OK;
    return report(jc, e.message);
}

/* ---------------------------------------------------------------------------------------
   Commands
   --------------------------------------------------------------------------------------- */

/* --memory-limit: bytes with an optional K, M, G or T (powers of 1024), a percentage of
   physical memory ("50%"), or 0 for none. */
static int memory_option(const char *val, size_t *out) {
    char *end = NULL;
    errno = 0;
    double v = strtod(val, &end);
    double scale = 1;
    if (end && *end && !end[1]) {
        switch (*end | 0x20) {
        case 'k': scale = 1024.0; break;
        case 'm': scale = 1024.0 * 1024; break;
        case 'g': scale = 1024.0 * 1024 * 1024; break;
        case 't': scale = 1024.0 * 1024 * 1024 * 1024; break;
        default: scale = *end == '%' ? -1 : 0;
        }
        if (scale != 0) ++end;
    }
    if (!val[0] || val[0] == '-' || !end || *end || errno || !(v >= 0) || !isfinite(v) || scale == 0)
        return errorf("--memory-limit: expected bytes with an optional K, M, G or T (such as 8G), a percentage "
                      "of physical memory (such as 50%%) or 0 for none, got \"%s\"", val);
    double bytes = scale < 0 ? v / 100.0 * (double)hz_physical_memory() : v * scale;
    if (scale < 0 && (v > 1000 || hz_physical_memory() == 0))
        return errorf("--memory-limit: %s of physical memory is not a usable limit", val);
    *out = bytes >= 18e18 ? (size_t)18e18 : (size_t)bytes;
    if (v > 0 && *out < 1) *out = 1;
    return EXIT_OK;
}

static int parse_render(int argc, char **argv, render_args *a, int *help) {
    memset(a, 0, sizeof *a);
    hz_overrides_init(&a->ov);
    a->frame = -1;
    *help = 0;
    int only_positional = 0;
    for (int i = 0; i < argc; ++i) {
        const char *arg = argv[i], *iv = NULL, *val = NULL;
        long long n = 0;
        int rc;
        if (only_positional || arg[0] != '-' || arg[1] == '\0') {
            if (a->scene) return errorf("render: unexpected argument \"%s\" (one SCENE only)", arg);
            a->scene = arg;
        } else if (strcmp(arg, "--") == 0) {
            only_positional = 1;
        } else if (strcmp(arg, "-h") == 0 || strcmp(arg, "--help") == 0) {
            *help = 1;
            return EXIT_OK;
        } else if (is_opt(arg, "-o", &iv) || is_opt(arg, "--output", &iv)) {
            if ((rc = opt_value(argc, argv, &i, arg[1] == 'o' ? "-o" : "--output", iv, &val))) return rc;
            if (val[0] == '\0') return errorf("%s: expected a file name, got \"\"", arg[1] == 'o' ? "-o" : "--output");
            a->ov.output = val;
        } else if (is_opt(arg, "--spp", &iv)) {
            if ((rc = opt_value(argc, argv, &i, "--spp", iv, &val))) return rc;
            if ((rc = int_option("--spp", val, 1, MAX_SPP, "a positive integer", &n))) return rc;
            a->ov.spp = (int)n;
        } else if (is_opt(arg, "--threads", &iv)) {
            if ((rc = opt_value(argc, argv, &i, "--threads", iv, &val))) return rc;
            if ((rc = int_option("--threads", val, 0, MAX_THREADS,
                                 "a non-negative integer (0 = all cores, at most 4096)", &n)))
                return rc;
            a->ov.threads = (int)n;
        } else if (is_opt(arg, "--seed", &iv)) {
            if ((rc = opt_value(argc, argv, &i, "--seed", iv, &val))) return rc;
            if ((rc = int_option("--seed", val, 0, INT64_MAX,
                                 "an integer from 0 to 9223372036854775807", &n)))
                return rc;
            a->ov.seed = (int64_t)n;
        } else if (is_opt(arg, "--resolution", &iv)) {
            if ((rc = opt_value(argc, argv, &i, "--resolution", iv, &val))) return rc;
            if ((rc = resolution_option("--resolution", val, &a->ov.width, &a->ov.height))) return rc;
        } else if (is_opt(arg, "--stats", &iv)) {
            if ((rc = opt_value(argc, argv, &i, "--stats", iv, &val))) return rc;
            if (val[0] == '\0') return errorf("--stats: expected a file name, got \"\"");
            a->stats = val;
        } else if (is_opt(arg, "--frames", &iv)) {
            if ((rc = opt_value(argc, argv, &i, "--frames", iv, &val))) return rc;
            if ((rc = frames_option(val, &a->first, &a->last))) return rc;
            a->frames = 1;
        } else if (is_opt(arg, "--resume", &iv)) {
            if ((rc = opt_value(argc, argv, &i, "--resume", iv, &val))) return rc;
            if (val[0] == '\0') return errorf("--resume: expected a checkpoint file, got \"\"");
            a->resume = val;
        } else if (is_opt(arg, "--checkpoint", &iv)) {
            if ((rc = opt_value(argc, argv, &i, "--checkpoint", iv, &val))) return rc;
            if (val[0] == '\0') return errorf("--checkpoint: expected a file name, got \"\"");
            a->checkpoint = val;
        } else if (is_opt(arg, "--time-limit", &iv)) {
            if ((rc = opt_value(argc, argv, &i, "--time-limit", iv, &val))) return rc;
            char *end = NULL;
            errno = 0;
            double t = strtod(val, &end);
            if (!val[0] || *end || errno || !(t > 0) || !isfinite(t))
                return errorf("--time-limit: expected a positive number of seconds, got \"%s\"", val);
            a->time_limit = t;
        } else if (is_opt(arg, "--preview", &iv)) {
            if ((rc = opt_value(argc, argv, &i, "--preview", iv, &val))) return rc;
            char *end = NULL;
            errno = 0;
            double t = strtod(val, &end);
            if (!val[0] || *end || errno || !(t > 0) || !isfinite(t))
                return errorf("--preview: expected a positive number of seconds, got \"%s\"", val);
            a->preview = t;
        } else if (is_opt(arg, "--memory-limit", &iv)) {
            if ((rc = opt_value(argc, argv, &i, "--memory-limit", iv, &val))) return rc;
            if ((rc = memory_option(val, &a->memory_limit))) return rc;
            a->memory_limit_set = 1;
        } else if (strcmp(arg, "--png") == 0) {
            a->png = 1;
        } else if (strcmp(arg, "-q") == 0 || strcmp(arg, "--quiet") == 0) {
            a->quiet = 1;
        } else {
            return errorf("render: unknown option \"%s\" (see haze render --help)", arg);
        }
    }
    if (a->resume) {
        if (a->scene) return errorf("--resume: the checkpoint names its scene; give no SCENE");
        if (a->frames) return errorf("--resume: resumes one frame; it does not go with --frames");
        if (a->ov.seed >= 0 || a->ov.width > 0)
            return errorf("--resume: the seed and resolution are the checkpoint's; only --spp may raise its target");
        return EXIT_OK;
    }
    if (!a->scene) return errorf("render: missing SCENE (usage: haze render SCENE [OPTIONS])");
    if (a->frames) {
        int rc;
        /* SCENE is one file per frame (shot.%04d.json), or one file whose paths hold the
           patterns (grids, meshes, maps, render.output); the frame fills both */
        if (hz_frame_conversions(a->scene) < 0)
            return errorf("--frames: SCENE's only %% must be frame conversions such as shot.%%04d.json "
                          "(%%d, %%4d, %%04d; %%%% for a literal %%), got \"%s\"", a->scene);
        if (a->ov.output && (rc = check_frame_file(a, "-o", a->ov.output))) return rc;
        if (a->stats && (rc = check_frame_file(a, "--stats", a->stats))) return rc;
    }
    return EXIT_OK;
}

/* Writes the images (the preview's PNG too: the final image, for a viewer watching it) and
   the statistics; on any failure removes what it wrote. */
static int write_outputs(const render_args *a, const hz_scene *s, const hz_stats *st, const char *exr,
                         const char *png, const char *preview_png, const char *deep, int previewed, int nranks,
                         const double *rank_seconds) {
    hz_error err;
    memset(&err, 0, sizeof err);
    int rc = EXIT_OK;
    if (hz_write_exr(s, exr, &err) != HZ_OK) {
        rc = errorf("%s", err.message);
        /* the file there is this run's only if a preview wrote it */
        if (previewed) remove_output(exr);
        if (previewed) remove_output(preview_png);
        return rc;
    } else if (deep && hz_write_deep_exr(s, deep, &err) != HZ_OK) {
        rc = errorf("%s", err.message);
    } else if (png && hz_write_png(s, png, &err) != HZ_OK) {
        rc = errorf("%s", err.message);
    } else if (preview_png && hz_write_png(s, preview_png, &err) != HZ_OK) {
        rc = errorf("%s", err.message);
    } else if (a->stats) {
        rc = write_stats(a->stats, hz_scene_name(s), st, nranks, rank_seconds);
    }
    if (rc) {
        remove_output(exr);
        if (deep) remove_output(deep);
        if (png) remove_output(png);
        if (preview_png) remove_output(preview_png);
    }
    return rc;
}

/* Renders one frame: a->scene with a->ov, to the scene's output. Alone, as before there
   were ranks; in an MPI job, every rank loads the scene and renders its share, rank 0 checks
   and writes the outputs, and every step's outcome is agreed, so that a failure anywhere
   fails every rank, with no image written. fc: the sequence this frame belongs to, or NULL. */
/* The signal that stopped the render (0: none); set by on_stop_signal. */
static volatile sig_atomic_t stop_signal;

static void on_stop_signal(int sig) {
    stop_signal = sig;
    hz_request_stop(); /* an atomic store: safe in a handler */
}

/* SIGINT and SIGTERM stop the render cleanly; a second one kills as usual (SA_RESETHAND). */
static void catch_stop_signals(void) {
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

/* OUT.exr -> OUT.exr.ckpt; caller frees. */
static char *checkpoint_path_for(const char *exr) {
    size_t n = strlen(exr);
    char *p = malloc(n + 6);
    if (p) {
        memcpy(p, exr, n);
        memcpy(p + n, ".ckpt", 6);
    }
    return p;
}

static int render_one(const job_ctx *jc, const render_args *a_in, frame_ctx *fc) {
    int root = jc->rank == 0, rc = EXIT_OK;
    render_args args = *a_in, *a = &args;
    hz_checkpoint *ck = NULL;
    char *ckpt = NULL;
    hz_scene *s = NULL;
    char *png = NULL, *preview_png = NULL, *deep = NULL;
    double *rank_seconds = NULL;
    const char *exr = NULL;
    hz_error err;
    hz_stats st;
    progress prog;
    hz_status hs;
    memset(&err, 0, sizeof err);
    memset(&st, 0, sizeof st);
    memset(&prog, 0, sizeof prog);
    if (a->resume) {
        /* the checkpoint gives the scene, its overrides and the files the run writes; -o,
           --spp, --threads, --png and --stats may change them */
        hz_overrides ov = a->ov;
        const char *scene = NULL;
        if (hz_checkpoint_open(a->resume, &ck, &scene, &a->ov, &err) != HZ_OK) {
            rc = errorf("%s", err.message);
            goto done;
        }
        hz_checkpoint_extra x;
        hz_checkpoint_extra_of(ck, &x);
        a->scene = scene;
        a->frame = hz_checkpoint_frame(ck);
        a->ov.threads = ov.threads;
        if (ov.output) a->ov.output = ov.output;
        if (ov.spp > 0) a->ov.spp = ov.spp;
        a->png |= x.png;
        if (!a->stats) a->stats = x.stats;
    }
    if (hz_scene_load_frame(NULL, a->scene, &a->ov, a->frame, &s, &err) != HZ_OK || !s)
        rc = errorf("%s", err.message[0] ? err.message : "cannot load the scene");
    else if (ck && hz_checkpoint_resume(s, ck, &err) != HZ_OK)
        rc = errorf("%s", err.message);
    if ((rc = agree_step(jc, rc))) goto done;
    for (int i = 0; root && i < hz_scene_warning_count(s); ++i)
        fprintf(stderr, "haze: warning: %s\n", hz_scene_warning(s, i));

    /* only rank 0 writes, so only its view of the file system matters */
    if (root) {
        int exr_is_file = 0;
        exr = hz_scene_output(s);
        if (!exr || !exr[0])
            rc = errorf("%s: the scene names no output file (use -o OUT.exr)", a->scene);
        else if (fc && (rc = check_unique_output(fc, exr)))
            ;
        else if ((rc = check_writable(exr, "image", &exr_is_file)))
            ;
        else if (a->png && !exr_is_file)
            /* OUT.png would be made beside a device or FIFO, in /dev say */
            rc = errorf("--png: the PNG goes beside the EXR, as OUT.png, and %s is not a file", exr);
        else if (a->png && !(png = png_path_for(exr)))
            rc = errorf("out of memory");
        else if (png && (rc = check_writable(png, "PNG", NULL)))
            ;
        else if (a->preview > 0 && !exr_is_file)
            rc = errorf("--preview: the preview rewrites the EXR and OUT.preview.png beside it, and %s is not a file", exr);
        else if (a->preview > 0 && !(preview_png = path_beside(exr, ".preview.png")))
            rc = errorf("out of memory");
        else if (preview_png && (rc = check_writable(preview_png, "preview", NULL)))
            ;
        else if (hz_scene_deep(s) && !exr_is_file)
            rc = errorf("%s: render.deep writes OUT.deep.exr beside the EXR, and %s is not a file", a->scene, exr);
        else if (hz_scene_deep(s) && !(deep = path_beside(exr, ".deep.exr")))
            rc = errorf("out of memory");
        else if (deep && (rc = check_writable(deep, "deep image", NULL)))
            ;
        else if (a->stats && (rc = check_writable(a->stats, "statistics", NULL)))
            ;
        else if (!jc->mpi) {
            /* no checkpoint beside a device or FIFO unless asked for (/dev/null.ckpt, no) */
            if (a->checkpoint || a->resume || exr_is_file) {
                ckpt = a->checkpoint ? strdup(a->checkpoint) : a->resume ? strdup(a->resume) : checkpoint_path_for(exr);
                if (!ckpt) rc = errorf("out of memory");
                else rc = check_writable(ckpt, "checkpoint", NULL);
            }
        }
        if (!rc && jc->mpi && !(rank_seconds = calloc((size_t)jc->nranks, sizeof *rank_seconds)))
            rc = errorf("out of memory");
    }
    if ((rc = agree_step(jc, rc))) goto done;

    /* --time-limit counts the whole run, from the start of the process: the render stops at
       that moment (before its first sample, if loading took it all) */
    if (a->time_limit > 0) hz_set_deadline(s, process_start + a->time_limit);
    pthread_mutex_init(&prog.lock, NULL);
    prog.next_decile = 1;
    prog.start = now_seconds();
    prog.mode = a->quiet || !root ? PROGRESS_OFF : isatty(STDERR_FILENO) ? PROGRESS_BAR : PROGRESS_LINES;
    if (preview_png) {
        prog.preview_every = a->preview;
        prog.preview_last = now_seconds();
        prog.scene = s;
        prog.exr = exr;
        prog.preview_png = preview_png;
    }
    hz_progress_fn fn = prog.mode == PROGRESS_OFF && !preview_png ? NULL : on_progress;
    if (jc->mpi)
        hs = hz_mpi_render(s, fn, &prog, &st, rank_seconds, &err); /* agreed among ranks */
    else
        hs = hz_render(s, fn, &prog, &st, &err);
    progress_close(&prog);
    pthread_mutex_destroy(&prog.lock);
    if (hs != HZ_OK) {
        const char *msg = err.message[0] ? err.message : hz_status_name(hs);
        rc = jc->mpi ? report(jc, msg) : errorf("%s", msg);
        if (prog.previews) { /* what this run wrote */
            remove_output(exr);
            remove_output(preview_png);
        }
        goto done;
    }

    if (root && st.nonfinite_samples)
        fprintf(stderr, "haze: warning: %s: %llu sample values were NaN or infinite and were dropped "
                        "(nonfinite_samples in --stats)\n", a->scene, (unsigned long long)st.nonfinite_samples);
    double stopped_at = now_seconds(); /* the run's own time, before the files are written */
    if (root) rc = write_outputs(a, s, &st, exr, png, preview_png, deep, prog.previews > 0, jc->mpi ? jc->nranks : 0,
                                 rank_seconds);
    if ((rc = agree_step(jc, rc))) goto done;
    if (st.stopped) {
        /* the EXR holds what is done; the checkpoint lets a later run finish it */
        hz_checkpoint_extra x = {png != NULL, a->stats};
        if (ckpt && hz_checkpoint_write(s, ckpt, &x, &err) != HZ_OK) {
            rc = errorf("%s", err.message);
            goto done;
        }
        int sig = stop_signal;
        if (!a->quiet) {
            /* when it stopped, counted as --time-limit counts; then how long the writing took */
            char kept[2200];
            double wrote = now_seconds() - stopped_at;
            if (ckpt)
                snprintf(kept, sizeof kept, " and %s in %.2f s; resume with: haze render --resume %s", ckpt, wrote, ckpt);
            else
                snprintf(kept, sizeof kept, " in %.2f s; no checkpoint: %s is not a file (give --checkpoint FILE)", wrote,
                         exr);
            fprintf(stderr, "haze: %s at %.2f s (%.2f s rendering) with %d of %d samples per pixel: wrote %s%s%s%s\n",
                    sig == SIGINT ? "interrupted (SIGINT)" : sig == SIGTERM ? "terminated (SIGTERM)" : "time limit reached",
                    stopped_at - process_start, st.render_seconds, st.spp, st.spp_target, exr, png ? ", " : "",
                    png ? png : "", kept);
        }
        rc = sig ? 128 + sig : EXIT_TIME_LIMIT;
        goto done;
    }
    if (a->resume && hz_output_remove(a->resume, &err) != HZ_OK && !a->quiet)
        fprintf(stderr, "haze: warning: cannot remove the finished checkpoint: %s\n", err.message);
    if (fc && root && !(fc->outs[fc->index - 1] = strdup(exr))) rc = errorf("out of memory");
    if ((rc = agree_step(jc, rc))) goto done;

    if (root && !a->quiet) {
        char r[32], on[32] = "";
        format_rate(r, sizeof r, st.samples_per_second);
        if (jc->nranks > 1) snprintf(on, sizeof on, " on %d ranks", jc->nranks);
        fprintf(stderr, "haze: %dx%d rendered in %.2f s%s (%s samples/s): %s%s%s%s%s%s%s%s%s\n",
                hz_film_width(s), hz_film_height(s), st.render_seconds, on, r, exr,
                png ? ", " : "", png ? png : "", preview_png ? ", " : "", preview_png ? preview_png : "",
                deep ? ", " : "", deep ? deep : "", a->stats ? ", stats " : "", a->stats ? a->stats : "");
    }
done:
    free(rank_seconds);
    free(png);
    free(preview_png);
    free(deep);
    free(ckpt);
    hz_scene_free(s);
    hz_checkpoint_close(ck);
    return rc;
}

/* Renders frames first..last of a sequence, skipping those whose output is already a
   complete EXR, and stops at the first frame that fails (exit 2): a rerun then picks up
   there. In an MPI job rank 0 decides what to skip and every rank renders the rest. */
static int render_frames(const job_ctx *jc, const render_args *a) {
    int root = jc->rank == 0, rc = EXIT_OK, rendered = 0, skipped = 0;
    frame_ctx fc;
    memset(&fc, 0, sizeof fc);
    fc.count = a->last - a->first + 1;
    fc.outs = calloc((size_t)fc.count, sizeof *fc.outs);
    if (!fc.outs) rc = errorf("--frames %d:%d: out of memory", a->first, a->last);
    if (!rc && root && !a->ov.output && a->first < a->last) {
        /* one scene whose render.output holds no pattern would give every frame one file:
           say so before the first frame renders, not after */
        char *s0 = hz_frame_fill(a->scene, a->first), *s1 = hz_frame_fill(a->scene, a->first + 1);
        char *o0 = s0 ? scene_output_of(s0, a->first) : NULL, *o1 = s1 ? scene_output_of(s1, a->first + 1) : NULL;
        if (o0 && o1 && strcmp(o0, o1) == 0)
            rc = errorf("--frames %d:%d: frames %d and %d both write %s: give the scene a render.output with "
                        "a frame pattern such as out.%%04d.exr, or -o with one", a->first, a->last, a->first,
                        a->first + 1, o0);
        free(s0);
        free(s1);
        free(o0);
        free(o1);
    }
    rc = agree_step(jc, rc);
    for (int f = a->first; !rc && f <= a->last; ++f) {
        render_args fa = *a;
        char *scene = NULL, *out = NULL, *stats = NULL, *known = NULL;
        int skip = 0;
        fc.frame = f;
        fc.index = f - a->first + 1;
        scene = hz_frame_fill(a->scene, f);
        if (a->ov.output) out = hz_frame_fill(a->ov.output, f);
        if (a->stats) stats = hz_frame_fill(a->stats, f);
        if (!scene || (a->ov.output && !out) || (a->stats && !stats)) rc = errorf("out of memory");
        /* what to skip: the output as -o or the scene file names it; a frame whose scene does
           not read is rendered, so that loading it says what is wrong */
        if (!rc && root) {
            known = out ? strdup(out) : scene_output_of(scene, f);
            if (known && !(rc = check_unique_output(&fc, known))) {
                hz_error e;
                memset(&e, 0, sizeof e);
                if (hz_exr_check(known, &e) == HZ_OK) {
                    skip = 1;
                    fc.outs[fc.index - 1] = known;
                    known = NULL;
                }
            }
        }
        rc = agree_step(jc, rc);
        if (!rc && jc->mpi) {
            hz_error e;
            memset(&e, 0, sizeof e);
            hz_mpi_broadcast_int(&skip, &e);
        }
        if (!rc && skip) {
            ++skipped;
            if (root && !a->quiet)
                fprintf(stderr, "haze: frame %d (%d of %d): %s is complete, skipped\n", f, fc.index,
                        fc.count, fc.outs[fc.index - 1]);
        } else if (!rc) {
            if (root && !a->quiet)
                fprintf(stderr, "haze: frame %d (%d of %d): %s\n", f, fc.index, fc.count, scene);
            fa.scene = scene;
            fa.ov.output = out;
            fa.frame = f;
            fa.stats = stats;
            rc = render_one(jc, &fa, &fc);
            if (!rc) ++rendered;
        }
        free(known);
        free(scene);
        free(out);
        free(stats);
    }
    if (!rc && root && !a->quiet)
        fprintf(stderr, "haze: frames %d:%d: %d rendered, %d skipped as complete\n", a->first, a->last,
                rendered, skipped);
    for (int k = 0; fc.outs && k < fc.count; ++k) free(fc.outs[k]);
    free(fc.outs);
    return rc;
}

static int render_main(const job_ctx *jc, int argc, char **argv) {
    render_args a;
    int help = 0;
    int rc = agree_step(jc, parse_render(argc, argv, &a, &help));
    if (rc) return rc;
    if (help) return jc->rank == 0 ? print_render_help() : EXIT_OK;
    if (jc->mpi && (a.time_limit > 0 || a.resume || a.checkpoint || a.preview > 0))
        return agree_step(jc, errorf("--time-limit, --resume, --checkpoint and --preview work in one process, not under MPI"));
    /* a scene too big for the machine fails while loading, with what needed how much, instead
       of swapping or being killed */
    double phys = (double)hz_physical_memory();
    hz_set_memory_limit(a.memory_limit_set ? a.memory_limit : (size_t)(0.9 * phys));
    if (!jc->mpi) catch_stop_signals();
    return a.frames ? render_frames(jc, &a) : render_one(jc, &a, NULL);
}

static int cmd_render(int argc, char **argv) {
    job_ctx jc = {0, 0, 1};
    /* a FIFO whose reader goes away fails the write (EPIPE, exit 2) instead of killing haze */
    signal(SIGPIPE, SIG_IGN);
    int launched = hz_mpi_launched();
    if (!launched || (!hz_mpi_built() && launched == 1)) return render_main(&jc, argc, argv);
    if (!hz_mpi_built())
        return errorf("render: started as one of %d MPI processes, but this haze was built without MPI "
                      "(configure with -DHAZE_MPI=ON), so each would render the whole frame", launched);
    hz_error err;
    memset(&err, 0, sizeof err);
    if (hz_mpi_init(NULL, NULL, &jc.rank, &jc.nranks, &err) != HZ_OK) return errorf("%s", err.message);
    jc.mpi = 1;
    captured.on = 1;
    int rc = render_main(&jc, argc, argv);
    captured.on = 0;
    hz_mpi_finalize();
    return rc;
}

static int cmd_info(int argc, char **argv) {
    const char *scene = NULL;
    int json = 0, only_positional = 0, frame = -1;
    for (int i = 0; i < argc; ++i) {
        const char *arg = argv[i], *iv = NULL, *val = NULL;
        if (only_positional || arg[0] != '-' || arg[1] == '\0') {
            if (scene) return errorf("info: unexpected argument \"%s\" (one SCENE only)", arg);
            scene = arg;
        } else if (strcmp(arg, "--") == 0) {
            only_positional = 1;
        } else if (strcmp(arg, "-h") == 0 || strcmp(arg, "--help") == 0) {
            return print_stdout(usage_info);
        } else if (strcmp(arg, "--json") == 0) {
            json = 1;
        } else if (is_opt(arg, "--frame", &iv)) {
            long long f;
            int rc = opt_value(argc, argv, &i, "--frame", iv, &val);
            if (rc) return rc;
            if (!parse_int(val, 0, MAX_FRAME, &f))
                return errorf("--frame: expected an integer from 0 to %d, got \"%s\"", MAX_FRAME, val);
            frame = (int)f;
        } else {
            return errorf("info: unknown option \"%s\" (see haze info --help)", arg);
        }
    }
    if (!scene) return errorf("info: missing SCENE (usage: haze info SCENE [--json])");

    hz_overrides ov;
    hz_overrides_init(&ov);
    char *filled = NULL;
    if (frame >= 0) {
        if (hz_frame_conversions(scene) < 0)
            return errorf("--frame: SCENE's only %% must be frame conversions such as shot.%%04d.json, got \"%s\"", scene);
        if (!(filled = hz_frame_fill(scene, frame))) return errorf("out of memory");
        scene = filled;
    }
    hz_scene *s = NULL;
    hz_error err;
    memset(&err, 0, sizeof err);
    int rc;
    if (hz_scene_load_frame(NULL, scene, &ov, frame, &s, &err) != HZ_OK || !s) {
        free(filled);
        rc = errorf("%s", err.message[0] ? err.message : "cannot load the scene");
        hz_scene_free(s);
        return rc;
    }
    char *text = json ? hz_scene_info_json(s, 1) : hz_scene_info_text(s);
    rc = text ? print_stdout(text) : errorf("out of memory");
    free(text);
    free(filled);
    hz_scene_free(s);
    return rc;
}

static int cmd_help(int argc, char **argv) {
    if (argc == 0) return print_stdout(usage_main);
    if (strcmp(argv[0], "render") == 0) return print_render_help();
    if (strcmp(argv[0], "info") == 0) return print_stdout(usage_info);
    if (strcmp(argv[0], "help") == 0) return print_stdout(usage_main);
    return errorf("help: unknown command \"%s\" (commands: render, info, help)", argv[0]);
}

int main(int argc, char **argv) {
    process_start = now_seconds();
    if (argc < 2) return errorf("missing command (see haze --help)");
    const char *cmd = argv[1];
    if (strcmp(cmd, "-h") == 0 || strcmp(cmd, "--help") == 0) return print_stdout(usage_main);
    if (strcmp(cmd, "--version") == 0 || strcmp(cmd, "version") == 0)
        return print_stdout("haze " HZ_VERSION_STRING);
    if (strcmp(cmd, "help") == 0) return cmd_help(argc - 2, argv + 2);
    if (strcmp(cmd, "render") == 0) return cmd_render(argc - 2, argv + 2);
    if (strcmp(cmd, "info") == 0) return cmd_info(argc - 2, argv + 2);
    if (cmd[0] == '-') return errorf("unknown option \"%s\" (see haze --help)", cmd);
    return errorf("unknown command \"%s\" (commands: render, info, help; see haze --help)", cmd);
}
