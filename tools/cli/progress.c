/* progress: the progress display on stderr (a bar on a terminal, else a line per 10%) and the
   --preview rewrites, from the library's progress callback. */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "clock.h"

void format_rate(char *buf, size_t n, double rate) {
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

void on_progress(void *user, uint64_t done, uint64_t total, double seconds) {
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
void progress_close(progress *p) {
    pthread_mutex_lock(&p->lock);
    if (p->bar_open) {
        fputc('\n', stderr);
        p->bar_open = 0;
    }
    pthread_mutex_unlock(&p->lock);
}
