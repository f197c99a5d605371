/* options: the command line of `haze render`: option syntax (--name VALUE, --name=VALUE), strict
   integers, resolutions, frame ranges, memory sizes, and the checks between options. */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

/* Does arg name the option `name`, as "--name" (value in the next argument) or
   "--name=value"? On a match *inline_val is the value after '=' or NULL. */
int is_opt(const char *arg, const char *name, const char **inline_val) {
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
int opt_value(int argc, char **argv, int *i, const char *name, const char *inline_val,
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
int parse_int(const char *s, long long lo, long long hi, long long *out) {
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

int parse_render(int argc, char **argv, render_args *a, int *help) {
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
