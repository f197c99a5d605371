/* haze: the command-line renderer; the only code of the project that prints to the user and exits. */
#include <errno.h>
#include <limits.h>
#include <math.h>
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

/* Exit statuses: 0 success; 2 bad input, bad options or any other failure. */
#define EXIT_OK 0
#define EXIT_ERR 2

/* Option limits: generous, but small enough that no product of them overflows an int64. */
#define MAX_SPP INT_MAX
#define MAX_THREADS 4096
#define MAX_SIDE 65536

/* ---------------------------------------------------------------------------------------
   Messages
   --------------------------------------------------------------------------------------- */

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
    "  --stats STATS.json     write render statistics as JSON\n"
    "  -q, --quiet            print no progress and no summary\n"
    "\n"
    "info options:\n"
    "  --json                 print the facts as JSON\n"
    "\n"
    "Exit status: 0 on success, 2 on bad input or any error (one line on stderr).\n";

static const char usage_render[] =
    "usage: haze render SCENE [OPTIONS]\n"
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
    "  --stats STATS.json     write render statistics (rays, density evaluations,\n"
    "                         segments, collisions, timings) as JSON\n"
    "  -q, --quiet            print no progress and no summary\n"
    "  -h, --help             print this help and exit\n"
    "\n"
    "Progress goes to stderr: an updating bar on a terminal, else one line per 10%.\n"
    "Values may also be written as --spp=N.\n";

static const char usage_info[] =
    "usage: haze info SCENE [--json]\n"
    "\n"
    "Loads SCENE and prints a summary of it on stdout.\n"
    "  --json       print the facts as (indented) JSON\n"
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
} progress;

static double now_seconds(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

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

static void on_progress(void *user, uint64_t done, uint64_t total, double seconds) {
    progress *p = user;
    if (!p || p->mode == PROGRESS_OFF || total == 0) return;
    pthread_mutex_lock(&p->lock);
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

/* The folder of a path ("." for a bare file name); caller frees. */
static char *dir_of(const char *path) {
    const char *slash = strrchr(path, '/');
    if (!slash) return strdup(".");
    size_t n = slash == path ? 1 : (size_t)(slash - path);
    char *d = malloc(n + 1);
    if (!d) return NULL;
    memcpy(d, path, n);
    d[n] = '\0';
    return d;
}

/* Fails early, before hours of rendering, when a file could not be created in its folder.
   Creates nothing. */
static int check_writable(const char *path, const char *what) {
    char *dir = dir_of(path);
    if (!dir) return errorf("out of memory");
    int rc = EXIT_OK;
    if (access(dir, W_OK | X_OK) != 0)
        rc = errorf("cannot write %s %s: folder %s: %s", what, path, dir, strerror(errno));
    free(dir);
    return rc;
}

/* OUT.exr -> OUT.png (any case of ".exr"); otherwise OUT -> OUT.png. Caller frees. */
static char *png_path_for(const char *exr) {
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
    char *png = malloc(keep + 5);
    if (!png) return NULL;
    memcpy(png, exr, keep);
    memcpy(png + keep, ".png", 5);
    return png;
}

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

/* Writes the statistics to a temporary name in the same folder, then renames it. */
static int write_stats(const char *path, const char *scene_path, const hz_stats *st) {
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

    json_object_set_new(root, "width", json_integer(st->width));
    json_object_set_new(root, "height", json_integer(st->height));
    json_object_set_new(root, "spp", json_integer(st->spp));
    json_object_set_new(root, "threads", json_integer(st->threads));
    json_object_set_new(root, "seed", json_integer((json_int_t)st->seed));

    size_t n = strlen(path) + 32;
    char *tmp = malloc(n);
    if (!tmp) {
        json_decref(root);
        return errorf("out of memory");
    }
    snprintf(tmp, n, "%s.tmp-%ld", path, (long)getpid());
    int rc = EXIT_OK;
    FILE *f = fopen(tmp, "w");
    if (!f) {
        rc = errorf("cannot write statistics %s: %s", path, strerror(errno));
    } else {
        int bad = json_dumpf(root, f, JSON_INDENT(2) | JSON_ENSURE_ASCII) != 0;
        bad |= fputc('\n', f) == EOF;
        bad |= ferror(f) != 0;
        bad |= fclose(f) != 0; /* a full disk shows up at the latest here */
        if (bad) rc = errorf("cannot write statistics %s: %s", path, strerror(errno));
        else if (rename(tmp, path) != 0)
            rc = errorf("cannot rename %s to %s: %s", tmp, path, strerror(errno));
        if (rc) unlink(tmp);
    }
    free(tmp);
    json_decref(root);
    return rc;
}

/* ---------------------------------------------------------------------------------------
   Commands
   --------------------------------------------------------------------------------------- */

typedef struct render_args {
    const char *scene;
    const char *stats;
    int png, quiet;
    hz_overrides ov;
} render_args;

static int parse_render(int argc, char **argv, render_args *a, int *help) {
    memset(a, 0, sizeof *a);
    hz_overrides_init(&a->ov);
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
        } else if (strcmp(arg, "--png") == 0) {
            a->png = 1;
        } else if (strcmp(arg, "-q") == 0 || strcmp(arg, "--quiet") == 0) {
            a->quiet = 1;
        } else {
            return errorf("render: unknown option \"%s\" (see haze render --help)", arg);
        }
    }
    if (!a->scene) return errorf("render: missing SCENE (usage: haze render SCENE [OPTIONS])");
    return EXIT_OK;
}

