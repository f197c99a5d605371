/* framepat: frame patterns in file names ("%04d"), the one grammar that both the CLI's
   per-frame scene files and the paths inside a scene (grids, meshes, maps, outputs) use. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "haze/haze.h"

/* The width is capped so that a filled name stays short and its size easy to bound. */
#define MAX_WIDTH 16

int hz_frame_conversions(const char *p) {
    int n = 0;
    for (; *p; ++p) {
        if (*p != '%') continue;
        if (p[1] == '%') {
            ++p;
            continue;
        }
        const char *q = p + 1;
        if (*q == '0') ++q;
        int width = 0;
        while (*q >= '0' && *q <= '9' && width <= MAX_WIDTH) width = width * 10 + (*q++ - '0');
        if (*q != 'd' || width > MAX_WIDTH) return -1;
        ++n;
        p = q;
    }
    return n;
}

char *hz_frame_fill(const char *p, int frame) {
    if (hz_frame_conversions(p) < 0 || frame < 0 || frame > HZ_MAX_FRAME) return NULL;
    /* each conversion writes at most max(width, 10 digits) characters */
    size_t cap = strlen(p) * (MAX_WIDTH + 11) + 1, n = 0;
    char *out = malloc(cap);
    if (!out) return NULL;
    for (; *p; ++p) {
        if (*p != '%') {
            out[n++] = *p;
            continue;
        }
        if (p[1] == '%') {
            out[n++] = '%';
            ++p;
            continue;
        }
        const char *q = p + 1;
        int zero = *q == '0', width = 0;
        if (zero) ++q;
        while (*q >= '0' && *q <= '9') width = width * 10 + (*q++ - '0');
        n += (size_t)snprintf(out + n, cap - n, zero ? "%0*d" : "%*d", width, frame);
        p = q; /* at the 'd' */
    }
    out[n] = '\0';
    return out;
}