/* Writes the images and the statistics; on any failure removes what it wrote. */
static int write_outputs(const render_args *a, const hz_scene *s, const hz_stats *st,
                         const char *exr, const char *png) {
    hz_error err;
    memset(&err, 0, sizeof err);
    if (hz_write_exr(s, exr, &err) != HZ_OK) return errorf("%s", err.message);
    if (png && hz_write_png(s, png, &err) != HZ_OK) {
        int rc = errorf("%s", err.message);
        unlink(exr);
        return rc;
    }
    if (a->stats) {
        int rc = write_stats(a->stats, a->scene, st);
        if (rc) {
            unlink(exr);
            if (png) unlink(png);
            return rc;
        }
    }
    return EXIT_OK;
}

static int cmd_render(int argc, char **argv) {
    render_args a;
    int help = 0;
    int rc = parse_render(argc, argv, &a, &help);
    if (rc) return rc;
    if (help) return print_stdout(usage_render);

    hz_scene *s = NULL;
    char *png = NULL;
    hz_error err;
    hz_stats st;
    progress prog;
    hz_status hs;
    memset(&err, 0, sizeof err);
    memset(&st, 0, sizeof st);
    memset(&prog, 0, sizeof prog);
    if (hz_scene_load(a.scene, &a.ov, &s, &err) != HZ_OK || !s) {
        rc = errorf("%s", err.message[0] ? err.message : "cannot load the scene");
        hz_scene_free(s);
        return rc;
    }
    for (int i = 0; i < hz_scene_warning_count(s); ++i)
        fprintf(stderr, "haze: warning: %s\n", hz_scene_warning(s, i));

    const char *exr = hz_scene_output(s);
    if (!exr || !exr[0]) {
        rc = errorf("%s: the scene names no output file (use -o OUT.exr)", a.scene);
        goto done;
    }
    if (a.png && !(png = png_path_for(exr))) {
        rc = errorf("out of memory");
        goto done;
    }
    if ((rc = check_writable(exr, "image"))) goto done;
    if (a.stats && (rc = check_writable(a.stats, "statistics"))) goto done;

    pthread_mutex_init(&prog.lock, NULL);
    prog.next_decile = 1;
    prog.start = now_seconds();
    prog.mode = a.quiet ? PROGRESS_OFF : isatty(STDERR_FILENO) ? PROGRESS_BAR : PROGRESS_LINES;

    hs = hz_render(s, prog.mode == PROGRESS_OFF ? NULL : on_progress, &prog, &st, &err);
    progress_close(&prog);
    pthread_mutex_destroy(&prog.lock);
    if (hs != HZ_OK) {
        rc = errorf("%s", err.message[0] ? err.message : hz_status_name(hs));
        goto done;
    }

    if ((rc = write_outputs(&a, s, &st, exr, png))) goto done;

    if (!a.quiet) {
        char r[32];
        format_rate(r, sizeof r, st.samples_per_second);
        fprintf(stderr, "haze: %dx%d rendered in %.2f s (%s samples/s): %s%s%s%s%s\n",
                hz_film_width(s), hz_film_height(s), st.render_seconds, r, exr,
                png ? ", " : "", png ? png : "", a.stats ? ", stats " : "",
                a.stats ? a.stats : "");
    }
done:
    free(png);
    hz_scene_free(s);
    return rc;
}

static int cmd_info(int argc, char **argv) {
    const char *scene = NULL;
    int json = 0, only_positional = 0;
    for (int i = 0; i < argc; ++i) {
        const char *arg = argv[i];
        if (only_positional || arg[0] != '-' || arg[1] == '\0') {
            if (scene) return errorf("info: unexpected argument \"%s\" (one SCENE only)", arg);
            scene = arg;
        } else if (strcmp(arg, "--") == 0) {
            only_positional = 1;
        } else if (strcmp(arg, "-h") == 0 || strcmp(arg, "--help") == 0) {
            return print_stdout(usage_info);
        } else if (strcmp(arg, "--json") == 0) {
            json = 1;
        } else {
            return errorf("info: unknown option \"%s\" (see haze info --help)", arg);
        }
    }
    if (!scene) return errorf("info: missing SCENE (usage: haze info SCENE [--json])");

    hz_overrides ov;
    hz_overrides_init(&ov);
    hz_scene *s = NULL;
    hz_error err;
    memset(&err, 0, sizeof err);
    int rc;
    if (hz_scene_load(scene, &ov, &s, &err) != HZ_OK || !s) {
        rc = errorf("%s", err.message[0] ? err.message : "cannot load the scene");
        hz_scene_free(s);
        return rc;
    }
    char *text = json ? hz_scene_info_json(s, 1) : hz_scene_info_text(s);
    rc = text ? print_stdout(text) : errorf("out of memory");
    free(text);
    hz_scene_free(s);
    return rc;
}

static int cmd_help(int argc, char **argv) {
    if (argc == 0) return print_stdout(usage_main);
    if (strcmp(argv[0], "render") == 0) return print_stdout(usage_render);
    if (strcmp(argv[0], "info") == 0) return print_stdout(usage_info);
    if (strcmp(argv[0], "help") == 0) return print_stdout(usage_main);
    return errorf("help: unknown command \"%s\" (commands: render, info, help)", argv[0]);
}

int main(int argc, char **argv) {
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
